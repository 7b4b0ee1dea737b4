"""The termination breakdown of the episode statistics: why each finished episode ended."""

from __future__ import annotations

from types import SimpleNamespace

import torch

from leggedrl.envs.episode_stats import TERMINATIONS, EpisodeStats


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
