"""The termination breakdown of the episode statistics: why each finished episode ended, and which were staggered."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
import torch
from conftest import compose_cfg

from leggedrl.envs.episode_stats import TERMINATIONS, EpisodeStats
from leggedrl.runtime.build import make_collector, make_env


class ZeroPolicy(torch.nn.Module):
    def forward(self, td):
        td["action"] = torch.zeros(*td.batch_size, 12)
        return td


def test_finished_episodes_are_counted_per_reason():
    n = 5
    stats = EpisodeStats(["tracking"], torch.device("cpu"), {"nefc": 1}, num_envs=n)
    unstable = torch.tensor([False, True, False, False, False])
    no = torch.zeros(n, dtype=torch.bool)
    stats.count_unstable(unstable, no, torch.zeros(n, dtype=torch.int32), no)
    env = SimpleNamespace(
        reward_fn=SimpleNamespace(episode_sums=torch.ones(n, 1)),
        state=SimpleNamespace(
            episode_return=torch.ones(n),
            episode_length=torch.full((n,), 10),
            terminated=torch.tensor([True, True, False, False, True]),  # world 4 terminated but keeps running
        ),
    )
    stats.record(torch.tensor([True, True, True, True, False]), env)  # worlds 0-3 end
    out = stats.pop(episode_length_s=1.0)
    assert TERMINATIONS == ("base_contact", "time_out", "unstable")
    assert {k: out[f"termination/{k}"] for k in TERMINATIONS} == {"base_contact": 1, "time_out": 2, "unstable": 1}
    assert out["finished_episodes"] == 4
    assert stats.pop(1.0)["termination/time_out"] == 0  # read once per iteration, then cleared


def test_every_total_is_the_sum_over_the_finished_worlds():
    n = 6
    stats = EpisodeStats(["tracking", "torques"], torch.device("cpu"), {"nefc": 1, "hfield": 2}, num_envs=n)
    bits = torch.tensor([0, 1, 2, 3, 0, 2], dtype=torch.int32)
    overflowed = bits != 0
    at_fall = torch.tensor([False, False, False, False, True, False])
    stats.count_unstable(overflowed, overflowed, bits, at_fall)
    sums = torch.arange(2 * n, dtype=torch.float32).view(n, 2)
    env = SimpleNamespace(
        reward_fn=SimpleNamespace(episode_sums=sums),
        state=SimpleNamespace(
            episode_return=torch.arange(n, dtype=torch.float32) * 0.5,
            episode_length=torch.arange(n) * 100,
            terminated=torch.tensor([True, True, False, True, True, False]),  # unstable worlds terminate too
        ),
    )
    mask = torch.tensor([True, True, False, True, True, False])  # worlds 0, 1, 3, 4 end
    stats.record(mask, env)
    out = stats.pop(episode_length_s=2.0)
    ended = mask.nonzero().squeeze(1)
    assert out["finished_episodes"] == 4
    assert out["rew_tracking"] == sums[ended, 0].sum().item() / 4 / 2.0
    assert out["rew_torques"] == sums[ended, 1].sum().item() / 4 / 2.0
    assert out["mean_return"] == (0.0 + 0.5 + 1.5 + 2.0) / 4
    assert out["mean_episode_length"] == (0 + 100 + 300 + 400) / 4
    # worlds 1 and 3 ended unstable (which beats their termination), 0 and 4 by base contact
    assert {k: out[f"termination/{k}"] for k in TERMINATIONS} == {"base_contact": 2, "time_out": 0, "unstable": 2}
    assert out["unstable_worlds"] == 4 and out["overflow_worlds"] == 4 and out["hfield_overflow_at_fall"] == 1
    assert out["overflow_worlds/nefc"] == 2 and out["overflow_worlds/hfield"] == 3


def test_staggered_episodes_are_counted_until_each_world_has_ended_its_first():
    n = 3
    stats = EpisodeStats(["tracking"], torch.device("cpu"), {"nefc": 1}, num_envs=n)
    env = SimpleNamespace(
        reward_fn=SimpleNamespace(episode_sums=torch.ones(n, 1)),
        state=SimpleNamespace(
            episode_return=torch.ones(n), episode_length=torch.full((n,), 10), terminated=torch.zeros(n, dtype=bool)
        ),
    )
    stats.record(torch.tensor([True, False, False]), env)
    assert stats.pop(1.0)["staggered_episodes"] == 0  # no full reset staggered them
    stats.stagger()
    stats.record(torch.tensor([True, True, False]), env)  # worlds 0 and 1 end their staggered first episodes
    stats.record(torch.tensor([True, False, True]), env)  # world 0 a whole one, world 2 its staggered first
    out = stats.pop(1.0)
    assert out["finished_episodes"] == 4 and out["staggered_episodes"] == 3


@pytest.mark.parametrize("staggered", [True, False])
def test_a_runs_first_episodes_are_the_staggered_ones(staggered):
    """5-step episodes: each world's first ends within 5 steps, cut short when its counter was staggered."""
    cfg = compose_cfg(
        "device=cpu",
        "num_envs=4",
        "num_steps_per_env=12",
        "env.episode_length_s=0.1",
        f"env.random_initial_episode_length={str(staggered).lower()}",
    )
    env = make_env(cfg, torch.device("cpu"))
    collector = make_collector(cfg, env, ZeroPolicy(), torch.device("cpu"))
    env.base_env.pop_episode_stats()
    collector.rollout()
    first = env.base_env.pop_episode_stats()
    assert first["finished_episodes"] >= 4 * 2
    assert first["staggered_episodes"] == (4 if staggered else 0)
    collector.rollout()
    assert env.base_env.pop_episode_stats()["staggered_episodes"] == 0
