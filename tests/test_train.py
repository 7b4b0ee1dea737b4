"""A two-iteration training run on the CPU writes checkpoints and W&B (offline) files; resume continues,
and resumes that cannot fit (another robot, another observation layout, a corrupt file) say so."""

from __future__ import annotations

import json
import logging
import os
import re

import pytest
import torch
from conftest import compose_cfg, subprocess_env

from leggedrl.runtime import checkpoint as ckpt
from leggedrl.runtime.build import make_env, make_training_graph
from leggedrl.runtime.stop_signal import EXIT_PREEMPTED
from leggedrl.train import restore, train

TINY = ("device=cpu", "num_envs=4", "num_steps_per_env=4", "algo.update.num_minibatches=2", "algo.update.num_epochs=2")


@pytest.mark.slow
def test_two_iterations_write_checkpoints_then_resume_continues(tmp_path, monkeypatch, caplog):
    monkeypatch.setenv("WANDB_MODE", "offline")
    run = tmp_path / "run"
    metrics = train(compose_cfg(*TINY, "max_iterations=2", "save_interval=1", "logger=wandb"), run)
    assert (run / "model_1.pt").exists() and (run / "model_2.pt").exists()
    assert list(run.glob("wandb/offline-run-*")), "W&B offline run files"
    assert metrics["Perf/total_fps"] > 0 and "Loss/surrogate" in metrics and "Policy/mean_noise_std" in metrics
    assert {f"Episode_Termination/{r}" for r in ("base_contact", "time_out", "unstable")} <= set(metrics)
    lines = (run / "metrics.jsonl").read_text().splitlines()
    assert len(lines) == 2 and json.loads(lines[1])["iteration"] == 1

    state = ckpt.load(run / "model_2.pt")
    assert state["iteration"] == 2
    assert {"actor", "critic", "optimizer", "lr_scheduler", "rng", "config", "ground"} <= set(state)
    saved_lr = state["optimizer"]["param_groups"][0]["lr"]

    # restoring gives the saved parameters and learning rate, not the configured initial one
    cfg = compose_cfg(*TINY, "max_iterations=3", "logger=none", f"resume={run}")
    env = make_env(cfg, torch.device("cpu"))
    graph = make_training_graph(cfg, env, torch.device("cpu"))
    assert restore(ckpt.load(cfg.resume), graph, env) == 2
    assert graph.optimizer.param_groups[0]["lr"] == saved_lr
    for k, v in state["actor"].items():
        assert torch.equal(graph.actor.state_dict()[k], v)

    resumed = tmp_path / "resumed"
    with caplog.at_level(logging.INFO, logger="leggedrl"):
        train(cfg, resumed)
    assert f"resuming from {run / 'model_2.pt'} (iteration 2)" in caplog.text  # which file was loaded
    # the start-up's milestones, in order, each with its seconds since the start (where a cold start's time goes)
    milestones = re.findall(
        r"start-up: (imports and config done|env built \(with its buffer probe\)|training graph, collector and "
        r"logger built) ([\d.]+) s after the start",
        caplog.text,
    )
    assert [m[0] for m in milestones] == [
        "imports and config done",
        "env built (with its buffer probe)",
        "training graph, collector and logger built",
    ]
    assert [float(m[1]) for m in milestones] == sorted(float(m[1]) for m in milestones)
    assert sorted(p.name for p in resumed.glob("model_*.pt")) == ["model_3.pt"]
    assert ckpt.load(resumed)["iteration"] == 3


def test_checkpoint_write_is_atomic(tmp_path, monkeypatch):
    target = tmp_path / "model_1.pt"
    ckpt.save_atomic({"iteration": 1}, target)

    def broken_save(obj, f):
        f.write(b"partial")
        raise OSError("disk full")

    monkeypatch.setattr(torch, "save", broken_save)
    with pytest.raises(OSError):
        ckpt.save_atomic({"iteration": 2}, target)
    monkeypatch.undo()
    assert ckpt.load(target)["iteration"] == 1  # the old checkpoint survived intact
    assert [p.name for p in tmp_path.iterdir()] == ["model_1.pt"]  # no temp file left behind


def test_resolve_checkpoint_picks_the_newest_of_a_run_dir(tmp_path):
    for i in (1, 10, 2):
        ckpt.save_atomic({"iteration": i}, tmp_path / f"model_{i}.pt")
    assert ckpt.resolve_checkpoint(tmp_path).name == "model_10.pt"
    with pytest.raises(FileNotFoundError):
        ckpt.resolve_checkpoint(tmp_path / "missing.pt")


