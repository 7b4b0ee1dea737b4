# @package _global_
# A teacher for distillation (docs/distillation.md): `python -m leggedrl.train +preset=teacher robot=a1 terrain=rough`.
# A PPO run whose actor (and critic) read the privileged, noise-free critic_observation
# (leggedrl/envs/critic_observations.py); distil it with +distill=student distill.teacher_checkpoint=<its run>.
algo:
  actor_observation: critic_observation
env:
  critic_observation:
    enabled: true
run_name: ${robot.name}_${terrain.name}_teacher
