"""GAE time-out handling against a hand reference, the analytic KL, the adaptive LR rule, the update."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch.distributions import Normal, kl_divergence
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.objectives import KLAdaptiveLR

from leggedrl.models import make_actor, make_critic
from leggedrl.objectives import PPOUpdate, RslClipPPOLoss, TimeoutAwareGAE, gaussian_kl, kl_adaptive_lr_

GAMMA, LAM = 0.99, 0.95


def rollout():
    """3 envs x 6 steps: env 0 terminates at t=2, env 1 times out at t=2, env 2 does neither."""
    g = torch.Generator().manual_seed(0)
    n, t, d = 3, 6, 4
    obs = torch.randn(n, t, d, generator=g)
    next_obs = torch.cat([obs[:, 1:], torch.randn(n, 1, d, generator=g)], dim=1)
    next_obs[:, 2] = torch.randn(n, d, generator=g)  # the true final observations differ from the reset ones
    term = torch.zeros(n, t, 1, dtype=torch.bool)
    trunc = torch.zeros(n, t, 1, dtype=torch.bool)
    term[0, 2], trunc[1, 2] = True, True
    return TensorDict(
        {
            "observation": obs,
            "next": {
                "observation": next_obs,
                "reward": torch.randn(n, t, 1, generator=g),
                "terminated": term,
                "truncated": trunc,
                "done": term | trunc,
            },
        },
        batch_size=[n, t],
    )


def reference(td, value, mode):
    v, v_next = value(td["observation"]), value(td["next", "observation"])
    r = td["next", "reward"].clone()
    term, trunc, done = (td["next", k].float() for k in ("terminated", "truncated", "done"))
    if mode == "rsl_rl":
        r = r + GAMMA * v * trunc
        term = done
    elif mode == "none":
        term = done
    adv = torch.zeros_like(r)
    last = torch.zeros_like(r[:, 0])
    for t in reversed(range(r.shape[1])):
        delta = r[:, t] + GAMMA * (1 - term[:, t]) * v_next[:, t] - v[:, t]
        last = delta + GAMMA * LAM * (1 - done[:, t]) * last
        adv[:, t] = last
    return adv


@pytest.mark.parametrize("mode", ["exact", "rsl_rl", "none"])
def test_gae_time_out_modes_match_hand_reference(mode):
    lin = torch.nn.Linear(4, 1)
    critic = TensorDictModule(lin, in_keys=["observation"], out_keys=["state_value"])
    td = rollout()
    TimeoutAwareGAE(critic, GAMMA, LAM, timeout_bootstrap=mode, average_gae=False)(td)
    with torch.no_grad():
        expected = reference(rollout(), lin, mode)
    torch.testing.assert_close(td["advantage"], expected, atol=1e-5, rtol=1e-5)


def test_exact_mode_bootstraps_time_out_with_final_value():
    lin = torch.nn.Linear(4, 1)
    critic = TensorDictModule(lin, in_keys=["observation"], out_keys=["state_value"])
    td = rollout()
    TimeoutAwareGAE(critic, GAMMA, LAM, "exact", average_gae=False)(td)
    with torch.no_grad():
        v_final = lin(td["next", "observation"][1, 2])
        v_t = lin(td["observation"][1, 2])
    expected = td["next", "reward"][1, 2] + GAMMA * v_final - v_t
    torch.testing.assert_close(td["advantage"][1, 2], expected, atol=1e-5, rtol=1e-5)
    # a termination never bootstraps
    expected0 = td["next", "reward"][0, 2] - lin(td["observation"][0, 2]).detach()
    torch.testing.assert_close(td["advantage"][0, 2], expected0, atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("mode", ["exact", "none"])
def test_gae_reads_nothing_back_from_the_device(mode):
    """No host read (each one waits for the GPU): TorchRL's scan of the next observations for NaN is left out, since
    the env writes finite ones, and kept on request; with no NaN both give the same advantages. (The rsl_rl mode
    keeps one: TorchRL's GAE tests `truncated.any()` before its time-out correction.)"""
    from conftest import count_host_reads

    critic = TensorDictModule(torch.nn.Linear(4, 1), in_keys=["observation"], out_keys=["state_value"])
    td, scanned = rollout(), rollout()
    assert count_host_reads(lambda: TimeoutAwareGAE(critic, GAMMA, LAM, mode)(td)) == 0
    assert count_host_reads(lambda: TimeoutAwareGAE(critic, GAMMA, LAM, mode, nan_next_observations=True)(scanned)) > 0
    torch.testing.assert_close(td["advantage"], scanned["advantage"], rtol=0, atol=0)
    torch.testing.assert_close(td["value_target"], scanned["value_target"], rtol=0, atol=0)


def test_unknown_timeout_mode_is_rejected():
    with pytest.raises(ValueError, match="exact"):
        TimeoutAwareGAE(make_critic(4), timeout_bootstrap="bootstrap")


def test_analytic_kl_matches_torch():
    g = torch.Generator().manual_seed(1)
    mu0, mu1 = torch.randn(16, 12, generator=g), torch.randn(16, 12, generator=g)
    s0, s1 = torch.rand(16, 12, generator=g) + 0.2, torch.rand(16, 12, generator=g) + 0.2
    ref = kl_divergence(Normal(mu0, s0), Normal(mu1, s1)).sum(-1)
    torch.testing.assert_close(gaussian_kl(mu0, s0, mu1, s1), ref, rtol=1e-5, atol=1e-6)


def test_kl_adaptive_lr_rule():
    opt = torch.optim.Adam([torch.nn.Parameter(torch.zeros(1))], lr=1e-3)
    sched = KLAdaptiveLR(opt, target_kl=0.01, factor=1.5, min_lr=1e-5, max_lr=1e-2)
    trace = []
    for kl in (0.05, 0.05, 0.001, 0.012, 0.0, 0.004):
        sched.step(kl)
        trace.append(opt.param_groups[0]["lr"])
    expected = [1e-3 / 1.5, 1e-3 / 1.5**2, 1e-3 / 1.5, 1e-3 / 1.5, 1e-3 / 1.5, 1e-3]
    assert trace == pytest.approx(expected)
    for _ in range(40):
        sched.step(1.0)
    assert opt.param_groups[0]["lr"] == pytest.approx(1e-5)
    for _ in range(40):
        sched.step(1e-6)
    assert opt.param_groups[0]["lr"] == pytest.approx(1e-2)


def _ppo_batch(actor, n=64):
    g = torch.Generator().manual_seed(2)
    td = TensorDict({"observation": torch.randn(n, 8, generator=g)}, [n])
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):  # sampled, not the mean
        actor(td)
    td["advantage"] = torch.randn(n, 1, generator=g)
    td["value_target"] = torch.randn(n, 1, generator=g)
    td["state_value"] = torch.randn(n, 1, generator=g)
    return td


