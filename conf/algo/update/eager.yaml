# rsl_rl's PPO update, one eager minibatch step after another (leggedrl/objectives/update.py).
# The hyper-parameters (epochs, minibatches, ...) are in algo/ppo.yaml's `update`.
_target_: leggedrl.objectives.PPOUpdate
_partial_: true                 # loss, optimizer, LR schedule, generator come from the run
