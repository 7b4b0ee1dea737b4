"""SyncFreeResetEnv resets exactly the done worlds, like TorchRL's maybe_reset, without reading the device."""

from __future__ import annotations

import pytest
import torch
from conftest import compose_cfg, count_host_reads
from torch.utils._python_dispatch import TorchDispatchMode

from leggedrl.envs.sync_free_reset import SyncFreeResetEnv
from leggedrl.runtime.build import make_collector, make_env

# 5-step episodes that all end by time-out together: every world finishes 4 episodes in 20 steps
SHORT = (
    "device=cpu",
    "num_envs=4",
    "num_steps_per_env=20",
    "env.episode_length_s=0.1",
    "env.random_initial_episode_length=false",
)


def build(*overrides: str):
    cfg = compose_cfg(*SHORT, *overrides)
    return cfg, make_env(cfg, torch.device("cpu"))


class ZeroPolicy(torch.nn.Module):
    def forward(self, td):
        td["action"] = torch.zeros(*td.batch_size, 12)
        return td


class CountTensorsFromPythonData(TorchDispatchMode):
    """`torch.tensor(python_value, device=...)` (`aten.lift_fresh`): on CUDA a blocking host-to-device
    copy, which `torch.cuda.set_sync_debug_mode("error")` refuses."""

    def __init__(self):
        super().__init__()
        self.count = 0

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        self.count += func is torch.ops.aten.lift_fresh.default
        return func(*args, **(kwargs or {}))


def test_make_env_picks_the_wrapper_by_config():
    assert isinstance(build()[1], SyncFreeResetEnv)  # the default: the CUDA-graph rollout needs it
    assert not isinstance(build("sync_free_reset=false")[1], SyncFreeResetEnv)


@pytest.mark.parametrize("sync_free", [False, True])
def test_rollout_host_reads_and_episode_count(sync_free):
    cfg, env = build(f"sync_free_reset={str(sync_free).lower()}")
    collector = make_collector(cfg, env, ZeroPolicy(), torch.device("cpu"))
    env.base_env.pop_episode_stats()
    batches, from_python = [], CountTensorsFromPythonData()
    with from_python:
        reads = count_host_reads(lambda: batches.append(collector.rollout().clone()))
    if sync_free:
        assert reads == 0 and from_python.count == 0
    else:
        assert reads >= cfg.num_steps_per_env  # TorchRL's any_done, at least once a step
    # the masked reset of worlds that are not done counts no episode and resets nothing
    assert env.base_env.pop_episode_stats()["finished_episodes"] == 4 * 4
    batch = batches[0]
    assert batch["next", "truncated"].sum() == 16 and not batch["next", "terminated"].any()
    # a world's step counter restarts after each time-out: the carrier's done flags were cleared
    assert not batch["done"].any()


def test_maybe_reset_touches_only_the_done_worlds():
    _, env = build("sync_free_reset=true")
    carrier = env.reset()
    for _ in range(3):
        _, carrier = env.step_and_maybe_reset(carrier.set("action", torch.zeros(4, 12)))
    base = env.base_env
    qpos, length, obs = base.sim.qpos.clone(), base.state.episode_length.clone(), carrier["observation"].clone()

    nothing_done = carrier.clone()
    env.maybe_reset(nothing_done)
    assert torch.equal(nothing_done["observation"], obs)
    assert torch.equal(base.sim.qpos, qpos) and torch.equal(base.state.episode_length, length)

    some_done = carrier.clone()
    some_done["done"] = torch.tensor([[True], [False], [True], [False]])
    env.maybe_reset(some_done)
    reset, kept = torch.tensor([True, False, True, False]), torch.tensor([False, True, False, True])
    assert torch.equal(base.state.episode_length[reset], torch.zeros(2, dtype=length.dtype))
    assert torch.equal(base.state.episode_length[kept], length[kept])
    assert torch.equal(base.sim.qpos[kept], qpos[kept]) and not torch.equal(base.sim.qpos[reset], qpos[reset])
    assert torch.equal(some_done["observation"][kept], obs[kept])
    assert not torch.equal(some_done["observation"][reset], obs[reset])
    assert not some_done["done"].any() and "_reset" not in some_done.keys()


def test_the_merge_leaves_the_steps_true_final_observation_alone():
    """The carrier's tensors are shared with the step's "next" entries: an in-place merge would write the
    reset observation over the final one that time-out bootstrapping needs."""
    _, env = build("sync_free_reset=true")
    carrier = env.reset()
    for _ in range(5):  # SHORT's 5-step episodes: every world times out now
        out, carrier = env.step_and_maybe_reset(carrier.set("action", torch.zeros(4, 12)))
    assert out["next", "truncated"].all() and not carrier["done"].any()
    final, fresh = out["next", "observation"], carrier["observation"]
    assert (final - fresh).abs().amax(dim=1).min() > 1e-3  # every world: two different observations
