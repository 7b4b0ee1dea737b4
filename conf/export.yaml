# `python -m leggedrl.export checkpoint=PATH [out=DIR]`: TorchScript + ONNX + policy.yaml for a robot.
defaults:
  - _self_
  - override hydra/job_logging: stdout

checkpoint: ???        # a model_<iteration>.pt, or a run directory (its newest checkpoint)
out: null              # default: <checkpoint dir>/export
torchscript: true      # also write policy.pt (the shipped policies in leggedrl/policies/ carry only the ONNX)

hydra:
  run:
    dir: .             # the command writes only to `out`
  output_subdir: null
