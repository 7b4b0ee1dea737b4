"""Pretrained policies shipped with the package: one folder `<robot>_<terrain>/` per trained robot, each
holding `policy.onnx` (the network) and `policy.yaml` (its deployment contract, docs/deployment.md).

`python -m leggedrl.play policy=a1_rough` (or evaluate, sim2sim) runs one without training. This module only
finds them; loading is leggedrl.tools.policy.load_exported.
"""

from __future__ import annotations

from pathlib import Path

POLICIES_DIR = Path(__file__).parent
FILES = ("policy.onnx", "policy.yaml")


def shipped() -> list[str]:
    """Names of the shipped policies (folders holding both policy.onnx and policy.yaml), sorted."""
    return sorted(p.name for p in POLICIES_DIR.iterdir() if p.is_dir() and all((p / f).is_file() for f in FILES))


def path_of(name: str) -> Path:
    """The folder of the shipped policy `name` (e.g. "a1_rough")."""
    folder = POLICIES_DIR / str(name)
    if str(name) not in shipped():
        raise ValueError(f"no shipped policy named {name!r}; the package ships {shipped()}")
    return folder
