"""Device-side accumulators of finished episodes, read once per training iteration (one host sync)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch

if TYPE_CHECKING:  # pragma: no cover
    from leggedrl.envs.legged_env import LeggedEnv


class EpisodeStats:
    """Device-side accumulators of finished episodes, read once per iteration."""

    def __init__(self, term_names: list[str], device: torch.device):
        self.term_names = term_names
        self.term_sums = torch.zeros(len(term_names), device=device)
        self.scalars = torch.zeros(5, device=device)  # episodes, return, length, unstable, overflow

    def record(self, mask: torch.Tensor, env: "LeggedEnv") -> None:
        m = mask.float()
        self.term_sums += (env.reward_fn.episode_sums * m.unsqueeze(1)).sum(0)
        self.scalars[0] += m.sum()
        self.scalars[1] += (env.episode_return * m).sum()
        self.scalars[2] += (env.episode_length.float() * m).sum()

    def count_unstable(self, unstable: torch.Tensor, overflow: torch.Tensor) -> None:
        self.scalars[3] += unstable.sum()
        self.scalars[4] += overflow.sum()

    def pop(self, episode_length_s: float) -> dict[str, float]:
        values = torch.cat([self.term_sums, self.scalars]).tolist()
        terms, (count, ret, length, unstable, overflow) = values[: len(self.term_names)], values[-5:]
        out = {"unstable_worlds": unstable, "overflow_worlds": overflow, "finished_episodes": count}
        if count > 0:
            # legged_gym's per-second rate: episode sum / episode duration limit
            out.update({f"rew_{k}": v / count / episode_length_s for k, v in zip(self.term_names, terms)})
            out["mean_return"] = ret / count
            out["mean_episode_length"] = length / count
        self.term_sums.zero_()
        self.scalars.zero_()
        return out
