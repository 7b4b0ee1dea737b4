"""The evaluation machinery on a tiny terrain with a fresh (untrained) policy: robots on their tiles with the
paper's commands, levels that never move, one table row per type x level with the generator's parameter,
the tracking bins, and the files of the command."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import torch
from conftest import CONF, TINY_ROUGH
from fresh_checkpoint import write_fresh_checkpoint
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from leggedrl.tools.evaluate import (
    evaluate,
    run_traversability,
    tracking_commands,
    tracking_env,
    tracking_table,
    traversability_env,
)
from leggedrl.tools.policy import load_policy, nominal_env_config

# a smaller grid alone (rough's level_range [0, 9] left as it is): evaluate derives the rows to test
SMALLER_ROUGH = ("terrain=rough", "terrain.num_rows=2", "terrain.num_cols=5", "terrain.border_size=2.0")
# rough's columns for num_cols=5 (choice = col / 5 + 0.001 against the cumulative proportions)
COLUMN_TYPES = ["slope_up", "stairs_up", "stairs_up", "stairs_down", "obstacles"]


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    return write_fresh_checkpoint(tmp_path_factory.mktemp("run"), *TINY_ROUGH)


@pytest.mark.slow
def test_traversability_places_robots_and_keeps_levels_fixed(checkpoint):
    policy = load_policy(checkpoint)
    terrain = dict(policy.config.terrain)
    env = traversability_env(
        policy, terrain, robots_per_tile=1, forward=0.75, lateral=[-0.1, 0.1], device=torch.device("cpu"), seed=0
    )
    assert env.num_envs == 10
    assert env.ground.grid.tile_type_names == COLUMN_TYPES
    levels, cols = env.ground.levels.clone(), env.ground.cols.clone()
    assert levels.tolist() == [0] * 5 + [1] * 5 and cols.tolist() == list(range(5)) * 2

    table = run_traversability(env, policy, steps=2)

    # levels fixed, robots started at the exact tile centres, commands as the paper's and never resampled
    assert torch.equal(env.ground.levels, levels) and torch.equal(env.ground.cols, cols)
    torch.testing.assert_close(env.ground.origins, env.ground.tile_origins[levels, cols])
    values = env.commands.values
    assert torch.all(values[:, 0] == 0.75) and torch.all(values[:, 1].abs() <= 0.1) and torch.all(values[:, 2] == 0)
    assert values[:, 1].unique().numel() > 1  # each robot drew its own lateral command

    assert [(r["terrain"], r["level"]) for r in table] == [
        (t, level) for t in ("slope_up", "stairs_up", "stairs_down", "obstacles") for level in (0, 1)
    ]
    assert sum(r["robots"] for r in table) == 10
    assert all(0.0 <= r["success_rate"] <= 1.0 and 0.0 <= r["fall_rate"] <= 1.0 for r in table)
    assert all(r["difficulty"] == r["level"] / 2 for r in table)

    heights, grid = env.ground.grid.heights, env.ground.grid
    hs, px, border = grid.horizontal_scale, grid.tile_px, grid.border_px

    def tile(level: int, col: int) -> np.ndarray:
        x0, y0 = border + level * px, border + col * px
        return heights[x0 : x0 + px, y0 : y0 + px]

    by_key = {(r["terrain"], r["level"]): r for r in table}
    for level in (0, 1):
        # stairs: the first ring is one step above (stairs_down) or below (stairs_up) the tile edge
        step_px = round(0.30 / hs)
        for name, col in (("stairs_up", 1), ("stairs_down", 3)):
            t = tile(level, col)
            assert by_key[(name, level)]["parameter"] == "step height"
            assert by_key[(name, level)]["value"] == pytest.approx(abs(t[step_px, px // 2] - t[0, px // 2]), abs=1e-6)
        # slope: the gradient along the tile's centre line
        t = tile(level, 0)
        gradient = abs(t[5, px // 2] - t[0, px // 2]) / (5 * hs)
        assert by_key[("slope_up", level)]["value"] == pytest.approx(math.degrees(math.atan(gradient)), abs=0.05)
        # obstacles: every block is +-H or +-H/2
        t = tile(level, 4)
        h = by_key[("obstacles", level)]["value"]
        half = round(math.floor(h / 0.005 / 2) * 0.005, 4)
        assert {round(float(v), 4) for v in np.unique(np.abs(t))} <= {0.0, round(h, 4), half}
        assert np.abs(t).max() == pytest.approx(h, abs=1e-6)


@pytest.mark.slow
def test_a_robot_lost_to_an_unstable_world_is_not_a_fall_and_is_said(checkpoint, caplog, monkeypatch):
    """A contact pool too small for the broadphase (MJWarp then flags every world): the robots are counted as
    lost to unstable worlds, not as falls of the policy, and the evaluation says so with the buffer to raise."""
    import logging

    from leggedrl.envs.sim import BufferSizes
    from leggedrl.runtime import build

    # the evaluation probes its own buffers; this one answers with a 1-pair pool (each robot has more geoms
    # inside a heightfield's box)
    tiny = BufferSizes(nconmax=1, njmax=256)
    monkeypatch.setattr(build, "probe_buffer_sizes", lambda make_probe_env: (tiny, tiny))
    policy = load_policy(checkpoint)
    terrain = dict(policy.config.terrain)
    env = traversability_env(
        policy, terrain, robots_per_tile=1, forward=0.75, lateral=[-0.1, 0.1], device=torch.device("cpu"), seed=0
    )
    with caplog.at_level(logging.WARNING):
        table = run_traversability(env, policy, steps=2)
    assert all(r["unstable_rate"] == 1.0 and r["fall_rate"] == 0.0 and r["success_rate"] == 0.0 for r in table)
    messages = [r.getMessage() for r in caplog.records]
    assert any("10 of 10 robots ended in an unstable world" in m for m in messages), messages
    assert any("broadphase" in m and "env.buffers.nconmax=1 is too small" in m for m in messages), messages


def test_traversability_can_turn_the_robots_round(checkpoint):
    """`traversability.facing`: every robot starts turned by it, and the body-frame command walks it the world's other
    way (the test that told the world's direction from the body's, docs/results.md section 19)."""
    from leggedrl.envs.math_utils import yaw_from_quat

    policy = load_policy(checkpoint)
    env = traversability_env(
        policy,
        dict(policy.config.terrain),
        robots_per_tile=1,
        forward=0.75,
        lateral=[0.0, 0.0],
        device=torch.device("cpu"),
        seed=0,
        facing=math.pi,
    )
    env.reset()
    yaw = yaw_from_quat(env.state.base_quat)
    torch.testing.assert_close(yaw.abs(), torch.full_like(yaw, math.pi), atol=1e-5, rtol=0)
    assert torch.all(env.commands.values[:, 0] == 0.75)  # forwards for the body: towards -x of the world


def test_tracking_table_bins_by_command_speed():
    per_robot = {
        "command_vx": np.array([-1.0, -0.5, 0.0, 0.5, 1.0]),
        "mean_vx": np.array([-0.9, -0.5, 0.0, 0.4, 0.0]),
        "vx_abs_error": np.array([0.1, 0.0, 0.0, 0.1, 1.0]),
        "vy_abs_error": np.full(5, 0.05),
        "yaw_rate_abs_error": np.full(5, 0.02),
        "fell": np.array([False, False, False, False, True]),
        "unstable": np.zeros(5, dtype=bool),
    }
    table = tracking_table(per_robot, [0.0, 0.5, 1.0])
    assert [(r["abs_vx_from"], r["abs_vx_to"], r["robots"]) for r in table] == [(0.0, 0.5, 1), (0.5, 1.0, 4)]
    assert table[1]["fall_rate"] == 0.25
    assert table[1]["vx_abs_error"] == pytest.approx(0.2 / 3)  # the fallen robot is not scored
    with pytest.raises(ValueError, match="do not cover"):
        tracking_table(per_robot, [0.0, 0.5])
    # a robot lost to an unstable world: neither a fall nor scored
    lost = tracking_table({**per_robot, "unstable": np.array([False, False, False, True, False])}, [0.0, 0.5, 1.0])
    assert lost[1]["unstable_rate"] == 0.25 and lost[1]["fall_rate"] == 0.25
    assert lost[1]["vx_abs_error"] == pytest.approx(0.1 / 2)
    with pytest.raises(ValueError, match="increasing"):
        tracking_table(per_robot, [0.0, 1.0, 0.5])


def _commands_policy(lin_vel_x, zero_threshold=0.2):
    """What tracking_commands reads of a policy: its training's command range and zeroing threshold."""
    commands = {"ranges": {"lin_vel_x": lin_vel_x}, "zero_threshold": zero_threshold}
    return SimpleNamespace(config=OmegaConf.create({"env": {"commands": commands}}))


