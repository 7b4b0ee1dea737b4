"""Export a trained policy for a robot: `python -m leggedrl.export checkpoint=PATH [out=DIR]`.

Writes, to `out` (default: `<checkpoint dir>/export`):
  policy.pt     TorchScript of observation (B, D) -> action mean (B, J), CPU, float32
  policy.onnx   the same network in ONNX (dynamic batch), for onnxruntime / TensorRT
  policy.yaml   everything a robot needs around the network: joint order, default angles, PD gains,
                torque limits, action scale and clip, control rate, the observation layout with
                per-element scales, the observation clip, the height-scan points, command ranges

Only the deterministic action is exported: the Gaussian's std is exploration, not control. The
robot's loop is: build the observation as `policy.yaml` describes, `a = clip(net(obs), -clip, clip)`,
`q_target = default_joint_angles + action_scale * a`, PD at the physics rate (or the actuator net).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig, OmegaConf

from leggedrl import CONF_DIR
from leggedrl.envs.actuators import resolve_drive
from leggedrl.envs.observations import command_scale
from leggedrl.envs.scene import build_scene, plane_ground
from leggedrl.tools.policy import CheckpointPolicy, load_policy, observation_layout_of, scan_points_of

FORMAT = "leggedrl-policy/1"
ONNX_OPSET = 17
INPUT_NAME, OUTPUT_NAME = "observation", "action"

# What each observation component is, for the person wiring the robot's state estimator.
OBS_DESCRIPTIONS = {
    "base_lin_vel": "base linear velocity in the base frame [m/s]",
    "base_ang_vel": "base angular velocity in the base frame [rad/s]",
    "projected_gravity": "unit gravity vector in the base frame",
    "commands": "command vx [m/s], vy [m/s], yaw rate [rad/s]",
    "joint_pos": "joint positions minus default_joint_angles [rad], joint order",
    "joint_vel": "joint velocities [rad/s], joint order",
    "actions": "the previous step's clipped network output (before action_scale)",
    "height_scan": "clip(base_z - 0.5 - terrain_z(point), -1, 1) at each height_scan point (world z) [m]",
}


def export(policy: CheckpointPolicy, out: Path) -> dict[str, Path]:
    """Write policy.pt, policy.onnx and policy.yaml to `out`; returns their paths."""
    if importlib.util.find_spec("onnx") is None:
        raise RuntimeError("the ONNX export needs the onnx package: pip install onnx (onnxruntime to run it)")
    out.mkdir(parents=True, exist_ok=True)
    mean = policy.mean.cpu().eval()
    example = torch.zeros(1, policy.obs_dim)
    paths = {"torchscript": out / "policy.pt", "onnx": out / "policy.onnx", "sidecar": out / "policy.yaml"}
    with torch.no_grad():
        torch.jit.save(torch.jit.trace(mean, example), paths["torchscript"])
        # The TorchScript-based exporter needs no extra package (the torch.export one needs onnxscript).
        torch.onnx.export(
            mean,
            (example,),
            str(paths["onnx"]),
            input_names=[INPUT_NAME],
            output_names=[OUTPUT_NAME],
            dynamic_axes={INPUT_NAME: {0: "batch"}, OUTPUT_NAME: {0: "batch"}},
            opset_version=ONNX_OPSET,
            dynamo=False,
        )
    OmegaConf.save(
        OmegaConf.create(sidecar(policy, {k: p.name for k, p in paths.items() if k != "sidecar"})), paths["sidecar"]
    )
    return paths


def sidecar(policy: CheckpointPolicy, files: dict[str, str]) -> dict[str, Any]:
    """The robot-side description of the policy, from the run's config and its robot model."""
    env = policy.config.env
    robot = env.robot
    drive = resolve_drive(robot)
    _, info = build_scene(robot, env.physics, plane_ground)
    layout = observation_layout_of(policy.config)
    scales = _observation_scales(policy.config)
    physics_dt, decimation = float(env.physics.dt), int(env.decimation)
    return {
        "format": FORMAT,
        "source": {"checkpoint": str(policy.path), "iteration": policy.iteration},
        "files": files,
        "input": {"name": INPUT_NAME, "size": policy.obs_dim},
        "output": {"name": OUTPUT_NAME, "size": policy.action_dim},
        "robot": {
            "name": str(robot.name),
            "mjcf": str(robot.mjcf),
            "actuator": drive.name,
            "actuator_net": getattr(drive, "file", None),
        },
        "control": {
            "physics_dt": physics_dt,
            "decimation": decimation,
            "policy_dt": physics_dt * decimation,
            "policy_hz": 1.0 / (physics_dt * decimation),
        },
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
            "size": policy.obs_dim,
            "clip": float(env.clip_observations),
            "rule": "obs = clip(scale * raw, -clip, clip), components concatenated in this order",
            "components": {
                name: {"start": s.start, "stop": s.stop, "scale": scales[name], "description": OBS_DESCRIPTIONS[name]}
                for name, s in layout.items()
            },
            "height_scan_points": scan_points_of(policy.config),
            "height_scan_frame": "base position, rotated by the base yaw only; x forward, y left [m]",
        },
        "commands": {
            "ranges": OmegaConf.to_container(env.commands.ranges),
            "heading_command": bool(env.commands.heading_command),
        },
    }


def _observation_scales(config: DictConfig) -> dict[str, list[float]]:
    """Per-element scale of each observation component (what `write_observation` multiplies by)."""
    s = config.env.obs_scales
    layout = observation_layout_of(config)
    per_component = {
        "base_lin_vel": [float(s.lin_vel)] * 3,
        "base_ang_vel": [float(s.ang_vel)] * 3,
        "projected_gravity": [1.0] * 3,
        "commands": command_scale(s).tolist(),
        "joint_pos": float(s.dof_pos),
        "joint_vel": float(s.dof_vel),
        "actions": 1.0,
        "height_scan": float(s.height_measurements),
    }
    scales = {}
    for name, sl in layout.items():
        value = per_component[name]
        scales[name] = value if isinstance(value, list) else [value] * (sl.stop - sl.start)
    return scales


@hydra.main(config_path=CONF_DIR, config_name="export", version_base="1.3")
def main(cfg: DictConfig) -> None:
    policy = load_policy(cfg.checkpoint, "cpu")
    out = Path(cfg.out) if cfg.out else policy.path.parent / "export"
    for kind, path in export(policy, out).items():
        print(f"{kind:>12}: {path}")


if __name__ == "__main__":
    main()
