"""A rollout collector whose whole rollout is one CUDA graph replay.

Each of the `num_steps` steps is policy forward (with its sampling) -> `env.step` (actions, physics
substeps, state, rewards, terminations, observation) -> masked reset of the done worlds -> the step's
entries copied into the preallocated [num_envs, time] storage. On CUDA the first rollout runs eagerly
(Warp compiles its kernels, cuBLAS and the allocator warm up, and it is a real rollout), the second
captures all `num_steps` steps in one graph, and every rollout from then on is a single replay: the CPU
issues nothing per step, so the GPU runs the physics back to back instead of waiting for Python.

What a capture needs of the env, and why each holds here:
- no host reads inside the step: the env must be a `SyncFreeResetEnv` (TorchRL's `maybe_reset` asks
  `done.any()` every step); `tests/collectors/test_graphed.py` counts host reads on the CPU;
- state in fixed buffers, written in place, so that the replayed kernels read and write the same
  memory on every replay (the same test checks that no state tensor is rebound by a step or reset);
- random draws from a generator registered with the graph (the env's) or from torch's default CUDA
  generator (the policy's sampling), so that each replay draws fresh numbers.
On the CPU, or with `cuda_graph=False` (debugging), every rollout runs the same code eagerly.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from leggedrl.collectors.lean import LeanCollector
from leggedrl.envs.sync_free_reset import SyncFreeResetEnv


class GraphedCollector(LeanCollector):
    """LeanCollector's contract and storage; the rollout recorded once and replayed on CUDA."""

    def __init__(
        self,
        create_env_fn: EnvBase,
        policy,
        frames_per_batch: int,
        total_frames: int = -1,
        cuda_graph: bool = True,
        **unused,
    ):
        super().__init__(create_env_fn, policy, frames_per_batch, total_frames)
        self.device = self.env.device
        self.cuda_graph = bool(cuda_graph) and self.device is not None and self.device.type == "cuda"
        if self.cuda_graph and not isinstance(self.env, SyncFreeResetEnv):
            raise ValueError(
                f"a CUDA-graph rollout cannot wait for the GPU, so the env must reset without host syncs: "
                f"got {type(self.env).__name__}, expected SyncFreeResetEnv (set sync_free_reset=true, or "
                f"algo.collector.cuda_graph=false)"
            )
        self._graph: torch.cuda.CUDAGraph | None = None

    # ------------------------------------------------------------------------------------ one rollout
    def _rollout_steps(self) -> None:
        """The rollout as the graph records it: reads `_carrier`, writes `_storage` and `_carrier`."""
        carrier = self._carrier.copy()  # a new container of the same tensors: the policy's writes stay local
        with set_exploration_type(ExplorationType.RANDOM):
            for t in range(self.num_steps):
                out, carrier = self.env.step_and_maybe_reset(self.policy(carrier))
                if self._storage is None:  # first (eager) rollout: allocate once
                    self._storage = out.unsqueeze(-1).expand(*out.shape, self.num_steps).clone()
                self._storage[..., t] = out
        self._carrier.update_(carrier.select(*self._carrier.keys(True, True)))

    def _capture(self) -> None:
        # every draw inside the step (commands, pushes, resets, curriculum, noise, delays, randomization) comes
        # from the env's generator; torch registers its default one (the policy's sampling) itself
        generator = self.env.base_env.generator
        self._graph = self.env.base_env.sim.capture(self._rollout_steps, generators=(generator,))

    @torch.no_grad()
    def rollout(self) -> TensorDictBase:
        if not self.cuda_graph or self._storage is None:
            self._rollout_steps()  # CPU, debugging, or the first CUDA rollout (compiles, warms up)
            return self._storage
        if self._graph is None:
            self._capture()  # records only: the env's state changes when the graph is replayed
        self._graph.replay()
        return self._storage

    def shutdown(self) -> None:
        self._graph = None
        super().shutdown()
