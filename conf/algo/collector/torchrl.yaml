# torchrl's Collector. track_traj_ids off: PPO does not need it and it costs host syncs.
# make_collector passes device and storing_device (the run's device: everything stays on the env's).
# auto_register_policy_transforms off: the env already carries what its policy needs (InitTracker and the state
# entries only for a recurrent policy, leggedrl/recurrent.py); unset, torchrl 0.15 warns on every run that 0.16 will
# add an `is_init` tracker to every env, policy recurrent or not.
_target_: torchrl.collectors.Collector
_partial_: true
total_frames: -1
track_traj_ids: false
auto_register_policy_transforms: false
