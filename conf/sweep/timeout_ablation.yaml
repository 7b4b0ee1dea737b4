# @package _global_
# Time-out bootstrapping ablation (Rudin et al. 2021, sec. 3.2): the critic's value of the true final
# observation (exact), rsl_rl's V(s_t) approximation (rsl_rl), or no bootstrap at all (none), each
# over three seeds.
#
#   python -m leggedrl.train -m +sweep=timeout_ablation robot=anymal_c terrain=rough
#   python -m leggedrl.studies timeout_ablation logs/multirun/<date>                 # the plot
#
# One seed only: add seed=1 to the command line (it overrides the list below).
study:
  name: timeout_ablation
max_iterations: 1500
save_interval: 500
defaults:
  - override /logger: none       # metrics.jsonl in every run directory is what the study reads

hydra:
  sweeper:
    params:
      algo.value_estimator.timeout_bootstrap: exact,rsl_rl,none
      seed: 1,2,3
