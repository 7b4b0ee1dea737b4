"""Pluggable joint actuator models: an ideal PD drive, a DC motor (PD within a torque-speed envelope) and
an LSTM actuator network.

All models share one interface (:class:`Actuator`): ``torque(pos_error, joint_vel)`` maps
tensors of shape ``[num_envs, num_joints]`` to joint torques of the same shape, and
``reset(mask)`` clears internal state for the worlds selected by a boolean ``[num_envs]``
mask. Everything is batched torch code with fixed tensor addresses and no host syncs, so a
step can be captured in a CUDA graph.

The LSTM network has the shape of legged_gym's ANYmal ``anydrive_v3_lstm.pt``
(docs/parity.md section 8): input ``[position error, joint velocity]``
scaled by ``[2.0, 0.25]``, a 2-layer LSTM with hidden size 8, ``Linear(8, 1)`` and an output
scale of 20 N m. The original weights are not public; the net shipped in
``anymal_sea_lstm.pt`` (beside this module) was fitted on a simulated series-elastic actuator
(see :mod:`leggedrl.envs.actuators.sea_data` and :mod:`leggedrl.envs.actuators.fit`).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import torch
from torch import Tensor, nn

LSTMState = tuple[Tensor, Tensor]

SHIPPED_ANYMAL_NET = Path(__file__).resolve().parent / "anymal_sea_lstm.pt"
"""Path of the LSTM actuator net fitted on the simulated ANYdrive-like SEA."""

_FILE_FORMAT = "leggedrl.ActuatorNet"
_FILE_VERSION = 1


class ActuatorNet(nn.Module):
    """legged_gym's ANYmal actuator network: scaled inputs -> LSTM -> Linear -> scaled torque.

    Args:
        in_scale: per-input multipliers for ``[position error, joint velocity]``.
        hidden_size: LSTM hidden width (legged_gym: 8).
        num_layers: stacked LSTM layers (legged_gym: 2).
        out_scale: torque multiplier in N m applied to the linear head's output (legged_gym: 20).
    """

    def __init__(
        self,
        in_scale: tuple[float, float] = (2.0, 0.25),
        hidden_size: int = 8,
        num_layers: int = 2,
        out_scale: float = 20.0,
    ) -> None:
        super().__init__()
        self.hidden_size = int(hidden_size)
        self.num_layers = int(num_layers)
        self.register_buffer("in_scale", torch.tensor(in_scale, dtype=torch.float32).view(1, 1, 2))
        self.register_buffer("out_scale", torch.tensor(float(out_scale), dtype=torch.float32))
        self.lstm = nn.LSTM(2, self.hidden_size, self.num_layers, batch_first=True)
        self.head = nn.Linear(self.hidden_size, 1)

    def hparams(self) -> dict[str, Any]:
        """Constructor arguments that rebuild this architecture (stored next to the weights)."""
        return {
            "in_scale": tuple(float(v) for v in self.in_scale.flatten().tolist()),
            "hidden_size": self.hidden_size,
            "num_layers": self.num_layers,
            "out_scale": float(self.out_scale.item()),
        }

    def zero_state(self, batch: int, device: torch.device | str | None = None) -> LSTMState:
        """Zero (hidden, cell) state for ``batch`` actuators, shape ``(layers, batch, hidden)``."""
        device = self.in_scale.device if device is None else device
        shape = (self.num_layers, batch, self.hidden_size)
        return torch.zeros(shape, device=device), torch.zeros(shape, device=device)

    def forward(self, x: Tensor, state: LSTMState | None = None) -> tuple[Tensor, LSTMState]:
        """Map inputs ``x[B, T, 2]`` (pos error, joint vel) to torques ``[B, T]`` in N m.

        ``state`` is the (hidden, cell) pair from the previous call, or None for zeros.
        """
        features, new_state = self.lstm(x * self.in_scale, state)
        return self.head(features).squeeze(-1) * self.out_scale, new_state

    def save(self, path: str | os.PathLike, meta: dict[str, Any] | None = None) -> None:
        """Write weights + hyper-parameters (+ optional plain-data ``meta``) atomically.

        The file is a ``torch.save``-d dict of plain data and tensors, loadable with
        ``weights_only=True``. It is written to a temp file in the same folder, then renamed,
        so readers never see a half-written net.
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        state_dict = {k: v.detach().cpu().clone() for k, v in self.state_dict().items()}
        payload = {
            "format": _FILE_FORMAT,
            "version": _FILE_VERSION,
            "hparams": self.hparams(),
            "state_dict": state_dict,
            "meta": dict(meta or {}),
        }
        fd, tmp_name = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as handle:
                torch.save(payload, handle)
            os.chmod(tmp_name, 0o644)  # mkstemp makes 0600; ship a normally readable file
            os.replace(tmp_name, path)
        except BaseException:
            Path(tmp_name).unlink(missing_ok=True)
            raise

    @classmethod
    def load(cls, path: str | os.PathLike, map_location: str | torch.device = "cpu") -> ActuatorNet:
        """Rebuild a net written by :meth:`save`; its ``meta`` dict lands in ``net.meta``."""
        payload = torch.load(Path(path), map_location=map_location, weights_only=True)
        if payload.get("format") != _FILE_FORMAT:
            raise ValueError(f"{path}: not an {_FILE_FORMAT} file (format={payload.get('format')!r})")
        hp = payload["hparams"]
        net = cls(tuple(hp["in_scale"]), hp["hidden_size"], hp["num_layers"], hp["out_scale"])
        net.load_state_dict(payload["state_dict"])
        net.meta = dict(payload.get("meta", {}))
        return net.to(map_location)


