"""Resume rules without building an env: which checkpoint `resume=` finds, what an unreadable one gives,
and the comparison of the checkpoint's saved config with this run's (docs/training.md)."""

from __future__ import annotations

import logging

import pytest
import torch
from conftest import compose_cfg
from omegaconf import OmegaConf
from torchrl.checkpoint import CheckpointError

from leggedrl.runtime import checkpoint as ckpt

GROUPS = {"robot", "terrain", "algo", "algo/collector", "logger"}


def fake_checkpoint(path, *overrides: str, iteration: int = 1):
    """A checkpoint holding only what the resume checks read: the iteration and the run's config."""
    cfg = compose_cfg("device=cpu", "num_envs=4", *overrides)
    state = {
        "iteration": iteration,
        "config": OmegaConf.to_container(cfg, resolve=True),
        "config_unresolved": OmegaConf.to_container(cfg, resolve=False),
    }
    return ckpt.save_atomic(state, path)


@pytest.mark.parametrize(
    ("saved", "resumed", "named"),
    [
        (("robot=a1",), ("robot=go1",), "robot (robot.name): checkpoint 'a1', this run 'go1'"),
        (("terrain=flat",), ("terrain=rough",), "observation layout (terrain height scan) (env.height_scan)"),
        ((), ("algo.actor.hidden_dims=[64,64]",), "checkpoint [512, 256, 128], this run [64, 64]"),
        (("robot=a1",), ("robot=anymal_c", "robot.name=a1"), "action space (the robot's joints, in action order)"),
    ],
)
def test_a_checkpoint_that_does_not_fit_is_an_error_naming_both_values(tmp_path, saved, resumed, named):
    path = fake_checkpoint(tmp_path / "model_1.pt", *saved)
    cfg = compose_cfg("device=cpu", "num_envs=4", f"resume={path}", *resumed)
    with pytest.raises(ValueError, match="resume_config=checkpoint") as err:
        ckpt.config_for_resume(cfg, ckpt.load(path), path)
    assert named in str(err.value) and str(path) in str(err.value)


def test_resume_config_checkpoint_continues_with_the_saved_config_and_the_command_lines_values(tmp_path):
    path = fake_checkpoint(tmp_path / "model_1.pt", "robot=go1", "terrain=rough")
    overrides = [f"resume={path}", "resume_config=checkpoint", "max_iterations=7", "num_envs=8", "logger=csv"]
    cfg = compose_cfg(*overrides)  # robot and terrain: this command line's defaults (a1, flat)
    resumed = ckpt.config_for_resume(cfg, ckpt.load(path), path, overrides, GROUPS)
    assert resumed.robot.name == "go1" and resumed.terrain.name == "rough"
    assert resumed.max_iterations == 7 and resumed.env.num_envs == 8  # through the saved interpolation
    assert resumed.logger._target_ == "torchrl.record.loggers.CSVLogger"
    with_robot = [*overrides, "robot=a1"]
    with pytest.raises(ValueError, match="drop 'robot=a1'"):
        ckpt.config_for_resume(compose_cfg(*with_robot), ckpt.load(path), path, with_robot, GROUPS)
    with pytest.raises(Exception, match="resume_config=saved") as refused:  # at compose time, by the schema
        compose_cfg("resume_config=saved")
    assert "expected one of [composed, checkpoint]" in str(refused.value.__cause__)


def test_a_truncated_checkpoint_names_its_file_and_a_run_dir_falls_back_to_the_previous_one(tmp_path, caplog):
    good = fake_checkpoint(tmp_path / "model_50.pt", iteration=50)
    bad = fake_checkpoint(tmp_path / "model_100.pt", iteration=100)
    bad.write_bytes(bad.read_bytes()[:200])  # a copy cut short
    with pytest.raises(CheckpointError, match="model_100.pt cannot be read"):
        ckpt.load(bad)
    with caplog.at_level(logging.WARNING, logger="leggedrl"):
        path, state = ckpt.load_for_resume(tmp_path)
    assert path == good and state["iteration"] == 50
    assert "model_100.pt cannot be read" in caplog.text and "falling back to the previous checkpoint" in caplog.text
    good.write_bytes(b"not a zip")
    with pytest.raises(CheckpointError, match="no readable checkpoint in"):
        ckpt.load_for_resume(tmp_path)


def test_resume_latest_is_the_newest_run_dir_with_a_checkpoint_other_than_this_runs(tmp_path):
    runs = tmp_path / "logs" / "a1_flat"
    for name in ("2026-01-01_10-00-00", "2026-01-02_10-00-00"):
        fake_checkpoint(runs / name / "model_1.pt")
    (runs / "2026-01-03_10-00-00").mkdir()  # a run that never wrote a checkpoint
    this_run = runs / "2026-01-04_10-00-00"
    fake_checkpoint(this_run / "model_1.pt")
    found = ckpt.find_resume("latest", tmp_path / "logs", "a1_flat", exclude=this_run)
    assert found == runs / "2026-01-02_10-00-00"
    with pytest.raises(FileNotFoundError, match="no run directory with a checkpoint under .*go1_flat"):
        ckpt.find_resume("latest", tmp_path / "logs", "go1_flat")
    with pytest.raises(FileNotFoundError, match="resume=.*missing.pt: no such checkpoint"):
        ckpt.find_resume(tmp_path / "missing.pt", tmp_path / "logs", "a1_flat")
    with pytest.raises(FileNotFoundError, match="holds no model_<iteration>.pt"):
        ckpt.find_resume(runs / "2026-01-03_10-00-00", tmp_path / "logs", "a1_flat")


def test_rng_state_round_trip_and_the_names_of_older_checkpoints():
    state = ckpt.rng_state()
    expected = torch.rand(3)
    ckpt.set_rng_state(state)
    assert torch.equal(torch.rand(3), expected)
    old_style = {("torch" if k == "torch_cpu" else k): v for k, v in state.items()}
    ckpt.set_rng_state(old_style)
    assert torch.equal(torch.rand(3), expected)


def test_resume_leaves_the_story_group_out_of_the_command_lines_groups(tmp_path, monkeypatch):
    """`+distill=student` on a distillation's resume command line chose the kind of run, not a config group
    to re-apply: with story_group="distill" resume_config=checkpoint takes the rest, without it refuses."""
    path = fake_checkpoint(tmp_path / "model_1.pt", "robot=go1")
    overrides = ["+distill=student", f"resume={path}", "resume_config=checkpoint", "max_iterations=7"]
    cfg = compose_cfg(*overrides)
    monkeypatch.setattr(ckpt, "resume_overrides", lambda: (overrides, GROUPS | {"distill"}))
    resumed, found, state = ckpt.resume(cfg, tmp_path / "this_run", lambda path, state: None, story_group="distill")
    assert found == path and state["iteration"] == 1
    assert resumed.robot.name == "go1" and resumed.max_iterations == 7
    with pytest.raises(ValueError, match=r"drop '\+distill=student'"):
        ckpt.resume(cfg, tmp_path / "this_run", lambda path, state: None)
