"""Terrain generator geometry, grid layout, height lookup and MuJoCo heightfield orientation."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from leggedrl.envs.terrain import generators as tt
from leggedrl.envs.terrain.generation import (
    HeightSampler,
    generate_terrain,
    height_scan_points,
    heights_to_mujoco_hfield,
    scan_points_world,
)
from leggedrl.envs.terrain.ground import ground_class
from leggedrl.envs.terrain.render import TERRAIN_PRESET_DIR, load_preset, render_level_distribution, render_terrain

HS, VS, TILE_PX = 0.1, 0.005, 80
LEVELS = [row / 10 for row in range(10)]
# legged_gym's quantized step heights for levels 0-9 (docs/parity.md section 3)
LEGGED_GYM_STEP_HEIGHTS = [0.05, 0.065, 0.085, 0.10, 0.12, 0.14, 0.155, 0.175, 0.19, 0.21]
ROUGH_MIX = {
    "slope_up": {"fn": "pyramid_slope", "proportion": 0.05, "sign": -1},
    "slope_down": {"fn": "pyramid_slope", "proportion": 0.05, "sign": 1},
    "rough_slope": {"proportion": 0.1},
    "stairs_up": {"fn": "stairs", "proportion": 0.35, "sign": -1},
    "stairs_down": {"fn": "stairs", "proportion": 0.25, "sign": 1},
    "obstacles": {"fn": "discrete_obstacles", "proportion": 0.2},
}


def rng(seed: int = 0) -> np.random.Generator:
    """Fresh seeded generator, so two calls give the same random tile."""
    return np.random.default_rng(seed)


def is_quantized(heights: np.ndarray, vertical_scale: float = VS) -> bool:
    """Every height is a whole number of vertical units."""
    units = heights / vertical_scale
    return bool(np.allclose(units, np.round(units), atol=1e-3))


# ----------------------------------------------------------------------------- generators


@pytest.mark.parametrize("level", range(10))
def test_stairs_step_height_count_and_top(level):
    heights = tt.stairs(rng(), TILE_PX, LEVELS[level], HS, VS, sign=1)
    step_m = LEGGED_GYM_STEP_HEIGHTS[level]
    centre_row = heights[TILE_PX // 2]
    jumps = np.diff(centre_row)
    rises = jumps[np.abs(jumps) > 1e-6]
    assert len(rises) == 18  # 9 steps up, 9 down, along the centre axis
    np.testing.assert_allclose(np.abs(rises), step_m, atol=1e-6)
    assert heights.max() == pytest.approx(9 * step_m, abs=1e-5)
    top_width_px = int(np.sum(np.isclose(centre_row, heights.max())))
    assert top_width_px == 26  # legged_gym: 2.6 m top for 8 m tiles
    edge_px = np.flatnonzero(np.abs(jumps) > 1e-6)
    assert np.all(np.diff(edge_px[:9]) == 3)  # 0.30 m treads


def test_stairs_faces_are_vertical_in_the_array():
    """Every neighbour difference is zero or one whole step, along both axes: no ramps."""
    step_m = 0.19
    heights = tt.stairs(rng(), TILE_PX, 0.8, HS, VS, sign=-1)
    for axis in (0, 1):
        jumps = np.abs(np.diff(heights, axis=axis))
        assert np.all(np.isclose(jumps, 0.0, atol=1e-6) | np.isclose(jumps, step_m, atol=1e-6))


def test_stairs_sign_and_finer_scale():
    pit = tt.stairs(rng(), TILE_PX, 0.5, HS, VS, sign=-1)
    hill = tt.stairs(rng(), TILE_PX, 0.5, HS, VS, sign=1)
    np.testing.assert_array_equal(pit, -hill)
    assert pit[TILE_PX // 2, TILE_PX // 2] < 0 < hill[TILE_PX // 2, TILE_PX // 2]
    fine = tt.stairs(rng(), 160, 0.5, 0.05, VS, sign=1)  # same metric geometry at 0.05 m
    assert fine.max() == pytest.approx(hill.max())
    np.testing.assert_allclose(fine[80, ::2], hill[40], atol=1e-6)


@pytest.mark.parametrize("level", [1, 4, 9])
@pytest.mark.parametrize("horizontal_scale", [0.1, 0.05])
def test_pyramid_slope_angle_along_centre_axis(level, horizontal_scale):
    tile_px = int(round(8.0 / horizontal_scale))
    slope = 0.4 * LEVELS[level]
    heights = tt.pyramid_slope(rng(), tile_px, LEVELS[level], horizontal_scale, VS, sign=1)
    centre = tile_px // 2
    # along the centre axis the ramp ends where the clipped plateau begins (star-shaped top)
    ramp_end = int(np.argmax(heights[:, centre] >= heights.max() - 1e-6))
    profile = heights[:ramp_end, centre]
    gradient = np.diff(profile) / horizontal_scale
    # integer-unit truncation makes each pixel's rise differ by at most one unit
    assert np.all(np.abs(gradient - slope) <= VS / horizontal_scale + 1e-6)
    fitted = np.polyfit(np.arange(len(profile)) * horizontal_scale, profile, 1)[0]
    assert math.degrees(math.atan(fitted)) == pytest.approx(math.degrees(math.atan(slope)), abs=0.3)
    # plateau: clipped at the platform-corner value, 0.39 * slope * 4 m
    assert heights.max() == pytest.approx(0.390625 * slope * 4.0, abs=2 * VS)
    assert is_quantized(heights)


def test_pyramid_slope_pit_mirrors_hill_and_level_zero_is_flat():
    hill = tt.pyramid_slope(rng(), TILE_PX, 0.6, HS, VS, sign=1)
    pit = tt.pyramid_slope(rng(), TILE_PX, 0.6, HS, VS, sign=-1)
    np.testing.assert_allclose(pit, -hill, atol=1e-6)
    assert not tt.pyramid_slope(rng(), TILE_PX, 0.0, HS, VS).any()


def test_rough_slope_adds_bounded_quantized_noise_independent_of_difficulty():
    for difficulty in (0.0, 0.9):
        rough = tt.rough_slope(rng(3), TILE_PX, difficulty, HS, VS)
        noise = rough - tt.pyramid_slope(rng(3), TILE_PX, difficulty, HS, VS)
        assert np.abs(noise).max() <= 0.05 + 1e-6
        assert 0.01 < noise.std() < 0.04
        assert is_quantized(rough)


def test_bilinear_upsample_matches_corners_and_is_linear():
    coarse = np.array([[0.0, 2.0], [4.0, 6.0]])
    fine = tt.bilinear_upsample(coarse, (5, 3))
    np.testing.assert_allclose(fine[[0, 0, -1, -1], [0, -1, 0, -1]], [0, 2, 4, 6])
    np.testing.assert_allclose(fine[:, 1], [1, 2, 3, 4, 5])
    np.testing.assert_allclose(fine[2], [2, 3, 4])


@pytest.mark.parametrize("level", [0, 5, 9])
def test_discrete_obstacle_heights_and_clear_centre(level):
    heights = tt.discrete_obstacles(rng(level), TILE_PX, LEVELS[level], HS, VS)
    max_units = int(round((0.05 + 0.2 * LEVELS[level]) / VS))
    allowed = np.array([-max_units, -(max_units // 2), 0, max_units // 2, max_units]) * VS
    assert np.all(np.isclose(heights[..., None], allowed, atol=1e-6).any(-1))
    assert np.abs(heights).max() == pytest.approx(max_units * VS, abs=1e-6)
    assert not heights[25:55, 25:55].any()  # central 3 m platform
    assert np.count_nonzero(heights) > 0.3 * heights.size


def test_discrete_obstacle_sides_on_lattice():
    """A single rectangle has sides in {1.0, 1.4, 1.8} m and a corner on the 0.4 m lattice."""
    for seed in range(5):
        heights = tt.discrete_obstacles(rng(seed), TILE_PX, 0.5, HS, VS, num_rects=1, platform_size_m=0.0)
        xs, ys = np.nonzero(heights)
        assert xs.max() - xs.min() + 1 in (10, 14, 18)
        assert ys.max() - ys.min() + 1 in (10, 14, 18)
        assert xs.min() % 4 == 0 and ys.min() % 4 == 0


# ----------------------------------------------------------------------------- grid


def test_rough_layout_columns_levels_and_origins():
    grid = generate_terrain({"types": ROUGH_MIX, "border_size": 5.0}, seed=0)
    assert grid.heights.shape == (2 * 50 + 800, 2 * 50 + 1600)
    assert grid.heights.dtype == np.float32
    counts = {name: grid.tile_type_names.count(name) for name in ROUGH_MIX}
    assert counts == {
        "slope_up": 1,
        "slope_down": 1,
        "rough_slope": 2,
        "stairs_up": 7,
        "stairs_down": 5,
        "obstacles": 4,
    }
    np.testing.assert_allclose(grid.difficulty, LEVELS)
    np.testing.assert_allclose(grid.origins[3, 7, :2], [3.5 * 8.0, 7.5 * 8.0])
    stairs_up_col = grid.tile_type_names.index("stairs_up")
    stairs_down_col = grid.tile_type_names.index("stairs_down")
    np.testing.assert_allclose(grid.origins[:, stairs_up_col, 2], [-9 * h for h in LEGGED_GYM_STEP_HEIGHTS], atol=1e-5)
    np.testing.assert_allclose(grid.origins[:, stairs_down_col, 2], [9 * h for h in LEGGED_GYM_STEP_HEIGHTS], atol=1e-5)
    assert grid.size_m() == pytest.approx((90.0, 170.0))
    assert is_quantized(grid.heights)


def test_tile_placement_in_world_coordinates():
    """Tile (i, j) starts at world (i * 8, j * 8), i.e. pixel border + i * tile_px."""
    grid = generate_terrain({"types": ROUGH_MIX, "border_size": 2.0}, seed=0)
    row, col = 6, grid.tile_type_names.index("stairs_down")
    tile = tt.stairs(rng(), TILE_PX, LEVELS[row], HS, VS, sign=1)
    x0, y0 = 20 + row * TILE_PX, 20 + col * TILE_PX
    np.testing.assert_array_equal(grid.heights[x0 : x0 + TILE_PX, y0 : y0 + TILE_PX], tile)
    assert not grid.heights[:20].any() and not grid.heights[:, -20:].any()  # flat border


def test_determinism_from_seed():
    cfg = {"types": ROUGH_MIX, "border_size": 1.0, "num_rows": 3}
    first, again = generate_terrain(cfg, seed=7), generate_terrain(cfg, seed=7)
    other = generate_terrain(cfg, seed=8)
    np.testing.assert_array_equal(first.heights, again.heights)
    names = first.tile_type_names
    random_cols = [j for j, n in enumerate(names) if n in ("rough_slope", "obstacles")]
    fixed_cols = [j for j, n in enumerate(names) if n.startswith(("stairs", "slope"))]

    def tile_of(grid, col):  # row 1; the border is 10 px
        return grid.heights[10 + 80 : 10 + 160, 10 + 80 * col : 10 + 80 * (col + 1)]

    for j in random_cols:
        assert not np.array_equal(tile_of(first, j), tile_of(other, j))
    for j in fixed_cols:
        np.testing.assert_array_equal(tile_of(first, j), tile_of(other, j))


def test_random_layout_uses_legged_gym_difficulties():
    grid = generate_terrain({"types": ROUGH_MIX, "border_size": 1.0, "curriculum": False}, 0)
    assert set(np.unique(grid.tile_difficulty)) <= {0.5, 0.75, 0.9}
    assert len(np.unique(grid.tile_types)) > 3
    with pytest.raises(ValueError):
        _ = grid.col_types


def test_config_errors_are_explicit():
    with pytest.raises(ValueError, match="valid names: .*stairs"):
        generate_terrain({"types": {"lava": {"proportion": 1.0}}}, 0)
    with pytest.raises(ValueError, match="unknown parameter"):
        generate_terrain({"types": {"stairs": {"proportion": 1.0, "step_hieght": 0.1}}}, 0)
    with pytest.raises(ValueError, match="sum to 1"):
        generate_terrain({"types": {"stairs": {"proportion": 0.5}}}, 0)
    with pytest.raises(ValueError, match="level_range"):
        generate_terrain({"types": {"flat": {"proportion": 1.0}}, "level_range": [0, 10]}, 0)


def test_the_parallelism_study_is_the_rough_mix_with_half_the_step_growth_and_no_level_updates():
    """The paper's study task (conf/terrain/parallelism_study.yaml): rough.yaml's layout and mix, every robot on its
    starting level, spread over all ten, and steps and obstacles growing half as fast (0.13 m and 0.14 m on top)."""
    study, rough = load_preset("parallelism_study"), load_preset("rough")
    assert study["level_updates"] is False and rough["level_updates"] is True
    assert study["max_init_level"] == study["num_rows"] - 1 and study["level_range"] == rough["level_range"]
    changed = {k for k in rough if study[k] != rough[k]}
    assert changed == {"level_updates", "max_init_level", "types", "name"}

    def but_growth(types):  # the same types in the same proportions: only the heights' growth differs
        return {n: {**t, "step_height_per_difficulty": 0, "height_per_difficulty": 0} for n, t in types.items()}

    assert but_growth(study["types"]) == but_growth(rough["types"])
    top = LEVELS[-1]
    kwargs = {k: v for k, v in study["types"]["stairs_up"].items() if k not in ("fn", "proportion")}
    steps = np.abs(np.diff(tt.stairs(rng(), TILE_PX, top, HS, VS, **kwargs)[TILE_PX // 2]))
    assert steps.max() == pytest.approx(0.13, abs=1e-6)  # 0.05 + 0.09 * 0.9, whole units of 5 mm
    kwargs = {k: v for k, v in study["types"]["obstacles"].items() if k not in ("fn", "proportion")}
    assert np.abs(tt.discrete_obstacles(rng(), TILE_PX, top, HS, VS, **kwargs)).max() == pytest.approx(0.14, abs=1e-6)


def test_presets_load_and_flat_is_zero():
    presets = sorted(p.stem for p in TERRAIN_PRESET_DIR.glob("*.yaml"))
    assert {"rough", "flat", "stairs_up", "stairs_down", "slopes", "rough_slopes", "obstacles"} <= set(presets)
    for name in presets:
        text = (TERRAIN_PRESET_DIR / f"{name}.yaml").read_text()
        assert text.startswith("# @package terrain\n")
        cfg = load_preset(name)
        assert cfg["name"] == name
        assert cfg["height_scan"]["enabled"] == ground_class(cfg).has_heights
        grid = generate_terrain(OmegaConf.create(cfg), seed=0)  # DictConfig is accepted too
        assert grid.level_range == tuple(cfg["level_range"])
    flat = generate_terrain(load_preset("flat"), seed=0)
    assert not flat.heights.any() and not flat.origins[..., 2].any()
    stairs_up = generate_terrain(load_preset("stairs_up"), seed=0)
    assert stairs_up.heights.min() == pytest.approx(-9 * 0.21) and stairs_up.heights.max() == 0


# ----------------------------------------------------------------------------- height lookup


def reference_height(heights: np.ndarray, x: float, y: float, hs: float, border: float) -> float:
    """legged_gym's rule, one point at a time, straight from the array."""
    px = min(max(int((x + border) / hs), 0), heights.shape[0] - 2)
    py = min(max(int((y + border) / hs), 0), heights.shape[1] - 2)
    return min(heights[px, py], heights[px + 1, py], heights[px, py + 1])


