<!--
  Agility Robotics Cassie, written for leggedrl from the figures in docs/robots.md
  section 6: kinematics, masses, COMs, ranges and effort limits of legged_gym's cassie.urdf (6.2),
  inertia tensors of Agility's model as given in menagerie (6.3), see "Inertials" below.

  Mechanism: legged_gym's 12-joint OPEN CHAIN, not the real closed linkage. Per leg: hip_abduction
  (+x), hip_rotation (+z), hip_flexion, thigh_joint (= knee), ankle_joint (= tarsus), toe_joint, the
  last four about -y, all 12 driven by the PD law. Reasons:
    * fidelity to the paper: legged_gym trains exactly this model (docs/robots.md 6.1): no knee / heel
      springs, no achilles or plantar rods, a PD-driven tarsus, and the knee-to-shin offset dropped
      (the leg is shorter: it stands at ~0.855 m against 1.006 m for the real geometry);
    * training speed: the real linkage needs 4 `connect` equalities, a ball joint and 10 more DOFs
      (nv 32 instead of 18), stiff springs (1250-1500 N m/rad) and menagerie's 0.5 ms timestep;
      the open chain runs at legged_gym's 5 ms with no equality rows in the solver.
  If the real mechanism is ever wanted, docs/robots.md 6.1 gives the linkage fit
  tarsus = 0.2368 - 0.9885 * knee (a JOINT equality) as the cheapest step towards it.

  Body frames are docs/robots.md's "aligned" frames (same origins as the URDF links, axes parallel to the
  pelvis at q = 0), so no body needs a quat and legged_gym's joint angles apply unchanged.

  Inertials: masses and COMs are legged_gym's (docs/robots.md 6.2; the pelvis includes the 0.1 kg `base`
  link; total 30.47 kg, against 33.31 kg for the full robot with its rods, knee and springs). The
  inertia TENSORS are not legged_gym's: docs/robots.md 6.2 shows that the URDF ones are Agility's tensors
  shifted to the link origins with the products of inertia sign-flipped (the toe's izz looks like a
  typo as well), so this file uses Agility's tensors about the COM from menagerie (6.3), expressed
  in the aligned frames (menagerie evaluated at q = 0, where its body frames match legged_gym's;
  the COMs agree to within 1 mm, which checks that correspondence). Pelvis tensor: menagerie's pelvis.

  Armature (reflected rotor inertia, Agility's figures, docs/robots.md 6.3): hip roll / yaw 0.038125, hip
  pitch / knee 0.09344, toe 0.01225 kg m^2; the ankle (tarsus) 0, as it has no motor on the real robot.
  legged_gym sets armature 0, but its URDF's wrong toe inertia (0.0104 kg m^2 about the toe axis)
  plays the same role there. Without it the 0.15 kg toe (0.00045 kg m^2 about its axis) under
  kd = 1 makes the explicitly integrated PD unstable at dt = 5 ms (kd dt / I = 11 > 2; checked with
  the Euler integrator: joint speeds of ~660 rad/s within 2 s, against 6 rad/s with the armature).

  Standing: with legged_gym's gains (conf/robot/cassie.yaml) this robot does NOT stand on its PD
  servos alone, in legged_gym either (same kinematics, masses and gains): leaning about the toe
  joints needs 2 kp_toe > m g h = 30.5 kg * 9.81 * 0.71 m = 210 N m/rad, and kp_toe is 40; the
  ankle (kp 200) sags ~0.2 rad and carries the COM past the front of the 0.125 m toes. It tips over
  in ~1 s unless a policy balances it (tests/test_robots.py keeps this as a strict xfail). At
  legged_gym's default pose the toe capsule is also tilted about 3 deg toe-up (toe_joint -1.57; -1.62
  would be flat), so the robot first stands on its heels.

  Collision set (primitives only; legged_gym's set, docs/robots.md 6.5):
    pelvis  sphere r 0.25 at the pelvis origin                                    -> termination
    toes    capsule r 0.02, half-len 0.0625, centred at (0.03, 0, -0.03) in the toe frame along
            (-0.66, 0, -0.751) (legged_gym's cylinder, simulated as a capsule like Isaac Gym does;
            the axis's 0.0008 y component is dropped)                              -> foot contact
  No leg collision shapes: like legged_gym (which penalizes no Cassie bodies), the legs pass through
  the ground; only the toes touch it. Menagerie's leg capsules (docs/robots.md 6.5) fit these frames if ever
  needed. The legs do get visual capsules (class "visual": contype/conaffinity 0, density 0), so that
  videos show them; they collide with nothing and add no mass.

  Collision filtering: robot geoms are contype 2 / conaffinity 1 and the ground is contype 1 /
  conaffinity 2 (legged_gym: self collisions off). Joint damping and friction are 0.

  Actuators are MuJoCo position servos; their kp/kd are overwritten at load time from the robot's YAML
  (conf/robot/cassie.yaml), force limits come from the joints' actuatorfrcrange.
-->
<mujoco model="cassie">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <geom contype="2" conaffinity="1" condim="3" friction="1 0.005 0.0001" density="0"/>
    <joint type="hinge" armature="0" damping="0"/>
    <default class="hip_abduction">
      <joint axis="1 0 0" actuatorfrcrange="-112 112" armature="0.038125"/>
    </default>
    <default class="hip_rotation">
      <joint axis="0 0 1" range="-0.3927 0.3927" actuatorfrcrange="-112 112" armature="0.038125"/>
    </default>
    <default class="hip_flexion">
      <joint axis="0 -1 0" range="-0.8727 1.396" actuatorfrcrange="-195 195" armature="0.09344"/>
    </default>
    <default class="thigh_joint">
      <joint axis="0 -1 0" range="-2.862 -0.6458" actuatorfrcrange="-195 195" armature="0.09344"/>
    </default>
    <default class="ankle_joint">
      <joint axis="0 -1 0" range="0.6458 2.862" actuatorfrcrange="-195 195"/>
    </default>
    <default class="toe_joint">
      <joint axis="0 -1 0" range="-2.443 -0.5236" actuatorfrcrange="-45 45" armature="0.01225"/>
    </default>
    <default class="visual">
      <geom type="capsule" size="0.025" contype="0" conaffinity="0" group="1"/>
    </default>
    <default class="toe">
      <geom type="capsule" size="0.02" fromto="-0.01125 0 -0.07694 0.07125 0 0.01694"/>
    </default>
  </default>

  <worldbody>
    <body name="pelvis" pos="0 0 1.0">
      <freejoint name="root"/>
      <inertial pos="0.051002 0 0.027633" mass="10.43"
                fullinertia="0.085821 0.049222 0.08626 1.276e-05 -0.00016022 -0.000414"/>
      <geom name="pelvis" type="sphere" size="0.25"/>
      <site name="imu" pos="0.03155 0 -0.07996"/>

      <body name="left_pelvis_rotation" pos="-0.049 0.135 0">
        <inertial pos="0.0257 0.0001 0.0179" mass="1.82"
                  fullinertia="0.002135 0.003793 0.003431 3.99e-06 0.00084 6.65e-07"/>
        <joint name="hip_abduction_left" class="hip_abduction" range="-0.2618 0.3927"/>
        <geom class="visual" fromto="0 0 0 0 0 -0.09"/>
        <body name="left_hip" pos="0 0 -0.09">
          <inertial pos="0 0 0.0557" mass="1.17"
                    fullinertia="0.002443 0.002803 0.000842 -4e-08 2.462e-07 -2.71e-08"/>
          <joint name="hip_rotation_left" class="hip_rotation"/>
          <body name="left_thigh" pos="0 0 0">
            <inertial pos="0.0001 0.0358 -0.0598" mass="5.52"
                      fullinertia="0.029714 0.030257 0.010898 -9.17e-06 0.0002669 -5.721e-05"/>
            <joint name="hip_flexion_left" class="hip_flexion"/>
            <geom class="visual" fromto="0 0 0 0 -0.0045 -0.12"/>
            <body name="left_shin" pos="0 -0.0045 -0.12">
              <inertial pos="0.0012 -0.0002 -0.1834" mass="0.577"
                        fullinertia="0.014728 0.014707 0.00035939 1.2e-07 0.00020981 2.266e-05"/>
              <joint name="thigh_joint_left" class="thigh_joint"/>
              <geom class="visual" fromto="0 0 0 0.02 0 -0.4348"/>
              <body name="left_tarsus" pos="0.02 0 -0.4348">
                <inertial pos="-0.0306 0.0013 -0.1105" mass="0.782"
                          fullinertia="0.013595 0.013674 0.00039238 4.82e-06 -0.000236505 -4.987e-05"/>
                <joint name="ankle_joint_left" class="ankle_joint"/>
                <geom class="visual" fromto="0 0 0 -0.04 0 -0.408"/>
                <body name="left_toe" pos="-0.04 0 -0.408">
                  <inertial pos="0.0275 0.0001 -0.0047" mass="0.15"
                            fullinertia="0.00016793 0.00033261 0.00017388 4e-07 -0.00011814 1.36e-06"/>
                  <joint name="toe_joint_left" class="toe_joint"/>
                  <geom name="left_toe" class="toe"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="right_pelvis_rotation" pos="-0.049 -0.135 0">
        <inertial pos="0.0257 -0.0001 0.0179" mass="1.82"
                  fullinertia="0.002135 0.003793 0.003431 -3.99e-06 0.00084 -6.65e-07"/>
        <joint name="hip_abduction_right" class="hip_abduction" range="-0.3927 0.2618"/>
        <geom class="visual" fromto="0 0 0 0 0 -0.09"/>
        <body name="right_hip" pos="0 0 -0.09">
          <inertial pos="0 0 0.0557" mass="1.17"
                    fullinertia="0.002443 0.002803 0.000842 4e-08 2.462e-07 2.71e-08"/>
          <joint name="hip_rotation_right" class="hip_rotation"/>
          <body name="right_thigh" pos="0 0 0">
            <inertial pos="0.0001 -0.0358 -0.0598" mass="5.52"
                      fullinertia="0.029714 0.030257 0.010898 9.17e-06 0.0002669 5.721e-05"/>
            <joint name="hip_flexion_right" class="hip_flexion"/>
            <geom class="visual" fromto="0 0 0 0 0.0045 -0.12"/>
            <body name="right_shin" pos="0 0.0045 -0.12">
              <inertial pos="0.0012 0.0002 -0.1834" mass="0.577"
                        fullinertia="0.014728 0.014707 0.00035939 -1.2e-07 0.00020981 -2.266e-05"/>
              <joint name="thigh_joint_right" class="thigh_joint"/>
              <geom class="visual" fromto="0 0 0 0.02 0 -0.4348"/>
              <body name="right_tarsus" pos="0.02 0 -0.4348">
                <inertial pos="-0.0306 -0.0013 -0.1105" mass="0.782"
                          fullinertia="0.013595 0.013674 0.00039238 -4.82e-06 -0.000236505 4.987e-05"/>
                <joint name="ankle_joint_right" class="ankle_joint"/>
                <geom class="visual" fromto="0 0 0 -0.04 0 -0.408"/>
                <body name="right_toe" pos="-0.04 0 -0.408">
                  <inertial pos="0.0275 -0.0001 -0.0047" mass="0.15"
                            fullinertia="0.00016793 0.00033261 0.00017388 -4e-07 -0.00011814 -1.36e-06"/>
                  <joint name="toe_joint_right" class="toe_joint"/>
                  <geom name="right_toe" class="toe"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="hip_abduction_left" joint="hip_abduction_left" kp="100" kv="3"/>
    <position name="hip_rotation_left" joint="hip_rotation_left" kp="100" kv="3"/>
    <position name="hip_flexion_left" joint="hip_flexion_left" kp="200" kv="6"/>
    <position name="thigh_joint_left" joint="thigh_joint_left" kp="200" kv="6"/>
    <position name="ankle_joint_left" joint="ankle_joint_left" kp="200" kv="6"/>
    <position name="toe_joint_left" joint="toe_joint_left" kp="40" kv="1"/>
    <position name="hip_abduction_right" joint="hip_abduction_right" kp="100" kv="3"/>
    <position name="hip_rotation_right" joint="hip_rotation_right" kp="100" kv="3"/>
    <position name="hip_flexion_right" joint="hip_flexion_right" kp="200" kv="6"/>
    <position name="thigh_joint_right" joint="thigh_joint_right" kp="200" kv="6"/>
    <position name="ankle_joint_right" joint="ankle_joint_right" kp="200" kv="6"/>
    <position name="toe_joint_right" joint="toe_joint_right" kp="40" kv="1"/>
  </actuator>
</mujoco>
