"""A lean rollout collector: the same contract as torchrl's `Collector`, fewer moving parts.

It runs `policy -> env.step_and_maybe_reset` for `frames_per_batch / num_envs` steps and copies
each step into one preallocated [num_envs, time] TensorDict, so no per-iteration allocation and no
trajectory-id bookkeeping. Select it with `algo/collector=lean`; `algo/collector=torchrl` uses
torchrl's `Collector`. `benchmarks/throughput.py` measures both.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type


class LeanCollector:
    def __init__(self, create_env_fn: EnvBase, policy, frames_per_batch: int, total_frames: int = -1, **unused):
        self.env = create_env_fn
        self.policy = policy
        num_envs = self.env.batch_size.numel()
        if frames_per_batch % num_envs:
            raise ValueError(f"frames_per_batch={frames_per_batch} is not a multiple of num_envs={num_envs}")
        self.num_steps = frames_per_batch // num_envs
        self.total_frames = total_frames
        self._carrier = self.env.reset()
        self._storage: TensorDictBase | None = None

    @torch.no_grad()
    def rollout(self) -> TensorDictBase:
        with set_exploration_type(ExplorationType.RANDOM):
            for t in range(self.num_steps):
                td = self.policy(self._carrier)
                out, self._carrier = self.env.step_and_maybe_reset(td)
                if self._storage is None:
                    self._storage = out.unsqueeze(-1).expand(*out.shape, self.num_steps).clone()
                self._storage[..., t] = out
        return self._storage

    def __iter__(self):
        frames = 0
        while self.total_frames < 0 or frames < self.total_frames:
            batch = self.rollout()
            frames += batch.numel()
            yield batch

    def update_policy_weights_(self, *args, **kwargs) -> None:
        """The policy is used in place: nothing to copy."""

    def shutdown(self) -> None:
        self._storage = None
