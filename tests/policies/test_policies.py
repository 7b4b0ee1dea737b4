"""The shipped policies: listed, found by name, loadable, in the current contract format, on their robot models."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
import torch

from leggedrl.policies import path_of, shipped
from leggedrl.tools.export import FORMAT, PACKAGE_ROOT
from leggedrl.tools.policy import load_exported

SHIPPED = ["a1_flat", "a1_rough", "anymal_b_rough", "anymal_c_rough", "cassie_rough"]


def test_shipped_lists_every_policy_folder():
    assert shipped() == SHIPPED
    assert (path_of("a1_rough") / "policy.onnx").is_file()


def test_an_unknown_name_is_an_error_naming_the_shipped_ones():
    with pytest.raises(ValueError, match=r"no shipped policy named 'a2_rough'.*'a1_rough'"):
        path_of("a2_rough")
    with pytest.raises(ValueError, match=r"neither a shipped policy .*'cassie_rough'"):
        load_exported("a2_rough")


@pytest.mark.parametrize("name", SHIPPED)
def test_a_shipped_policy_loads_and_matches_its_robot_model(name):
    pytest.importorskip("onnxruntime", reason="running an exported policy needs onnxruntime")
    policy = load_exported(name)
    contract = policy.contract
    assert contract["format"] == FORMAT
    assert set(contract["files"].values()) == {"policy.onnx"}  # the package ships no TorchScript
    assert (path_of(name) / "policy.onnx").stat().st_size <= 2 * 1024 * 1024
    robot = policy.config.env.robot.name
    assert name == f"{robot}_{policy.config.terrain.name}"
    # the robot model it was exported against is the one in the package (a changed MJCF fails here)
    mjcf = PACKAGE_ROOT / contract["robot"]["mjcf"]
    assert hashlib.sha256(mjcf.read_bytes()).hexdigest() == contract["robot"]["mjcf_sha256"]

    obs = torch.zeros(3, policy.obs_dim)
    action = policy.mean(obs)
    assert action.shape == (3, policy.action_dim) and action.dtype == torch.float32
    assert np.isfinite(action.numpy()).all()
