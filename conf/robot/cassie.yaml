# @package robot
# Agility Cassie: legged_gym's cassie_config.py / cassie.py settings
# (docs/parity.md section 2; docs/robots.md section 6.4). The MJCF is
# legged_gym's 12-joint open chain (no springs, no closed linkage), see cassie.xml's header.
# These gains cannot hold Cassie up without a policy (toe kp 40 < m g h / 2 = 105 N m/rad; see
# cassie.xml): kept as legged_gym's anyway, since the policy does the balancing there too.
name: cassie
mjcf: cassie.xml             # in leggedrl/envs/robots/
init_height: 1.0             # spawn height of the pelvis [m] (stands at ~0.855)
# joint name -> default angle [rad]; the order of this mapping is the action/observation order
default_joint_angles:
  hip_abduction_left: 0.1
  hip_rotation_left: 0.0
  hip_flexion_left: 1.0
  thigh_joint_left: -1.8
  ankle_joint_left: 1.57
  toe_joint_left: -1.57
  hip_abduction_right: -0.1
  hip_rotation_right: 0.0
  hip_flexion_right: 1.0
  thigh_joint_right: -1.8
  ankle_joint_right: 1.57
  toe_joint_right: -1.57
# PD gains matched by substring of the joint name (legged_gym rule); every joint must match one key
stiffness: {hip_abduction: 100.0, hip_rotation: 100.0, hip_flexion: 200.0, thigh_joint: 200.0,
            ankle_joint: 200.0, toe_joint: 40.0}   # [N m / rad]
damping: {hip_abduction: 3.0, hip_rotation: 3.0, hip_flexion: 6.0, thigh_joint: 6.0,
          ankle_joint: 6.0, toe_joint: 1.0}        # [N m s / rad]
torque_limits: null          # [N m] null: each joint's MJCF actuatorfrcrange; or a number, or a mapping by
                             # substring like the gains: every drive's torque bound (legged_gym clips PD only)
action_scale: 0.5
actuator:                    # PD servos | leggedrl.envs.actuators.LSTMNet {file: ...}
  _target_: leggedrl.envs.actuators.PDServos
# geoms whose contact forces are read (names in the MJCF)
foot_geoms: [left_toe, right_toe]
penalized_geoms: []          # legged_gym penalizes no Cassie bodies
termination_geoms: [pelvis]
base_body: pelvis
soft_dof_pos_limit: 0.95
# legged_gym also sets soft_dof_vel_limit 0.9; the MJCF has no velocity limits and the
# dof_vel_limits reward is off, so it has nothing to act on here.

# legged_gym's Cassie measures 11 x 11 heights over 1.0 m x 1.0 m (169 observations with the 48
# proprioceptive ones) instead of the default 17 x 11; merged over env.height_scan (the terrain's),
# so the scan is on or off with the terrain, as for every robot
height_scan_overrides:
  x_range: [-0.5, 0.5]
  y_range: [-0.5, 0.5]
  step: 0.1

# merged over env.rewards (conf/train.yaml) by leggedrl/runtime/config.py apply_robot_overrides
reward_overrides:
  only_positive_rewards: false
  soft_torque_limit: 0.9
  max_contact_force: 300.0
  scales:
    termination: -200.0
    tracking_ang_vel: 1.0
    torques: -5.0e-6
    dof_acc: -2.0e-7
    lin_vel_z: -0.5
    feet_air_time: 5.0
    dof_pos_limits: -1.0
    no_fly: 0.25             # exactly one foot in contact (legged_gym cassie.py)
    dof_vel: -0.0
    ang_vel_xy: -0.0
    feet_contact_forces: -0.0
