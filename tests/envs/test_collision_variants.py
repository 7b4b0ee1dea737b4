"""robot.collision=<variant>: named geoms of the MJCF edited or removed wherever the model is built."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import compose_cfg

from leggedrl.envs.collision_variants import apply_geom_edits
from leggedrl.envs.scene import ROBOTS_DIR, build_scene, plane_ground


def scene(*overrides: str):
    env = compose_cfg("robot=anymal_c", *overrides).env
    return build_scene(env.robot, env.physics, plane_ground)


def base_geoms(model: mujoco.MjModel, info) -> list[int]:
    return [g for g in range(model.ngeom) if model.geom_bodyid[g] == info.base_body_id]


def test_anymal_c_legged_gym_variant_has_the_reference_base_capsule():
    model, info = scene()
    assert len(base_geoms(model, info)) == 3 and len(info.termination_sensor_adr) == 3  # the shells' envelope
    model, info = scene("robot.collision=legged_gym")
    (base,) = base_geoms(model, info)
    assert model.geom_type[base] == mujoco.mjtGeom.mjGEOM_CAPSULE
    np.testing.assert_allclose(model.geom_size[base][:2], [0.1, 0.375])
    # along the base's x axis: the capsule's local z is mapped onto x
    axis = np.zeros(9)
    mujoco.mju_quat2Mat(axis, model.geom_quat[base])
    np.testing.assert_allclose(np.abs(axis.reshape(3, 3)[:, 2]), [1, 0, 0], atol=1e-9)
    assert len(info.termination_sensor_adr) == 1  # the removed shells are no longer sensed
    assert len(info.foot_sensor_adr) == 4 and len(info.penalized_sensor_adr) == 12


def test_a_bad_variant_geom_field_or_type_is_named_with_the_accepted_ones():
    with pytest.raises(ValueError, match=r"robot.collision='cylinder_base'.*accepted: \['legged_gym'\]"):
        scene("robot.collision=cylinder_base")
    spec = mujoco.MjSpec.from_file(str(ROBOTS_DIR / "anymal_c.xml"))
    with pytest.raises(ValueError, match=r"geom 'hull': the MJCF has no such geom; named geoms: \[.*'base'"):
        apply_geom_edits(spec, {"hull": None})
    with pytest.raises(ValueError, match=r"fields \['mass'\] are not editable"):
        apply_geom_edits(spec, {"base": {"mass": 3.0}})
    with pytest.raises(ValueError, match=r"type 'mesh'; accepted: \['box', 'capsule'"):
        apply_geom_edits(spec, {"base": {"type": "mesh"}})
    with pytest.raises(ValueError, match=r"removes every geom of robot.termination_geoms"):
        scene("+robot.collision_variants.bare={base:null,base_left:null,base_right:null}", "robot.collision=bare")
