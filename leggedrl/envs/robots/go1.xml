<!--
  Unitree Go1, written for leggedrl from the figures in docs/robots.md section 2.1
  (Unitree's official unitree_ros go1.urdf: masses, COMs, inertias, joint origins/axes/ranges, effort
  limits). legged_gym has no Go1; the training settings in conf/robot/go1.yaml are walk-these-ways'
  (docs/robots.md 2.3), which match legged_gym's A1 ones.

  Inertials: the unitree_ros values with the fixed links merged as docs/robots.md 2.1 does (rotor links into
  the parent of each motor, the 0.06 kg foot into the calf, zero-mass camera/ultrasound frames
  dropped). Total 13.10 kg. Not walk-these-ways' lighter URDF (11.31 kg).

  Torque limits (actuatorfrcrange): the official motor limits 23.7 / 23.7 / 35.55 N m (hip / thigh /
  calf). walk-these-ways' URDF uses 33.5 N m on every joint (copied from the A1); standing needs well
  under 10 N m per joint, so only aggressive motions notice the difference.

  Collision set (primitives only; approximations marked *):
    base   box    half (0.19, 0.095, 0.057)            -> termination on contact
           * the official trunk box (0.1881, 0.04675, 0.057) is much narrower than the real trunk;
             this envelope is docs/robots.md 2.4's proposal (menagerie's trunk shapes reach y = +-0.098)
    thigh  capsule r 0.017, (0,0,0) .. (0,0,-0.213)     -> penalized contact
           * the URDF box half (0.017, 0.01225, 0.1065) written as a capsule, like a1.xml
    calf   capsule r 0.010, (0,0,-0.02) .. (0,0,-0.193) -> penalized contact
           * the URDF box half (0.008, 0.008, 0.1065) as a capsule that stops short of the foot
    foot   sphere  r 0.020 at (0,0,-0.213)              -> the only foot contact (URDF value)
  * No hip and rotor cylinders (URDF: hip r 0.046 half-len 0.02 at (0, +-0.08, 0); rotors r 0.035):
    like a1.xml / legged_gym's A1, whose hip shapes are commented out.

  Collision filtering: robot geoms are contype 2 / conaffinity 1 and the ground is contype 1 /
  conaffinity 2, so legs never collide with each other and only robot-ground pairs reach the
  narrowphase. Joint damping, friction and armature are 0 (legged_gym models none).

  Actuators are MuJoCo position servos; their kp/kd are overwritten at load time from the robot's YAML
  (conf/robot/go1.yaml), force limits come from the joints' actuatorfrcrange.