def test_tracking_leaves_out_the_speeds_the_training_zeroes():
    """A command of |v| <= zero_threshold is zeroed at every resampling: no policy learnt to walk that slowly
    (2026-12-25: the A1 rough policies that fell on flat ground fell at vx = 0.1 and 0.2 m/s only)."""
    vx = tracking_commands(_commands_policy([-1.0, 1.0]), 21).tolist()
    assert vx == pytest.approx(
        [-1.0, -0.9, -0.8, -0.7, -0.6, -0.5, -0.4, -0.3, 0.0, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0], abs=1e-6
    )
    assert tracking_commands(_commands_policy([-1.0, 1.0], zero_threshold=0.0), 21).numel() == 21
    with pytest.raises(ValueError, match=r"only commands the training zeroes \(\|v\| <= zero_threshold=0.2\)"):
        tracking_commands(_commands_policy([0.1, 0.2]), 3)
    with pytest.raises(ValueError, match="tracking.num_commands=0 must be >= 1"):
        tracking_commands(_commands_policy([-1.0, 1.0]), 0)


def test_nominal_conditions_start_from_the_nominal_pose_unless_the_training_starts_are_asked_for(checkpoint):
    policy = load_policy(checkpoint)
    nominal = nominal_env_config(policy.config, 2).env.init_state
    assert list(nominal.joint_pos_scale_range) == [1.0, 1.0] and nominal.base_vel_range == 0.0
    kept = nominal_env_config(policy.config, 2, training_starts=True).env.init_state
    trained = policy.config.env.init_state
    assert list(kept.joint_pos_scale_range) == list(trained.joint_pos_scale_range) == [0.5, 1.5]
    assert kept.base_vel_range == trained.base_vel_range == 0.5


