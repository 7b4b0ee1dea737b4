<!--
  ANYbotics ANYmal C, written for leggedrl from the figures in docs/robots.md
  section 4 (legged_gym's anymal_c.urdf, whose masses and kinematics equal ANYbotics'
  anymal_c_simple_description). The URDF's rotated drive/structure frames are collapsed into
  "aligned" body frames (docs/robots.md 0 and 4.1): every body frame is parallel to the base at q = 0,
  every HAA axis is +x and every HFE/KFE axis is +y, so legged_gym's default angles apply as written
  and no body needs a quat. Inertials: docs/robots.md 4.1 (fixed links merged; base 26.373 kg including
  battery, HAA drives, shells, sensors; total 52.135 kg). Not menagerie's base inertial, which docs/robots.md
  4.2 shows to be a copy of its ANYmal B base (44.97 kg total).

  Joint ranges: legged_gym's copy has none; these are the ANYbotics ones (docs/robots.md 4.1 notes):
  LF/LH HAA [-0.72, 0.49], RF/RH HAA [-0.49, 0.72], HFE/KFE +-9.42 (effectively free).
  Torque limit 80 N m on every joint (URDF effort). The ANYdrive is series-elastic; legged_gym uses
  an LSTM actuator network for it (conf/robot/anymal_c.yaml: actuator lstm) and PD 80 / 2 otherwise.

  Joint (and body) order LF, LH, RF, RH: alphabetical, the order Isaac Gym gives legged_gym's DOFs
  (it gives the A1 FL, FR, RL, RR too, see a1.yaml).

  Collision set (primitives only; approximations marked *; +- on x: + front / - hind legs, on y:
  + left / - right legs):
    base    * box half (0.5245, 0.07, 0.09) + two x-axis capsules r 0.09 at y = +-0.07 reaching
              x = +-0.5245 (docs/robots.md 4.4's envelope of the ANYbotics base + face shapes; legged_gym
              has one capsule r 0.1, half-len 0.375)                        -> termination
    THIGH   * beam capsule r 0.035 from the HFE (0, +-0.03, 0) to the KFE height (0, +-0.03, -0.285)
              (the ANYbotics beam box, half (0.0375, 0.03, 0.1413), as a capsule) -> penalized
            KNEE: KFE drive capsule r 0.06, half-len 0.04 along y at (0, +-0.0303, -0.285)
              (legged_gym's cylinder, simulated as a capsule like Isaac Gym does) -> penalized
    SHANK   * tube capsule r 0.0175 along z at (+-0.08795, +-0.01305), z -0.03 .. -0.2855, i.e. on
              the foot axis (legged_gym puts it at x +-0.1) and stopping where the foot sphere
              begins                                                          -> penalized
    FOOT    sphere r 0.03 at (+-0.08795, +-0.01305, -0.31547)                 -> the only foot contact
  * No HIP shapes (HFE drive) and no thigh-top / shank-top shapes, as in legged_gym. No lidar cage.

  Collision filtering: robot geoms are contype 2 / conaffinity 1 and the ground is contype 1 /
  conaffinity 2, so legs never collide with each other or the base (legged_gym rough: self
  collisions off) and only robot-ground pairs reach the narrowphase. Joint damping, friction and
  armature are 0 (legged_gym models none).

  Actuators are MuJoCo position servos; their kp/kd are overwritten at load time from the robot's YAML,
  force limits come from the joints' actuatorfrcrange.
-->
<mujoco model="anymal_c">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <geom contype="2" conaffinity="1" condim="3" friction="1 0.005 0.0001" density="0"/>
    <joint type="hinge" armature="0" damping="0" actuatorfrcrange="-80 80"/>
    <default class="HAA_left">
      <joint axis="1 0 0" range="-0.72 0.49"/>
    </default>
    <default class="HAA_right">
      <joint axis="1 0 0" range="-0.49 0.72"/>
    </default>
    <default class="HFE">
      <joint axis="0 1 0" range="-9.42 9.42"/>
    </default>
    <default class="KFE">
      <joint axis="0 1 0" range="-9.42 9.42"/>
    </default>
    <default class="thigh">
      <geom type="capsule" size="0.035"/>
    </default>
    <default class="knee">
      <geom type="capsule" size="0.06"/>
    </default>
    <default class="shank">
      <geom type="capsule" size="0.0175"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.03"/>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0.6">
      <freejoint name="root"/>
      <inertial pos="-0.017794 -0.00017817 0.0085043" mass="26.373"
                fullinertia="0.21671 1.7852 1.8337 0.0092238 0.058933 -0.00016378"/>
      <geom name="base" type="box" size="0.5245 0.07 0.09"/>
      <geom name="base_left" type="capsule" size="0.09" fromto="-0.4345 0.07 0 0.4345 0.07 0"/>
      <geom name="base_right" type="capsule" size="0.09" fromto="-0.4345 -0.07 0 0.4345 -0.07 0"/>
      <site name="imu" pos="0 0 0"/>

      <body name="LF_HIP" pos="0.2999 0.104 0">
        <inertial pos="0.056661 0.017394 -0.00046084" mass="2.781"
                  fullinertia="0.0032955 0.0049383 0.005833 -4.4535e-05 -9.7913e-05 0.00013581"/>
        <joint name="LF_HAA" class="HAA_left"/>
        <body name="LF_THIGH" pos="0.0599 0.08381 0">
          <inertial pos="-4.65e-05 0.030815 -0.2457" mass="3.071"
                    fullinertia="0.029904 0.029564 0.0048611 -4.4292e-05 -9.448e-05 0.0041424"/>
          <joint name="LF_HFE" class="HFE"/>
          <geom name="LF_THIGH" class="thigh" fromto="0 0.03 0 0 0.03 -0.285"/>
          <geom name="LF_KNEE" class="knee" fromto="0 -0.0097 -0.285 0 0.0703 -0.285"/>
          <body name="LF_SHANK" pos="0 0.1003 -0.285">
            <inertial pos="0.061253 0.005462 -0.08066" mass="0.58842"
                      fullinertia="0.0088104 0.010161 0.0015498 5.3571e-05 0.0018194 -2.266e-05"/>
            <joint name="LF_KFE" class="KFE"/>
            <geom name="LF_SHANK" class="shank" fromto="0.08795 0.01305 -0.03 0.08795 0.01305 -0.2855"/>
            <geom name="LF_FOOT" class="foot" pos="0.08795 0.01305 -0.31547"/>
          </body>
        </body>
      </body>

      <body name="LH_HIP" pos="-0.2999 0.104 0">
        <inertial pos="-0.056763 0.017394 -0.00046084" mass="2.781"
                  fullinertia="0.0032955 0.0049401 0.0058348 -4.503e-05 -0.0001 0.00013581"/>
        <joint name="LH_HAA" class="HAA_left"/>
        <body name="LH_THIGH" pos="-0.0599 0.08381 0">
          <inertial pos="-4.65e-05 0.030815 -0.2457" mass="3.071"
                    fullinertia="0.029904 0.029564 0.0048611 -4.4396e-05 -0.00011479 0.0041424"/>
          <joint name="LH_HFE" class="HFE"/>
          <geom name="LH_THIGH" class="thigh" fromto="0 0.03 0 0 0.03 -0.285"/>
          <geom name="LH_KNEE" class="knee" fromto="0 -0.0097 -0.285 0 0.0703 -0.285"/>
          <body name="LH_SHANK" pos="0 0.1003 -0.285">
            <inertial pos="-0.061253 0.005462 -0.08066" mass="0.58842"
                      fullinertia="0.0088104 0.010161 0.0015498 -5.3571e-05 -0.0018194 -2.266e-05"/>
            <joint name="LH_KFE" class="KFE"/>
            <geom name="LH_SHANK" class="shank" fromto="-0.08795 0.01305 -0.03 -0.08795 0.01305 -0.2855"/>
            <geom name="LH_FOOT" class="foot" pos="-0.08795 0.01305 -0.31547"/>
          </body>
        </body>
      </body>

      <body name="RF_HIP" pos="0.2999 -0.104 0">
        <inertial pos="0.056763 -0.017394 -0.00046084" mass="2.781"
                  fullinertia="0.0032955 0.0049401 0.0058348 -4.503e-05 0.0001 -0.00013581"/>
        <joint name="RF_HAA" class="HAA_right"/>
        <body name="RF_THIGH" pos="0.0599 -0.08381 0">
          <inertial pos="4.65e-05 -0.030815 -0.2457" mass="3.071"
                    fullinertia="0.029904 0.029564 0.0048611 -4.4396e-05 0.00011479 -0.0041424"/>
          <joint name="RF_HFE" class="HFE"/>
          <geom name="RF_THIGH" class="thigh" fromto="0 -0.03 0 0 -0.03 -0.285"/>
          <geom name="RF_KNEE" class="knee" fromto="0 0.0097 -0.285 0 -0.0703 -0.285"/>
          <body name="RF_SHANK" pos="0 -0.1003 -0.285">
            <inertial pos="0.061253 -0.005462 -0.08066" mass="0.58842"
                      fullinertia="0.0088104 0.010161 0.0015498 -5.3571e-05 0.0018194 2.266e-05"/>
            <joint name="RF_KFE" class="KFE"/>
            <geom name="RF_SHANK" class="shank" fromto="0.08795 -0.01305 -0.03 0.08795 -0.01305 -0.2855"/>
            <geom name="RF_FOOT" class="foot" pos="0.08795 -0.01305 -0.31547"/>
          </body>
        </body>
      </body>

      <body name="RH_HIP" pos="-0.2999 -0.104 0">
        <inertial pos="-0.056661 -0.017394 -0.00046084" mass="2.781"
                  fullinertia="0.0032955 0.0049383 0.005833 -4.4535e-05 9.7913e-05 -0.00013581"/>
        <joint name="RH_HAA" class="HAA_right"/>
        <body name="RH_THIGH" pos="-0.0599 -0.08381 0">
          <inertial pos="4.65e-05 -0.030815 -0.2457" mass="3.071"
                    fullinertia="0.029904 0.029564 0.0048611 -4.4292e-05 9.448e-05 -0.0041424"/>
          <joint name="RH_HFE" class="HFE"/>
          <geom name="RH_THIGH" class="thigh" fromto="0 -0.03 0 0 -0.03 -0.285"/>
          <geom name="RH_KNEE" class="knee" fromto="0 0.0097 -0.285 0 -0.0703 -0.285"/>
          <body name="RH_SHANK" pos="0 -0.1003 -0.285">
            <inertial pos="-0.061253 -0.005462 -0.08066" mass="0.58842"
                      fullinertia="0.0088104 0.010161 0.0015498 5.3571e-05 -0.0018194 2.266e-05"/>
            <joint name="RH_KFE" class="KFE"/>
            <geom name="RH_SHANK" class="shank" fromto="-0.08795 -0.01305 -0.03 -0.08795 -0.01305 -0.2855"/>
            <geom name="RH_FOOT" class="foot" pos="-0.08795 -0.01305 -0.31547"/>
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
