"""`env.physics.base_contact`: geometry takes the base out of the collision and finds its touch of the ground by
geometry; auto (the default) chooses it on heightfields for box and capsule bases."""

from __future__ import annotations

import mujoco
import pytest
import torch
from conftest import compose_cfg
from omegaconf import OmegaConf

from leggedrl.envs.scene import build_scene, plane_ground

SMALL = (
    "device=cpu",
    "num_envs=16",
    "terrain=rough",
    "terrain.num_rows=3",
    "terrain.num_cols=5",
    "terrain.border_size=2.0",
    "terrain.level_range=[0,2]",
    "terrain.max_init_level=2",
)
STEPS = 60


def _rollout(robot: str, mode: str, actions: torch.Tensor):
    """Per step: terminated (T, N) and the base positions (T, N, 3), under fixed actions."""
    from leggedrl.runtime.build import make_env

    cfg = compose_cfg(*SMALL, f"robot={robot}", f"env.physics.base_contact={mode}")
    env = make_env(cfg, torch.device("cpu"), noise=False).base_env
    td = env.reset()
    terminated, base_pos = [], []
    for t in range(len(actions)):
        td.set("action", actions[t])
        out, td = env.step_and_maybe_reset(td)
        terminated.append(out["next", "terminated"].reshape(-1).clone())
        base_pos.append(env.state.base_pos.clone())
    return env, torch.stack(terminated), torch.stack(base_pos)


def _first(terminated: torch.Tensor) -> list[int]:
    steps = terminated.shape[0]
    return [int(torch.nonzero(col)[0]) if col.any() else steps for col in terminated.T]


@pytest.mark.parametrize("robot", ["a1", "anymal_c"])  # a box base; a box and two capsules
def test_by_geometry_the_base_does_not_collide_and_ends_an_episode_no_later_than_its_contact_force(robot):
    """Until a world's base first touches the ground the two modes run the same physics (the base has no contact in
    either); from there the geometric test ends the episode at the same step as the 1 N force rule, or earlier where
    the base is inside the ground but its contact carries no force (a base moving out of a step's edge)."""
    actions = torch.randn(STEPS, 16, 12, generator=torch.Generator().manual_seed(0)) * 2.0
    force_env, force_done, force_pos = _rollout(robot, "force", actions)
    geometry_env, geometry_done, geometry_pos = _rollout(robot, "geometry", actions)

    model = geometry_env.sim.mj_model
    touch = geometry_env.info.touch_geoms
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in touch]
    assert names == list(compose_cfg(f"robot={robot}").robot.termination_geoms), names
    assert all(model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0 for g in touch)
    assert geometry_env.info.termination_sensor_adr.size == 0
    assert force_env.info.termination_sensor_adr.size == len(touch)

    by_force, by_geometry = _first(force_done), _first(geometry_done)
    ended = [w for w in range(16) if by_force[w] < STEPS]
    assert len(ended) >= 5, f"only {len(ended)} of 16 random-action robots fell in {STEPS} steps: too few to compare"
    for w in range(16):
        assert by_geometry[w] <= by_force[w], f"world {w}: geometry ended it at {by_geometry[w]}, force {by_force[w]}"
        same = min(by_geometry[w], by_force[w])  # the steps before the first end, identical physics
        torch.testing.assert_close(geometry_pos[:same, w], force_pos[:same, w], rtol=0, atol=1e-5)
    assert sum(by_geometry[w] == by_force[w] for w in ended) >= 0.7 * len(ended), (by_force, by_geometry)


def test_geometry_refuses_a_termination_geom_that_is_neither_a_box_nor_a_capsule():
    cfg = compose_cfg("device=cpu", "robot=cassie", "env.physics.base_contact=geometry")
    robot, physics = OmegaConf.to_container(cfg.robot), OmegaConf.to_container(cfg.env.physics)
    with pytest.raises(ValueError, match=r"shapes \['box', 'capsule'\].*geom 'pelvis' of type 'sphere'.*=force for it"):
        build_scene(robot, physics, plane_ground)


def test_an_unknown_base_contact_is_named_with_the_accepted_ones():
    cfg = compose_cfg("device=cpu")
    robot, physics = OmegaConf.to_container(cfg.robot), OmegaConf.to_container(cfg.env.physics)
    physics["base_contact"] = "sideways"
    with pytest.raises(ValueError, match=r"base_contact='sideways' is not one of \['auto', 'force', 'geometry'\]"):
        build_scene(robot, physics, plane_ground)


def _tiny_heightfield(spec: mujoco.MjSpec) -> None:
    spec.add_hfield(name="ground", size=[2.0, 2.0, 0.2, 0.1], nrow=3, ncol=3, userdata=[0.0] * 9)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="ground")


@pytest.mark.parametrize(
    "robot, ground, by_geometry",
    [
        ("a1", _tiny_heightfield, True),
        ("anymal_c", _tiny_heightfield, True),
        ("a1", plane_ground, False),  # one primitive test against a plane: nothing to save
        ("cassie", _tiny_heightfield, False),  # a sphere pelvis: the kernel tests boxes and capsules
    ],
    ids=["a1_heightfield", "anymal_c_heightfield", "a1_plane", "cassie_heightfield"],
)
def test_auto_finds_the_base_contact_by_geometry_on_heightfields_for_box_and_capsule_bases(robot, ground, by_geometry):
    cfg = compose_cfg("device=cpu", f"robot={robot}")
    assert cfg.env.physics.base_contact == "auto"  # the default
    robot_cfg, physics = OmegaConf.to_container(cfg.robot), OmegaConf.to_container(cfg.env.physics)
    model, info = build_scene(robot_cfg, physics, ground)
    assert bool(info.touch_geoms) == by_geometry
    assert (info.termination_sensor_adr.size == 0) == by_geometry
    termination = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in cfg.robot.termination_geoms]
    assert all((model.geom_contype[g] == 0) == by_geometry for g in termination)
