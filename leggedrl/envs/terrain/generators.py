"""Per-type sub-terrain generators (pure numpy), following legged_gym's terrain set.

Every generator has the signature

    fn(rng, tile_px, difficulty, horizontal_scale, vertical_scale, **params) -> heights [tile_px, tile_px]

and returns float32 heights in metres. Axis 0 of the result runs along world x, axis 1 along
world y. ``difficulty`` is in [0, 1): legged_gym uses level / num_rows. Heights are quantized
to whole ``vertical_scale`` units wherever legged_gym's int16 heightfield quantizes them, so the
geometry matches legged_gym's at the same scales.

Sign convention shared by ``pyramid_slope``, ``rough_slope`` and ``stairs``: ``sign`` is the sign
of the centre platform height relative to the tile edge, exactly as legged_gym's signed slope and
step height. ``sign=+1`` is a hill (the robot spawns on top and walks *down*), ``sign=-1`` is a pit
(the robot spawns at the bottom and climbs *up* and out: legged_gym's "stairs up").

A terrain type is one of these functions plus the keyword parameters given in the YAML preset.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

TerrainGenerator = Callable[..., np.ndarray]


def metres_to_px(length_m: float, horizontal_scale: float) -> int:
    """Whole number of pixels for a length; rounds so 0.3 m / 0.1 m gives 3, not 2 (float noise)."""
    return int(round(length_m / horizontal_scale))


def metres_to_units(height_m: float, vertical_scale: float) -> int:
    """Whole height units, truncated toward zero like legged_gym's int(); float noise removed first."""
    return int(np.trunc(np.round(height_m / vertical_scale, 4)))


def _units_to_metres(units: np.ndarray, vertical_scale: float) -> np.ndarray:
    """Integer-unit heights -> float32 metres."""
    return (np.asarray(units, dtype=np.float64) * vertical_scale).astype(np.float32)


def bilinear_upsample(coarse: np.ndarray, out_shape: tuple[int, int]) -> np.ndarray:
    """Corner-aligned bilinear resampling of a 2D array (first and last samples coincide).

    Replaces the ``scipy.interpolate.interp2d(kind='linear')`` call legged_gym uses, which maps
    ``linspace(0, L, n_coarse)`` onto ``linspace(0, L, n_fine)``.
    """
    result = np.asarray(coarse, dtype=np.float64)
    for axis, out_len in enumerate(out_shape):
        in_len = result.shape[axis]
        if in_len == 1:
            result = np.repeat(result, out_len, axis=axis)
            continue
        position = np.linspace(0.0, in_len - 1, out_len)
        lower = np.clip(np.floor(position).astype(np.int64), 0, in_len - 2)
        weight = position - lower
        weight_shape = [1, 1]
        weight_shape[axis] = out_len
        weight = weight.reshape(weight_shape)
        result = np.take(result, lower, axis=axis) * (1.0 - weight) + np.take(result, lower + 1, axis=axis) * weight
    return result


def _pyramid_slope_units(
    tile_px: int, slope: float, platform_size_m: float, horizontal_scale: float, vertical_scale: float
) -> np.ndarray:
    """Signed pyramid in integer units: max_h * tent(x) * tent(y), clipped at the platform corner.

    The tents are 1 at the centre pixel and 0 at the edge, so the gradient along the centre axes is
    exactly ``slope``. Clipping at the value found at the corner of the platform square flattens
    the top (a star-shaped plateau larger than the platform, as in legged_gym).
    """
    centre = tile_px // 2
    max_height_units = metres_to_units(slope * centre * horizontal_scale, vertical_scale)
    tent = centre - np.abs(centre - np.arange(tile_px))  # integer, centre at the peak
    numerator = max_height_units * np.outer(tent, tent)
    units = np.trunc(numerator / float(centre * centre))
    corner = centre - metres_to_px(platform_size_m / 2.0, horizontal_scale)
    corner_units = units[corner, corner]
    return np.clip(units, min(corner_units, 0.0), max(corner_units, 0.0))


def flat(
    rng: np.random.Generator, tile_px: int, difficulty: float, horizontal_scale: float, vertical_scale: float
) -> np.ndarray:
    """Flat ground at height 0."""
    return np.zeros((tile_px, tile_px), dtype=np.float32)


def pyramid_slope(
    rng: np.random.Generator,
    tile_px: int,
    difficulty: float,
    horizontal_scale: float,
    vertical_scale: float,
    sign: int = 1,
    slope_per_difficulty: float = 0.4,
    platform_size_m: float = 3.0,
) -> np.ndarray:
    """Smooth pyramid whose inclination (tan) is ``slope_per_difficulty * difficulty``.

    legged_gym: slope 0 ... 0.36 over levels 0-9 (19.8 deg at the top level; 0.4 = 21.8 deg at
    difficulty 1). ``sign`` +1 = hill, -1 = pit (see the module docstring).
    """
    slope = float(np.sign(sign)) * slope_per_difficulty * difficulty
    units = _pyramid_slope_units(tile_px, slope, platform_size_m, horizontal_scale, vertical_scale)
    return _units_to_metres(units, vertical_scale)


