"""What a training run reports: the console summary, the progress bar, metrics.jsonl and a metrics logger.

The metrics logger is a config choice, `logger=wandb|tensorboard|csv|none` (conf/logger/*.yaml), each a
`_target_` of TorchRL's loggers (torchrl.record.loggers), built with the run's name and its run directory
as `log_dir`. W&B runs offline by default: no account, no network; `wandb sync` uploads it later.

Metric names follow rsl_rl / Isaac Lab: `Train/mean_reward`, `Perf/total_fps`, `Loss/surrogate`,
`Policy/mean_noise_std`, `Episode_Reward/<term>`, `Episode_Termination/<reason>`,
`Curriculum/terrain_levels`, ... (docs/training.md lists them). The console summary is a `logging`
record (so Hydra's `train.log` in the run directory holds it too); the bar stays on stderr.
"""

from __future__ import annotations

import importlib.util
import json
import logging
import os
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hydra.utils import instantiate
from tqdm import tqdm

log = logging.getLogger(__name__)

CONFIG_FILE = "config.json"  # the run's resolved config beside metrics.jsonl: what the studies group runs by

# Names metrics.jsonl used before the rsl_rl / Isaac Lab convention: prefix (or whole name) -> new one.
# Readers of older runs (tools/studies.py, scripts/summarize_run.py) go through `current_name`.
_RENAMED = {
    "policy/mean_std": "Policy/mean_noise_std",
    "episode/terrain_level": "Curriculum/terrain_levels",
    "episode/rew_": "Episode_Reward/",
    "perf/": "Perf/",
    "loss/": "Loss/",
    "policy/": "Policy/",
    "sim/": "Sim/",
    "train/": "Train/",
}


def current_name(key: str) -> str:
    """The metric's name today, for a name an older metrics.jsonl may hold."""
    for old, new in _RENAMED.items():
        if key.startswith(old):
            return new + key[len(old) :]
    return key


