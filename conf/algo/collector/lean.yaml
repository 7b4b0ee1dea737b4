# leggedrl's preallocated rollout loop (leggedrl/collect.py).
_target_: leggedrl.collectors.LeanCollector
_partial_: true
