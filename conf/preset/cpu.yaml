# @package _global_
# A run sized for a laptop CPU (no GPU): `python -m leggedrl.train +preset=cpu`. MuJoCo Warp runs on
# Warp's CPU backend; 64 robots x 24 steps x 50 iterations show the whole loop (summary, checkpoints,
# train.log, resume), not a walking policy. Measured wall time: docs/training.md.
device: cpu
num_envs: 64
max_iterations: 50
save_interval: 25
curriculum_image_interval: 0
defaults:
  - override /logger: none
