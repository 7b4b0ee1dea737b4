"""The privileged critic observation: its own entry and spec, what each term holds, the critic reads it."""

from __future__ import annotations

import pytest
import torch
from conftest import compose_cfg
from torchrl.envs.utils import check_env_specs

from leggedrl.envs.critic_observations import CRITIC_TERMS
from leggedrl.runtime.build import make_env, make_training_graph

ON = ("device=cpu", "num_envs=3", "env.critic_observation.enabled=true", "env.domain_rand.added_mass_range=[1.5,1.5]")


def test_entry_spec_and_terms():
    # with the observation noise; spawned in the default pose at rest, no resets or pushes while settling
    quiet = (
        "env.random_initial_episode_length=false",
        "env.domain_rand.push_robots=false",
        "env.init_state.joint_pos_scale_range=[1.0,1.0]",
        "env.init_state.base_vel_range=0.0",
    )
    env = make_env(compose_cfg(*ON, *quiet), torch.device("cpu"))
    base = env.base_env
    feet = base.state.foot_forces.shape[1]
    obs_dim = env.observation_spec["observation"].shape[-1]
    assert env.observation_spec["critic_observation"].shape == (3, obs_dim + 1 + 1 + feet + 3 * feet)
    check_env_specs(env)
    td = env.reset()
    for _ in range(30):  # settle on the ground
        td["action"] = torch.zeros(3, base.num_joints)
        _, td = env.step_and_maybe_reset(td)
    critic = td["critic_observation"]
    clean, friction, mass = critic[:, :obs_dim], critic[:, obs_dim], critic[:, obs_dim + 1]
    torch.testing.assert_close(clean, base.obs_buf)  # the policy term is the noise-free observation
    assert not torch.allclose(td["observation"], clean)  # the actor's copy got the noise
    robot_geom = int(base.info.robot_geom_ids[0])
    torch.testing.assert_close(friction, base.sim.geom_friction[:, robot_geom, 0])
    assert 0.5 <= friction.min() and friction.max() <= 1.25  # the paper's range
    torch.testing.assert_close(mass, torch.full((3,), 1.5))
    contact = critic[:, obs_dim + 2 : obs_dim + 2 + feet]
    assert torch.equal(contact, torch.ones(3, feet))  # a robot standing on its feet


def test_the_critic_reads_it_and_the_actor_does_not(tmp_path):
    from leggedrl.train import train

    cfg = compose_cfg(*ON)
    env = make_env(cfg, torch.device("cpu"))
    graph = make_training_graph(cfg, env, torch.device("cpu"))
    assert graph.critic.in_keys == ["critic_observation"] and graph.actor.in_keys == ["observation"]
    tiny = ("num_steps_per_env=4", "algo.update.num_minibatches=2", "algo.update.num_epochs=1", "max_iterations=2")
    metrics = train(compose_cfg(*ON, *tiny, "logger=none"), tmp_path / "run")
    assert metrics["Loss/value_function"] == metrics["Loss/value_function"]  # finite, trained through the entry


def test_off_by_default_and_unknown_terms_are_named():
    env = make_env(compose_cfg("device=cpu", "num_envs=2"), torch.device("cpu"))
    assert "critic_observation" not in env.observation_spec.keys()
    with pytest.raises(Exception, match=r"unknown \['wind'\]") as refused:  # Hydra wraps the ValueError
        make_env(compose_cfg(*ON, "env.critic_observation.terms=[policy,wind]"), torch.device("cpu"))
    assert str(sorted(CRITIC_TERMS)) in str(refused.value)


def test_a_blown_up_world_leaves_the_critic_observation_finite_and_the_others_untouched():
    """As the policy's observation: NaN or huge contact forces of an exploded world (which the env then resets and
    counts) are zeroed or clipped, so they cannot poison the critic's batch through GAE."""
    base = make_env(compose_cfg(*ON), torch.device("cpu")).base_env
    base.reset()
    before = base.critic_obs.write(base).clone()
    base.sim.sensordata[0] = float("nan")
    base.sim.sensordata[1] = 1e9
    after = base.critic_obs.write(base)
    assert torch.isfinite(after).all() and after.abs().max() <= base.clip_observations
    torch.testing.assert_close(after[2], before[2])
