"""scripts/summarize_run.py (the table of a closing note from one run resumed over several files) and
scripts/gpu_session.sh's file handling (the device tool brings back 8 files)."""

from __future__ import annotations

import json
import subprocess
import sys
import tarfile
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "summarize_run.py"
SESSION = SCRIPT.with_name("gpu_session.sh")


def _write(path: Path, iterations, time_s: float) -> None:
    with path.open("w") as f:
        for i in iterations:
            f.write(
                json.dumps(
                    {
                        "iteration": i,
                        "train/mean_reward": float(i),
                        "perf/iteration_time": time_s,
                        "perf/total_fps": 1000.0,
                        "sim/unstable_worlds": 1.0,
                        "sim/overflow_worlds/nefc": float(i % 2),
                        "sim/overflow_worlds/hfield": 0.0,
                    }
                )
                + "\n"
            )


def test_summary_merges_resumed_files_and_keeps_the_last_record(tmp_path):
    first, second = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    _write(first, range(0, 4), 2.0)
    _write(second, range(3, 6), 1.0)  # the resumed call repeats iteration 3
    out = subprocess.run(
        [sys.executable, str(SCRIPT), str(first), str(second), "--every", "2"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    rows = [line for line in out.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert [r.split(" | ")[0] for r in rows] == ["| 1", "| 3", "| 5", "| 6"]  # every 2nd, and the last
    # 6 iterations: 0-2 at 2 s, 3-5 at 1 s (the second file's record of iteration 3 wins)
    assert "6 iterations (1..6); sum of iteration times 9.0 s" in out
    assert "unstable worlds in total 6" in out
    assert "overflowed worlds by buffer: nefc 3" in out  # iterations 1, 3, 5; none on hfield: not listed


def test_gpu_session_pack_leaves_the_log_the_kernel_cache_and_one_archive(tmp_path):
    out = tmp_path / "out"
    (out / "r").mkdir(parents=True)
    for name in ("train_rough.log", "model_rough.pt", "r/metrics_rough.jsonl", "cuda_kernels.tar.xz"):
        (out / name).write_text(name)
    env = {"PATH": "/usr/bin:/bin", "OUT": str(out), "HOME": str(tmp_path)}
    subprocess.run(
        ["bash", str(SESSION), "pack", "no_such_phase"],
        cwd=SESSION.parents[1],
        env=env,
        capture_output=True,
        check=True,
    )
    assert sorted(p.name for p in out.rglob("*")) == ["cuda_kernels.tar.xz", "pack.tar.gz", "session.log"]
    with tarfile.open(out / "pack.tar.gz") as tar:
        names = {n.removeprefix("./") for n in tar.getnames() if tar.getmember(n).isfile()}
    assert names == {"train_rough.log", "model_rough.pt", "r/metrics_rough.jsonl"}
    assert "unknown phase 'no_such_phase'" in (out / "session.log").read_text()


def test_gpu_session_keeps_a_kernel_cache_the_device_tool_can_bring_back_and_drops_a_bigger_one(tmp_path):
    import os

    cache, out = tmp_path / "cache", tmp_path / "out"
    (cache / "1.19.0" / "mod").mkdir(parents=True)
    (cache / "1.19.0" / "mod" / "mod.meta").write_text("{}")
    env = {"PATH": "/usr/bin:/bin", "OUT": str(out), "HOME": str(tmp_path), "WARP_CACHE_PATH": str(cache)}
    run = ["bash", str(SESSION), "save_warp_cache"]
    subprocess.run(run, cwd=tmp_path, env=env, capture_output=True, check=True)
    with tarfile.open(out / "cuda_kernels.tar.xz") as tar:
        assert "./1.19.0/mod/mod.meta" in tar.getnames()
    assert "warp cache: 1 modules" in (out / "session.log").read_text()

    (cache / "1.19.0" / "mod" / "mod.cubin").write_bytes(os.urandom(17_000_000))  # incompressible
    subprocess.run(run, cwd=tmp_path, env=env, capture_output=True, check=True)
    assert not (out / "cuda_kernels.tar.xz").exists()
    assert "over 16 MB: left out" in (out / "session.log").read_text()


FAKE_PYTHON = """#!/bin/bash
# stands in for the trainer: records its arguments, writes two checkpoints and a metrics line
echo "$@" >> "$CALLS"
if [ "$2" = leggedrl.train ]; then
  for a in "$@"; do case $a in hydra.run.dir=*) d=${a#hydra.run.dir=};; esac; done
  mkdir -p "$d"; echo 9 > "$d/model_9.pt"; echo 10 > "$d/model_10.pt"; echo '{"iteration": 0}' > "$d/metrics.jsonl"
fi
"""


def test_gpu_session_robots_resume_carried_then_own_checkpoints_and_bring_the_newest_back(tmp_path):
    bin_dir, runs, out, carried = tmp_path / "bin", tmp_path / "runs", tmp_path / "out", tmp_path / "carried"
    bin_dir.mkdir()
    (bin_dir / "python").write_text(FAKE_PYTHON)
    (bin_dir / "python").chmod(0o755)
    carried.mkdir()
    (carried / "r2_flat.pt").write_text("carried")
    (runs / "a1_flat").mkdir(parents=True)  # another phase's run: not the robots' to archive
    (runs / "a1_flat" / "metrics.jsonl").write_text("{}")
    calls = tmp_path / "calls"
    env = {
        "PATH": f"{bin_dir}:/usr/bin:/bin",
        "HOME": str(tmp_path),
        "OUT": str(out),
        "RUNS": str(runs),
        "CALLS": str(calls),
        "ROBOTS": "r1 r2",
        "ROBOTS_CKPT_DIR": str(carried),
        "ROBOTS_BRING_CKPT": "1",
    }

    def robots_flat() -> dict[str, str]:
        calls.unlink(missing_ok=True)
        subprocess.run(
            ["bash", str(SESSION), "robots_flat"], cwd=SESSION.parents[1], env=env, capture_output=True, check=True
        )
        trains = [line.split() for line in calls.read_text().splitlines() if "leggedrl.train" in line]
        return {
            next(a for a in t if a.startswith("robot=")): next(a for a in t if a.startswith("resume=")) for t in trains
        }

    assert robots_flat() == {"robot=r1": "resume=null", "robot=r2": f"resume={carried / 'r2_flat.pt'}"}
    # the newest checkpoint by iteration (model_10 after model_9, not by name), one file per robot
    assert (out / "r1_flat.pt").read_text() == "10\n" and (out / "r2_flat.pt").read_text() == "10\n"
    with tarfile.open(out / "robots_flat.tar.gz") as tar:
        assert sorted(tar.getnames()) == [
            "r1_flat.log",
            "r1_flat/metrics.jsonl",
            "r2_flat.log",
            "r2_flat/metrics.jsonl",
        ]
    # a second call on the same host goes on from each run's own checkpoints
    assert robots_flat() == {"robot=r1": f"resume={runs / 'r1_flat'}", "robot=r2": f"resume={runs / 'r2_flat'}"}
