"""An ablation's arms across their seeds, at the iterations every one of its runs has reached.

    python scripts/compare_arms.py GROUP_DIR [--every 100] [--window 50]

GROUP_DIR holds one run directory per arm and seed, named `<arm>_seed<N>` (the runner's `compare` phases:
ablate_critic, ablate_rand, ablate_timeout, diagnose), each with its metrics.jsonl. Runs of one group stopped by a
time box end at different iterations, so every figure is taken at iterations all runs have reached: every N, and the
last common one. A figure is the mean over the `window` iterations up to that one (a single iteration's tracking
reward moves by a few hundredths), then the mean and sample standard deviation over the seeds, and their range.
Prints Markdown: terrain level, tracking_lin_vel, mean reward and critic loss per arm, the terrain level per type at
the last common iteration, and each arm's difference to the first arm (in the order of the names' sort; `paper`
before the others). An iteration is marked where a run's window holds a start's or a resume's first episodes
(`Train/staggered_episodes`), whose tracking and reward are cut short.
"""

from __future__ import annotations

import argparse
import re
import statistics
from pathlib import Path

from leggedrl.tools.studies import FINISHED, STAGGERED, STAGGERED_SHARE, cut_short, read_metrics

MEASURES = [
    ("Curriculum/terrain_levels", "terrain level", "{:.2f}"),
    ("Episode_Reward/tracking_lin_vel", "tracking_lin_vel /s", "{:.3f}"),
    ("Train/mean_reward", "mean reward", "{:.2f}"),
    ("Loss/value_function", "critic loss", "{:.4f}"),  # the time-out ablation's second measure (the paper's Fig. 9)
]
TYPE_PREFIX = "Curriculum/terrain_levels/"
MARK = "†"
RUN_NAME = re.compile(r"^(?P<arm>.+)_seed(?P<seed>\d+)$")


def load_group(group: Path) -> dict[str, dict[int, dict[int, dict]]]:
    """{arm: {seed: records}} from GROUP/<arm>_seed<N>/metrics.jsonl; `paper` (the reference arm) sorts first."""
    arms: dict[str, dict[int, dict[int, dict]]] = {}
    for run in sorted(group.iterdir()):
        match = RUN_NAME.match(run.name)
        if match and (run / "metrics.jsonl").is_file():
            # by iteration (read_metrics keeps a resumed run's last record of each, under today's names)
            records = {int(r["iteration"]): r for r in read_metrics(run / "metrics.jsonl")}
            if not records:
                raise SystemExit(f"{run}/metrics.jsonl: no iteration logged")
            arms.setdefault(match["arm"], {})[int(match["seed"])] = records
    if not arms:
        raise SystemExit(f"{group}: no <arm>_seed<N>/metrics.jsonl under it")
    return dict(sorted(arms.items(), key=lambda item: (item[0] != "paper", item[0])))


def windowed(records: dict[int, dict], key: str, at: int, window: int) -> float | None:
    """Mean of `key` over the iterations (at - window, at] the run logged; None where it logged none (an episode
    term before the first episode ended)."""
    values = [records[i][key] for i in range(at - window + 1, at + 1) if i in records and key in records[i]]
    return statistics.fmean(values) if values else None


def staggered(records: dict[int, dict], at: int, window: int) -> bool:
    """Whether more than STAGGERED_SHARE of the episodes that ended in (at - window, at] began with a staggered step
    counter (`Train/staggered_episodes`; a run that logged none, an older one, is taken as whole)."""
    rows = [records[i] for i in range(at - window + 1, at + 1) if i in records]
    # the window's counts pooled, judged as one iteration's
    return cut_short({key: sum(r.get(key, 0.0) for r in rows) for key in (STAGGERED, FINISHED)})


def across_seeds(values: list[float | None], fmt: str) -> str:
    """mean ± sample std (range) over seeds; one seed: its value alone; `-` where a run logged none."""
    if None in values:
        return "-"
    if len(values) == 1:
        return fmt.format(values[0])
    mean, spread, low, high = (fmt.format(v) for v in (statistics.fmean(values), statistics.stdev(values),
                                                         min(values), max(values)))  # fmt: skip
    return f"{mean} ± {spread} ({low}-{high})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("group", type=Path)
    parser.add_argument("--every", type=int, default=100)
    parser.add_argument("--window", type=int, default=50)
    args = parser.parse_args()
    if args.every < 1 or args.window < 1:
        raise SystemExit(f"--every {args.every} and --window {args.window}: both take a whole number >= 1")
    arms = load_group(args.group)
    runs = [records for seeds in arms.values() for records in seeds.values()]
    last = min(max(records) for records in runs)  # the last iteration every run has reached
    points = [i for i in range(args.every, last, args.every) if i >= args.window] + [last]
    seeds = {arm: sorted(by_seed) for arm, by_seed in arms.items()}
    print(f"{args.group.name}: {', '.join(f'{arm} (seeds {seeds[arm]})' for arm in arms)}; every run has reached "
          f"iteration {last}; each figure is a run's mean over {args.window} iterations up to the one named, then "
          "mean ± std (range) over the seeds\n")  # fmt: skip

    def table(title: str, rows: list[tuple[object, str, int]], fmt: str) -> None:
        """One Markdown table: a row per (label, metric key, iteration), a column per arm."""
        print(f"| {title} | " + " | ".join(arms) + " |")
        print("|---" * (len(arms) + 1) + "|")
        for label, key, at in rows:
            cells = [across_seeds([windowed(r, key, at, args.window) for r in by_seed.values()], fmt)
                     for by_seed in arms.values()]  # fmt: skip
            print(f"| {label} | " + " | ".join(cells) + " |")
        print()

    # an iteration whose window holds a start's or a resume's staggered first episodes, in any run
    marked = {at for at in points if any(staggered(records, at, args.window) for records in runs)}
    for key, name, fmt in MEASURES:
        table(f"{name} at iteration", [(f"{at} {MARK}" if at in marked else at, key, at) for at in points], fmt)
    if marked:
        print(
            f"{MARK} more than {STAGGERED_SHARE:.0%} of a run's episodes ending in the window began with a staggered "
            "step counter (its start or a resume, docs/training.md): its tracking and reward there are cut short\n"
        )
    types = sorted({k[len(TYPE_PREFIX) :] for r in runs for k in r[last] if k.startswith(TYPE_PREFIX)})
    if types:
        table(f"terrain level per type at {last}", [(kind, TYPE_PREFIX + kind, last) for kind in types], "{:.2f}")

    reference, *others = arms
    for arm in others:
        parts = []
        for key, name, fmt in MEASURES:
            ref, val = ([windowed(r, key, last, args.window) for r in arms[a].values()] for a in (reference, arm))
            if None in ref or None in val:
                continue
            ref, val = statistics.fmean(ref), statistics.fmean(val)
            parts.append(f"{name} {fmt.format(val - ref)}" + (f" ({(val / ref - 1) * 100:+.1f} %)" if ref else ""))
        print(f"{arm} - {reference} at {last}: " + "; ".join(parts))


if __name__ == "__main__":
    main()
