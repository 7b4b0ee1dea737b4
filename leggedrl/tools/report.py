"""Tables (CSV + Markdown) and figures of the evaluation results (leggedrl/evaluate.py).

The traversability figure follows the paper's: success rate against the physical size of the level,
one panel per kind of parameter (step height, obstacle height, slope), one line per terrain type.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # headless: files only

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def write_table(rows: Sequence[Mapping[str, Any]], stem: Path) -> tuple[Path, Path]:
    """`stem`.csv and `stem`.md with one line per row (the keys of the first row are the columns)."""
    if not rows:
        raise ValueError(f"no rows to write to {stem}")
    stem.parent.mkdir(parents=True, exist_ok=True)
    csv_path, md_path = stem.with_suffix(".csv"), stem.with_suffix(".md")
    with open(csv_path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    md_path.write_text(markdown(rows) + "\n")
    return csv_path, md_path


def markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """A Markdown table; floats with 3 decimals."""
    columns = list(rows[0])
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row[c]) for c in columns) + " |")
    return "\n".join(lines)


def _cell(value: Any) -> str:
    return f"{value:.3f}" if isinstance(value, float) else str(value)


def plot_traversability(rows: Sequence[Mapping[str, Any]], path: Path, title: str) -> Path:
    """Success rate vs the level's parameter; one panel per parameter kind, one line per terrain type."""
    kinds = list(dict.fromkeys((r["parameter"], r["unit"]) for r in rows))
    fig, axes = plt.subplots(1, len(kinds), figsize=(4.2 * len(kinds), 3.6), squeeze=False)
    for ax, (parameter, unit) in zip(axes[0], kinds):
        of_kind = [r for r in rows if r["parameter"] == parameter]
        for terrain in dict.fromkeys(r["terrain"] for r in of_kind):
            points = sorted((r["value"], r["success_rate"]) for r in of_kind if r["terrain"] == terrain)
            ax.plot(*zip(*points), marker="o", label=terrain)
        ax.set_xlabel(f"{parameter} [{unit}]" if unit else "level")
        ax.set_ylabel("success rate")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=9)
    return save_figure(fig, path)


def standing_robots(per_robot: Mapping[str, np.ndarray]) -> np.ndarray:
    """The tracking robots whose episode never ended: neither fallen nor lost to an unstable world."""
    return ~per_robot["fell"] & ~per_robot["unstable"]


def plot_tracking(
    per_robot: Mapping[str, np.ndarray], rows: Sequence[Mapping[str, Any]], path: Path, title: str
) -> Path:
    """Measured vs commanded vx per robot (left) and the mean absolute errors per |vx| bin (right)."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(9.0, 3.8))
    standing = standing_robots(per_robot)
    command, measured = per_robot["command_vx"], per_robot["mean_vx"]
    ended = int((~standing).sum())
    left.scatter(
        command[standing],
        measured[standing],
        s=12,
        label=f"robots that stayed up ({ended} fell or were lost, not shown)" if ended else "robots",
    )
    span = [float(command.min()), float(command.max())]
    left.plot(span, span, "k--", lw=0.8, label="perfect tracking")
    left.set_xlabel("commanded vx [m/s]")
    left.set_ylabel("mean measured vx [m/s]")
    left.grid(alpha=0.3)
    left.legend(fontsize=8)

    labels = [f"{r['abs_vx_from']:.2f}-{r['abs_vx_to']:.2f}" for r in rows]
    x = np.arange(len(rows))
    for offset, (key, name) in zip(
        (-0.25, 0.0, 0.25),
        (
            ("vx_abs_error", "|vx error| [m/s]"),
            ("vy_abs_error", "|vy error| [m/s]"),
            ("yaw_rate_abs_error", "|yaw rate error| [rad/s]"),
        ),
    ):
        values = [r[key] if not math.isnan(r[key]) else 0.0 for r in rows]
        right.bar(x + offset, values, width=0.25, label=name)
    right.set_xticks(x, labels)
    right.set_xlabel("|commanded vx| [m/s]")
    right.set_ylabel("mean absolute error")
    right.grid(alpha=0.3, axis="y")
    right.legend(fontsize=8)
    fig.suptitle(title, fontsize=9)
    return save_figure(fig, path)


def save_figure(fig, path: Path) -> Path:
    """Write a matplotlib figure as PNG (creating its folder) and release it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
