"""How a robot's joints are driven, as chosen by `robot.actuator` (a `_target_` in conf/robot/*.yaml).

A drive answers two questions for the env: does MuJoCo run PD servos with the robot's gains
(`torque_controlled = False`), or do the servos become torque motors fed by a torch model every
substep; and which torch model (`make`). Old configs (runs made before the `_target_` form) said
`actuator: pd | lstm` with `actuator_net: FILE`; `resolve_drive` still reads them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from leggedrl.envs.actuators.models import LSTMActuator, load_lstm_actuator

ACTUATORS_DIR = Path(__file__).resolve().parent  # shipped actuator nets live beside this file


@dataclass(frozen=True)
class PDServos:
    """legged_gym's PD with torque clipping, run by MuJoCo position servos at every substep."""

    name = "pd"
    torque_controlled = False

    def make(self, num_envs: int, num_joints: int, device: torch.device) -> None:
        return None  # the physics evaluates the PD law itself


@dataclass(frozen=True)
class LSTMNet:
    """legged_gym's actuator network: torque = net(target - q, qdot) at every substep.

    `file`: an actuator-net file written by `ActuatorNet.save`, relative to leggedrl/envs/actuators/
    (the shipped `anymal_sea_lstm.pt`) or absolute.
    """

    file: str = "anymal_sea_lstm.pt"
    name = "lstm"
    torque_controlled = True

    @property
    def path(self) -> Path:
        return ACTUATORS_DIR / self.file  # an absolute `file` replaces the folder

    def make(self, num_envs: int, num_joints: int, device: torch.device) -> LSTMActuator:
        if not self.path.exists():
            shipped = sorted(p.name for p in ACTUATORS_DIR.glob("*.pt"))
            raise ValueError(f"robot.actuator.file={self.file!r} not found; shipped nets: {shipped}")
        return load_lstm_actuator(num_envs, num_joints, self.path, device)


LEGACY_DRIVES = ("pd", "lstm")


def resolve_drive(robot: Mapping[str, Any]) -> PDServos | LSTMNet:
    """The drive of a robot config: an instantiated `robot.actuator`, its `_target_` node, or an old
    `pd | lstm` string (with `robot.actuator_net`). No `actuator` key: PD servos."""
    actuator = robot.get("actuator", "pd")
    if isinstance(actuator, (PDServos, LSTMNet)):
        return actuator
    if isinstance(actuator, Mapping):
        from hydra.utils import instantiate

        return instantiate(actuator)
    if actuator == "pd":
        return PDServos()
    if actuator == "lstm":
        return LSTMNet(robot.get("actuator_net", LSTMNet.file))
    raise ValueError(
        f"robot.actuator={actuator!r} is not a drive: use a node with _target_ "
        f"leggedrl.envs.actuators.PDServos or leggedrl.envs.actuators.LSTMNet (old strings: {LEGACY_DRIVES})"
    )
