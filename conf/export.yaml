# `python -m leggedrl.export checkpoint=PATH [out=DIR]`: TorchScript + ONNX + policy.yaml for a robot.
defaults:
  - _self_
  - override hydra/job_logging: stdout

checkpoint: ???        # a model_<iteration>.pt, or a run directory (its newest checkpoint)
out: null              # default: <checkpoint dir>/export

hydra:
  run:
    dir: .             # the command writes only to `out`
  output_subdir: null