def test_height_sampler_matches_direct_array_query():
    grid = generate_terrain({"types": ROUGH_MIX, "border_size": 1.0, "num_rows": 2, "num_cols": 6}, seed=0)
    sampler = HeightSampler.from_grid(grid)
    generator = torch.Generator().manual_seed(0)
    points = torch.rand(4, 50, 2, generator=generator) * torch.tensor([20.0, 52.0]) - 2.0
    sampled = sampler.sample(points)
    assert sampled.shape == (4, 50)
    expected = [reference_height(grid.heights, float(x), float(y), HS, 1.0) for x, y in points.reshape(-1, 2)]
    np.testing.assert_allclose(sampled.reshape(-1).numpy(), expected)


def test_height_sampler_min_of_three_neighbours_at_a_step_edge():
    heights = np.zeros((6, 6), dtype=np.float32)
    heights[:3] = 0.2  # a step down between pixel rows 2 and 3 (x = 0.2 -> 0.3 m, border 0)
    sampler = HeightSampler(heights, horizontal_scale=0.1, border_size=0.0)
    values = sampler.sample(torch.tensor([[0.05, 0.25], [0.25, 0.25], [0.35, 0.25]]))
    np.testing.assert_allclose(values.numpy(), [0.2, 0.0, 0.0], atol=1e-7)


