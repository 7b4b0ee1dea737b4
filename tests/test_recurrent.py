"""The recurrent policy (algo.policy.recurrent=lstm|gru, leggedrl/recurrent.py): its hidden state in the env's
specs, reset by mask, carried across steps and rollouts; the update's replay of whole trajectories reproduces
the collected log-probabilities (ratio 1 before any gradient step) without host reads; training runs; the
exported TorchScript and ONNX policies follow the torch module through an episode reset."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import compose_cfg, count_host_reads
from fresh_checkpoint import write_fresh_checkpoint
from omegaconf import OmegaConf
from tensordict import TensorDict
from torchrl.modules import set_recurrent_mode

from leggedrl.collectors import GraphedCollector, LeanCollector
from leggedrl.recurrent import EPISODE_START_KEY, RecurrentActionMean, RecurrentMemory, ppo_batch, rollout_policy
from leggedrl.runtime.build import make_env, make_training_graph, validate
from leggedrl.train import train

CELLS = ("lstm", "gru")
# 5-step episodes: every world is reset inside a 12-step rollout
SHORT = ("device=cpu", "num_envs=4", "num_steps_per_env=12", "env.episode_length_s=0.1", "algo.policy.rnn_hidden=16")


def small(cell: str, *overrides: str):
    cfg = compose_cfg(*SHORT, f"algo.policy.recurrent={cell}", *overrides)
    torch.manual_seed(0)
    env = make_env(cfg, torch.device("cpu"))
    return cfg, env, make_training_graph(cfg, env, torch.device("cpu"), seed=0)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("algo.policy.recurrent=transformer", r"algo.policy.recurrent='transformer' is not one of \['none', 'lstm'"),
        ("algo.policy.rnn_hidden=0", r"algo.policy.rnn_hidden=0 is invalid: it must be >= 1"),
        ("algo.policy.rnn_layers=0", r"algo.policy.rnn_layers=0 is invalid: it must be >= 1"),
        ("algo.policy.rnn_hidden=abc", r"algo.policy.rnn_hidden is invalid: Value 'abc'"),
        ("+algo.policy.rnn_size=8", r"algo.policy.rnn_size is invalid: .*keys: recurrent, rnn_hidden, rnn_layers"),
        ("algo.policy.recurrent=lstm num_envs=2", r"num_envs=2 cannot fill algo.update.num_minibatches=4"),
    ],
)
def test_bad_policy_options_are_refused_naming_the_field(override, message):
    with pytest.raises(ValueError, match=message):
        validate(compose_cfg("device=cpu", *override.split()))


def _memory(cell: str, layers: int = 2) -> RecurrentMemory:
    torch.manual_seed(0)
    return RecurrentMemory(cell, 3, 5, layers, "observation", "memory", "actor")


@pytest.mark.parametrize("cell", CELLS)
def test_the_state_is_zeroed_where_an_episode_starts(cell):
    memory = _memory(cell)
    x = torch.randn(2, 3)
    state = [torch.randn(2, 2, 5) for _ in memory.state_keys]
    td = TensorDict({"observation": x, EPISODE_START_KEY: torch.tensor([[True], [False]])}, batch_size=[2])
    td.update(dict(zip(memory.state_keys, state)))
    out = memory(td)
    zero_features, zero_next = memory.step(x[:1], [torch.zeros(1, 2, 5) for _ in state])
    kept_features, kept_next = memory.step(x[1:], [s[1:] for s in state])
    torch.testing.assert_close(out["memory"], torch.cat([zero_features, kept_features]))
    for key, zero, kept in zip(memory.state_keys, zero_next, kept_next):
        assert out["next", key].shape == (2, 2, 5)
        torch.testing.assert_close(out["next", key], torch.cat([zero, kept]))


@pytest.mark.parametrize("cell", CELLS)
def test_sequence_replay_equals_the_step_by_step_run(cell):
    """The update's unroll over [envs, T] (from the state at t=0, masked resets) gives the features the
    collection computed step by step, also across a reset in the middle of a trajectory."""
    memory = _memory(cell)
    envs, steps = 3, 6
    x = torch.randn(envs, steps, 3)
    start = torch.zeros(envs, steps, 1, dtype=torch.bool)
    start[0, 2] = start[2, 0] = start[2, 4] = True
    state = [torch.randn(envs, 2, 5) for _ in memory.state_keys]
    features, stored = [], []
    for t in range(steps):
        td = TensorDict({"observation": x[:, t], EPISODE_START_KEY: start[:, t]}, batch_size=[envs])
        td.update(dict(zip(memory.state_keys, state)))
        stored.append(td.select(*memory.state_keys).clone())
        td = memory(td)
        features.append(td["memory"])
        state = [td["next", k] for k in memory.state_keys]
    batch = TensorDict({"observation": x, EPISODE_START_KEY: start}, batch_size=[envs, steps])
    batch.update(torch.stack(stored, dim=1))
    with set_recurrent_mode(True):
        replayed = memory(batch)["memory"]
    torch.testing.assert_close(replayed, torch.stack(features, dim=1))


@pytest.mark.parametrize("cell", CELLS)
def test_specs_and_a_first_reset_carry_zero_states(cell):
    cfg, env, graph = small(cell)
    keys = [f"{role}_recurrent_{p}" for role in ("actor", "critic") for p in (("h", "c") if cell == "lstm" else "h")]
    for key in keys:
        assert env.observation_spec[key].shape == (4, 1, 16)
    td = env.reset()
    assert td[EPISODE_START_KEY].all() and all(td[k].abs().sum() == 0 for k in keys)
    assert set(graph.actor.in_keys) == {"observation", EPISODE_START_KEY, *keys[: len(keys) // 2]}
    assert set(graph.critic.in_keys) == {"observation", EPISODE_START_KEY, *keys[len(keys) // 2 :]}


@pytest.mark.parametrize("collector", [GraphedCollector, LeanCollector])
@pytest.mark.parametrize("cell", CELLS)
def test_ratio_is_one_before_the_first_gradient_step(cell, collector):
    """Both collectors carry the state from step to step and from one rollout to the next; replaying the rollout
    as [envs, T] trajectories gives back the collected log-probabilities and values; the loss and its backward
    read nothing from the host (what the CUDA-graph update captures)."""
    cfg, env, graph = small(cell)
    rollouts = collector(env, rollout_policy(graph.actor, graph.critic), frames_per_batch=12 * 4)
    first = rollouts.rollout().clone()
    batch = rollouts.rollout().clone()
    start = batch[EPISODE_START_KEY]
    assert start[:, 1:].any(), "resets inside the rollout"
    for key in ("actor_recurrent_h", "critic_recurrent_h"):
        carried = batch["next", key][:, :-1]
        expected = torch.where(start[:, 1:, :, None], torch.zeros_like(carried), carried)
        torch.testing.assert_close(batch[key][:, 1:], expected)  # within a rollout
        across = torch.where(start[:, 0, :, None], 0.0, first["next", key][:, -1])
        torch.testing.assert_close(batch[key][:, 0], across)  # from the previous rollout's last step
    assert batch["actor_recurrent_h"].abs().sum() > 0

    graph.value_estimator(batch)
    minibatch = ppo_batch(batch, graph.actor)
    assert minibatch.shape == (4, 12)
    with torch.no_grad(), set_recurrent_mode(True):
        log_prob = graph.actor.get_dist(minibatch.clone()).log_prob(minibatch["action"])
        values = graph.critic(minibatch.clone())["state_value"]
    torch.testing.assert_close(log_prob, minibatch["action_log_prob"], atol=1e-5, rtol=0)
    torch.testing.assert_close(values, minibatch["state_value"], atol=1e-5, rtol=0)

    out: dict = {}

    def loss_and_backward():
        out.update(graph.loss(minibatch[:2].clone()).items())
        sum(out[k] for k in ("loss_objective", "loss_critic", "loss_entropy")).backward()

    assert count_host_reads(loss_and_backward) == 0
    assert float(out["clip_fraction"]) == 0.0 and abs(float(out["kl_approx"].mean())) < 1e-6
    assert all(p.grad is not None for p in graph.critic.parameters())


def test_graphed_update_takes_trajectory_minibatches_like_the_eager_one():
    """algo/update=cuda_graph (eager on the CPU, with its device learning rate) and algo/update=eager give the
    same update on the same [envs, T] rollout."""
    results = {}
    for update in ("cuda_graph", "eager"):
        cfg, env, graph = small("lstm", f"algo/update={update}")
        collector = LeanCollector(env, rollout_policy(graph.actor, graph.critic), frames_per_batch=12 * 4)
        batch = collector.rollout().clone()
        graph.value_estimator(batch)
        results[update] = (graph.update(ppo_batch(batch, graph.actor)), graph.loss.state_dict())
    (graphed, graphed_params), (eager, eager_params) = results["cuda_graph"], results["eager"]
    for key in eager:
        assert graphed[key] == pytest.approx(eager[key], rel=1e-4, abs=1e-6), key
    for name, value in eager_params.items():
        torch.testing.assert_close(graphed_params[name], value, msg=name)


@pytest.mark.parametrize(
    ("cell", "extra"), [("lstm", ()), ("gru", ("env.critic_observation.enabled=true", "algo/update=eager"))]
)
def test_train_two_iterations(cell, extra, tmp_path):
    tiny = ("device=cpu", "num_envs=4", "num_steps_per_env=4", "algo.update.num_minibatches=2")
    overrides = (*tiny, "algo.update.num_epochs=2", "max_iterations=2", "logger=none", "algo.policy.rnn_hidden=16")
    metrics = train(compose_cfg(*overrides, f"algo.policy.recurrent={cell}", *extra), tmp_path)
    assert (tmp_path / "model_2.pt").exists()
    assert all(np.isfinite(metrics[k]) for k in ("Loss/surrogate", "Loss/value_function", "Policy/kl"))
    resume = compose_cfg(*overrides, "max_iterations=3", f"resume={tmp_path}")  # an MLP policy this time
    with pytest.raises(ValueError, match=r"\(algo.policy\): checkpoint \{'recurrent': '" + cell):
        train(resume, tmp_path / "resumed")


@pytest.mark.parametrize("cell", CELLS)
def test_export_follows_the_module_through_a_reset(cell, tmp_path):
    from leggedrl.tools.export import export
    from leggedrl.tools.policy import ActionMean, load_exported, load_policy

    onnxruntime = pytest.importorskip("onnxruntime")
    checkpoint = write_fresh_checkpoint(tmp_path, f"algo.policy.recurrent={cell}", "algo.policy.rnn_layers=2")
    policy = load_policy(checkpoint)
    assert isinstance(policy.mean, RecurrentActionMean)
    with pytest.raises(TypeError, match="RecurrentActionMean"):
        ActionMean(policy.actor)
    with pytest.raises(TypeError, match="takes \\(observation, actor_recurrent_h"):
        policy.mean(torch.zeros(1, policy.obs_dim))  # a tool that feeds observations only
    paths = export(policy, tmp_path / "export")
    side = OmegaConf.load(paths["sidecar"])
    names = ["actor_recurrent_h", "actor_recurrent_c"] if cell == "lstm" else ["actor_recurrent_h"]
    assert list(side.recurrent_state.inputs) == names and side.recurrent_state.cell == cell
    assert list(side.recurrent_state.shape) == ["batch", 2, 256]
    with pytest.raises(ValueError, match="recurrent policy"):
        load_exported(tmp_path / "export")

    scripted = torch.jit.load(str(paths["torchscript"]))
    session = onnxruntime.InferenceSession(str(paths["onnx"]), providers=["CPUExecutionProvider"])
    generator = torch.Generator().manual_seed(0)
    obs = torch.randn(8, 2, policy.obs_dim, generator=generator)
    starts = torch.zeros(8, 2, 1, dtype=torch.bool)
    starts[0] = starts[5, 1] = True  # world 1 starts a new episode at step 5
    state = {k: torch.zeros(2, 2, 256) for k in names}
    onnx_state = {k: np.zeros((2, 2, 256), np.float32) for k in names}
    script_state = [torch.zeros(2, 2, 256) for _ in names]
    for t in range(8):
        td = TensorDict({"observation": obs[t], EPISODE_START_KEY: starts[t], **state}, batch_size=[2])
        with torch.no_grad():
            td = policy.actor(td)
            scripted_out = scripted(obs[t], *[s.masked_fill(starts[t, :, :, None], 0.0) for s in script_state])
        expected = td["loc"]
        state = {k: td["next", k] for k in names}
        onnx_in = {k: np.where(starts[t, :, :, None].numpy(), 0.0, v).astype(np.float32) for k, v in onnx_state.items()}
        onnx_out = session.run(None, {"observation": obs[t].numpy(), **onnx_in})
        onnx_state = dict(zip(names, onnx_out[1:]))
        script_state = list(scripted_out[1:])
        torch.testing.assert_close(scripted_out[0], expected, atol=1e-5, rtol=0)
        np.testing.assert_allclose(onnx_out[0], expected.numpy(), atol=1e-5, rtol=0)


def test_play_carries_the_state_of_a_recurrent_checkpoint(tmp_path):
    """tools.policy.act (what play runs): the actor's mean from the state in the env's TensorDict, whose next
    state the env carries to the following step and zeroes where an episode starts."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from leggedrl.tools.policy import act, load_policy, nominal_env_config

    checkpoint = write_fresh_checkpoint(tmp_path, "algo.policy.recurrent=lstm", "algo.policy.rnn_hidden=16")
    policy = load_policy(checkpoint)
    env = make_env(nominal_env_config(policy.config, 2), torch.device("cpu"), noise=False)
    td = env.reset()
    for _ in range(4):
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            expected = policy.actor(td.clone())["action"]
            td["action"] = act(policy, td)
        torch.testing.assert_close(td["action"], expected)
        stepped, td = env.step_and_maybe_reset(td)
        assert torch.equal(td["actor_recurrent_h"], stepped["next", "actor_recurrent_h"])  # no episode ended
    assert td["actor_recurrent_h"].abs().sum() > 0


