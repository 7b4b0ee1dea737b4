"""LeggedEnv on Warp's CPU backend: specs, observation layout, terminations, masked resets."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from leggedrl.envs.math_utils import quat_rotate_inverse


def full_reset(env):
    td = env.reset()
    env.state.episode_length.zero_()  # undo the random initial episode lengths for deterministic tests
    return td


def step(env, td, action=None):
    td["action"] = torch.zeros(env.num_envs, env.num_joints) if action is None else action
    return env.step_and_maybe_reset(td)


def test_specs(env):
    check_env_specs(env)
    assert env.observation_spec["observation"].shape == (4, 48)
    assert env.action_spec.shape == (4, 12)
    assert set(env.full_done_spec.keys()) == {"done", "terminated", "truncated"}


def test_observation_layout_and_scales_on_known_state(env):
    full_reset(env)
    q = torch.tensor([0.9238795, 0.0, 0.0, 0.3826834])  # 45 deg yaw
    env.sim.qpos[:, 3:7] = q
    env.sim.qpos[:, 7:] = env.default_joint_pos + 0.1
    env.sim.qvel[:, 0:3] = torch.tensor([1.0, 0.0, 0.2])  # world frame
    env.sim.qvel[:, 3:6] = torch.tensor([0.1, -0.2, 0.3])  # body frame
    env.sim.qvel[:, 6:] = 2.0
    env.state.actions.fill_(0.5)
    env.commands.values[:, :3] = torch.tensor([0.5, -0.25, 0.8])
    env._refresh_state()
    from leggedrl.envs.observations import write_observation

    obs = write_observation(env, env.obs_buf).clone()
    c = math.cos(math.pi / 4)
    np.testing.assert_allclose(obs[0, 0:3], [2.0 * c, -2.0 * c, 0.4], atol=1e-5)  # R^T v * 2.0
    np.testing.assert_allclose(obs[0, 3:6], [0.025, -0.05, 0.075], atol=1e-6)  # * 0.25
    np.testing.assert_allclose(obs[0, 6:9], [0.0, 0.0, -1.0], atol=1e-6)  # level base
    np.testing.assert_allclose(obs[0, 9:12], [1.0, -0.5, 0.2], atol=1e-6)  # (2, 2, 0.25)
    np.testing.assert_allclose(obs[0, 12:24], 0.1, atol=1e-6)
    np.testing.assert_allclose(obs[0, 24:36], 0.1, atol=1e-6)  # 2.0 * 0.05
    np.testing.assert_allclose(obs[0, 36:48], 0.5, atol=1e-6)
    assert list(env.obs_layout) == [
        "base_lin_vel",
        "base_ang_vel",
        "projected_gravity",
        "commands",
        "joint_pos",
        "joint_vel",
        "actions",
    ]


def test_an_action_with_a_graph_leaves_the_env_outside_autograd(env):
    """A policy run without no_grad hands the env actions that require grad; the env's buffers and outputs
    must not join that graph (the observation is written by out= operators that refuse it)."""
    td = full_reset(env)
    weight = torch.ones(1, requires_grad=True)
    td, _ = step(env, td, torch.full((env.num_envs, env.num_joints), 0.1) * weight)
    assert not td["next", "observation"].requires_grad
    assert not env.obs_buf.requires_grad and not env.state.actions.requires_grad


def test_base_velocities_match_mujoco_local_frame(env):
    """The free joint's angular velocity is already in the body frame; linear is rotated."""
    full_reset(env)
    rng = np.random.default_rng(0)
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    qvel6 = rng.normal(size=6)
    env.sim.qpos[:, 3:7] = torch.tensor(quat, dtype=torch.float32)
    env.sim.qvel[:, :6] = torch.tensor(qvel6, dtype=torch.float32)
    env._refresh_state()
    m = env.sim.mj_model
    d = mujoco.MjData(m)
    d.qpos[:] = env.sim.qpos[0].numpy()
    d.qvel[:] = env.sim.qvel[0].numpy()
    mujoco.mj_forward(m, d)
    local = np.zeros(6)
    # XBODY: the body's regular frame (BODY would be its inertial frame)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, env.info.base_body_id, local, 1)
    np.testing.assert_allclose(env.state.base_ang_vel[0].numpy(), local[:3], atol=1e-5)
    np.testing.assert_allclose(env.state.base_lin_vel[0].numpy(), local[3:], atol=1e-5)
    g = quat_rotate_inverse(torch.tensor(quat, dtype=torch.float32), torch.tensor([0.0, 0.0, -1.0]))
    np.testing.assert_allclose(env.state.projected_gravity[0].numpy(), g.numpy(), atol=1e-6)