def test_loss_reports_analytic_kl_of_the_behaviour_policy():
    actor, critic = make_actor(8, 3, (16,)), make_critic(8, (16,))
    loss = RslClipPPOLoss(
        actor_network=actor,
        critic_network=critic,
        clip_epsilon=0.2,
        clip_value=0.2,
        loss_critic_type="l2",
        critic_coeff=1.0,
        entropy_coeff=0.01,
    )
    td = _ppo_batch(actor)
    old_loc, old_scale = td["loc"].clone(), td["scale"].clone()
    with torch.no_grad():
        actor.module[0].module[0][0].bias.add_(0.3)  # move the policy
    out = loss(td.clone())
    new = actor(td.clone())
    expected = gaussian_kl(old_loc, old_scale, new["loc"], new["scale"]).mean()
    torch.testing.assert_close(out["kl_approx"].mean(), expected, rtol=1e-4, atol=1e-6)
    assert out["kl_approx"].mean() > 0


def test_ppo_update_changes_parameters_and_adapts_lr():
    actor, critic = make_actor(8, 3, (16,)), make_critic(8, (16,))
    loss = RslClipPPOLoss(
        actor_network=actor,
        critic_network=critic,
        clip_epsilon=0.2,
        clip_value=0.2,
        loss_critic_type="l2",
        critic_coeff=1.0,
        entropy_coeff=0.01,
    )
    opt = torch.optim.Adam(loss.parameters(), lr=1e-3)
    upd = PPOUpdate(
        loss, opt, KLAdaptiveLR(opt, 0.01), num_epochs=2, num_minibatches=4, generator=torch.Generator().manual_seed(0)
    )
    before = [p.clone() for p in loss.parameters()]
    metrics = upd(_ppo_batch(actor))
    assert set(metrics) == {"loss_objective", "loss_critic", "loss_entropy", "kl", "clip_fraction"}
    assert any(not torch.equal(b, p) for b, p in zip(before, loss.parameters()))
    assert opt.param_groups[0]["lr"] != 1e-3  # the tiny first updates raise it (KL < target / 2)


