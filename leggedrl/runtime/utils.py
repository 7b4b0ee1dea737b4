"""Small helpers shared by the entry points."""

from __future__ import annotations

import random
import time
import warnings

import numpy as np
import torch

DEVICES = ("auto", "cuda", "cpu")


def resolve_device(name: str) -> torch.device:
    """`auto`: CUDA when present, else CPU with a warning; `cuda` without CUDA is an error."""
    base = str(name).split(":")[0]
    if base not in DEVICES:
        raise ValueError(f"device={name!r} is not one of {DEVICES} (optionally cuda:N)")
    if base == "auto":
        if torch.cuda.is_available():
            return torch.device("cuda", torch.cuda.current_device())
        warnings.warn("device=auto: no CUDA device found, running on the CPU (slow)", stacklevel=2)
        return torch.device("cpu")
    if base == "cuda" and not torch.cuda.is_available():
        raise RuntimeError(f"device={name!r} was requested but CUDA is not available; use device=cpu or auto")
    return torch.device(name)


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def synchronize(device: torch.device) -> None:
    """Wait for the device's queued work (CUDA runs asynchronously; timings need this)."""
    if device.type == "cuda":
        torch.cuda.synchronize(device)


# The project's CUDA graphs (the sim's step, leggedrl/envs/sim.py; the CUDA-graph PPO update) run eagerly
# on their first call and capture on the second: only the calls after those two may be timed.
GRAPH_WARMUP_CALLS = 2


def synchronized_now(device: torch.device) -> float:
    """perf_counter once the device has finished its queued work (timing a phase of an iteration)."""
    synchronize(device)
    return time.perf_counter()


def seconds_per_call(fn, reps: int, device: torch.device, warmup: int = GRAPH_WARMUP_CALLS) -> float:
    """Mean wall time of `fn()` over `reps` calls after `warmup` untimed ones (kernel compiles, graph
    captures), the device's queue drained before and after."""
    for _ in range(warmup):
        fn()
    synchronize(device)
    start = time.perf_counter()
    for _ in range(reps):
        fn()
    synchronize(device)
    return (time.perf_counter() - start) / reps
