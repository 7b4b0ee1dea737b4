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
        self.overflow_names = list(overflow_bits)
        self._overflow_bits = torch.tensor(list(overflow_bits.values()), dtype=torch.int32, device=device)
        self.unstable = torch.zeros(num_envs, dtype=torch.bool, device=device)  # this step's worlds (N,)
        # worlds whose episode began with a staggered step counter (`stagger`): it times out early, so its sums
        # cover less than an episode; counted apart when it ends, so that a reader can tell such iterations
        self.staggered = torch.zeros(num_envs, dtype=torch.bool, device=device)
        # All totals in one buffer, so that each update is one masked sum and one add (a handful of kernels
        # per step, not one per total), read and cleared once per iteration. Per finished episode: the reward
        # terms' sums, why it ended (TERMINATIONS), then episodes, return, length, staggered ones; per step: unstable
        # worlds, overflowed worlds, heightfield overflows at a fall (not unstable), worlds per overflow type (a world
        # can raise several: which buffer to enlarge).
        n_terms = len(term_names)
        self._totals = torch.zeros(n_terms + len(TERMINATIONS) + 7 + len(overflow_bits), device=device)
        self._per_episode = self._totals[: n_terms + len(TERMINATIONS) + 4]
        self._per_step = self._totals[n_terms + len(TERMINATIONS) + 4 :]

    def stagger(self) -> None:
        """Every world's episode now begins with a staggered step counter (a full reset of a run or a resume)."""
        self.staggered.fill_(True)

    def record(self, mask: torch.Tensor, env: LeggedEnv) -> None:
        """Add the episodes of the worlds in `mask` (bool (N,)), which end now."""
        terminated = env.state.terminated
        per_world = torch.cat(
            (
                env.reward_fn.episode_sums,
                # unstable beats base contact (both terminate); a time-out ended without terminating
                torch.stack((terminated & ~self.unstable, ~terminated, self.unstable), 1),
                mask.unsqueeze(1),  # one episode each: times the mask below, their count
                env.state.episode_return.unsqueeze(1),
                env.state.episode_length.unsqueeze(1),
                self.staggered.unsqueeze(1),
            ),
            dim=1,
        ).to(self._totals.dtype)
        self._per_episode += (per_world * mask.unsqueeze(1)).sum(0)
        self.staggered &= ~mask  # in place: a captured rollout replays on these buffers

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
        by_type = (overflow_bits.unsqueeze(1) & self._overflow_bits) != 0
        per_world = torch.cat((torch.stack((unstable, overflowed, hfield_at_fall), 1), by_type), dim=1)
        self._per_step += per_world.sum(0)

    def pop(self, episode_length_s: float) -> dict[str, float]:
        values = self._totals.tolist()
        n_terms, n_ends = len(self.term_names), len(TERMINATIONS)
        terms, ends = values[:n_terms], values[n_terms : n_terms + n_ends]
        count, ret, length, staggered, unstable, overflow, at_fall = values[n_terms + n_ends : n_terms + n_ends + 7]
        by_type = values[n_terms + n_ends + 7 :]
        out = {"unstable_worlds": unstable, "overflow_worlds": overflow, "finished_episodes": count}
        out["staggered_episodes"] = staggered
        out["hfield_overflow_at_fall"] = at_fall
        out.update({f"termination/{name}": v for name, v in zip(TERMINATIONS, ends)})
        out.update({f"overflow_worlds/{name}": v for name, v in zip(self.overflow_names, by_type)})
        if count > 0:
            # legged_gym's per-second rate: episode sum / episode duration limit
            out.update({f"rew_{k}": v / count / episode_length_s for k, v in zip(self.term_names, terms)})
            out["mean_return"] = ret / count
            out["mean_episode_length"] = length / count
        self._totals.zero_()
        return out
