"""Game-inspired terrain curriculum (Rudin et al. 2021, legged_gym ``_update_terrain_curriculum``).

Every world owns a terrain column (type, fixed for the run) and a row (level). At reset, a world
that walked off its tile (further than half a tile from its origin) moves one level up; one that
covered less than half the distance its velocity command asked for moves one level down. Worlds
promoted past the last level loop back to a uniformly random level, which keeps them spread out
and avoids forgetting easy terrain.

The loop-back caps the mean level: a policy that walks off every tile it is given spends, per pass from
a random start, one episode on every level from the start up, so level k holds (k + 1) / (n (n + 1) / 2)
of the robots, 2 / (n + 1) of them on the top level, and the mean is 2 (n - 1) / 3: 6.0 for legged_gym's
10 levels (docs/parity.md). The top level's own success rate says how well the hardest level is solved.

All functions are batched torch code: no Python loops over worlds and no host syncs.
"""

from __future__ import annotations

import torch


def _device_of(generator: torch.Generator | None, device: torch.device | str | None) -> torch.device:
    """Explicit device, else the generator's device, else CPU."""
    if device is not None:
        return torch.device(device)
    return generator.device if generator is not None else torch.device("cpu")


def walked_off(distance: torch.Tensor, tile_length: float) -> torch.Tensor:
    """Robots that walked farther than half a tile from its centre: they crossed it (and are promoted)."""
    return distance > tile_length / 2.0


def update_terrain_levels(
    levels: torch.Tensor,
    types_unused: torch.Tensor | None,
    distance: torch.Tensor,
    command_xy_norm: torch.Tensor,
    episode_length_s: float,
    tile_length: float,
    num_rows: int,
    reset_mask: torch.Tensor,
    generator: torch.Generator | None = None,
) -> torch.Tensor:
    """New levels [N] after applying the promote/demote rule to the worlds in ``reset_mask``.

    Args:
        levels: int64 [N] current level (row) of every world.
        types_unused: accepted for call compatibility; the rule is the same for every terrain
            type, as in legged_gym.
        distance: [N] xy distance (m) walked from the tile origin during the episode.
        command_xy_norm: [N] norm of the commanded xy velocity (m/s) at reset time.
        episode_length_s: maximum episode duration (legged_gym: 20 s).
        tile_length: tile side (m); walking further than half of it counts as solving the tile.
        num_rows: number of levels; reaching it loops back to a random level in [0, num_rows).
        reset_mask: bool [N], worlds being reset now; all other worlds keep their level.
        generator: torch generator (on ``levels.device``) for the loop-back draw.
    """
    move_up = walked_off(distance, tile_length)
    move_down = (distance < command_xy_norm * episode_length_s * 0.5) & ~move_up
    stepped = levels + move_up.long() - move_down.long()
    random_levels = torch.randint(0, num_rows, levels.shape, generator=generator, device=levels.device)
    looped = torch.where(stepped >= num_rows, random_levels, stepped.clamp_min(0))
    return torch.where(reset_mask, looped, levels)


def initial_levels(
    num_envs: int,
    max_init_level: int,
    generator: torch.Generator | None = None,
    device: torch.device | str | None = None,
) -> torch.Tensor:
    """Starting level per world, uniform in [0, max_init_level] (inclusive, legged_gym)."""
    return torch.randint(0, max_init_level + 1, (num_envs,), generator=generator, device=_device_of(generator, device))


def assign_columns(num_envs: int, num_cols: int, device: torch.device | str | None = None) -> torch.Tensor:
    """Terrain column per world: floor(i / (num_envs / num_cols)), contiguous even blocks."""
    env_ids = torch.arange(num_envs, device=_device_of(None, device), dtype=torch.float64)
    return torch.div(env_ids, num_envs / num_cols, rounding_mode="floor").long()


def level_histogram(
    levels: torch.Tensor, cols: torch.Tensor, col_type: torch.Tensor, num_types: int, num_rows: int
) -> torch.Tensor:
    """Number of worlds per (terrain type, level): int64 [num_types, num_rows].

    ``col_type`` [num_cols] maps a column to its type index (``TerrainGrid.col_types``).
    """
    col_type = torch.as_tensor(col_type, device=levels.device, dtype=torch.long)
    world_types = col_type[cols.long()]
    flat_bins = world_types * num_rows + levels.long().clamp(0, num_rows - 1)
    counts = torch.bincount(flat_bins, minlength=num_types * num_rows)
    return counts.reshape(num_types, num_rows)
