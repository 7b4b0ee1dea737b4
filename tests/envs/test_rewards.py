"""Each reward term against a hand computation on a synthetic state (no physics needed)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest
import torch

from leggedrl.envs.rewards import REWARD_TERMS, RewardFunction


def fake_env():
    commands = SimpleNamespace(velocity=torch.tensor([[1.0, 0.0, 0.5], [0.05, 0.0, 0.0]]))
    return SimpleNamespace(
        commands=commands,
        state=SimpleNamespace(  # the fields of envs/state.py RobotState that the terms read
            base_lin_vel=torch.tensor([[0.5, 0.5, 0.1], [0.0, 0.0, -0.2]]),
            base_ang_vel=torch.tensor([[0.1, -0.2, 0.0], [0.3, 0.0, 0.4]]),
            projected_gravity=torch.tensor([[0.1, 0.0, -0.99], [0.0, -0.2, -0.98]]),
            torques=torch.tensor([[1.0, -2.0], [0.0, 3.0]]),
            joint_pos=torch.tensor([[0.0, 1.2], [-1.1, 0.0]]),
            joint_vel=torch.tensor([[1.0, 2.0], [0.0, -1.0]]),
            last_joint_vel=torch.tensor([[0.0, 2.0], [1.0, -1.0]]),
            actions=torch.tensor([[0.5, 0.0], [1.0, 1.0]]),
            last_actions=torch.tensor([[0.0, 0.0], [0.0, 2.0]]),
            penalized_forces=torch.tensor([[[0.0, 0.0, 0.2], [0.0, 0.0, 0.05]], [[5.0, 0.0, 0.0], [0.0, 1.0, 0.0]]]),
            foot_forces=torch.tensor([[[0.0, 0.0, 120.0], [0.0, 0.0, 0.0]], [[0.0, 0.0, 30.0], [0.0, 0.0, 0.0]]]),
            feet_air_time=torch.tensor([[0.7, 0.2], [0.3, 0.9]]),
            first_contact=torch.tensor([[1.0, 0.0], [1.0, 1.0]]),
            base_height=torch.tensor([0.3, 0.2]),
            terminated=torch.tensor([False, True]),
        ),
        torque_limits=torch.tensor([1.5, 2.5]),
        default_joint_pos=torch.tensor([0.1, 1.0]),
        soft_joint_limits=torch.tensor([[-1.0, 1.0], [-1.0, 1.0]]),
        dt=0.02,
        reward_cfg={
            "tracking_sigma": 0.25,
            "soft_torque_limit": 1.0,
            "base_height_target": 0.25,
            "max_contact_force": 100.0,
        },
    )


EXPECTED = {
    # exp(-|cmd_xy - v_xy|^2 / 0.25)
    "tracking_lin_vel": [math.exp(-(0.25 + 0.25) / 0.25), math.exp(-(0.0025) / 0.25)],
    "tracking_ang_vel": [math.exp(-(0.25) / 0.25), math.exp(-(0.16) / 0.25)],
    "lin_vel_z": [0.01, 0.04],
    "ang_vel_xy": [0.01 + 0.04, 0.09],
    "orientation": [0.01, 0.04],
    "torques": [5.0, 9.0],
    "dof_vel": [5.0, 1.0],
    "dof_acc": [(1.0 / 0.02) ** 2, (1.0 / 0.02) ** 2],
    "action_rate": [0.25, 2.0],
    "collision": [1.0, 2.0],  # bodies above 0.1 N
    "termination": [0.0, 1.0],
    "dof_pos_limits": [0.2, 0.1],
    "torque_limits": [0.0, 0.5],
    "base_height": [0.0025, 0.0025],
    # (air_time - 0.5) on first contact, only when |cmd_xy| > 0.1
    "feet_air_time": [0.2, 0.0],
    "feet_contact_forces": [20.0, 0.0],
    "stand_still": [0.0, 1.2 + 1.0],
    "no_fly": [1.0, 1.0],
}


@pytest.mark.parametrize("name", sorted(REWARD_TERMS))
def test_term_matches_hand_computation(name):
    assert name in EXPECTED, f"add a hand computation for {name}"
    value = REWARD_TERMS[name](fake_env())
    torch.testing.assert_close(value, torch.tensor(EXPECTED[name]), rtol=1e-5, atol=1e-6)


def test_weighted_sum_scales_by_dt_clips_and_adds_termination_after_clip():
    env = fake_env()
    fn = RewardFunction(
        {"lin_vel_z": -1.0, "tracking_lin_vel": 0.0, "termination": -10.0},
        dt=0.02,
        only_positive=True,
        num_envs=2,
        device="cpu",
    )
    assert fn.names == ["lin_vel_z"]  # zero scales are dropped
    total = fn(env, valid=torch.tensor([True, True]))
    # -0.02 * v_z^2 clipped at 0, then -10 * 0.02 termination for world 1
    torch.testing.assert_close(total, torch.tensor([0.0, -0.2]))
    torch.testing.assert_close(fn.episode_sums, torch.tensor([[-0.0002, 0.0], [-0.0008, -0.2]]))


def test_invalid_worlds_get_no_reward_and_leave_episode_sums_untouched():
    env = fake_env()
    env.state.base_lin_vel[1, 2] = 1e6  # a blown-up world: finite but absurd
    fn = RewardFunction({"lin_vel_z": -1.0, "termination": -10.0}, 0.02, False, 2, "cpu")
    total = fn(env, valid=torch.tensor([True, False]))
    assert total[1] == 0 and torch.all(fn.episode_sums[1] == 0)
    torch.testing.assert_close(total[0], torch.tensor(-0.0002))


def test_unknown_reward_term_lists_the_valid_ones():
    with pytest.raises(ValueError, match="tracking_lin_vel"):
        RewardFunction({"tracking_speed": 1.0}, 0.02, True, 2, "cpu")
