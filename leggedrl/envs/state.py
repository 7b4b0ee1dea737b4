"""The robots' state as the rewards, observations and statistics read it: one declared structure.

Every field is a batched tensor, one row per world. The base pose, its angular velocity and the torques are
views of the simulation's memory (no copy), and so are the joint positions and velocities and the contact forces
where the robot's joints and sensors are one run of columns (`column_view`; every shipped robot). The others are
buffers the env allocates once and writes in place after every step and reset, never rebinds: a captured rollout
(leggedrl/collectors/graphed.py) replays the addresses it recorded, so a rebound buffer would freeze or fork the
state without an error (tests/collectors/test_graphed.py checks it).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import torch
from torch import Tensor


@dataclass(eq=False)
class RobotState:
    # views of the simulation (MuJoCo's free joint: position and quaternion in the world frame,
    # angular velocity in the base frame)
    base_pos: Tensor  # (N, 3) [m]
    base_quat: Tensor  # (N, 4) w, x, y, z
    base_ang_vel: Tensor  # (N, 3) [rad/s], base frame
    torques: Tensor  # (N, J) [N m], the last physics substep's actuator forces
    # derived from the simulation after every step and reset (`DERIVED`); the joints and forces are views of its
    # memory instead where they are one run of columns (`column_view`)
    base_lin_vel: Tensor  # (N, 3) [m/s], base frame
    projected_gravity: Tensor  # (N, 3) gravity's direction in the base frame
    joint_pos: Tensor  # (N, J) [rad], in the robot file's joint order
    joint_vel: Tensor  # (N, J) [rad/s]
    foot_forces: Tensor  # (N, F, 3) [N], net contact force per foot geom
    penalized_forces: Tensor  # (N, P, 3) [N], thighs, calves, ...
    termination_forces: Tensor  # (N, B, 3) [N], the base
    base_height: Tensor  # (N,) [m] above the terrain under the base
    # kept by the env across steps
    actions: Tensor  # (N, J) the policy's last (clipped) action
    last_actions: Tensor  # (N, J) the one before
    last_joint_vel: Tensor  # (N, J) [rad/s] at the previous step
    feet_air_time: Tensor  # (N, F) [s] since each foot left the ground
    first_contact: Tensor  # (N, F) 1.0 on the step a foot touches down
    last_foot_contact: Tensor  # (N, F) bool, the previous step's raw contact
    filtered_contact: Tensor  # (N, F) bool, contact now or at the previous step
    episode_length: Tensor  # (N,) int64, policy steps into the episode
    episode_return: Tensor  # (N,) sum of rewards in the episode
    terminated: Tensor  # (N,) bool, ended by a failure at this step
    measured_heights: Tensor  # (N, H) [m] terrain heights under the scan points (H >= 1)

    DERIVED: ClassVar[tuple[str, ...]] = (
        "base_lin_vel",
        "projected_gravity",
        "joint_pos",
        "joint_vel",
        "foot_forces",
        "penalized_forces",
        "termination_forces",
        "base_height",
    )

    @classmethod
    def allocate(
        cls,
        views: Mapping[str, Tensor],
        derived: Mapping[str, Tensor],
        num_joints: int,
        num_feet: int,
        num_height_points: int,
    ) -> RobotState:
        """The state around the simulation's `views`, with the `derived` values' shapes, everything else zero."""
        n, dev = next(iter(views.values())).shape[0], next(iter(views.values())).device
        f32 = dict(dtype=torch.float32, device=dev)
        kept = {
            "actions": torch.zeros(n, num_joints, **f32),
            "last_actions": torch.zeros(n, num_joints, **f32),
            "last_joint_vel": torch.zeros(n, num_joints, **f32),
            "feet_air_time": torch.zeros(n, num_feet, **f32),
            "first_contact": torch.zeros(n, num_feet, **f32),
            "last_foot_contact": torch.zeros(n, num_feet, dtype=torch.bool, device=dev),
            "filtered_contact": torch.zeros(n, num_feet, dtype=torch.bool, device=dev),
            "episode_length": torch.zeros(n, dtype=torch.long, device=dev),
            "episode_return": torch.zeros(n, **f32),
            "terminated": torch.zeros(n, dtype=torch.bool, device=dev),
            "measured_heights": torch.zeros(n, max(num_height_points, 1), **f32),
        }
        return cls(**views, **{k: v.clone() for k, v in derived.items()}, **kept)

    def refresh(self, derived: Mapping[str, Tensor]) -> None:
        """Write freshly derived values into their buffers, in place."""
        for name, value in derived.items():
            getattr(self, name).copy_(value)

    def tensors(self) -> dict[str, Tensor]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


def column_view(source: Tensor, index: Tensor) -> Tensor | None:
    """`source[:, index]` as a view of `source` when `index` (any shape) lists one run of consecutive columns in
    order, else None. A view is always current and costs nothing per step; a gather is two kernels (index, copy)
    every time the state is refreshed."""
    flat = torch.as_tensor(index).flatten().cpu()
    first = int(flat[0]) if flat.numel() else 0
    if not torch.equal(flat, torch.arange(first, first + flat.numel())):
        return None
    return source[:, first : first + flat.numel()].unflatten(1, tuple(index.shape))