def test_actor_std_is_raw_parameter_initialised_at_one():
    actor = make_actor(8, 3, (16,), init_std=1.0)
    td = actor(TensorDict({"observation": torch.randn(5, 8)}, [5]))
    torch.testing.assert_close(td["scale"], torch.ones(5, 3))
    assert td["action"].shape == (5, 3) and "action_log_prob" in td.keys()


def test_device_kl_adaptive_lr_rule_equals_torchrl_scheduler():
    opt = torch.optim.SGD([torch.nn.Parameter(torch.zeros(1))], lr=1e-3)
    sched = KLAdaptiveLR(opt, target_kl=0.01, factor=1.5, min_lr=1e-5, max_lr=1e-2)
    lr = torch.tensor(1e-3)
    for kl in [0.05, 0.05, 0.001, 0.0, 0.01, 0.004, 0.021, float("nan"), 1.0, 1.0, 1.0, 1e-4, 1e-4] + [1e-4] * 20:
        if math.isfinite(kl):
            sched.step(kl)
        kl_adaptive_lr_(lr, torch.tensor(kl), 0.01, 1.5, 1e-5, 1e-2)  # NaN: unchanged (torchrl raises)
        assert lr.item() == pytest.approx(opt.param_groups[0]["lr"], rel=1e-6)


def _update_pair(update_class, seed=0, **update_options):
    torch.manual_seed(seed)
    actor, critic = make_actor(8, 3, (16,)), make_critic(8, (16,))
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
    gen = torch.Generator().manual_seed(seed)
    upd = update_class(
        loss,
        opt,
        KLAdaptiveLR(opt, 0.01),
        num_epochs=2,
        num_minibatches=4,
        max_grad_norm=1.0,
        generator=gen,
        **update_options,
    )
    return actor, loss, opt, upd


def _assert_same_updates(pair_a, pair_b, rounds: int) -> None:
    """Two `_update_pair`s fed the same batches report, adapt the LR and move their parameters alike."""
    actor_a, loss_a, opt_a, upd_a = pair_a
    _, loss_b, opt_b, upd_b = pair_b
    for _ in range(rounds):
        batch = _ppo_batch(actor_a, n=64)
        out_a, out_b = upd_a(batch.clone()), upd_b(batch.clone())
        for k in out_a:
            assert out_b[k] == pytest.approx(out_a[k], rel=1e-4, abs=1e-6), k
        assert float(opt_b.param_groups[0]["lr"]) == pytest.approx(opt_a.param_groups[0]["lr"], rel=1e-6)
        for (name, pa), pb in zip(loss_a.named_parameters(), loss_b.parameters()):
            torch.testing.assert_close(pb, pa, rtol=1e-5, atol=1e-6, msg=name)


def test_graphed_update_is_the_eager_update_on_cpu():
    """GraphedPPOUpdate's minibatch step (device-side LR, fixed buffers) equals PPOUpdate + KLAdaptiveLR."""
    from leggedrl.objectives import GraphedPPOUpdate

    _assert_same_updates(_update_pair(PPOUpdate), _update_pair(GraphedPPOUpdate), rounds=3)


def test_compile_loss_auto_stays_eager_on_the_cpu_and_a_bad_value_is_named():
    from leggedrl.objectives import GraphedPPOUpdate

    _, _, _, update = _update_pair(GraphedPPOUpdate, compile_loss="auto")
    assert not hasattr(update._loss_terms, "_torchdynamo_orig_callable")  # auto compiles on a GPU only
    with pytest.raises(ValueError, match=r"compile_loss='yes' is not one of \(False, True, 'auto'\)"):
        _update_pair(GraphedPPOUpdate, compile_loss="yes")


@pytest.mark.slow
def test_the_compiled_loss_updates_as_the_eager_one():
    """algo.update.compile_loss: torch.compile fuses the loss and its gradient (seconds to compile here); the
    update's reports, learning rate and parameters stay those of the eager update to float32 rounding."""
    from leggedrl.objectives import GraphedPPOUpdate

    eager, compiled = _update_pair(GraphedPPOUpdate), _update_pair(GraphedPPOUpdate, compile_loss=True)
    (_, eager_loss, _, eager_update), compiled_update = eager, compiled[3]
    assert hasattr(compiled_update._loss_terms, "_torchdynamo_orig_callable")  # torch.compile's wrapper
    assert not hasattr(eager_update._loss_terms, "_torchdynamo_orig_callable")
    initial = [p.clone() for p in eager_loss.parameters()]
    _assert_same_updates(eager, compiled, rounds=2)
    assert all(not torch.equal(p0, p) for p0, p in zip(initial, eager_loss.parameters()))  # the updates moved them