def test_height_scan_points_order_and_world_transform():
    points = height_scan_points()
    assert points.shape == (187, 2)
    np.testing.assert_allclose(points[:11, 0].numpy(), -0.8, atol=1e-6)
    np.testing.assert_allclose(points[:11, 1].numpy(), np.linspace(-0.5, 0.5, 11), atol=1e-6)
    np.testing.assert_allclose(points[-1].numpy(), [0.8, 0.5], atol=1e-6)

    local = torch.tensor([[1.0, 0.0], [0.0, 2.0]])
    base_pos = torch.tensor([[1.0, 2.0, 0.5], [0.0, 0.0, 0.5]])
    half = math.sqrt(0.5)
    yaw_90 = [half, 0.0, 0.0, half]
    roll_90 = [half, half, 0.0, 0.0]  # tilt only: no rotation of the scan grid
    world = scan_points_world(local, base_pos, torch.tensor([yaw_90, roll_90]))
    np.testing.assert_allclose(world[0].numpy(), [[1.0, 3.0], [-1.0, 2.0]], atol=1e-6)
    np.testing.assert_allclose(world[1].numpy(), local.numpy(), atol=1e-6)


# ----------------------------------------------------------------------------- MuJoCo


def hfield_model(hfield, spheres_xy=()) -> mujoco.MjModel:
    """Model with the heightfield as a static geom and free spheres (group 1) above it."""
    size = " ".join(f"{v:.9g}" for v in hfield.size)
    pos = " ".join(f"{v:.9g}" for v in hfield.pos)
    bodies = "".join(
        f'<body pos="{x} {y} 1"><freejoint/><geom type="sphere" size="0.05" group="1"/></body>' for x, y in spheres_xy
    )
    xml = (
        f'<mujoco><option timestep="0.002"/><asset><hfield name="terrain" '
        f'nrow="{hfield.nrow}" ncol="{hfield.ncol}" size="{size}"/></asset><worldbody>'
        f'<geom type="hfield" hfield="terrain" pos="{pos}"/>{bodies}</worldbody></mujoco>'
    )
    model = mujoco.MjModel.from_xml_string(xml)
    model.hfield_data[:] = hfield.elevation.ravel()
    return model


