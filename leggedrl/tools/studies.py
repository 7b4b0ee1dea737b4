"""Turn the runs of a study into its comparison plot and table.

    python -m leggedrl.studies parallelism logs/multirun/<date>        # after -m +sweep=parallelism
    python -m leggedrl.studies timeout_ablation logs/multirun/<date>   # after -m +sweep=timeout_ablation
    python -m leggedrl.studies throughput bench_out/                   # JSON of benchmarks/throughput_memory.py

A training run is any directory under DIR (at any depth) holding a `metrics.jsonl` (train.py: one JSON
object per iteration, the keys of `iteration_metrics` plus "iteration") and its resolved config: the
`config.json` beside it, else (runs from before that file) the config inside its newest checkpoint.
The reward of a run is `Train/mean_reward` (the mean return of the episodes that
ended in an iteration) averaged over its last `--window` iterations that have one; its training time
is the sum of `Perf/iteration_time` (collection + learning, without logging or checkpoints).
Writes <study>.png, <study>.csv and <study>.md to DIR (or --out).
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # headless: files only

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from leggedrl.runtime import checkpoint as ckpt  # noqa: E402
from leggedrl.runtime.run_logger import CONFIG_FILE, current_name  # noqa: E402
from leggedrl.tools.report import markdown, save_figure, write_table  # noqa: E402

REWARD, ITERATION_TIME, VALUE_LOSS = "Train/mean_reward", "Perf/iteration_time", "Loss/value_function"
STAGGERED, FINISHED = "Train/staggered_episodes", "Train/finished_episodes"
# An iteration whose ended episodes are more than this share staggered ones (a start's or a resume's first
# episodes, begun with a random step counter: docs/training.md) has a mean return cut short, not comparable.
STAGGERED_SHARE = 0.1


def cut_short(record: dict[str, float]) -> bool:
    """Whether an iteration's ended episodes are mostly a start's or a resume's staggered ones (a run that logged
    no counts, an older one, is taken as whole)."""
    ended = record.get(FINISHED, 0.0)
    return ended > 0 and record.get(STAGGERED, 0.0) > STAGGERED_SHARE * ended


@dataclass
class Run:
    path: Path
    config: dict[str, Any]
    metrics: list[dict[str, float]]  # one record per iteration, in order

    def series(self, key: str, whole_episodes: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(iterations, values) of the iterations that logged `key`; `whole_episodes`: without those whose ended
        episodes were cut short (`cut_short`), for a per-episode figure such as the mean return."""
        points = [(m["iteration"], m[key]) for m in self.metrics if key in m and not (whole_episodes and cut_short(m))]
        if not points:
            return np.zeros(0, dtype=int), np.zeros(0)
        iterations, values = zip(*points)
        return np.asarray(iterations), np.asarray(values, dtype=np.float64)

    def final(self, key: str, window: int, whole_episodes: bool = False) -> float:
        """The mean of `key` over the last `window` iterations that logged it (nan: none did)."""
        _, values = self.series(key, whole_episodes)
        return float(values[-window:].mean()) if len(values) else float("nan")

    def final_reward(self, window: int) -> float:
        """Over the last `window` iterations whose episodes were whole: a resume's first ones, cut short, would
        lower a box-stopped run's figure by half (docs/results.md, the time-out ablation)."""
        return self.final(REWARD, window, whole_episodes=True)

    def training_time_s(self) -> float:
        return float(self.series(ITERATION_TIME)[1].sum())

    def median_iteration_s(self) -> float:
        """The median iteration time after the first (compiles, captures); a resume's slow first iteration is one
        outlier the median passes over. nan: no iteration after the first."""
        seconds = self.series(ITERATION_TIME)[1][1:]
        return float(np.median(seconds)) if len(seconds) else float("nan")


