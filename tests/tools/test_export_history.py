"""A policy that takes an observation history: its checkpoint loads, its export records the history and computes
the actor's mean on the stacked input, evaluate stacks the history itself, and sim2sim, which builds one
observation per step, refuses it by name."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import CONF
from fresh_checkpoint import write_fresh_checkpoint
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from tensordict import TensorDict

from leggedrl.runtime.build import make_env
from leggedrl.tools.export import export
from leggedrl.tools.policy import (
    PolicyInput,
    history_length_of,
    load_exported,
    load_policy,
    nominal_env_config,
    refuse_history,
)

pytest.importorskip("onnx", reason="the ONNX export needs the onnx package (pip install onnx)")


@pytest.fixture(scope="module")
def history_checkpoint(tmp_path_factory):
    return write_fresh_checkpoint(
        tmp_path_factory.mktemp("history"), "terrain=flat", "obs_history=3", "env.latency.action_delay_steps=[0,2]"
    )


def test_the_export_records_the_history_and_takes_the_stacked_input(history_checkpoint, tmp_path):
    onnxruntime = pytest.importorskip("onnxruntime", reason="running an exported policy needs onnxruntime")
    policy = load_policy(history_checkpoint)
    assert (policy.obs_dim, history_length_of(policy.config)) == (3 * 48, 3)
    export(policy, tmp_path, torchscript=False)
    side = OmegaConf.to_container(OmegaConf.load(tmp_path / "policy.yaml"))
    assert side["input"]["size"] == 144
    assert side["observation"]["size"] == 48 and side["observation"]["history_length"] == 3
    assert "oldest first" in side["observation"]["history_rule"]
    assert max(c["stop"] for c in side["observation"]["components"].values()) == 48  # components: one frame
    latency = side["training"]["latency"]
    assert latency == {"action_delay_substeps": [0, 2], "observation_delay_steps": [0, 0]}

    obs = torch.randn(8, 144, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        expected = policy.actor(TensorDict({"observation": obs}, batch_size=[8]))["loc"]
    session = onnxruntime.InferenceSession(str(tmp_path / "policy.onnx"), providers=["CPUExecutionProvider"])
    (onnx_out,) = session.run(["action"], {"observation": obs.numpy()})
    np.testing.assert_allclose(onnx_out, expected.numpy(), atol=1e-5, rtol=0)
    exported = load_exported(tmp_path)
    assert exported.obs_dim == 144 and history_length_of(exported.config) == 3


def test_evaluate_feeds_a_history_policy_the_last_observations_oldest_first(history_checkpoint):
    """PolicyInput (evaluate's input on the bare env): after the reset every slot holds the first observation,
    then each step shifts one slot older and puts the newest last, as the training env's obs_history."""
    policy = load_policy(history_checkpoint)
    env = make_env(nominal_env_config(policy.config, 2), torch.device("cpu"), noise=False).base_env
    inputs = PolicyInput(policy)
    td = env.reset()
    first = td["observation"].clone()
    stacked = inputs.reset(td)
    assert stacked.shape == (2, 144) and torch.equal(stacked, first.repeat(1, 3))
    with torch.no_grad():
        td["action"] = policy.mean(stacked)
    td = env.step(td)["next"]
    second = td["observation"].clone()
    stacked = inputs.step(td)
    assert torch.equal(stacked, torch.cat([first, first, second], dim=1)) and not torch.equal(first, second)


def test_sim2sim_refuses_a_history_policy_by_name(history_checkpoint):
    pytest.importorskip("onnxruntime", reason="running an exported policy needs onnxruntime")
    from leggedrl.tools.sim2sim import sim2sim

    policy = load_policy(history_checkpoint)
    with pytest.raises(ValueError, match=r"sim2sim feeds .* takes the last 3 .*obs_history=3"):
        refuse_history(policy, "sim2sim")
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("sim2sim", overrides=[f"checkpoint={history_checkpoint}", "policy=null"])
    with pytest.raises(ValueError, match="sim2sim feeds the policy one observation"):
        sim2sim(cfg)
    refuse_history(load_exported("a1_rough"), "sim2sim")  # a shipped policy (no history) passes
