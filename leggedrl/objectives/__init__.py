"""Learning objectives: PPO loss, time-out-aware advantages, the PPO update (TorchRL, no MuJoCo)."""

from leggedrl.objectives.graphed_update import GraphedPPOUpdate, kl_adaptive_lr_
from leggedrl.objectives.ppo import RslClipPPOLoss, gaussian_kl
from leggedrl.objectives.update import PPOUpdate
from leggedrl.objectives.value import TIMEOUT_MODES, TimeoutAwareGAE

__all__ = [
    "TIMEOUT_MODES",
    "GraphedPPOUpdate",
    "PPOUpdate",
    "RslClipPPOLoss",
    "TimeoutAwareGAE",
    "gaussian_kl",
    "kl_adaptive_lr_",
]