@pytest.mark.gpu
@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
@pytest.mark.parametrize("cell", CELLS)
def test_cuda_graphs_hold_the_recurrent_rollout_and_update(cell):
    """On CUDA the rollout (graphed collector) and the minibatch step (cuda_graph update) are captured with the
    recurrent policy: the replayed rollout never waits for the GPU, and its replay of trajectories in the update
    still gives back the collected log-probabilities.

    In exact fp32: with TF32 (the CUDA default, algo.matmul_precision=high, and cuDNN's RNN kernels) the GRU's
    sequence replay and its step-by-step rollout are two different roundings; the GRU failed this tolerance on an
    H100 in TF32 (2026-12-22, size not printed), which would hide the state bookkeeping this test is about."""
    from leggedrl.runtime.build import make_collector

    cuda = torch.device("cuda")
    cfg = compose_cfg(
        "device=cuda",
        "num_envs=64",
        "env.episode_length_s=0.3",
        f"algo.policy.recurrent={cell}",
        "algo.matmul_precision=highest",
    )
    env = make_env(cfg, cuda, seed=0)
    graph = make_training_graph(cfg, env, cuda, seed=0)
    collector = make_collector(cfg, env, rollout_policy(graph.actor, graph.critic), cuda)
    with torch.backends.cudnn.flags(enabled=True, allow_tf32=False):
        for i in range(3):  # rollout 1 eager, 2 captured and replayed, 3 replayed; the same for the update
            torch.cuda.synchronize()
            torch.cuda.set_sync_debug_mode("error" if i else "default")
            try:
                batch = collector.rollout()
            finally:
                torch.cuda.set_sync_debug_mode("default")
            graph.value_estimator(batch)
            with torch.no_grad(), set_recurrent_mode(True):
                log_prob = graph.actor.get_dist(batch.clone()).log_prob(batch["action"])
            diff = (log_prob - batch["action_log_prob"]).abs().max().item()
            assert diff < 1e-4, f"rollout {i}: the replayed log-probabilities differ by up to {diff:.3g}"
            graph.update(ppo_batch(batch, graph.actor))
    assert batch[EPISODE_START_KEY][:, 1:].any()
    assert isinstance(collector._graph, torch.cuda.CUDAGraph)
    assert isinstance(graph.update._graph, torch.cuda.CUDAGraph)


@pytest.mark.parametrize("policy", ["none", "lstm"])
def test_compile_loss_auto_leaves_a_recurrent_loss_eager(policy, monkeypatch):
    """algo.update.compile_loss=auto compiles on a GPU what a GPU has timed and tested, the feed-forward policy's
    loss; a recurrent one stays eager there (the update is built with compile_loss=False). On the CPU `auto`
    compiles nothing anyway, so the choice is read from what the update is built with."""
    from leggedrl.objectives import update as update_module

    built = {}
    real_init = update_module.PPOUpdate.__init__

    def recording(self, *args, compile_loss=False, **kwargs):
        built["compile_loss"] = compile_loss
        real_init(self, *args, compile_loss=compile_loss, **kwargs)

    monkeypatch.setattr(update_module.PPOUpdate, "__init__", recording)
    cfg = compose_cfg(*SHORT, f"algo.policy.recurrent={policy}", "algo.update.compile_loss=auto")
    make_training_graph(cfg, make_env(cfg, torch.device("cpu")), torch.device("cpu"), seed=0)
    assert built["compile_loss"] == ("auto" if policy == "none" else False)
