"""Device-side accumulators of finished episodes, read once per training iteration (one host sync)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch

if TYPE_CHECKING:  # pragma: no cover
    from leggedrl.envs.legged_env import LeggedEnv


# Why episodes end, in the order of the counts: unstable beats base contact (both terminate), time-out
# is an episode that ended without terminating (truncated).
TERMINATIONS = ("base_contact", "time_out", "unstable")


class EpisodeStats:
    """Device-side accumulators of finished episodes, read once per iteration."""

    def __init__(self, term_names: list[str], device: torch.device, overflow_bits: dict[str, int], num_envs: int):
        self.term_names = term_names
        self.terminations = torch.zeros(len(TERMINATIONS), device=device)
        self.unstable = torch.zeros(num_envs, dtype=torch.bool, device=device)  # this step's worlds (N,)
        self.term_sums = torch.zeros(len(term_names), device=device)
        # episodes, return, length, unstable, overflow, heightfield overflows at a fall (not unstable)
        self.scalars = torch.zeros(6, device=device)
        # worlds per overflow type (a world can raise several): which buffer to enlarge
        self.overflow_names = list(overflow_bits)
        self._overflow_bits = torch.tensor(list(overflow_bits.values()), dtype=torch.int32, device=device)
        self.overflow_counts = torch.zeros(len(overflow_bits), device=device)

    def record(self, mask: torch.Tensor, env: LeggedEnv) -> None:
        m = mask.float()
        self.term_sums += (env.reward_fn.episode_sums * m.unsqueeze(1)).sum(0)
        self.scalars[0] += m.sum()
        self.scalars[1] += (env.state.episode_return * m).sum()
        self.scalars[2] += (env.state.episode_length.float() * m).sum()
        unstable = mask & self.unstable
        base_contact = mask & env.state.terminated & ~self.unstable
        self.terminations += torch.stack([base_contact.sum(), (mask & ~env.state.terminated).sum(), unstable.sum()])

    def count_unstable(
        self,
        unstable: torch.Tensor,
        overflowed: torch.Tensor,
        overflow_bits: torch.Tensor,
        hfield_at_fall: torch.Tensor,
    ) -> None:
        """unstable, overflowed, hfield_at_fall: bool (N,); overflow_bits: the fatal overflow bits each world
        raised (int (N,))."""
        self.unstable.copy_(unstable)
        self.scalars[3] += unstable.sum()
        self.scalars[4] += overflowed.sum()
        self.scalars[5] += hfield_at_fall.sum()
        self.overflow_counts += ((overflow_bits.unsqueeze(1) & self._overflow_bits) != 0).sum(0)

    def pop(self, episode_length_s: float) -> dict[str, float]:
        values = torch.cat([self.term_sums, self.overflow_counts, self.terminations, self.scalars]).tolist()
        n_terms, n_types = len(self.term_names), len(self.overflow_names)
        terms, by_type = values[:n_terms], values[n_terms : n_terms + n_types]
        ends = values[n_terms + n_types : n_terms + n_types + len(TERMINATIONS)]
        count, ret, length, unstable, overflow, at_fall = values[-6:]
        out = {"unstable_worlds": unstable, "overflow_worlds": overflow, "finished_episodes": count}
        out["hfield_overflow_at_fall"] = at_fall
        out.update({f"termination/{name}": v for name, v in zip(TERMINATIONS, ends)})
        out.update({f"overflow_worlds/{name}": v for name, v in zip(self.overflow_names, by_type)})
        if count > 0:
            # legged_gym's per-second rate: episode sum / episode duration limit
            out.update({f"rew_{k}": v / count / episode_length_s for k, v in zip(self.term_names, terms)})
            out["mean_return"] = ret / count
            out["mean_episode_length"] = length / count
        self.term_sums.zero_()
        self.overflow_counts.zero_()
        self.terminations.zero_()
        self.scalars.zero_()
        return out
