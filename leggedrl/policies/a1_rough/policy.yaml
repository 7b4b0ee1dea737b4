format: leggedrl-policy/2
source:
  checkpoint: runs/a1_rough/2026-12-25_h200_447be09/model_1500.pt
  iteration: 1500
files:
  onnx: policy.onnx
input:
  name: observation
  size: 235
output:
  name: action
  size: 12
robot:
  name: a1
  mjcf: leggedrl/envs/robots/a1.xml
  mjcf_sha256: 3595ee7f1aff645a3d89151d42f71e7862d4dd2cbf4b973cf6aa89c674a2a42e
  base_body: base
  collision_edits: {}
  termination_geoms:
  - base
  actuator: pd
  actuator_net: null
control:
  physics_dt: 0.005
  decimation: 4
  policy_dt: 0.02
  policy_hz: 50.0
physics:
  engine: mujoco
  timestep: 0.005
  integrator: implicitfast
  cone: pyramidal
  solver: newton
  iterations: 4
  ls_iterations: 8
  gravity:
  - 0.0
  - 0.0
  - -9.81
ground:
  friction:
  - 1.0
  - 0.005
  - 0.0001
  robot_geom_priority: 1
  rule: 'robot geoms have the higher priority: a contact takes the robot geom''s friction
    (MJCF value)'
  training_friction_range:
  - 0.5
  - 1.25
pd:
  law: tau = clip(kp * (q_target - q) - kd * qdot, -torque_limit, torque_limit)
  rate: every physics step (physics_dt); q_target held constant over the decimation
    substeps
  training: 'MuJoCo position servos (gain kp, bias -kp*q - kd*qdot, force range +-torque_limit)
    with the implicitfast integrator: the damping term is integrated implicitly'
joints:
  names:
  - FL_hip_joint
  - FL_thigh_joint
  - FL_calf_joint
  - FR_hip_joint
  - FR_thigh_joint
  - FR_calf_joint
  - RL_hip_joint
  - RL_thigh_joint
  - RL_calf_joint
  - RR_hip_joint
  - RR_thigh_joint
  - RR_calf_joint
  default_joint_angles:
  - 0.1
  - 0.8
  - -1.5
  - -0.1
  - 0.8
  - -1.5
  - 0.1
  - 1.0
  - -1.5
  - -0.1
  - 1.0
  - -1.5
  stiffness:
  - 20.0
  - 20.0
  - 20.0
  - 20.0
  - 20.0
  - 20.0
  - 20.0
  - 20.0
  - 20.0
  - 20.0
  - 20.0
  - 20.0
  damping:
  - 0.5
  - 0.5
  - 0.5
  - 0.5
  - 0.5
  - 0.5
  - 0.5
  - 0.5
  - 0.5
  - 0.5
  - 0.5
  - 0.5
  torque_limits:
  - 20.0
  - 55.0
  - 55.0
  - 20.0
  - 55.0
  - 55.0
  - 20.0
  - 55.0
  - 55.0
  - 20.0
  - 55.0
  - 55.0
  position_limits:
  - - -0.8029
    - 0.8029
  - - -1.047
    - 4.189
  - - -2.697
    - -0.9163
  - - -0.8029
    - 0.8029
  - - -1.047
    - 4.189
  - - -2.697
    - -0.9163
  - - -0.8029
    - 0.8029
  - - -1.047
    - 4.189
  - - -2.697
    - -0.9163
  - - -0.8029
    - 0.8029
  - - -1.047
    - 4.189
  - - -2.697
    - -0.9163
action:
  scale: 0.25
  clip: 100.0
  target: q_target = default_joint_angles + scale * clip(action, -clip, clip)
