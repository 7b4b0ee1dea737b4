"""A two-iteration training run on the CPU writes checkpoints and W&B (offline) files; resume continues."""

from __future__ import annotations

import json

import pytest
import torch
from conftest import compose_cfg

from leggedrl.runtime import checkpoint as ckpt
from leggedrl.runtime.build import make_env, make_training_graph
from leggedrl.train import restore, train

TINY = ("device=cpu", "num_envs=4", "num_steps_per_env=4", "algo.update.num_minibatches=2", "algo.update.num_epochs=2")


@pytest.mark.slow
def test_two_iterations_write_checkpoints_then_resume_continues(tmp_path, monkeypatch):
    monkeypatch.setenv("WANDB_MODE", "offline")
    run = tmp_path / "run"
    metrics = train(compose_cfg(*TINY, "max_iterations=2", "save_interval=1", "logger.mode=offline"), run)
    assert (run / "model_1.pt").exists() and (run / "model_2.pt").exists()
    assert list(run.glob("wandb/offline-run-*")), "W&B offline run files"
    assert metrics["perf/total_fps"] > 0 and "loss/surrogate" in metrics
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
    train(cfg, resumed)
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
@pytest.mark.parametrize("variant", ["algo/collector=torchrl", "sync_free_reset=true"])
def test_one_iteration_with_the_other_collection_paths(tmp_path, variant):
    metrics = train(compose_cfg(*TINY, "max_iterations=1", "logger=none", variant), tmp_path)
    assert metrics["perf/collection_fps"] > 0 and (tmp_path / "model_1.pt").exists()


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
    train(compose_cfg(*TINY, "max_iterations=50", "save_interval=100", "logger=none"), run)
    assert sorted(p.name for p in run.glob("model_*.pt")) == ["model_1.pt"]
    assert len((run / "metrics.jsonl").read_text().splitlines()) == 1
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handler is removed afterwards


def test_stop_signal_flag_and_second_sigint():
    import os
    import signal

    from leggedrl.runtime.stop_signal import StopSignal

    with StopSignal() as stop:
        assert not stop.requested(torch.device("cpu"))
        os.kill(os.getpid(), signal.SIGINT)
        assert stop.requested(torch.device("cpu"))
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)


@pytest.mark.slow
def test_cuda_graph_update_trains_and_its_checkpoint_resumes_eagerly(tmp_path):
    """algo/update=cuda_graph (eager on the CPU): the LR is a device tensor while training, a float
    in the checkpoint, so the run resumes under the default update."""
    run = tmp_path / "run"
    metrics = train(compose_cfg(*TINY, "max_iterations=2", "logger=none", "algo/update=cuda_graph"), run)
    assert isinstance(metrics["policy/learning_rate"], float)
    state = ckpt.load(run / "model_2.pt")
    assert isinstance(state["optimizer"]["param_groups"][0]["lr"], float)
    resumed = tmp_path / "resumed"
    train(compose_cfg(*TINY, "max_iterations=3", "logger=none", f"resume={run}"), resumed)
    assert ckpt.load(resumed)["iteration"] == 3