def test_a_bf16_update_runs_the_networks_matmuls_in_bfloat16_and_keeps_float32_everywhere_else():
    """algo.update.autocast=bf16: inside the update the networks' linear layers compute in bfloat16; the
    parameters, the optimizer's state and every reported figure stay float32, and a few updates move the
    parameters as the float32 update does, to bfloat16's rounding. A bad value is named with the accepted ones."""
    from leggedrl.objectives import GraphedPPOUpdate

    plain, bf16 = _update_pair(GraphedPPOUpdate), _update_pair(GraphedPPOUpdate, autocast="bf16")
    actor, loss, opt, update = bf16
    seen = []
    hook = actor.module[0].module[0][0].register_forward_hook(lambda module, args, out: seen.append(out.dtype))
    initial = [p.detach().clone() for p in loss.parameters()]
    for _ in range(2):
        batch = _ppo_batch(plain[0], n=64)
        out_plain, out_bf16 = plain[3](batch.clone()), update(batch.clone())
        assert set(out_bf16) == set(out_plain) and all(math.isfinite(v) for v in out_bf16.values())
        assert out_bf16["loss_critic"] == pytest.approx(out_plain["loss_critic"], rel=0.05)
    hook.remove()
    assert seen and set(seen) == {torch.bfloat16}  # the update's forward passes, all in bfloat16
    assert all(p.dtype == torch.float32 for p in loss.parameters())
    assert all(
        v.dtype == torch.float32 for state in opt.state.values() for v in state.values() if v.is_floating_point()
    )
    # Adam moves each parameter by ~the learning rate whatever its gradient's size, so rounding flips the small
    # ones; the update as a whole keeps its direction
    step_bf16 = torch.cat([(p.detach() - p0).flatten() for p0, p in zip(initial, loss.parameters())])
    step_plain = torch.cat([(p.detach() - p0).flatten() for p0, p in zip(initial, plain[1].parameters())])
    assert float(torch.nn.functional.cosine_similarity(step_bf16, step_plain, dim=0)) > 0.9
    assert actor(_ppo_batch(actor, n=4))["loc"].dtype == torch.float32  # outside the update: float32
    with pytest.raises(ValueError, match=r"autocast='fp16' is not one of \(None, 'bf16'\)"):
        _update_pair(GraphedPPOUpdate, autocast="fp16")


def test_graphed_update_refuses_another_batch_shape_and_runs_eagerly_under_torchrun():
    from leggedrl.objectives import GraphedPPOUpdate

    actor, loss, opt, upd = _update_pair(GraphedPPOUpdate)
    upd(_ppo_batch(actor, n=64))
    with pytest.raises(ValueError, match="captured for a batch of \\(64,\\)"):
        upd(_ppo_batch(actor, n=32))
    synced = []
    data_parallel = GraphedPPOUpdate(loss, opt, None, grad_sync=synced.append)
    assert not data_parallel.graphed
    data_parallel(_ppo_batch(actor, n=32))  # any batch: the eager path captures nothing
    assert len(synced) == data_parallel.num_epochs * data_parallel.num_minibatches
    with pytest.raises(ValueError, match="KLAdaptiveLR or no scheduler, got StepLR"):
        GraphedPPOUpdate(loss, opt, torch.optim.lr_scheduler.StepLR(opt, 10))


