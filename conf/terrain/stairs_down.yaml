# @package terrain
# Single-type preset: pyramid stairs descended from a hill top, step height 0.05 ... 0.21 m over levels 0-9.
# Rows are levels (difficulty = row / num_rows); see rough.yaml for the meaning of every key.
ground:                    # PlaneGround (flat.yaml) | HeightfieldGround: generated tiles + curriculum
  _target_: leggedrl.envs.terrain.heightfield_ground.HeightfieldGround
  _partial_: true
tile_length: 8.0
num_rows: 10
num_cols: 20
horizontal_scale: 0.1
vertical_scale: 0.005
border_size: 25.0
curriculum: true
level_updates: true
max_init_level: 5
level_range: [0, 9]
types:
  stairs_down: {fn: stairs, proportion: 1.0, sign: 1, step_width_m: 0.30, step_height_base_m: 0.05, step_height_per_difficulty: 0.18}
name: stairs_down
height_scan:
  enabled: true              # 17 x 11 = 187 points over 1.6 m x 1.0 m (legged_gym measured_points)
  x_range: [-0.8, 0.8]       # [m] base frame, yaw-aligned
  y_range: [-0.5, 0.5]
  step: 0.1
seed: 0                    # the terrain is generated deterministically from this seed
