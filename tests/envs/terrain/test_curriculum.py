"""Game-inspired terrain curriculum rules on synthetic distances and commands."""

from __future__ import annotations

import pytest
import torch

from leggedrl.envs.terrain.curriculum import assign_columns, initial_levels, level_histogram, update_terrain_levels

TILE_LENGTH, EPISODE_S, NUM_ROWS = 8.0, 20.0, 10


def update(levels, distance, command, reset=None, generator=None):
    """Apply the rule with legged_gym's constants; all worlds reset unless told otherwise."""
    levels = torch.as_tensor(levels)
    reset = torch.ones_like(levels, dtype=torch.bool) if reset is None else torch.as_tensor(reset)
    return update_terrain_levels(
        levels,
        None,
        torch.as_tensor(distance),
        torch.as_tensor(command),
        EPISODE_S,
        TILE_LENGTH,
        NUM_ROWS,
        reset,
        generator,
    )


def test_promote_when_walking_past_half_a_tile():
    # 4.5 m > 4 m: up, even though a 1 m/s command asked for 10 m (up wins over down)
    new = update([3, 3], [4.5, 4.5], [0.0, 1.0])
    assert new.tolist() == [4, 4]


def test_demote_when_covering_less_than_half_the_commanded_distance():
    # command 0.5 m/s for 20 s = 10 m; half of that is 5 m > 2 m walked
    new = update([3], [2.0], [0.5])
    assert new.tolist() == [2]


def test_neither_rule_keeps_the_level():
    # 3 m walked: not past 4 m; command 0.25 m/s -> threshold 2.5 m, so not demoted either
    new = update([3, 6], [3.0, 4.0], [0.25, 0.0])
    assert new.tolist() == [3, 6]


def test_demotion_stops_at_level_zero():
    new = update([0], [0.0], [1.0])
    assert new.tolist() == [0]


def test_loop_back_to_random_level_in_range():
    generator = torch.Generator().manual_seed(0)
    num = 2000
    new = update(torch.full((num,), NUM_ROWS - 1), torch.full((num,), 5.0), torch.zeros(num), generator=generator)
    assert int(new.min()) >= 0 and int(new.max()) < NUM_ROWS
    assert set(new.tolist()) == set(range(NUM_ROWS))  # uniform over all levels
    again = update(
        torch.full((num,), NUM_ROWS - 1),
        torch.full((num,), 5.0),
        torch.zeros(num),
        generator=torch.Generator().manual_seed(0),
    )
    assert torch.equal(new, again)


def test_non_reset_worlds_unchanged():
    levels = torch.tensor([0, 3, 5, 9, 9])
    reset = torch.tensor([False, True, False, False, True])
    new = update(levels, [5.0, 5.0, 0.0, 5.0, 0.0], [0.0, 0.0, 1.0, 0.0, 1.0], reset)
    assert new.tolist() == [0, 4, 5, 9, 8]
    assert new.dtype == levels.dtype and new.shape == levels.shape


def test_initial_levels_inclusive_range():
    levels = initial_levels(5000, 5, torch.Generator().manual_seed(1))
    assert levels.dtype == torch.int64
    assert set(levels.tolist()) == set(range(6))


def test_assign_columns_contiguous_even_blocks():
    assert assign_columns(10, 4).tolist() == [0, 0, 0, 1, 1, 2, 2, 2, 3, 3]
    cols = assign_columns(4096, 20)
    counts = torch.bincount(cols, minlength=20)
    assert counts.min() >= 204 and counts.max() <= 205 and int(counts.sum()) == 4096
    assert bool((cols[1:] >= cols[:-1]).all())


def test_level_histogram_counts_per_type_and_level():
    col_type = torch.tensor([0, 0, 1, 2])  # columns 0-1 are type 0
    cols = torch.tensor([0, 1, 1, 2, 3, 3, 3])
    levels = torch.tensor([0, 0, 4, 2, 1, 1, 9])
    hist = level_histogram(levels, cols, col_type, num_types=3, num_rows=NUM_ROWS)
    expected = torch.zeros(3, NUM_ROWS, dtype=torch.int64)
    for c, level in zip(cols.tolist(), levels.tolist()):
        expected[col_type[c], level] += 1
    assert torch.equal(hist, expected)


def test_the_loop_back_caps_the_mean_level_of_a_policy_that_crosses_every_tile():
    """Robots that always walk off their tile spread as (k + 1) / 55 over the 10 levels: mean 6.0, 2/11 on
    the top level, whatever the rate at which they cross (the same at every level). A policy that solves every tile
    cannot show a mean level of 7.5 under this rule."""
    generator = torch.Generator().manual_seed(0)
    n = 20000
    for crossing in (1.0, 0.5):  # the rest of the episodes stay (no demotion)
        levels = initial_levels(n, 5, generator)
        for _ in range(300):
            crossed = torch.rand(n, generator=generator) < crossing
            levels = update(levels, torch.where(crossed, 4.5, 3.0), torch.full((n,), 0.2), generator=generator)
        share = torch.bincount(levels, minlength=NUM_ROWS).float() / n
        expected = (torch.arange(NUM_ROWS) + 1) / (NUM_ROWS * (NUM_ROWS + 1) / 2)
        assert levels.float().mean() == pytest.approx(2 * (NUM_ROWS - 1) / 3, abs=0.06)
        assert share == pytest.approx(expected, abs=0.01)


def test_robots_that_rarely_cross_the_top_level_gather_there_above_the_mean_of_a_perfect_policy():
    """Level-dependent success lifts the mean over 6.0: robots that cross every level below the top but on the top
    cross in 20 % of their episodes, are demoted in 10 % and stay otherwise reach ~7.3 with half of them on top (the
    Markov chain of this rule: 7.30 and 0.50). A high mean level can mean a top level that is not being solved."""
    generator = torch.Generator().manual_seed(0)
    n = 20000
    levels = initial_levels(n, 5, generator)
    for _ in range(400):
        draw = torch.rand(n, generator=generator)
        at_top = levels == NUM_ROWS - 1
        # 4.5 m crosses, 3.0 m of the 2 m asked for stays, 1.0 m is demoted (commands of 0.2 m/s)
        distance = torch.where(at_top & (draw >= 0.2), torch.where(draw < 0.3, 1.0, 3.0), 4.5)
        levels = update(levels, distance, torch.full((n,), 0.2), generator=generator)
    assert levels.float().mean() == pytest.approx(7.30, abs=0.06)
    assert (levels == NUM_ROWS - 1).float().mean() == pytest.approx(0.50, abs=0.02)
