# experimental: each minibatch step replayed as one CUDA graph, the KL-adaptive LR on the device
# (leggedrl/objectives/graphed_update.py); single GPU only (eager on the CPU). `algo/update=cuda_graph`.
_target_: leggedrl.objectives.GraphedPPOUpdate
_partial_: true
