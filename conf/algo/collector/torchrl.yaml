# torchrl's Collector. track_traj_ids off: PPO does not need it and it costs host syncs.
# make_collector passes device and storing_device (the run's device: everything stays on the env's).
_target_: torchrl.collectors.Collector
_partial_: true
total_frames: -1
track_traj_ids: false
