# `python -m leggedrl.play checkpoint=PATH [terrain=stairs_up] [command=[1.0,0.0,0.0]] [video=walk.mp4]`
defaults:
  - _self_
  - terrain: null      # a preset of conf/terrain (terrain=stairs_up terrain.num_rows=4 ...); null: the run's own
  - override hydra/job_logging: stdout

checkpoint: null       # a model_<iteration>.pt, or a run directory (its newest checkpoint) ...
policy: null           # ... or a shipped policy (a1_rough, ...: leggedrl/policies/) or an export folder
device: auto
num_envs: 1            # world 0 is filmed; the others run alongside (their mean velocity is reported)
command: [1.0, 0.0, 0.0]   # vx [m/s], vy [m/s], yaw rate [rad/s], fixed for the whole run
tile: null             # [row, col]: start every robot at the centre of that terrain tile (heightfields only)
steps: 500             # policy steps (50 Hz: 10 s)
video: play.mp4
png: null              # also save the last frame as this PNG
width: 640             # multiples of 16 keep H.264 happy
height: 480
terrain_radius: 16.0   # [m] terrain drawn around the robot (software GL draws all of it slowly); null: all

hydra:
  run:
    dir: .             # the command writes only the files named above
  output_subdir: null
