"""GPU-only checks (skipped without CUDA): graph-captured stepping and rollouts match eager ones."""

from __future__ import annotations

import pytest
import torch
from conftest import TINY_ROUGH, compose_cfg

pytestmark = pytest.mark.gpu


def _rollout(graphs: bool, robot: str = "a1", steps: int = 5, *extra: str):
    from leggedrl.runtime.build import make_env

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


def _collect(graphs: bool, overrides: tuple[str, ...], rollouts: int = 3):
    from leggedrl.runtime.build import make_collector, make_env, make_training_graph
    from leggedrl.runtime.utils import seed_everything

    cuda = torch.device("cuda")
    # short episodes and frequent pushes: resets, pushes and curriculum moves happen inside every window
    cfg = compose_cfg(
        "device=cuda",
        "num_envs=64",
        f"cuda_graphs={graphs}",
        "env.episode_length_s=0.3",
        "env.domain_rand.push_interval_s=0.1",
        *overrides,
    )
    seed_everything(0)
    env = make_env(cfg, cuda, seed=0)
    graph = make_training_graph(cfg, env, cuda, seed=0)
    collector = make_collector(cfg, env, graph.actor, cuda)
    batches = [collector.rollout().clone()]  # eager in both modes (kernel compiles, warm-up)
    torch.cuda.synchronize()
    torch.cuda.set_sync_debug_mode("error")  # the captured rollout must never wait for the GPU
    try:
        batches += [collector.rollout().clone() for _ in range(rollouts - 1)]
    finally:
        torch.cuda.set_sync_debug_mode("default")
    torch.cuda.synchronize()
    return batches, collector


# every reset-time randomisation on, with the A1 on DC motors (docs/randomization.md)
RANDOMIZED_DC_MOTOR = (
    "+robot/actuator=a1_dc_motor",
    "env.domain_rand.com_offset_range=[0.05,0.05,0.02]",
    "env.domain_rand.link_mass_scale_range=[0.8,1.2]",
    "env.domain_rand.kp_scale_range=[0.8,1.2]",
    "env.domain_rand.motor_strength_range=[0.9,1.1]",
    "env.domain_rand.joint_friction_range=[0.0,0.3]",
    "env.domain_rand.armature_range=[0.0,0.01]",
)


@pytest.mark.parametrize(
    "overrides",
    [
        (),
        TINY_ROUGH,
        ("robot=anymal_c",),
        RANDOMIZED_DC_MOTOR,
        ("env.compile_post_physics=true",),
        (*TINY_ROUGH, "env.physics.base_contact=force"),  # the base colliding, as legged_gym (rough: geometry)
    ],
    ids=["flat", "rough", "actuator_net", "randomized_dc_motor", "compiled_post_physics", "rough_force_base"],
)
def test_graphed_rollout_matches_eager(overrides):
    assert_graphed_rollout_matches_eager(overrides)


