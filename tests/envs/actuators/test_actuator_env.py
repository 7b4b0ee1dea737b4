"""The LSTM actuator network driving ANYmal C inside the env (robot=anymal_c)."""

from __future__ import annotations

import pytest
import torch
from conftest import compose_cfg
from tensordict import TensorDict


@pytest.fixture(scope="module")
def anymal():
    from leggedrl.runtime.build import make_env

    return make_env(
        compose_cfg("device=cpu", "num_envs=3", "robot=anymal_c"), torch.device("cpu"), noise=False
    ).base_env


@pytest.mark.slow
def test_actuator_net_holds_anymal_standing(anymal):
    env = anymal
    assert env.actuator_net is not None
    td = env.reset()
    env.state.episode_length.zero_()
    env.sim.qvel.zero_()
    for _ in range(50):  # 1 s
        td["action"] = torch.zeros(3, 12)
        _, td = env.step_and_maybe_reset(td)
    assert not env.state.terminated.any()
    assert torch.all(env.state.base_pos[:, 2] > 0.4), env.state.base_pos[:, 2]
    # the motors apply the net's torque (servos are plain torque motors with the net on)
    assert env.state.torques.abs().max() > 1.0


def test_hidden_state_resets_only_for_reset_worlds(anymal):
    env = anymal
    td = env.reset()
    for _ in range(3):
        td["action"] = torch.randn(3, 12) * 0.2
        _, td = env.step_and_maybe_reset(td)
    h, c = env.actuator_net.hidden.clone(), env.actuator_net.cell.clone()
    assert h.abs().sum() > 0
    env.reset(TensorDict({"_reset": torch.tensor([[False], [True], [False]])}, batch_size=[3]))
    j = env.num_joints
    rows = torch.arange(3).repeat_interleave(j)  # state rows are env-major (env, joint)
    for before, after in ((h, env.actuator_net.hidden), (c, env.actuator_net.cell)):
        assert torch.all(after[:, rows == 1] == 0)
        assert torch.equal(after[:, rows != 1], before[:, rows != 1])
