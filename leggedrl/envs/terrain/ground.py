"""What the robots stand on: the flat plane, or a procedural heightfield with a curriculum.

Every ground answers the same questions for the env: add yourself to the MuJoCo spec, where does
each robot start, how high is the terrain under these points, and what happens at a reset
(the terrain curriculum). One terrain is shared by all worlds; robots of different worlds never
collide, so on the plane they can all start at the origin.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import mujoco
import torch

from leggedrl.envs.scene import plane_ground


class PlaneGround:
    """legged_gym's 'plane' terrain: no curriculum, heights are zero everywhere."""

    has_heights = False

    def __init__(self, cfg: Mapping[str, Any], num_envs: int, device: torch.device, generator: torch.Generator):
        self.num_envs = num_envs
        self.device = device
        self.origins = torch.zeros(num_envs, 3, device=device)
        self.spawn_xy_noise = 0.0  # legged_gym resets plane envs exactly to their origin

    def add_to_spec(self, spec: mujoco.MjSpec) -> None:
        plane_ground(spec)

    def heights(self, points_xy: torch.Tensor) -> torch.Tensor:
        return torch.zeros(points_xy.shape[:-1], device=points_xy.device)

    def on_reset(
        self, mask: torch.Tensor, base_xy: torch.Tensor, command_xy: torch.Tensor, episode_length_s: float
    ) -> None:
        """No curriculum on the plane."""

    def stats(self) -> dict[str, torch.Tensor]:
        return {}

    def state_dict(self) -> dict[str, torch.Tensor]:
        return {}  # nothing to resume on the plane

    def load_state_dict(self, state: Mapping[str, torch.Tensor]) -> None:
        pass


GROUNDS = {"plane": PlaneGround}


def make_ground(cfg: Mapping[str, Any], num_envs: int, device: torch.device, generator: torch.Generator):
    kind = cfg.get("kind", "plane")
    if kind == "heightfield":
        from leggedrl.envs.terrain.heightfield_ground import HeightfieldGround

        return HeightfieldGround(cfg, num_envs, device, generator)
    if kind not in GROUNDS:
        raise ValueError(f"terrain.kind={kind!r} is not one of {sorted([*GROUNDS, 'heightfield'])}")
    return GROUNDS[kind](cfg, num_envs, device, generator)
