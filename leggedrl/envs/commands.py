"""Velocity commands: (lin_vel_x, lin_vel_y, yaw rate), optionally derived from a heading target.

legged_gym's rules: resampled at reset and every `resampling_time_s`; commands with a planar norm
at or below `zero_threshold` are zeroed (the robot must also learn to stand); in heading mode the
yaw-rate command follows 0.5 * heading error, clipped to the yaw-rate range.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch

from leggedrl.envs.math_utils import wrap_to_pi

HEADING_GAIN = 0.5  # yaw-rate command per radian of heading error (legged_gym)


class VelocityCommands:
    def __init__(self, cfg: Mapping[str, Any], num_envs: int, device: torch.device, generator: torch.Generator):
        self.ranges = {k: tuple(float(x) for x in v) for k, v in cfg["ranges"].items()}
        for key in ("lin_vel_x", "lin_vel_y", "ang_vel_yaw", "heading"):
            if key not in self.ranges:
                raise ValueError(f"env.commands.ranges needs {key!r}; got {sorted(self.ranges)}")
            lo, hi = self.ranges[key]
            if lo > hi:
                raise ValueError(f"env.commands.ranges.{key}: low {lo} > high {hi}")
        self.heading_command = bool(cfg["heading_command"])
        self.zero_threshold = float(cfg["zero_threshold"])
        self.generator = generator
        # columns: vx, vy, yaw rate (what the policy sees), heading target
        self.values = torch.zeros(num_envs, 4, device=device)
        bounds = torch.tensor(
            [self.ranges[k] for k in ("lin_vel_x", "lin_vel_y", "ang_vel_yaw", "heading")], device=device
        )
        self._low, self._span = bounds[:, 0], bounds[:, 1] - bounds[:, 0]

    @property
    def velocity(self) -> torch.Tensor:
        """(N, 3): the commanded vx, vy [m/s] and yaw rate [rad/s]."""
        return self.values[:, :3]

    def resample(self, mask: torch.Tensor) -> None:
        """Draw new commands for the worlds in `mask` (bool (N,)); others keep theirs."""
        # one draw for all four columns: this runs every policy step, so few kernels matter
        fresh = torch.rand(self.values.shape, device=self.values.device, generator=self.generator)
        fresh = torch.addcmul(self._low, fresh, self._span)
        small = torch.linalg.vector_norm(fresh[:, :2], dim=1) <= self.zero_threshold
        fresh[:, :2] *= (~small).unsqueeze(1)
        self.values.copy_(torch.where(mask.unsqueeze(1), fresh, self.values))

    def update_heading(self, heading: torch.Tensor) -> None:
        """In heading mode, steer the yaw-rate command towards the heading target."""
        if not self.heading_command:
            return
        lo, hi = self.ranges["ang_vel_yaw"]
        error = wrap_to_pi(self.values[:, 3] - heading)
        self.values[:, 2] = torch.clamp(HEADING_GAIN * error, lo, hi)
