"""scripts/summarize_run.py (the table of one run resumed over several files),
scripts/reproduce_benchmarks.sh (phases in time boxes, a resumed training, the archive),
scripts/fall_contacts.py's capsule test, scripts/compare_arms.py (an ablation across seeds) and the
tests' failure log."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
import tarfile
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import TEST_BUFFERS, load_script, subprocess_env

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "summarize_run.py"
RUNNER = SCRIPT.with_name("reproduce_benchmarks.sh")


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


def test_summary_reports_the_time_to_walk_and_the_levels_per_type(tmp_path):
    path = tmp_path / "m.jsonl"
    with path.open("w") as f:
        for i, tracking in enumerate([0.1, 0.5, 0.85, 0.7, 0.9]):
            record = {"iteration": i, "Perf/iteration_time": 0.5, "Episode_Reward/tracking_lin_vel": tracking}
            record |= {"Curriculum/terrain_levels": 2.0, "Curriculum/terrain_levels/stairs_up": 1.5 + i}
            f.write(json.dumps(record) + "\n")
    out = subprocess.run([sys.executable, str(SCRIPT), str(path)], capture_output=True, text=True, check=True).stdout
    assert "time to walk (tracking_lin_vel >= 0.8 /s): iteration 3, 1.5 s of iterations" in out  # the first crossing
    assert "terrain level per type at the end: stairs_up 5.50" in out


def test_summary_pools_the_top_level_counts_over_the_last_iterations(tmp_path):
    """Crossed / episodes summed over the window, not a mean of per-iteration rates: 1 of 1 then 1 of 3 is
    2 of 4 = 0.50 (the rates' mean would be 0.67); an iteration before the window does not count."""
    path = tmp_path / "m.jsonl"
    counts = [(5, 5), (1, 1), (3, 1)]  # (episodes on the top level, of those crossed)
    with path.open("w") as f:
        for i, (episodes, crossed) in enumerate(counts):
            record = {"iteration": i, "Perf/iteration_time": 0.5}
            record |= {
                "Curriculum/top_level_episodes/obstacles": episodes,
                "Curriculum/top_level_crossed/obstacles": crossed,
            }
            f.write(json.dumps(record) + "\n")
    out = subprocess.run(
        [sys.executable, str(SCRIPT), str(path), "--every", "2"], capture_output=True, text=True, check=True
    ).stdout
    assert "top level crossed per type over the last 2 iterations (episodes there): obstacles 0.50 (4)" in out


def _fall_contacts_module():
    return load_script(SCRIPT.parent / "fall_contacts.py")


def test_fall_contacts_bins_a_point_by_legged_gym_capsule_as_the_robot_file_has_it():
    """The capsule the fall table tests against is the `legged_gym` variant's (r 0.1, x in [-0.375, 0.375]):
    a point within 1 cm of it counts, one farther out or past a cap does not."""
    fall_contacts = _fall_contacts_module()
    assert (fall_contacts.CAPSULE_RADIUS, fall_contacts.CAPSULE_HALF_LENGTH) == (0.1, 0.375)
    inside = [(0.0, 0.0, 0.109), (0.0, -0.105, 0.0), (0.484, 0.0, 0.0), (0.375, 0.07, 0.07), (-0.3, 0.0, -0.1)]
    outside = [(0.0, 0.0, 0.112), (0.49, 0.0, 0.0), (0.45, 0.0, 0.09), (0.0, 0.1, 0.1), (0.52, 0.16, 0.09)]
    assert all(fall_contacts.within_capsule(np.array(p)) for p in inside)
    assert not any(fall_contacts.within_capsule(np.array(p)) for p in outside)


def test_fall_contacts_refuses_a_legged_gym_variant_off_the_base_axis(tmp_path, monkeypatch):
    """The bins assume a capsule centred on the base's x axis; a variant moved off it is an error, not a wrong table."""
    fall_contacts = _fall_contacts_module()
    robot = (Path(fall_contacts.CONF_DIR) / "robot" / "anymal_c.yaml").read_text()
    centred = "fromto: [-0.375, 0, 0, 0.375, 0, 0]"
    assert centred in robot
    (tmp_path / "robot").mkdir()
    (tmp_path / "robot" / "anymal_c.yaml").write_text(robot.replace(centred, "fromto: [-0.3, 0, 0, 0.45, 0, 0]"))
    monkeypatch.setattr(fall_contacts, "CONF_DIR", str(tmp_path))
    with pytest.raises(ValueError, match="centred"):
        fall_contacts.legged_gym_capsule()


# a tiny training; the tests' fixed MJWarp buffers because the auto probe takes seconds on the CPU at every start
_TINY = " ".join(
    ["device=cpu num_envs=4 num_steps_per_env=4 algo.update.num_minibatches=1 algo.update.num_epochs=1", *TEST_BUFFERS]
)


# a stand-in `python` that records its arguments instead of running anything
_RECORDING_PYTHON = '#!/bin/sh\necho "$@" >> "$OUT/calls.txt"\n'


def _stand_in_python(tmp_path: Path, script: str = _RECORDING_PYTHON) -> str:
    """A PATH on which `python` is `script` (a shell script): the runner's commands call it instead."""
    stub = tmp_path / "bin" / "python"
    stub.parent.mkdir()
    stub.write_text(script)
    stub.chmod(0o755)
    return f"{stub.parent}{os.pathsep}{os.environ['PATH']}"


def _runner(tmp_path: Path, *phases: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", str(RUNNER), *phases],
        cwd=RUNNER.parents[1],
        env={**os.environ, "OUT": str(tmp_path / "out"), "EXTRA": _TINY, **env},
        capture_output=True,
        text=True,
    )


@pytest.mark.slow
def test_runner_trains_resumes_and_packs(tmp_path):
    first = _runner(tmp_path, "train_flat", FLAT_ITERS="1")
    assert first.returncode == 0, first.stdout + first.stderr
    runs = list((tmp_path / "out" / "runs" / "a1_flat").iterdir())
    assert len(runs) == 1 and (runs[0] / "model_1.pt").exists()
    second = _runner(tmp_path, "train_flat pack", FLAT_ITERS="2")  # goes on from the first call's checkpoint
    assert second.returncode == 0, second.stdout + second.stderr
    assert list((tmp_path / "out" / "runs" / "a1_flat").iterdir()) == runs and (runs[0] / "model_2.pt").exists()
    log = (tmp_path / "out" / "session.log").read_text()
    assert f"resume={runs[0]}/" in log and "whole command:" in log
    assert "first iteration done" in log  # the start-up line, out of the training's own log
    exported = tmp_path / "out" / "export_a1_flat"  # the policy of the resumed run, at its last iteration
    assert (exported / "policy.onnx").exists()
    assert re.search(r"^ +iteration: 2$", (exported / "policy.yaml").read_text(), re.M)
    with tarfile.open(tmp_path / "out" / "bench_out.tar.gz") as tar:
        assert "./session.log" in tar.getnames()


@pytest.mark.slow
def test_runner_box_stops_a_training_by_its_own_time_limit_with_a_checkpoint(tmp_path):
    """The box gives the training time_limit_s 20 s short of its SIGTERM: the run stops itself at an iteration's
    end and writes that iteration's checkpoint, whether or not the signal would have reached it."""
    result = _runner(tmp_path, "train_flat", FLAT_ITERS="100000", TRAIN_FLAT_S="45")
    assert result.returncode == 0, result.stdout + result.stderr
    (run,) = (tmp_path / "out" / "runs" / "a1_flat").iterdir()
    log = (run / "train.log").read_text()
    assert "time_limit_s=25 reached" in log and "SIGTERM" not in log
    (written,) = re.findall(r"stopped on request: (\S+) written", log)
    assert Path(written).exists() and Path(written).parent == run


@pytest.mark.slow
def test_a_device_call_trains_beside_a_side_runner_and_returns_what_the_next_machine_needs(tmp_path):
    """scripts/device_call.sh: its first phases, then a side runner, then the carry parts, the logs (no
    checkpoints) and session.log in RETURN_DIR; the carried run goes on from the parts on another "machine"."""
    back, out = tmp_path / "back", tmp_path / "out"
    env = {**os.environ, "WORK_DIR": str(out), "EXTRA": _TINY, "RETURN_DIR": str(back), "CALL_S": "300",
           "FLAT_ITERS": "1", "OUT": str(tmp_path / "not_this")}  # fmt: skip
    call = [
        "bash", str(RUNNER.parent / "device_call.sh"), "train_flat", "carry_out",
    ]  # fmt: skip
    no_return = {k: v for k, v in env.items() if k != "RETURN_DIR"}
    refused = subprocess.run(call, cwd=RUNNER.parents[1], env=no_return, capture_output=True, text=True)
    assert refused.returncode != 0 and "set RETURN_DIR to the folder the results of the call go to" in refused.stderr
    result = subprocess.run(call, cwd=RUNNER.parents[1], env=env, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert sorted(p.name for p in back.iterdir()) == ["carry.tar.part00", "logs.tar.gz", "session.log"]
    with tarfile.open(back / "logs.tar.gz") as tar:
        names = tar.getnames()
    assert "./side_carry_out.log" in names and not [n for n in names if n.endswith(".pt")]
    assert "== train a1_flat (1 iterations)" in (back / "session.log").read_text()
    assert (out / "runs" / "a1_flat").is_dir() and not (tmp_path / "not_this").exists()  # WORK_DIR, not OUT
    # a fresh machine: only the returned parts
    again = _runner(tmp_path / "next", "train_flat", FLAT_ITERS="2", CARRY_IN=str(back))
    assert again.returncode == 0, again.stdout + again.stderr
    (run,) = (tmp_path / "next" / "out" / "runs" / "a1_flat").iterdir()
    assert (run / "model_2.pt").exists()


def test_a_device_call_compiles_an_unpacked_bundles_bytecode_once(tmp_path):
    """COMPILE_BYTECODE=DIR: the .pyc files pip would have written at install, before any phase; once per machine."""
    site = tmp_path / "site" / "pkg"
    site.mkdir(parents=True)
    (site / "__init__.py").write_text("VALUE = 1\n")
    env = {**os.environ, "WORK_DIR": str(tmp_path / "out"), "RETURN_DIR": str(tmp_path / "back"),
           "COMPILE_BYTECODE": str(tmp_path / "site")}  # fmt: skip
    call = ["bash", str(RUNNER.parent / "device_call.sh"), ""]
    first = subprocess.run(call, cwd=RUNNER.parents[1], env=env, capture_output=True, text=True)
    assert first.returncode == 0, first.stdout + first.stderr
    assert f"bytecode of {tmp_path / 'site'} compiled" in first.stdout
    assert list((site / "__pycache__").glob("__init__.*.pyc"))
    second = subprocess.run(call, cwd=RUNNER.parents[1], env=env, capture_output=True, text=True)
    assert second.returncode == 0 and "bytecode" not in second.stdout


@pytest.mark.slow
def test_runner_compares_variants_side_by_side_and_summarizes_each(tmp_path):
    tiny_rough = "terrain.num_rows=2 terrain.num_cols=5 terrain.border_size=2.0 terrain.level_range=[0,1]"
    result = _runner(
        tmp_path,
        "diagnose",
        DIAG_ROBOT="a1",
        DIAG_ITERS="1",
        DIAG_PARALLEL="2",
        DIAG_SEEDS="3",  # not the default 0: the phase takes the seeds it is given
        DIAG_VARIANTS="no_push=env.domain_rand.push_robots=false",
        EXTRA=f"{_TINY} terrain.max_init_level=1 {tiny_rough}",
    )
    assert result.returncode == 0, result.stdout + result.stderr
    runs = tmp_path / "out" / "runs" / "diagnose"
    assert sorted(p.name for p in runs.iterdir()) == ["baseline_seed3", "no_push_seed3"]
    log = (tmp_path / "out" / "session.log").read_text()
    assert "== diagnose: baseline_seed3 ()" in log
    assert "== diagnose: no_push_seed3 (env.domain_rand.push_robots=false)" in log
    assert log.count("terrain level per type at the end:") == 2


@pytest.mark.slow
def test_runner_carries_a_comparison_to_another_machine_and_goes_on_there(tmp_path):
    """carry_out packs each run's newest checkpoint and metrics; CARRY_IN unpacks them under a fresh $OUT, where
    the same phase resumes each run instead of starting it again."""
    tiny_rough = "terrain.num_rows=2 terrain.num_cols=5 terrain.border_size=2.0 terrain.level_range=[0,1]"
    common = dict(
        DIAG_ROBOT="a1",
        DIAG_BASELINE="",
        DIAG_VARIANTS="no_push=env.domain_rand.push_robots=false",
        EXTRA=f"{_TINY} terrain.max_init_level=1 {tiny_rough}",
    )
    first = _runner(tmp_path, "diagnose carry_out", DIAG_ITERS="1", **common)
    assert first.returncode == 0, first.stdout + first.stderr
    parts = sorted((tmp_path / "out").glob("carry.tar.part*"))
    assert [p.name for p in parts] == ["carry.tar.part00"]

    carried = tmp_path / "carried"  # what the next session brings along: the parts alone
    carried.mkdir()
    shutil.copy(parts[0], carried)
    second = _runner(
        tmp_path, "diagnose", DIAG_ITERS="2", OUT=str(tmp_path / "elsewhere"), CARRY_IN=str(carried), **common
    )
    assert second.returncode == 0, second.stdout + second.stderr
    run = tmp_path / "elsewhere" / "runs" / "diagnose" / "no_push_seed0"
    assert sorted(p.name for p in run.glob("model_*.pt")) == ["model_1.pt", "model_2.pt"]
    assert [json.loads(line)["iteration"] for line in (run / "metrics.jsonl").read_text().splitlines()] == [0, 1]
    assert f"start no_push_seed0 resume={run}" in (tmp_path / "elsewhere" / "session.log").read_text()

    # the same machine's next call with CARRY_IN still set: the older carried files do not replace the newer ones
    again = _runner(tmp_path, "carry_out", OUT=str(tmp_path / "elsewhere"), CARRY_IN=str(carried))
    assert again.returncode == 0, again.stdout + again.stderr
    assert [json.loads(line)["iteration"] for line in (run / "metrics.jsonl").read_text().splitlines()] == [0, 1]


def test_carry_out_leaves_the_warm_runs_and_the_skipped_groups_checkpoints_behind_but_keeps_their_metrics(tmp_path):
    """A lent machine returns 64 MiB at most: the warm phase's throwaway runs and the groups of CARRY_SKIP carry their
    metrics only; every other run its newest checkpoint as well."""
    runs = tmp_path / "out" / "runs"
    for group, name in (
        ("warm", "anymal_c_flat"),
        ("ablate_timeout", "exact_seed0"),
        ("ablate_timeout_flat", "none_seed0"),
    ):
        run = runs / group / name
        run.mkdir(parents=True)
        for iteration in (5, 10):
            (run / f"model_{iteration}.pt").write_bytes(b"x")
        (run / "metrics.jsonl").write_text('{"iteration": 0}\n')
    result = _runner(tmp_path, "carry_out", CARRY_SKIP="ablate_timeout_flat")
    assert result.returncode == 0, result.stdout + result.stderr
    listing = subprocess.run(
        ["tar", "-tf", str(tmp_path / "out" / "carry.tar.part00")], capture_output=True, text=True, check=True
    ).stdout.split()
    assert sorted(listing) == [
        "runs/ablate_timeout/exact_seed0/metrics.jsonl",
        "runs/ablate_timeout/exact_seed0/model_10.pt",
        "runs/ablate_timeout_flat/none_seed0/metrics.jsonl",
        "runs/warm/anymal_c_flat/metrics.jsonl",
    ]


def test_runner_bench_flat_adds_the_variants_at_the_large_sizes_too(tmp_path):
    """FLAT_VARIANTS: rows beside legacy at 4096 and beside the default at BENCH_ENVS; a stand-in `python`
    records the benchmark's arguments."""
    path = _stand_in_python(tmp_path)
    for variants in ("", "bf16=algo.update.autocast=bf16"):
        out = tmp_path / ("with" if variants else "without")
        result = _runner(tmp_path, "bench_flat", PATH=path, OUT=str(out), FLAT_VARIANTS=variants, BENCH_ENVS="16384")
        assert result.returncode == 0, result.stdout + result.stderr
        small, large = (out / "calls.txt").read_text().splitlines()
        assert "--num-envs 4096" in small and "--variant legacy=" in small and "--num-envs 16384" in large
        assert ("--variant bf16=algo.update.autocast=bf16" in small) == bool(variants)
        assert ("--variant bf16=algo.update.autocast=bf16" in large) == bool(variants)
        assert "legacy" not in large


def test_runner_diagnose_leaves_the_baseline_out_when_asked(tmp_path):
    """DIAG_BASELINE= (set, empty) runs the given factors alone, for a second command of the diagnosis; a
    stand-in `python` records each training's arguments instead of training."""
    path = _stand_in_python(tmp_path)
    variants = "fine=terrain.horizontal_scale=0.05;no_push=env.domain_rand.push_robots=false"
    for baseline in ({}, {"DIAG_BASELINE": ""}):
        out = tmp_path / ("without" if baseline else "with")
        result = _runner(tmp_path, "diagnose", PATH=path, OUT=str(out), DIAG_VARIANTS=variants, **baseline)
        assert result.returncode == 0, result.stdout + result.stderr
        trainings = [c for c in (out / "calls.txt").read_text().splitlines() if c.startswith("-m leggedrl.train")]
        names = sorted(re.search(r"runs/diagnose/(\S+)", c).group(1) for c in trainings)  # run side by side
        assert names == (
            ["fine_seed0", "no_push_seed0"] if baseline else ["baseline_seed0", "fine_seed0", "no_push_seed0"]
        )


def test_runner_ablate_rand_runs_the_arms_it_is_given_and_bench_rand_sets_the_full_set_beside_the_default(tmp_path):
    """RAND_ARMS="full" trains the full randomization set alone (against a paper-set run measured before); the
    benchmark phase puts the same overrides beside the default. A stand-in `python` records the calls."""
    path = _stand_in_python(tmp_path)
    for arms, expected in ((None, ["full_seed0", "paper_seed0"]), ("full", ["full_seed0"])):
        out = tmp_path / (arms or "both")
        extra = {"RAND_ARMS": arms} if arms else {}
        result = _runner(tmp_path, "ablate_rand bench_rand", PATH=path, OUT=str(out), **extra)
        assert result.returncode == 0, result.stdout + result.stderr
        calls = (out / "calls.txt").read_text().splitlines()
        trainings = [c for c in calls if c.startswith("-m leggedrl.train")]
        assert sorted(re.search(r"runs/ablate_rand/(\S+)", c).group(1) for c in trainings) == expected
        full = next(c for c in trainings if "full_seed0" in c)
        assert "env.domain_rand.armature_range=[0.0,0.01]" in full and "kp_scale_range=[0.8,1.2]" in full
        (bench,) = [c for c in calls if c.startswith("benchmarks/throughput.py")]
        assert "terrain=rough" in bench and "--variant full_rand=env.domain_rand.com_offset_range" in bench
    wrong = _runner(tmp_path, "ablate_rand", PATH=path, OUT=str(tmp_path / "wrong"), RAND_ARMS="fulll")
    assert wrong.returncode == 2 and "RAND_ARMS takes paper and full, got 'fulll'" in wrong.stdout


def test_runner_ablate_timeout_trains_both_arms_of_every_seed_on_its_terrain_after_warming_the_caches(tmp_path):
    """The time-out ablation (the paper's Fig. 9): exact and none over three seeds, ANYmal C, rough then flat, each
    group followed by its study; the warm phase trains ANYmal C on both terrains first. A stand-in `python`."""
    path = _stand_in_python(tmp_path)
    result = _runner(tmp_path, "warm_anymal_c ablate_timeout ablate_timeout_flat", PATH=path, ABL_ITERS="7")
    assert result.returncode == 0, result.stdout + result.stderr
    calls = (tmp_path / "out" / "calls.txt").read_text().splitlines()
    trainings = [c for c in calls if c.startswith("-m leggedrl.train")]
    warm = [c for c in trainings if "runs/warm/" in c]
    assert len(warm) == 2 and all("robot=anymal_c" in c and "max_iterations=2" in c for c in warm)
    for group, terrain, iterations in (("ablate_timeout", "rough", 7), ("ablate_timeout_flat", "flat", 250)):
        runs = [c for c in trainings if f"runs/{group}/" in c]
        names = sorted(re.search(rf"runs/{group}/(\S+)", c).group(1) for c in runs)
        assert names == [f"{arm}_seed{seed}" for arm in ("exact", "none") for seed in (0, 1, 2)]
        for c in runs:
            arm = re.search(rf"runs/{group}/(\w+)_seed", c).group(1)
            assert f"terrain={terrain} " in c and f"max_iterations={iterations} " in c and "robot=anymal_c" in c
            assert f"algo.value_estimator.timeout_bootstrap={arm}" in c
        assert any(c.startswith(f"scripts/compare_arms.py {tmp_path}/out/runs/{group}") for c in calls)
        assert f"-m leggedrl.studies timeout_ablation {tmp_path}/out/runs/{group} --out" in "\n".join(calls)


def test_runner_rough_seeds_trains_the_default_once_per_seed(tmp_path):
    path = _stand_in_python(tmp_path)
    result = _runner(tmp_path, "rough_seeds", PATH=path, ROUGH_SEEDS="2 3", ROUGH_ITERS="5")
    assert result.returncode == 0, result.stdout + result.stderr
    calls = (tmp_path / "out" / "calls.txt").read_text().splitlines()
    trainings = sorted(c for c in calls if c.startswith("-m leggedrl.train"))
    assert [re.search(r"runs/rough_seeds/(\S+)", c).group(1) for c in trainings] == ["default_seed2", "default_seed3"]
    assert all("robot=a1 terrain=rough" in c and "max_iterations=5 " in c for c in trainings)


def test_runner_resume_check_runs_a_seed_straight_beside_the_same_seed_stopped_and_resumed(tmp_path):
    """The resumed run trains to RC_STOP, then goes on from its checkpoint to RC_ITERS in the same directory; the
    straight one trains to RC_ITERS at once; then the two as arms. A stand-in `python` records the calls."""
    path = _stand_in_python(tmp_path)
    result = _runner(tmp_path, "resume_check", PATH=path, RC_SEEDS="4 5", RC_STOP="3", RC_ITERS="9")
    assert result.returncode == 0, result.stdout + result.stderr
    calls = (tmp_path / "out" / "calls.txt").read_text().splitlines()
    runs = tmp_path / "out" / "runs" / "resume_check"
    for seed in (4, 5):
        straight = [c for c in calls if f"hydra.run.dir={runs}/straight_seed{seed}" in c]
        resumed = [c for c in calls if f"hydra.run.dir={runs}/resumed_seed{seed}" in c]
        assert len(straight) == 1 and "max_iterations=9" in straight[0] and "resume=" not in straight[0]
        assert len(resumed) == 2 and "max_iterations=3" in resumed[0] and "resume=" not in resumed[0]
        assert "max_iterations=9" in resumed[1] and f"resume={runs}/resumed_seed{seed}" in resumed[1]
        assert all(f"seed={seed} " in c and "robot=anymal_c terrain=rough" in c for c in straight + resumed)
    assert any(c.startswith(f"scripts/compare_arms.py {runs}") for c in calls)


@pytest.mark.parametrize(
    "phase, terrain, seeds, iterations",
    [("bf16_flat", "flat", (0, 1), {"FLAT_ITERS": "7"}), ("bf16_rough", "rough", (2, 3), {"ROUGH_ITERS": "7"})],
)
def test_runner_bf16_trains_both_precisions_per_seed_on_its_terrain(tmp_path, phase, terrain, seeds, iterations):
    path = _stand_in_python(tmp_path)
    result = _runner(tmp_path, phase, PATH=path, **iterations)
    assert result.returncode == 0, result.stdout + result.stderr
    calls = (tmp_path / "out" / "calls.txt").read_text().splitlines()
    trainings = {re.search(rf"runs/{phase}/(\S+)", c).group(1): c for c in calls if c.startswith("-m leggedrl.train")}
    assert sorted(trainings) == sorted(f"{arm}_seed{seed}" for arm in ("bf16", "fp32") for seed in seeds)
    assert all(f"robot=a1 terrain={terrain}" in c and "max_iterations=7 " in c for c in trainings.values())
    assert all(("algo.update.autocast=bf16" in c) == name.startswith("bf16") for name, c in trainings.items())


def test_runner_bench_bf16_times_16384_robots_with_the_bf16_update_beside_the_default(tmp_path):
    path = _stand_in_python(tmp_path)
    result = _runner(tmp_path, "bench_bf16", PATH=path)
    assert result.returncode == 0, result.stdout + result.stderr
    calls = (tmp_path / "out" / "calls.txt").read_text().splitlines()
    (bench,) = [c for c in calls if c.startswith("benchmarks/throughput.py")]
    assert "--num-envs 16384" in bench and "--variant bf16=algo.update.autocast=bf16" in bench


def test_runner_parallelism_trains_the_grid_fewest_robots_first_and_skips_whole_runs(tmp_path):
    """Every (batch, robots) pair of the grid on the study's terrain, the fewest robots first; a run with its last
    checkpoint is whole and not started again, one with an earlier checkpoint resumes; then the study. The timing
    phase runs each pair alone for a few updates. A stand-in `python` records the calls."""
    path = _stand_in_python(tmp_path)
    runs = tmp_path / "out" / "runs" / "parallelism"
    (runs / "b49152_n1024").mkdir(parents=True)
    (runs / "b49152_n1024" / "model_9.pt").write_text("")  # whole
    (runs / "b98304_n512").mkdir()
    (runs / "b98304_n512" / "model_4.pt").write_text("")  # to resume
    env = dict(PATH=path, PAR_ENVS="512 1024", PAR_BATCHES="49152 98304", PAR_ITERS="9", PAR_PARALLEL="2")
    result = _runner(tmp_path, "parallelism parallelism_timing", **env, PAR_TIME_ITERS="3")
    assert result.returncode == 0, result.stdout + result.stderr
    calls = (tmp_path / "out" / "calls.txt").read_text().splitlines()
    trainings = [c for c in calls if c.startswith("-m leggedrl.train")]
    study = [c for c in trainings if "runs/parallelism/" in c]
    assert sorted(re.search(r"runs/parallelism/(\S+)", c).group(1) for c in study) == [
        "b49152_n512", "b98304_n1024", "b98304_n512",
    ]  # fmt: skip
    assert all("+sweep=parallelism robot=anymal_c terrain=parallelism_study" in c for c in trainings)
    assert all("max_iterations=9 " in c and "seed=1 " in c for c in study)
    (resumed,) = [c for c in study if "b98304_n512" in c]
    assert f"resume={runs}/b98304_n512" in resumed and "num_envs=512 study.batch_size=98304" in resumed
    timing = [re.search(r"runs/parallelism_timing/(\S+)", c).group(1) for c in trainings if "_timing/" in c]
    assert timing == ["b49152_n512", "b98304_n512", "b49152_n1024", "b98304_n1024"]  # alone, one after another
    assert all("max_iterations=3 " in c for c in trainings if "_timing/" in c)
    studies = [c for c in calls if c.startswith("-m leggedrl.studies parallelism")]
    assert len(studies) == 2 and f"{runs} --out" in studies[0]


def test_runner_times_the_heightfield_ccd_modules_at_o2_in_a_cold_start_and_in_commands_of_their_own(tmp_path):
    """COLD_O2=1 adds a rough cold start with the CCD modules at -O2; bench_ccd_level runs the rough benchmark once per
    level, since one process compiles a module at one level. A stand-in `python` records the calls."""
    path = _stand_in_python(tmp_path)
    result = _runner(tmp_path, "cold_start bench_ccd_level", PATH=path, COLD_TERRAINS="rough", COLD_O2="1")
    assert result.returncode == 0, result.stdout + result.stderr
    calls = (tmp_path / "out" / "calls.txt").read_text().splitlines()
    cold = [c for c in calls if c.startswith("-m leggedrl.train")]
    assert [("hfield_ccd_optimization_level=2" in c, "runs/cold_rough" in c) for c in cold] == [(False, True)] * 1 + [
        (True, True)
    ]
    benches = [c for c in calls if c.startswith("benchmarks/throughput.py")]
    assert len(benches) == 2 and all("terrain=rough" in c and "--variant" not in c for c in benches)
    assert "hfield_ccd_optimization_level=null" in benches[0] and "hfield_ccd_optimization_level=2" in benches[1]


def test_runner_cold_start_hands_what_it_compiled_to_the_caches_of_the_later_phases(tmp_path, monkeypatch):
    """A stand-in `python` "compiles" into the empty caches the phase gives it; afterwards Warp's modules are in
    WARP_CACHE_PATH (or, unset, in the folder Warp names as its default) and the driver's cache is copied where none
    existed, never merged into one that does."""
    path = _stand_in_python(
        tmp_path,
        "#!/bin/sh\n"
        'if [ "$1" = "-c" ]; then echo "$DEFAULT_WARP_BASE"; exit 0; fi\n'  # the default-folder query
        'mkdir -p "$WARP_CACHE_PATH/1.19.0" "$CUDA_CACHE_PATH" && touch "$WARP_CACHE_PATH/1.19.0/wp_sensor"\n'
        'touch "$CUDA_CACHE_PATH/index"\n'
        'echo "first iteration done 1.0 s after the start"\n',
    )
    warp, driver = tmp_path / "warp", tmp_path / "nv" / "ComputeCache"
    result = _runner(
        tmp_path, "cold_start", PATH=path, COLD_TERRAINS="rough", WARP_CACHE_PATH=str(warp), CUDA_CACHE_PATH=str(driver)
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert (warp / "1.19.0" / "wp_sensor").exists() and (driver / "index").exists()
    assert "first iteration done" in (tmp_path / "out" / "session.log").read_text()

    default_warp, kept = tmp_path / "default_warp", tmp_path / "kept"  # an existing driver cache stays as it is
    kept.mkdir()
    monkeypatch.delenv("WARP_CACHE_PATH", raising=False)
    result = _runner(
        tmp_path,
        "cold_start",
        PATH=path,
        OUT=str(tmp_path / "out2"),
        COLD_TERRAINS="flat",
        DEFAULT_WARP_BASE=str(default_warp),
        CUDA_CACHE_PATH=str(kept),
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert (default_warp / "1.19.0" / "wp_sensor").exists() and list(kept.iterdir()) == []


def test_runner_names_an_unknown_phase(tmp_path):
    result = _runner(tmp_path, "no_such_phase")
    assert result.returncode == 2 and "unknown phase 'no_such_phase'" in result.stdout


def test_runner_logs_the_signal_masks_its_commands_inherit(tmp_path):
    """What a box's SIGTERM meets: the first line of session.log, with a SIGTERM blocked by the runner's caller."""
    import signal

    def block() -> None:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})

    env = {**os.environ, "OUT": str(tmp_path / "out")}
    call = ["bash", str(RUNNER), "carry_out"]
    result = subprocess.run(call, cwd=RUNNER.parents[1], env=env, preexec_fn=block, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    first = (tmp_path / "out" / "session.log").read_text().splitlines()[0]
    masks = re.fullmatch(r"signal masks a command inherits: SigBlk: ([0-9a-f]{16}) SigIgn: ([0-9a-f]{16}) ?", first)
    assert masks, first
    assert int(masks[1], 16) & 1 << (signal.SIGTERM - 1)  # the blocked SIGTERM is shown


def test_torque_saturation_counts_requests_beyond_the_limit_per_level_and_joint_group():
    saturation = load_script(SCRIPT.with_name("torque_saturation.py"))
    groups = saturation.joint_groups(["LF_HAA", "LF_HFE", "RF_HAA", "RF_HFE"], ["HAA", "HFE", "KFE"])
    assert groups == {"HAA": [0, 2], "HFE": [1, 3]}  # a key no joint matches is left out
    levels = torch.tensor([0, 0, 1])  # two robots on level 0, one on level 1
    counter = saturation.SaturationCounter(levels, 2, torch.full((4,), 80.0))
    every, first_only = torch.tensor([True, True, True]), torch.tensor([True, False, False])
    counter.add(torch.tensor([[90.0, 10.0, -85.0, 0.0], [0.0] * 4, [0.0, -120.0, 0.0, 79.0]]), every)
    counter.add(torch.tensor([[95.0, 0.0, 0.0, 0.0], [0.0] * 4, [0.0, 100.0, 0.0, 0.0]]), first_only)
    rows = counter.table(groups)
    # level 0: 3 samples; HAA over its 2 joints: (2 + 1 beyond of 3 samples) / 2 joints -> (2/3 + 1/3) / 2 = 0.5
    assert rows[2] == "| 0 | 3 | 0.500 | 95 | 0.000 | 10 |"
    assert rows[3] == "| 1 | 1 | 0.000 | 0 | 0.500 | 120 |"  # the fallen robot's 100 N m is not counted


def test_fall_contacts_reads_the_pitch_nose_up_and_finds_a_leg_strike_within_its_window():
    fall_contacts = _fall_contacts_module()
    half = math.radians(10.0) / 2  # 10 deg about +y (MuJoCo's right-handed frame: the nose goes down)
    quats = torch.tensor([[math.cos(half), 0.0, math.sin(half), 0.0], [1.0, 0.0, 0.0, 0.0]])
    torch.testing.assert_close(fall_contacts.nose_up_pitch(quats), torch.tensor([-10.0, 0.0]))

    strikes = fall_contacts.LegStrikes(num_envs=3, window=3)
    forces = torch.zeros(3, 2, 3)
    forces[0, 1, 2] = 5.0  # robot 0's second leg geom carries 5 N
    forces[2, 0, 0] = 0.5  # robot 2's, 0.5 N: below the 1 N threshold
    strikes.add(4, forces, walking=torch.tensor([True, True, True]))
    assert strikes.recent(7).tolist() == [True, False, False]  # 3 steps later: inside the window
    assert strikes.recent(8).tolist() == [False, False, False]
    forces[1, 0, 1] = 2.0
    strikes.add(8, forces, walking=torch.tensor([False, True, True]))  # robot 0 no longer walks: not counted
    assert strikes.last.tolist() == [4, 8, -(10**9)]


def test_compare_traversability_pools_the_student_over_the_teacher_on_the_levels_up_to_the_height(tmp_path):
    compare = load_script(SCRIPT.with_name("compare_traversability.py"))
    head = "terrain,level,difficulty,parameter,value,unit,robots,success_rate,fall_rate,unstable_rate\n"

    def table(name, stairs):  # (height, success) per level, 20 robots each, plus a slope row that is ignored
        rows = [f"stairs_up,{k},{k / 10},step height,{h},m,20,{s},0.0,0.0\n" for k, (h, s) in enumerate(stairs)]
        path = tmp_path / f"{name}.csv"
        path.write_text(head + "slope_up,0,0.0,slope,0.0,deg,20,0.1,0.0,0.0\n" + "".join(rows))
        return path

    teacher = table("teacher", [(0.05, 1.0), (0.10, 0.9), (0.15, 0.5), (0.21, 0.4)])
    student = table("student", [(0.05, 1.0), (0.10, 0.6), (0.15, 0.5), (0.21, 0.0)])
    kept = compare.read_levels(teacher, "stairs_up", 0.15)
    assert sorted(kept) == [0, 1, 2]  # 0.21 m is above the height
    # (1.0 + 0.6 + 0.5) / (1.0 + 0.9 + 0.5) with 20 robots a level
    assert compare.pooled_ratio(kept, compare.read_levels(student, "stairs_up", 0.15)) == pytest.approx(2.1 / 2.4)
    out = subprocess.run(
        [sys.executable, str(SCRIPT.with_name("compare_traversability.py")), str(teacher), str(student)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "| 1 | 0.1 | 0.900 | 0.600 | 0.67 |" in out and "student / teacher = 0.875" in out
    with pytest.raises(SystemExit, match="no rows of terrain 'obstacles'"):
        compare.read_levels(teacher, "obstacles", 0.15)


_TRAINING_STUB = """#!/bin/sh
# a stand-in `python`: records its arguments; a training leaves model_<max_iterations>.pt in its run directory
# (a teacher model_700.pt when STUB_TEACHER_STOPS is set), an evaluation a traversability table
echo "$@" >> "$OUT/calls.txt"
case "$1" in scripts/*) exec {python} "$@";; esac
for a in "$@"; do
  case $a in
    hydra.run.dir=*) dir=${{a#hydra.run.dir=}};;
    max_iterations=*) iters=${{a#max_iterations=}};;
    out=*) out=${{a#out=}};;
    checkpoint=*) checkpoint=${{a#checkpoint=}};;
  esac
done
if [ "$2" = leggedrl.train ]; then
  mkdir -p "$dir"
  case $dir in *teacher*) [ -n "$STUB_TEACHER_STOPS" ] && iters=700;; esac  # its box ended it there
  touch "$dir/model_$iters.pt"
fi
if [ "$2" = leggedrl.evaluate ]; then
  case $checkpoint in *teacher*) s=0.8;; *) s=0.6;; esac
  mkdir -p "$out" && table="$out/traversability.csv"
  echo terrain,level,difficulty,parameter,value,unit,robots,success_rate,fall_rate,unstable_rate > "$table"
  echo "stairs_up,0,0.0,step height,0.05,m,20,1.0,0.0,0.0" >> "$table"
  echo "stairs_up,1,0.1,step height,0.14,m,20,$s,0.0,0.0" >> "$table"
  echo "stairs_up,2,0.2,step height,0.21,m,20,0.0,0.0,0.0" >> "$table"
fi
"""


def test_runner_distill_trains_a_teacher_then_its_student_and_compares_them_on_stairs(tmp_path):
    path = _stand_in_python(tmp_path, _TRAINING_STUB.format(python=sys.executable))
    out = tmp_path / "out"

    first = _runner(tmp_path, "distill", PATH=path, STUB_TEACHER_STOPS="1")  # the teacher's box ends first
    assert first.returncode == 0, first.stdout + first.stderr
    calls = (out / "calls.txt").read_text().splitlines()
    assert not any("+distill=student" in c or "leggedrl.evaluate" in c for c in calls)
    assert not any("leggedrl.export" in c for c in calls)  # a privileged teacher is not exported
    assert "the teacher has not reached iteration 1500 yet" in (out / "session.log").read_text()

    second = _runner(tmp_path, "distill", PATH=path)  # resumes the teacher, then the student and the test
    assert second.returncode == 0, second.stdout + second.stderr
    calls = (out / "calls.txt").read_text().splitlines()
    teacher = next(c for c in calls if "+preset=teacher" in c and "resume=" in c)
    run = re.search(r"resume=(\S+)", teacher).group(1)
    student = next(c for c in calls if "+distill=student" in c)
    assert f"distill.teacher_checkpoint={run}model_1500.pt" in student and "max_iterations=500" in student
    evaluations = [c for c in calls if c.startswith("-m leggedrl.evaluate")]
    assert len(evaluations) == 2
    assert all("terrain=stairs_up traversability.robots_per_tile=20" in c for c in evaluations)
    # levels up to 0.15 m: (1.0 + 0.6) / (1.0 + 0.8)
    assert "student / teacher = 0.889" in (out / "session.log").read_text()


def test_runner_anymal_c_evaluates_the_whole_run_forwards_and_up_the_stairs_backwards(tmp_path):
    """Only a run that reached its last iteration is tested: the paper's test on every type, then stairs up with the
    command reversed (the policies climb better so: docs/results.md 18)."""
    path = _stand_in_python(tmp_path, _TRAINING_STUB.format(python=sys.executable))
    result = _runner(tmp_path, "train_anymal_c", PATH=path, ANYMAL_ITERS="3")
    assert result.returncode == 0, result.stdout + result.stderr
    calls = (tmp_path / "out" / "calls.txt").read_text().splitlines()
    evaluations = [c for c in calls if c.startswith("-m leggedrl.evaluate")]
    assert len(evaluations) == 2 and all("model_3.pt" in c and "robots_per_tile=20" in c for c in evaluations)
    assert "terrain=rough" in evaluations[0] and "forward_command" not in evaluations[0]
    assert "terrain=stairs_up" in evaluations[1] and "traversability.forward_command=-0.75" in evaluations[1]


def test_fall_contacts_runs_the_policy_with_its_base_colliding_whatever_the_default():
    """The script reads the base's contact points; on a heightfield the default (base_contact=auto) would take the
    A1's base out of the collision, leaving no contact to read."""
    import mujoco

    from leggedrl.envs.terrain.render import load_preset
    from leggedrl.tools.policy import load_any

    fall_contacts = _fall_contacts_module()
    policy = load_any(None, "a1_rough", torch.device("cpu"), privileged=True)
    tiny = {**load_preset("stairs_up"), "num_rows": 2, "num_cols": 1, "border_size": 2.0}
    env = fall_contacts.colliding_env(policy, tiny, 1, torch.device("cpu"))
    model = env.sim.mj_model
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "base")
    assert env.info.touch_geoms == () and env.info.termination_sensor_adr.size == 1
    assert model.geom_contype[base] != 0 or model.geom_conaffinity[base] != 0


def test_compare_arms_takes_every_figure_at_the_iterations_all_runs_reached(tmp_path):
    """Runs stopped at different iterations are compared at the last one all reached, each as its mean over the
    window up to there, then mean ± std over the seeds; the reference arm `paper` comes first."""
    ends = {"paper_seed0": 12, "paper_seed1": 10, "privileged_seed0": 11, "privileged_seed1": 14}
    for name, end in ends.items():
        offset = 1.0 if name.startswith("privileged") else 0.0
        seed = int(name[-1])
        (tmp_path / name).mkdir()
        with (tmp_path / name / "metrics.jsonl").open("w") as f:
            for i in range(end + 1):
                record = {"iteration": i, "Curriculum/terrain_levels": i + offset + seed,
                          "Curriculum/terrain_levels/stairs_up": 2.0 * seed,
                          "Episode_Reward/tracking_lin_vel": 0.5, "Train/mean_reward": 4.0 + offset,
                          "Loss/value_function": 0.01 * (1 + seed)}  # fmt: skip
                f.write(json.dumps(record) + "\n")
    (tmp_path / "notes").mkdir()  # not a run: ignored
    script = SCRIPT.with_name("compare_arms.py")
    out = subprocess.run([sys.executable, str(script), str(tmp_path), "--every", "4", "--window", "3"],
                         capture_output=True, text=True, check=True).stdout  # fmt: skip
    assert "every run has reached iteration 10" in out
    # level at 10 over iterations 8..10: seed 0 -> 9, seed 1 -> 10 (paper); +1 each (privileged)
    assert "| 10 | 9.50 ± 0.71 (9.00-10.00) | 10.50 ± 0.71 (10.00-11.00) |" in out
    assert "| 4 | 3.50 ± 0.71 (3.00-4.00) |" in out and "| 8 |" in out and "| 12 |" not in out
    assert "| stairs_up | 1.00 ± 1.41 (0.00-2.00) |" in out
    assert "privileged - paper at 10: terrain level 1.00" in out and "mean reward 1.00 (+25.0 %)" in out
    # the time-out ablation's second measure: the critic loss, seed 0 at 0.01 and seed 1 at 0.02 in both arms
    assert "| critic loss at iteration |" in out and "| 10 | 0.0150 ± 0.0071 (0.0100-0.0200) |" in out

    empty = tmp_path / "empty_seed0"
    empty.mkdir()
    (empty / "metrics.jsonl").write_text("")
    refused = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True, text=True)
    assert refused.returncode != 0 and f"{empty}/metrics.jsonl: no iteration logged" in refused.stderr


def test_compare_arms_marks_the_windows_of_a_resumes_staggered_first_episodes(tmp_path):
    """A resume's first episodes time out early with their sums cut short: an iteration whose window holds more than
    10 % of them in any run is marked; a run that logged no such count (older code) is taken as whole."""
    for name in ("paper_seed0", "privileged_seed0", "privileged_seed1"):
        (tmp_path / name).mkdir()
        with (tmp_path / name / "metrics.jsonl").open("w") as f:
            for i in range(13):
                record = {"iteration": i, "Curriculum/terrain_levels": 1.0, "Episode_Reward/tracking_lin_vel": 0.5,
                          "Train/mean_reward": 4.0}  # fmt: skip
                if name != "privileged_seed1":  # the older run
                    resumed = name == "paper_seed0" and i in (7, 8)  # resumed at 7
                    record.update(
                        {"Train/finished_episodes": 10.0, "Train/staggered_episodes": 8.0 if resumed else 0.5}
                    )
                f.write(json.dumps(record) + "\n")
    script = SCRIPT.with_name("compare_arms.py")
    out = subprocess.run([sys.executable, str(script), str(tmp_path), "--every", "4", "--window", "3"],
                         capture_output=True, text=True, check=True).stdout  # fmt: skip
    # windows 2..4 and 10..12 hold 5 % staggered episodes; 6..8 holds 17 of 30
    assert "| 4 | 1.00 | 1.00 ± 0.00" in out and "| 12 | 1.00 |" in out
    assert out.count("| 8 † |") == 4  # in each of the four tables (level, tracking, reward, critic loss)
    assert "† more than 10% of a run's episodes ending in the window began with a staggered step counter" in out


def test_a_test_failure_is_written_down_as_it_happens_when_asked(tmp_path):
    """TEST_FAILURES_FILE: the failing test's id and message reach the file while pytest runs (the runner's GPU
    suite can be stopped by its box before pytest's summary); passing tests add nothing."""
    suite = tmp_path / "suite"  # not named tests/: the repository test would take its paths for ours
    suite.mkdir()
    shutil.copy(RUNNER.parents[1] / "tests" / "conftest.py", suite / "conftest.py")
    (suite / "test_two.py").write_text(
        "def test_passes():\n    pass\n\n\ndef test_fails():\n    assert 1 == 2, 'off by one'\n"
    )
    failures = tmp_path / "failures.log"
    env = subprocess_env(TEST_FAILURES_FILE=str(failures))
    result = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(suite)],
                            cwd=tmp_path, env=env, capture_output=True, text=True)  # fmt: skip
    assert result.returncode == 1, result.stdout + result.stderr
    text = failures.read_text()
    assert "FAILED suite/test_two.py::test_fails (call)" in text and "off by one" in text and "test_passes" not in text


@pytest.mark.parametrize(
    ("variant", "named"),
    [
        ("mjwarp=env.physics.hfield_side_contacts=mjwarp", "{'default': 'drop', 'mjwarp': 'mjwarp'}"),
        ("o2=env.physics.hfield_ccd_optimization_level=2", "{'default': 'None', 'o2': '2'}"),
    ],
)
def test_the_throughput_benchmark_refuses_variants_that_mix_what_one_process_compiles_once(variant, named):
    """One process runs one heightfield contact mode (leggedrl/envs/hfield_contacts.py) and one compiler level per
    module (leggedrl/envs/precompile.py): a mixed table would time one of them twice."""
    out = subprocess.run(
        [sys.executable, "benchmarks/throughput.py", "--num-envs", "4", "device=cpu", "--variant", variant],
        capture_output=True,
        text=True,
        env=subprocess_env(),
        cwd=Path(__file__).resolve().parents[1],
    )
    assert out.returncode == 2
    assert named in out.stderr and "command of its own" in out.stderr


def test_bf16_error_measures_the_ratio_and_value_rounding_of_bfloat16_against_fp32(cfg, env):
    """scripts/bf16_error.py: every sample's |ratio - 1| and value difference under bfloat16 autocast; nonzero (the
    networks did run in bfloat16), and small against the clip range for freshly initialized networks."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from leggedrl.runtime.build import make_training_graph

    bf16_error = load_script(RUNNER.parent / "bf16_error.py")
    graph = make_training_graph(cfg, env, torch.device("cpu"))
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):  # sampled, as the script's and the collector's
        batch = env.rollout(3, graph.actor, break_when_any_done=False).reshape(-1)
    errors = bf16_error.precision_error(graph.actor, graph.critic, batch)
    assert errors["ratio_error"].shape == (env.num_envs * 3,) == errors["value_error"].shape
    assert torch.isfinite(errors["ratio_error"]).all() and torch.isfinite(errors["value_error"]).all()
    assert errors["ratio_error"].max() > 0 and errors["value_error"].max() > 0  # bfloat16 rounds
    assert errors["ratio_error"].max() < 0.05 and errors["value_error"].max() < 0.05
