"""`robot.torque_limits`: every drive's torque bound, in place of the MJCF joints' actuatorfrcrange."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import compose_cfg
from omegaconf import OmegaConf

from leggedrl.envs.scene import build_scene, plane_ground


def _scene(*overrides: str):
    cfg = compose_cfg("device=cpu", *overrides)
    return build_scene(OmegaConf.to_container(cfg.robot), OmegaConf.to_container(cfg.env.physics), plane_ground)


def test_null_keeps_the_mjcf_limits_and_a_number_or_mapping_replaces_them():
    _, a1 = _scene()
    assert a1.torque_limits.tolist() == [20.0, 55.0, 55.0] * 4  # hip, thigh, calf in the MJCF
    model, raised = _scene("robot=anymal_c", "robot.torque_limits=1000.0")
    assert raised.torque_limits.tolist() == [1000.0] * 12
    assert np.all(model.jnt_actfrcrange[model.jnt_actfrclimited == 1] == [-1000.0, 1000.0])
    _, per_joint = _scene("robot=anymal_c", "robot.torque_limits={HAA: 50.0, HFE: 60.0, KFE: 70.0}")
    assert per_joint.torque_limits.tolist() == [50.0, 60.0, 70.0] * 4


def test_a_limit_that_is_not_positive_or_matches_no_joint_is_named():
    with pytest.raises(ValueError, match=r"joint 'LF_HAA' gets 0.0; a limit must be > 0"):
        _scene("robot=anymal_c", "robot.torque_limits=0.0")
    with pytest.raises(ValueError, match=r"robot.torque_limits: no key matches joint 'LF_KFE'"):
        _scene("robot=anymal_c", "robot.torque_limits={HAA: 50.0, HFE: 60.0}")
