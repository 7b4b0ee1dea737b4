"""Export a trained policy for a robot: `python -m leggedrl.export checkpoint=PATH [out=DIR]`.

Writes, to `out` (default: `<checkpoint dir>/export`):
  policy.pt     TorchScript of observation (B, D) -> action mean (B, J), CPU, float32
  policy.onnx   the same network in ONNX (dynamic batch), for onnxruntime / TensorRT
  policy.yaml   the deployment contract: everything a robot (or another simulator) needs around the
                network, field by field in docs/deployment.md: joint order, default angles, the PD law
                and its gains and torque limits, action scale and clip, control rate, the physics
                settings it was trained with, the observation layout with per-element scales, frames,
                the height scan, command rules, the initial state, the robot model (path + sha256),
                the training observation noise, and the training run's whole config

Only the deterministic action is exported: the Gaussian's std is exploration, not control. The
robot's loop is: build the observation as `policy.yaml` describes, `a = clip(net(obs), -clip, clip)`,
`q_target = default_joint_angles + action_scale * a`, PD at the physics rate (or the actuator net).
leggedrl/tools/sim2sim.py runs exactly that loop in plain MuJoCo from policy.yaml and the MJCF alone.
"""

from __future__ import annotations

import hashlib
import importlib.util
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig, OmegaConf

import leggedrl
from leggedrl import CONF_DIR
from leggedrl.envs.actuators import resolve_drive
from leggedrl.envs.collision_variants import collision_edits, kept, removed_geoms
from leggedrl.envs.commands import HEADING_GAIN
from leggedrl.envs.observations import HEIGHT_SCAN_CLIP, HEIGHT_SCAN_OFFSET, observation_scale
from leggedrl.envs.scene import GROUND_FRICTION, ROBOT_GEOM_PRIORITY, ROBOTS_DIR, build_scene, plane_ground
from leggedrl.recurrent import RecurrentActionMean, recurrent_contract
from leggedrl.tools.policy import (
    CheckpointPolicy,
    history_length_of,
    load_policy,
    observation_layout_of,
    policy_dims,
    scan_points_of,
)

FORMAT = "leggedrl-policy/2"
ONNX_OPSET = 17
INPUT_NAME, OUTPUT_NAME = "observation", "action"
PACKAGE_ROOT = Path(leggedrl.__file__).resolve().parent.parent  # robot.mjcf is relative to this

# What each observation component is, for the person wiring the robot's state estimator.
OBS_DESCRIPTIONS = {
    "base_lin_vel": "base linear velocity in the base body frame [m/s]",
    "base_ang_vel": "base angular velocity in the base body frame [rad/s]",
    "projected_gravity": "unit gravity vector in the base body frame",
    "commands": "command vx [m/s], vy [m/s] (base frame), yaw rate [rad/s]",
    "joint_pos": "joint positions minus default_joint_angles [rad], joint order",
    "joint_vel": "joint velocities [rad/s], joint order",
    "actions": "the previous step's clipped network output (before action_scale); zeros at the start",
    "height_scan": "clip(base_z - offset - terrain_z(point), -clip, clip) at each height_scan point [m]",
}


def export(policy: CheckpointPolicy, out: Path, torchscript: bool = True) -> dict[str, Path]:
    """Write policy.onnx, policy.yaml and (with `torchscript`) policy.pt to `out`; returns their paths."""
    if importlib.util.find_spec("onnx") is None:
        raise RuntimeError("the ONNX export needs the onnx package: pip install onnx (onnxruntime to run it)")
    out.mkdir(parents=True, exist_ok=True)
    mean = policy.mean.cpu().eval()
    # a recurrent policy (leggedrl/recurrent.py): (observation, *state) -> (action, *next state)
    recurrent = recurrent_contract(mean) if isinstance(mean, RecurrentActionMean) else None
    example = (torch.zeros(1, policy.obs_dim), *(mean.zero_state(1) if recurrent else ()))
    inputs = [INPUT_NAME, *(recurrent["inputs"] if recurrent else ())]
    outputs = [OUTPUT_NAME, *(recurrent["outputs"] if recurrent else ())]
    paths = {"torchscript": out / "policy.pt"} if torchscript else {}
    paths |= {"onnx": out / "policy.onnx", "sidecar": out / "policy.yaml"}
    with torch.no_grad():
        if torchscript:
            torch.jit.save(torch.jit.trace(mean, example if recurrent else example[0]), paths["torchscript"])
        # The TorchScript-based exporter needs no extra package (the torch.export one needs onnxscript).
        torch.onnx.export(
            mean,
            example,
            str(paths["onnx"]),
            input_names=inputs,
            output_names=outputs,
            dynamic_axes={name: {0: "batch"} for name in (*inputs, *outputs)},
            opset_version=ONNX_OPSET,
            dynamo=False,
        )
    files = {k: p.name for k, p in paths.items() if k != "sidecar"}
    source = {"checkpoint": str(policy.path), "iteration": policy.iteration}
    contract = sidecar(policy.config, source, files)
    if recurrent:
        contract["recurrent_state"] = recurrent
    write_sidecar(contract, paths["sidecar"])
    return paths