def assert_graphed_rollout_matches_eager(overrides: tuple[str, ...]) -> None:
    """Rollout 1 eager, 2 captured then replayed, 3 replayed: the same trajectories as an eager run from the same seeds
    (random streams included), with resets and pushes inside the window.

    MJWarp on a GPU is not bit-deterministic where contacts are gathered with atomics (heightfields, many contacts),
    and a world that drifts keeps drifting: on an H200 two eager rough runs already differed by 0.66 in an observation
    within the first, eager, rollout; on an H100 the ANYmal C with latency and history differed by 0.099 in the first
    rollout, eager in both modes; on an H200 (2026-12-22) the graph's rough actions were 0.0227 from eager's in rollout
    1 where a second eager run was 0.0057 from it. So a second eager run is the noise floor, and a capture bug, which
    would move every world, is told from drift, which moves a few, per world: the median world must be as close to
    eager as eager is to itself (twice, or 1e-3), and no more worlds may be apart by over 1e-2 (or in their done
    flags) than twice as many as eager's own, plus one (flat ground and the randomized DC-motor A1 met 1e-2 outright
    in every world on the H200). Until 2026-12-24 the done flags were counted one by one with no world's slack, so one
    drifting world (two flags: its end a step earlier or later) failed a rough run whose eager pair matched: a possible
    cause of the rough case's failure on an H100 at 15:14 on 2026-12-22, which passed on the same code a minute later
    (its message was lost)."""
    eager, _ = _collect(False, overrides)
    again, _ = _collect(False, overrides)
    graphed, collector = _collect(True, overrides)
    assert isinstance(collector._graph, torch.cuda.CUDAGraph)
    for i, (e, a, g) in enumerate(zip(eager, again, graphed)):
        assert e["next", "done"].any(), f"rollout {i}: no reset inside the window"
        # per world, like the entries below: one drifting world moves its end by a step or more (two flags or
        # more), a reset captured wrong moves every world that resets
        done_noise = int((a["next", "done"] != e["next", "done"]).flatten(1).any(1).sum())
        done_diff = int((g["next", "done"] != e["next", "done"]).flatten(1).any(1).sum())
        assert done_diff <= 2 * done_noise + 1, (
            f"rollout {i}: the done flags of {done_diff} worlds differ (eager vs eager: {done_noise})"
        )
        for key in (("next", "reward"), ("next", "observation"), "action"):
            noise, diff = _per_world_gap(a[key], e[key]), _per_world_gap(g[key], e[key])
            where = f"rollout {i}: {key}: largest gap {diff.max():.3g} (eager vs eager {noise.max():.3g})"
            assert diff.median() <= max(1e-3, 2 * noise.median()), (
                f"{where}; median world {diff.median():.3g} (eager vs eager {noise.median():.3g})"
            )
            apart, apart_noise = int((diff > 1e-2).sum()), int((noise > 1e-2).sum())
            assert apart <= 2 * apart_noise + 1, (
                f"{where}; {apart} worlds apart by > 1e-2 (eager vs eager {apart_noise})"
            )


