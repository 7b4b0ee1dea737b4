"""Exported TorchScript and ONNX policies compute the eager actor's mean; the sidecar describes the robot."""

from __future__ import annotations

import hashlib
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import TINY_ROUGH
from fresh_checkpoint import write_fresh_checkpoint
from omegaconf import OmegaConf
from tensordict import TensorDict

from leggedrl.tools.export import FORMAT, PACKAGE_ROOT, export
from leggedrl.tools.policy import load_exported, load_policy

pytest.importorskip("onnx", reason="the ONNX export needs the onnx package (pip install onnx)")
ROOT = Path(__file__).resolve().parents[2]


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


def test_the_contract_holds_what_a_robot_or_another_simulator_needs(tmp_path):
    checkpoint = write_fresh_checkpoint(tmp_path, "terrain=flat")
    policy = load_policy(checkpoint)
    export(policy, tmp_path / "export", torchscript=False)
    assert sorted(p.name for p in (tmp_path / "export").iterdir()) == ["policy.onnx", "policy.yaml"]
    side = OmegaConf.to_container(OmegaConf.load(tmp_path / "export" / "policy.yaml"))
    assert side["format"] == FORMAT and side["files"] == {"onnx": "policy.onnx"}

    robot = side["robot"]
    mjcf = PACKAGE_ROOT / robot["mjcf"]
    assert robot["mjcf"] == "leggedrl/envs/robots/a1.xml" and mjcf.is_file()
    assert robot["mjcf_sha256"] == hashlib.sha256(mjcf.read_bytes()).hexdigest()
    assert robot["base_body"] == "base" and robot["termination_geoms"] == ["base"]
    assert side["physics"] == {
        "engine": "mujoco",
        "timestep": 0.005,
        "integrator": "implicitfast",
        "cone": "pyramidal",
        "solver": "newton",
        "iterations": 4,
        "ls_iterations": 8,
        "gravity": pytest.approx([0.0, 0.0, -9.81]),
    }
    assert side["ground"]["friction"] == [1.0, 0.005, 0.0001] and side["ground"]["robot_geom_priority"] == 1
    assert side["ground"]["training_friction_range"] == [0.5, 1.25]
    assert "kp * (q_target - q) - kd * qdot" in side["pd"]["law"] and "implicitly" in side["pd"]["training"]
    assert side["observation"]["height_scan_offset"] == 0.5 and side["observation"]["height_scan_clip"] == 1.0
    commands = side["commands"]
    assert commands["heading_gain"] == 0.5 and commands["zero_threshold"] == 0.2 and commands["heading_command"]
    init = side["initial_state"]
    assert init["base_height"] == 0.42 and init["last_action"] == [0.0] * 12
    assert init["base_quat_wxyz"] == [1.0, 0.0, 0.0, 0.0]
    noise = side["training"]["observation_noise"]
    assert noise["enabled"] and noise["scales"]["base_lin_vel"] == 0.2 and noise["scales"]["joint_vel"] == 0.075
    assert "height_scan" not in noise["scales"]  # a blind policy has no scan to be noisy
    assert side["training_config"]["env"]["robot"]["name"] == "a1"


def test_an_exported_folder_loads_and_computes_the_actors_mean(tmp_path):
    pytest.importorskip("onnxruntime", reason="running an exported policy needs onnxruntime")
    checkpoint = write_fresh_checkpoint(tmp_path, "terrain=flat")
    policy = load_policy(checkpoint)
    export(policy, tmp_path / "export", torchscript=False)
    exported = load_exported(tmp_path / "export")
    assert (exported.obs_dim, exported.action_dim, exported.iteration) == (48, 12, 0)
    assert exported.config.env.robot.name == "a1" and exported.name == "export"
    obs = torch.randn(16, 48, generator=torch.Generator().manual_seed(1))
    with torch.no_grad():
        torch.testing.assert_close(exported.mean(obs), policy.mean(obs), atol=1e-5, rtol=0)