def write_sidecar(contract: dict[str, Any], path: Path) -> Path:
    OmegaConf.save(OmegaConf.create(contract), path)
    return path


def sidecar(config: DictConfig, source: dict[str, Any], files: dict[str, str]) -> dict[str, Any]:
    """The deployment contract of a policy trained with the run config `config` (docs/deployment.md)."""
    env = config.env
    robot = env.robot
    drive = resolve_drive(robot)
    model, info = build_scene(robot, env.physics, plane_ground)
    input_dim, action_dim = policy_dims(config)
    history = history_length_of(config)
    obs_dim = input_dim // history  # one observation; the network takes `history` of them
    layout = observation_layout_of(config)
    scales = _observation_scales(config)
    physics = env.physics
    physics_dt, decimation = float(physics.dt), int(env.decimation)
    mjcf = ROBOTS_DIR / str(robot.mjcf)
    edits = collision_edits(robot)
    noise = config.get("noise") or {}
    latency = env.get("latency") or {}
    return {
        "format": FORMAT,
        "source": dict(source),
        "files": dict(files),
        "input": {"name": INPUT_NAME, "size": input_dim},
        "output": {"name": OUTPUT_NAME, "size": action_dim},
        "robot": {
            "name": str(robot.name),
            "mjcf": mjcf.resolve().relative_to(PACKAGE_ROOT).as_posix(),
            "mjcf_sha256": hashlib.sha256(mjcf.read_bytes()).hexdigest(),
            "base_body": str(robot.get("base_body", "base")),
            # the edits of `robot.collision` (collision_variants.py), applied to the MJCF wherever it is loaded
            "collision_edits": edits,
            "termination_geoms": kept([str(g) for g in robot.termination_geoms], removed_geoms(edits)),
            "actuator": drive.name,
            "actuator_net": getattr(drive, "file", None),
        },
        "control": {
            "physics_dt": physics_dt,
            "decimation": decimation,
            "policy_dt": physics_dt * decimation,
            "policy_hz": 1.0 / (physics_dt * decimation),
        },
        "physics": {
            "engine": "mujoco",
            "timestep": physics_dt,
            "integrator": str(physics.integrator),
            "cone": str(physics.cone),
            "solver": "newton",
            "iterations": int(physics.iterations),
            "ls_iterations": int(physics.ls_iterations),
            "gravity": model.opt.gravity.tolist(),
            # the robot geoms' soft-contact parameters where training set them (absent: the MJCF's own)
            **_robot_contact(physics),
        },
        "ground": {
            "friction": list(GROUND_FRICTION),
            "robot_geom_priority": ROBOT_GEOM_PRIORITY,
            "rule": "robot geoms have the higher priority: a contact takes the robot geom's friction (MJCF value)",
            "training_friction_range": _friction_range(env),
        },
        "pd": _pd_law(robot, str(physics.integrator)),
        "joints": {
            "names": list(info.joint_names),
            "default_joint_angles": info.default_joint_pos.tolist(),
            "stiffness": info.kp.tolist(),
            "damping": info.kd.tolist(),
            "torque_limits": info.torque_limits.tolist(),
            "position_limits": info.joint_limits.tolist(),
        },
        "action": {
            "scale": float(robot.action_scale),
            "clip": float(env.clip_actions),
            "target": "q_target = default_joint_angles + scale * clip(action, -clip, clip)",
        },
        "observation": {
            "size": obs_dim,
            "clip": float(env.clip_observations),
            "rule": "obs = clip(scale * raw, -clip, clip), components concatenated in this order",
            "base_frame": f"the frame of body {robot.get('base_body', 'base')!r} of the MJCF (its free joint)",
            "components": {
                name: {"start": s.start, "stop": s.stop, "scale": scales[name], "description": OBS_DESCRIPTIONS[name]}
                for name, s in layout.items()
            },
            "height_scan_points": scan_points_of(config),
            "height_scan_frame": "base position, rotated by the base yaw only; x forward, y left [m]",
            "height_scan_offset": HEIGHT_SCAN_OFFSET,
            "height_scan_clip": HEIGHT_SCAN_CLIP,
            "history_length": history,
            "history_rule": (
                "the network input is the last history_length observations concatenated, oldest first "
                "(input size = history_length x size); after a reset every slot holds the first observation"
            ),
        },
        "commands": {
            "ranges": OmegaConf.to_container(env.commands.ranges),
            "heading_command": bool(env.commands.heading_command),
            "heading_gain": HEADING_GAIN,
            "heading_rule": "yaw_rate = clip(heading_gain * wrap_to_pi(heading - yaw), ang_vel_yaw range)",
            "zero_threshold": float(env.commands.zero_threshold),
            "zero_rule": "in training, sampled commands with |(vx, vy)| <= zero_threshold had vx = vy = 0",
            "resampling_time_s": float(env.commands.resampling_time_s),
        },
        "initial_state": {
            "base_height": float(robot.init_height),
            "base_height_rule": "base z = terrain height at the spawn point + base_height [m]",
            "base_quat_wxyz": [1.0, 0.0, 0.0, 0.0],
            "joint_pos": "default_joint_angles",
            "joint_vel": 0.0,
            "base_vel": 0.0,
            "last_action": [0.0] * action_dim,
            "joint_targets": "default_joint_angles",
        },
        "training": {
            "observation_noise": {
                "enabled": bool(noise.get("enabled", False)),
                "rule": "obs + uniform(-s, s) per element, after scaling and clipping",
                "scales": {k: float(v) for k, v in (noise.get("scales") or {}).items() if k in layout},
            },
            "episode_length_s": float(env.episode_length_s),
            # per-world delays drawn at each reset in training: the latency the policy learned to tolerate
            "latency": {
                "action_delay_substeps": [int(v) for v in latency.get("action_delay_steps", [0, 0])],
                "observation_delay_steps": [int(v) for v in latency.get("observation_delay_steps", [0, 0])],
            },
        },
        "training_config": OmegaConf.to_container(config, resolve=True),
    }


