"""Rollout collectors with TorchRL's `Collector` contract (iterate for [num_envs, time] batches)."""

from leggedrl.collectors.graphed import GraphedCollector
from leggedrl.collectors.lean import LeanCollector

__all__ = ["GraphedCollector", "LeanCollector"]
