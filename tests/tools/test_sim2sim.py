"""Sim-to-sim: the shipped A1 rough policy, run from its policy.yaml in plain MuJoCo, walks like it does in the
training env; with training's PD servos both simulators choose the same actions step after step.

Thresholds are measured values with a margin (0.5 m/s forward, flat, on this CPU): over 2 s with pd=servo, mean
vx 0.4872 m/s in plain MuJoCo and 0.4871 m/s in the training env; the per-step action difference (mean over
joints) is 1e-7 at the first step, <= 1.1e-6 over the first 10 steps, 0.0046 on average and 0.024 at most
over the 100 steps. With pd=explicit the robot walks as well (0.4863 m/s) but the actions part within a few
steps (0.27 by step 10): the explicit damping is not the implicit one training integrated (docs/sim2sim.md).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import CONF
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from leggedrl.policies import path_of
from leggedrl.tools.sim2sim import sim2sim

pytest.importorskip("onnxruntime", reason="running an exported policy needs onnxruntime")
ROOT = Path(__file__).resolve().parents[2]


def sim2sim_cfg(*overrides: str):
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("sim2sim", overrides=["policy=a1_rough", "duration_s=3.0", *overrides])


def test_the_contract_alone_makes_the_a1_walk_in_plain_mujoco():
    """pd=explicit: the PD law evaluated from the contract as a robot would; three starts, two of them perturbed."""
    summary = sim2sim(sim2sim_cfg("compare_training_env=false", "episodes=3", "init_joint_noise=0.2"))
    assert summary["fall_rate"] == 0.0
    assert abs(summary["mujoco"]["mean_vx"] - 0.5) < 0.1
    assert summary["mujoco"]["vy_abs_error"] < 0.1 and summary["mujoco"]["yaw_rate_abs_error"] < 0.15


def test_the_shipped_a1_flat_policy_tracks_half_a_metre_per_second_for_20_s_in_plain_mujoco():
    """Issue 20's target, on the 300-iteration A1 flat policy (H100, 2026-12-22): 0.5 m/s within 0.1 m/s and no
    fall in 20 s. Measured here: mean vx 0.480 m/s, |vx error| 0.047 m/s on average. It walks crouched (base at
    ~0.21 m), which the old fall rule (half the spawn height) called a fall at step 13."""
    summary = sim2sim(sim2sim_cfg("policy=a1_flat", "duration_s=20.0", "compare_training_env=false"))
    assert summary["fall_rate"] == 0.0 and summary["steps"] == 1000
    assert abs(summary["mujoco"]["mean_vx"] - 0.5) < 0.1
    assert summary["mujoco"]["vy_abs_error"] < 0.1 and summary["mujoco"]["yaw_rate_abs_error"] < 0.15


def test_a_tipped_base_is_a_fall():
    """Without a height rule a fall is a base contact or a tilt past fall_tilt_deg: a robot that tips over is
    caught even where its base never touches the ground."""
    summary = sim2sim(sim2sim_cfg("compare_training_env=false", "duration_s=1.0", "settle_s=0.5", "fall_tilt_deg=0"))
    assert summary["fall_rate"] == 1.0 and summary["first_fall_step"] == 0  # any tilt at all is past 0 degrees
    summary = sim2sim(sim2sim_cfg("compare_training_env=false", "duration_s=1.0", "settle_s=0.5", "fall_height=0.5"))
    assert summary["fall_rate"] == 1.0 and summary["first_fall_step"] == 0  # the A1 stands at ~0.3 m


@pytest.mark.slow  # 15-25 s here, most of it building the Warp env
def test_plain_mujoco_and_the_training_env_choose_the_same_actions():
    summary = sim2sim(sim2sim_cfg("pd=servo", "duration_s=2.0"))
    assert summary["fall_rate"] == 0.0 and summary["training_env"]["fell_at"] is None
    assert summary["initial_observation_max_abs_difference"] < 1e-5  # the same observation from the same state
    diff = summary["action_difference"]
    assert diff["steps_compared"] == 100
    assert diff["first_step"] < 1e-5 and diff["max_first_10_steps"] < 1e-4
    assert diff["mean"] < 0.02 and diff["max"] < 0.1
    assert abs(summary["mujoco"]["mean_vx"] - summary["training_env"]["mean_vx"]) < 0.02


def test_actuator_net_policies_and_changed_robot_models_are_refused(tmp_path):
    with pytest.raises(ValueError, match="actuator network"):
        sim2sim(sim2sim_cfg("policy=anymal_c_rough", "compare_training_env=false"))
    with pytest.raises(ValueError, match="exactly one of checkpoint=PATH or policy="):
        sim2sim(sim2sim_cfg("policy=null"))

    changed = tmp_path / "a1_other_model"
    shutil.copytree(path_of("a1_rough"), changed)
    contract = OmegaConf.load(changed / "policy.yaml")
    contract.robot.mjcf_sha256 = "0" * 64  # as if the MJCF had changed since the export
    OmegaConf.save(contract, changed / "policy.yaml")
    with pytest.raises(ValueError, match="the robot model changed since the export"):
        sim2sim(sim2sim_cfg(f"policy={changed}", "compare_training_env=false"))


@pytest.mark.slow  # ~20 s here: a fresh interpreter importing torch, warp and hydra
def test_the_command_line_prints_the_summary(tmp_path):
    out = tmp_path / "sim2sim.yaml"
    run = subprocess.run(
        [sys.executable, "-m", "leggedrl.sim2sim", "policy=a1_rough", "duration_s=1.5", "settle_s=0.5"]
        + ["compare_training_env=false", f"out={out}"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert "mean_vx" in run.stdout and "fall_rate: 0.0" in run.stdout
    assert out.stat().st_size > 0


def test_the_contract_s_torque_limits_bound_the_joints_of_plain_mujoco():
    """A policy trained with robot.torque_limits carries them in its contract: plain MuJoCo bounds each joint there,
    not at the MJCF's actuatorfrcrange (the A1's 20 / 55 N m)."""
    from leggedrl.tools.sim2sim import MujocoRobot

    contract = OmegaConf.to_container(OmegaConf.load(path_of("a1_rough") / "policy.yaml"), resolve=True)
    contract["joints"]["torque_limits"] = [1000.0 + j for j in range(12)]
    robot = MujocoRobot(contract)
    limited = robot.model.jnt_actfrcrange[robot.model.jnt_actfrclimited == 1]
    assert limited[:, 1].tolist() == [1000.0 + j for j in range(12)]
    assert limited[:, 0].tolist() == [-1000.0 - j for j in range(12)]
