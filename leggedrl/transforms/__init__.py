"""Reusable TorchRL transforms (they know TorchRL, not MuJoCo, and work on any TorchRL env)."""

from leggedrl.transforms.dropout import ObservationDropout
from leggedrl.transforms.history import ObservationHistory
from leggedrl.transforms.noise import UniformObservationNoise

__all__ = ["ObservationDropout", "ObservationHistory", "UniformObservationNoise"]
