"""Rows of a run's metrics.jsonl every N iterations, and its totals: what a closing note reports.

    python scripts/summarize_run.py RUN/metrics.jsonl [MORE.jsonl ...] [--every 100]

Prints a Markdown table (iteration, mean reward, episode length, tracking terms, terrain level,
iteration time, steps/s, unstable worlds) and the total and median iteration time, the terrain level per type
and the share of the top level's episodes that crossed it over the last N iterations, and the overflowed
worlds by MJWarp buffer where there were any. A run resumed
across several calls appends to one file, or leaves one file per call: pass them in order; a repeated
iteration keeps its last record.
"""

from __future__ import annotations

import argparse
import json
import statistics

from leggedrl.runtime.run_logger import current_name

COLUMNS = [
    ("Train/mean_reward", "mean reward", "{:.2f}"),
    ("Train/mean_episode_length", "ep. length", "{:.0f}"),
    ("Episode_Reward/tracking_lin_vel", "tracking_lin_vel /s", "{:.3f}"),
    ("Episode_Reward/tracking_ang_vel", "tracking_ang_vel /s", "{:.3f}"),
    ("Curriculum/terrain_levels", "terrain level", "{:.2f}"),
    ("Perf/iteration_time", "s/iteration", "{:.3f}"),
    ("Perf/total_fps", "steps/s", "{:,.0f}"),
    ("Sim/unstable_worlds", "unstable", "{:.0f}"),
]

WALKING = 0.8  # tracking_lin_vel per second at which a run counts as walking (the speed issue's measure)


def top_level_success(records: dict, its: list[int]) -> dict[str, tuple[float, float]]:
    """Per terrain type: the share of the episodes ended on its top level that crossed it, and their number,
    pooled over the iterations `its` (the logged counts add up; per-iteration rates would not)."""
    out = {}
    for key in records[its[-1]]:
        if key.startswith("Curriculum/top_level_episodes/"):
            kind = key.rsplit("/", 1)[1]
            episodes = sum(records[i].get(key, 0.0) for i in its)
            crossed = sum(records[i].get(f"Curriculum/top_level_crossed/{kind}", 0.0) for i in its)
            if episodes > 0:
                out[kind] = (crossed / episodes, episodes)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("metrics", nargs="+")
    parser.add_argument("--every", type=int, default=100)
    args = parser.parse_args()
    records = {}
    for path in args.metrics:
        with open(path) as f:
            for line in f:
                if line.strip():
                    r = {current_name(k): v for k, v in json.loads(line).items()}  # older runs' names too
                    records[r["iteration"]] = r
    its = sorted(records)
    present = [c for c in COLUMNS if any(c[0] in records[i] for i in its)]
    print("| iteration | " + " | ".join(c[1] for c in present) + " |")
    print("|---|" + "---|" * len(present))
    for i in its:
        if i % args.every == 0 or i == its[-1]:
            cells = [fmt.format(records[i][k]) if k in records[i] else "" for k, _, fmt in present]
            print(f"| {i + 1} | " + " | ".join(cells) + " |")
    times = [records[i]["Perf/iteration_time"] for i in its]
    print(
        f"\n{len(its)} iterations ({its[0] + 1}..{its[-1] + 1}); sum of iteration times {sum(times):.1f} s, "
        f"median {statistics.median(times):.3f} s/iteration (first: {times[0]:.1f} s); "
        f"unstable worlds in total {sum(records[i].get('Sim/unstable_worlds', 0) for i in its):.0f}"
    )
    walk = next((i for i in its if records[i].get("Episode_Reward/tracking_lin_vel", 0.0) >= WALKING), None)
    if walk is not None:
        print(
            f"time to walk (tracking_lin_vel >= {WALKING} /s): iteration {walk + 1}, "
            f"{sum(records[i]['Perf/iteration_time'] for i in its if i <= walk):.1f} s of iterations"
        )
    last = records[its[-1]]
    per_type = {k.rsplit("/", 1)[1]: v for k, v in last.items() if k.startswith("Curriculum/terrain_levels/")}
    if per_type:
        print("terrain level per type at the end: " + ", ".join(f"{k} {v:.2f}" for k, v in per_type.items()))
    top = top_level_success(records, its[-args.every :])
    if top:
        print(
            f"top level crossed per type over the last {min(args.every, len(its))} iterations (episodes there): "
            + ", ".join(f"{k} {rate:.2f} ({n:.0f})" for k, (rate, n) in top.items())
        )
    by_type = {}
    for i in its:
        for key, value in records[i].items():
            if key.startswith("Sim/overflow_worlds/") and value:
                buffer = key.rsplit("/", 1)[1]
                by_type[buffer] = by_type.get(buffer, 0) + value
    if by_type:
        print("overflowed worlds by buffer: " + ", ".join(f"{k} {v:.0f}" for k, v in sorted(by_type.items())))


if __name__ == "__main__":
    main()