@pytest.mark.slow
def test_robot_stands_on_default_pose_and_feet_carry_its_weight(env):
    td = full_reset(env)
    env.sim.qvel.zero_()
    for _ in range(100):  # 2 s: the drop from the spawn height has settled
        _, td = step(env, td)
    assert torch.all(env.state.base_pos[:, 2] > 0.2), env.state.base_pos[:, 2]
    weight = float(env.sim.mj_model.body_subtreemass[1]) * 9.81
    total_fz = env.state.foot_forces[..., 2].abs().sum(dim=1)
    np.testing.assert_allclose(total_fz.numpy(), weight, rtol=0.15)
    assert not env.state.terminated.any()


def test_truncated_at_time_out_and_true_final_observation(env):
    td = full_reset(env)
    env.state.episode_length[:] = torch.tensor([env.max_episode_length - 1, 0, 0, 0])
    out, nxt = step(env, td)
    assert out["next", "truncated"].squeeze(-1).tolist() == [True, False, False, False]
    assert not out["next", "terminated"].any()
    assert out["next", "done"].squeeze(-1).tolist() == [True, False, False, False]
    # "next" holds the final observation of world 0; the next root holds its reset observation
    assert torch.equal(out["next", "observation"][1:], nxt["observation"][1:])
    assert not torch.equal(out["next", "observation"][0], nxt["observation"][0])
    assert env.state.episode_length[0] == 0 and env.state.episode_length[1] == 1


def test_terminated_on_base_contact(env):
    td = full_reset(env)
    # world 2 starts upside down just above the ground: its base touches down at once
    env.sim.qpos[2, 2] = 0.07
    env.sim.qpos[2, 3:7] = torch.tensor([0.0, 1.0, 0.0, 0.0])
    env.sim.qvel.zero_()
    done_seen = False
    for _ in range(10):
        out, td = step(env, td)
        term = out["next", "terminated"].squeeze(-1)
        if term[2]:
            done_seen = True
            assert not out["next", "truncated"][2]
            break
    assert done_seen
    assert not term[[0, 1, 3]].any()


def test_masked_reset_leaves_other_worlds_untouched(env):
    td = full_reset(env)
    for _ in range(3):
        _, td = step(env, td, torch.randn(4, 12) * 0.3)
    before = env.sim.qpos.clone(), env.sim.qvel.clone(), env.commands.values.clone(), env.state.episode_length.clone()
    mask = torch.tensor([[False], [True], [False], [False]])
    env.reset(TensorDict({"_reset": mask}, batch_size=[4]))
    after = env.sim.qpos, env.sim.qvel, env.commands.values, env.state.episode_length
    keep = [0, 2, 3]
    for b, a in zip(before, after):
        assert torch.equal(b[keep], a[keep])
    assert env.state.episode_length[1] == 0
    assert abs(float(env.sim.qpos[1, 2]) - env.init_height) < 1e-6
    assert not torch.equal(before[0][1], env.sim.qpos[1])


def test_blow_up_is_detected_reset_and_counted(env):
    td = full_reset(env)
    env.pop_episode_stats()
    env.sim.qvel[3, 0] = float("nan")
    env.sim.qvel[2, 6] = 5e3  # finite but exploding
    out, td = step(env, td)
    assert out["next", "terminated"].squeeze(-1).tolist() == [False, False, True, True]
    assert torch.isfinite(out["next", "observation"]).all()
    assert torch.isfinite(out["next", "reward"]).all() and torch.all(out["next", "reward"][2:] == 0)
    assert torch.isfinite(env.sim.qvel).all() and env.sim.qvel.abs().max() < 1e3  # both were reset
    stats = env.pop_episode_stats()
    assert stats["unstable_worlds"] == 2.0
    assert all(abs(v) < 1.0 for k, v in stats.items() if k.startswith("rew_"))  # no absurd term rates