def read_metrics(path: Path) -> list[dict[str, float]]:
    """metrics.jsonl, keeping the last record of each iteration (a resumed run may repeat some); the
    metric names of older runs are read as today's (run_logger.current_name)."""
    by_iteration: dict[int, dict[str, float]] = {}
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as error:
            raise ValueError(f"{path}:{number} is not a JSON object: {error}") from error
        if "iteration" not in record:
            raise ValueError(f"{path}:{number} has no 'iteration' key")
        by_iteration[int(record["iteration"])] = {current_name(k): v for k, v in record.items()}
    return [by_iteration[i] for i in sorted(by_iteration)]


def find_runs(directory: Path) -> list[Run]:
    """Every run under `directory`; runs without a checkpoint yet are reported and left out."""
    run_dirs = sorted({p.parent for p in directory.rglob("metrics.jsonl")})
    if not run_dirs:
        raise FileNotFoundError(f"no training run (a directory with metrics.jsonl) under {directory}")
    runs = []
    for run_dir in run_dirs:
        config = read_config(run_dir)
        if config is None:
            print(f"skipping {run_dir}: no {CONFIG_FILE} and no checkpoint (so no config)", file=sys.stderr)
            continue
        runs.append(Run(run_dir, config, read_metrics(run_dir / "metrics.jsonl")))
    if not runs:
        raise FileNotFoundError(
            f"none of the {len(run_dirs)} runs under {directory} has a {CONFIG_FILE} or a checkpoint"
        )
    return runs


def read_config(run_dir: Path) -> dict[str, Any] | None:
    """The run's resolved config: its config.json, else its newest checkpoint's; None if it has neither."""
    if (run_dir / CONFIG_FILE).is_file():
        return json.loads((run_dir / CONFIG_FILE).read_text())
    try:
        return ckpt.load(run_dir, map_location="cpu")["config"]
    except FileNotFoundError:
        return None


# ---------------------------------------------------------------------------------------------- parallelism


def parallelism_table(runs: Sequence[Run], window: int) -> list[dict[str, Any]]:
    rows = []
    for run in runs:
        num_envs, steps = int(run.config["num_envs"]), int(run.config["num_steps_per_env"])
        rows.append(
            {
                "batch_size": num_envs * steps,
                "num_envs": num_envs,
                "num_steps_per_env": steps,
                "iterations": len(run.metrics),
                "final_reward": run.final_reward(window),
                "training_time_s": run.training_time_s(),
                # what a run alone on the card takes per update (the study's runs share it; parallelism_timing's do not)
                "median_iteration_s": run.median_iteration_s(),
                "run": run.path.name,
            }
        )
    return sorted(rows, key=lambda r: (r["batch_size"], r["num_envs"]))


