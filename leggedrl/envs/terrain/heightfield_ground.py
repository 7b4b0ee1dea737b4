"""The procedural terrain as the env's ground: one terrain shared by all worlds (a grid of MuJoCo
heightfield chunks), the robots' tiles and the game-inspired curriculum.

Every world has a terrain column (type) and row (level). Robots start at their tile's centre
(+- 1 m, as legged_gym). At each reset a robot that walked farther than half a tile is promoted,
one that covered less than half of what its command asked for is demoted, and a robot beyond the
top level loops back to a random level. Everything is batched on the device.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import mujoco
import numpy as np
import torch

from leggedrl.envs.scene import GROUND_CONAFFINITY, GROUND_CONTYPE, GROUND_FRICTION
from leggedrl.envs.terrain import curriculum
from leggedrl.envs.terrain.generation import HFIELD_CHUNK_M, HeightSampler, TerrainGrid, generate_terrain
from leggedrl.envs.terrain.height_scan import HeightScan

# How the flat border around the tiles is collided: as heightfield chunks like the tiles, or as four boxes
# (primitive collisions, and far fewer geoms for every robot geom to be paired with in the broadphase).
BORDER_GEOMS = ("hfield", "box")


class HeightfieldGround:
    has_heights = True

    def __init__(self, cfg: Mapping[str, Any], num_envs: int, device: torch.device, generator: torch.Generator):
        self.cfg = dict(cfg)
        self.grid: TerrainGrid = generate_terrain(cfg, int(cfg.get("seed", 0)))
        self.sampler = HeightSampler.from_grid(self.grid, device)
        self.device = device
        self.generator = generator
        self.curriculum = bool(cfg.get("curriculum", True)) and self.grid.curriculum
        # level_updates=false keeps the curriculum's layout (rows are difficulties) but every robot on the level it
        # starts on (max_init_level: 9 spreads them over all of them): the paper's parallelism study, whose reward must
        # not fall as the task gets harder for a better policy (conf/sweep/parallelism.yaml)
        self.level_updates = bool(cfg.get("level_updates", True))
        self.spawn_xy_noise = float(cfg.get("spawn_xy_noise", 1.0))
        self.tile_origins = torch.as_tensor(self.grid.origins, device=device)  # (rows, cols, 3)
        lo, hi = self.grid.level_range
        self.level_range = (lo, hi)
        self.cols = curriculum.assign_columns(num_envs, self.grid.num_cols, device)
        if self.curriculum:
            max_init = min(int(cfg.get("max_init_level", 5)), hi)
            self.levels = lo + curriculum.initial_levels(num_envs, max_init - lo, generator, device)
        else:
            self.levels = torch.randint(lo, hi + 1, (num_envs,), device=device, generator=generator)
        self.origins = self.tile_origins[self.levels, self.cols]
        self.col_types = torch.as_tensor(
            self.grid.col_types if self.grid.curriculum else self.grid.tile_types[0], device=device
        )
        # per type, since the last stats(): episodes that ended on the top level, and those that crossed it.
        # The mean level cannot tell a solved top level from one robots are stuck on (a solved curriculum sits at 6.0,
        # robots stuck on the top level lift it higher).
        self.top_episodes = torch.zeros(len(self.grid.type_names), device=device)
        self.top_crossed = torch.zeros_like(self.top_episodes)
        # the episodes running when a checkpoint's levels were restored: not judged at their end (below)
        self.unjudged = torch.zeros(num_envs, dtype=torch.bool, device=device)

    def add_to_spec(self, spec: mujoco.MjSpec) -> None:
        """One hfield geom per terrain chunk (small fields keep MJWarp's collision precise)."""
        chunk_m = float(self.cfg.get("hfield_chunk_m", HFIELD_CHUNK_M))
        border = str(self.cfg.get("border_geom", "box"))
        if border not in BORDER_GEOMS:
            raise ValueError(f"terrain.border_geom={border!r} is not one of {list(BORDER_GEOMS)}")
        boxes = border == "box"
        surface = dict(friction=list(GROUND_FRICTION), contype=GROUND_CONTYPE, conaffinity=GROUND_CONAFFINITY)
        for i, (centre, half) in enumerate(self.grid.flat_border_boxes() if boxes else []):
            spec.worldbody.add_geom(
                name=f"border_{i}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=list(half),
                pos=list(centre),
                **surface,
            )
        for i, hf in enumerate(self.grid.to_mujoco_hfields(chunk_m, flat_border_as_boxes=boxes)):
            spec.add_hfield(
                name=f"terrain_{i}",
                nrow=hf.nrow,
                ncol=hf.ncol,
                size=list(hf.size),
                userdata=hf.elevation.ravel().astype(np.float32).tolist(),
            )
            spec.worldbody.add_geom(
                name=f"ground_{i}",
                type=mujoco.mjtGeom.mjGEOM_HFIELD,
                hfieldname=f"terrain_{i}",
                pos=list(hf.pos),
                **surface,
            )

    def heights(self, points_xy: torch.Tensor) -> torch.Tensor:
        return self.sampler.sample(points_xy)

    def surface_samples(self) -> tuple[torch.Tensor, float, float]:
        """The heightfield's samples (heights (X, Y) [m], origin, spacing): sample (i, j) lies at (i, j) * spacing -
        origin."""
        return self.sampler.heights, self.grid.border_size, self.grid.horizontal_scale

    def height_scan(
        self, local_points: torch.Tensor, base_pos: torch.Tensor, base_quat: torch.Tensor, out: torch.Tensor
    ) -> Callable[[], None]:
        """A call that writes the heights under each base's yaw-rotated `local_points` into `out` (one kernel)."""
        return HeightScan(self.sampler, local_points, base_pos, base_quat, out)

    def on_reset(
        self, mask: torch.Tensor, base_xy: torch.Tensor, command_xy: torch.Tensor, episode_length_s: float
    ) -> None:
        """Apply the curriculum to the worlds being reset and move their origins."""
        if not (self.curriculum and self.level_updates):
            return
        distance = torch.linalg.vector_norm(base_xy - self.origins[:, :2], dim=1)
        # A resumed run's first episodes began with staggered step counters (the env's random initial episode
        # length), so most end by time-out seconds after the restart; judged against a full episode's distance
        # they would demote robots that walked well (each resume of 2026-12-25's A1 runs cost ~0.3 of mean level,
        # ~50 iterations of the curriculum's progress). Their levels stay. A fresh run judges its first episodes as
        # legged_gym does: its levels are a random start anyway.
        judged = mask & ~self.unjudged
        # in place: a captured rollout reads and writes these same buffers on every replay
        self.unjudged &= ~mask
        at_top = judged & (self.levels == self.grid.num_rows - 1)
        types = self.col_types[self.cols]
        self.top_episodes.index_add_(0, types, at_top.float())
        self.top_crossed.index_add_(0, types, (at_top & curriculum.walked_off(distance, self.grid.tile_length)).float())
        new_levels = curriculum.update_terrain_levels(
            self.levels,
            None,
            distance,
            torch.linalg.vector_norm(command_xy, dim=1),
            episode_length_s,
            self.grid.tile_length,
            self.grid.num_rows,
            judged,
            self.generator,
        )
        self.levels.copy_(new_levels)
        self.origins.copy_(self.tile_origins[self.levels, self.cols])

    def state_dict(self) -> dict[str, torch.Tensor]:
        """The curriculum's state (every robot's level), so a resumed run keeps its robots' levels."""
        return {"levels": self.levels.clone()}

    def load_state_dict(self, state: Mapping[str, torch.Tensor]) -> None:
        """Restore the levels; a robot's column is fixed by its index. Takes effect at each robot's
        next reset (call it before the first one for a clean start: the curriculum measures walked
        distance from `origins`); the episodes that reset starts leave the levels as they are when they end."""
        levels = torch.as_tensor(state["levels"], device=self.device).long()
        if levels.shape != self.levels.shape:
            raise ValueError(
                f"the saved curriculum holds {tuple(levels.shape)} robot levels, this env has "
                f"{tuple(self.levels.shape)} robots"
            )
        if levels.numel() and (int(levels.min()) < 0 or int(levels.max()) >= self.grid.num_rows):
            raise ValueError(
                f"saved terrain levels span [{int(levels.min())}, {int(levels.max())}], outside "
                f"this terrain's 0..{self.grid.num_rows - 1}"
            )
        self.levels.copy_(levels)
        self.origins.copy_(self.tile_origins[self.levels, self.cols])
        self.unjudged.fill_(True)

    def place(self, rows: torch.Tensor, cols: torch.Tensor) -> None:
        """Put world i exactly at the centre of tile (rows[i], cols[i]) from its next reset on, and switch
        the curriculum off so that no reset moves it (evaluation, play)."""
        rows, cols = rows.to(self.device, torch.long), cols.to(self.device, torch.long)
        n = self.levels.shape[0]
        if rows.shape != (n,) or cols.shape != (n,):
            raise ValueError(f"rows/cols must have shape ({n},), got {tuple(rows.shape)}/{tuple(cols.shape)}")
        grid = self.grid
        if rows.min() < 0 or rows.max() >= grid.num_rows or cols.min() < 0 or cols.max() >= grid.num_cols:
            raise ValueError(
                f"tiles must lie in rows [0, {grid.num_rows}) and cols [0, {grid.num_cols}) of this terrain; got "
                f"rows {int(rows.min())}..{int(rows.max())}, cols {int(cols.min())}..{int(cols.max())}"
            )
        self.curriculum = False
        self.levels.copy_(rows)
        self.cols.copy_(cols)
        self.origins.copy_(self.tile_origins[rows, cols])
        self.spawn_xy_noise = 0.0

    def level_histogram(self) -> torch.Tensor:
        """(types, levels) robot counts."""
        return curriculum.level_histogram(
            self.levels, self.cols, self.col_types, len(self.grid.type_names), self.grid.num_rows
        )

    def stats(self) -> dict[str, torch.Tensor]:
        """The mean level, overall and per type; per type, the episodes that ended on the top level since the
        last call and how many of them crossed it (counts, so that ranks and iterations add up); resets those."""
        out = {"terrain_level": self.levels.float().mean()}
        hist = self.level_histogram().float()
        rows = torch.arange(self.grid.num_rows, device=hist.device, dtype=torch.float32)
        per_type = (hist * rows).sum(1) / hist.sum(1).clamp_min(1)
        for name, level in zip(self.grid.type_names, per_type):
            out[f"terrain_level/{name}"] = level
        if self.curriculum and self.level_updates:  # without updates no episode is judged, so none is counted
            for name, episodes, crossed in zip(
                self.grid.type_names, self.top_episodes.clone(), self.top_crossed.clone()
            ):
                out[f"top_level_episodes/{name}"] = episodes
                out[f"top_level_crossed/{name}"] = crossed
            self.top_episodes.zero_()
            self.top_crossed.zero_()
        return out
