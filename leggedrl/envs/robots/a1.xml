<!--
  Unitree A1, written for leggedrl from the figures in docs/robots.md section 1
  (legged_gym's a1.urdf: masses, COMs, inertias, joint origins/axes/ranges, effort limits).

  Collision set (primitives only, legged_gym's choice; capsules instead of its boxes because
  capsule-plane and capsule-heightfield pairs are cheaper and have no edges to snag on steps):
    base   box    half (0.1335, 0.097, 0.057)          -> termination on contact
    thigh  capsule r 0.017, (0,0,0) .. (0,0,-0.2)      -> penalized contact
    calf   capsule r 0.010, (0,0,-0.02) .. (0,0,-0.18) -> penalized contact (stops short of the foot)
    foot   sphere  r 0.020 at (0,0,-0.2)               -> the only foot contact
  No hip collision: legged_gym comments it out too.

  Collision filtering: robot geoms are contype 2 / conaffinity 1 and the ground is contype 1 /
  conaffinity 2, so legs never collide with each other (legged_gym: self_collisions off) and only
  robot-ground pairs reach the narrowphase.

  Actuators are MuJoCo position servos; their kp/kd and force limits are overwritten at load time
  from the robot's YAML (conf/robot/a1.yaml), so gains live in one place.
-->
<mujoco model="a1">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <geom contype="2" conaffinity="1" condim="3" friction="1 0.005 0.0001" density="0"/>
    <joint type="hinge" armature="0" damping="0"/>
    <default class="hip">
      <joint axis="1 0 0" range="-0.8029 0.8029" actuatorfrcrange="-20 20"/>
    </default>
    <default class="thigh">
      <joint axis="0 1 0" range="-1.047 4.189" actuatorfrcrange="-55 55"/>
      <geom type="capsule" size="0.017" fromto="0 0 0 0 0 -0.2"/>
    </default>
    <default class="calf">
      <joint axis="0 1 0" range="-2.697 -0.9163" actuatorfrcrange="-55 55"/>
      <geom type="capsule" size="0.01" fromto="0 0 -0.02 0 0 -0.18"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.02" pos="0 0 -0.2"/>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0.42">
      <freejoint name="root"/>
      <inertial pos="0.012728 0.0021855 0.00051489" mass="4.714"
                fullinertia="0.01694 0.056679 0.064814 8.3874e-05 0.00059767 2.5133e-05"/>
      <geom name="base" type="box" size="0.1335 0.097 0.057"/>
      <site name="imu" pos="0 0 0"/>

      <body name="FL_hip" pos="0.183 0.047 0">
        <inertial pos="-0.003311 0.000635 3.1e-05" mass="0.696"
                  fullinertia="0.00046925 0.00080749 0.00055293 -9.409e-06 -3.42e-07 -4.66e-07"/>
        <joint name="FL_hip_joint" class="hip"/>
        <body name="FL_thigh" pos="0 0.08505 0">
          <inertial pos="-0.003237 -0.022327 -0.027326" mass="1.013"
                    fullinertia="0.0055291 0.0051393 0.0013678 4.825e-06 0.00034387 2.2448e-05"/>
          <joint name="FL_thigh_joint" class="thigh"/>
          <geom name="FL_thigh" class="thigh"/>
          <body name="FL_calf" pos="0 0 -0.2">
            <inertial pos="0.0047266 0 -0.13198" mass="0.226"
                      fullinertia="0.0033856 0.0034034 4.3851e-05 0 -0.00016743 0"/>
            <joint name="FL_calf_joint" class="calf"/>
            <geom name="FL_calf" class="calf"/>
            <geom name="FL_foot" class="foot"/>
          </body>
        </body>
      </body>

      <body name="FR_hip" pos="0.183 -0.047 0">
        <inertial pos="-0.003311 -0.000635 3.1e-05" mass="0.696"
                  fullinertia="0.00046925 0.00080749 0.00055293 9.409e-06 -3.42e-07 4.66e-07"/>
        <joint name="FR_hip_joint" class="hip"/>
        <body name="FR_thigh" pos="0 -0.08505 0">
          <inertial pos="-0.003237 0.022327 -0.027326" mass="1.013"
                    fullinertia="0.0055291 0.0051393 0.0013678 -4.825e-06 0.00034387 -2.2448e-05"/>
          <joint name="FR_thigh_joint" class="thigh"/>
          <geom name="FR_thigh" class="thigh"/>
          <body name="FR_calf" pos="0 0 -0.2">
            <inertial pos="0.0047266 0 -0.13198" mass="0.226"
                      fullinertia="0.0033856 0.0034034 4.3851e-05 0 -0.00016743 0"/>
            <joint name="FR_calf_joint" class="calf"/>
            <geom name="FR_calf" class="calf"/>
            <geom name="FR_foot" class="foot"/>
          </body>
        </body>
      </body>

      <body name="RL_hip" pos="-0.183 0.047 0">
        <inertial pos="0.003311 0.000635 3.1e-05" mass="0.696"
                  fullinertia="0.00046925 0.00080749 0.00055293 9.409e-06 3.42e-07 -4.66e-07"/>
        <joint name="RL_hip_joint" class="hip"/>
        <body name="RL_thigh" pos="0 0.08505 0">
          <inertial pos="-0.003237 -0.022327 -0.027326" mass="1.013"
                    fullinertia="0.0055291 0.0051393 0.0013678 4.825e-06 0.00034387 2.2448e-05"/>
          <joint name="RL_thigh_joint" class="thigh"/>
          <geom name="RL_thigh" class="thigh"/>
          <body name="RL_calf" pos="0 0 -0.2">
            <inertial pos="0.0047266 0 -0.13198" mass="0.226"
                      fullinertia="0.0033856 0.0034034 4.3851e-05 0 -0.00016743 0"/>
            <joint name="RL_calf_joint" class="calf"/>
            <geom name="RL_calf" class="calf"/>
            <geom name="RL_foot" class="foot"/>
          </body>
        </body>
      </body>

      <body name="RR_hip" pos="-0.183 -0.047 0">
        <inertial pos="0.003311 -0.000635 3.1e-05" mass="0.696"
                  fullinertia="0.00046925 0.00080749 0.00055293 -9.409e-06 3.42e-07 4.66e-07"/>
        <joint name="RR_hip_joint" class="hip"/>
        <body name="RR_thigh" pos="0 -0.08505 0">
          <inertial pos="-0.003237 0.022327 -0.027326" mass="1.013"
                    fullinertia="0.0055291 0.0051393 0.0013678 -4.825e-06 0.00034387 -2.2448e-05"/>
          <joint name="RR_thigh_joint" class="thigh"/>
          <geom name="RR_thigh" class="thigh"/>
          <body name="RR_calf" pos="0 0 -0.2">
            <inertial pos="0.0047266 0 -0.13198" mass="0.226"
                      fullinertia="0.0033856 0.0034034 4.3851e-05 0 -0.00016743 0"/>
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
