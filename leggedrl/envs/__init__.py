"""Environments: MuJoCo Warp simulation wrapped as TorchRL envs (no learning code here)."""

from leggedrl.envs.legged_env import LeggedEnv

__all__ = ["LeggedEnv"]
