"""Simulated series-elastic actuator (SEA) that produces training data for the actuator net.

Why: legged_gym's ANYmal actuator network was fitted on logs of real ANYdrive joints, and
neither the logs nor the training code are public. This module stands in for the robot:
it integrates a batched SEA model and logs what a joint logger would record, at the
physics rate (dt = 0.005 s), as ``pos_error`` (target minus measured joint position),
``joint_vel`` (measured) and ``torque`` (measured spring torque).

Model, per sequence (all quantities on the joint/output side of the gear):
    motor:  J_m * th_m'' = tau_m - tau_s - friction(th_m')
            tau_m = clip(Kp_m * (q_cmd(t - latency) - th_m) - Kd_m * th_m', speed-dependent limit)
    spring: tau_s = k * (th_m - q) + b * (th_m' - q')      (the torque the joint receives)
    load:   J_l * q'' = tau_s + K_env * (q_ext - q) + D_env * (q_ext' - q') + tau_bias
The load (random inertia, random coupling to an external motion ``q_ext`` made of sinusoids,
a chirp and random steps, and a constant gravity-like torque) spans free-swinging legs to
stance legs dragged by the body. Targets are ``q_ext`` plus a random offset held for one
policy step (4 physics steps), like a policy's actions. Integration is semi-implicit Euler at
``substeps`` internal steps per logged sample.

Usage: ``python -m leggedrl.envs.actuators.sea_data --out data.npz [--sequences S --steps T --seed N]``
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import Tensor

LOG_DT = 0.005  # logged sample period [s] = legged_gym's sim.dt (physics rate 200 Hz)


@dataclass
class SEAParams:
    """Actuator parameters. ANYdrive-*like* but illustrative: NOT ANYbotics' numbers.

    Chosen so that the steady-state joint stiffness k*Kp_m/(k+Kp_m) = 75 N m/rad is close to
    legged_gym's ANYmal gain (Kp 80), the peak torque matches the URDF effort (80 N m),
    and the motor-on-spring resonance (~12 Hz) sits well inside the 100 Hz logging Nyquist.
    """

    kp_motor: float = 100.0  # motor-side position gain [N m/rad], reflected to the joint side
    kd_motor: float = 4.0  # motor-side velocity gain [N m s/rad]
    torque_limit: float = 80.0  # peak motor torque at the output [N m] (URDF effort 80)
    knee_speed: float = 8.0  # output speed [rad/s] above which the motoring torque derates
    no_load_speed: float = 15.0  # output speed [rad/s] where the motoring torque reaches 0
    spring_stiffness: float = 300.0  # series spring k [N m/rad]
    spring_damping: float = 0.5  # spring damping b [N m s/rad]
    motor_inertia: float = 0.05  # rotor inertia reflected through the gear [kg m^2]
    coulomb_friction: float = 1.0  # gear/motor Coulomb friction [N m]
    viscous_friction: float = 0.1  # gear/motor viscous friction [N m s/rad]
    latency_substeps: int = 6  # command latency in internal steps (6 x 0.5 ms = 3 ms)
    substeps: int = 10  # internal integration steps per logged sample (0.5 ms each)
    pos_noise: float = 1e-3  # joint encoder noise std [rad]
    vel_noise: float = 0.05  # joint velocity noise std [rad/s]
    torque_noise: float = 0.5  # torque measurement noise std [N m]


@dataclass
class ExcitationParams:
    """Random loads and targets; ranges aim at what a walking ANYmal's joints see."""

    target_hold_steps: int = 4  # logged samples a target is held (legged_gym decimation)
    load_inertia: tuple[float, float] = (0.02, 0.5)  # log-uniform output inertia [kg m^2]
    free_swing_prob: float = 0.3  # chance of no coupling to the external motion
    env_stiffness: tuple[float, float] = (20.0, 2000.0)  # log-uniform coupling K_env [N m/rad]
    env_damping_ratio: tuple[float, float] = (0.1, 1.0)  # D_env = 2 zeta sqrt(K_env J_l)
    bias_torque: float = 30.0  # constant load torque ~ U(-x, x) [N m]
    max_speed: float = 10.0  # peak velocity budget of the sinusoids [rad/s]
    sine_freq: tuple[float, float] = (0.2, 5.0)  # log-uniform sinusoid frequency [Hz]
    max_amplitude: float = 0.8  # cap on each sinusoid's amplitude [rad]
    chirp_prob: float = 0.5  # chance that a chirp is added
    chirp_speed: float = 6.0  # chirp velocity amplitude ~ U(0, x) [rad/s]
    chirp_end_freq: tuple[float, float] = (2.0, 8.0)  # uniform final chirp frequency [Hz]
    step_rate: float = 2.0  # random steps per second ~ U(0, x)
    step_std: float = 0.2  # std of each step level [rad]
    target_std: tuple[float, float] = (0.02, 0.45)  # uniform std of the target offset [rad]
    target_corr: tuple[float, float] = (0.0, 0.95)  # AR(1) coefficient of the offset per policy step
    target_clip: float = 0.7  # |target offset| cap [rad]