def plot_parallelism(rows: Sequence[dict[str, Any]], path: Path, window: int) -> Path:
    """Final reward and training time against the number of robots, one line per batch size."""
    fig, (reward_ax, time_ax) = plt.subplots(1, 2, figsize=(10.0, 3.8))
    for batch in sorted({r["batch_size"] for r in rows}):
        of_batch = [r for r in rows if r["batch_size"] == batch]
        envs = [r["num_envs"] for r in of_batch]
        reward_ax.plot(envs, [r["final_reward"] for r in of_batch], marker="o", label=f"batch {batch:,}")
        time_ax.plot(envs, [r["training_time_s"] / 60 for r in of_batch], marker="o", label=f"batch {batch:,}")
    iterations = sorted({r["iterations"] for r in rows})
    reward_ax.set_ylabel(f"mean reward, last {window} of {'/'.join(map(str, iterations))} iterations")
    time_ax.set_ylabel("training time [min]")
    for ax in (reward_ax, time_ax):
        ax.set_xscale("log", base=2)
        ax.set_xlabel("number of robots (num_envs)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("massive parallelism: reward after a fixed number of updates, and the time it took", fontsize=9)
    return save_figure(fig, path)


# ---------------------------------------------------------------------------------------------- time-outs


def timeout_bootstrap(run: Run) -> str:
    return str(run.config["algo"]["value_estimator"]["timeout_bootstrap"])


def _mean_and_std(values: Sequence[float]) -> tuple[int, float, float]:
    """(how many are finite, their mean, their std); nan where none is."""
    finite = np.asarray(values, dtype=np.float64)
    finite = finite[np.isfinite(finite)]
    if not len(finite):
        return 0, float("nan"), float("nan")
    return len(finite), float(finite.mean()), float(finite.std())


def timeout_table(runs: Sequence[Run], window: int) -> list[dict[str, Any]]:
    """Per bootstrap variant: the final reward and the final critic loss, mean and std over seeds."""
    rows = []
    for variant in sorted({timeout_bootstrap(r) for r in runs}):
        of_variant = [r for r in runs if timeout_bootstrap(r) == variant]
        scored, reward_mean, reward_std = _mean_and_std([r.final_reward(window) for r in of_variant])
        _, loss_mean, loss_std = _mean_and_std([r.final(VALUE_LOSS, window) for r in of_variant])
        rows.append(
            {
                "timeout_bootstrap": variant,
                "seeds": len(of_variant),
                "seeds_with_reward": scored,
                "iterations": max(len(r.metrics) for r in of_variant),
                "final_reward_mean": reward_mean,
                "final_reward_std": reward_std,
                "final_value_loss_mean": loss_mean,
                "final_value_loss_std": loss_std,
            }
        )
    return rows


def _plot_over_seeds(ax, runs: Sequence[Run], key: str, whole_episodes: bool = False) -> None:
    """One line per bootstrap variant: the mean of `key` over seeds per iteration, a band over min..max
    (`whole_episodes`: without the iterations whose episodes were cut short, Run.series)."""
    for variant in sorted({timeout_bootstrap(r) for r in runs}):
        curves = [r.series(key, whole_episodes) for r in runs if timeout_bootstrap(r) == variant]
        iterations = np.unique(np.concatenate([it for it, _ in curves]))
        if not len(iterations):
            continue
        values = np.full((len(curves), len(iterations)), np.nan)
        for row, (it, v) in enumerate(curves):
            values[row, np.searchsorted(iterations, it)] = v
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # an iteration some seed did not log
            mean, low, high = np.nanmean(values, 0), np.nanmin(values, 0), np.nanmax(values, 0)
        (line,) = ax.plot(iterations, mean, label=f"{variant} ({len(curves)} seeds)")
        ax.fill_between(iterations, low, high, color=line.get_color(), alpha=0.2)
    ax.set_xlabel("iteration")
    ax.grid(alpha=0.3)
    if ax.lines:
        ax.legend(fontsize=8)
    else:  # say why the panel is empty rather than leave a blank one
        ax.text(0.5, 0.5, f"no run logged {key}", ha="center", va="center", transform=ax.transAxes)


def plot_timeout_ablation(runs: Sequence[Run], path: Path) -> Path:
    """Reward and critic loss per iteration for each bootstrap variant (the paper's two measures)."""
    if not any(len(r.series(REWARD)[0]) for r in runs):
        raise ValueError(f"no run logged {REWARD!r} (no episode ended yet): nothing to plot")
    fig, (reward_ax, loss_ax) = plt.subplots(1, 2, figsize=(11.0, 4.0))
    _plot_over_seeds(reward_ax, runs, REWARD, whole_episodes=True)
    reward_ax.set_ylabel("mean reward (episodes ended in the iteration)")
    reward_ax.set_title("iterations of a start's or a resume's cut-short episodes left out", fontsize=8)
    _plot_over_seeds(loss_ax, runs, VALUE_LOSS)
    loss_ax.set_ylabel("critic (value function) loss")
    loss_ax.set_yscale("log")
    fig.suptitle("time-out bootstrapping: mean over seeds, band = min..max", fontsize=9)
    return save_figure(fig, path)


# ---------------------------------------------------------------------------------------------- throughput

THROUGHPUT_PARTS = ("physics_ms", "obs_rewards_ms", "policy_ms")
MEMORY_KEYS = ("torch_peak_gib", "warp_pool_gib", "device_used_gib")


def read_throughput(directory: Path) -> list[dict[str, Any]]:
    """The rows of every benchmarks/throughput_memory.py JSON file in `directory`, tagged by device."""
    files = sorted(directory.glob("*.json"))
    if not files:
        raise FileNotFoundError(f"no throughput JSON (benchmarks/throughput_memory.py --out) in {directory}")
    rows = []
    for file in files:
        result = json.loads(file.read_text())
        if "rows" not in result:
            raise ValueError(f"{file} is not a throughput_memory.py result (no 'rows')")
        label = f"{result['device']} {result['robot']}/{result['terrain']}"
        rows.extend({"setup": label, **row} for row in result["rows"])
    return rows


def plot_throughput(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """Per setup: ms per policy step by part, steps/s, and (CUDA) memory, against num_envs."""
    has_memory = any(k in r for r in rows for k in MEMORY_KEYS)
    fig, axes = plt.subplots(1, 3 if has_memory else 2, figsize=(14.0 if has_memory else 9.5, 3.8))
    for setup in dict.fromkeys(r["setup"] for r in rows):
        of_setup = sorted((r for r in rows if r["setup"] == setup), key=lambda r: r["num_envs"])
        envs = [r["num_envs"] for r in of_setup]
        for part, style in zip(THROUGHPUT_PARTS, ("-o", "--s", ":^")):
            axes[0].plot(envs, [r[part] for r in of_setup], style, label=f"{part.removesuffix('_ms')} · {setup}")
        axes[1].plot(envs, [r["steps_per_s"] for r in of_setup], "-o", label=setup)
        if has_memory:
            for key, style in zip(MEMORY_KEYS, ("-o", "--s", ":^")):
                if key in of_setup[0]:
                    axes[2].plot(envs, [r[key] for r in of_setup], style, label=f"{key.removesuffix('_gib')} · {setup}")
    labels = ["ms per policy step", "env + policy steps/s", "GPU memory [GiB]"]
    for ax, label in zip(axes, labels):
        ax.set_xscale("log", base=2)
        ax.set_xlabel("num_envs")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_yscale("log")
    axes[1].set_yscale("log")
    fig.suptitle("throughput and memory against the number of worlds", fontsize=9)
    return save_figure(fig, path)


# ---------------------------------------------------------------------------------------------- command line


def study(name: str, directory: Path, out: Path, window: int) -> list[dict[str, Any]]:
    """Read the study's results under `directory`, write <name>.png/.csv/.md to `out`; returns the table."""
    if window < 1:
        raise ValueError(f"--window={window} is invalid: it must be >= 1")
    if not directory.is_dir():
        raise FileNotFoundError(f"{directory} is not a directory")
    if name == "throughput":
        rows = read_throughput(directory)
        plot_throughput(rows, out / f"{name}.png")
    elif name == "parallelism":
        rows = parallelism_table(find_runs(directory), window)
        plot_parallelism(rows, out / f"{name}.png", window)
    elif name == "timeout_ablation":
        runs = find_runs(directory)
        rows = timeout_table(runs, window)
        plot_timeout_ablation(runs, out / f"{name}.png")
    else:
        raise ValueError(f"unknown study {name!r}; choose one of {STUDIES}")
    write_table(rows, out / name)
    return rows


STUDIES = ("parallelism", "timeout_ablation", "throughput")


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("study", choices=STUDIES)
    parser.add_argument("directory", type=Path, help="the multirun directory (or the throughput JSON directory)")
    parser.add_argument("--out", type=Path, default=None, help="where to write the plot and table (default: DIR)")
    parser.add_argument("--window", type=int, default=10, help="iterations averaged for a run's final reward")
    args = parser.parse_args(argv)
    out = args.out or args.directory
    rows = study(args.study, args.directory, out, args.window)
    print(markdown(rows))
    print(f"\nwrote {out / args.study}.png, .csv, .md")


if __name__ == "__main__":
    main()
