"""A student's traversability against its teacher's, from two `leggedrl.evaluate` outputs.

    python scripts/compare_traversability.py eval/teacher/traversability.csv eval/student/traversability.csv \
        [--terrain stairs_up] [--up-to 0.15]

Prints, for every level of `--terrain` whose parameter (the step height, for stairs) is at most `--up-to`, both
success rates and their ratio, then the pooled ratio: the student's successes over the teacher's, summed over those
levels (issue 20's target: >= 0.9 on stairs up to 0.15 m for the A1, 0.20 m for ANYmal C).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path


def read_levels(path: Path, terrain: str, up_to: float) -> dict[int, tuple[float, float, int]]:
    """{level: (parameter value, success rate, robots)} of `terrain`'s rows with a value <= `up_to`."""
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["terrain"] == terrain]
    if not rows:
        raise SystemExit(f"{path}: no rows of terrain {terrain!r}")
    return {
        int(r["level"]): (float(r["value"]), float(r["success_rate"]), int(r["robots"]))
        for r in rows
        if float(r["value"]) <= up_to + 1e-9
    }


def pooled_ratio(teacher: dict, student: dict) -> float:
    """Student successes / teacher successes over the levels both have (robot-weighted)."""
    levels = sorted(set(teacher) & set(student))
    ours = sum(student[k][1] * student[k][2] for k in levels)
    theirs = sum(teacher[k][1] * teacher[k][2] for k in levels)
    return ours / theirs if theirs > 0 else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("teacher", type=Path)
    parser.add_argument("student", type=Path)
    parser.add_argument("--terrain", default="stairs_up")
    parser.add_argument("--up-to", type=float, default=0.15, help="the largest parameter value (step height) kept")
    args = parser.parse_args()
    teacher = read_levels(args.teacher, args.terrain, args.up_to)
    student = read_levels(args.student, args.terrain, args.up_to)
    if set(teacher) != set(student):
        raise SystemExit(
            f"the two tables have different levels of {args.terrain}: {sorted(teacher)} vs {sorted(student)}"
        )
    print(f"| level | {args.terrain} parameter | teacher success | student success | student / teacher |")
    print("|---|---|---|---|---|")
    for level in sorted(teacher):
        value, t, _ = teacher[level]
        s = student[level][1]
        print(f"| {level} | {value:g} | {t:.3f} | {s:.3f} | {s / t if t > 0 else float('nan'):.2f} |")
    print(f"pooled over the levels up to {args.up_to:g}: student / teacher = {pooled_ratio(teacher, student):.3f}")


if __name__ == "__main__":
    main()
