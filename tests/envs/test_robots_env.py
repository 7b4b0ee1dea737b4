"""Every robot of conf/robot/ runs in LeggedEnv (MJWarp CPU backend): reset, steps, finite outputs."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from conftest import compose_cfg

ROBOTS = sorted(p.stem for p in (Path(__file__).resolve().parents[2] / "conf" / "robot").glob("*.yaml"))


@pytest.mark.parametrize("robot", ROBOTS)
def test_robot_steps_in_the_env(robot):
    from leggedrl.runtime.build import make_env

    env = make_env(compose_cfg("device=cpu", "num_envs=2", f"robot={robot}"), torch.device("cpu"))
    td = env.reset()
    joints = env.base_env.num_joints
    for _ in range(2):
        td["action"] = torch.zeros(2, joints)
        out, td = env.step_and_maybe_reset(td)
    assert out["next", "observation"].shape == (2, 12 + 3 * joints)
    assert torch.isfinite(out["next", "observation"]).all() and torch.isfinite(out["next", "reward"]).all()
    assert env.base_env.pop_episode_stats()["unstable_worlds"] == 0
