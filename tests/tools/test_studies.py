"""The study sweeps compose to the intended runs, and `leggedrl.studies` turns runs into tables and plots."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from conftest import CONF, TEST_BUFFERS
from hydra import compose, initialize_config_dir

from leggedrl.runtime.build import validate
from leggedrl.runtime.run_logger import RunLogger
from leggedrl.tools.studies import Run, find_runs, read_metrics, study

ROOT = Path(__file__).resolve().parents[2]


def sweep_cfg(*overrides: str):
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("train", overrides=list(overrides), return_hydra_config=True)


@pytest.mark.slow
def test_parallelism_sweep_gives_the_papers_batch_sizes():
    cfg = sweep_cfg("+sweep=parallelism")
    params = cfg.hydra.sweeper.params
    batches = [int(b) for b in params["study.batch_size"].split(",")]
    envs = [int(n) for n in params["num_envs"].split(",")]
    assert batches == [49152, 98304, 196608]
    for batch in batches:
        for n in envs:
            run = sweep_cfg("+sweep=parallelism", f"study.batch_size={batch}", f"num_envs={n}")
            assert run.num_envs * run.num_steps_per_env == batch
    # a robot count outside the study's table: the typed schema refuses the sentinel, naming the field
    with pytest.raises(ValueError, match=r"not in study.steps_per_env(.|\n)*num_steps_per_env"):
        validate(sweep_cfg("+sweep=parallelism", "num_envs=100"))


def test_timeout_ablation_sweep_covers_the_three_bootstraps():
    params = sweep_cfg("+sweep=timeout_ablation").hydra.sweeper.params
    assert params["algo.value_estimator.timeout_bootstrap"].split(",") == ["exact", "rsl_rl", "none"]


def write_run(
    directory: Path,
    config: dict,
    rewards: list[float],
    iteration_time: float = 2.0,
    checkpoint: bool = True,
    value_losses: list[float] | None = None,
    exist_ok: bool = False,
    staggered: list[tuple[float, float]] | None = None,
) -> None:
    """`staggered`: per iteration, (episodes ended that began staggered, episodes ended)."""
    directory.mkdir(parents=True, exist_ok=exist_ok)
    with open(directory / "metrics.jsonl", "w") as f:
        for i, reward in enumerate(rewards):
            record = {"iteration": i, "Perf/iteration_time": iteration_time, "Train/mean_reward": reward}
            if value_losses is not None:
                record["Loss/value_function"] = value_losses[i]
            if staggered is not None:
                record["Train/staggered_episodes"], record["Train/finished_episodes"] = staggered[i]
            f.write(json.dumps(record) + "\n")
    if checkpoint:
        torch.save({"config": config, "iteration": len(rewards)}, directory / f"model_{len(rewards)}.pt")


def test_parallelism_study_tables_reward_and_time_per_batch_and_robots(tmp_path, capsys):
    for n, steps, batch in ((512, 96, 49152), (1024, 48, 49152), (512, 192, 98304), (1024, 96, 98304)):
        write_run(
            tmp_path / f"run_{n}_{steps}",
            {"num_envs": n, "num_steps_per_env": steps},
            rewards=[0.0, 1.0, n / 100, n / 100 + batch / 1e5],
        )
    write_run(tmp_path / "crashed_early", {}, rewards=[0.0], checkpoint=False)
    rows = study("parallelism", tmp_path, tmp_path / "out", window=2)
    assert "crashed_early: no config.json and no checkpoint" in capsys.readouterr().err
    assert [(r["batch_size"], r["num_envs"]) for r in rows] == [
        (49152, 512),
        (49152, 1024),
        (98304, 512),
        (98304, 1024),
    ]
    assert rows[0]["final_reward"] == pytest.approx(5.12 + 0.49152 / 2)  # mean of the last 2 iterations
    assert rows[0]["training_time_s"] == 8.0 and rows[0]["iterations"] == 4
    assert rows[0]["median_iteration_s"] == 2.0  # what the run alone would take per update (parallelism_timing)
    for suffix in (".png", ".csv", ".md"):
        assert (tmp_path / "out" / f"parallelism{suffix}").stat().st_size > 0


def test_the_median_update_time_passes_over_the_first_iteration_and_a_resumes_first(tmp_path):
    times = [30.0, 0.5, 0.5, 0.6, 12.0, 0.5, 0.7]  # the first compiles; the fifth is a resume's first
    path = tmp_path / "metrics.jsonl"
    path.write_text("".join(json.dumps({"iteration": i, "Perf/iteration_time": t}) + "\n" for i, t in enumerate(times)))
    run = Run(tmp_path, {}, read_metrics(path))
    assert run.median_iteration_s() == pytest.approx(0.55) and run.training_time_s() == pytest.approx(sum(times))


def test_timeout_study_groups_seeds_by_bootstrap(tmp_path):
    for variant, offset in (("exact", 2.0), ("rsl_rl", 1.0), ("none", 0.0)):
        for seed in (1, 2):
            write_run(
                tmp_path / f"{variant}_{seed}",
                {"algo": {"value_estimator": {"timeout_bootstrap": variant}}},
                rewards=[0.0, offset + seed],
                value_losses=[1.0, 0.1 * (offset + seed)],
            )
    rows = study("timeout_ablation", tmp_path, tmp_path, window=1)
    assert [(r["timeout_bootstrap"], r["seeds"], r["final_reward_mean"]) for r in rows] == [
        ("exact", 2, 3.5),
        ("none", 2, 1.5),
        ("rsl_rl", 2, 2.5),
    ]
    assert [r["final_value_loss_mean"] for r in rows] == pytest.approx([0.35, 0.15, 0.25])
    assert [r["final_value_loss_std"] for r in rows] == pytest.approx([0.05, 0.05, 0.05])
    assert (tmp_path / "timeout_ablation.png").exists()


def test_a_resumes_cut_short_episodes_stay_out_of_the_final_reward_and_the_reward_curve(tmp_path):
    """A box-stopped run resumed near its end: the episodes that end first after the resume began with staggered
    step counters, their returns cut short (a flat ablation's fell from 16 to 1, 2026-12-25). The final reward is
    that of the last whole iterations; the critic loss, not an episode figure, keeps every iteration."""
    from leggedrl.tools.studies import REWARD, VALUE_LOSS

    whole, cut = (1.0, 100.0), (60.0, 100.0)
    write_run(
        tmp_path / "exact_1",
        {"algo": {"value_estimator": {"timeout_bootstrap": "exact"}}},
        rewards=[10.0, 12.0, 14.0, 1.0, 2.0],
        value_losses=[0.1, 0.1, 0.1, 0.5, 0.5],
        staggered=[whole, whole, whole, cut, cut],
    )
    (row,) = study("timeout_ablation", tmp_path, tmp_path, window=2)
    assert row["final_reward_mean"] == 13.0  # iterations 1 and 2, not the resume's 3 and 4
    assert row["final_value_loss_mean"] == 0.5
    (run,) = find_runs(tmp_path)
    assert list(run.series(REWARD, whole_episodes=True)[0]) == [0, 1, 2]
    assert list(run.series(REWARD)[0]) == list(run.series(VALUE_LOSS)[0]) == [0, 1, 2, 3, 4]


@pytest.mark.filterwarnings("error:No artists with labels found:UserWarning")  # an empty panel says why instead
def test_a_run_is_grouped_by_the_config_json_its_logger_wrote_before_any_checkpoint(tmp_path):
    config = {"algo": {"value_estimator": {"timeout_bootstrap": "exact"}}, "num_envs": 8}
    RunLogger({"_target_": None}, tmp_path / "run", config, total_iterations=1, enabled=True)
    write_run(tmp_path / "run", {}, rewards=[1.0, 2.0], checkpoint=False, exist_ok=True)
    (run,) = find_runs(tmp_path)
    assert run.config == config
    assert study("timeout_ablation", tmp_path, tmp_path, window=1)[0]["final_reward_mean"] == 2.0


def test_a_panel_no_run_logged_says_so_instead_of_an_empty_legend(tmp_path):
    from matplotlib.figure import Figure

    from leggedrl.tools.studies import REWARD, _plot_over_seeds

    write_run(tmp_path / "run", {"algo": {"value_estimator": {"timeout_bootstrap": "exact"}}}, rewards=[1.0, 2.0])
    runs = find_runs(tmp_path)
    logged, missing = Figure().subplots(1, 2)
    _plot_over_seeds(logged, runs, REWARD)
    _plot_over_seeds(missing, runs, "Loss/never_logged")
    assert logged.get_legend() is not None and not logged.texts
    assert missing.get_legend() is None and [t.get_text() for t in missing.texts] == ["no run logged Loss/never_logged"]


def test_metrics_of_older_runs_are_read_under_todays_names(tmp_path):
    path = tmp_path / "metrics.jsonl"
    path.write_text('{"iteration": 0, "train/mean_reward": 1.0, "perf/iteration_time": 2.0, "episode/rew_x": 3}\n')
    assert read_metrics(path) == [
        {"iteration": 0, "Train/mean_reward": 1.0, "Perf/iteration_time": 2.0, "Episode_Reward/x": 3}
    ]


def test_metrics_reader_keeps_the_last_record_of_a_repeated_iteration(tmp_path):
    path = tmp_path / "metrics.jsonl"
    path.write_text('{"iteration": 0, "a": 1}\n{"iteration": 1, "a": 2}\n{"iteration": 1, "a": 3}\n')
    assert [m["a"] for m in read_metrics(path)] == [1, 3]
    path.write_text('{"iteration": 0}\nnot json\n')
    with pytest.raises(ValueError, match="metrics.jsonl:2"):
        read_metrics(path)
    with pytest.raises(FileNotFoundError, match="no training run"):
        find_runs(tmp_path / "empty_dir_without_runs")


@pytest.mark.slow
def test_a_tiny_timeout_multirun_and_the_throughput_benchmark_feed_the_studies(tmp_path):
    sweep = tmp_path / "sweep"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "leggedrl.train",
            "-m",
            "+sweep=timeout_ablation",
            "seed=1",
            "device=cpu",
            "num_envs=2",
            "num_steps_per_env=4",
            # 4 x 4 steps of 5-step episodes: after the start's staggered ones, whole ones end (the final reward's)
            "max_iterations=4",
            "env.episode_length_s=0.1",
            "algo.update.num_minibatches=1",
            "algo.update.num_epochs=1",
            *TEST_BUFFERS,  # also makes the job folders' names long: cut with a hash (path_safe, train.py)
            f"hydra.sweep.dir={sweep}",
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
        timeout=600,
    )
    result = subprocess.run(
        [sys.executable, "-m", "leggedrl.studies", "timeout_ablation", str(sweep)],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert "| exact | 1 | 1 |" in result.stdout and (sweep / "timeout_ablation.png").exists()

    bench = tmp_path / "bench"
    subprocess.run(
        [
            sys.executable,
            "benchmarks/throughput_memory.py",
            "--num-envs",
            "1",
            "2",
            "--steps",
            "2",
            "--out",
            str(bench / "cpu.json"),
            "device=cpu",
            *TEST_BUFFERS,
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
        timeout=600,
    )
    rows = study("throughput", bench, bench, window=1)
    assert [r["num_envs"] for r in rows] == [1, 2]
    assert all(r["physics_ms"] > 0 and r["obs_rewards_ms"] > 0 and r["policy_ms"] > 0 for r in rows)
    assert (bench / "throughput.png").exists()