def write_config(config: Mapping[str, Any], path: Path) -> None:
    """JSON through a temporary file and a rename, so a reader never sees half a file."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(config, indent=1, default=str))
    os.replace(tmp, path)


def make_metrics_logger(cfg: Mapping[str, Any], run_dir: Path, exp_name: str, config: dict):
    """The configured TorchRL logger writing under `run_dir`, with the run's config as its hparams;
    None for `logger=none` (`_target_: null`)."""
    if cfg.get("_target_") is None:
        return None
    if str(cfg["_target_"]).endswith("TensorboardLogger") and importlib.util.find_spec("tensorboard") is None:
        raise ImportError(
            "logger=tensorboard needs tensorboard: pip install tensorboard (or pip install -e '.[tensorboard]')"
        )
    logger = instantiate(cfg, exp_name=exp_name, log_dir=str(run_dir))
    from torchrl.record.loggers import WandbLogger

    # W&B keeps nested configs; TensorBoard's hparams and the CSV text take flat scalars
    logger.log_hparams(config if isinstance(logger, WandbLogger) else _flat(config))
    return logger


def _flat(config: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in config.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(_flat(value, f"{name}."))
        else:
            out[name] = value if isinstance(value, (int, float, str, bool)) else str(value)
    return out


class RunLogger:
    def __init__(
        self,
        cfg: Mapping[str, Any],
        run_dir: Path,
        config: dict,
        total_iterations: int,
        start_iteration: int = 0,
        enabled: bool = True,
    ):
        self.enabled = enabled  # False on ranks other than 0
        self.run_dir = Path(run_dir)
        self.metrics_logger = None
        if enabled:
            self.run_dir.mkdir(parents=True, exist_ok=True)
            write_config(config, self.run_dir / CONFIG_FILE)
            self.metrics_logger = make_metrics_logger(cfg, self.run_dir, str(config.get("run_name", "run")), config)
        self.bar = tqdm(
            total=total_iterations,
            initial=start_iteration,
            desc="training",
            unit="it",
            dynamic_ncols=True,
            disable=None if enabled else True,
            file=sys.stderr,
        )  # None: off when not a TTY
        self.start_time = time.perf_counter()
        self.start_iteration = start_iteration

    def log(self, iteration: int, metrics: Mapping[str, float]) -> None:
        """One iteration: the metrics logger, the console summary, the progress bar."""
        if not self.enabled:
            return
        if self.metrics_logger is not None:
            self.metrics_logger.log_metrics(dict(metrics), step=iteration)
        elapsed = time.perf_counter() - self.start_time
        log.info(format_summary(iteration, self.bar.total, metrics, elapsed, iteration + 1 - self.start_iteration))
        self.bar.update(1)
        self.bar.set_postfix(
            reward=f"{metrics.get('Train/mean_reward', float('nan')):.2f}",
            fps=f"{metrics.get('Perf/total_fps', 0):.0f}",
        )

    def append_jsonl(self, iteration: int, metrics: Mapping[str, float]) -> None:
        """One JSON object per iteration in run_dir/metrics.jsonl (what the studies read)."""
        if not self.enabled:
            return
        with open(self.run_dir / "metrics.jsonl", "a") as f:
            f.write(json.dumps({"iteration": iteration, **metrics}) + "\n")

    def log_image(self, iteration: int, name: str, path: Path) -> None:
        """A picture the run wrote (W&B shows it; the other loggers keep the PNG in the run directory)."""
        from torchrl.record.loggers import WandbLogger

        if self.enabled and isinstance(self.metrics_logger, WandbLogger):
            import wandb

            self.metrics_logger.experiment.log({name: wandb.Image(str(path)), "iteration": iteration})

    def close(self) -> None:
        self.bar.close()
        if self.metrics_logger is not None:
            self.metrics_logger.close()


def format_summary(iteration: int, total: int, m: Mapping[str, float], elapsed_s: float, done_here: int) -> str:
    """rsl_rl-style block: performance, losses, policy, episode terms."""
    width = 80
    lines = [f" Learning iteration {iteration + 1}/{total} ".center(width, "#")]

    def row(label: str, value: Any) -> None:
        lines.append(f"{label:>40s}: {value}")

    row(
        "Computation",
        f"{m.get('Perf/total_fps', 0):.0f} steps/s (collection: "
        f"{m.get('Perf/collection_time', 0):.3f}s, learning {m.get('Perf/learning_time', 0):.3f}s)",
    )
    for key, label in (
        ("Loss/value_function", "Value function loss"),
        ("Loss/surrogate", "Surrogate loss"),
        ("Loss/entropy", "Entropy loss"),
        ("Loss/imitation", "Imitation loss"),  # a distillation run (leggedrl/distillation.py)
        ("Distill/beta", "Teacher action probability"),
        ("Policy/kl", "Mean KL"),
        ("Policy/learning_rate", "Learning rate"),
        ("Policy/mean_noise_std", "Mean action noise std"),
        ("Train/mean_reward", "Mean reward"),
        ("Train/mean_episode_length", "Mean episode length"),
        ("Curriculum/terrain_levels", "Mean terrain level"),
    ):
        if key in m:
            row(label, f"{m[key]:.4g}")
    for key in sorted(k for k in m if k.startswith("Episode_Reward/")):
        row(f"Mean episode rew_{key.removeprefix('Episode_Reward/')}", f"{m[key]:.4f}")
    top = {
        k.removeprefix("Curriculum/top_level_episodes/"): v
        for k, v in m.items()
        if k.startswith("Curriculum/top_level_episodes/")
    }
    if any(top.values()):  # the episodes on each type's top level, and how many of them crossed it
        crossed = ", ".join(f"{t} {m[f'Curriculum/top_level_crossed/{t}']:.0f}/{n:.0f}" for t, n in top.items() if n)
        row("Top level crossed", crossed)
    ends = {k.removeprefix("Episode_Termination/"): v for k, v in m.items() if k.startswith("Episode_Termination/")}
    if ends:
        row("Episodes ended by", ", ".join(f"{name} {count:.0f}" for name, count in ends.items()))
    eta = elapsed_s / max(done_here, 1) * max(total - iteration - 1, 0)
    lines.append("-" * width)
    row("Total timesteps", f"{m.get('Perf/total_timesteps', 0):.0f}")
    row("Iteration time", f"{m.get('Perf/iteration_time', 0):.2f}s")
    row("Total time", f"{elapsed_s:.1f}s")
    row("ETA", f"{eta:.1f}s")
    return "\n".join(lines)
