"""leggedrl: massively parallel legged-robot RL on MuJoCo Warp + TorchRL."""

__version__ = "0.1.0"
