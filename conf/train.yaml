# leggedrl training: `python -m leggedrl.train robot=a1 terrain=flat`
# Groups: robot/ (MJCF + per-robot settings), terrain/, algo/ (PPO graph), logger/.
# train_schema (leggedrl/runtime/config.py) types the keys below: a wrong type or choice fails here.
defaults:
  - train_schema
  - _self_
  - robot: a1
  - terrain: flat
  - algo: ppo
  - logger: wandb

num_envs: 4096
device: auto            # auto | cuda | cpu (auto: CUDA when present, else CPU with a warning)
seed: 1
max_iterations: 1500
num_steps_per_env: 24   # rollout length per iteration
save_interval: 50       # iterations between checkpoints (one is always written at the end)
time_limit_s: null      # seconds from the start after which the run stops as on SIGTERM: the iteration
                        # ends, its checkpoint is written, exit status 75 (a job's wall-clock limit)
resume: null            # continue from: a model_<it>.pt, a run directory (its newest), or `latest`
                        # (the newest run directory of this run_name under log_root); docs/training.md
resume_config: composed # composed: this command line's config, checked against the checkpoint's |
                        # checkpoint: the checkpoint's own config, with this command line's key=value on top
init_actor: null        # a checkpoint whose actor this fresh run starts from (critic, optimizer fresh): PPO
                        # fine-tuning of a distilled student (docs/distillation.md)
log_root: logs          # run directories: <log_root>/<run_name>/<date>, sweeps <log_root>/multirun/<date>
run_name: ${robot.name}_${terrain.name}
log_interval: 1
curriculum_image_interval: 250   # iterations between pictures of the robots on the terrain (0: never)
video_interval: 0       # iterations between training videos (0: never): a clip of the policy in its own
video:                  # one-world env, <run_dir>/videos/*.mp4 and the logger (leggedrl/tools/training_video.py)
  steps: 200            # policy steps a clip lasts (50 Hz: 4 s)
  width: 480
  height: 360
  command: [1.0, 0.0, 0.0]   # vx [m/s], vy [m/s], yaw rate [rad/s]

env:
  _target_: leggedrl.envs.LeggedEnv
  robot: ${robot}
  terrain: ${terrain}
  num_envs: ${num_envs}
  seed: ${seed}
  episode_length_s: 20.0
  decimation: 4                   # 4 x 5 ms physics = 50 Hz policy
  clip_actions: 100.0
  clip_observations: 100.0
  random_initial_episode_length: true
  compile_post_physics: false     # torch.compile the post-physics work: fewer kernels (~30 s to compile, CPU)
  physics:
    dt: 0.005
    integrator: implicitfast       # euler | implicitfast (checked by the schema)
    cone: pyramidal                # pyramidal | elliptic (checked by the schema)
    iterations: 4
    ls_iterations: 8
    broadphase: auto               # auto (MJWarp's choice) | nxn | sap_tile | sap_segmented
    compile_workers: null          # threads compiling MJWarp's kernels before the first step (null: all cores)
    cuda_output: auto              # auto (Warp's choice) | ptx | cubin: what Warp compiles CUDA kernels to
    hfield_side_contacts: drop     # drop: heightfield contacts without MJWarp's vertical side correction, which is
                                   # wrong at step faces (leggedrl/envs/hfield_contacts.py) | mjwarp: MJWarp's as they are
    hfield_ccd_optimization_level: null  # 0-3 for MJWarp's heightfield CCD modules, the longest compiles of a rough
                                   # cold start (null: Warp's, -O3 on CUDA; 2 compiles faster, its rollout cost unmeasured)
    contact_solref: null           # [time constant s, damping ratio] for the robot's contacts (null: the MJCF's)
    contact_solimp: null           # [dmin, dmax, width m, midpoint, power] for the robot's contacts (null: the MJCF's)
    cuda_graphs: ${cuda_graphs}    # capture the substeps (and masked reset) in CUDA graphs on GPU
    base_contact: auto             # force: the base collides, contact force > 1 N ends the episode (legged_gym) |
                                   # geometry: a box or capsule base does not collide, ends it on reaching into the ground |
                                   # auto: geometry on heightfields for box/capsule bases (1.1x rough rollout), else force
  buffers:                         # MJWarp per-world capacity; overflow is detected, reset and counted
    nconmax: auto                  # contacts and broadphase pairs per world (pooled over worlds); auto: probed
    njmax: auto                    # constraint rows per world (hard cap); auto: from a short probe
  commands:
    resampling_time_s: 10.0
    heading_command: true
    zero_threshold: 0.2            # |cmd_xy| <= this is zeroed: the robot also learns to stand
    ranges:
      lin_vel_x: [-1.0, 1.0]
      lin_vel_y: [-1.0, 1.0]
      ang_vel_yaw: [-1.0, 1.0]
      heading: [-3.14, 3.14]
  rewards:
    only_positive_rewards: true
    tracking_sigma: 0.25
    soft_torque_limit: 1.0
    base_height_target: 1.0
    max_contact_force: 100.0
    # legged_gym's defaults (multiplied by dt at build time); a robot changes some with its
    # robot.reward_overrides (conf/robot/*.yaml), merged over these by leggedrl/runtime/config.py
    scales:
      termination: -0.0
      tracking_lin_vel: 1.0
      tracking_ang_vel: 0.5
      lin_vel_z: -2.0
      ang_vel_xy: -0.05
      orientation: -0.0
      torques: -0.00001
      dof_vel: -0.0
      dof_acc: -2.5e-7
      base_height: -0.0
      feet_air_time: 1.0
      collision: -1.0
      action_rate: -0.01
      stand_still: -0.0
  obs_scales:
    lin_vel: 2.0
    ang_vel: 0.25
    dof_pos: 1.0
    dof_vel: 0.05
    height_measurements: 5.0
  height_scan: ${terrain.height_scan}
  critic_observation:              # a privileged critic input (asymmetric actor-critic), beside the policy's
    enabled: false                 # envs/critic_observations.py; the actor and the export never see it
    terms: [policy, friction, added_base_mass, foot_contact, foot_forces]   # policy: noise-free, undelayed
  domain_rand:
    randomize_friction: true
    friction_range: [0.5, 1.25]
    added_mass_range: ${oc.select:robot.added_mass_range,null}
    push_robots: true
    push_interval_s: 10.0          # the paper: every 10 s (legged_gym's code: 15 s)
    max_push_vel_xy: 1.0
    # Drawn per world at every reset (null: off; docs/randomization.md). A robot changes these with its
    # robot.domain_rand_overrides, merged over them by leggedrl/runtime/config.py
    com_offset_range: null         # [m] base CoM shift U(-r, r) per axis: [rx, ry, rz], e.g. [0.05, 0.05, 0.02]
    link_mass_scale_range: null    # every robot body's mass (and inertia) x U(lo, hi), e.g. [0.8, 1.2]
    kp_scale_range: null           # each joint's kp x U(lo, hi), e.g. [0.8, 1.2]
    kd_scale_range: null           # each joint's kd x U(lo, hi), e.g. [0.8, 1.2]
    motor_strength_range: null     # each joint's torque x U(lo, hi) before the torque limit, e.g. [0.9, 1.1]
    joint_friction_range: null     # [N m] each joint's dry friction (MuJoCo frictionloss) U(lo, hi)
    armature_range: null           # [kg m^2] each joint's reflected rotor inertia (MuJoCo armature) U(lo, hi)
  init_state:
    joint_pos_scale_range: [0.5, 1.5]
    base_vel_range: 0.5
  latency:                          # per world, drawn uniformly in [lo, hi] at each reset (docs/history_latency.md)
    action_delay_steps: [0, 0]      # physics substeps before a new joint target acts (the old one held meanwhile)
    observation_delay_steps: [0, 0] # policy steps by which the observation the policy sees lags the state