def ray_height(model: mujoco.MjModel, data: mujoco.MjData, x: float, y: float) -> float:
    """Surface height under (x, y) from a downward ray that sees geom group 0 only.

    The ray is moved 0.1 mm toward the field centre: a ray exactly through a sample (a triangle
    vertex) or along the outer edge can slip past the top faces.
    """
    centre = model.geom_pos[0]
    nudge = [1e-4 if centre[k] >= v else -1e-4 for k, v in enumerate((x, y))]
    geom_id = np.zeros(1, dtype=np.int32)
    group_mask = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)
    origin = np.array([x + nudge[0], y + nudge[1], 10.0])
    distance = mujoco.mj_ray(model, data, origin, np.array([0.0, 0.0, -1.0]), group_mask, 1, -1, geom_id)
    assert distance >= 0, f"ray at ({x}, {y}) missed the heightfield"
    return 10.0 - distance


def test_mujoco_hfield_sample_positions_match_array():
    """Rays at every sample of an asymmetric array read back exactly that sample's height."""
    heights = (rng(0).integers(-20, 40, size=(9, 6)) * VS).astype(np.float32)
    first_xy = (-0.3, 0.2)
    hfield = heights_to_mujoco_hfield(heights, 0.1, first_xy, VS)
    assert (hfield.nrow, hfield.ncol) == (6, 9)
    model = hfield_model(hfield)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for a in range(9):
        for b in range(6):
            x, y = first_xy[0] + a * 0.1, first_xy[1] + b * 0.1
            assert ray_height(model, data, x, y) == pytest.approx(heights[a, b], abs=1.5e-3)