observation:
  size: 235
  clip: 100.0
  rule: obs = clip(scale * raw, -clip, clip), components concatenated in this order
  base_frame: the frame of body 'base' of the MJCF (its free joint)
  components:
    base_lin_vel:
      start: 0
      stop: 3
      scale:
      - 2.0
      - 2.0
      - 2.0
      description: base linear velocity in the base body frame [m/s]
    base_ang_vel:
      start: 3
      stop: 6
      scale:
      - 0.25
      - 0.25
      - 0.25
      description: base angular velocity in the base body frame [rad/s]
    projected_gravity:
      start: 6
      stop: 9
      scale:
      - 1.0
      - 1.0
      - 1.0
      description: unit gravity vector in the base body frame
    commands:
      start: 9
      stop: 12
      scale:
      - 2.0
      - 2.0
      - 0.25
      description: command vx [m/s], vy [m/s] (base frame), yaw rate [rad/s]
    joint_pos:
      start: 12
      stop: 24
      scale:
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      description: joint positions minus default_joint_angles [rad], joint order
    joint_vel:
      start: 24
      stop: 36
      scale:
      - 0.05
      - 0.05
      - 0.05
      - 0.05
      - 0.05
      - 0.05
      - 0.05
      - 0.05
      - 0.05
      - 0.05
      - 0.05
      - 0.05
      description: joint velocities [rad/s], joint order
    actions:
      start: 36
      stop: 48
      scale:
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      - 1.0
      description: the previous step's clipped network output (before action_scale);
        zeros at the start
    height_scan:
      start: 48
      stop: 235
      scale:
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      - 5.0
      description: clip(base_z - offset - terrain_z(point), -clip, clip) at each height_scan
        point [m]
  height_scan_points:
  - - -0.800000011920929
    - -0.5
  - - -0.800000011920929
    - -0.4000000059604645
  - - -0.800000011920929
    - -0.30000001192092896
  - - -0.800000011920929
    - -0.19999998807907104
  - - -0.800000011920929
    - -0.09999999403953552
  - - -0.800000011920929
    - -7.450580596923828e-09
  - - -0.800000011920929
    - 0.09999999403953552
  - - -0.800000011920929
    - 0.19999998807907104
  - - -0.800000011920929
    - 0.30000001192092896
  - - -0.800000011920929
    - 0.4000000059604645
  - - -0.800000011920929
    - 0.5
  - - -0.699999988079071
    - -0.5
  - - -0.699999988079071
    - -0.4000000059604645
  - - -0.699999988079071
    - -0.30000001192092896
  - - -0.699999988079071
    - -0.19999998807907104
  - - -0.699999988079071
    - -0.09999999403953552
  - - -0.699999988079071
    - -7.450580596923828e-09
  - - -0.699999988079071
    - 0.09999999403953552
  - - -0.699999988079071
    - 0.19999998807907104
  - - -0.699999988079071
    - 0.30000001192092896
  - - -0.699999988079071
    - 0.4000000059604645
  - - -0.699999988079071
    - 0.5
  - - -0.6000000238418579
    - -0.5
  - - -0.6000000238418579
    - -0.4000000059604645
  - - -0.6000000238418579
    - -0.30000001192092896
  - - -0.6000000238418579
    - -0.19999998807907104
  - - -0.6000000238418579
    - -0.09999999403953552
  - - -0.6000000238418579
    - -7.450580596923828e-09
  - - -0.6000000238418579
    - 0.09999999403953552
  - - -0.6000000238418579
    - 0.19999998807907104
  - - -0.6000000238418579
    - 0.30000001192092896
  - - -0.6000000238418579
    - 0.4000000059604645
  - - -0.6000000238418579
    - 0.5
  - - -0.5
    - -0.5
  - - -0.5
    - -0.4000000059604645
  - - -0.5
    - -0.30000001192092896
  - - -0.5
    - -0.19999998807907104
  - - -0.5
    - -0.09999999403953552
  - - -0.5
    - -7.450580596923828e-09
  - - -0.5
    - 0.09999999403953552
  - - -0.5
    - 0.19999998807907104
  - - -0.5
    - 0.30000001192092896
  - - -0.5
    - 0.4000000059604645
  - - -0.5
    - 0.5
  - - -0.4000000059604645
    - -0.5
  - - -0.4000000059604645
    - -0.4000000059604645
  - - -0.4000000059604645
    - -0.30000001192092896
  - - -0.4000000059604645
    - -0.19999998807907104
  - - -0.4000000059604645
    - -0.09999999403953552
  - - -0.4000000059604645
    - -7.450580596923828e-09
  - - -0.4000000059604645
    - 0.09999999403953552
  - - -0.4000000059604645
    - 0.19999998807907104
  - - -0.4000000059604645
    - 0.30000001192092896
  - - -0.4000000059604645
    - 0.4000000059604645
  - - -0.4000000059604645
    - 0.5
  - - -0.30000001192092896
    - -0.5
  - - -0.30000001192092896
    - -0.4000000059604645
  - - -0.30000001192092896
    - -0.30000001192092896
  - - -0.30000001192092896
    - -0.19999998807907104
  - - -0.30000001192092896
    - -0.09999999403953552
  - - -0.30000001192092896
    - -7.450580596923828e-09
  - - -0.30000001192092896
    - 0.09999999403953552
  - - -0.30000001192092896
    - 0.19999998807907104
  - - -0.30000001192092896
    - 0.30000001192092896
  - - -0.30000001192092896
    - 0.4000000059604645
  - - -0.30000001192092896
    - 0.5
  - - -0.20000000298023224
    - -0.5
  - - -0.20000000298023224
    - -0.4000000059604645
  - - -0.20000000298023224
    - -0.30000001192092896
  - - -0.20000000298023224
    - -0.19999998807907104
  - - -0.20000000298023224
    - -0.09999999403953552
  - - -0.20000000298023224
    - -7.450580596923828e-09
  - - -0.20000000298023224
    - 0.09999999403953552
  - - -0.20000000298023224
    - 0.19999998807907104
  - - -0.20000000298023224
    - 0.30000001192092896
  - - -0.20000000298023224
    - 0.4000000059604645
  - - -0.20000000298023224
    - 0.5
  - - -0.10000000149011612
    - -0.5
  - - -0.10000000149011612
    - -0.4000000059604645
  - - -0.10000000149011612
    - -0.30000001192092896
  - - -0.10000000149011612
    - -0.19999998807907104
  - - -0.10000000149011612
    - -0.09999999403953552
  - - -0.10000000149011612
    - -7.450580596923828e-09
  - - -0.10000000149011612
    - 0.09999999403953552
  - - -0.10000000149011612
    - 0.19999998807907104
  - - -0.10000000149011612
    - 0.30000001192092896
  - - -0.10000000149011612
    - 0.4000000059604645
  - - -0.10000000149011612
    - 0.5
  - - 0.0
    - -0.5
  - - 0.0
    - -0.4000000059604645
  - - 0.0
    - -0.30000001192092896
  - - 0.0
    - -0.19999998807907104
  - - 0.0
    - -0.09999999403953552
  - - 0.0
    - -7.450580596923828e-09
  - - 0.0
    - 0.09999999403953552
  - - 0.0
    - 0.19999998807907104
  - - 0.0
    - 0.30000001192092896
  - - 0.0
    - 0.4000000059604645
  - - 0.0
    - 0.5
  - - 0.10000000149011612
    - -0.5
  - - 0.10000000149011612
    - -0.4000000059604645
  - - 0.10000000149011612
    - -0.30000001192092896
  - - 0.10000000149011612
    - -0.19999998807907104
  - - 0.10000000149011612
    - -0.09999999403953552
  - - 0.10000000149011612
    - -7.450580596923828e-09
  - - 0.10000000149011612
    - 0.09999999403953552
  - - 0.10000000149011612
    - 0.19999998807907104
  - - 0.10000000149011612
    - 0.30000001192092896
  - - 0.10000000149011612
    - 0.4000000059604645
  - - 0.10000000149011612
    - 0.5
  - - 0.20000000298023224
    - -0.5
  - - 0.20000000298023224
    - -0.4000000059604645
  - - 0.20000000298023224
    - -0.30000001192092896
  - - 0.20000000298023224
    - -0.19999998807907104
  - - 0.20000000298023224
    - -0.09999999403953552
  - - 0.20000000298023224
    - -7.450580596923828e-09
  - - 0.20000000298023224
    - 0.09999999403953552
  - - 0.20000000298023224
    - 0.19999998807907104
  - - 0.20000000298023224
    - 0.30000001192092896
  - - 0.20000000298023224
    - 0.4000000059604645
  - - 0.20000000298023224
    - 0.5
  - - 0.30000001192092896
    - -0.5
  - - 0.30000001192092896
    - -0.4000000059604645
  - - 0.30000001192092896
    - -0.30000001192092896
  - - 0.30000001192092896
    - -0.19999998807907104
  - - 0.30000001192092896
    - -0.09999999403953552
  - - 0.30000001192092896
    - -7.450580596923828e-09
  - - 0.30000001192092896
    - 0.09999999403953552
  - - 0.30000001192092896
    - 0.19999998807907104
  - - 0.30000001192092896
    - 0.30000001192092896
  - - 0.30000001192092896
    - 0.4000000059604645
  - - 0.30000001192092896
    - 0.5
  - - 0.4000000059604645
    - -0.5
  - - 0.4000000059604645
    - -0.4000000059604645
  - - 0.4000000059604645
    - -0.30000001192092896
  - - 0.4000000059604645
    - -0.19999998807907104
  - - 0.4000000059604645
    - -0.09999999403953552
  - - 0.4000000059604645
    - -7.450580596923828e-09
  - - 0.4000000059604645
    - 0.09999999403953552
  - - 0.4000000059604645
    - 0.19999998807907104
  - - 0.4000000059604645
    - 0.30000001192092896
  - - 0.4000000059604645
    - 0.4000000059604645
  - - 0.4000000059604645
    - 0.5
  - - 0.5
    - -0.5
  - - 0.5
    - -0.4000000059604645
  - - 0.5
    - -0.30000001192092896
  - - 0.5
    - -0.19999998807907104
  - - 0.5
    - -0.09999999403953552
  - - 0.5
    - -7.450580596923828e-09
  - - 0.5
    - 0.09999999403953552
  - - 0.5
    - 0.19999998807907104
  - - 0.5
    - 0.30000001192092896
  - - 0.5
    - 0.4000000059604645
  - - 0.5
    - 0.5
  - - 0.6000000238418579
    - -0.5
  - - 0.6000000238418579
    - -0.4000000059604645
  - - 0.6000000238418579
    - -0.30000001192092896
  - - 0.6000000238418579
    - -0.19999998807907104
  - - 0.6000000238418579
    - -0.09999999403953552
  - - 0.6000000238418579
    - -7.450580596923828e-09
  - - 0.6000000238418579
    - 0.09999999403953552
  - - 0.6000000238418579
    - 0.19999998807907104
  - - 0.6000000238418579
    - 0.30000001192092896
  - - 0.6000000238418579
    - 0.4000000059604645
  - - 0.6000000238418579
    - 0.5
  - - 0.699999988079071
    - -0.5
  - - 0.699999988079071
    - -0.4000000059604645
  - - 0.699999988079071
    - -0.30000001192092896
  - - 0.699999988079071
    - -0.19999998807907104
  - - 0.699999988079071
    - -0.09999999403953552
  - - 0.699999988079071
    - -7.450580596923828e-09
  - - 0.699999988079071
    - 0.09999999403953552
  - - 0.699999988079071
    - 0.19999998807907104
  - - 0.699999988079071
    - 0.30000001192092896
  - - 0.699999988079071
    - 0.4000000059604645
  - - 0.699999988079071
    - 0.5
  - - 0.800000011920929
    - -0.5
  - - 0.800000011920929
    - -0.4000000059604645
  - - 0.800000011920929
    - -0.30000001192092896
  - - 0.800000011920929
    - -0.19999998807907104
  - - 0.800000011920929
    - -0.09999999403953552
  - - 0.800000011920929
    - -7.450580596923828e-09
  - - 0.800000011920929
    - 0.09999999403953552
  - - 0.800000011920929
    - 0.19999998807907104
  - - 0.800000011920929
    - 0.30000001192092896
  - - 0.800000011920929
    - 0.4000000059604645
  - - 0.800000011920929
    - 0.5
  height_scan_frame: base position, rotated by the base yaw only; x forward, y left
    [m]
  height_scan_offset: 0.5
  height_scan_clip: 1.0
  history_length: 1
  history_rule: the network input is the last history_length observations concatenated,
    oldest first (input size = history_length x size); after a reset every slot holds
    the first observation
