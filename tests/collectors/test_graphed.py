"""GraphedCollector on the CPU: the same rollouts as the lean collector, no host reads, and state that a
CUDA graph can replay (no state tensor rebound by a step or a reset). The capture itself: tests/test_gpu.py."""

from __future__ import annotations

import pytest
import torch
from conftest import TINY_ROUGH, compose_cfg, count_host_reads
from tensordict import TensorDictBase

from leggedrl.collectors import GraphedCollector, LeanCollector
from leggedrl.envs.sync_free_reset import SyncFreeResetEnv
from leggedrl.recurrent import rollout_policy
from leggedrl.runtime.build import make_collector, make_env, make_training_graph

# 5-step episodes: every world ends (and is reset) several times within one 12-step rollout
SHORT = ("device=cpu", "num_envs=4", "num_steps_per_env=12", "env.episode_length_s=0.1")
# random per-world delays on both paths and a 3-step observation history (docs/history_latency.md)
LATENCY_HISTORY = (
    "env.latency.action_delay_steps=[0,6]",
    "env.latency.observation_delay_steps=[0,2]",
    "obs_history=3",
)
# every reset-time randomisation on (docs/randomization.md): redrawn for the reset worlds inside the rollout
RANDOMIZED = (
    "env.domain_rand.com_offset_range=[0.05,0.05,0.02]",
    "env.domain_rand.link_mass_scale_range=[0.8,1.2]",
    "env.domain_rand.kp_scale_range=[0.8,1.2]",
    "env.domain_rand.kd_scale_range=[0.8,1.2]",
    "env.domain_rand.motor_strength_range=[0.9,1.1]",
    "env.domain_rand.joint_friction_range=[0.0,0.3]",
    "env.domain_rand.armature_range=[0.0,0.01]",
)


def build(*overrides: str, seed: int = 0):
    cfg = compose_cfg(*SHORT, *overrides)
    torch.manual_seed(seed)
    env = make_env(cfg, torch.device("cpu"))
    graph = make_training_graph(cfg, env, torch.device("cpu"), seed=seed)
    return cfg, env, rollout_policy(graph.actor, graph.critic)  # the actor (and a recurrent critic's memory)


def test_default_collector_is_the_graphed_one():
    cfg, env, actor = build()
    assert isinstance(env, SyncFreeResetEnv)
    assert isinstance(make_collector(cfg, env, actor, torch.device("cpu")), GraphedCollector)


def test_same_rollouts_as_the_lean_collector():
    batches = {}
    for name, cls in (("graphed", GraphedCollector), ("lean", LeanCollector)):
        cfg, env, actor = build()
        collector = cls(env, actor, frames_per_batch=cfg.num_steps_per_env * cfg.num_envs)
        batches[name] = [collector.rollout().clone() for _ in range(2)]
    for graphed, lean in zip(batches["graphed"], batches["lean"]):
        assert set(graphed.keys(True, True)) == set(lean.keys(True, True))
        for key in lean.keys(True, True):
            torch.testing.assert_close(graphed[key], lean[key], msg=str(key))
    assert batches["graphed"][0]["next", "done"].sum() > 0  # resets happened inside the window


def _state_tensors(env) -> dict[str, torch.Tensor]:
    """Every tensor the env and its parts keep between steps, by a readable name."""
    base = env.base_env
    owners = {
        "env": base,
        "state": base.state,
        "ground": base.ground,
        "commands": base.commands,
        "rewards": base.reward_fn,
        "stats": base._stats,
        "sim": base.sim,
    }
    if base.actuator_net is not None:
        owners["actuator"] = base.actuator_net
    for name in ("action_delay", "observation_delay"):
        if getattr(base, name) is not None:
            owners[name] = getattr(base, name)
    if base.randomizer is not None:
        owners["randomizer"] = base.randomizer
    found = {}
    for owner_name, owner in owners.items():
        items = dict(vars(owner))
        if isinstance(owner, torch.nn.Module):
            items.update(dict(owner.named_buffers()))
        for name, value in items.items():
            if isinstance(value, torch.Tensor):
                found[f"{owner_name}.{name}"] = value
    for name, value in env.transform.named_buffers():  # the transforms' state (the observation history)
        found[f"transform.{name}"] = value
    return found


@pytest.mark.parametrize(
    "overrides",
    [
        (),
        TINY_ROUGH,
        ("robot=anymal_c",),
        LATENCY_HISTORY,
        ("robot=anymal_c", *LATENCY_HISTORY),
        RANDOMIZED,
        ("+robot/actuator=a1_dc_motor", *RANDOMIZED),
        ("env.critic_observation.enabled=true", "env.latency.observation_delay_steps=[0,2]"),
        (*TINY_ROUGH, "noise.height_scan_dropout.probability=0.3"),
        ("algo.policy.recurrent=lstm", "algo.policy.rnn_hidden=16"),
        ("algo.policy.recurrent=gru", "algo.policy.rnn_layers=2", "env.critic_observation.enabled=true"),
    ],
    ids=[
        "flat",
        "rough",
        "actuator_net",
        "latency_history",
        "actuator_net_latency_history",
        "randomized",
        "dc_motor",
        "privileged_critic",
        "height_scan_dropout",
        "recurrent_lstm",
        "recurrent_gru_privileged_critic",
    ],
)
def test_rollout_is_capturable(overrides):
    """What a CUDA graph needs: no host read in a rollout (with the real policy, resets, pushes and
    curriculum inside it), and every state tensor still the same memory afterwards (a graph replays
    the addresses it recorded: a rebound buffer would silently freeze or fork the state)."""
    cfg, env, actor = build(*overrides, "env.domain_rand.push_interval_s=0.04")
    collector = GraphedCollector(env, actor, frames_per_batch=cfg.num_steps_per_env * cfg.num_envs)
    collector.rollout()  # the first rollout allocates the storage
    before = {name: t.data_ptr() for name, t in _state_tensors(env).items()}
    batch: list[TensorDictBase] = []
    assert count_host_reads(lambda: batch.append(collector.rollout())) == 0
    after = _state_tensors(env)
    rebound = sorted(name for name, ptr in before.items() if name not in after or after[name].data_ptr() != ptr)
    assert rebound == []
    assert batch[0]["next", "done"].sum() > 0


def test_refuses_a_graph_without_the_sync_free_reset(monkeypatch):
    cfg, env, actor = build("sync_free_reset=false")
    monkeypatch.setattr(type(env), "device", property(lambda self: torch.device("cuda")))
    with pytest.raises(ValueError, match="SyncFreeResetEnv"):
        GraphedCollector(env, actor, frames_per_batch=cfg.num_steps_per_env * cfg.num_envs)
