# `python -m leggedrl.sim2sim policy=a1_rough` (or checkpoint=PATH): the exported policy and its policy.yaml
# contract in plain MuJoCo on the CPU, against the training env. See docs/sim2sim.md.
defaults:
  - _self_
  - override hydra/job_logging: stdout

checkpoint: null       # a training checkpoint (exported to a temporary folder first) ...
policy: null           # ... or a shipped policy name (leggedrl/policies/) or an export folder
command: [0.5, 0.0, 0.0]   # vx [m/s], vy [m/s], yaw rate [rad/s], fixed
heading: null          # [rad] a heading target instead of the yaw rate (the contract's heading rule)
duration_s: 5.0        # control steps = duration_s / policy_dt
settle_s: 1.0          # the first second is not scored for tracking
episodes: 1            # episode 0 starts in the contract's initial state; later ones perturb the joints
init_joint_noise: 0.0  # later episodes: joint angles = default x U[1 - this, 1 + this] (training used 0.5)
seed: 0
pd: explicit           # explicit: tau = clip(kp e - kd qdot) here, as a robot does | servo: training's servos
fall_tilt_deg: 60.0    # [deg] the base tipped further than this is a fall (besides a base contact)
fall_height: null      # [m] base z below this is also a fall; null: no height rule
compare_training_env: true   # also run LeggedEnv (Warp CPU, 1 world) and compare the actions step by step
check_mjcf_sha256: true      # refuse a robot model that changed since the export
out: null              # also write the summary (with the per-step action difference) to this YAML

hydra:
  run:
    dir: .
  output_subdir: null
