"""Batched rotation helpers (quaternions are MuJoCo's w, x, y, z)."""

from __future__ import annotations

import math

import torch


def quat_rotate_inverse(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate world-frame vectors `v` (..., 3) into the frame of unit quaternions `q` (..., 4)."""
    w, xyz = q[..., :1], q[..., 1:]
    t = 2.0 * torch.cross(xyz, v, dim=-1)
    return v - w * t + torch.cross(xyz, t, dim=-1)


def quat_rotate(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate body-frame vectors `v` (..., 3) into the world frame."""
    w, xyz = q[..., :1], q[..., 1:]
    t = 2.0 * torch.cross(xyz, v, dim=-1)
    return v + w * t + torch.cross(xyz, t, dim=-1)


def yaw_from_quat(q: torch.Tensor) -> torch.Tensor:
    """Heading: the angle of the body x-axis projected on the world xy-plane."""
    w, x, y, z = q.unbind(-1)
    # atan2(2(wz + xy), 1 - 2(y² + z²)) with both arguments halved (atan2 ignores a positive factor):
    # six kernels instead of ten, twice per step
    return torch.atan2(torch.addcmul(x * y, w, z), 0.5 - torch.addcmul(y * y, z, z))


def wrap_to_pi(angle: torch.Tensor) -> torch.Tensor:
    return torch.remainder(angle + math.pi, 2.0 * math.pi) - math.pi