def _as_joint_tensor(value: Tensor | float | list[float], num_joints: int, name: str) -> Tensor:
    """Turn a scalar or per-joint sequence into a float32 tensor of shape ``[num_joints]``."""
    tensor = torch.as_tensor(value, dtype=torch.float32).flatten()
    if tensor.numel() == 1:
        tensor = tensor.expand(num_joints).clone()
    if tensor.numel() != num_joints:
        raise ValueError(f"{name}: expected 1 or {num_joints} values, got {tensor.numel()}")
    return tensor


class Actuator(nn.Module):
    """Interface of a batched joint actuator model for ``num_envs`` worlds x ``num_joints``.

    Subclasses implement :meth:`torque`; stateful ones also override :meth:`reset`.
    Internal state lives in registered buffers so ``.to(device)`` moves it.
    """

    def __init__(self, num_envs: int, num_joints: int) -> None:
        super().__init__()
        self.num_envs = int(num_envs)
        self.num_joints = int(num_joints)

    def torque(self, pos_error: Tensor, joint_vel: Tensor) -> Tensor:
        """Joint torques ``[N, J]`` from target-minus-current position and joint velocity."""
        raise NotImplementedError

    def reset(self, mask: Tensor) -> None:
        """Clear internal state of the worlds where ``mask[N]`` is True (stateless: no-op)."""
        del mask

    def forward(self, pos_error: Tensor, joint_vel: Tensor) -> Tensor:
        """Alias of :meth:`torque` so the model can be called like any module."""
        return self.torque(pos_error, joint_vel)


class PDActuator(Actuator):
    """Ideal PD drive: ``tau = clip(kp * e - kd * qdot, -limit, limit)`` (stateless).

    In the simulator PD normally runs as MuJoCo position servos; this class exists for
    parity tests between actuator models and for torque-controlled setups.
    """

    def __init__(
        self,
        kp: Tensor | float | list[float],
        kd: Tensor | float | list[float],
        torque_limit: Tensor | float | list[float],
        num_envs: int = 1,
    ) -> None:
        num_joints = torch.as_tensor(kp).numel()
        super().__init__(num_envs, num_joints)
        self.register_buffer("kp", _as_joint_tensor(kp, num_joints, "kp"))
        self.register_buffer("kd", _as_joint_tensor(kd, num_joints, "kd"))
        self.register_buffer("torque_limit", _as_joint_tensor(torque_limit, num_joints, "torque_limit"))

    def torque(self, pos_error: Tensor, joint_vel: Tensor) -> Tensor:
        """PD law with a symmetric per-joint clip."""
        raw = self.kp * pos_error - self.kd * joint_vel
        return torch.clamp(raw, -self.torque_limit, self.torque_limit)


