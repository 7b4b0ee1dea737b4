# `python -m leggedrl.view checkpoint=PATH | policy=a1_rough [viewer=mujoco] [num_envs=4] [port=8080] [terrain=stairs_up]`
defaults:
  - _self_
  - terrain: null      # a preset of conf/terrain (terrain=stairs_up terrain.num_rows=4 ...); null: the run's own
  - override hydra/job_logging: stdout

checkpoint: null       # a model_<iteration>.pt, or a run directory (its newest checkpoint) ...
policy: null           # ... or a shipped policy (a1_rough, ...: leggedrl/policies/) or an export folder
device: auto
viewer: viser          # viser: a 3D view in the browser (works over SSH); mujoco: MuJoCo's window (local display)
num_envs: 4            # worlds run side by side; the viewer shows the one picked (each on its own terrain tile)
command: [0.0, 0.0, 0.0]   # initial vx [m/s], vy [m/s], yaw rate [rad/s]; changed live from the viewer
tile: null             # [row, col]: start every robot at the centre of that terrain tile (heightfields only)
real_time: true        # pace the policy at one step per env dt (50 Hz); false: as fast as the machine goes
steps: null            # stop after this many policy steps; null: run until the window closes or Ctrl-C
host: 127.0.0.1        # viser: the address it serves on (0.0.0.0: reachable from other machines)
port: 8080             # viser: the first port tried (the next free one is taken if it is busy)
terrain_radius: 16.0   # [m] viser: terrain chunks sent to the browser around the followed robot; null: all
follow: true           # viser: the camera moves with the followed robot

hydra:
  run:
    dir: .             # the command writes no files
  output_subdir: null
