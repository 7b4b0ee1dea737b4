# @package _global_
# The paper's massive-parallelism study (Rudin et al. 2021, sec. 4): reward after a fixed number of PPO
# updates and the total training time, for every number of robots at three batch sizes
# (batch = num_envs x num_steps_per_env: 49,152 / 98,304 / 196,608 samples per update).
#
#   python -m leggedrl.train -m +sweep=parallelism robot=anymal_c terrain=parallelism_study   # the paper's setting
#   python -m leggedrl.studies parallelism logs/multirun/<date>                      # the plot
#
# Narrow the grid from the command line, e.g. num_envs=2048,4096 study.batch_size=98304.
# num_steps_per_env is looked up, not computed (OmegaConf has no arithmetic): add an entry to the
# table for another batch size or robot count.
study:
  name: parallelism
  batch_size: 98304
  steps_per_env:                 # batch size -> num_envs -> num_steps_per_env = batch / num_envs
    b49152: {n512: 96, n1024: 48, n2048: 24, n4096: 12, n8192: 6, n16384: 3}
    b98304: {n512: 192, n1024: 96, n2048: 48, n4096: 24, n8192: 12, n16384: 6}
    b196608: {n512: 384, n1024: 192, n2048: 96, n4096: 48, n8192: 24, n16384: 12}

# the table entry for this batch size and num_envs; without one, training stops naming this value
num_steps_per_env: ${oc.select:"study.steps_per_env.b${study.batch_size}.n${num_envs}","not in study.steps_per_env"}
max_iterations: 1500             # the paper: reward after 1500 updates
save_interval: 500
defaults:
  - override /logger: none       # metrics.jsonl in every run directory is what the study reads

hydra:
  sweeper:
    params:
      study.batch_size: 49152,98304,196608
      num_envs: 512,1024,2048,4096,8192,16384
