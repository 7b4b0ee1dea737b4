"""Top-down pictures of a terrain grid and of the curriculum's level distribution.

    python -m leggedrl.envs.terrain.render --preset rough --seed 0 --out terrain.png

The terrain picture puts world y (terrain types, one per column) on the horizontal axis and world
x (levels, one per row) on the vertical axis, level 0 at the bottom, like the paper's curriculum
figure seen from above. Robot positions can be overlaid to show curriculum progress.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LightSource, Normalize
from matplotlib.figure import Figure  # not pyplot: a Figure of its own is safe on a worker thread (train.py's)

from leggedrl.envs.terrain.generation import TerrainGrid, generate_terrain

TERRAIN_PRESET_DIR = Path(__file__).resolve().parents[3] / "conf" / "terrain"
MARGIN_M = 2.0  # border shown around the tiles
PIXELS_PER_TILE_TARGET = 60  # rendering resolution; the heightfield is subsampled to about this


def _tiles_view(grid: TerrainGrid) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """Heights cropped to the tiles plus a margin, and their extent (y0, y1, x0, x1) in metres."""
    hs = grid.horizontal_scale
    margin_px = min(int(round(MARGIN_M / hs)), grid.border_px)
    first = grid.border_px - margin_px
    last_x = grid.border_px + grid.num_rows * grid.tile_px + margin_px
    last_y = grid.border_px + grid.num_cols * grid.tile_px + margin_px
    stride = max(grid.tile_px // PIXELS_PER_TILE_TARGET, 1)
    view = grid.heights[first:last_x:stride, first:last_y:stride]
    x0 = y0 = first * hs - grid.border_size
    extent = (y0, y0 + view.shape[1] * stride * hs, x0, x0 + view.shape[0] * stride * hs)
    return view, extent


def _column_labels(grid: TerrainGrid) -> list[str]:
    """Type name per column (curriculum layout) or the column index (random layout)."""
    if grid.curriculum:
        return grid.tile_type_names
    return [f"col {j}" for j in range(grid.num_cols)]


def _row_labels(grid: TerrainGrid) -> list[str]:
    """Level and difficulty per row (curriculum layout) or the row index (random layout)."""
    if grid.curriculum:
        return [f"L{i}  d={d:.2f}" for i, d in enumerate(grid.difficulty)]
    return [f"row {i}" for i in range(grid.num_rows)]


def render_terrain(
    grid: TerrainGrid, path: str | Path, robot_xy: np.ndarray | None = None, title: str | None = None
) -> Path:
    """Write a shaded top-down height map with tile grid, type and level labels as a PNG.

    ``robot_xy`` [N, 2] world positions are drawn as dots when given.
    """
    view, extent = _tiles_view(grid)
    norm = Normalize(vmin=float(view.min()), vmax=max(float(view.max()), float(view.min()) + 1e-3))
    colormap = matplotlib.colormaps["terrain"]
    shade = LightSource(azdeg=315, altdeg=45)
    spacing_m = (extent[1] - extent[0]) / view.shape[1]
    rgb = shade.shade(view, cmap=colormap, norm=norm, blend_mode="overlay", dx=spacing_m, dy=spacing_m, vert_exag=5.0)

    aspect = (extent[3] - extent[2]) / (extent[1] - extent[0])
    width_in = 16.0
    fig = Figure(figsize=(width_in, float(np.clip(width_in * aspect + 1.2, 4.0, 20.0))))
    ax = fig.subplots()
    ax.imshow(rgb, origin="lower", extent=extent, interpolation="nearest")
    tile_y = np.arange(grid.num_cols + 1) * grid.tile_length
    tile_x = np.arange(grid.num_rows + 1) * grid.tile_length
    ax.vlines(tile_y, tile_x[0], tile_x[-1], colors="k", linewidths=0.6)
    ax.hlines(tile_x, tile_y[0], tile_y[-1], colors="k", linewidths=0.6)
    if robot_xy is not None and len(robot_xy):
        points = np.asarray(robot_xy)
        ax.scatter(points[:, 1], points[:, 0], s=3, c="red", alpha=0.6, linewidths=0, label=f"{len(points)} robots")
        ax.legend(loc="upper right", fontsize=8, markerscale=4)

    centres_y = (np.arange(grid.num_cols) + 0.5) * grid.tile_length
    centres_x = (np.arange(grid.num_rows) + 0.5) * grid.tile_length
    ax.set_xticks(centres_y, _column_labels(grid), rotation=60, ha="right", fontsize=8)
    ax.set_yticks(centres_x, _row_labels(grid), fontsize=8)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("terrain type (column, world y)")
    ax.set_ylabel("level (row, world x)")
    ax.set_title(title or f"terrain {grid.num_rows} x {grid.num_cols} tiles of {grid.tile_length:g} m")
    colorbar = fig.colorbar(ScalarMappable(norm=norm, cmap=colormap), ax=ax, fraction=0.025, pad=0.01)
    colorbar.set_label("height [m]")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path


def render_level_distribution(
    hist: np.ndarray, type_names: Sequence[str], path: str | Path, title: str | None = None
) -> Path:
    """Heatmap of robot counts per (terrain type, level); ``hist`` is [num_types, num_levels]."""
    counts = np.asarray(hist.cpu() if hasattr(hist, "cpu") else hist)
    num_types, num_levels = counts.shape
    fig = Figure(figsize=(1.5 + 0.6 * num_levels, 1.2 + 0.45 * num_types))
    ax = fig.subplots()
    image = ax.imshow(counts, cmap="viridis", aspect="auto")
    brightness_threshold = counts.max() / 2.0 if counts.max() > 0 else 1.0
    for t in range(num_types):
        for level in range(num_levels):
            color = "black" if counts[t, level] > brightness_threshold else "white"
            ax.text(level, t, str(int(counts[t, level])), ha="center", va="center", fontsize=7, color=color)
    ax.set_xticks(range(num_levels), [str(level) for level in range(num_levels)])
    ax.set_yticks(range(num_types), list(type_names))
    ax.set_xlabel("level")
    mean_levels = (counts * np.arange(num_levels)).sum(1) / np.maximum(counts.sum(1), 1)
    ax.set_title(
        title or "robots per level; mean level " + ", ".join(f"{n}={m:.1f}" for n, m in zip(type_names, mean_levels)),
        fontsize=8,
    )
    fig.colorbar(image, ax=ax, label="robots")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path


def load_preset(name: str) -> dict:
    """Terrain preset ``conf/terrain/<name>.yaml`` as a plain dict (via omegaconf)."""
    from omegaconf import OmegaConf

    preset_path = TERRAIN_PRESET_DIR / f"{name}.yaml"
    if not preset_path.is_file():
        available = sorted(p.stem for p in TERRAIN_PRESET_DIR.glob("*.yaml"))
        raise ValueError(f"no terrain preset {name!r} in {TERRAIN_PRESET_DIR}; available: {', '.join(available)}")
    return OmegaConf.to_container(OmegaConf.load(preset_path), resolve=True)


def main(argv: Sequence[str] | None = None) -> None:
    """Command line: render a preset to a PNG."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="rough", help="file name in conf/terrain, no .yaml")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="terrain.png")
    args = parser.parse_args(argv)
    try:
        preset = load_preset(args.preset)
    except ValueError as error:  # an unknown preset: the message lists the available ones
        parser.error(str(error))
    grid = generate_terrain(preset, seed=args.seed)
    out = render_terrain(grid, args.out, title=f"terrain preset '{args.preset}', seed {args.seed}")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