@dataclass
class SEADataConfig:
    """Everything that defines a generated data set."""

    num_sequences: int = 4096
    num_steps: int = 400  # logged samples per sequence (400 x 5 ms = 2 s)
    seed: int = 0
    sea: SEAParams = field(default_factory=SEAParams)
    excitation: ExcitationParams = field(default_factory=ExcitationParams)


def _log_uniform(gen: torch.Generator, shape: tuple[int, ...], low: float, high: float) -> Tensor:
    """Samples spread evenly in log space between ``low`` and ``high``."""
    u = torch.rand(shape, generator=gen, dtype=torch.float64)
    return torch.exp(math.log(low) + u * (math.log(high) - math.log(low)))


def _uniform(gen: torch.Generator, shape: tuple[int, ...], low: float, high: float) -> Tensor:
    """Uniform samples in ``[low, high)`` as float64."""
    return low + (high - low) * torch.rand(shape, generator=gen, dtype=torch.float64)


def external_motion(cfg: SEADataConfig, gen: torch.Generator) -> tuple[Tensor, Tensor]:
    """External joint motion ``q_ext`` and its velocity on the internal time grid, ``[S, K]``.

    Three sinusoids sharing a random speed budget, an optional chirp whose amplitude shrinks
    with frequency (constant velocity amplitude), and piecewise-constant random steps. The
    steps carry no velocity term, so they act as sudden pulls through the coupling spring.
    """
    ex, s = cfg.excitation, cfg.num_sequences
    dt = LOG_DT / cfg.sea.substeps
    k = cfg.num_steps * cfg.sea.substeps
    t = torch.arange(k, dtype=torch.float64) * dt
    duration = k * dt

    freq = _log_uniform(gen, (s, 3, 1), *ex.sine_freq)
    budget = _uniform(gen, (s, 1, 1), 0.0, ex.max_speed)
    speed = budget * (2.0 / 3.0) * torch.rand((s, 3, 1), generator=gen, dtype=torch.float64)  # 3 shares, mean budget/3
    amp = torch.clamp(speed / (2 * math.pi * freq), max=ex.max_amplitude)
    phase = _uniform(gen, (s, 3, 1), 0.0, 2 * math.pi)
    omega = 2 * math.pi * freq
    smooth = (amp * torch.sin(omega * t + phase)).sum(1)
    smooth_vel = (amp * omega * torch.cos(omega * t + phase)).sum(1)

    has_chirp = (torch.rand((s, 1), generator=gen) < ex.chirp_prob).double()
    f0, f1 = 0.3, _uniform(gen, (s, 1), *ex.chirp_end_freq)
    chirp_freq = f0 + (f1 - f0) * t / duration
    chirp_phase = 2 * math.pi * (f0 * t + 0.5 * (f1 - f0) * t * t / duration)
    chirp_amp = has_chirp * _uniform(gen, (s, 1), 0.0, ex.chirp_speed) / (2 * math.pi * chirp_freq)
    chirp_amp = torch.clamp(chirp_amp, max=ex.max_amplitude)
    smooth = smooth + chirp_amp * torch.sin(chirp_phase)
    smooth_vel = smooth_vel + chirp_amp * 2 * math.pi * chirp_freq * torch.cos(chirp_phase)

    rate = _uniform(gen, (s, 1), 0.0, ex.step_rate)
    events = torch.rand((s, k), generator=gen, dtype=torch.float64) < rate * dt
    level_index = torch.clamp(torch.cumsum(events.long(), dim=1), max=63)
    levels = ex.step_std * torch.randn((s, 64), generator=gen, dtype=torch.float64)
    levels[:, 0] = 0.0
    steps = torch.gather(levels, 1, level_index)
    return smooth + steps, smooth_vel