def test_unstable_worlds_are_the_non_finite_and_the_exploding(env):
    full_reset(env)
    env.sim.take_fatal_overflow()
    env.sim.qpos[0, 8] = float("inf")
    env.sim.qvel[1, 2] = float("nan")
    env.sim.qvel[2, 6] = -2e3  # finite but exploding
    env.sim.qvel[3, 6] = 999.0  # fast but not unstable
    unstable, _ = env._detect_unstable(torch.zeros(4, dtype=torch.bool))
    assert unstable.tolist() == [True, True, True, False]
    env.sim.qpos[0, 8] = float("nan")
    env.sim.qpos[1:, 0] = float("-inf")
    env.sim.qvel.zero_()
    assert env._detect_unstable(torch.zeros(4, dtype=torch.bool))[0].tolist() == [True, True, True, True]


def test_friction_is_randomised_per_world(env, cfg):
    lo, hi = cfg.env.domain_rand.friction_range
    geoms = torch.as_tensor(env.info.robot_geom_ids)
    f = env.sim.geom_friction[:, geoms, 0]
    assert torch.all((f >= lo) & (f <= hi))
    assert torch.all(f == f[:, :1])  # one coefficient per robot
    assert len(torch.unique(f[:, 0])) == 4
    ground = int(np.setdiff1d(np.arange(env.sim.mj_model.ngeom), env.info.robot_geom_ids)[0])
    assert torch.all(env.sim.geom_friction[:, ground, 0] == 1.0)


def test_pushes_set_base_velocity_at_the_interval(env):
    td = full_reset(env)
    env.state.episode_length[:] = torch.tensor([env.push_interval - 1, 0, 0, 0])
    step(env, td)
    v = env.sim.qvel[:, :2]
    assert torch.all(v[0].abs() <= env.domain_rand["max_push_vel_xy"])
    assert not torch.allclose(v[0], env.state.base_lin_vel[0, :2], atol=1e-4)


def test_commands_zero_small_and_respect_ranges(env):
    env.commands.resample(torch.ones(4, dtype=torch.bool))
    for _ in range(50):
        env.commands.resample(torch.ones(4, dtype=torch.bool))
        v = env.commands.values
        norm = torch.linalg.vector_norm(v[:, :2], dim=1)
        assert torch.all((norm == 0) | (norm > env.commands.zero_threshold))
        assert torch.all(v[:, :2].abs() <= 1.0) and torch.all(v[:, 3].abs() <= 3.14)
    keep = env.commands.values.clone()
    env.commands.resample(torch.tensor([True, False, False, False]))
    assert torch.equal(keep[1:], env.commands.values[1:])


def test_state_attributes_are_fixed_buffers_updated_in_place(env):
    """A reference to the env's state stays current across steps and resets (needed by graph mode)."""
    td = full_reset(env)
    held = env.state.base_lin_vel, env.state.joint_pos, env.state.foot_forces
    for _ in range(2):
        _, td = step(env, td, torch.randn(4, 12) * 0.3)
    env.reset(TensorDict({"_reset": torch.tensor([[True], [False], [False], [False]])}, batch_size=[4]))
    assert all(a is b for a, b in zip(held, (env.state.base_lin_vel, env.state.joint_pos, env.state.foot_forces)))
    expected = quat_rotate_inverse(env.sim.qpos[:, 3:7], env.sim.qvel[:, 0:3])
    torch.testing.assert_close(env.state.base_lin_vel, expected)
    torch.testing.assert_close(env.state.joint_pos, env.sim.qpos[:, 7:])