@pytest.mark.slow
# torchrl's Collector must not find transforms missing (conf/algo/collector/torchrl.yaml says why)
@pytest.mark.filterwarnings("error:The env passed to Collector is missing transforms:FutureWarning")
@pytest.mark.parametrize("variant", ["algo/collector=torchrl", "sync_free_reset=true"])
def test_one_iteration_with_the_other_collection_paths(tmp_path, variant):
    metrics = train(compose_cfg(*TINY, "max_iterations=1", "logger=none", variant), tmp_path)
    assert metrics["Perf/collection_fps"] > 0 and (tmp_path / "model_1.pt").exists()


@pytest.mark.slow
def test_sigterm_finishes_the_iteration_writes_a_checkpoint_and_stops(tmp_path, monkeypatch):
    """What a scheduler's (or `timeout`'s) SIGTERM does to a run: nothing since the last save is lost."""
    import os
    import signal

    from leggedrl.runtime.run_logger import RunLogger

    append = RunLogger.append_jsonl

    def append_then_signal(self, iteration, metrics):
        append(self, iteration, metrics)
        if iteration == 0:
            os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(RunLogger, "append_jsonl", append_then_signal)
    run = tmp_path / "run"
    with pytest.raises(SystemExit) as stopped:
        train(compose_cfg(*TINY, "max_iterations=50", "save_interval=100", "logger=none"), run)
    assert stopped.value.code == EXIT_PREEMPTED == 75  # "try again later": the job script resumes it
    assert sorted(p.name for p in run.glob("model_*.pt")) == ["model_1.pt"]
    assert len((run / "metrics.jsonl").read_text().splitlines()) == 1
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handler is removed afterwards


@pytest.mark.parametrize(("first", "second"), [("SIGINT", "SIGINT"), ("SIGTERM", "SIGTERM"), ("SIGTERM", "SIGINT")])
def test_a_first_signal_asks_to_stop_and_a_second_stops_at_once(first, second):
    import os
    import signal

    from leggedrl.runtime.stop_signal import StopSignal

    with StopSignal() as stop:
        assert not stop.requested(torch.device("cpu"))
        os.kill(os.getpid(), getattr(signal, first))
        assert stop.requested(torch.device("cpu"))
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), getattr(signal, second))
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handlers are put back


def test_a_signal_blocked_by_the_parent_still_asks_to_stop():
    """A process inherits its parent's signal mask: with SIGTERM blocked there, a handler alone would never run
    and `timeout`'s SIGKILL would follow. The loop's context unblocks it, and blocks it again afterwards."""
    import os
    import signal

    from leggedrl.runtime.stop_signal import StopSignal

    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
    try:
        with StopSignal() as stop:
            os.kill(os.getpid(), signal.SIGTERM)
            assert stop.requested(torch.device("cpu"))
        assert signal.SIGTERM in signal.pthread_sigmask(signal.SIG_BLOCK, set())  # the parent's mask is back
    finally:  # a SIGTERM still pending (the context failed to unblock it) is dropped, not delivered to pytest
        previous = signal.signal(signal.SIGTERM, signal.SIG_IGN)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})
        signal.signal(signal.SIGTERM, previous)


def test_a_time_limit_asks_to_stop_without_a_signal():
    import time

    from leggedrl.runtime.stop_signal import StopSignal

    cpu = torch.device("cpu")
    with StopSignal(3600.0) as stop:
        assert not stop.requested(cpu)
    with StopSignal(10.0, since=time.perf_counter() - 11.0) as stop:  # a run started 11 s ago, limited to 10 s
        assert stop.requested(cpu) and stop.requested(cpu)  # and it stays requested


@pytest.mark.slow
def test_a_run_past_its_time_limit_stops_with_a_checkpoint(tmp_path, caplog):
    """time_limit_s counts from the process's start (long past in a test process): the first iteration ends,
    writes its checkpoint and the run exits 75, as on SIGTERM."""
    run = tmp_path / "run"
    with pytest.raises(SystemExit) as stopped:
        train(compose_cfg(*TINY, "max_iterations=50", "save_interval=100", "logger=none", "time_limit_s=0.001"), run)
    assert stopped.value.code == EXIT_PREEMPTED
    assert sorted(p.name for p in run.glob("model_*.pt")) == ["model_1.pt"]
    assert "time_limit_s=0.001 reached: stopping after this iteration's checkpoint" in caplog.text


