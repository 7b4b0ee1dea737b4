"""Tiled terrain grid (legged_gym layout), MuJoCo heightfield export and a torch height lookup.

Layout (legged_gym ``utils/terrain.py``): ``num_rows`` x ``num_cols`` square tiles of
``tile_length`` metres surrounded by a flat border of ``border_size`` metres. Row i runs along
world x and is the level (difficulty); column j runs along world y and is the terrain type. World
(0, 0) is the corner of tile (0, 0), so heightfield pixel (0, 0) sits at world (-border, -border)
and pixel (a, b) at world (a * horizontal_scale - border, b * horizontal_scale - border).

``generate_terrain`` is pure numpy and deterministic from its seed; ``HeightSampler`` and the
scan-point helpers are batched torch code that runs on any device without Python loops.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import torch

from leggedrl.envs.terrain.generators import TerrainGenerator, get_generator, metres_to_px

GENERATOR_ARGS = ("rng", "tile_px", "difficulty", "horizontal_scale", "vertical_scale")
RANDOM_LAYOUT_DIFFICULTIES = (0.5, 0.75, 0.9)  # legged_gym's randomized (non-curriculum) layout
ORIGIN_PATCH_M = 2.0  # the origin z is the max height over the central 2 m x 2 m of a tile
HFIELD_CHUNK_M = 8.0  # side of the MuJoCo heightfields the terrain is split into (see to_mujoco_hfields)


class TerrainType(NamedTuple):
    """One entry of the ``types`` mapping: a generator, its share of columns and its parameters."""

    name: str
    generator: TerrainGenerator
    proportion: float
    params: dict[str, Any]


class MujocoHfield(NamedTuple):
    """What a MuJoCo ``hfield`` asset and the geom using it need.

    ``elevation`` is [nrow, ncol] in [0, 1] with rows along +y and columns along +x, in mjModel's
    order (row 0 at the lowest y), ready for ``model.hfield_data`` or ``MjSpec.add_hfield(
    userdata=elevation.ravel())`` (same order; the XML ``elevation`` attribute is top-to-bottom).
    The surface height at a sample is ``pos[2] + elevation * size[2]``.
    """

    nrow: int
    ncol: int
    elevation: np.ndarray
    size: tuple[float, float, float, float]  # (half_x, half_y, max_height, base_depth)
    pos: tuple[float, float, float]  # geom centre (x, y, z_min) in world coordinates


@dataclass
class TerrainGrid:
    """Generated terrain: heights with border, per-tile type/difficulty and spawn origins."""

    heights: np.ndarray  # float32 [H_px, W_px] metres; axis 0 = world x, axis 1 = world y
    horizontal_scale: float  # metres per pixel
    vertical_scale: float  # metres per height unit (quantization step)
    border_size: float  # metres of flat border on every side
    tile_length: float  # metres per tile side
    num_rows: int
    num_cols: int
    type_names: list[str]
    tile_types: np.ndarray  # int64 [num_rows, num_cols], index into type_names
    tile_difficulty: np.ndarray  # float64 [num_rows, num_cols]
    origins: np.ndarray  # float32 [num_rows, num_cols, 3]: tile centre xy, z = central max height
    curriculum: bool  # True: rows are levels (difficulty row/num_rows), columns are types
    level_range: tuple[int, int]  # inclusive rows to place/evaluate robots on

    @property
    def tile_px(self) -> int:
        """Pixels per tile side."""
        return metres_to_px(self.tile_length, self.horizontal_scale)

    @property
    def border_px(self) -> int:
        """Pixels of border on every side."""
        return metres_to_px(self.border_size, self.horizontal_scale)

    @property
    def col_types(self) -> np.ndarray:
        """Type index per column; only defined for the curriculum layout (one type per column)."""
        if not self.curriculum:
            raise ValueError("the random layout mixes types within a column; use tile_types")
        return self.tile_types[0]

    @property
    def tile_type_names(self) -> list[str]:
        """Type name per column (curriculum layout)."""
        return [self.type_names[t] for t in self.col_types]

    @property
    def difficulty(self) -> np.ndarray:
        """Difficulty per row (curriculum layout)."""
        if not self.curriculum:
            raise ValueError("the random layout draws a difficulty per tile; use tile_difficulty")
        return self.tile_difficulty[:, 0]

    def size_m(self) -> tuple[float, float]:
        """(x, y) extent of the whole heightfield including the border, in metres."""
        return (self.heights.shape[0] * self.horizontal_scale, self.heights.shape[1] * self.horizontal_scale)

    def inner_sample_range(self) -> tuple[tuple[int, int], tuple[int, int]]:
        """((first, last) along x, (first, last) along y): the samples of the tiles and one border sample
        on every side (inclusive)."""
        nx, ny = self.heights.shape
        bp = self.border_px
        x = (max(bp - 1, 0), min(bp + self.num_rows * self.tile_px + 1, nx - 1))
        y = (max(bp - 1, 0), min(bp + self.num_cols * self.tile_px + 1, ny - 1))
        return x, y

    def flat_border_boxes(self, base_depth_m: float = 1.0) -> list[tuple[tuple[float, ...], tuple[float, ...]]]:
        """(centre xyz, half sizes) of up to four boxes whose tops are the flat border outside
        ``inner_sample_range`` (the frame around the tiles' heightfields)."""
        (x0, x1), (y0, y1) = self.inner_sample_range()
        nx, ny = self.heights.shape
        frame = np.ones_like(self.heights, dtype=bool)
        frame[x0 : x1 + 1, y0 : y1 + 1] = False
        if not frame.any():
            return []
        top = float(self.heights[frame].max())
        if float(self.heights[frame].min()) != top:
            raise ValueError("the terrain's border is not flat: it cannot be represented by boxes")
        hs, b = self.horizontal_scale, self.border_size
        world = lambda a: a * hs - b  # noqa: E731  # sample index -> world coordinate
        x_lo, x_hi, y_lo, y_hi = world(0), world(nx - 1), world(0), world(ny - 1)
        # (x range, y range) of each strip; the x strips span the whole y extent, the y strips fill between
        strips = [
            ((x_lo, world(x0)), (y_lo, y_hi)),
            ((world(x1), x_hi), (y_lo, y_hi)),
            ((world(x0), world(x1)), (y_lo, world(y0))),
            ((world(x0), world(x1)), (world(y1), y_hi)),
        ]
        boxes = []
        for (xa, xb), (ya, yb) in strips:
            if xb - xa > 0 and yb - ya > 0:
                centre = ((xa + xb) / 2, (ya + yb) / 2, top - base_depth_m / 2)
                boxes.append((centre, ((xb - xa) / 2, (yb - ya) / 2, base_depth_m / 2)))
        return boxes

    def to_mujoco_hfield(self, base_depth_m: float = 1.0) -> MujocoHfield:
        """MuJoCo heightfield data for these heights; see ``heights_to_mujoco_hfield``."""
        return heights_to_mujoco_hfield(
            self.heights,
            self.horizontal_scale,
            (-self.border_size, -self.border_size),
            self.vertical_scale,
            base_depth_m,
        )

    def to_mujoco_hfields(
        self, chunk_m: float = HFIELD_CHUNK_M, base_depth_m: float = 1.0, flat_border_as_boxes: bool = False
    ) -> list[MujocoHfield]:
        """The heights as a grid of MuJoCo heightfields of at most ``chunk_m`` a side.

        With ``flat_border_as_boxes`` the fields cover only the tiles (plus one border sample on every side,
        so the step from a tile's edge down to the border stays the same ramp) and ``flat_border_boxes``
        covers the rest.

        MJWarp collides a geom with each heightfield prism by float32 GJK/EPA in the field's own
        frame; across a 130 m x 210 m field that loses enough precision that a foot sphere pressed
        below the surface gets contacts metres deep (and the world blows up). Small fields keep
        those coordinates small. Neighbouring chunks share their edge samples: no seam.
        """
        chunk_px = metres_to_px(chunk_m, self.horizontal_scale)
        if flat_border_as_boxes:
            # tile-aligned chunks, the outermost ones widened by the border sample on their side
            bp = self.border_px
            rows = _chunk_ranges(self.num_rows * self.tile_px + 1, chunk_px, bp)
            cols = _chunk_ranges(self.num_cols * self.tile_px + 1, chunk_px, bp)
            (x0, x1), (y0, y1) = self.inner_sample_range()
            rows[0], rows[-1] = (x0, rows[0][1]), (rows[-1][0], x1)
            cols[0], cols[-1] = (y0, cols[0][1]), (cols[-1][0], y1)
        else:
            rows = _chunk_ranges(self.heights.shape[0], chunk_px)
            cols = _chunk_ranges(self.heights.shape[1], chunk_px)
        return [
            heights_to_mujoco_hfield(
                self.heights[a0 : a1 + 1, b0 : b1 + 1],
                self.horizontal_scale,
                (a0 * self.horizontal_scale - self.border_size, b0 * self.horizontal_scale - self.border_size),
                self.vertical_scale,
                base_depth_m,
            )
            for a0, a1 in rows
            for b0, b1 in cols
        ]


def _chunk_ranges(num_samples: int, chunk_px: int, offset: int = 0) -> list[tuple[int, int]]:
    """(first, last) sample of consecutive chunks of ``chunk_px`` cells; each last is the next first."""
    chunk_px = max(chunk_px, 1)
    last = num_samples - 1
    return [(offset + a, offset + min(a + chunk_px, last)) for a in range(0, max(last, 1), chunk_px)]


def heights_to_mujoco_hfield(
    heights: np.ndarray,
    horizontal_scale: float,
    first_sample_xy: tuple[float, float],
    min_height_range_m: float,
    base_depth_m: float = 1.0,
) -> MujocoHfield:
    """Convert heights [x, y] with sample (0, 0) at ``first_sample_xy`` into MuJoCo hfield form.

    MuJoCo spreads ncol samples over [-half_x, half_x] and nrow samples over [-half_y, half_y]
    around the geom position, so sample k lies (k * horizontal_scale) from the first one when
    half = (n - 1) * horizontal_scale / 2. mjModel stores data row-major, rows along +y from the
    lowest y, hence the transpose. A flat field still gets a positive elevation range
    (``min_height_range_m``) because MuJoCo requires size[2] > 0.
    """
    n_x, n_y = heights.shape
    z_min, z_max = float(heights.min()), float(heights.max())
    height_range = max(z_max - z_min, min_height_range_m)
    elevation = ((heights.T - z_min) / height_range).astype(np.float32)
    half_x = (n_x - 1) * horizontal_scale / 2.0
    half_y = (n_y - 1) * horizontal_scale / 2.0
    pos = (first_sample_xy[0] + half_x, first_sample_xy[1] + half_y, z_min)
    return MujocoHfield(
        nrow=n_y,
        ncol=n_x,
        elevation=np.ascontiguousarray(elevation),
        size=(half_x, half_y, height_range, base_depth_m),
        pos=pos,
    )


def parse_terrain_types(types_cfg: Mapping[str, Mapping[str, Any]]) -> list[TerrainType]:
    """Resolve the ordered ``types`` mapping (name -> {fn, proportion, **params}).

    ``fn`` defaults to the entry's name. Parameters are checked against the generator signature so
    a YAML typo fails before any generation. Proportions must sum to 1 (legged_gym's cumulative
    proportions would otherwise leave columns without a type).
    """
    terrain_types = []
    for name, entry in types_cfg.items():
        entry = dict(entry)
        generator = get_generator(str(entry.pop("fn", name)))
        proportion = float(entry.pop("proportion"))
        accepted = set(inspect.signature(generator).parameters) - set(GENERATOR_ARGS)
        unknown = set(entry) - accepted
        if unknown:
            raise ValueError(
                f"terrain type {name!r}: unknown parameter(s) {sorted(unknown)} for "
                f"generator {generator.__name__}; accepted: {sorted(accepted)}"
            )
        terrain_types.append(TerrainType(str(name), generator, proportion, entry))
    if not terrain_types:
        raise ValueError("terrain config needs at least one entry in 'types'")
    total = sum(t.proportion for t in terrain_types)
    if abs(total - 1.0) > 1e-3:
        raise ValueError(f"terrain type proportions must sum to 1, got {total:.4f}")
    return terrain_types


def _type_index_from_choice(choice: float, cumulative_proportions: np.ndarray) -> int:
    """First type whose cumulative proportion exceeds ``choice`` (legged_gym's if-chain)."""
    index = int(np.searchsorted(cumulative_proportions, choice, side="right"))
    return min(index, len(cumulative_proportions) - 1)


def _layout(
    num_rows: int, num_cols: int, cumulative_proportions: np.ndarray, curriculum: bool, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Type index and difficulty per tile.

    Curriculum: difficulty = row / num_rows, type from choice = col / num_cols + 0.001.
    Random: per tile, choice ~ U(0, 1) and a difficulty from {0.5, 0.75, 0.9} (legged_gym).
    """
    tile_types = np.zeros((num_rows, num_cols), dtype=np.int64)
    tile_difficulty = np.zeros((num_rows, num_cols), dtype=np.float64)
    for row in range(num_rows):
        for col in range(num_cols):
            if curriculum:
                choice, difficulty = col / num_cols + 0.001, row / num_rows
            else:
                choice, difficulty = rng.uniform(), rng.choice(RANDOM_LAYOUT_DIFFICULTIES)
            tile_types[row, col] = _type_index_from_choice(choice, cumulative_proportions)
            tile_difficulty[row, col] = difficulty
    return tile_types, tile_difficulty


def _tile_origin(
    tile: np.ndarray, row: int, col: int, tile_length: float, horizontal_scale: float
) -> tuple[float, float, float]:
    """Tile centre xy in world coordinates and the max height over its central 2 m square."""
    tile_px = tile.shape[0]
    half_patch_px = metres_to_px(ORIGIN_PATCH_M / 2.0, horizontal_scale)
    low, high = tile_px // 2 - half_patch_px, tile_px // 2 + half_patch_px
    z = float(tile[low:high, low:high].max())
    return ((row + 0.5) * tile_length, (col + 0.5) * tile_length, z)


def _level_range(cfg: Mapping[str, Any], num_rows: int) -> tuple[int, int]:
    """Validated inclusive (first, last) row for placement; defaults to all rows."""
    first, last = (int(v) for v in cfg.get("level_range", (0, num_rows - 1)))
    if not 0 <= first <= last < num_rows:
        raise ValueError(f"level_range {[first, last]} must satisfy 0 <= first <= last < num_rows={num_rows}")
    return first, last


def generate_terrain(cfg: Mapping[str, Any], seed: int) -> TerrainGrid:
    """Build the tiled terrain described by ``cfg`` (a terrain preset), deterministically.

    Keys (defaults in brackets): tile_length [8.0], num_rows [10], num_cols [20],
    horizontal_scale [0.1], vertical_scale [0.005], border_size [25.0], curriculum [True],
    level_range [(0, num_rows - 1)], types (required). Other keys (kind, max_init_level) are the
    environment's and ignored here. Each tile gets its own child of ``SeedSequence(seed)``, so a
    tile's randomness does not depend on the other tiles.
    """
    horizontal_scale = float(cfg.get("horizontal_scale", 0.1))
    vertical_scale = float(cfg.get("vertical_scale", 0.005))
    tile_length = float(cfg.get("tile_length", 8.0))
    border_size = float(cfg.get("border_size", 25.0))
    num_rows, num_cols = int(cfg.get("num_rows", 10)), int(cfg.get("num_cols", 20))
    curriculum = bool(cfg.get("curriculum", True))
    terrain_types = parse_terrain_types(cfg["types"])
    level_range = _level_range(cfg, num_rows)

    tile_px = metres_to_px(tile_length, horizontal_scale)
    border_px = metres_to_px(border_size, horizontal_scale)
    layout_seed, *tile_seeds = np.random.SeedSequence(seed).spawn(1 + num_rows * num_cols)
    cumulative = np.cumsum([t.proportion for t in terrain_types])
    tile_types, tile_difficulty = _layout(
        num_rows, num_cols, cumulative, curriculum, np.random.default_rng(layout_seed)
    )

    heights = np.zeros((2 * border_px + num_rows * tile_px, 2 * border_px + num_cols * tile_px), dtype=np.float32)
    origins = np.zeros((num_rows, num_cols, 3), dtype=np.float32)
    for row in range(num_rows):
        for col in range(num_cols):
            terrain_type = terrain_types[tile_types[row, col]]
            tile = terrain_type.generator(
                np.random.default_rng(tile_seeds[row * num_cols + col]),
                tile_px,
                float(tile_difficulty[row, col]),
                horizontal_scale,
                vertical_scale,
                **terrain_type.params,
            )
            x0, y0 = border_px + row * tile_px, border_px + col * tile_px
            heights[x0 : x0 + tile_px, y0 : y0 + tile_px] = tile
            origins[row, col] = _tile_origin(tile, row, col, tile_length, horizontal_scale)

    return TerrainGrid(
        heights=heights,
        horizontal_scale=horizontal_scale,
        vertical_scale=vertical_scale,
        border_size=border_size,
        tile_length=tile_length,
        num_rows=num_rows,
        num_cols=num_cols,
        type_names=[t.name for t in terrain_types],
        tile_types=tile_types,
        tile_difficulty=tile_difficulty,
        origins=origins,
        curriculum=curriculum,
        level_range=level_range,
    )


class HeightSampler:
    """Terrain height at world xy points by legged_gym's lookup rule, batched on any device.

    Rule (``_get_heights``): pixel = trunc((p + border) / horizontal_scale), clipped to
    [0, N - 2] per axis; height = min(h[px, py], h[px + 1, py], h[px, py + 1]). Taking the
    minimum of three neighbours is conservative at step edges.
    """

    def __init__(
        self,
        heights_m: np.ndarray | torch.Tensor,
        horizontal_scale: float,
        border_size: float,
        device: torch.device | str = "cpu",
    ):
        self.heights = torch.as_tensor(np.asarray(heights_m), dtype=torch.float32, device=device).contiguous()
        self.horizontal_scale = float(horizontal_scale)
        self.border_size = float(border_size)
        # the rule's minimum of three neighbours, once for every pixel a lookup can land on ([0, N - 2] per
        # axis): a lookup is then one gather
        h = self.heights
        self.lowest_of_three = torch.minimum(torch.minimum(h[:-1, :-1], h[1:, :-1]), h[:-1, 1:]).contiguous()
        self._flat_lowest = self.lowest_of_three.reshape(-1)

    @classmethod
    def from_grid(cls, grid: TerrainGrid, device: torch.device | str = "cpu") -> HeightSampler:
        """Sampler over a generated grid's heights."""
        return cls(grid.heights, grid.horizontal_scale, grid.border_size, device)

    def sample(self, points_xy: torch.Tensor) -> torch.Tensor:
        """Heights [...] in metres at world points ``points_xy`` [..., 2]."""
        n_x, n_y = self.lowest_of_three.shape
        pixels = ((points_xy + self.border_size) / self.horizontal_scale).long()
        px = pixels[..., 0].clamp(0, n_x - 1)
        py = pixels[..., 1].clamp(0, n_y - 1)
        return self._flat_lowest[px * n_y + py]


def height_scan_points(
    x_range: tuple[float, float] = (-0.8, 0.8),
    y_range: tuple[float, float] = (-0.5, 0.5),
    step: float = 0.1,
    device: torch.device | str = "cpu",
) -> torch.Tensor:
    """Base-frame scan points [P, 2] (187 by default) in legged_gym's x-major order.

    meshgrid(x, y, indexing='ij') flattened: for each x (back to front), all y values.
    """

    def axis_values(bounds: tuple[float, float]) -> torch.Tensor:
        count = int(round((bounds[1] - bounds[0]) / step)) + 1
        return torch.linspace(bounds[0], bounds[1], count, device=device)

    grid_x, grid_y = torch.meshgrid(axis_values(x_range), axis_values(y_range), indexing="ij")
    return torch.stack([grid_x.reshape(-1), grid_y.reshape(-1)], dim=-1)


def scan_points_world(local_points: torch.Tensor, base_pos: torch.Tensor, base_quat_wxyz: torch.Tensor) -> torch.Tensor:
    """World xy [N, P, 2] of base-frame scan points, rotated by the base yaw only.

    Yaw-only rotation as legged_gym's ``quat_apply_yaw``: zero the quaternion's x and y
    components and renormalize, i.e. rotate by 2 * atan2(qz, qw) about world z.
    """
    w, z = base_quat_wxyz[:, 0:1], base_quat_wxyz[:, 3:4]
    norm_sq = (w * w + z * z).clamp_min(1e-12)
    cos_yaw = (w * w - z * z) / norm_sq
    sin_yaw = 2.0 * w * z / norm_sq
    local_x, local_y = local_points[:, 0], local_points[:, 1]
    world_x = cos_yaw * local_x - sin_yaw * local_y + base_pos[:, 0:1]
    world_y = sin_yaw * local_x + cos_yaw * local_y + base_pos[:, 1:2]
    return torch.stack([world_x, world_y], dim=-1)