# Reset done worlds every step under a mask instead of asking the GPU whether any is done (TorchRL's
# maybe_reset blocks on that every step); needed by the CUDA-graph rollout (leggedrl/envs/sync_free_reset.py)
sync_free_reset: true
# CUDA graphs for the rollout (algo/collector=graphed) and the physics substeps; false: every launch
# eager, for debugging (the CPU is always eager)
cuda_graphs: true

# TorchRL transforms around the env, in order. Each is a `_target_`: a Transform, or a factory
# (`_partial_: true`) called with the base env that returns one (or null). Add one from the command
# line, e.g. +env_transforms.clip='{_target_: torchrl.envs.transforms.ClipTransform, ...}'.
env_transforms:
  observation_noise:
    _target_: leggedrl.runtime.build.observation_noise
    _partial_: true
    enabled: ${noise.enabled}
    scales: ${noise.scales}
    height_scan_dropout: ${noise.height_scan_dropout}
  obs_history:                     # after the noise: each stacked frame carries its own noise
    _target_: leggedrl.runtime.build.observation_history
    _partial_: true
    length: ${obs_history}
  recurrent_state:                 # a recurrent policy's hidden states and episode starts (leggedrl/recurrent.py)
    _target_: leggedrl.recurrent.recurrent_state_transforms
    _partial_: true
    policy: ${oc.select:algo.policy,null}

# The policy (and critic) input: the last obs_history observations, concatenated oldest first (1: only the
# current one). A TorchRL transform (leggedrl/transforms/history.py); docs/history_latency.md
obs_history: 1

# Observation noise, per observation component: uniform in [-scale, +scale] after scaling
# (legged_gym noise_scales x obs_scales, noise_level 1). Applied by a TorchRL transform.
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
  height_scan_dropout:             # after the noise, each scan point replaced by `value` (a missing reading)
    probability: 0.0               # per point and step (0: off); leggedrl/transforms/dropout.py
    value: 0.0                     # in observation units (scaled height)

hydra:
  run:
    dir: ${log_root}/${run_name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${log_root}/multirun/${now:%Y-%m-%d_%H-%M-%S}
    # e.g. 3_num_envs-1024__seed-2: a plain path (no `=` or `,`; path_safe, leggedrl/train.py, maps any
    # other character a shell or a later `resume=`/`checkpoint=` would trip on) to pass back as is
    subdir: ${hydra.job.num}_${path_safe:${hydra.job.override_dirname}}
  job:
    name: train                    # Hydra's log file: <run_dir>/train.log (everything the run logs)
    config:
      override_dirname:
        kv_sep: "-"
        item_sep: "__"
        exclude_keys: [device, logger, resume, resume_config, log_root, save_interval, log_interval,
                       curriculum_image_interval, time_limit_s]