def test_mjspec_userdata_takes_the_same_order():
    """Building through MjSpec (as the scene builder does) stores the elevation unchanged."""
    heights = (rng(1).integers(0, 30, size=(7, 4)) * VS).astype(np.float32)
    hfield = heights_to_mujoco_hfield(heights, 0.1, (0.0, 0.0), VS)
    spec = mujoco.MjSpec()
    spec.add_hfield(
        name="terrain",
        nrow=hfield.nrow,
        ncol=hfield.ncol,
        size=list(hfield.size),
        userdata=hfield.elevation.ravel().tolist(),
    )
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain", pos=list(hfield.pos))
    np.testing.assert_array_equal(spec.compile().hfield_data, hfield.elevation.ravel())


def test_mujoco_sphere_rests_on_block_at_expected_xy():
    """A block at one (x, y) supports a dropped sphere there, and not at the transposed spot."""
    heights = np.zeros((30, 20), dtype=np.float32)
    heights[20:26, 3:8] = 0.3  # samples x in [2.0, 2.5], y in [0.3, 0.7] from the first sample
    first_xy = (-1.0, -0.5)
    hfield = heights_to_mujoco_hfield(heights, 0.1, first_xy, VS)
    block_xy = (first_xy[0] + 2.25, first_xy[1] + 0.5)
    transposed_xy = (first_xy[0] + 0.5, first_xy[1] + 1.9)
    model = hfield_model(hfield, [block_xy, transposed_xy, (0.0, 0.0)])
    data = mujoco.MjData(model)
    for _ in range(600):
        mujoco.mj_step(model, data)
    rest_z = data.qpos.reshape(-1, 7)[:, 2]
    np.testing.assert_allclose(rest_z, [0.35, 0.05, 0.05], atol=3e-3)