-->
<mujoco model="go1">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <geom contype="2" conaffinity="1" condim="3" friction="1 0.005 0.0001" density="0"/>
    <joint type="hinge" armature="0" damping="0"/>
    <default class="hip">
      <joint axis="1 0 0" range="-0.863 0.863" actuatorfrcrange="-23.7 23.7"/>
    </default>
    <default class="thigh">
      <joint axis="0 1 0" range="-0.686 4.501" actuatorfrcrange="-23.7 23.7"/>
      <geom type="capsule" size="0.017" fromto="0 0 0 0 0 -0.213"/>
    </default>
    <default class="calf">
      <joint axis="0 1 0" range="-2.818 -0.888" actuatorfrcrange="-35.55 35.55"/>
      <geom type="capsule" size="0.01" fromto="0 0 -0.02 0 0 -0.193"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.02" pos="0 0 -0.213"/>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0.34">
      <freejoint name="root"/>
      <inertial pos="0.020866 0.0018597 -0.00046918" mass="5.5611"
                fullinertia="0.018153 0.068003 0.077433 -0.00024708 -0.000291 -4.1923e-05"/>
      <geom name="base" type="box" size="0.19 0.095 0.057"/>
      <site name="imu" pos="0 0 0"/>

      <body name="FL_hip" pos="0.1881 0.04675 0">
        <inertial pos="-0.0049166 -0.0076261 -8.865e-05" mass="0.68"
                  fullinertia="0.00039938 0.00073342 0.00046842 -1.459e-05 1.2461e-06 1.5753e-06"/>
        <joint name="FL_hip_joint" class="hip"/>
        <body name="FL_thigh" pos="0 0.08 0">
          <inertial pos="-0.0030472 -0.019315 -0.0305" mass="1.009"
                    fullinertia="0.0045988 0.0046892 0.00081745 6.1374e-05 -0.00022753 0.00061081"/>
          <joint name="FL_thigh_joint" class="thigh"/>
          <geom name="FL_thigh" class="thigh"/>
          <body name="FL_calf" pos="0 0 -0.213">
            <inertial pos="0.0042986 0.00097668 -0.1462" mass="0.19586"
                      fullinertia="0.0014845 0.0014976 3.6068e-05 -6.1883e-07 -1.7721e-05 -3.5663e-06"/>
            <joint name="FL_calf_joint" class="calf"/>
            <geom name="FL_calf" class="calf"/>
            <geom name="FL_foot" class="foot"/>
          </body>
        </body>
      </body>

      <body name="FR_hip" pos="0.1881 -0.04675 0">
        <inertial pos="-0.0049166 0.0076261 -8.865e-05" mass="0.68"
                  fullinertia="0.00039938 0.00073342 0.00046842 1.459e-05 1.2461e-06 -1.5753e-06"/>
        <joint name="FR_hip_joint" class="hip"/>
        <body name="FR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.0030472 0.019315 -0.0305" mass="1.009"
                    fullinertia="0.0045988 0.0046892 0.00081745 -6.1374e-05 -0.00022753 -0.00061081"/>
          <joint name="FR_thigh_joint" class="thigh"/>
          <geom name="FR_thigh" class="thigh"/>
          <body name="FR_calf" pos="0 0 -0.213">
            <inertial pos="0.0042986 0.00097668 -0.1462" mass="0.19586"
                      fullinertia="0.0014845 0.0014976 3.6068e-05 -6.1883e-07 -1.7721e-05 -3.5663e-06"/>
            <joint name="FR_calf_joint" class="calf"/>
            <geom name="FR_calf" class="calf"/>
            <geom name="FR_foot" class="foot"/>
          </body>
        </body>
      </body>

      <body name="RL_hip" pos="-0.1881 0.04675 0">
        <inertial pos="0.0049166 -0.0076261 -8.865e-05" mass="0.68"
                  fullinertia="0.00039938 0.00073342 0.00046842 1.459e-05 -1.2461e-06 1.5753e-06"/>
        <joint name="RL_hip_joint" class="hip"/>
        <body name="RL_thigh" pos="0 0.08 0">
          <inertial pos="-0.0030472 -0.019315 -0.0305" mass="1.009"
                    fullinertia="0.0045988 0.0046892 0.00081745 6.1374e-05 -0.00022753 0.00061081"/>
          <joint name="RL_thigh_joint" class="thigh"/>
          <geom name="RL_thigh" class="thigh"/>
          <body name="RL_calf" pos="0 0 -0.213">
            <inertial pos="0.0042986 0.00097668 -0.1462" mass="0.19586"
                      fullinertia="0.0014845 0.0014976 3.6068e-05 -6.1883e-07 -1.7721e-05 -3.5663e-06"/>
            <joint name="RL_calf_joint" class="calf"/>
            <geom name="RL_calf" class="calf"/>
            <geom name="RL_foot" class="foot"/>
          </body>
        </body>
      </body>

      <body name="RR_hip" pos="-0.1881 -0.04675 0">
        <inertial pos="0.0049166 0.0076261 -8.865e-05" mass="0.68"
                  fullinertia="0.00039938 0.00073342 0.00046842 -1.459e-05 -1.2461e-06 -1.5753e-06"/>
        <joint name="RR_hip_joint" class="hip"/>
        <body name="RR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.0030472 0.019315 -0.0305" mass="1.009"
                    fullinertia="0.0045988 0.0046892 0.00081745 -6.1374e-05 -0.00022753 -0.00061081"/>
          <joint name="RR_thigh_joint" class="thigh"/>
          <geom name="RR_thigh" class="thigh"/>
          <body name="RR_calf" pos="0 0 -0.213">
            <inertial pos="0.0042986 0.00097668 -0.1462" mass="0.19586"
                      fullinertia="0.0014845 0.0014976 3.6068e-05 -6.1883e-07 -1.7721e-05 -3.5663e-06"/>
            <joint name="RR_calf_joint" class="calf"/>
            <geom name="RR_calf" class="calf"/>
            <geom name="RR_foot" class="foot"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="FL_hip" joint="FL_hip_joint" kp="20" kv="0.5"/>
    <position name="FL_thigh" joint="FL_thigh_joint" kp="20" kv="0.5"/>
    <position name="FL_calf" joint="FL_calf_joint" kp="20" kv="0.5"/>
    <position name="FR_hip" joint="FR_hip_joint" kp="20" kv="0.5"/>
    <position name="FR_thigh" joint="FR_thigh_joint" kp="20" kv="0.5"/>
    <position name="FR_calf" joint="FR_calf_joint" kp="20" kv="0.5"/>
    <position name="RL_hip" joint="RL_hip_joint" kp="20" kv="0.5"/>
    <position name="RL_thigh" joint="RL_thigh_joint" kp="20" kv="0.5"/>
    <position name="RL_calf" joint="RL_calf_joint" kp="20" kv="0.5"/>
    <position name="RR_hip" joint="RR_hip_joint" kp="20" kv="0.5"/>
    <position name="RR_thigh" joint="RR_thigh_joint" kp="20" kv="0.5"/>
    <position name="RR_calf" joint="RR_calf_joint" kp="20" kv="0.5"/>
  </actuator>
</mujoco>
