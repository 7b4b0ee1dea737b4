"""How a robot's joints are driven, as chosen by `robot.actuator` (a `_target_` in conf/robot/*.yaml).

A drive answers two questions for the env: does MuJoCo run PD servos with the robot's gains
(`torque_controlled = False`), or do the servos become torque motors fed by a torch model every
substep; and which torch model (`make`, given the scene's joints, gains and torque limits). Old configs
(runs made before the `_target_` form) said `actuator: pd | lstm` with `actuator_net: FILE`; `resolve_drive`
still reads them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from leggedrl.envs.actuators.models import DCMotorActuator, LSTMActuator, load_lstm_actuator

ACTUATORS_DIR = Path(__file__).resolve().parent  # shipped actuator nets live beside this file


@dataclass(frozen=True)
class PDServos:
    """legged_gym's PD with torque clipping, run by MuJoCo position servos at every substep."""

    name = "pd"
    torque_controlled = False

    def make(self, num_envs: int, num_joints: int, device: torch.device, scene: Any = None) -> None:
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

    def make(self, num_envs: int, num_joints: int, device: torch.device, scene: Any = None) -> LSTMActuator:
        if not self.path.exists():
            shipped = sorted(p.name for p in ACTUATORS_DIR.glob("*.pt"))
            raise ValueError(f"robot.actuator.file={self.file!r} not found; shipped nets: {shipped}")
        return load_lstm_actuator(num_envs, num_joints, self.path, device)


JointValues = float | Mapping[str, float]  # one value for every joint, or by substring of the joint name


@dataclass(frozen=True)
class DCMotor:
    """Isaac Lab's DC motor: the robot's PD gains, the torque limited by a linear torque-speed curve.

    Every substep, `tau = clip(kp * (q* - q) - kd * qdot, tau_min(qdot), tau_max(qdot))` with
    `tau_max = clip(saturation_torque * (1 - qdot / velocity_limit), 0, torque_limit)` and
    `tau_min = clip(saturation_torque * (-1 - qdot / velocity_limit), -torque_limit, 0)`.
    `saturation_torque` [N m] (stall torque), `velocity_limit` [rad/s] (no-load speed) and `torque_limit`
    [N m] (default: each joint's MJCF actuatorfrcrange) are a number or a mapping matched by substring of
    the joint name, like `robot.stiffness`.
    """

    saturation_torque: Any = None  # JointValues; Any because Hydra passes a DictConfig
    velocity_limit: Any = None
    torque_limit: Any = None
    name = "dc_motor"
    torque_controlled = True

    def make(self, num_envs: int, num_joints: int, device: torch.device, scene: Any = None) -> DCMotorActuator:
        """The motors of `scene` (a `leggedrl.envs.scene.SceneInfo`: joint names, kp, kd, torque limits)."""
        if scene is None:
            raise ValueError("DCMotor.make needs the scene (joint names, gains and torque limits)")
        joints = scene.joint_names
        if len(joints) != num_joints:
            raise ValueError(f"DCMotor: the scene has {len(joints)} joints, asked for {num_joints}")
        limit = scene.torque_limits
        if self.torque_limit is not None:
            limit = _per_joint(self.torque_limit, joints, "torque_limit")
        motor = DCMotorActuator(
            kp=torch.as_tensor(scene.kp, dtype=torch.float32),
            kd=torch.as_tensor(scene.kd, dtype=torch.float32),
            saturation_torque=_per_joint(self.saturation_torque, joints, "saturation_torque"),
            velocity_limit=_per_joint(self.velocity_limit, joints, "velocity_limit"),
            torque_limit=torch.as_tensor(limit, dtype=torch.float32),
            num_envs=num_envs,
        )
        return motor.to(device)


def _per_joint(value: Any, joints: list[str], field: str) -> list[float]:
    """A number for every joint, or the first key of a mapping that is a substring of each joint's name."""
    if value is None:
        raise ValueError(f"robot.actuator.{field} is required for leggedrl.envs.actuators.DCMotor")
    if not isinstance(value, Mapping):
        return [float(value)] * len(joints)
    out = []
    for joint in joints:
        match = [float(v) for k, v in value.items() if k in joint]
        if not match:
            raise ValueError(f"robot.actuator.{field}: no key matches joint {joint!r}; keys are {list(value)}")
        out.append(match[0])
    return out


DRIVES = (PDServos, LSTMNet, DCMotor)
LEGACY_DRIVES = ("pd", "lstm")


def resolve_drive(robot: Mapping[str, Any]) -> PDServos | LSTMNet | DCMotor:
    """The drive of a robot config: an instantiated `robot.actuator`, its `_target_` node, or an old
    `pd | lstm` string (with `robot.actuator_net`). No `actuator` key: PD servos."""
    actuator = robot.get("actuator", "pd")
    if isinstance(actuator, DRIVES):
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
        f"leggedrl.envs.actuators.PDServos, LSTMNet or DCMotor (old strings: {LEGACY_DRIVES})"
    )
