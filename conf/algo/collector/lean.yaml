# leggedrl's preallocated rollout loop (leggedrl/collect.py).
_target_: leggedrl.collect.LeanCollector
_partial_: true
