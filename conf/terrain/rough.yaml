# @package terrain
# legged_gym's rough-terrain mix (Rudin et al. 2021; docs/parity.md sections 3-4).
# 10 levels (rows, along world x) x 20 columns (types, along world y) of 8 m tiles.
# Columns take types by cumulative proportion (choice = col/num_cols + 0.001), in the order below:
#   col 0 slope_up, col 1 slope_down, cols 2-3 rough_slope, cols 4-10 stairs_up,
#   cols 11-15 stairs_down, cols 16-19 obstacles.
# sign = sign of the centre platform height: -1 pit (robot spawns low and climbs out = "up"),
# +1 hill (robot spawns on top and walks down). Unlisted generator parameters keep the defaults
# in leggedrl/envs/terrain/generators.py (each generator's keyword defaults).
ground:                    # PlaneGround (flat.yaml) | HeightfieldGround: generated tiles + curriculum
  _target_: leggedrl.envs.terrain.heightfield_ground.HeightfieldGround
  _partial_: true
tile_length: 8.0           # [m] tile side
num_rows: 10               # levels; difficulty = row / num_rows (0 ... 0.9)
num_cols: 20
horizontal_scale: 0.1      # [m] per heightfield pixel
vertical_scale: 0.005      # [m] per height unit (quantization)
border_size: 25.0          # [m] flat border on every side
hfield_chunk_m: 8.0        # [m] side of the MuJoCo heightfields the terrain is split into (MJWarp's
                           # float32 prism collision gives metres-deep contacts on one 130 m field)
border_geom: box           # the flat border as four boxes (box: fewer geoms to pair with) or heightfield chunks (hfield)
curriculum: true           # rows are levels and the game-inspired level update runs
level_updates: true        # false: robots stay on the levels they start on (the parallelism study, sweep/parallelism.yaml)
max_init_level: 5          # initial level ~ U{0 ... max_init_level}
level_range: [0, 9]        # rows robots may be placed on (inclusive)
types:
  slope_up:      {fn: pyramid_slope, proportion: 0.05, sign: -1, slope_per_difficulty: 0.4}
  slope_down:    {fn: pyramid_slope, proportion: 0.05, sign: 1, slope_per_difficulty: 0.4}
  rough_slope:   {fn: rough_slope, proportion: 0.1, sign: 1, slope_per_difficulty: 0.4, noise_amplitude_m: 0.05}
  stairs_up:     {fn: stairs, proportion: 0.35, sign: -1, step_width_m: 0.30, step_height_base_m: 0.05, step_height_per_difficulty: 0.18}
  stairs_down:   {fn: stairs, proportion: 0.25, sign: 1, step_width_m: 0.30, step_height_base_m: 0.05, step_height_per_difficulty: 0.18}
  obstacles:     {fn: discrete_obstacles, proportion: 0.2, num_rects: 20, height_base_m: 0.05, height_per_difficulty: 0.2}
name: rough
height_scan:
  enabled: true              # 17 x 11 = 187 points over 1.6 m x 1.0 m (legged_gym measured_points)
  x_range: [-0.8, 0.8]       # [m] base frame, yaw-aligned
  y_range: [-0.5, 0.5]
  step: 0.1
seed: 0                    # the terrain is generated deterministically from this seed