def test_grid_to_mujoco_hfield_uses_world_coordinates():
    cfg = {
        "types": {
            "obstacles": {
                "fn": "discrete_obstacles",
                "proportion": 1.0,
                "min_size_m": 0.4,
                "max_size_m": 0.9,
                "platform_size_m": 0.0,
            }
        },
        "tile_length": 2.0,
        "num_rows": 2,
        "num_cols": 2,
        "border_size": 0.5,
    }
    grid = generate_terrain(cfg, seed=1)
    hfield = grid.to_mujoco_hfield()
    model = hfield_model(hfield)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for a, b in rng(2).integers(1, grid.heights.shape[0] - 1, size=(40, 2)):
        x, y = a * HS - grid.border_size, b * HS - grid.border_size  # world of pixel (a, b)
        assert ray_height(model, data, x, y) == pytest.approx(grid.heights[a, b], abs=1.5e-3)


def test_grid_splits_into_small_hfields_that_share_their_edges():
    """Chunks of at most chunk_m a side put every sample of the grid at its world xy and height;
    neighbouring chunks repeat their common edge, so the surface has no gap."""
    cfg = {
        "types": {
            "obstacles": {
                "fn": "discrete_obstacles",
                "proportion": 1.0,
                "min_size_m": 0.4,
                "max_size_m": 0.9,
                "platform_size_m": 0.0,
            }
        },
        "tile_length": 2.0,
        "num_rows": 2,
        "num_cols": 3,
        "border_size": 0.5,
    }
    grid = generate_terrain(cfg, seed=1)  # 50 x 70 samples
    hfields = grid.to_mujoco_hfields(chunk_m=2.0)
    assert len(hfields) == 3 * 4
    seen = np.zeros(grid.heights.shape, dtype=int)
    for hf in hfields:
        assert max(hf.size[0], hf.size[1]) <= 1.0 + 1e-6
        x = hf.pos[0] - hf.size[0] + np.arange(hf.ncol) * HS  # elevation is [row = y, col = x]
        y = hf.pos[1] - hf.size[1] + np.arange(hf.nrow) * HS
        a = np.rint((x + grid.border_size) / HS).astype(int)
        b = np.rint((y + grid.border_size) / HS).astype(int)
        np.testing.assert_allclose(hf.pos[2] + hf.elevation * hf.size[2], grid.heights[np.ix_(a, b)].T, atol=1e-6)
        seen[np.ix_(a, b)] += 1
    assert seen.min() == 1 and seen[20, 5] == 2 and seen[20, 20] == 4  # edges and corners shared
    spec = mujoco.MjSpec()
    for i, hf in enumerate(hfields):
        spec.add_hfield(
            name=f"h{i}", nrow=hf.nrow, ncol=hf.ncol, size=list(hf.size), userdata=hf.elevation.ravel().tolist()
        )
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname=f"h{i}", pos=list(hf.pos))
    model = spec.compile()
    np.testing.assert_array_equal(model.hfield_data, np.concatenate([hf.elevation.ravel() for hf in hfields]))