def test_joint_and_force_fields_are_views_of_the_sim_and_step_as_the_gathered_copies_did(monkeypatch):
    """The shipped robots' joints and force sensors are one run of columns each, so the state holds views of the
    sim's memory instead of gathering copies after every step and reset. ANYmal C (its actuator net reads the
    joints every substep) steps exactly as with the gathers, resets included."""
    from conftest import compose_cfg

    from leggedrl.envs.legged_env import LeggedEnv
    from leggedrl.runtime.build import make_env

    cfg = compose_cfg("device=cpu", "num_envs=4", "robot=anymal_c", "seed=3")

    def rollout():
        env = make_env(cfg, torch.device("cpu"), noise=False).base_env
        td, g, out = env.reset(), torch.Generator().manual_seed(0), []
        for i in range(30):
            action = torch.randn(4, 12, generator=g) * 2.0
            _, td = step(env, td, action)
            if i == 10:  # a masked reset inside the window
                td = env.reset(TensorDict({"_reset": torch.tensor([[True], [False], [True], [False]])}, [4]))
            out.append(torch.cat([td["observation"], env.state.foot_forces.flatten(1), env.state.torques], 1))
        return env, torch.stack(out)

    viewed, with_views = rollout()

    def in_sim_memory(env, name):
        sim = {t.untyped_storage().data_ptr() for t in (env.sim.qpos, env.sim.qvel, env.sim.sensordata)}
        return getattr(env.state, name).untyped_storage().data_ptr() in sim

    fields = ("joint_pos", "joint_vel", "foot_forces", "penalized_forces", "termination_forces")
    assert all(in_sim_memory(viewed, name) for name in fields)
    monkeypatch.setattr(LeggedEnv, "_sim_column_views", lambda self: {})
    gathered, with_gathers = rollout()
    assert not any(in_sim_memory(gathered, name) for name in fields)
    assert torch.equal(with_views, with_gathers)
    assert with_views[:, :, 12:24].abs().sum() > 0  # the joints moved


def test_buffer_overflow_is_detected_reset_and_counted_by_type():
    """Too few constraint rows for a standing A1's foot contacts: MJWarp flags NEFC in every world; the env
    terminates and resets those worlds and counts them, in total and per overflow type."""
    from conftest import compose_cfg

    from leggedrl.runtime.build import make_env

    env = make_env(compose_cfg("device=cpu", "num_envs=2", "env.buffers.njmax=4"), torch.device("cpu")).base_env
    td = full_reset(env)
    env.pop_episode_stats()
    terminated = torch.zeros(2, dtype=torch.bool)
    for _ in range(30):  # from the spawn height to the ground, after a random start of up to 0.5 m/s upwards
        out, td = step(env, td)
        ended = out["next", "terminated"].squeeze(-1)
        assert torch.all(out["next", "reward"].squeeze(-1)[ended] == 0)  # no reward from a wrong state
        terminated |= ended
    assert terminated.all()
    stats = env.pop_episode_stats()
    assert stats["overflow_worlds"] >= 2 and stats["overflow_worlds/nefc"] == stats["overflow_worlds"]
    assert stats["unstable_worlds"] == stats["overflow_worlds"]
    assert stats["overflow_worlds/hfield"] == 0  # the other types are counted apart


def test_an_overflow_names_the_setting_to_raise_and_a_size(caplog):
    from leggedrl.envs.buffer_probe import overflow_advice
    from leggedrl.envs.sim import BufferSizes

    lines = overflow_advice({"nefc": 3.0, "narrowphase": 0.0, "hfield": 1.0}, BufferSizes(nconmax=16, njmax=64))
    assert lines[0] == (
        "3 worlds overflowed MJWarp's nefc buffer: env.buffers.njmax=64 is too small, try env.buffers.njmax=128"
    )
    assert len(lines) == 2 and "hfield" in lines[1] and "not a buffer setting" in lines[1]


@pytest.mark.slow
@pytest.mark.parametrize("terrain", ["flat", "rough"])
def test_auto_buffers_come_from_a_probe_with_headroom(terrain, caplog):
    """env.buffers.*=auto: a short probe of this robot on this terrain sizes the buffers (twice the peak),
    and a run with them does not overflow."""
    import logging

    from conftest import compose_cfg

    from leggedrl.runtime.build import make_env

    tiny = (
        (
            "terrain.num_rows=2",
            "terrain.num_cols=5",
            "terrain.border_size=2.0",
            "terrain.max_init_level=1",
            "terrain.level_range=[0,1]",
        )
        if terrain == "rough"
        else ()
    )
    cfg = compose_cfg(
        "device=cpu", "num_envs=3", f"terrain={terrain}", *tiny, "env.buffers.nconmax=auto", "env.buffers.njmax=auto"
    )
    with caplog.at_level(logging.INFO, logger="leggedrl.runtime.build"):
        env = make_env(cfg, torch.device("cpu")).base_env
    message = next(r.getMessage() for r in caplog.records if "probe" in r.getMessage())
    peak_rows = int(message.split("njmax ")[1].split(" ")[0])
    assert env.sim.buffers.njmax == max(32, 2 * peak_rows) and peak_rows > 0
    td = full_reset(env)
    for _ in range(20):
        _, td = step(env, td)
    assert env.pop_episode_stats()["overflow_worlds"] == 0


