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


def observation_scale(
    layout: Mapping[str, slice], obs_scales: Mapping[str, Any], dtype: torch.dtype = torch.float32
) -> torch.Tensor:
    """Per-element scale of the observation vector (the table above), over `layout`."""
    size = max(s.stop for s in layout.values())
    scale = torch.ones(size, dtype=dtype)  # projected gravity and the last actions are not scaled
    scale[layout["base_lin_vel"]] = float(obs_scales["lin_vel"])
    scale[layout["base_ang_vel"]] = float(obs_scales["ang_vel"])
    scale[layout["commands"]] = command_scale(obs_scales)
    scale[layout["joint_pos"]] = float(obs_scales["dof_pos"])
    scale[layout["joint_vel"]] = float(obs_scales["dof_vel"])
    if "height_scan" in layout:
        scale[layout["height_scan"]] = float(obs_scales["height_measurements"])
    return scale


def write_observation(env: LeggedEnv, out: torch.Tensor) -> torch.Tensor:
    """Fill the preallocated (N, D) buffer `out` from the env state and clip it.

    One concatenation and one multiplication by the per-element scale (`env.obs_scale`) instead of a
    scaled copy per component: a dozen fewer operators in each step and reset, the same numbers.
    """
    st = env.state
    parts = {
        "base_lin_vel": st.base_lin_vel,
        "base_ang_vel": st.base_ang_vel,
        "projected_gravity": st.projected_gravity,
        "commands": env.commands.velocity,
        "joint_pos": st.joint_pos - env.default_joint_pos,
        "joint_vel": st.joint_vel,
        "actions": st.actions,
    }
    if "height_scan" in env.obs_layout:
        heights = st.base_pos[:, 2:3] - HEIGHT_SCAN_OFFSET - st.measured_heights
        parts["height_scan"] = heights.clamp(-HEIGHT_SCAN_CLIP, HEIGHT_SCAN_CLIP)
    parts = [parts[name] for name in env.obs_layout]  # in the layout's order, which the scale vector follows
    torch.cat(parts, dim=1, out=out)
    out.mul_(env.obs_scale)
    return finite_and_clipped_(out, env.clip_observations)


def finite_and_clipped_(out: torch.Tensor, clip: float) -> torch.Tensor:
    """`out` in place with non-finite entries 0 and the rest within ±`clip`: a blown-up world must not poison the
    batch (the env resets and counts it)."""
    torch.nan_to_num_(out, nan=0.0, posinf=0.0, neginf=0.0)
    return out.clamp_(-clip, clip)
