# leggedrl's preallocated rollout loop (leggedrl/collectors/lean.py); it runs on the env's device.
# Every collector is called with create_env_fn, policy, frames_per_batch, device and storing_device
# (the run's device) by leggedrl/runtime/build.py make_collector.
_target_: leggedrl.collectors.LeanCollector
_partial_: true