@pytest.mark.slow
def test_cuda_graph_update_trains_and_its_checkpoint_resumes_eagerly(tmp_path):
    """algo/update=cuda_graph (eager on the CPU): the LR is a device tensor while training, a float
    in the checkpoint, so the run resumes under the default update."""
    run = tmp_path / "run"
    metrics = train(compose_cfg(*TINY, "max_iterations=2", "logger=none", "algo/update=cuda_graph"), run)
    assert isinstance(metrics["Policy/learning_rate"], float)
    state = ckpt.load(run / "model_2.pt")
    assert isinstance(state["optimizer"]["param_groups"][0]["lr"], float)
    resumed = tmp_path / "resumed"
    train(compose_cfg(*TINY, "max_iterations=3", "logger=none", f"resume={run}"), resumed)
    assert ckpt.load(resumed)["iteration"] == 3


def test_a_checkpoint_from_another_kind_of_device_resumes_with_fresh_random_streams(tmp_path, caplog):
    """A GPU run's checkpoint on a CPU (or the reverse): its generators' states do not fit this run's (a CUDA
    generator's is 16 bytes), so those streams start afresh from the seed, said once each; the networks, the
    optimizer and the iteration resume. Before, the resume failed as a network mismatch."""
    run = tmp_path / "run"
    train(compose_cfg(*TINY, "max_iterations=1", "logger=none"), run)
    state = ckpt.load(run / "model_1.pt")
    cuda_like = {**state, "update_generator": torch.zeros(16, dtype=torch.uint8),
                 "env_generator": torch.zeros(16, dtype=torch.uint8)}  # fmt: skip
    cfg = compose_cfg(*TINY, "logger=none")
    env = make_env(cfg, torch.device("cpu"))
    graph = make_training_graph(cfg, env, torch.device("cpu"))
    seeded = graph.update.generator.get_state()
    with caplog.at_level(logging.WARNING):
        assert restore(cuda_like, graph, env) == 1
    assert caplog.text.count("was saved on another kind of device (16 bytes; this run's cpu generator") == 2
    assert torch.equal(graph.update.generator.get_state(), seeded)
    for name, value in graph.actor.state_dict().items():
        torch.testing.assert_close(value, state["actor"][name])


def test_sweep_subdirs_are_plain_paths_that_resume_accepts(tmp_path):
    """A multirun job's folder has no `=` or `,` (nor `/`, `[`): it can be passed back to resume= as is."""
    from conftest import CONF
    from hydra import compose, initialize_config_dir

    overrides = ["num_envs=64", "seed=2", "device=cpu", "logger=none", "algo/collector=torchrl",
                 "algo.actor.hidden_dims=[64,32]"]  # fmt: skip
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        hydra_cfg = compose("train", overrides=overrides, return_hydra_config=True).hydra
    hydra_cfg.job.num = 3
    subdir = hydra_cfg.sweep.subdir
    assert subdir == "3_algo.actor.hidden_dims-_64_32___algo.collector-torchrl__num_envs-64__seed-2"
    assert not set(subdir) & set("=,/[]'\" ")  # device and logger are left out of the name
    run = tmp_path / "multirun" / "2026-12-17_10-00-00" / subdir
    ckpt.save_atomic({"iteration": 1}, run / "model_1.pt")
    cfg = compose_cfg(f"resume={run}")  # no quoting needed
    assert ckpt.find_resume(cfg.resume, tmp_path, cfg.run_name) == run


def test_a_sweep_subdir_of_many_overrides_stays_under_the_file_name_limit():
    """A multirun with a long command line: the job folder's name is cut (Linux refuses names over 255 bytes)
    and ends in a hash of the whole text, so that two long command lines differing at the end stay apart."""
    from conftest import CONF, TEST_BUFFERS
    from hydra import compose, initialize_config_dir

    common = [*TEST_BUFFERS, "env.episode_length_s=0.1",
              "algo.update.num_minibatches=1", "algo.update.num_epochs=1", "num_steps_per_env=4",
              "max_iterations=2", "algo.value_estimator.timeout_bootstrap=exact", "num_envs=2",
              "+sweep=timeout_ablation", "terrain.max_init_level=1"]  # fmt: skip
    subdirs = []
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        for seed in (1, 2):
            hydra_cfg = compose("train", overrides=[*common, f"seed={seed}"], return_hydra_config=True).hydra
            hydra_cfg.job.num = 11
            subdirs.append(hydra_cfg.sweep.subdir)
    assert all(len(s.encode()) <= 255 for s in subdirs), [len(s) for s in subdirs]
    assert subdirs[0] != subdirs[1] and subdirs[0].startswith("11_+sweep-timeout_ablation__algo.update")
    assert not set(subdirs[0]) & set("=,/[]'\" ")