def four_anymal_cs_with_probed_buffers(terrain: str):
    """Four ANYmal Cs on the two lowest levels of a 2 x 2 `terrain` preset, buffers sized by the probe."""
    from conftest import compose_cfg

    from leggedrl.runtime.build import make_env

    cfg = compose_cfg(
        "device=cpu",
        "num_envs=4",
        "robot=anymal_c",
        f"terrain={terrain}",
        "terrain.num_rows=2",
        "terrain.num_cols=2",
        "terrain.border_size=2.0",
        "terrain.max_init_level=1",
        "terrain.level_range=[0,1]",
        "env.buffers.nconmax=auto",
        "env.buffers.njmax=auto",
    )
    return make_env(cfg, torch.device("cpu")).base_env


@pytest.mark.slow
def test_auto_nconmax_holds_the_broadphase_pairs_of_a_robot_in_a_stairs_pit():
    """The contact pool also holds the broadphase's pairs: ANYmal C at the bottom of a stairs pit has more
    geoms inside the heightfield's box (16-18) than twice its contacts, and with a pool sized from the
    contacts alone MJWarp flagged a broadphase overflow in every world at every step."""
    env = four_anymal_cs_with_probed_buffers("stairs_up")
    td = full_reset(env)
    peak_pairs = 0
    for _ in range(10):
        _, td = step(env, td)
        peak_pairs = max(peak_pairs, int(env.sim.broadphase_pairs()))
    assert peak_pairs > 12 * env.num_envs  # the robots' geoms in the pit, whether they touch or not
    assert env.sim.buffers.nconmax * env.num_envs >= peak_pairs
    assert env.pop_episode_stats()["overflow_worlds/broadphase"] == 0


def test_a_robot_pairs_with_the_ground_through_each_geom_that_can_touch_it():
    """The pool's floor: geoms whose contype/conaffinity meet the world body's; a geom that collides with
    nothing, or only with other robot geoms, is no pair."""
    from leggedrl.envs.buffer_probe import ground_pairs_per_robot

    model = mujoco.MjModel.from_xml_string(
        """<mujoco><worldbody>
          <geom type="plane" size="5 5 0.1" contype="1" conaffinity="2"/>
          <body pos="0 0 1"><freejoint/>
            <geom size="0.1" contype="2" conaffinity="1"/>
            <geom size="0.1" pos="0.2 0 0" contype="0" conaffinity="1"/>
            <geom size="0.1" pos="0.4 0 0" contype="0" conaffinity="0"/>
            <geom size="0.1" pos="0.6 0 0" contype="4" conaffinity="4"/>
          </body></worldbody></mujoco>"""
    )
    assert ground_pairs_per_robot(model) == 2


@pytest.mark.slow
def test_auto_nconmax_probed_on_a_hill_top_holds_a_robot_that_walked_down_into_the_terrain():
    """A probe on the hills of stairs down sees few pairs (flailing ANYmal Cs keep most geoms above the
    terrain's box: 5 a world); with the pool sized from that (nconmax=10), every world of an evaluation
    overflowed once the robots had walked down the stairs. The pool's floor is a robot wholly inside."""
    from leggedrl.envs.buffer_probe import ground_pairs_per_robot

    env = four_anymal_cs_with_probed_buffers("stairs_down")
    sim = env.sim
    assert sim.buffers.nconmax >= 2 * ground_pairs_per_robot(sim.mj_model)
    full_reset(env)
    # 3.2 m down the stairs from the hill-top spawn, standing at the nominal height above the ground there
    base = sim.qpos[:, :3].clone()
    base[:, 0] += 3.2
    base[:, 2] = env.ground.heights(base[:, None, :2])[:, 0] + (
        sim.qpos[:, 2] - env.ground.heights(sim.qpos[:, None, :2])[:, 0]
    )
    sim.qpos[:, :3] = base
    sim.qvel.zero_()
    sim.take_fatal_overflow()
    sim.step()
    assert int(sim.broadphase_pairs()) > 12 * env.num_envs  # the robots are inside the terrain's box now
    assert not sim.take_fatal_overflow().any()


