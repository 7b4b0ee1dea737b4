# @package robot
# Unitree Go1. legged_gym has no Go1; these are walk-these-ways' go1_config.py settings
# (docs/robots.md section 2.3), which equal legged_gym's A1 ones (a1.yaml):
# same default pose, kp 20 / kd 0.5, action scale 0.25. walk-these-ways' hip_scale_reduction (0.5)
# and its own reward set are not carried over: the rewards are legged_gym's A1 overrides.
# Torque limits are the official Go1 motor limits in go1.xml (23.7 / 23.7 / 35.55 N m), not
# walk-these-ways' 33.5 N m on every joint.
name: go1
mjcf: go1.xml                # in leggedrl/envs/robots/
init_height: 0.34            # spawn height of the base [m] (walk-these-ways; stands at ~0.32)
# joint name -> default angle [rad]; the order of this mapping is the action/observation order
default_joint_angles:
  FL_hip_joint: 0.1
  FL_thigh_joint: 0.8
  FL_calf_joint: -1.5
  FR_hip_joint: -0.1
  FR_thigh_joint: 0.8
  FR_calf_joint: -1.5
  RL_hip_joint: 0.1
  RL_thigh_joint: 1.0
  RL_calf_joint: -1.5
  RR_hip_joint: -0.1
  RR_thigh_joint: 1.0
  RR_calf_joint: -1.5
# PD gains matched by substring of the joint name (legged_gym rule); every joint must match one key
stiffness: {joint: 20.0}     # [N m / rad]
damping: {joint: 0.5}        # [N m s / rad]
torque_limits: null          # [N m] null: each joint's MJCF actuatorfrcrange; or a number, or a mapping by
                             # substring like the gains: every drive's torque bound (legged_gym clips PD only)
action_scale: 0.25
actuator:                    # PD servos | leggedrl.envs.actuators.LSTMNet {file: ...}
  _target_: leggedrl.envs.actuators.PDServos
# geoms whose contact forces are read (names in the MJCF)
foot_geoms: [FL_foot, FR_foot, RL_foot, RR_foot]
penalized_geoms: [FL_thigh, FR_thigh, RL_thigh, RR_thigh, FL_calf, FR_calf, RL_calf, RR_calf]
termination_geoms: [base]
base_body: base
soft_dof_pos_limit: 0.9

# merged over env.rewards (conf/train.yaml) by leggedrl/runtime/config.py apply_robot_overrides
reward_overrides:
  base_height_target: 0.34   # walk-these-ways' value (its base_height reward is on; here scale 0)
  scales:
    torques: -0.0002
    dof_pos_limits: -10.0
