<!--
  ANYbotics ANYmal C with a fixed arm (the paper's "ANYmal C with a fixed robotic arm, which adds about
  20 % of additional weight"), written for leggedrl. There is no public model of it (docs/robots.md
  section 5, robots/anymal_c_arm/SOURCE.txt), so it is anymal_c.xml (docs/robots.md section 4; see that
  file's header for every figure and approximation of the robot itself) plus a rigid payload.

  Written out in full rather than through <include file="anymal_c.xml"/>: MJCF include pastes a
  whole model at one place and cannot add a child to the included base body. Keep the two files'
  robot parts identical when changing one.

  Payload (docs/robots.md section 5): option A, +20 % of the WHOLE robot's mass = 10.43 kg (robot total
  62.56 kg), chosen over option B (+20 % of the base only, 5.27 kg) because the paper speaks of
  "20 % of additional weight" of the robot, and weight is what the legs carry. Placement is docs/robots.md's
  assumption (an arm folded on the top front of the base): a uniform solid box of half-size
  (0.15, 0.06, 0.08) centred at (0.15, 0, 0.17) in the base frame, its underside resting on the top
  face of the base (z = 0.09). Inertia about its centre (uniform box): ixx iyy izz =
  0.03476 0.10045 0.09071 kg m^2. It is a separate jointless child body "arm" (MuJoCo keeps it as a
  rigid part of the base; the merged base would be 36.80 kg at COM (0.0297, -0.0001, 0.0543)), so the
  base body itself is unchanged and legged_gym's +-5 kg base-mass randomization still acts on the
  base. Its collision box "arm" ends an episode on ground contact, like the base (docs/robots.md 5 advice).
  The whole-robot COM moves from (-0.009, 0, -0.063) to (0.017, 0, -0.024) relative to the base
  origin, forward and up; torque limits stay 80 N m.
-->
<mujoco model="anymal_c_arm">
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

      <!-- The fixed arm: a rigid 10.43 kg payload (option A of docs/robots.md 5), no joint. -->
      <body name="arm" pos="0.15 0 0.17">
        <inertial pos="0 0 0" mass="10.43" diaginertia="0.03476 0.10045 0.09071"/>
        <geom name="arm" type="box" size="0.15 0.06 0.08"/>
      </body>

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