@pytest.mark.slow
def test_tracking_repeats_start_from_the_training_reset_distribution(checkpoint):
    """Nominal starts would make the repeats of a command copies of one robot (the test is deterministic)."""
    policy = load_policy(checkpoint)
    env, commands = tracking_env(policy, num_commands=3, repeats=2, device=torch.device("cpu"), seed=0)
    assert commands[:, 0].tolist() == [-1.0, 0.0, 1.0, -1.0, 0.0, 1.0]
    env.reset()
    joints = env.state.joint_pos
    assert not torch.allclose(joints[:3], joints[3:]), "the repeats started alike"


@pytest.mark.slow
def test_evaluate_command_writes_tables_and_plots(checkpoint, tmp_path):
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose(
            "evaluate",
            overrides=[
                f"checkpoint={checkpoint}",
                "device=cpu",
                f"out={tmp_path}",
                "terrain=stairs_up",
                "terrain.num_rows=2",
                "terrain.num_cols=1",
                "terrain.border_size=2.0",
                "terrain.level_range=[0,1]",
                "traversability.robots_per_tile=2",
                "traversability.steps=2",
                "tracking.num_commands=3",
                "tracking.repeats=1",
                "tracking.steps=3",
                "tracking.settle_steps=1",
            ],
        )
    tables = evaluate(cfg)
    assert [(r["terrain"], r["level"], r["robots"]) for r in tables["traversability"]] == [
        ("stairs_up", 0, 2),
        ("stairs_up", 1, 2),
    ]
    assert [r["value"] for r in tables["traversability"]] == [0.05, 0.14]  # 0.05 + 0.18 * difficulty, in 5 mm units
    assert len(tables["tracking"]) == 2  # |vx| = 0 and 1: the bins [0, 0.25) and [0.75, 1]
    for name in ("traversability", "tracking"):
        for suffix in (".csv", ".md", ".png"):
            assert (tmp_path / f"{name}{suffix}").stat().st_size > 0
    assert (tmp_path / "traversability.csv").read_text().splitlines()[
        0
    ] == "terrain,level,difficulty,parameter,value,unit,robots,success_rate,fall_rate,unstable_rate"

    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        flat = compose("evaluate", overrides=[f"checkpoint={checkpoint}", "device=cpu", "terrain=flat"])
    with pytest.raises(ValueError, match="has no tiles"):
        evaluate(flat)


@pytest.mark.slow
def test_evaluate_runs_a_shipped_policy_that_tracks_its_commands(tmp_path):
    """policy=a1_rough: the exported ONNX network (no checkpoint, no training) walks at the commanded speeds."""
    pytest.importorskip("onnxruntime", reason="running an exported policy needs onnxruntime")
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose(
            "evaluate",
            overrides=[
                "policy=a1_rough",
                "device=cpu",
                f"out={tmp_path}",
                "traversability.enabled=false",
                "tracking.num_commands=3",  # vx = -1, 0, 1 m/s
                "tracking.repeats=1",
                "tracking.steps=50",
                "tracking.settle_steps=15",
            ],
        )
    rows = evaluate(cfg)["tracking"]
    assert all(r["fall_rate"] == 0.0 for r in rows)
    assert all(r["vx_abs_error"] < 0.1 for r in rows), rows  # measured 0.016 and 0.054 here
    assert (tmp_path / "tracking.csv").stat().st_size > 0


def test_evaluate_wants_exactly_one_policy_source():
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        neither = compose("evaluate", overrides=["device=cpu"])
    with pytest.raises(ValueError, match="exactly one of checkpoint=PATH"):
        evaluate(neither)


@pytest.mark.slow
def test_a_smaller_terrain_than_its_preset_needs_no_level_range_by_hand(checkpoint):
    """terrain=rough terrain.num_rows=2 keeps rough's level_range [0, 9]: evaluate tests rows 0..1."""
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("evaluate", overrides=[f"checkpoint={checkpoint}", *SMALLER_ROUGH])
    terrain = OmegaConf.to_container(cfg.terrain, resolve=True)
    assert terrain["level_range"] == [0, 9] and terrain["num_rows"] == 2
    env = traversability_env(
        load_policy(checkpoint),
        terrain,
        robots_per_tile=1,
        forward=0.75,
        lateral=[-0.1, 0.1],
        device=torch.device("cpu"),
        seed=0,
    )
    assert env.ground.levels.tolist() == [0] * 5 + [1] * 5