def _per_world_gap(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """The largest |x - y| of each world over the rollout's steps and entries (x, y: [num_envs, T, ...])."""
    return (x - y).abs().flatten(1).amax(1)


def _ppo_batches_on_cuda():
    """Three rollouts of 4096 samples of a 48-d observation, 12-d actions, as PPO reads them."""
    from tensordict import TensorDict

    g = torch.Generator("cuda").manual_seed(1)
    n = 4096
    batches = []
    for _ in range(3):
        loc = 0.3 * torch.randn(n, 12, device="cuda", generator=g)
        scale = torch.ones(n, 12, device="cuda")
        action = loc + scale * torch.randn(n, 12, device="cuda", generator=g)
        log_prob = torch.distributions.Normal(loc, scale).log_prob(action).sum(-1)
        batches.append(
            TensorDict(
                {
                    "observation": torch.randn(n, 48, device="cuda", generator=g),
                    "action": action,
                    "loc": loc,
                    "scale": scale,
                    "action_log_prob": log_prob,
                    "advantage": torch.randn(n, 1, device="cuda", generator=g),
                    "value_target": torch.randn(n, 1, device="cuda", generator=g),
                    "state_value": torch.randn(n, 1, device="cuda", generator=g),
                },
                [n],
            )
        )
    return batches


def _ppo_update_on_cuda(update_class, batches, **options):
    from torchrl.objectives import KLAdaptiveLR

    from leggedrl.models import make_actor, make_critic
    from leggedrl.objectives import RslClipPPOLoss

    torch.manual_seed(0)
    actor, critic = make_actor(48, 12).cuda(), make_critic(48).cuda()
    loss = RslClipPPOLoss(
        actor_network=actor,
        critic_network=critic,
        clip_epsilon=0.2,
        clip_value=0.2,
        loss_critic_type="l2",
        critic_coeff=1.0,
        entropy_coeff=0.01,
    )
    opt = torch.optim.Adam(loss.parameters(), lr=1e-3, fused=True)
    update = update_class(
        loss,
        opt,
        KLAdaptiveLR(opt, 0.01),
        num_epochs=5,
        num_minibatches=4,
        generator=torch.Generator("cuda").manual_seed(0),
        **options,
    )
    logs = [update(b.clone()) for b in batches]
    return loss, opt, logs, update


@pytest.fixture
def restores_matmul_precision():
    saved = torch.get_float32_matmul_precision()
    yield
    torch.set_float32_matmul_precision(saved)


@pytest.mark.parametrize(
    "precision, compile_loss, autocast",
    [
        pytest.param("highest", False, None, id="highest"),
        pytest.param("high", False, None, id="high"),
        pytest.param("high", True, None, id="high-compiled_loss"),
        pytest.param("high", False, "bf16", id="high-bf16"),
    ],
)
def test_graph_captured_ppo_update_matches_eager(precision, compile_loss, autocast, restores_matmul_precision):
    """algo/update=cuda_graph: call 1 eager, call 2 captures and replays, call 3 replays; == PPOUpdate, in exact
    fp32 and in TF32 (the default's algo.matmul_precision=high), set here rather than left to earlier tests; with
    algo.update.compile_loss, torch.compile's fused kernels captured in the graph; and with algo.update.autocast=bf16
    (both updates), the bfloat16 matmuls captured, and the behaviour policy's re-evaluation in a graph of its own."""
    from leggedrl.objectives import GraphedPPOUpdate, PPOUpdate
    from leggedrl.runtime.build import apply_matmul_precision

    apply_matmul_precision(precision, torch.device("cuda"))
    batches = _ppo_batches_on_cuda()
    eager_loss, eager_opt, eager_logs, _ = _ppo_update_on_cuda(PPOUpdate, batches, autocast=autocast)
    graph_loss, graph_opt, graph_logs, graphed = _ppo_update_on_cuda(
        GraphedPPOUpdate, batches, compile_loss=compile_loss, autocast=autocast
    )
    assert isinstance(graphed._graph, torch.cuda.CUDAGraph) and graph_opt.param_groups[0]["capturable"]
    # bf16: the behaviour policy's re-evaluation is replayed as a graph of its own
    assert isinstance(graphed._behaviour_graph, torch.cuda.CUDAGraph) == (autocast is not None)
    for e, c in zip(eager_logs, graph_logs):
        for k in e:
            assert c[k] == pytest.approx(e[k], rel=1e-3, abs=1e-5), k
    assert float(graph_opt.param_groups[0]["lr"]) == pytest.approx(eager_opt.param_groups[0]["lr"], rel=1e-5)
    for (name, pe), pc in zip(eager_loss.named_parameters(), graph_loss.parameters()):
        if not compile_loss:  # the same kernels in the same order: equal elementwise
            torch.testing.assert_close(
                pc,
                pe,
                rtol=1e-3,
                atol=1e-4,
                msg=lambda m, name=name: f"{name}: {m}",  # with the size of the gap
            )
            continue
        # Inductor's fused kernels sum in another order, and over 60 Adam steps that rounding moves a parameter
        # whose gradient is near zero by up to a step's size (on an H200, 2026-12-22: 5 of 24,576 first-layer
        # weights by up to 5.4e-4, the rest within 1e-4). A wrong loss moves many: on the CPU, clip_epsilon 0.19
        # for 0.2 puts a tensor 8e-3 apart (relative norm) with 17 % of its elements outside the tolerance. So each
        # tensor is compared by its relative gap and by its share of stray elements. (The entropy term reaches only
        # the action std, which Adam moves by a step either way: the reports above compare it.)
        gap = (pc - pe).norm() / pe.norm().clamp_min(1e-12)
        stray = ((pc - pe).abs() > 1e-4 + 1e-3 * pe.abs()).float().mean()
        assert gap <= 1e-3 and stray <= 1e-3, f"{name}: relative gap {gap:.2e}, {stray:.3%} of elements apart"


@pytest.mark.parametrize("fused", [True, False])
def test_resume_on_cuda_restores_the_generators(tmp_path, monkeypatch, fused):
    """A resume on CUDA: the generator states must reach set_state as CPU byte tensors.

    A CPU run cannot catch this: there every tensor lies on the CPU anyway. Loading the checkpoint
    onto the GPU once made a rough run fail on an H100 before its first resumed iteration. Unfused:
    Adam's loaded step counts stay on the CPU, which the graphed update's capturable Adam refuses.
    """
    from leggedrl.runtime import checkpoint as ckpt
    from leggedrl.train import train

    monkeypatch.setenv("WANDB_MODE", "disabled")
    tiny = (
        "device=cuda",
        "num_envs=16",
        "num_steps_per_env=4",
        "algo.update.num_minibatches=2",
        "algo.update.num_epochs=1",
        "logger=none",
        "save_interval=1",
        f"algo.optimizer.fused={fused}",
    )
    train(compose_cfg(*tiny, "max_iterations=1"), tmp_path / "run")
    train(compose_cfg(*tiny, "max_iterations=2", f"resume={tmp_path / 'run'}"), tmp_path / "resumed")
    assert ckpt.load(tmp_path / "resumed")["iteration"] == 2


@pytest.mark.parametrize("terrain", ["flat", "rough"])
def test_sync_free_rollout_never_waits_for_the_gpu(terrain):
    """sync_free_reset=true: once warmed up (graphs captured), a whole rollout with resets, the policy
    and the curriculum runs without one device-to-host synchronisation."""
    from leggedrl.runtime.build import make_collector, make_env, make_training_graph

    extra = (
        ("terrain.num_rows=2", "terrain.num_cols=5", "terrain.level_range=[0,1]", "terrain.max_init_level=1")
        if terrain == "rough"
        else ()
    )
    cfg = compose_cfg(
        "device=cuda", "num_envs=64", f"terrain={terrain}", "sync_free_reset=true", "env.episode_length_s=0.2", *extra
    )  # 10-step episodes: resets in every rollout
    device = torch.device("cuda")
    env = make_env(cfg, device)
    graph = make_training_graph(cfg, env, device)
    collector = make_collector(cfg, env, graph.actor, device)
    collector.rollout()  # warm-up: graph capture and allocations may synchronise
    torch.cuda.synchronize()
    torch.cuda.set_sync_debug_mode("error")
    try:
        batch = collector.rollout()
    finally:
        torch.cuda.set_sync_debug_mode("default")
    assert bool(batch["next", "done"].any())  # the rollout did reset worlds


@pytest.mark.parametrize("parent_blocks_sigterm", [False, True])
def test_sigterm_stops_a_cuda_run_after_its_graphs_and_compiles(tmp_path, parent_blocks_sigterm):
    """On an H100 (2026-12-24) a box's SIGTERM went unanswered by a CUDA training until the SIGKILL; on the CPU the
    same stop works. Here the signal comes after the third iteration, once the rollout and update graphs are
    captured and the loss compiled (anything that replaced the handler would have done so by then), and once
    with SIGTERM blocked in the mask the process inherits (the loop unblocks it)."""
    import signal
    import subprocess

    from conftest import train_until_logged

    run = tmp_path / "run"
    args = ["device=cuda", "robot=a1", "terrain=flat", "num_envs=512", "max_iterations=100000",
            "save_interval=100000", "logger=none"]  # fmt: skip

    def block() -> None:
        if parent_blocks_sigterm:
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})

    proc = train_until_logged(run, args, "Learning iteration 4/", preexec_fn=block)
    log = run / "train.log"
    proc.send_signal(signal.SIGTERM)
    try:
        out, _ = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
        pytest.fail("SIGTERM unanswered for 60 s:\n" + out[-3000:])
    assert proc.returncode == 75, out[-3000:]
    assert "SIGTERM received" in log.read_text() and list(run.glob("model_*.pt"))