class DCMotorActuator(Actuator):
    """PD with a DC motor's torque-speed envelope (Isaac Lab's ``DCMotor``), stateless.

    ``tau = clip(kp * e - kd * qdot, tau_min(qdot), tau_max(qdot))`` with the linear envelope
    ``tau_max = clip(saturation * (1 - qdot / velocity_limit), 0, limit)`` and
    ``tau_min = clip(saturation * (-1 - qdot / velocity_limit), -limit, 0)``: a motor turning at
    ``velocity_limit`` has no torque left in its direction of motion, and braking against the motion it
    may give up to ``limit``. ``kp``/``kd`` are per world ``[N, J]`` buffers, so gain randomisation can
    write each world's values in place.
    """

    def __init__(
        self,
        kp: Tensor | float | list[float],
        kd: Tensor | float | list[float],
        saturation_torque: Tensor | float | list[float],
        velocity_limit: Tensor | float | list[float],
        torque_limit: Tensor | float | list[float],
        num_envs: int = 1,
    ) -> None:
        num_joints = torch.as_tensor(kp).numel()
        super().__init__(num_envs, num_joints)
        per_world = lambda value, name: _as_joint_tensor(value, num_joints, name).repeat(self.num_envs, 1)  # noqa: E731
        self.register_buffer("kp", per_world(kp, "kp"))
        self.register_buffer("kd", per_world(kd, "kd"))
        self.register_buffer("saturation_torque", _as_joint_tensor(saturation_torque, num_joints, "saturation_torque"))
        self.register_buffer("velocity_limit", _as_joint_tensor(velocity_limit, num_joints, "velocity_limit"))
        self.register_buffer("torque_limit", _as_joint_tensor(torque_limit, num_joints, "torque_limit"))
        for name in ("saturation_torque", "velocity_limit", "torque_limit"):
            values = getattr(self, name)
            if not torch.all(values > 0):
                raise ValueError(f"DCMotor {name} must be > 0 for every joint, got {values.tolist()}")

    def torque_envelope(self, joint_vel: Tensor) -> tuple[Tensor, Tensor]:
        """The least and the greatest torque ``[N, J]`` the motors can give at ``joint_vel``."""
        speed_ratio = joint_vel / self.velocity_limit
        upper = torch.clamp(self.saturation_torque * (1.0 - speed_ratio), min=0.0)
        lower = torch.clamp(self.saturation_torque * (-1.0 - speed_ratio), max=0.0)
        return torch.maximum(lower, -self.torque_limit), torch.minimum(upper, self.torque_limit)

    def torque(self, pos_error: Tensor, joint_vel: Tensor) -> Tensor:
        """The PD torque, limited to the envelope at the current joint velocity."""
        lower, upper = self.torque_envelope(joint_vel)
        return torch.clamp(self.kp * pos_error - self.kd * joint_vel, lower, upper)


class LSTMActuator(Actuator):
    """Runs an :class:`ActuatorNet` on every joint of every world, one step per call.

    The joints are flattened into a batch of ``num_envs * num_joints`` actuators (env-major,
    as legged_gym does) with sequence length 1. The (hidden, cell) buffers have shape
    ``(layers, N*J, hidden)``, are allocated once and overwritten in place with ``copy_``
    each call, so their addresses never change (CUDA-graph friendly). Output is unclipped
    unless ``torque_limit`` is given (legged_gym does not clip the net's torque).
    """

    def __init__(
        self,
        net: ActuatorNet,
        num_envs: int,
        num_joints: int,
        torque_limit: Tensor | float | list[float] | None = None,
    ) -> None:
        super().__init__(num_envs, num_joints)
        self.net = net.eval().requires_grad_(False)
        batch = self.num_envs * self.num_joints
        hidden, cell = net.zero_state(batch, device=net.in_scale.device)
        self.register_buffer("hidden", hidden, persistent=False)
        self.register_buffer("cell", cell, persistent=False)
        limit = None if torque_limit is None else _as_joint_tensor(torque_limit, num_joints, "torque_limit")
        self.register_buffer("torque_limit", limit)

    @torch.no_grad()
    def torque(self, pos_error: Tensor, joint_vel: Tensor) -> Tensor:
        """One LSTM step for all actuators; advances the persistent state in place."""
        x = torch.stack((pos_error, joint_vel), dim=-1).reshape(-1, 1, 2)
        out, (new_hidden, new_cell) = self.net(x, (self.hidden, self.cell))
        self.hidden.copy_(new_hidden)
        self.cell.copy_(new_cell)
        tau = out.reshape(self.num_envs, self.num_joints)
        if self.torque_limit is not None:
            tau = torch.clamp(tau, -self.torque_limit, self.torque_limit)
        return tau

    @torch.no_grad()
    def reset(self, mask: Tensor) -> None:
        """Zero hidden and cell state of masked worlds; other worlds stay bit-identical."""
        per_actuator = mask.reshape(self.num_envs, 1).expand(self.num_envs, self.num_joints)
        clear = per_actuator.reshape(1, -1, 1)
        self.hidden.copy_(torch.where(clear, torch.zeros_like(self.hidden), self.hidden))
        self.cell.copy_(torch.where(clear, torch.zeros_like(self.cell), self.cell))


def load_lstm_actuator(
    num_envs: int,
    num_joints: int,
    path: str | os.PathLike = SHIPPED_ANYMAL_NET,
    device: str | torch.device = "cpu",
    torque_limit: Tensor | float | list[float] | None = None,
) -> LSTMActuator:
    """Load an actuator net file (default: the shipped ANYmal SEA net) as an LSTMActuator."""
    net = ActuatorNet.load(path, map_location=device)
    return LSTMActuator(net, num_envs, num_joints, torque_limit).to(device)