commands:
  ranges:
    lin_vel_x:
    - -1.0
    - 1.0
    lin_vel_y:
    - -1.0
    - 1.0
    ang_vel_yaw:
    - -1.0
    - 1.0
    heading:
    - -3.14
    - 3.14
  heading_command: true
  heading_gain: 0.5
  heading_rule: yaw_rate = clip(heading_gain * wrap_to_pi(heading - yaw), ang_vel_yaw
    range)
  zero_threshold: 0.2
  zero_rule: in training, sampled commands with |(vx, vy)| <= zero_threshold had vx
    = vy = 0
  resampling_time_s: 10.0
initial_state:
  base_height: 0.42
  base_height_rule: base z = terrain height at the spawn point + base_height [m]
  base_quat_wxyz:
  - 1.0
  - 0.0
  - 0.0
  - 0.0
  joint_pos: default_joint_angles
  joint_vel: 0.0
  base_vel: 0.0
  last_action:
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  joint_targets: default_joint_angles
training:
  observation_noise:
    enabled: true
    rule: obs + uniform(-s, s) per element, after scaling and clipping
    scales:
      base_lin_vel: 0.2
      base_ang_vel: 0.05
      projected_gravity: 0.05
      commands: 0.0
      joint_pos: 0.01
      joint_vel: 0.075
      actions: 0.0
      height_scan: 0.5
  episode_length_s: 20.0
  latency:
    action_delay_substeps:
    - 0
    - 0
    observation_delay_steps:
    - 0
    - 0
