# No metrics logger: the console summary, train.log and metrics.jsonl only.
_target_: null
