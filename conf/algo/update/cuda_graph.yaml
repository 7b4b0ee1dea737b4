# The default: each minibatch step replayed as one CUDA graph, the KL-adaptive LR on the device
# (leggedrl/objectives/graphed_update.py). Eager on the CPU, with cuda_graphs=false, and under torchrun
# (the gradient all-reduce stays outside a graph).
_target_: leggedrl.objectives.GraphedPPOUpdate
_partial_: true
capture: ${cuda_graphs}         # false: the eager path (debugging)