@pytest.mark.slow
def test_a_missing_resume_path_fails_before_anything_is_built_and_leaves_no_run_dir(tmp_path):
    """The command line: exit status 1, the path named, no env built, no run directory left behind."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    env = subprocess_env()
    missing = tmp_path / "no_such_run"
    result = subprocess.run(
        [sys.executable, "-m", "leggedrl.train", f"resume={missing}", f"log_root={tmp_path / 'logs'}", "device=cpu"],
        cwd=root, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 1
    assert f"resume={missing}: no such checkpoint file or run directory" in result.stderr
    assert "removed its directory" in result.stderr
    assert not (tmp_path / "logs" / "a1_flat").exists(), "no run directory is left"


def test_exit_at_once_skips_the_teardown_after_flushing_the_logs_and_streams(tmp_path):
    """exit_at_once: the exit code given, no atexit handler run (the interpreter's teardown skipped), and what was
    logged or printed into buffers still written."""
    import subprocess
    import sys

    log_file = tmp_path / "run.log"
    code = f"""
import atexit, logging, logging.handlers, sys
from leggedrl.train import exit_at_once
atexit.register(lambda: print("teardown ran"))
# a handler that holds its records until flushed: only logging's shutdown in exit_at_once writes them
handler = logging.handlers.MemoryHandler(100, target=logging.FileHandler({str(log_file)!r}, delay=True))
logging.getLogger().addHandler(handler)
logging.getLogger().warning("last record")
sys.stdout = open(1, "w", closefd=False)  # a buffered stdout no log handler flushes: only exit_at_once does
print("buffered output", end="")
exit_at_once(3)
"""
    env = {k: v for k, v in subprocess_env().items() if k != "PYTHONUNBUFFERED"}  # stdout buffered, as in a pipe
    result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode == 3, result.stderr[-2000:]
    assert result.stdout == "buffered output"  # flushed, and no "teardown ran"
    assert log_file.read_text() == "last record\n"


@pytest.mark.slow
def test_the_command_exits_without_the_interpreters_teardown_having_written_everything(tmp_path):
    """`python -m leggedrl.train` leaves through os._exit once the run has closed (exit_at_once): exit status 0,
    and nothing it writes is lost to the skipped teardown: the last checkpoint, every metrics line, the W&B
    offline files and train.log to its last record, and what it printed."""
    import subprocess
    import sys
    from pathlib import Path

    run = tmp_path / "run"
    args = [*TINY, "max_iterations=2", "logger=wandb", f"hydra.run.dir={run}"]
    result = subprocess.run(
        [sys.executable, "-m", "leggedrl.train", *args], cwd=Path(__file__).resolve().parents[1],
        env=subprocess_env(WANDB_MODE="offline"), capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    assert (run / "model_2.pt").exists()
    assert len((run / "metrics.jsonl").read_text().splitlines()) == 2
    assert list(run.glob("wandb/offline-run-*/run-*.wandb")), "W&B offline run files"
    assert re.search(r"shut down in [\d.]+ s, [\d.]+ s after the start\n$", (run / "train.log").read_text())
    assert "Learning iteration 2/2" in result.stdout + result.stderr


def test_only_a_run_directory_holding_nothing_but_the_runs_own_files_is_removed(tmp_path):
    from leggedrl.train import remove_if_unused

    run = tmp_path / "a1_flat" / "2026-12-17_10-00-00"
    (run / ".hydra").mkdir(parents=True)
    (run / "train.log").write_text("")
    (run / "a1_flat").mkdir()  # a CSV / TensorBoard logger's directory
    assert remove_if_unused(run, "a1_flat") and not (tmp_path / "a1_flat").exists()
    for kept in ("model_1.pt", "metrics.jsonl", "notes.txt"):  # a checkpoint, metrics, a file of the user's
        (run / ".hydra").mkdir(parents=True, exist_ok=True)
        (run / kept).write_text("")
        assert not remove_if_unused(run, "a1_flat") and (run / kept).exists()
        (run / kept).unlink()


@pytest.mark.slow
def test_a_sigterm_run_exits_75_and_its_train_log_holds_what_it_printed(tmp_path):
    """The command line under a scheduler's SIGTERM: a checkpoint, exit status 75, everything in train.log."""
    import signal

    from conftest import train_until_logged

    run = tmp_path / "run"
    args = [*TINY, "max_iterations=1000", "save_interval=1000", "logger=csv"]
    proc = train_until_logged(run, args, "Learning iteration 1/1000")
    log = run / "train.log"
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode == EXIT_PREEMPTED, out
    (written,) = run.glob("model_*.pt")
    text = log.read_text()
    assert "SIGTERM received" in text and f"stopped on request: {written} written" in text
    assert "Mean action noise std" in text  # the per-iteration summary is in the log file too
    assert (run / "a1_flat" / "scalars" / "Perf" / "total_fps.csv").exists()  # logger=csv


@pytest.mark.slow
@pytest.mark.parametrize("actor", ["algo.policy.recurrent=gru", "+preset=teacher"])
def test_training_videos_run_a_recurrent_actor_and_a_teacher(tmp_path, actor):
    """The video's policy is the run's: a recurrent one with its state, a teacher on its privileged entry (a
    failure there only warns and turns videos off, so a missing clip is the failure)."""
    pytest.importorskip("imageio.v3", reason="videos need imageio + imageio-ffmpeg")
    cfg = compose_cfg(*TINY, "max_iterations=1", "logger=none", "video_interval=1", "video.steps=3", actor)
    train(cfg, tmp_path / "run")
    assert [c.name for c in (tmp_path / "run" / "videos").glob("*.mp4")] == ["iteration_00001.mp4"]


@pytest.mark.slow
def test_training_videos_film_their_own_world_and_leave_training_as_it_was(tmp_path):
    """video_interval=1: a clip per iteration in <run>/videos/, filmed in a separate one-world env, so the
    training itself (losses, rewards) is identical to a run without videos."""
    imageio = pytest.importorskip("imageio.v3", reason="videos need imageio + imageio-ffmpeg")
    common = (*TINY, "max_iterations=2", "logger=csv", "video.steps=3", "video.width=96", "video.height=64")
    plain = train(compose_cfg(*common), tmp_path / "plain")
    filmed = train(compose_cfg(*common, "video_interval=1"), tmp_path / "filmed")
    clips = sorted((tmp_path / "filmed" / "videos").glob("*.mp4"))
    assert [c.name for c in clips] == ["iteration_00001.mp4", "iteration_00002.mp4"]
    assert imageio.imread(clips[0]).shape == (4, 64, 96, 3)  # the start frame + one per step
    assert not (tmp_path / "plain" / "videos").exists()
    for key in ("Loss/surrogate", "Loss/value_function", "Train/mean_reward"):
        if key in plain:
            assert filmed[key] == plain[key], key


def test_the_curriculum_pictures_are_drawn_off_the_training_thread_and_none_is_lost(tmp_path, monkeypatch):
    """Every interval's pair of PNGs is there when train returns (the last iteration's too), drawn by the worker
    thread; a picture that fails to draw fails the run instead of vanishing."""
    import threading

    from conftest import TINY_ROUGH

    from leggedrl.envs.terrain import render  # the worker imports its drawing functions from here when it draws

    drawn_on = set()
    real = render.render_terrain

    def recording(*args, **kwargs):
        drawn_on.add(threading.current_thread().name)
        return real(*args, **kwargs)

    monkeypatch.setattr(render, "render_terrain", recording)
    cfg = compose_cfg(*TINY, *TINY_ROUGH, "max_iterations=3", "logger=none", "curriculum_image_interval=2")
    train(cfg, tmp_path / "run")
    pictures = sorted(p.name for p in (tmp_path / "run" / "curriculum").iterdir())
    assert pictures == ["levels_00002.png", "levels_00003.png", "robots_00002.png", "robots_00003.png"]
    assert len(drawn_on) == 1 and next(iter(drawn_on)).startswith("curriculum_pictures")

    def failing(*args, **kwargs):
        raise RuntimeError("no room left on the device")

    monkeypatch.setattr(render, "render_terrain", failing)
    with pytest.raises(RuntimeError, match="no room left on the device"):  # drawn only at the end: close raises
        train(
            compose_cfg(*TINY, *TINY_ROUGH, "max_iterations=2", "logger=none", "curriculum_image_interval=2"),
            tmp_path / "x",
        )


def test_a_training_subprocess_keeps_the_callers_python_path(monkeypatch):
    """The GPU host's dependencies are on PYTHONPATH only: a child training that lost it could not import them."""
    monkeypatch.setenv("PYTHONPATH", "/tmp/site")
    from pathlib import Path

    root = str(Path(__file__).resolve().parents[1])
    assert subprocess_env()["PYTHONPATH"].split(os.pathsep) == [root, "/tmp/site"]