def test_an_old_checkpoint_config_gets_its_moved_modules_renamed(tmp_path):
    checkpoint = write_fresh_checkpoint(tmp_path, "terrain=flat")
    state = torch.load(checkpoint, weights_only=False)
    state["config"]["env_transforms"]["observation_noise"]["_target_"] = "leggedrl.build.observation_noise"
    state["config"]["algo"]["collector"]["_target_"] = "leggedrl.collect.LeanCollector"
    torch.save(state, tmp_path / "model_1.pt")
    config = load_policy(tmp_path / "model_1.pt").config
    assert config.env_transforms.observation_noise._target_ == "leggedrl.runtime.build.observation_noise"
    assert config.algo.collector._target_ == "leggedrl.collectors.LeanCollector"

    del state["config"]["env"]["decimation"]
    torch.save(state, tmp_path / "model_2.pt")
    with pytest.raises(ValueError, match=r"predates the current env: env lacks \['decimation'\]"):
        load_policy(tmp_path / "model_2.pt")


@pytest.mark.slow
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


def test_a_first_format_export_is_refused_with_what_to_do(tmp_path):
    (tmp_path / "policy.yaml").write_text("format: leggedrl-policy/1\ninput: {name: observation, size: 48}\n")
    with pytest.raises(ValueError, match=r"has no training_config: re-export it"):
        load_exported(tmp_path)


def test_a_dc_motor_policy_states_the_motor_law_and_its_constants(tmp_path):
    checkpoint = write_fresh_checkpoint(tmp_path, "terrain=flat", "+robot/actuator=a1_dc_motor")
    export(load_policy(checkpoint), tmp_path / "export")
    pd = OmegaConf.to_container(OmegaConf.load(tmp_path / "export" / "policy.yaml"))["pd"]
    assert "saturation_torque * (1 - qdot / velocity_limit)" in pd["law"] and "DCMotor" in pd["training"]
    assert pd["saturation_torque"] == 33.5 and pd["velocity_limit"] == 21.0  # conf/robot/actuator/a1_dc_motor.yaml


def test_contact_parameters_set_in_training_reach_the_contract_and_sim2sim(tmp_path):
    from leggedrl.tools.sim2sim import MujocoRobot

    checkpoint = write_fresh_checkpoint(tmp_path, "terrain=flat", "env.physics.contact_solref=[0.005,1.0]")
    export(load_policy(checkpoint), tmp_path / "export")
    contract = OmegaConf.to_container(OmegaConf.load(tmp_path / "export" / "policy.yaml"))
    assert contract["physics"]["robot_contact"] == {"solref": [0.005, 1.0]}
    model = MujocoRobot(contract).model
    robot = [i for i in range(model.ngeom) if model.geom_bodyid[i] != 0]
    np.testing.assert_allclose(model.geom_solref[robot], np.tile([0.005, 1.0], (len(robot), 1)))
    plain = write_fresh_checkpoint(tmp_path / "plain", "terrain=flat")
    export(load_policy(plain), tmp_path / "plain_export")
    assert "robot_contact" not in OmegaConf.load(tmp_path / "plain_export" / "policy.yaml")["physics"]


def test_a_collision_variant_reaches_the_contract_and_sim2sim(tmp_path):
    """robot.collision=legged_gym: the contract carries the edits and the remaining termination geoms, and
    sim2sim's plain-MuJoCo model has the same single base capsule as training had."""
    from leggedrl.tools.sim2sim import MujocoRobot

    pd = ("robot.actuator._target_=leggedrl.envs.actuators.PDServos", "~robot.actuator.file")  # sim2sim runs PD
    checkpoint = write_fresh_checkpoint(tmp_path, "terrain=flat", "robot=anymal_c", *pd, "robot.collision=legged_gym")
    export(load_policy(checkpoint), tmp_path / "export")
    robot = OmegaConf.to_container(OmegaConf.load(tmp_path / "export" / "policy.yaml"))["robot"]
    assert robot["termination_geoms"] == ["base"]
    assert robot["collision_edits"]["base_left"] is None and robot["collision_edits"]["base"]["type"] == "capsule"
    model = MujocoRobot(OmegaConf.to_container(OmegaConf.load(tmp_path / "export" / "policy.yaml"))).model
    base_body = model.body("base").id
    (base,) = [g for g in range(model.ngeom) if model.geom_bodyid[g] == base_body]
    np.testing.assert_allclose(model.geom_size[base][:2], [0.1, 0.375])
