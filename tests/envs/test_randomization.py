"""Reset-time domain randomisation (leggedrl/envs/randomization.py): off changes nothing, on each family
is drawn in its range per world, a masked reset redraws only the reset worlds, the physics uses the
values, and bad ranges are refused with the key named."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import warp as wp
from conftest import compose_cfg
from tensordict import TensorDict

from leggedrl.envs import randomization
from leggedrl.envs.randomization import RESET_KEYS, check_domain_rand

ALL_ON = (
    "env.domain_rand.com_offset_range=[0.05,0.04,0.02]",
    "env.domain_rand.link_mass_scale_range=[0.8,1.2]",
    "env.domain_rand.kp_scale_range=[0.8,1.2]",
    "env.domain_rand.kd_scale_range=[0.5,1.5]",
    "env.domain_rand.motor_strength_range=[0.9,1.1]",
    "env.domain_rand.joint_friction_range=[0.0,0.5]",
    "env.domain_rand.armature_range=[0.001,0.01]",
)
NEW_FIELDS = ("body_ipos", "body_inertia", "dof_frictionloss", "dof_armature", "actuator_gainprm", "actuator_biasprm")


def make(*overrides: str, num_envs: int = 4):
    from leggedrl.runtime.build import make_env

    cfg = compose_cfg("device=cpu", f"num_envs={num_envs}", *overrides)
    return make_env(cfg, torch.device("cpu"), noise=False).base_env


@pytest.fixture(scope="module")
def randomized():
    env = make(*ALL_ON)
    env.reset()
    return env


def model_fields(env) -> dict[str, torch.Tensor]:
    return {name: wp.to_torch(getattr(env.sim.model, name)).clone() for name in (*NEW_FIELDS, "body_mass")}


def test_off_by_default_and_then_nothing_is_batched_or_drawn(env, monkeypatch):
    """The default config: no randomiser, the model batched as before (friction and mass only), and a
    rollout with resets never reaches this module (so the generator's draws are those of before)."""
    assert all(compose_cfg().env.domain_rand[key] is None for key in RESET_KEYS)
    assert env.randomizer is None
    for name in NEW_FIELDS:
        assert wp.to_torch(getattr(env.sim.model, name)).shape[0] == 1, name  # shared by all worlds
    assert env.sim.body_mass.shape[0] == env.num_envs

    def refuse(*args, **kwargs):
        raise AssertionError("a randomisation ran while every range is off")

    for name in ("randomize_base_com", "randomize_link_masses", "randomize_dof_values", "uniform", "write_masked"):
        monkeypatch.setattr(randomization, name, refuse)
    before = model_fields(env)
    td = env.reset()
    env.state.episode_length[:2] = env.max_episode_length - 1  # two worlds time out and are reset inside
    for _ in range(3):
        td["action"] = torch.zeros(env.num_envs, env.num_joints)
        _, td = env.step_and_maybe_reset(td)
    for name, value in model_fields(env).items():
        assert torch.equal(value, before[name]), name


def test_each_family_is_drawn_per_world_within_its_range(randomized):
    env, m = randomized, randomized.sim.mj_model
    base, dofs = env.info.base_body_id, env._qvel_idx
    f = model_fields(env)
    offset = f["body_ipos"][:, base] - torch.as_tensor(m.body_ipos[base], dtype=torch.float32)
    assert torch.all(offset.abs() <= torch.tensor([0.05, 0.04, 0.02]) + 1e-6)
    others = [b for b in range(m.nbody) if b != base]
    nominal_others = torch.as_tensor(m.body_ipos[others], dtype=torch.float32)
    assert torch.equal(f["body_ipos"][:, others], nominal_others.expand(4, -1, -1))
    mass_scale = f["body_mass"][:, 1:] / torch.as_tensor(m.body_mass[1:], dtype=torch.float32)
    assert torch.all((mass_scale >= 0.8 - 1e-6) & (mass_scale <= 1.2 + 1e-6))
    inertia_scale = f["body_inertia"][:, 1:] / torch.as_tensor(m.body_inertia[1:], dtype=torch.float32)
    torch.testing.assert_close(inertia_scale, mass_scale.unsqueeze(-1).expand(-1, -1, 3))  # same factor
    assert torch.all(f["body_mass"][:, 0] == 0.0)  # the world body
    for name, (lo, hi) in (("dof_frictionloss", (0.0, 0.5)), ("dof_armature", (0.001, 0.01))):
        joint_values = f[name][:, dofs]
        assert torch.all((joint_values >= lo) & (joint_values <= hi)), name
        assert torch.all(f[name][:, :6] == 0.0), name  # the floating base's dofs keep the MJCF's zero
    kp, kd = torch.as_tensor(env.info.kp, dtype=torch.float32), torch.as_tensor(env.info.kd, dtype=torch.float32)
    gain, bias = f["actuator_gainprm"], f["actuator_biasprm"]
    kp_factor, kd_factor = gain[..., 0] / kp, -bias[..., 2] / kd  # kp scale x strength, kd scale x strength
    assert torch.all((kp_factor >= 0.8 * 0.9 - 1e-5) & (kp_factor <= 1.2 * 1.1 + 1e-5))
    assert torch.all((kd_factor >= 0.5 * 0.9 - 1e-5) & (kd_factor <= 1.5 * 1.1 + 1e-5))
    assert torch.equal(bias[..., 1], -gain[..., 0])  # the servo still tracks its target: force = kp (q* - q)
    for values in (offset[:, 0], mass_scale[:, 0], f["dof_frictionloss"][:, dofs[0]], kp_factor[:, 0]):
        assert len(torch.unique(values)) == 4  # one draw per world


def test_a_masked_reset_redraws_the_reset_worlds_only(randomized):
    env = randomized
    before = model_fields(env)
    mask = torch.tensor([False, True, False, True])
    env.reset(TensorDict({"_reset": mask.view(4, 1)}, batch_size=[4]))
    after = model_fields(env)
    for name in before:
        assert torch.equal(after[name][~mask], before[name][~mask]), name
        assert not torch.equal(after[name][mask], before[name][mask]), name


def test_the_physics_carries_the_drawn_masses():
    """Heavier links, heavier robot: the feet of a standing A1 carry 1.3 x its MJCF weight."""
    env = make("env.domain_rand.link_mass_scale_range=[1.3,1.3]", num_envs=2)
    td = env.reset()
    env.state.episode_length.zero_()
    env.sim.qvel.zero_()
    for _ in range(75):
        td["action"] = torch.zeros(2, 12)
        _, td = env.step_and_maybe_reset(td)
    weight = 1.3 * float(env.sim.mj_model.body_subtreemass[1]) * 9.81
    np.testing.assert_allclose(env.state.foot_forces[..., 2].abs().sum(dim=1).numpy(), weight, rtol=0.1)


def test_torque_motors_take_the_strength_as_their_gain_and_a_dc_motor_its_gain_scales():
    env = make(
        "+robot/actuator=a1_dc_motor",
        "env.domain_rand.kp_scale_range=[0.8,1.2]",
        "env.domain_rand.motor_strength_range=[0.9,1.1]",
        num_envs=3,
    )
    env.reset()
    gain, bias = env.sim.batched_view("actuator_gainprm"), wp.to_torch(env.sim.model.actuator_biasprm)
    assert torch.all((gain[..., 0] >= 0.9) & (gain[..., 0] <= 1.1)) and len(torch.unique(gain[:, 0, 0])) == 3
    assert bias.shape[0] == 1 and torch.all(bias == 0.0)  # torque motors have no bias; left unbatched
    kp_scale = env.actuator_net.kp / torch.as_tensor(env.info.kp, dtype=torch.float32)
    assert torch.all((kp_scale >= 0.8) & (kp_scale <= 1.2)) and len(torch.unique(kp_scale[:, 0])) == 3
    assert torch.all(env.actuator_net.kd == torch.as_tensor(env.info.kd, dtype=torch.float32))  # kd: off


def test_gain_scales_need_gains():
    with pytest.raises(Exception, match="kp_scale_range / kd_scale_range need gains.*'lstm' drive"):
        make("robot=anymal_c", "env.domain_rand.kd_scale_range=[0.9,1.1]", num_envs=1)


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("kp_scale_range", [1.2, 0.8], r"kp_scale_range=\[1.2, 0.8\]: low > high"),
        ("motor_strength_range", [0.0, 1.0], r"motor_strength_range=\[0.0, 1.0\]: scales must be > 0"),
        ("joint_friction_range", [-0.1, 0.1], r"joint_friction_range=\[-0.1, 0.1\]: values must be >= 0"),
        ("armature_range", [0.1], r"armature_range=\[0.1\]: expected \[low, high\] or null"),
        ("com_offset_range", [0.05, 0.05], r"com_offset_range=\[0.05, 0.05\]: give one or three"),
    ],
)
def test_bad_ranges_are_refused_naming_the_key(key, value, message):
    with pytest.raises(ValueError, match=message):
        check_domain_rand({key: value})


def test_a_robot_file_overrides_the_ranges():
    from leggedrl.runtime.config import apply_robot_overrides

    cfg = apply_robot_overrides(compose_cfg("+robot.domain_rand_overrides.kd_scale_range=[0.9,1.1]"))
    assert list(cfg.env.domain_rand.kd_scale_range) == [0.9, 1.1]
    assert cfg.env.domain_rand.kp_scale_range is None and list(cfg.env.domain_rand.friction_range) == [0.5, 1.25]
    with pytest.raises(Exception, match="kp_scale_rnge"):
        compose_cfg("env.domain_rand.kp_scale_rnge=[0.9,1.1]")  # the schema knows the keys
