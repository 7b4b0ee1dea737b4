# leggedrl's rollout collector (leggedrl/collectors/graphed.py): on CUDA the whole rollout is one CUDA
# graph replay (needs sync_free_reset=true); on the CPU, or with cuda_graph=false, it runs eagerly.
_target_: leggedrl.collectors.GraphedCollector
_partial_: true
cuda_graph: ${cuda_graphs}
