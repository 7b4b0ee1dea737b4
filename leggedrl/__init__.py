"""leggedrl: massively parallel legged-robot RL on MuJoCo Warp + TorchRL."""

__version__ = "0.1.0"

from pathlib import Path

# The Hydra configs (train, play, export, ...), beside the package in the repository. An absolute path:
# the tools' entry points run their Hydra main from another module than the one that defines it.
CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")
