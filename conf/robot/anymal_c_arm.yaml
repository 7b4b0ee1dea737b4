# @package robot
# ANYmal C with a fixed arm (a rigid 10.43 kg payload on the base, see anymal_c_arm.xml): the paper
# retrains it "without any modifications to the rewards or algorithm hyper-parameters", so these are
# ANYmal C's settings, legged_gym's anymal_c_rough_config.py
# (docs/parity.md section 2; docs/robots.md section 4.3).
# A robot is this file plus its MJCF; everything robot-specific lives here.
name: anymal_c_arm
mjcf: anymal_c_arm.xml       # in leggedrl/envs/robots/
init_height: 0.6             # spawn height of the base [m] (stands at ~0.55)
# joint name -> default angle [rad]; the order of this mapping is the action/observation order
default_joint_angles:
  LF_HAA: 0.0
  LF_HFE: 0.4
  LF_KFE: -0.8
  LH_HAA: 0.0
  LH_HFE: -0.4
  LH_KFE: 0.8
  RF_HAA: 0.0
  RF_HFE: 0.4
  RF_KFE: -0.8
  RH_HAA: 0.0
  RH_HFE: -0.4
  RH_KFE: 0.8
# PD gains matched by substring of the joint name (legged_gym rule); every joint must match one key.
# With the actuator network these are unused (legged_gym: use_actuator_network=True ignores kp/kd).
stiffness: {HAA: 80.0, HFE: 80.0, KFE: 80.0}   # [N m / rad]
damping: {HAA: 2.0, HFE: 2.0, KFE: 2.0}        # [N m s / rad]
torque_limits: null          # [N m] null: each joint's MJCF actuatorfrcrange; or a number, or a mapping by
                             # substring like the gains: every drive's torque bound (legged_gym clips PD only)
action_scale: 0.5
actuator:                    # actuator network of the series-elastic ANYdrive
  _target_: leggedrl.envs.actuators.LSTMNet
  file: anymal_sea_lstm.pt     # in leggedrl/envs/actuators/
# geoms whose contact forces are read (names in the MJCF)
foot_geoms: [LF_FOOT, LH_FOOT, RF_FOOT, RH_FOOT]
penalized_geoms: [LF_THIGH, LH_THIGH, RF_THIGH, RH_THIGH, LF_KNEE, LH_KNEE, RF_KNEE, RH_KNEE,
                  LF_SHANK, LH_SHANK, RF_SHANK, RH_SHANK]
termination_geoms: [base, base_left, base_right, arm]
# Alternative collision shapes (leggedrl/envs/collision_variants.py): robot.collision=legged_gym puts back
# legged_gym's base, one capsule r 0.1 along x, 0.95 m long with its caps (Isaac Gym turns the URDF's cylinder
# r 0.1, length 0.75 into a capsule), in place of the MJCF's envelope of the real shells (1.05 x 0.32 x 0.18 m).
collision: null
collision_variants:
  legged_gym:
    base: {type: capsule, size: [0.1], fromto: [-0.375, 0, 0, 0.375, 0, 0]}
    base_left: null
    base_right: null
base_body: base
soft_dof_pos_limit: 1.0      # legged_gym default (the URDF has no position limits)
added_mass_range: [-5, 5]    # [kg] added to the base once per env (legged_gym randomize_base_mass)

# merged over env.rewards (conf/train.yaml) by leggedrl/runtime/config.py apply_robot_overrides
reward_overrides:
  base_height_target: 0.5
  max_contact_force: 500.0
  # scales: legged_gym's defaults (conf/train.yaml), no overrides for ANYmal C rough
