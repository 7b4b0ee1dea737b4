"""The metrics loggers as config choices (TorchRL's loggers), and the names older runs used."""

from __future__ import annotations

import pytest
from conftest import compose_cfg

from leggedrl.runtime.run_logger import RunLogger, current_name, format_summary

METRICS = {"Train/mean_reward": 1.5, "Perf/total_fps": 1000.0, "Episode_Termination/time_out": 3.0}


@pytest.mark.parametrize(
    ("choice", "written"),
    [("csv", "a1_flat/scalars/Train/mean_reward.csv"), ("tensorboard", "a1_flat/events.out.tfevents.*")],
)
def test_each_logger_choice_writes_into_the_run_directory(tmp_path, choice, written):
    cfg = compose_cfg(f"logger={choice}")
    logger = RunLogger(cfg.logger, tmp_path, {"run_name": "a1_flat", "num_envs": 4}, total_iterations=2)
    logger.log(0, METRICS)
    logger.close()
    assert list(tmp_path.glob(written)), sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    if choice == "csv":
        assert (tmp_path / written).read_text().splitlines() == ["0,1.5"]


def test_logger_tensorboard_without_the_package_names_the_extra_to_install(tmp_path, monkeypatch):
    import importlib.util

    find_spec = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "tensorboard" else find_spec(name, *a)
    )
    install = r"pip install tensorboard \(or pip install -e '\.\[tensorboard\]'\)"
    with pytest.raises(ImportError, match="logger=tensorboard needs tensorboard: " + install):
        RunLogger(compose_cfg("logger=tensorboard").logger, tmp_path, {"run_name": "x"}, total_iterations=1)


def test_logger_none_writes_only_the_config_and_metrics_jsonl(tmp_path):
    logger = RunLogger(compose_cfg("logger=none").logger, tmp_path, {"run_name": "x"}, total_iterations=1)
    logger.log(0, METRICS)
    logger.append_jsonl(0, METRICS)
    logger.close()
    assert logger.metrics_logger is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["config.json", "metrics.jsonl"]


def test_the_summary_and_the_names_of_older_runs():
    text = format_summary(0, 10, {**METRICS, "Episode_Reward/tracking_lin_vel": 0.5}, 1.0, 1)
    assert "Mean reward: 1.5" in text and "Mean episode rew_tracking_lin_vel: 0.5000" in text
    assert "Episodes ended by: time_out 3" in text
    assert "Top level crossed" not in text  # no episode on a top level yet
    top = {"Curriculum/top_level_episodes/stairs_up": 4.0, "Curriculum/top_level_crossed/stairs_up": 3.0}
    top |= {"Curriculum/top_level_episodes/obstacles": 0.0, "Curriculum/top_level_crossed/obstacles": 0.0}
    assert "Top level crossed: stairs_up 3/4\n" in format_summary(0, 10, {**METRICS, **top}, 1.0, 1)
    assert current_name("train/mean_reward") == "Train/mean_reward"
    assert current_name("episode/rew_feet_air_time") == "Episode_Reward/feet_air_time"
    assert current_name("episode/terrain_level/stairs_up") == "Curriculum/terrain_levels/stairs_up"
    assert current_name("policy/mean_std") == "Policy/mean_noise_std"
    assert current_name("Perf/total_fps") == "Perf/total_fps"
