# @package _global_
# Teacher-student distillation (docs/distillation.md, leggedrl/distillation.py):
#   python -m leggedrl.train +distill=student distill.teacher_checkpoint=PATH robot=... terrain=...
# The teacher was trained with +preset=teacher on the same robot and observation settings; the student is a
# normal actor on the policy observation (noisy, with the last obs_history frames), trained by DAgger.
distill:
  teacher_checkpoint: ???   # the teacher's model_<it>.pt, or its run directory (the newest checkpoint)
  beta_initial: 1.0         # probability (per world and step) that the env runs the teacher's action ...
  beta_decay: 0.95          # ... times beta_decay per iteration; otherwise the student's action mean runs
  num_epochs: 5             # imitation passes over each rollout
  num_minibatches: 4
  learning_rate: 1.0e-3     # Adam, fixed
  max_grad_norm: 1.0
noise:
  height_scan_dropout:
    probability: 0.05       # a scan point missing in 5 % of the steps (a starting point, not tuned)
obs_history: 5              # the student's input: the last 5 observations (the teacher sees the true state)
run_name: ${robot.name}_${terrain.name}_student
env:
  critic_observation:
    enabled: true           # the teacher's input, written by the env beside the student's
