# `python -m leggedrl.evaluate checkpoint=PATH terrain=stairs_up`: the paper's traversability test
# per terrain type x level, and velocity tracking on flat ground. See leggedrl/evaluate.py.
defaults:
  - _self_
  - terrain: null      # a preset of conf/terrain (rough: all the paper's types); null: the run's own
  - override hydra/job_logging: stdout

checkpoint: null       # a model_<iteration>.pt, or a run directory (its newest checkpoint) ...
policy: null           # ... or a shipped policy (a1_rough, ...: leggedrl/policies/) or an export folder
device: auto
seed: 0                # the lateral commands and the env's other draws
out: null              # default: <checkpoint dir>/eval/<terrain name>

traversability:
  enabled: true
  robots_per_tile: 10  # every tile of the preset (num_rows levels x num_cols) gets this many robots
  forward_command: 0.75          # [m/s], the paper's; negative: backwards (A1 policies climb stairs better so)
  facing: 0.0          # [rad] the robots' yaw at the start: 0 faces +x (the paper's, training's); 3.14159 faces -x
  lateral_command: [-0.1, 0.1]   # [m/s] range; each robot draws one, fixed for the episode
  steps: null          # policy steps; null: one whole episode (20 s)

tracking:
  enabled: true
  num_commands: 21     # vx commands spread evenly over the training range (lin_vel_x)
  repeats: 4           # robots per command, each from its own start (the training's reset distribution)
  steps: 250           # 5 s
  settle_steps: 50     # the first second is not scored
  bins: [0.0, 0.25, 0.5, 0.75, 1.0]   # |vx command| bin edges [m/s]

hydra:
  run:
    dir: .             # the command writes only to `out`
  output_subdir: null