def target_offsets(cfg: SEADataConfig, gen: torch.Generator) -> Tensor:
    """Policy-like target offsets: an AR(1) process per policy step, held, ``[S, K]``."""
    ex, s = cfg.excitation, cfg.num_sequences
    policy_steps = math.ceil(cfg.num_steps / ex.target_hold_steps)
    std = _uniform(gen, (s,), *ex.target_std)
    corr = _uniform(gen, (s,), *ex.target_corr)
    noise = torch.randn((s, policy_steps), generator=gen, dtype=torch.float64)
    offsets = torch.empty_like(noise)
    offsets[:, 0] = std * noise[:, 0]
    innovation = std * torch.sqrt(1.0 - corr * corr)
    for i in range(1, policy_steps):  # loop over time only; all sequences at once
        offsets[:, i] = corr * offsets[:, i - 1] + innovation * noise[:, i]
    offsets = torch.clamp(offsets, -ex.target_clip, ex.target_clip)
    per_internal_step = ex.target_hold_steps * cfg.sea.substeps
    return offsets.repeat_interleave(per_internal_step, dim=1)[:, : cfg.num_steps * cfg.sea.substeps]


def motor_torque_limits(sea: SEAParams, motor_vel: Tensor) -> tuple[Tensor, Tensor]:
    """Lower/upper motor torque bounds: full torque when braking, derated when motoring fast."""
    derate = torch.clamp((sea.no_load_speed - motor_vel.abs()) / (sea.no_load_speed - sea.knee_speed), 0.0, 1.0)
    reduced = sea.torque_limit * derate
    upper = torch.where(motor_vel > 0, reduced, torch.full_like(reduced, sea.torque_limit))
    lower = -torch.where(motor_vel < 0, reduced, torch.full_like(reduced, sea.torque_limit))
    return lower, upper


def generate_sequences(cfg: SEADataConfig) -> dict[str, np.ndarray]:
    """Simulate ``cfg.num_sequences`` SEA runs and return logged ``[S, T]`` float32 arrays.

    Keys: ``pos_error``, ``joint_vel``, ``torque`` (measured, with sensor noise) and
    ``torque_true`` (noise-free spring torque). Every run starts at rest with zero spring
    deflection, like a robot (and the net's zeroed LSTM state) right after a reset.
    """
    sea, ex, s = cfg.sea, cfg.excitation, cfg.num_sequences
    gen = torch.Generator().manual_seed(cfg.seed)
    dt = LOG_DT / sea.substeps
    q_ext, q_ext_vel = external_motion(cfg, gen)
    target = q_ext + target_offsets(cfg, gen)
    lag = sea.latency_substeps
    delayed_target = torch.cat([target[:, :1].expand(s, lag), target[:, : target.shape[1] - lag]], dim=1)

    load_inertia = _log_uniform(gen, (s,), *ex.load_inertia)
    coupled = (torch.rand((s,), generator=gen) >= ex.free_swing_prob).double()
    env_k = coupled * _log_uniform(gen, (s,), *ex.env_stiffness)
    env_d = 2.0 * _uniform(gen, (s,), *ex.env_damping_ratio) * torch.sqrt(env_k * load_inertia)
    bias = _uniform(gen, (s,), -ex.bias_torque, ex.bias_torque)

    q = q_ext[:, 0].clone()
    qd = torch.zeros(s, dtype=torch.float64)
    motor = q.clone()
    motor_vel = torch.zeros(s, dtype=torch.float64)
    logs = {
        name: torch.empty((s, cfg.num_steps), dtype=torch.float64) for name in ("pos_error", "joint_vel", "torque_true")
    }
    for i in range(cfg.num_steps * sea.substeps):
        spring = sea.spring_stiffness * (motor - q) + sea.spring_damping * (motor_vel - qd)
        if i % sea.substeps == 0:
            sample = i // sea.substeps
            logs["pos_error"][:, sample] = target[:, i] - (
                q + sea.pos_noise * torch.randn(s, generator=gen, dtype=torch.float64)
            )
            logs["joint_vel"][:, sample] = qd + sea.vel_noise * torch.randn(s, generator=gen, dtype=torch.float64)
            logs["torque_true"][:, sample] = spring
        lower, upper = motor_torque_limits(sea, motor_vel)
        command = sea.kp_motor * (delayed_target[:, i] - motor) - sea.kd_motor * motor_vel
        motor_tau = torch.minimum(torch.maximum(command, lower), upper)
        friction = sea.coulomb_friction * torch.tanh(motor_vel / 0.05) + sea.viscous_friction * motor_vel
        load_tau = env_k * (q_ext[:, i] - q) + env_d * (q_ext_vel[:, i] - qd) + bias
        motor_vel = motor_vel + dt * (motor_tau - spring - friction) / sea.motor_inertia
        qd = qd + dt * (spring + load_tau) / load_inertia
        motor = motor + dt * motor_vel
        q = q + dt * qd
    torque = logs["torque_true"] + sea.torque_noise * torch.randn(
        (s, cfg.num_steps), generator=gen, dtype=torch.float64
    )
    out = {name: value.float().numpy() for name, value in logs.items()}
    out["torque"] = torque.float().numpy()
    return out


