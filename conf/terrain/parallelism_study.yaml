# @package terrain
# The task of the paper's parallelism study (Rudin et al. 2021, sec. 4; conf/sweep/parallelism.yaml): "we have to
# remove the curriculum, otherwise a more performant policy sees its task difficulty increase and consequently a
# decrease in the total reward. As such, we simplify the task by reducing the maximum step size of stairs and
# obstacles and directly train robots on the full range of difficulties."
# rough.yaml's mix and layout (rows 0-9 are difficulties; see it for every key), with every robot kept on the level
# it starts on, the levels spread over all ten, and steps and obstacles growing half as fast: 0.13 m and 0.14 m at
# the top level where rough.yaml has 0.21 m and 0.23 m (the paper gives no figure; half is this project's choice).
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
level_updates: false       # every robot stays on the level it starts on
max_init_level: 9          # initial level ~ U{0 ... 9}: the full range of difficulties
level_range: [0, 9]        # rows robots may be placed on (inclusive)
types:
  slope_up:      {fn: pyramid_slope, proportion: 0.05, sign: -1, slope_per_difficulty: 0.4}
  slope_down:    {fn: pyramid_slope, proportion: 0.05, sign: 1, slope_per_difficulty: 0.4}
  rough_slope:   {fn: rough_slope, proportion: 0.1, sign: 1, slope_per_difficulty: 0.4, noise_amplitude_m: 0.05}
  stairs_up:     {fn: stairs, proportion: 0.35, sign: -1, step_width_m: 0.30, step_height_base_m: 0.05, step_height_per_difficulty: 0.09}
  stairs_down:   {fn: stairs, proportion: 0.25, sign: 1, step_width_m: 0.30, step_height_base_m: 0.05, step_height_per_difficulty: 0.09}
  obstacles:     {fn: discrete_obstacles, proportion: 0.2, num_rects: 20, height_base_m: 0.05, height_per_difficulty: 0.1}
name: parallelism_study
height_scan:
  enabled: true              # 17 x 11 = 187 points over 1.6 m x 1.0 m (legged_gym measured_points)
  x_range: [-0.8, 0.8]       # [m] base frame, yaw-aligned
  y_range: [-0.5, 0.5]
  step: 0.1
seed: 0                    # the terrain is generated deterministically from this seed
