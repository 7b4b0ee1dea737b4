"""Checkpoints: everything needed to resume a run exactly, written atomically.

A checkpoint is written to a temporary file in the same directory and renamed over the target
(`os.replace` is atomic on POSIX), so a crash mid-write never leaves a truncated checkpoint.
"""

from __future__ import annotations

import os
import random
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import torch


def rng_state() -> dict[str, Any]:
    state = {"python": random.getstate(), "numpy": np.random.get_state(), "torch": torch.get_rng_state()}
    if torch.cuda.is_available():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def set_rng_state(state: dict[str, Any]) -> None:
    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


def save_atomic(obj: Any, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(obj, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def resolve_checkpoint(path: str | Path) -> Path:
    """A checkpoint file, or the newest `model_*.pt` of a run directory."""
    path = Path(path)
    if path.is_dir():
        found = sorted(path.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))
        if not found:
            raise FileNotFoundError(f"no model_*.pt checkpoint in {path}")
        return found[-1]
    if not path.exists():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    return path


def load(path: str | Path, map_location=None) -> dict[str, Any]:
    return torch.load(resolve_checkpoint(path), map_location=map_location, weights_only=False)