def save_dataset(path: str | os.PathLike, data: dict[str, np.ndarray], cfg: SEADataConfig) -> None:
    """Write sequences + ``dt`` + the generating parameters (JSON) to ``.npz``, atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            np.savez(handle, dt=np.float64(LOG_DT), params_json=np.array(json.dumps(asdict(cfg))), **data)
        os.chmod(tmp_name, 0o644)  # mkstemp makes 0600; write a normally readable file
        os.replace(tmp_name, path)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise


def load_dataset(path: str | os.PathLike) -> dict[str, np.ndarray | float | dict]:
    """Read a data file: arrays by name, ``dt`` as float, ``params`` as a dict (if stored)."""
    with np.load(Path(path), allow_pickle=False) as archive:
        data: dict[str, np.ndarray | float | dict] = {k: archive[k] for k in archive.files}
    data["dt"] = float(data.get("dt", LOG_DT))
    if "params_json" in data:
        data["params"] = json.loads(str(data.pop("params_json")))
    return data


def generate_dataset(path: str | os.PathLike, cfg: SEADataConfig | None = None) -> dict[str, np.ndarray]:
    """Simulate with ``cfg`` (defaults if None), save to ``path`` and return the arrays."""
    cfg = cfg or SEADataConfig()
    data = generate_sequences(cfg)
    save_dataset(path, data, cfg)
    return data


def describe(data: dict[str, np.ndarray]) -> str:
    """One-line coverage summary: 1st/99th percentiles and std of each logged signal."""
    parts = []
    for name in ("pos_error", "joint_vel", "torque"):
        lo, hi = np.percentile(data[name], [1, 99])
        parts.append(f"{name} p1..p99 [{lo:+.2f}, {hi:+.2f}] std {data[name].std():.2f}")
    return "; ".join(parts)


def main(argv: list[str] | None = None) -> None:
    """CLI: generate a data set file."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True, help="output .npz file")
    parser.add_argument("--sequences", type=int, default=SEADataConfig.num_sequences)
    parser.add_argument("--steps", type=int, default=SEADataConfig.num_steps, help="samples per sequence")
    parser.add_argument("--seed", type=int, default=SEADataConfig.seed)
    args = parser.parse_args(argv)
    cfg = SEADataConfig(num_sequences=args.sequences, num_steps=args.steps, seed=args.seed)
    data = generate_dataset(args.out, cfg)
    print(f"wrote {args.out}: {args.sequences} x {args.steps} samples at dt={LOG_DT}; {describe(data)}")


if __name__ == "__main__":
    main()
