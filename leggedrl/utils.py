"""Small helpers shared by the entry points."""

from __future__ import annotations

import random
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
