"""Exported TorchScript and ONNX policies compute the eager actor's mean; the sidecar describes the robot."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from fresh_checkpoint import write_fresh_checkpoint
from omegaconf import OmegaConf
from tensordict import TensorDict

from leggedrl.tools.export import export
from leggedrl.tools.policy import load_policy

pytest.importorskip("onnx", reason="the ONNX export needs the onnx package (pip install onnx)")
ROOT = Path(__file__).resolve().parents[2]
TINY_ROUGH = (
    "terrain=rough",
    "terrain.num_rows=2",
    "terrain.num_cols=5",
    "terrain.border_size=2.0",
    "terrain.level_range=[0,1]",
    "terrain.max_init_level=1",
)


def check_exported_outputs(out: Path, checkpoint: Path) -> dict:
    policy = load_policy(checkpoint)
    obs = torch.randn(64, policy.obs_dim, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        expected = policy.actor(TensorDict({"observation": obs}, batch_size=[64]))["loc"]
        scripted = torch.jit.load(str(out / "policy.pt"))(obs)
    torch.testing.assert_close(scripted, expected, atol=1e-5, rtol=0)

    onnxruntime = pytest.importorskip("onnxruntime", reason="ONNX check needs onnxruntime (pip install onnxruntime)")
    session = onnxruntime.InferenceSession(str(out / "policy.onnx"), providers=["CPUExecutionProvider"])
    (onnx_out,) = session.run(["action"], {"observation": obs.numpy()})
    np.testing.assert_allclose(onnx_out, expected.numpy(), atol=1e-5, rtol=0)
    return OmegaConf.to_container(OmegaConf.load(out / "policy.yaml"))


def test_blind_policy_export_matches_the_actor_and_describes_the_robot(tmp_path):
    checkpoint = write_fresh_checkpoint(tmp_path, "terrain=flat")
    paths = export(load_policy(checkpoint), tmp_path / "export")
    assert {p.name for p in paths.values()} == {"policy.pt", "policy.onnx", "policy.yaml"}
    side = check_exported_outputs(tmp_path / "export", checkpoint)

    assert side["input"] == {"name": "observation", "size": 48} and side["output"] == {"name": "action", "size": 12}
    joints = side["joints"]
    assert joints["names"][:3] == ["FL_hip_joint", "FL_thigh_joint", "FL_calf_joint"] and len(joints["names"]) == 12
    assert joints["default_joint_angles"][:3] == [0.1, 0.8, -1.5]
    assert joints["stiffness"] == [20.0] * 12 and joints["damping"] == [0.5] * 12
    assert len(joints["torque_limits"]) == 12 and len(joints["position_limits"]) == 12
    assert side["action"]["scale"] == 0.25 and side["action"]["clip"] == 100.0
    assert side["control"] == {"physics_dt": 0.005, "decimation": 4, "policy_dt": 0.02, "policy_hz": 50.0}
    obs = side["observation"]
    assert obs["clip"] == 100.0 and obs["height_scan_points"] == []
    components = obs["components"]
    assert list(components) == [
        "base_lin_vel",
        "base_ang_vel",
        "projected_gravity",
        "commands",
        "joint_pos",
        "joint_vel",
        "actions",
    ]
    starts = [c["start"] for c in components.values()]
    stops = [c["stop"] for c in components.values()]
    assert starts == [0, *stops[:-1]] and stops[-1] == 48  # contiguous, covering the whole vector
    assert components["base_lin_vel"]["scale"] == [2.0] * 3
    assert components["commands"]["scale"] == [2.0, 2.0, 0.25]
    assert components["joint_vel"]["scale"] == [0.05] * 12
    assert all(len(c["scale"]) == c["stop"] - c["start"] for c in components.values())


def test_cli_exports_a_perceptive_policy_with_its_height_scan(tmp_path):
    checkpoint = write_fresh_checkpoint(tmp_path, *TINY_ROUGH)
    out = tmp_path / "exported"
    subprocess.run(
        [sys.executable, "-m", "leggedrl.export", f"checkpoint={tmp_path}", f"out={out}"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        timeout=300,
    )
    side = check_exported_outputs(out, checkpoint)
    assert side["input"]["size"] == 235
    scan = side["observation"]["components"]["height_scan"]
    assert (scan["start"], scan["stop"]) == (48, 235) and scan["scale"] == [5.0] * 187
    points = side["observation"]["height_scan_points"]
    assert len(points) == 187 and points[0] == pytest.approx([-0.8, -0.5]) and points[-1] == pytest.approx([0.8, 0.5])