training_config:
  num_envs: 4096
  device: auto
  seed: 1
  max_iterations: 1500
  num_steps_per_env: 24
  save_interval: 50
  time_limit_s: 500.0
  resume: null
  resume_config: composed
  init_actor: null
  log_root: logs
  run_name: a1_rough
  log_interval: 1
  curriculum_image_interval: 250
  video_interval: 0
  video:
    steps: 200
    width: 480
    height: 360
    command:
    - 1.0
    - 0.0
    - 0.0
  sync_free_reset: true
  cuda_graphs: true
  env:
    _target_: leggedrl.envs.LeggedEnv
    robot:
      name: a1
      mjcf: a1.xml
      init_height: 0.42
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
      stiffness:
        joint: 20.0
      damping:
        joint: 0.5
      torque_limits: null
      action_scale: 0.25
      actuator:
        _target_: leggedrl.envs.actuators.PDServos
      foot_geoms:
      - FL_foot
      - FR_foot
      - RL_foot
      - RR_foot
      penalized_geoms:
      - FL_thigh
      - FR_thigh
      - RL_thigh
      - RR_thigh
      - FL_calf
      - FR_calf
      - RL_calf
      - RR_calf
      termination_geoms:
      - base
      base_body: base
      soft_dof_pos_limit: 0.9
      reward_overrides:
        base_height_target: 0.25
        scales:
          torques: -0.0002
          dof_pos_limits: -10.0
    terrain:
      ground:
        _target_: leggedrl.envs.terrain.heightfield_ground.HeightfieldGround
        _partial_: true
      tile_length: 8.0
      num_rows: 10
      num_cols: 20
      horizontal_scale: 0.1
      vertical_scale: 0.005
      border_size: 25.0
      hfield_chunk_m: 8.0
      border_geom: box
      curriculum: true
      level_updates: true
      max_init_level: 5
      level_range:
      - 0
      - 9
      types:
        slope_up:
          fn: pyramid_slope
          proportion: 0.05
          sign: -1
          slope_per_difficulty: 0.4
        slope_down:
          fn: pyramid_slope
          proportion: 0.05
          sign: 1
          slope_per_difficulty: 0.4
        rough_slope:
          fn: rough_slope
          proportion: 0.1
          sign: 1
          slope_per_difficulty: 0.4
          noise_amplitude_m: 0.05
        stairs_up:
          fn: stairs
          proportion: 0.35
          sign: -1
          step_width_m: 0.3
          step_height_base_m: 0.05
          step_height_per_difficulty: 0.18
        stairs_down:
          fn: stairs
          proportion: 0.25
          sign: 1
          step_width_m: 0.3
          step_height_base_m: 0.05
          step_height_per_difficulty: 0.18
        obstacles:
          fn: discrete_obstacles
          proportion: 0.2
          num_rects: 20
          height_base_m: 0.05
          height_per_difficulty: 0.2
      name: rough
      height_scan:
        enabled: true
        x_range:
        - -0.8
        - 0.8
        y_range:
        - -0.5
        - 0.5
        step: 0.1
      seed: 0
    num_envs: 4096
    seed: 1
    episode_length_s: 20.0
    decimation: 4
    clip_actions: 100.0
    clip_observations: 100.0
    random_initial_episode_length: true
    compile_post_physics: false
    physics:
      dt: 0.005
      integrator: implicitfast
      cone: pyramidal
      iterations: 4
      ls_iterations: 8
      broadphase: auto
      compile_workers: null
      cuda_output: auto
      hfield_side_contacts: drop
      hfield_ccd_optimization_level: null
      contact_solref: null
      contact_solimp: null
      cuda_graphs: true
      base_contact: auto
    buffers:
      nconmax: 24
      njmax: 152
    commands:
      resampling_time_s: 10.0
      heading_command: true
      zero_threshold: 0.2
      ranges:
        lin_vel_x:
        - -1.0
        - 1.0
        lin_vel_y:
        - -1.0
        - 1.0
        ang_vel_yaw:
        - -1.0
        - 1.0
        heading:
        - -3.14
        - 3.14
    rewards:
      only_positive_rewards: true
      tracking_sigma: 0.25
      soft_torque_limit: 1.0
      base_height_target: 0.25
      max_contact_force: 100.0
      scales:
        termination: -0.0
        tracking_lin_vel: 1.0
        tracking_ang_vel: 0.5
        lin_vel_z: -2.0
        ang_vel_xy: -0.05
        orientation: -0.0
        torques: -0.0002
        dof_vel: -0.0
        dof_acc: -2.5e-07
        base_height: -0.0
        feet_air_time: 1.0
        collision: -1.0
        action_rate: -0.01
        stand_still: -0.0
        dof_pos_limits: -10.0
    obs_scales:
      lin_vel: 2.0
      ang_vel: 0.25
      dof_pos: 1.0
      dof_vel: 0.05
      height_measurements: 5.0
    height_scan:
      enabled: true
      x_range:
      - -0.8
      - 0.8
      y_range:
      - -0.5
      - 0.5
      step: 0.1
    critic_observation:
      enabled: false
      terms:
      - policy
      - friction
      - added_base_mass
      - foot_contact
      - foot_forces
    domain_rand:
      randomize_friction: true
      friction_range:
      - 0.5
      - 1.25
      added_mass_range: null
      push_robots: true
      push_interval_s: 10.0
      max_push_vel_xy: 1.0
      com_offset_range: null
      link_mass_scale_range: null
      kp_scale_range: null
      kd_scale_range: null
      motor_strength_range: null
      joint_friction_range: null
      armature_range: null
    init_state:
      joint_pos_scale_range:
      - 0.5
      - 1.5
      base_vel_range: 0.5
    latency:
      action_delay_steps:
      - 0
      - 0
      observation_delay_steps:
      - 0
      - 0
  env_transforms:
    observation_noise:
      _target_: leggedrl.runtime.build.observation_noise
      _partial_: true
      enabled: true
      scales:
        base_lin_vel: 0.2
        base_ang_vel: 0.05
        projected_gravity: 0.05
        commands: 0.0
        joint_pos: 0.01
        joint_vel: 0.075
        actions: 0.0
        height_scan: 0.5
      height_scan_dropout:
        probability: 0.0
        value: 0.0
    obs_history:
      _target_: leggedrl.runtime.build.observation_history
      _partial_: true
      length: 1
    recurrent_state:
      _target_: leggedrl.recurrent.recurrent_state_transforms
      _partial_: true
      policy:
        recurrent: none
        rnn_hidden: 256
        rnn_layers: 1
  noise:
    enabled: true
    scales:
      base_lin_vel: 0.2
      base_ang_vel: 0.05
      projected_gravity: 0.05
      commands: 0.0
      joint_pos: 0.01
      joint_vel: 0.075
      actions: 0.0
      height_scan: 0.5
    height_scan_dropout:
      probability: 0.0
      value: 0.0
  obs_history: 1
  robot:
    name: a1
    mjcf: a1.xml
    init_height: 0.42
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
    stiffness:
      joint: 20.0
    damping:
      joint: 0.5
    torque_limits: null
    action_scale: 0.25
    actuator:
      _target_: leggedrl.envs.actuators.PDServos
    foot_geoms:
    - FL_foot
    - FR_foot
    - RL_foot
    - RR_foot
    penalized_geoms:
    - FL_thigh
    - FR_thigh
    - RL_thigh
    - RR_thigh
    - FL_calf
    - FR_calf
    - RL_calf
    - RR_calf
    termination_geoms:
    - base
    base_body: base
    soft_dof_pos_limit: 0.9
    reward_overrides:
      base_height_target: 0.25
      scales:
        torques: -0.0002
        dof_pos_limits: -10.0
  terrain:
    ground:
      _target_: leggedrl.envs.terrain.heightfield_ground.HeightfieldGround
      _partial_: true
    tile_length: 8.0
    num_rows: 10
    num_cols: 20
    horizontal_scale: 0.1
    vertical_scale: 0.005
    border_size: 25.0
    hfield_chunk_m: 8.0
    border_geom: box
    curriculum: true
    level_updates: true
    max_init_level: 5
    level_range:
    - 0
    - 9
    types:
      slope_up:
        fn: pyramid_slope
        proportion: 0.05
        sign: -1
        slope_per_difficulty: 0.4
      slope_down:
        fn: pyramid_slope
        proportion: 0.05
        sign: 1
        slope_per_difficulty: 0.4
      rough_slope:
        fn: rough_slope
        proportion: 0.1
        sign: 1
        slope_per_difficulty: 0.4
        noise_amplitude_m: 0.05
      stairs_up:
        fn: stairs
        proportion: 0.35
        sign: -1
        step_width_m: 0.3
        step_height_base_m: 0.05
        step_height_per_difficulty: 0.18
      stairs_down:
        fn: stairs
        proportion: 0.25
        sign: 1
        step_width_m: 0.3
        step_height_base_m: 0.05
        step_height_per_difficulty: 0.18
      obstacles:
        fn: discrete_obstacles
        proportion: 0.2
        num_rects: 20
        height_base_m: 0.05
        height_per_difficulty: 0.2
    name: rough
    height_scan:
      enabled: true
      x_range:
      - -0.8
      - 0.8
      y_range:
      - -0.5
      - 0.5
      step: 0.1
    seed: 0
  algo:
    collector:
      _target_: leggedrl.collectors.GraphedCollector
      _partial_: true
      cuda_graph: true
    update:
      _target_: leggedrl.objectives.GraphedPPOUpdate
      _partial_: true
      capture: true
      num_epochs: 5
      num_minibatches: 4
      max_grad_norm: 1.0
      reshuffle_each_epoch: false
      compile_loss: auto
      autocast: null
    matmul_precision: high
    actor_observation: observation
    policy:
      recurrent: none
      rnn_hidden: 256
      rnn_layers: 1
    actor:
      _target_: leggedrl.models.make_actor
      _partial_: true
      recurrent:
        recurrent: none
        rnn_hidden: 256
        rnn_layers: 1
      hidden_dims:
      - 512
      - 256
      - 128
      activation: elu
      init_std: 1.0
      std_parameterization: raw
    critic:
      _target_: leggedrl.models.make_critic
      _partial_: true
      recurrent:
        recurrent: none
        rnn_hidden: 256
        rnn_layers: 1
      hidden_dims:
      - 512
      - 256
      - 128
      activation: elu
    value_estimator:
      _target_: leggedrl.objectives.TimeoutAwareGAE
      _partial_: true
      gamma: 0.99
      lmbda: 0.95
      timeout_bootstrap: exact
      average_gae: true
    loss:
      _target_: leggedrl.objectives.RslClipPPOLoss
      _partial_: true
      clip_epsilon: 0.2
      clip_value: 0.2
      loss_critic_type: l2
      critic_coeff: 1.0
      entropy_coeff: 0.01
      normalize_advantage: false
      log_explained_variance: false
    optimizer:
      _target_: torch.optim.Adam
      _partial_: true
      lr: 0.001
      fused: true
    lr_scheduler:
      _target_: torchrl.objectives.KLAdaptiveLR
      _partial_: true
      target_kl: 0.01
      factor: 1.5
      min_lr: 1.0e-05
      max_lr: 0.01
  logger:
    _target_: null
  study: null
  distill: null
