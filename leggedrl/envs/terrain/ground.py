"""What the robots stand on: the flat plane, or a procedural heightfield with a curriculum.

Every ground answers the same questions for the env: add yourself to the MuJoCo spec, where does
each robot start, how high is the terrain under these points, and what happens at a reset
(the terrain curriculum). One terrain is shared by all worlds; robots of different worlds never
collide, so on the plane they can all start at the origin.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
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

    def surface_samples(self) -> tuple[torch.Tensor, float, float]:
        """The ground as samples (heights (X, Y) [m], origin, spacing): sample (i, j) lies at (i, j) * spacing -
        origin. The plane: one flat cell 10 km a side, centred on the world's origin."""
        return torch.zeros(2, 2, device=self.device), 5000.0, 10000.0

    def height_scan(
        self, local_points: torch.Tensor, base_pos: torch.Tensor, base_quat: torch.Tensor, out: torch.Tensor
    ) -> Callable[[], None]:
        """The scan of a plane: `out` holds zeros and keeps them, so a scan does nothing."""
        out.zero_()
        return lambda: None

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


# The old `terrain.kind` strings (configs of runs made before `terrain.ground`), by class path.
LEGACY_KINDS = {
    "plane": "leggedrl.envs.terrain.ground.PlaneGround",
    "heightfield": "leggedrl.envs.terrain.heightfield_ground.HeightfieldGround",
}


def ground_class(cfg: Mapping[str, Any]) -> type:
    """The ground class a terrain config names in `ground._target_` (or the old `kind`), not built."""
    from hydra.utils import get_class

    ground = cfg.get("ground")
    if ground is None:
        kind = cfg.get("kind", "plane")
        if kind not in LEGACY_KINDS:
            raise ValueError(f"terrain.kind={kind!r} is not one of {sorted(LEGACY_KINDS)}")
        return get_class(LEGACY_KINDS[kind])
    if isinstance(ground, Mapping):
        return get_class(ground["_target_"])
    return ground.func if hasattr(ground, "func") else ground  # already instantiated (a partial)


def make_ground(cfg: Mapping[str, Any], num_envs: int, device: torch.device, generator: torch.Generator):
    """Build the ground `terrain.ground` names: a `_partial_` `_target_` called with the terrain config
    (`leggedrl.envs.terrain.ground.PlaneGround` or `...heightfield_ground.HeightfieldGround`)."""
    ground = cfg.get("ground")
    if ground is None or isinstance(ground, Mapping):
        ground = ground_class(cfg)  # a config node (or an old `kind`): the class takes the same arguments
    return ground(cfg, num_envs, device, generator)
