<!--
  ANYbotics ANYmal B, written for leggedrl from the figures in docs/robots.md
  section 3.1 (legged_gym's anymal_b.urdf: masses, COMs, inertias, joint origins/axes, effort limits;
  its frames are already parallel to the base). Inertials with the fixed links merged as docs/robots.md 3.1
  does: the shank body carries the ADAPTER foot tube (0.140 kg) and the FOOT (0.05 kg in the
  legged_gym copy). Total 30.62 kg. Not menagerie's inertials (33.33 kg, docs/robots.md 3.1: untraceable).

  Joint ranges +-9.42 rad (URDF; effectively unlimited). Torque limit 80 N m on every joint (URDF
  effort). legged_gym's ANYmal B inherits everything from ANYmal C rough, including the ANYdrive
  actuator network (conf/robot/anymal_b.yaml: actuator lstm).

  Joint (and body) order LF, LH, RF, RH: alphabetical, the order Isaac Gym gives legged_gym's DOFs
  (as for anymal_c.xml).

  Collision set (primitives only; approximations marked *; +- on x: + front / - hind legs; the
  shank offsets in y point inwards: -0.02 on left legs, +0.02 on right legs):
    base    box half (0.2655, 0.135, 0.12) at (0, 0, 0.08) (legged_gym's)      -> termination
    THIGH   * beam capsule r 0.03 from (0, +-0.017, 0) to (0, +-0.053, -0.249): the axis of the
              ANYbotics thigh box (half (0.04, 0.02, 0.125), tilted 0.145 rad about x)  -> penalized
            KNEE: KFE drive capsule r 0.06, half-len 0.06 along y at (0, +-0.069, -0.25)
              (legged_gym's cylinder, simulated as a capsule like Isaac Gym does)   -> penalized
    SHANK   * adapter capsule r 0.015 along z at (+-0.1, -+0.02), z -0.0356 .. -0.267: legged_gym's
              cylinder (centre z -0.1606, half-len 0.125) stopped where the foot sphere begins,
              so the sphere is the only foot contact                               -> penalized
    FOOT    sphere r 0.031 at (+-0.1, -+0.02, -0.298)                             -> foot contact
  * No HIP / HAA-drive / belly shapes (ANYbotics has them; legged_gym does not).

  Collision filtering: robot geoms are contype 2 / conaffinity 1 and the ground is contype 1 /
  conaffinity 2, so legs never collide with each other or the base (legged_gym: self collisions
  off) and only robot-ground pairs reach the narrowphase. Joint damping, friction and armature are 0.

  Actuators are MuJoCo position servos; their kp/kd are overwritten at load time from the robot's YAML,
  force limits come from the joints' actuatorfrcrange.
-->
<mujoco model="anymal_b">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <geom contype="2" conaffinity="1" condim="3" friction="1 0.005 0.0001" density="0"/>
    <joint type="hinge" armature="0" damping="0" range="-9.42 9.42" actuatorfrcrange="-80 80"/>
    <default class="HAA">
      <joint axis="1 0 0"/>
    </default>
    <default class="HFE">
      <joint axis="0 1 0"/>
    </default>
    <default class="KFE">
      <joint axis="0 1 0"/>
    </default>
    <default class="thigh">
      <geom type="capsule" size="0.03"/>
    </default>
    <default class="knee">
      <geom type="capsule" size="0.06"/>
    </default>
    <default class="shank">
      <geom type="capsule" size="0.015"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.031"/>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0.6">
      <freejoint name="root"/>
      <inertial pos="-0.0019606 -0.0014132 0.050207" mass="16.794"
                fullinertia="0.21739 0.63943 0.62414 -0.0013287 -0.002282 -0.0013808"/>
      <geom name="base" type="box" size="0.2655 0.135 0.12" pos="0 0 0.08"/>
      <site name="imu" pos="0 0 0"/>

      <body name="LF_HIP" pos="0.277 0.116 0">
        <inertial pos="0.064516 -0.0037871 -0.00015218" mass="1.4246"
                  fullinertia="0.0024302 0.0023026 0.0019807 -1.5302e-05 -2.1819e-05 2.6473e-05"/>
        <joint name="LF_HAA" class="HAA"/>
        <body name="LF_THIGH" pos="0.0635 0.041 0">
          <inertial pos="-0.003898 0.054227 -0.21458" mass="1.635"
                    fullinertia="0.012037 0.012064 0.0024942 6.7621e-05 0.00028781 -0.0014061"/>
          <joint name="LF_HFE" class="HFE"/>
          <geom name="LF_THIGH" class="thigh" fromto="0 0.017 0 0 0.053 -0.249"/>
          <geom name="LF_KNEE" class="knee" fromto="0 0.009 -0.25 0 0.129 -0.25"/>
          <body name="LF_SHANK" pos="0 0.109 -0.25">
            <inertial pos="0.063926 -0.011979 -0.12322" mass="0.39738"
                      fullinertia="0.009609 0.010526 0.0011059 4.8516e-05 0.0017961 -0.00040324"/>
            <joint name="LF_KFE" class="KFE"/>
            <geom name="LF_SHANK" class="shank" fromto="0.1 -0.02 -0.0356 0.1 -0.02 -0.267"/>
            <geom name="LF_FOOT" class="foot" pos="0.1 -0.02 -0.298"/>
          </body>
        </body>
      </body>

      <body name="LH_HIP" pos="-0.277 0.116 0">
        <inertial pos="-0.064516 -0.0037871 -0.00015218" mass="1.4246"
                  fullinertia="0.0024302 0.0023026 0.0019807 1.5302e-05 2.1819e-05 2.6473e-05"/>
        <joint name="LH_HAA" class="HAA"/>
        <body name="LH_THIGH" pos="-0.0635 0.041 0">
          <inertial pos="0.003898 0.054227 -0.21458" mass="1.635"
                    fullinertia="0.012037 0.012064 0.0024942 -6.7621e-05 -0.00028781 -0.0014061"/>
          <joint name="LH_HFE" class="HFE"/>
          <geom name="LH_THIGH" class="thigh" fromto="0 0.017 0 0 0.053 -0.249"/>
          <geom name="LH_KNEE" class="knee" fromto="0 0.009 -0.25 0 0.129 -0.25"/>
          <body name="LH_SHANK" pos="0 0.109 -0.25">
            <inertial pos="-0.063926 -0.011979 -0.12322" mass="0.39738"
                      fullinertia="0.009609 0.010526 0.0011059 -4.9042e-05 -0.0017825 -0.00040324"/>
            <joint name="LH_KFE" class="KFE"/>
            <geom name="LH_SHANK" class="shank" fromto="-0.1 -0.02 -0.0356 -0.1 -0.02 -0.267"/>
            <geom name="LH_FOOT" class="foot" pos="-0.1 -0.02 -0.298"/>
          </body>
        </body>
      </body>

      <body name="RF_HIP" pos="0.277 -0.116 0">
        <inertial pos="0.064516 0.0037871 -0.00015218" mass="1.4246"
                  fullinertia="0.0024302 0.0023026 0.0019807 1.5302e-05 -2.1819e-05 -2.6473e-05"/>
        <joint name="RF_HAA" class="HAA"/>
        <body name="RF_THIGH" pos="0.0635 -0.041 0">
          <inertial pos="-0.003898 -0.054227 -0.21458" mass="1.635"
                    fullinertia="0.012037 0.012064 0.0024942 -6.7621e-05 0.00028781 0.0014061"/>
          <joint name="RF_HFE" class="HFE"/>
          <geom name="RF_THIGH" class="thigh" fromto="0 -0.017 0 0 -0.053 -0.249"/>
          <geom name="RF_KNEE" class="knee" fromto="0 -0.009 -0.25 0 -0.129 -0.25"/>
          <body name="RF_SHANK" pos="0 -0.109 -0.25">
            <inertial pos="0.063926 0.011979 -0.12322" mass="0.39738"
                      fullinertia="0.009609 0.010526 0.0011059 -4.9042e-05 0.0017961 0.00038961"/>
            <joint name="RF_KFE" class="KFE"/>
            <geom name="RF_SHANK" class="shank" fromto="0.1 0.02 -0.0356 0.1 0.02 -0.267"/>
            <geom name="RF_FOOT" class="foot" pos="0.1 0.02 -0.298"/>
          </body>
        </body>
      </body>

      <body name="RH_HIP" pos="-0.277 -0.116 0">
        <inertial pos="-0.064516 0.0037871 -0.00015218" mass="1.4246"
                  fullinertia="0.0024302 0.0023026 0.0019807 -1.5302e-05 2.1819e-05 -2.6473e-05"/>
        <joint name="RH_HAA" class="HAA"/>
        <body name="RH_THIGH" pos="-0.0635 -0.041 0">
          <inertial pos="0.003898 -0.054227 -0.21458" mass="1.635"
                    fullinertia="0.012037 0.012064 0.0024942 6.7621e-05 -0.00028781 0.0014061"/>
          <joint name="RH_HFE" class="HFE"/>
          <geom name="RH_THIGH" class="thigh" fromto="0 -0.017 0 0 -0.053 -0.249"/>
          <geom name="RH_KNEE" class="knee" fromto="0 -0.009 -0.25 0 -0.129 -0.25"/>
          <body name="RH_SHANK" pos="0 -0.109 -0.25">
            <inertial pos="-0.063926 0.011979 -0.12322" mass="0.39738"
                      fullinertia="0.009609 0.010526 0.0011059 4.8516e-05 -0.0017825 0.00038961"/>
            <joint name="RH_KFE" class="KFE"/>
            <geom name="RH_SHANK" class="shank" fromto="-0.1 0.02 -0.0356 -0.1 0.02 -0.267"/>
            <geom name="RH_FOOT" class="foot" pos="-0.1 0.02 -0.298"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="LF_HAA" joint="LF_HAA" kp="80" kv="2"/>
    <position name="LF_HFE" joint="LF_HFE" kp="80" kv="2"/>
    <position name="LF_KFE" joint="LF_KFE" kp="80" kv="2"/>
    <position name="LH_HAA" joint="LH_HAA" kp="80" kv="2"/>
    <position name="LH_HFE" joint="LH_HFE" kp="80" kv="2"/>
    <position name="LH_KFE" joint="LH_KFE" kp="80" kv="2"/>
    <position name="RF_HAA" joint="RF_HAA" kp="80" kv="2"/>
    <position name="RF_HFE" joint="RF_HFE" kp="80" kv="2"/>
    <position name="RF_KFE" joint="RF_KFE" kp="80" kv="2"/>
    <position name="RH_HAA" joint="RH_HAA" kp="80" kv="2"/>
    <position name="RH_HFE" joint="RH_HFE" kp="80" kv="2"/>
    <position name="RH_KFE" joint="RH_KFE" kp="80" kv="2"/>
  </actuator>
</mujoco>
