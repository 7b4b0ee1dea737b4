# @package terrain
# Flat ground: a MuJoCo plane instead of a heightfield (ground below);
# the grid still provides tile origins, and its all-zero heights make the height scan read 0.
ground:                    # what the robots stand on: a _partial_ class called with this terrain config
  _target_: leggedrl.envs.terrain.ground.PlaneGround
  _partial_: true
tile_length: 8.0
num_rows: 10
num_cols: 20
horizontal_scale: 0.1
vertical_scale: 0.005
border_size: 5.0
curriculum: false          # no levels to climb on flat ground
max_init_level: 5
level_range: [0, 9]
types:
  flat: {fn: flat, proportion: 1.0}
name: flat
height_scan:
  enabled: false             # blind policy: 48-d observation
