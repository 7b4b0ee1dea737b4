# @package terrain
# Single-type preset: 20 random blocks/holes per tile, heights +-H and +-H/2 with H = 0.05 ... 0.23 m over levels 0-9.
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
  obstacles: {fn: discrete_obstacles, proportion: 1.0, num_rects: 20, height_base_m: 0.05, height_per_difficulty: 0.2}
name: obstacles
height_scan:
  enabled: true              # 17 x 11 = 187 points over 1.6 m x 1.0 m (legged_gym measured_points)
  x_range: [-0.8, 0.8]       # [m] base frame, yaw-aligned
  y_range: [-0.5, 0.5]
  step: 0.1
seed: 0                    # the terrain is generated deterministically from this seed
