"""The physical size of a terrain level: what a difficulty means in metres or degrees, per generator.

The traversability results are plotted against these (step height for stairs, obstacle height for
discrete obstacles, inclination for slopes), as in the paper's figure. Each value is computed the
way the generator in `terrain_types.py` computes it, quantisation to whole height units included,
with the generator's own defaults for parameters the preset leaves out.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

from leggedrl.envs.terrain.generation import TerrainType
from leggedrl.envs.terrain.generators import metres_to_units


class LevelParameter(NamedTuple):
    name: str  # e.g. "step height"
    unit: str  # "m", "deg" or "" (flat: no parameter)
    value: float


def _quantised(height_m: float, vertical_scale: float) -> float:
    return metres_to_units(height_m, vertical_scale) * vertical_scale


def _step_height(p: Mapping[str, Any], difficulty: float, vertical_scale: float) -> LevelParameter:
    height = p["step_height_base_m"] + p["step_height_per_difficulty"] * difficulty
    return LevelParameter("step height", "m", _quantised(height, vertical_scale))


def _obstacle_height(p: Mapping[str, Any], difficulty: float, vertical_scale: float) -> LevelParameter:
    height = p["height_base_m"] + p["height_per_difficulty"] * difficulty
    return LevelParameter("obstacle height", "m", _quantised(height, vertical_scale))


def _slope(p: Mapping[str, Any], difficulty: float, vertical_scale: float) -> LevelParameter:
    return LevelParameter("slope", "deg", math.degrees(math.atan(p["slope_per_difficulty"] * difficulty)))


def _none(p: Mapping[str, Any], difficulty: float, vertical_scale: float) -> LevelParameter:
    return LevelParameter("none", "", 0.0)


PARAMETERS: dict[str, Callable[[Mapping[str, Any], float, float], LevelParameter]] = {
    "stairs": _step_height,
    "discrete_obstacles": _obstacle_height,
    "pyramid_slope": _slope,
    "rough_slope": _slope,
    "flat": _none,
}


def level_parameter(terrain_type: TerrainType, difficulty: float, vertical_scale: float) -> LevelParameter:
    """The physical parameter of `terrain_type` at `difficulty` (level / num_rows)."""
    generator = terrain_type.generator.__name__
    if generator not in PARAMETERS:
        raise ValueError(
            f"no physical parameter is defined for terrain generator {generator!r}; known: {sorted(PARAMETERS)}"
        )
    defaults = {
        name: p.default
        for name, p in inspect.signature(terrain_type.generator).parameters.items()
        if p.default is not inspect.Parameter.empty
    }
    return PARAMETERS[generator]({**defaults, **terrain_type.params}, difficulty, vertical_scale)