def test_loss_entropy_is_the_gaussian_closed_form():
    actor, critic = make_actor(8, 3, (16,)), make_critic(8, (16,))
    loss = RslClipPPOLoss(
        actor_network=actor,
        critic_network=critic,
        clip_epsilon=0.2,
        clip_value=0.2,
        loss_critic_type="l2",
        critic_coeff=1.0,
        entropy_coeff=0.01,
    )
    td = _ppo_batch(actor)
    out = loss(td.clone())
    scale = actor(td.clone())["scale"]
    expected = (0.5 * math.log(2 * math.pi * math.e) + torch.log(scale)).sum(-1).mean()
    torch.testing.assert_close(out["entropy"].mean(), expected, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(out["loss_entropy"], -0.01 * expected, rtol=1e-5, atol=1e-7)


def test_value_clipping_threshold_is_a_python_float_and_still_clips():
    """No GPU read per call for `if self.clip_value:`; the clipped value loss is rsl_rl's."""
    actor, critic = make_actor(8, 3, (16,)), make_critic(8, (16,))
    loss = RslClipPPOLoss(
        actor_network=actor,
        critic_network=critic,
        clip_epsilon=0.2,
        clip_value=0.2,
        loss_critic_type="l2",
        critic_coeff=1.0,
        entropy_coeff=0.01,
    )
    assert isinstance(loss.clip_value, float) and loss.clip_value == pytest.approx(0.2)
    td = _ppo_batch(actor)
    out = loss(td.clone())
    value = critic(td.clone())["state_value"]
    old, target = td["state_value"], td["value_target"]
    clipped = old + (value - old).clamp(-0.2, 0.2)
    expected = torch.maximum((target - value) ** 2, (target - clipped) ** 2).mean()
    torch.testing.assert_close(out["loss_critic"], expected, rtol=1e-5, atol=1e-6)


def test_the_configured_loss_computes_what_the_update_reads_and_skips_the_explained_variance():
    """conf/algo/ppo.yaml turns off TorchRL's explained-variance diagnostic (nothing logs it): the loss terms
    are those of the loss that computes it, and every output the update reads is there."""
    from conftest import compose_cfg
    from hydra.utils import instantiate

    from leggedrl.objectives.update import LOSS_KEYS

    loss_cfg = compose_cfg("device=cpu").algo.loss
    actor, critic = make_actor(8, 3, (16,)), make_critic(8, (16,))
    configured = instantiate(loss_cfg, _convert_="all")(actor_network=actor, critic_network=critic)
    with_diagnostic = instantiate(loss_cfg, _convert_="all", log_explained_variance=True)(
        actor_network=actor, critic_network=critic
    )
    td = _ppo_batch(actor)
    out, reference = configured(td.clone()), with_diagnostic(td.clone())
    assert "explained_variance" not in out.keys() and "explained_variance" in reference.keys()
    for key in (*LOSS_KEYS, "kl_approx", "clip_fraction"):
        torch.testing.assert_close(out[key], reference[key], rtol=0, atol=0)


@pytest.mark.parametrize("graphed", [False, True], ids=["eager", "graphed"])
def test_a_bf16_update_compares_the_policy_with_itself_at_bfloat16_before_its_first_step(graphed, monkeypatch):
    """The bf16 update re-evaluates the behaviour policy's log-probabilities, mean and std with its own bfloat16
    networks before the first epoch: the first minibatch, before any step, sees a ratio of exactly 1 (KL 0, nothing
    clipped), as the float32 update does. Against the rollout's float32 figures bfloat16's rounding alone moved the
    ratio by 2 % on average (scripts/bf16_error.py). The caller's batch is left as it was."""
    from leggedrl.objectives import GraphedPPOUpdate

    def one_minibatch_update():
        torch.manual_seed(0)
        actor, critic = make_actor(8, 3, (64, 64)), make_critic(8, (64, 64))
        loss = RslClipPPOLoss(actor_network=actor, critic_network=critic, clip_epsilon=0.2, clip_value=0.2)
        opt = torch.optim.Adam(loss.parameters(), lr=1e-3)
        update = (GraphedPPOUpdate if graphed else PPOUpdate)(
            loss, opt, num_epochs=1, num_minibatches=1, generator=torch.Generator().manual_seed(0), autocast="bf16"
        )
        return actor, update

    actor, update = one_minibatch_update()
    batch = _ppo_batch(actor, n=256)
    rollout_log_prob = batch["action_log_prob"].clone()
    metrics = update(batch)
    assert metrics["kl"] == 0.0 and metrics["clip_fraction"] == 0.0
    assert torch.equal(batch["action_log_prob"], rollout_log_prob)
    # without the re-evaluation the same first minibatch compares bfloat16 with the rollout's float32
    monkeypatch.setattr(PPOUpdate, "_behaviour_at_update_precision", lambda self, batch, in_place: None)
    actor, update = one_minibatch_update()
    assert update(_ppo_batch(actor, n=256))["kl"] > 0.0
