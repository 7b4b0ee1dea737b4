"""Console summary, progress bar and Weights & Biases logging of a training run.

W&B runs offline by default: no account and no network needed; the run is written under the run
directory and can be uploaded later with `wandb sync`. `logger.mode=disabled` turns it off,
`logger.mode=online` logs live (with WANDB_API_KEY set).
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from tqdm import tqdm

MODES = ("offline", "online", "disabled")
CONFIG_FILE = "config.json"  # the run's resolved config beside metrics.jsonl: what the studies group runs by


def write_config(config: Mapping[str, Any], path: Path) -> None:
    """JSON through a temporary file and a rename, so a reader never sees half a file."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(config, indent=1, default=str))
    os.replace(tmp, path)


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
        mode = cfg.get("mode", "offline")
        if mode not in MODES:
            raise ValueError(f"logger.mode={mode!r} is not one of {MODES}")
        self.enabled = enabled  # False on ranks other than 0
        self.run_dir = Path(run_dir)
        if enabled:
            self.run_dir.mkdir(parents=True, exist_ok=True)
            write_config(config, self.run_dir / CONFIG_FILE)
        self.wandb = None
        if enabled and mode != "disabled":
            import wandb

            os.environ.setdefault("WANDB_SILENT", "true")
            self.wandb = wandb.init(
                project=cfg.get("project", "leggedrl"),
                entity=cfg.get("entity"),
                group=cfg.get("group"),
                tags=list(cfg.get("tags") or []),
                name=config.get("run_name"),
                dir=str(self.run_dir),
                mode=mode,
                config=config,
                reinit="finish_previous",
            )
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
        """One iteration: W&B scalars, the console summary, the progress bar."""
        if not self.enabled:
            return
        if self.wandb is not None:
            self.wandb.log(dict(metrics), step=iteration)
        elapsed = time.perf_counter() - self.start_time
        self.bar.write(
            format_summary(iteration, self.bar.total, metrics, elapsed, iteration + 1 - self.start_iteration)
        )
        self.bar.update(1)
        self.bar.set_postfix(
            reward=f"{metrics.get('train/mean_reward', float('nan')):.2f}",
            fps=f"{metrics.get('perf/total_fps', 0):.0f}",
        )

    def append_jsonl(self, iteration: int, metrics: Mapping[str, float]) -> None:
        """One JSON object per iteration in run_dir/metrics.jsonl (what the studies read)."""
        if not self.enabled:
            return
        with open(self.run_dir / "metrics.jsonl", "a") as f:
            f.write(json.dumps({"iteration": iteration, **metrics}) + "\n")

    def log_image(self, iteration: int, name: str, path: Path) -> None:
        if self.enabled and self.wandb is not None:
            import wandb

            self.wandb.log({name: wandb.Image(str(path))}, step=iteration)

    def close(self) -> None:
        self.bar.close()
        if self.wandb is not None:
            self.wandb.finish()


def format_summary(iteration: int, total: int, m: Mapping[str, float], elapsed_s: float, done_here: int) -> str:
    """rsl_rl-style block: performance, losses, policy, episode terms."""
    width = 80
    lines = [f" Learning iteration {iteration + 1}/{total} ".center(width, "#")]

    def row(label: str, value: Any) -> None:
        lines.append(f"{label:>40s}: {value}")

    row(
        "Computation",
        f"{m.get('perf/total_fps', 0):.0f} steps/s (collection: "
        f"{m.get('perf/collection_time', 0):.3f}s, learning {m.get('perf/learning_time', 0):.3f}s)",
    )
    for key, label in (
        ("loss/value_function", "Value function loss"),
        ("loss/surrogate", "Surrogate loss"),
        ("loss/entropy", "Entropy loss"),
        ("policy/kl", "Mean KL"),
        ("policy/learning_rate", "Learning rate"),
        ("policy/mean_std", "Mean action noise std"),
        ("train/mean_reward", "Mean reward"),
        ("train/mean_episode_length", "Mean episode length"),
    ):
        if key in m:
            row(label, f"{m[key]:.4g}")
    for key in sorted(k for k in m if k.startswith("episode/")):
        row(f"Mean episode {key.removeprefix('episode/')}", f"{m[key]:.4f}")
    eta = elapsed_s / max(done_here, 1) * max(total - iteration - 1, 0)
    lines.append("-" * width)
    row("Total timesteps", f"{m.get('perf/total_timesteps', 0):.0f}")
    row("Iteration time", f"{m.get('perf/iteration_time', 0):.2f}s")
    row("Total time", f"{elapsed_s:.1f}s")
    row("ETA", f"{eta:.1f}s")
    return "\n".join(lines)
