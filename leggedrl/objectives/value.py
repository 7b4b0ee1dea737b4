"""Advantages with the three time-out treatments of the paper's ablation.

- "exact" (default): a time-out bootstraps with V(s_final), the critic's value of the true final
  observation the env returns in ("next", "observation"); a termination (fall) does not bootstrap.
- "rsl_rl": rsl_rl's approximation, r_t += gamma * V(s_t) at a time-out, and the time-out is then
  treated like a termination (GAE's `auto_reset_env=True` does exactly this).
- "none": time-outs are treated as terminations (no bootstrap at all).
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule
from torchrl.objectives.value import GAE

TIMEOUT_MODES = ("exact", "rsl_rl", "none")


class _GAEOfFiniteObservations(GAE):
    """TorchRL's GAE for an env whose observations are finite by construction (LeggedEnv zeroes a blown-up world's
    and resets it). TorchRL (0.15, torchrl/objectives/value/advantages.py) scans every next observation for NaN,
    the mark of a collector's missing entries, and its `if` on the result is a host read of the GPU per call."""

    @staticmethod
    def _sanitize_next_obs_nan(data: TensorDictBase, in_keys) -> TensorDictBase:
        return data


class TimeoutAwareGAE(torch.nn.Module):
    """GAE(gamma, lambda) over a [num_envs, time] batch, advantages normalised over the batch, with no host read
    (set `nan_next_observations` for a collector that marks missing next observations with NaN)."""

    def __init__(
        self,
        critic: TensorDictModule,
        gamma: float = 0.99,
        lmbda: float = 0.95,
        timeout_bootstrap: str = "exact",
        average_gae: bool = True,
        nan_next_observations: bool = False,
    ):
        super().__init__()
        if timeout_bootstrap not in TIMEOUT_MODES:
            raise ValueError(f"timeout_bootstrap={timeout_bootstrap!r} is not one of {TIMEOUT_MODES}")
        if not (0.0 <= gamma <= 1.0 and 0.0 <= lmbda <= 1.0):
            raise ValueError(f"gamma and lmbda must be in [0, 1], got gamma={gamma}, lmbda={lmbda}")
        self.mode = timeout_bootstrap
        # nan_next_observations: a collector that marks missing next observations with NaN needs TorchRL's scan
        self.gae = (GAE if nan_next_observations else _GAEOfFiniteObservations)(
            gamma=gamma,
            lmbda=lmbda,
            value_network=critic,
            average_gae=average_gae,
            auto_reset_env=(timeout_bootstrap == "rsl_rl"),
        )

    @torch.no_grad()
    def forward(self, batch: TensorDictBase) -> TensorDictBase:
        """Write `advantage`, `value_target` and `state_value` into `batch` (in place)."""
        if self.mode == "none":
            batch.set(("next", "terminated"), batch.get(("next", "done")).clone())
        return self.gae(batch)