# ----------------------------------------------------------------------------- rendering


def test_render_smoke(tmp_path):
    grid = generate_terrain({"types": ROUGH_MIX, "border_size": 3.0, "num_rows": 3, "num_cols": 6}, seed=0)
    robots = grid.origins[..., :2].reshape(-1, 2)
    terrain_png = render_terrain(grid, tmp_path / "terrain.png", robot_xy=robots)
    hist = np.arange(18).reshape(6, 3)
    hist_png = render_level_distribution(hist, grid.type_names, tmp_path / "levels.png")
    for png in (terrain_png, hist_png):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_render_command_names_an_unknown_preset_and_the_available_ones(capsys):
    """A usage error (exit status 2, one line), not a traceback."""
    from leggedrl.envs.terrain.render import main

    with pytest.raises(SystemExit) as exit_info:
        main(["--preset", "no_such_preset"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "no terrain preset 'no_such_preset'" in err and "rough, rough_slopes" in err and "Traceback" not in err


@pytest.mark.parametrize("border_geom", ["hfield", "box"])
def test_the_collision_surface_is_the_grid_with_either_border(border_geom):
    """Rays cast down in plain MuJoCo meet the ground at the grid's height at every sample, on the tiles,
    at their edges and on the border, whether the border is heightfield chunks or four boxes."""
    import mujoco

    from leggedrl.envs.terrain.heightfield_ground import HeightfieldGround

    cfg = {"types": ROUGH_MIX, "border_size": 1.0, "num_rows": 2, "num_cols": 3, "tile_length": 2.0}
    cfg |= {"hfield_chunk_m": 2.0, "border_geom": border_geom}
    ground = HeightfieldGround(cfg, 1, torch.device("cpu"), torch.Generator())
    spec = mujoco.MjSpec()
    ground.add_to_spec(spec)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    grid = ground.grid
    boxes = sum(model.geom_type == mujoco.mjtGeom.mjGEOM_BOX)
    assert boxes == (4 if border_geom == "box" else 0)
    geomid = np.zeros(1, dtype=np.int32)
    rng = np.random.default_rng(0)
    samples = rng.integers(0, grid.heights.shape, size=(400, 2))
    for a, b in samples:
        x, y = a * grid.horizontal_scale - grid.border_size, b * grid.horizontal_scale - grid.border_size
        # just inside a cell, off the box/field seams and off the cell's diagonal (mj_ray can slip through it)
        inward = np.where(np.array([a, b]) < np.array(grid.heights.shape) - 1, 1.0, -1.0) * [1e-4, 3e-4]
        start = np.array([x + inward[0], y + inward[1], 5.0])
        dist = mujoco.mj_ray(model, data, start, np.array([0.0, 0.0, -1.0]), None, 1, -1, geomid)
        assert dist > 0, f"no ground under sample ({a}, {b})"
        assert 5.0 - dist == pytest.approx(float(grid.heights[a, b]), abs=2e-3), (a, b)


def test_a_border_that_is_not_flat_cannot_be_boxes():
    grid = generate_terrain({"types": ROUGH_MIX, "border_size": 1.0, "num_rows": 2, "num_cols": 3}, seed=0)
    grid.heights[0, 0] = 0.3
    with pytest.raises(ValueError, match="not flat"):
        grid.flat_border_boxes()
