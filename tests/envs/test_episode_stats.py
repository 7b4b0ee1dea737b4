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
