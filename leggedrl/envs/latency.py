"""Action and observation latency, randomised per world at every reset (`env.latency` in conf/train.yaml).

- Action delay, in physics substeps: the joint target a drive tracks at a substep is the one that was
  current `d` substeps earlier, so a new action acts `d` substeps into the decimation loop and the
  previous target is held until then (Isaac Lab's delayed PD actuator). A `d` above `decimation` reaches
  into the policy step before the previous one.
- Observation delay, in policy steps: the policy sees the observation of `d` steps ago.

Both are a `DelayLine`: per world, the last `high + 1` values pushed, newest first, in one preallocated
buffer written in place, and each world's delay `d`, drawn uniformly in [low, high] from the env's
generator when the world is reset; reading is one `torch.gather`. No host reads and no rebinding, so
the env step stays capturable in a CUDA graph. After a reset a world's line is filled with its
initial value (the reset's joint targets, its first observation), so it never reads stale values of
the previous episode. `high == 0` (the default) builds nothing: the env step is exactly the undelayed one.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import torch


def delay_range(field: str, value: Sequence[int] | None) -> tuple[int, int]:
    """(low, high) from `[low, high]`, checked; None means no delay."""
    if value is None:
        return 0, 0
    values = list(value)
    if len(values) != 2 or not all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        raise ValueError(f"{field}={values!r} is invalid: it must be [low, high], two integers")
    low, high = values
    if not 0 <= low <= high:
        raise ValueError(f"{field}=[{low}, {high}] is invalid: it must satisfy 0 <= low <= high")
    return low, high


class DelayLine:
    """Per world, the last `high + 1` values of width `width` (newest first) and a delay `d` in [low, high]:
    `read_into` gives each world the value pushed `d` pushes ago."""

    def __init__(
        self, low: int, high: int, num_envs: int, width: int, device: torch.device, generator: torch.Generator
    ):
        self.low, self.high = low, high
        self.generator = generator
        self.values = torch.zeros(num_envs, high + 1, width, device=device)
        self.delay = torch.full((num_envs,), low, dtype=torch.long, device=device)

    def push(self, value: torch.Tensor) -> None:
        self.values[:, 1:] = self.values[:, :-1].clone()  # one slot older (overlapping: copy first)
        self.values[:, 0] = value

    def read_into(self, out: torch.Tensor) -> torch.Tensor:
        n, _, width = self.values.shape
        index = self.delay.view(n, 1, 1).expand(n, 1, width)
        return out.copy_(torch.gather(self.values, 1, index).squeeze(1))

    def reset(self, mask: torch.Tensor, value: torch.Tensor) -> None:
        """Fill the masked worlds' lines with `value` and draw their delays; the others are untouched."""
        fill = value.unsqueeze(1).expand_as(self.values)
        self.values.copy_(torch.where(mask.view(-1, 1, 1), fill, self.values))
        if self.high > self.low:  # a fixed delay draws nothing, so the env's random stream stays the same
            n = self.delay.shape[0]
            drawn = torch.randint(self.low, self.high + 1, (n,), device=self.delay.device, generator=self.generator)
            self.delay.copy_(torch.where(mask, drawn, self.delay))


class ActionDelay(DelayLine):
    """Joint targets delayed by `d` physics substeps; `applied` is what the drives track."""

    def __init__(self, low, high, num_envs, num_joints, device, generator):
        super().__init__(low, high, num_envs, num_joints, device, generator)
        self.applied = torch.zeros(num_envs, num_joints, device=device)

    def substep_hook(
        self, targets: torch.Tensor, ctrl: torch.Tensor, drive: Callable[[], None] | None
    ) -> Callable[[], None]:
        """Run before every physics substep: push the current `targets`, read the delayed ones into
        `applied`, then `drive()` (an actuator net reading `applied`) or, for PD servos, write them to `ctrl`."""

        def delayed_substep() -> None:
            with torch.no_grad():
                self.push(targets)
                self.read_into(self.applied)
                if drive is None:
                    ctrl.copy_(self.applied)
                else:
                    drive()

        return delayed_substep

    def reset(self, mask: torch.Tensor, value: torch.Tensor) -> None:
        super().reset(mask, value)
        self.applied.copy_(torch.where(mask.view(-1, 1), value, self.applied))


class ObservationDelay(DelayLine):
    """Observations delayed by `d` policy steps, applied in place to the env's observation buffer."""

    def step_(self, obs: torch.Tensor) -> torch.Tensor:
        """Push this step's observation; `obs` becomes the one each world sees (d steps old)."""
        self.push(obs)
        return self.read_into(obs)

    def reset_(self, mask: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """The reset worlds start over from `obs` (their first observation); every world's `obs` becomes
        what it sees now (the others: their delayed observation, unchanged by this reset)."""
        self.reset(mask, obs)
        return self.read_into(obs)


def make_delays(
    latency: Mapping[str, Any] | None,
    num_envs: int,
    num_joints: int,
    obs_dim: int,
    device: torch.device,
    generator: torch.Generator,
) -> tuple[ActionDelay | None, ObservationDelay | None]:
    """The env's action and observation delay lines from `env.latency`; None for each that is off (high == 0)."""
    latency = dict(latency or {})
    known = {"action_delay_steps", "observation_delay_steps"}
    unknown = sorted(set(latency) - known)
    if unknown:
        raise ValueError(f"unknown env.latency keys {unknown}; valid: {sorted(known)}")
    action = delay_range("env.latency.action_delay_steps", latency.get("action_delay_steps"))
    observation = delay_range("env.latency.observation_delay_steps", latency.get("observation_delay_steps"))
    return (
        ActionDelay(*action, num_envs, num_joints, device, generator) if action[1] > 0 else None,
        ObservationDelay(*observation, num_envs, obs_dim, device, generator) if observation[1] > 0 else None,
    )
