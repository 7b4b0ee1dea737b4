"""env.compile_post_physics: the work after the substeps through torch.compile steps as the eager env does."""

from __future__ import annotations

import pytest
import torch
from conftest import compose_cfg

from leggedrl.runtime.build import make_env

STEPS = 40


def _rollout(compiled: bool):
    from torch._dynamo.utils import counters

    start = counters["stats"]["unique_graphs"]  # the graphs this rollout compiles, whatever ran before it
    # short episodes and frequent pushes: resets and pushes fall inside the window
    cfg = compose_cfg(
        "device=cpu",
        "num_envs=8",
        "env.episode_length_s=0.3",
        "env.domain_rand.push_interval_s=0.1",
        f"env.compile_post_physics={compiled}",
    )
    env = make_env(cfg, torch.device("cpu"), noise=False, seed=0)
    actions = torch.Generator().manual_seed(0)
    td = env.reset()
    seen, graphs = [], []
    for _ in range(STEPS):
        td["action"] = torch.randn(8, env.base_env.num_joints, generator=actions)
        out, td = env.step_and_maybe_reset(td)
        seen.append(out["next"].select("observation", "reward", "done").clone())
        graphs.append(counters["stats"]["unique_graphs"] - start)
    return torch.stack(seen), graphs


@pytest.mark.slow
def test_the_compiled_post_physics_steps_like_the_eager_one_and_compiles_once():
    eager, _ = _rollout(False)
    compiled, graphs = _rollout(True)
    assert eager["done"].any(), "no reset inside the window"
    assert graphs[0] > 0 and graphs[-1] == graphs[0]  # compiled on the first step, never again (a capture-safe step)
    assert torch.equal(compiled["done"], eager["done"])
    torch.testing.assert_close(compiled["observation"], eager["observation"], atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(compiled["reward"], eager["reward"], atol=1e-6, rtol=1e-5)
