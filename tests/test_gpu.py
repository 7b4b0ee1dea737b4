"""GPU-only checks (skipped without CUDA): graph-captured stepping matches eager stepping."""

from __future__ import annotations

import pytest
import torch

from conftest import compose_cfg

pytestmark = pytest.mark.gpu


def _rollout(graphs: bool, robot: str = "a1", steps: int = 5, *extra: str):
    from leggedrl.build import make_env

    cfg = compose_cfg("device=cuda", "num_envs=16", f"robot={robot}", f"env.physics.cuda_graphs={graphs}", *extra)
    env = make_env(cfg, torch.device("cuda"), noise=False).base_env
    td = env.reset()
    actions = torch.randn(steps, 16, env.num_joints, device="cuda", generator=torch.Generator("cuda").manual_seed(0))
    for a in actions:
        td["action"] = 0.3 * a
        _, td = env.step_and_maybe_reset(td)
    torch.cuda.synchronize()
    return env.sim.qpos.clone(), env


@pytest.mark.parametrize("robot", ["a1", "anymal_c"])  # anymal_c: the actuator net inside torch's graph
def test_graph_replay_matches_eager(robot):
    eager, _ = _rollout(False, robot)
    graphed, env = _rollout(True, robot)
    from leggedrl.envs.sim import _WARMED_UP

    assert env.sim._step_graph not in (None, _WARMED_UP)  # replaying a captured graph by now
    torch.testing.assert_close(graphed, eager, atol=1e-3, rtol=1e-3)


@pytest.mark.parametrize("robot", ["a1", "anymal_c"])
def test_whole_env_step_in_one_graph_matches_eager(robot):
    """env.physics.graph_env_step: actions, substeps, rewards and observation replayed as one graph.

    Inside that graph random draws use torch's default generator, so the check avoids them: no pushes,
    no staggered episode lengths (no command resampling within the 5 steps); physics must agree.
    """
    quiet = ("env.domain_rand.push_robots=false", "env.random_initial_episode_length=false")
    eager, _ = _rollout(False, robot, 5, *quiet)
    graphed, env = _rollout(True, robot, 5, "env.physics.graph_env_step=true", *quiet)
    assert env.graph_env_step and isinstance(env.sim._step_graph, torch.cuda.CUDAGraph)
    torch.testing.assert_close(graphed, eager, atol=1e-3, rtol=1e-3)
    assert torch.isfinite(env.obs_buf).all()