def rough_slope(
    rng: np.random.Generator,
    tile_px: int,
    difficulty: float,
    horizontal_scale: float,
    vertical_scale: float,
    sign: int = 1,
    slope_per_difficulty: float = 0.4,
    platform_size_m: float = 3.0,
    noise_amplitude_m: float = 0.05,
    noise_step_m: float = 0.005,
    noise_grid_m: float = 0.2,
) -> np.ndarray:
    """Pyramid slope plus uniform noise, like legged_gym's rough slope.

    Noise heights are drawn uniformly from {-A, -A+step, ..., +A} on a coarse grid of
    ``noise_grid_m`` spacing, bilinearly upsampled to the tile, rounded to whole units and added
    everywhere (platform included). The noise amplitude does not depend on difficulty.
    """
    units = _pyramid_slope_units(
        tile_px,
        float(np.sign(sign)) * slope_per_difficulty * difficulty,
        platform_size_m,
        horizontal_scale,
        vertical_scale,
    )
    amplitude_units = metres_to_units(noise_amplitude_m, vertical_scale)
    step_units = max(metres_to_units(noise_step_m, vertical_scale), 1)
    noise_levels = np.arange(-amplitude_units, amplitude_units + step_units, step_units)
    coarse_px = max(int(round(tile_px * horizontal_scale / noise_grid_m)), 2)
    coarse_noise = rng.choice(noise_levels, size=(coarse_px, coarse_px))
    noise = np.rint(bilinear_upsample(coarse_noise, (tile_px, tile_px)))
    return _units_to_metres(units + noise, vertical_scale)


def stairs(
    rng: np.random.Generator,
    tile_px: int,
    difficulty: float,
    horizontal_scale: float,
    vertical_scale: float,
    sign: int = 1,
    step_width_m: float = 0.30,
    step_height_base_m: float = 0.05,
    step_height_per_difficulty: float = 0.18,
    platform_size_m: float = 3.0,
) -> np.ndarray:
    """Pyramid stairs: concentric square rings, each one step higher than the ring outside it.

    Step height = base + per_difficulty * difficulty (0.05 ... 0.21 m in legged_gym), truncated to
    whole units. legged_gym shrinks the square by one step width per side while it is wider than
    the platform, which gives 9 steps and a 2.6 m top for 8 m tiles; the ring index here reproduces
    that. Neighbouring pixels jump by a whole step, so step faces are vertical in the array.
    ``sign`` -1 = pit = "stairs up" for a robot walking out of the centre.
    """
    step_px = max(metres_to_px(step_width_m, horizontal_scale), 1)
    platform_px = metres_to_px(platform_size_m, horizontal_scale)
    step_units = metres_to_units(step_height_base_m + step_height_per_difficulty * difficulty, vertical_scale)
    num_steps = max(int(np.ceil((tile_px - platform_px) / (2 * step_px))), 0)
    index = np.arange(tile_px)
    distance_to_edge_1d = np.minimum(index, tile_px - 1 - index)
    distance_to_edge_px = np.minimum.outer(distance_to_edge_1d, distance_to_edge_1d)
    ring = np.minimum(distance_to_edge_px // step_px, num_steps)
    return _units_to_metres(float(np.sign(sign)) * step_units * ring, vertical_scale)


def discrete_obstacles(
    rng: np.random.Generator,
    tile_px: int,
    difficulty: float,
    horizontal_scale: float,
    vertical_scale: float,
    num_rects: int = 20,
    min_size_m: float = 1.0,
    max_size_m: float = 2.0,
    lattice_m: float = 0.4,
    height_base_m: float = 0.05,
    height_per_difficulty: float = 0.2,
    platform_size_m: float = 3.0,
) -> np.ndarray:
    """Random rectangular blocks and holes on flat ground, central platform cleared.

    ``num_rects`` rectangles with sides from arange(min, max, lattice) ({1.0, 1.4, 1.8} m by
    default) and corners on the same lattice; each overwrites the area it covers with a height from
    {-H, -H/2, +H/2, +H}, H = base + per_difficulty * difficulty in whole units (H/2 floored).
    """
    lattice_px = max(metres_to_px(lattice_m, horizontal_scale), 1)
    side_choices = np.arange(
        metres_to_px(min_size_m, horizontal_scale), metres_to_px(max_size_m, horizontal_scale), lattice_px
    )
    height_units = metres_to_units(height_base_m + height_per_difficulty * difficulty, vertical_scale)
    half_units = height_units // 2
    height_choices = np.array([-height_units, -half_units, half_units, height_units])
    units = np.zeros((tile_px, tile_px))
    for _ in range(num_rects):
        side_x, side_y = rng.choice(side_choices, size=2)
        start_x = rng.choice(np.arange(0, tile_px - side_x, lattice_px))
        start_y = rng.choice(np.arange(0, tile_px - side_y, lattice_px))
        units[start_x : start_x + side_x, start_y : start_y + side_y] = rng.choice(height_choices)
    platform_px = metres_to_px(platform_size_m, horizontal_scale)
    low, high = (tile_px - platform_px) // 2, (tile_px + platform_px) // 2
    units[low:high, low:high] = 0.0
    return _units_to_metres(units, vertical_scale)


TERRAIN_GENERATORS: dict[str, TerrainGenerator] = {
    "flat": flat,
    "pyramid_slope": pyramid_slope,
    "rough_slope": rough_slope,
    "stairs": stairs,
    "discrete_obstacles": discrete_obstacles,
}


def get_generator(name: str) -> TerrainGenerator:
    """Generator registered under ``name``; ValueError naming the valid choices otherwise."""
    if name not in TERRAIN_GENERATORS:
        raise ValueError(f"unknown terrain generator {name!r}; valid names: {', '.join(sorted(TERRAIN_GENERATORS))}")
    return TERRAIN_GENERATORS[name]