def _robot_contact(physics: DictConfig) -> dict[str, Any]:
    """{"robot_contact": {"solref": ..., "solimp": ...}} for the parameters training set on every robot geom."""
    values = {k: list(physics.get(f"contact_{k}")) for k in ("solref", "solimp") if physics.get(f"contact_{k}")}
    return {"robot_contact": {k: [float(x) for x in v] for k, v in values.items()}} if values else {}


def _pd_law(robot: DictConfig, integrator: str) -> dict[str, str]:
    """How joint targets become torques, at the physics rate."""
    rate = "every physics step (physics_dt); q_target held constant over the decimation substeps"
    drive = resolve_drive(robot)
    if drive.name == "lstm":
        return {
            "law": "tau = clip(actuator_net(q_target - q, qdot), -torque_limit, torque_limit); kp, kd unused",
            "rate": rate,
            "training": f"torque motors driven by the LSTM actuator net leggedrl/envs/actuators/{drive.file}",
        }
    if drive.name == "dc_motor":  # the values of each field are in training_config (robot.actuator)
        return {
            "law": (
                "tau = clip(kp * (q_target - q) - kd * qdot, tau_min, tau_max) with "
                "tau_max = clip(saturation_torque * (1 - qdot / velocity_limit), 0, torque_limit), "
                "tau_min = clip(saturation_torque * (-1 - qdot / velocity_limit), -torque_limit, 0)"
            ),
            "rate": rate,
            "training": "torque motors driven by leggedrl.envs.actuators.DCMotor (Isaac Lab's DC motor model)",
            "saturation_torque": _plain(drive.saturation_torque),
            "velocity_limit": _plain(drive.velocity_limit),
            "torque_limit": _plain(drive.torque_limit),
        }
    return {
        "law": "tau = clip(kp * (q_target - q) - kd * qdot, -torque_limit, torque_limit)",
        "rate": rate,
        "training": (
            "MuJoCo position servos (gain kp, bias -kp*q - kd*qdot, force range +-torque_limit) with the "
            f"{integrator} integrator: the damping term is integrated implicitly"
        ),
    }


def _plain(value: Any) -> Any:
    """A DictConfig/ListConfig value as plain YAML data (a number or a joint-name mapping)."""
    return OmegaConf.to_container(value) if OmegaConf.is_config(value) else value


def _friction_range(env: DictConfig) -> list[float] | None:
    dr = env.get("domain_rand") or {}
    return [float(v) for v in dr.friction_range] if dr.get("randomize_friction", False) else None


def _observation_scales(config: DictConfig) -> dict[str, list[float]]:
    """Per-element scale of each observation component (what `write_observation` multiplies by)."""
    layout = observation_layout_of(config)
    scale = observation_scale(layout, config.env.obs_scales, torch.float64).tolist()
    return {name: scale[sl] for name, sl in layout.items()}


@hydra.main(config_path=CONF_DIR, config_name="export", version_base="1.3")
def main(cfg: DictConfig) -> None:
    policy = load_policy(cfg.checkpoint, "cpu")
    out = Path(cfg.out) if cfg.out else policy.path.parent / "export"
    for kind, path in export(policy, out, bool(cfg.torchscript)).items():
        print(f"{kind:>12}: {path}")


if __name__ == "__main__":
    main()
