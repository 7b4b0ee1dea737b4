# torchrl's Collector. track_traj_ids off: PPO does not need it and it costs host syncs.
_target_: torchrl.collectors.Collector
_partial_: true
total_frames: -1
track_traj_ids: false
