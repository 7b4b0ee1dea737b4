"""A checkpoint of a freshly initialised actor, written by train.py's own `save` (same structure)."""

from __future__ import annotations

from pathlib import Path

import torch
from conftest import compose_cfg

from leggedrl.runtime.build import make_env, make_training_graph
from leggedrl.train import save


def write_fresh_checkpoint(directory: Path, *overrides: str) -> Path:
    """model_0.pt of an untrained run composed with `overrides` (1 world on the CPU)."""
    cfg = compose_cfg("device=cpu", "num_envs=1", "logger=none", *overrides)
    env = make_env(cfg, torch.device("cpu"), noise=False)
    graph = make_training_graph(cfg, env, torch.device("cpu"))
    path = Path(directory) / "model_0.pt"
    save(path, graph, env, cfg, 0)
    return path