def test_the_substep_hook_is_refused_once_the_step_graph_is_recorded(env):
    """A hook set after the capture would never run on CUDA, so the simulation refuses it."""
    sim = env.sim
    hook, graph = sim.before_substep, sim._step_graph
    try:
        sim._step_graph = object()  # what a recorded (or warmed-up) CUDA step graph leaves there
        with pytest.raises(RuntimeError, match="before the first step"):
            sim.set_substep_hook(lambda: None)
        assert sim.before_substep is hook
    finally:
        sim._step_graph = graph


def test_a_heightfield_overflow_in_a_fall_is_a_fall_and_elsewhere_unstable():
    """MJWarp's heightfield overflow (a geom over more terrain prisms than it keeps: a base lying on the
    terrain) in a world whose base touches the ground ends that world as the fall it is, counted apart; the
    same overflow in a world still standing, or any other overflow, makes the world unstable. Where only
    termination geoms can overflow (ANYmal C's base), the overflow alone is a fall."""
    import dataclasses

    from conftest import compose_cfg

    from leggedrl.envs.legged_env import HFIELD_BIT
    from leggedrl.envs.sim import FATAL_OVERFLOW_BITS
    from leggedrl.runtime.build import make_env

    env = make_env(compose_cfg("device=cpu", "num_envs=4"), torch.device("cpu")).base_env
    full_reset(env)
    env.pop_episode_stats()
    nefc = FATAL_OVERFLOW_BITS["nefc"]
    env.sim.overflow.copy_(torch.tensor([HFIELD_BIT, HFIELD_BIT, HFIELD_BIT | nefc, 0], dtype=torch.int32))
    base_contact = torch.tensor([True, False, True, False])
    unstable, fell = env._detect_unstable(base_contact)
    assert unstable.tolist() == [False, True, True, False] and fell.tolist() == [True, False, True, False]
    stats = env.pop_episode_stats()
    assert stats["hfield_overflow_at_fall"] == 1
    assert stats["unstable_worlds"] == 2 and stats["overflow_worlds/hfield"] == 2 and stats["overflow_worlds/nefc"] == 1

    assert not env.info.hfield_overflow_is_a_fall  # the A1 on flat ground: no geom can overflow
    env.info = dataclasses.replace(env.info, hfield_overflow_is_a_fall=True)
    env.sim.overflow.copy_(torch.tensor([HFIELD_BIT, HFIELD_BIT, HFIELD_BIT | nefc, 0], dtype=torch.int32))
    unstable, fell = env._detect_unstable(base_contact)
    assert unstable.tolist() == [False, False, True, False] and fell.tolist() == [True, True, True, False]
    stats = env.pop_episode_stats()
    assert stats["hfield_overflow_at_fall"] == 2 and stats["unstable_worlds"] == 1


def test_the_geoms_that_can_overflow_a_heightfield_are_found_by_their_reach():
    """At most 2 (ceil(2 rbound / spacing) + 1)^2 prisms lie under a geom: a sphere of radius 0.2 over 0.1 m
    cells reaches 50 (MJWarp keeps 50, so it cannot overflow), one of 0.21 m reaches 72; a geom that does not
    collide with the heightfield is left out whatever its size."""
    import mujoco
    import numpy as np

    from leggedrl.envs.scene import hfield_overflow_geoms

    spec = mujoco.MjSpec()
    spec.add_hfield(name="ground", size=[2.0, 2.0, 0.5, 0.1], nrow=41, ncol=41, userdata=[0.0] * (41 * 41))
    spec.worldbody.add_geom(name="terrain", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="ground")
    for name, radius, contype in (("small", 0.2, 1), ("large", 0.21, 1), ("ghost", 0.5, 0)):
        body = spec.worldbody.add_body(name=name, pos=[0, 0, 1])
        body.add_freejoint()
        body.add_geom(
            name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0], contype=contype, conaffinity=contype
        )
    model = spec.compile()
    geoms = [i for i in range(model.ngeom) if model.geom_bodyid[i] != 0]
    np.testing.assert_allclose(2 * model.hfield_size[0, 0] / (model.hfield_ncol[0] - 1), 0.1)
    assert hfield_overflow_geoms(model, geoms) == ["large"]


