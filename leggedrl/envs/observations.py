"""The policy observation: legged_gym's 48-d proprioceptive layout (+ the 187-point height scan).

| slice | content                                   | scale (obs_scales)   |
|-------|-------------------------------------------|----------------------|
| 0:3   | base linear velocity, base frame          | lin_vel   (2.0)      |
| 3:6   | base angular velocity, base frame         | ang_vel   (0.25)     |
| 6:9   | projected gravity (unit, base frame)      | 1                    |
| 9:12  | commands vx, vy, yaw rate                 | lin, lin, ang        |
| 12:24 | joint positions - default                 | dof_pos   (1.0)      |
| 24:36 | joint velocities                          | dof_vel   (0.05)     |
| 36:48 | last actions (clipped policy output)      | 1                    |
| 48:   | clip(base_z - 0.5 - h, -1, 1)             | height_measurements  |

The layout is data (`observation_layout`) so the noise transform, exporters and tests read the same
slices the env writes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import torch

if TYPE_CHECKING:  # pragma: no cover
    from leggedrl.envs.legged_env import LeggedEnv

# legged_gym's height scan: clip(base_z - OFFSET - terrain_z, -CLIP, CLIP) [m], then the obs scale
HEIGHT_SCAN_OFFSET = 0.5
HEIGHT_SCAN_CLIP = 1.0


def observation_layout(num_joints: int, num_height_points: int) -> dict[str, slice]:
    """Name -> slice of the observation vector, in order."""
    sizes = {
        "base_lin_vel": 3,
        "base_ang_vel": 3,
        "projected_gravity": 3,
        "commands": 3,
        "joint_pos": num_joints,
        "joint_vel": num_joints,
        "actions": num_joints,
    }
    if num_height_points:
        sizes["height_scan"] = num_height_points
    layout, start = {}, 0
    for name, size in sizes.items():
        layout[name] = slice(start, start + size)
        start += size
    return layout


def per_element(layout: Mapping[str, slice], values: Mapping[str, float], default: float = 0.0) -> torch.Tensor:
    """Expand one number per layout entry into a vector over the whole observation."""
    unknown = sorted(set(values) - set(layout))
    if unknown:
        raise ValueError(f"unknown observation components {unknown}; the layout has {list(layout)}")
    size = max(s.stop for s in layout.values())
    out = torch.full((size,), float(default))
    for name, s in layout.items():
        out[s] = float(values.get(name, default))
    return out


def command_scale(obs_scales: Mapping[str, Any]) -> torch.Tensor:
    return torch.tensor([obs_scales["lin_vel"], obs_scales["lin_vel"], obs_scales["ang_vel"]])


def write_observation(env: LeggedEnv, out: torch.Tensor) -> torch.Tensor:
    """Fill the preallocated (N, D) buffer `out` from the env state and clip it."""
    s, lay = env.obs_scales, env.obs_layout
    out[:, lay["base_lin_vel"]] = env.state.base_lin_vel * s["lin_vel"]
    out[:, lay["base_ang_vel"]] = env.state.base_ang_vel * s["ang_vel"]
    out[:, lay["projected_gravity"]] = env.state.projected_gravity
    out[:, lay["commands"]] = env.commands.velocity * env.command_obs_scale
    out[:, lay["joint_pos"]] = (env.state.joint_pos - env.default_joint_pos) * s["dof_pos"]
    out[:, lay["joint_vel"]] = env.state.joint_vel * s["dof_vel"]
    out[:, lay["actions"]] = env.state.actions
    if "height_scan" in lay:
        heights = env.state.base_pos[:, 2:3] - HEIGHT_SCAN_OFFSET - env.state.measured_heights
        out[:, lay["height_scan"]] = heights.clamp(-HEIGHT_SCAN_CLIP, HEIGHT_SCAN_CLIP) * s["height_measurements"]
    # A blown-up world must not poison the batch; it is reset and counted by the env.
    torch.nan_to_num_(out, nan=0.0, posinf=0.0, neginf=0.0)
    return out.clamp_(-env.clip_observations, env.clip_observations)