def test_contact_parameters_reach_every_robot_geom_and_bad_ones_name_the_field():
    """env.physics.contact_solref / contact_solimp: MuJoCo takes the higher-priority geom's parameters for a
    contact, and the robot's geoms outrank the ground's, so setting them on the robot sets every contact's."""
    import numpy as np
    from conftest import compose_cfg

    from leggedrl.envs.scene import build_scene, plane_ground

    physics = ("env.physics.contact_solref=[0.005,1.0]", "env.physics.contact_solimp=[0.95,0.99,0.001,0.5,2]")
    cfg = compose_cfg(*physics)
    model, info = build_scene(cfg.robot, cfg.env.physics, plane_ground)
    robot = info.robot_geom_ids
    np.testing.assert_allclose(model.geom_solref[robot], np.tile([0.005, 1.0], (len(robot), 1)))
    np.testing.assert_allclose(model.geom_solimp[robot], np.tile([0.95, 0.99, 0.001, 0.5, 2.0], (len(robot), 1)))
    ground = [i for i in range(model.ngeom) if i not in set(robot)]
    assert (model.geom_priority[robot] > model.geom_priority[ground].max()).all()
    default = compose_cfg()
    model, _ = build_scene(default.robot, default.env.physics, plane_ground)
    np.testing.assert_allclose(model.geom_solref[robot], np.tile([0.02, 1.0], (len(robot), 1)))  # MuJoCo's own
    bad_values = (("contact_solref=[0.02]", "contact_solref"), ("contact_solimp=[0.99,0.9,0.001,0.5,2]", "solimp"))
    for bad, field in bad_values:
        bad_cfg = compose_cfg(f"env.physics.{bad}")
        with pytest.raises(ValueError, match=field):
            build_scene(bad_cfg.robot, bad_cfg.env.physics, plane_ground)


def test_sensors_run_in_the_last_substep_only_and_read_the_same_forces(cfg, monkeypatch):
    """The substeps before the last skip MJWarp's sensor stages; the contact forces the env reads after the
    step, and the whole trajectory, are those of sensors in every substep."""
    import mujoco_warp as mjw
    import warp as wp

    from leggedrl.runtime.build import make_env

    fast = make_env(cfg, torch.device("cpu"), noise=False).base_env
    every = make_env(cfg, torch.device("cpu"), noise=False).base_env

    def every_substep_with_sensors():  # the plain loop: sensors in every substep
        for _ in range(every.sim.decimation):
            mjw.step(every.sim.model, every.sim.data)

    every.sim._substeps = every_substep_with_sensors
    calls = []  # launches of MJWarp's contact-sensor kernel
    real_launch = wp.launch

    def counting_launch(kernel, *args, **kwargs):
        calls.extend(["sensor_contact"] if kernel.key == "_sensor_contact" else [])
        return real_launch(kernel, *args, **kwargs)

    monkeypatch.setattr(wp, "launch", counting_launch)
    torch.manual_seed(0)
    td_fast, td_every = full_reset(fast), full_reset(every)
    torch.manual_seed(1)
    actions = torch.randn(20, 4, 12) * 0.5
    for t in range(20):
        calls.clear()
        _, td_fast = step(fast, td_fast, actions[t])
        assert len(calls) == 1, "sensors should run in one substep of the fast env's step"
        _, td_every = step(every, td_every, actions[t])
        assert len(calls) == 1 + fast.sim.decimation
        assert torch.equal(fast.sim.sensordata, every.sim.sensordata), t
        assert torch.equal(fast.sim.qpos, every.sim.qpos), t
    assert float(fast.sim.sensordata.abs().sum()) > 0  # the feet carry the robot: forces were read


def test_the_buffer_probe_runs_many_worlds_on_cuda_and_few_on_the_cpu():
    """The peak of a world's constraint rows grows with the samples (a long tail): a 64-world probe chose an
    njmax that a 4096-robot ANYmal C run overflowed, so CUDA probes 1024 worlds; never more than the env has."""
    from leggedrl.runtime.build import probe_worlds

    assert probe_worlds(torch.device("cuda"), 4096) == 1024
    assert probe_worlds(torch.device("cuda", 0), 256) == 256
    assert probe_worlds(torch.device("cpu"), 4096) == 64
    assert probe_worlds("cpu", 3) == 3
