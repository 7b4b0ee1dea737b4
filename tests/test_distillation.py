"""Teacher-student distillation (leggedrl/distillation.py, docs/distillation.md): a teacher whose actor reads the
privileged entry, the DAgger rollout policy (which action runs, graph-safe draws), the imitation update that
learns, the checks on the teacher's checkpoint, and a whole teacher -> student run whose checkpoint the tools
load like a PPO one."""

from __future__ import annotations

import json

import pytest
import torch
from conftest import CONF, TINY_STAIRS, compose_cfg, count_host_reads
from fresh_checkpoint import write_fresh_checkpoint
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from tensordict import TensorDict

from leggedrl.collectors import GraphedCollector
from leggedrl.distillation import (
    DAggerPolicy,
    beta_at,
    check_teacher_fits,
    make_teacher,
    read_teacher,
    start_actor_from,
    start_from_teacher_std,
)
from leggedrl.models import make_actor
from leggedrl.objectives.distillation import TEACHER_ACTION_KEY, ImitationUpdate, imitation_loss
from leggedrl.runtime import checkpoint as ckpt
from leggedrl.runtime.build import make_env, make_training_graph
from leggedrl.tools.policy import load_policy
from leggedrl.train import train

TINY = ("device=cpu", "num_envs=4", "num_steps_per_env=4", "algo.update.num_minibatches=2", "algo.update.num_epochs=2")
TEACHER = ("+preset=teacher",)


def student_cfg(teacher: str, *overrides: str):
    return compose_cfg(*TINY, "logger=none", "+distill=student", f"distill.teacher_checkpoint={teacher}", *overrides)


@pytest.fixture(scope="module")
def teacher_checkpoint(tmp_path_factory):
    """A fresh teacher's model_0.pt (train.py's own save): no training needed to check what reads it."""
    return write_fresh_checkpoint(tmp_path_factory.mktemp("teacher"), *TEACHER)


# ---------------------------------------------------------------------------------------------- the teacher


def test_a_teacher_actor_reads_the_privileged_entry():
    cfg = compose_cfg("device=cpu", "num_envs=2", "logger=none", *TEACHER)
    env = make_env(cfg, torch.device("cpu"))
    graph = make_training_graph(cfg, env, torch.device("cpu"))
    assert graph.actor.in_keys == ["critic_observation"] and graph.critic.in_keys == ["critic_observation"]
    privileged = env.observation_spec["critic_observation"].shape[-1]
    assert graph.actor.module[0].module[0][0].in_features == privileged != env.observation_spec["observation"].shape[-1]


def test_a_privileged_actor_without_the_entry_is_refused():
    cfg = compose_cfg("device=cpu", "num_envs=2", "logger=none", "algo.actor_observation=critic_observation")
    env = make_env(cfg, torch.device("cpu"))
    with pytest.raises(ValueError, match="env.critic_observation.enabled=true"):
        make_training_graph(cfg, env, torch.device("cpu"))
    cfg.algo.actor_observation = "state"
    with pytest.raises(ValueError, match=r"algo.actor_observation='state' is invalid.*critic_observation"):
        make_training_graph(cfg, env, torch.device("cpu"))


def test_the_tools_for_a_robot_refuse_a_teacher_and_the_simulation_tools_load_it(teacher_checkpoint):
    with pytest.raises(ValueError, match=r"distillation teacher.*\+distill=student"):
        load_policy(teacher_checkpoint)
    teacher = load_policy(teacher_checkpoint, privileged=True)
    assert teacher.input_key == "critic_observation" and teacher.obs_dim > 48


# ---------------------------------------------------------------------------------------------- checks on the teacher


def test_a_teacher_of_another_robot_or_observation_layout_is_refused_naming_both(teacher_checkpoint):
    teacher_cfg = OmegaConf.create(ckpt.load(teacher_checkpoint)["config"])
    with pytest.raises(ValueError) as refused:
        check_teacher_fits(teacher_cfg, student_cfg(str(teacher_checkpoint), "robot=anymal_c"), teacher_checkpoint)
    assert "robot (robot.name): teacher 'a1', this run 'anymal_c'" in str(refused.value)
    assert "joints, in action order" in str(refused.value)
    with pytest.raises(ValueError, match=r"height scan \(env.height_scan\)"):
        check_teacher_fits(teacher_cfg, student_cfg(str(teacher_checkpoint), "terrain=rough"), teacher_checkpoint)
    check_teacher_fits(teacher_cfg, student_cfg(str(teacher_checkpoint)), teacher_checkpoint)  # its own settings fit


def test_a_recurrent_student_is_refused_before_anything_is_built(teacher_checkpoint, tmp_path):
    """Its imitation update reads no memory: unrefused, it failed after a whole rollout with a KeyError."""
    from leggedrl.distillation import distill

    with pytest.raises(ValueError, match=r"algo.policy.recurrent=lstm: the student is an MLP.*obs_history=N"):
        distill(student_cfg(str(teacher_checkpoint), "algo.policy.recurrent=lstm"), tmp_path)


def test_a_teacher_that_reads_the_policy_observation_is_refused(tmp_path):
    plain = write_fresh_checkpoint(tmp_path)
    with pytest.raises(ValueError, match=r"reads 'observation'.*\+preset=teacher"):
        read_teacher(student_cfg(str(plain)))


def test_a_teacher_whose_privileged_terms_differ_is_refused(teacher_checkpoint):
    cfg = student_cfg(str(teacher_checkpoint), "env.critic_observation.terms=[policy,friction]")
    with pytest.raises(ValueError, match=r"privileged observation terms"):
        read_teacher(cfg)


def test_the_distill_config_is_typed():
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        with pytest.raises(Exception, match="num_epochs"):
            compose("train", overrides=["+distill=student", "distill.num_epochs=many"])
        with pytest.raises(Exception, match="unknown_key"):
            compose("train", overrides=["+distill=student", "distill.unknown_key=1"])


# ---------------------------------------------------------------------------------------------- the rollout policy


def _dagger(teacher_checkpoint, beta: float, *overrides: str):
    cfg = student_cfg(str(teacher_checkpoint), "num_steps_per_env=6", *overrides)
    env = make_env(cfg, torch.device("cpu"))
    path, state, teacher_cfg = read_teacher(cfg)
    teacher = make_teacher(teacher_cfg, state, env, path, torch.device("cpu"))
    student = make_actor(env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1], (32,))
    return cfg, env, DAggerPolicy(teacher, student, env.base_env.generator, beta)


def test_beta_picks_the_teacher_or_the_student_mean_per_world_and_step(teacher_checkpoint):
    cfg, env, policy = _dagger(teacher_checkpoint, 1.0)
    assert not any(p.requires_grad for p in policy.teacher.parameters())  # frozen
    assert env.observation_spec["observation"].shape[-1] == 5 * 48  # the student's default history: 5 frames
    td = env.reset()
    with torch.no_grad():
        out = policy(td.clone())
        assert torch.equal(out["action"], out[TEACHER_ACTION_KEY])
        policy.set_beta(0.0)
        out = policy(td.clone())
        assert torch.equal(out["action"], out["loc"])  # the student's mean, not its sample
        policy.set_beta(0.5)
        picks = []
        for _ in range(20):
            out = policy(td.clone())
            picks.append((out["action"] == out[TEACHER_ACTION_KEY]).all(-1).float())
    share = torch.stack(picks).mean()
    assert 0.2 < share < 0.8  # about half the (world, step) pairs run the teacher's action
    assert beta_at(cfg.distill, 0) == 1.0 and beta_at(cfg.distill, 2) == pytest.approx(0.95**2)


def test_a_dagger_rollout_is_capturable(teacher_checkpoint):
    """The graphed collector's contract with the DAgger policy in it: no host read in a rollout, the teacher's
    mean stored in every step, the env's generator the only source of the mixing draws."""
    cfg, env, policy = _dagger(teacher_checkpoint, 0.5, "env.episode_length_s=0.1")
    collector = GraphedCollector(env, policy, frames_per_batch=cfg.num_steps_per_env * cfg.num_envs)
    collector.rollout()  # allocates the storage
    batch = []
    assert count_host_reads(lambda: batch.append(collector.rollout())) == 0
    assert batch[0][TEACHER_ACTION_KEY].shape == batch[0]["action"].shape == (4, 6, 12)
    assert batch[0]["next", "done"].sum() > 0  # resets inside the rollout


# ---------------------------------------------------------------------------------------------- the update


def test_the_imitation_update_fits_the_teacher_on_a_fixed_batch():
    torch.manual_seed(0)
    obs = torch.randn(256, 10)
    target = torch.tanh(obs @ torch.randn(10, 3))  # a teacher's means: some smooth function of the observation
    batch = TensorDict({"observation": obs, TEACHER_ACTION_KEY: target}, batch_size=[256])
    student = make_actor(10, 3, (64, 64))
    mean = student.module[0]
    with torch.no_grad():
        before = float(imitation_loss(mean, batch))
    update = ImitationUpdate(mean, torch.optim.Adam(student.parameters(), lr=3e-3), num_epochs=5, num_minibatches=4)
    for _ in range(3):
        logged = update(batch)["loss_imitation"]
    with torch.no_grad():
        after = float(imitation_loss(mean, batch))
    print(f"imitation loss {before:.4f} -> {after:.4f}")
    assert after < 0.3 * before and logged < before
    with pytest.raises(ValueError, match=r"distill.num_epochs=0"):
        ImitationUpdate(mean, torch.optim.Adam(student.parameters()), num_epochs=0)


@pytest.mark.parametrize(("teacher", "student"), [("raw", "raw"), ("raw", "log"), ("log", "raw")])
def test_the_student_starts_with_the_teachers_action_std(teacher, student):
    """The std a PPO fine-tune of the student explores with: the teacher's, in the student's parameterization."""
    teacher_actor = make_actor(4, 3, (8,), init_std=0.3, std_parameterization=teacher)
    student_actor = make_actor(6, 3, (8,), init_std=1.0, std_parameterization=student)
    cfg = lambda p: OmegaConf.create({"algo": {"actor": {"std_parameterization": p}}})  # noqa: E731
    start_from_teacher_std(student_actor, cfg(student), {"actor": teacher_actor.state_dict()}, cfg(teacher))
    (param,) = [p for n, p in student_actor.named_parameters() if n.endswith("state_independent_scale")]
    std = param.exp() if student == "log" else param
    torch.testing.assert_close(std.detach(), torch.full((3,), 0.3))


def test_init_actor_refuses_a_checkpoint_of_another_history_naming_it(tmp_path):
    student_like = write_fresh_checkpoint(tmp_path, "obs_history=5")
    cfg = compose_cfg("device=cpu", "num_envs=2", "logger=none", f"init_actor={student_like}")
    with pytest.raises(ValueError, match=r"observation history \(obs_history\).*checkpoint 5, this run 1"):
        start_actor_from(cfg.init_actor, make_actor(48, 12), cfg)


def test_a_ppo_resume_from_a_distillation_checkpoint_is_refused_naming_the_ways_on(tmp_path):
    path = write_fresh_checkpoint(tmp_path)
    state = torch.load(path, weights_only=False)
    state["teacher"] = {"path": "teacher.pt", "iteration": 1}  # what marks a distillation checkpoint
    torch.save(state, path)
    cfg = compose_cfg("device=cpu", "num_envs=2", "logger=none", f"resume={path}")
    with pytest.raises(ValueError, match=r"distillation checkpoint.*\+distill=student.*init_actor="):
        train(cfg, tmp_path / "run")


# ---------------------------------------------------------------------------------------------- a whole run


@pytest.mark.slow
def test_a_trained_teacher_distils_into_a_student_the_tools_load(tmp_path):
    """1 PPO iteration of a teacher, 2 DAgger iterations of a student from its run directory, resumed for a
    third; the student's checkpoint loads like a PPO one: play, evaluate's tracking test with the history, the
    export; a PPO fine-tune starts from it."""
    from leggedrl.tools.evaluate import evaluate
    from leggedrl.tools.export import export
    from leggedrl.tools.play import play

    teacher_run = tmp_path / "teacher"
    train(compose_cfg(*TINY, "logger=none", "max_iterations=1", *TEACHER), teacher_run)
    first = tmp_path / "student_first"
    train(student_cfg(str(teacher_run), "max_iterations=2", "save_interval=1", "distill.num_minibatches=2"), first)
    lines = [json.loads(line) for line in (first / "metrics.jsonl").read_text().splitlines()]
    assert [line["iteration"] for line in lines] == [0, 1]
    losses = [line["Loss/imitation"] for line in lines]
    print(f"imitation loss per iteration: {losses}")
    assert losses[-1] < losses[0]  # the student comes closer to the teacher
    run = tmp_path / "student"
    resumed = student_cfg(str(teacher_run), "max_iterations=3", "distill.num_minibatches=2", f"resume={first}")
    metrics = train(resumed, run)
    assert torch.isfinite(torch.tensor(metrics["Loss/imitation"])) and metrics["Distill/beta"] == pytest.approx(0.9025)
    assert sorted(p.name for p in run.glob("model_*.pt")) == ["model_3.pt"]  # iterations 3.. only

    state = ckpt.load(run / "model_3.pt")
    assert state["iteration"] == 3 and state["teacher"]["checkpoint"] == str(teacher_run / "model_1.pt")
    student = load_policy(run)
    assert (student.input_key, student.obs_dim, student.action_dim) == ("observation", 5 * 48, 12)
    teacher_std = [v for k, v in ckpt.load(teacher_run)["actor"].items() if k.endswith("state_independent_scale")]
    assert torch.equal(student.actor.state_dict()["module.0.module.1.state_independent_scale"], teacher_std[0])
    for key, value in state["actor"].items():
        assert torch.equal(student.actor.state_dict()[key], value)

    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        eval_cfg = compose(
            "evaluate",
            overrides=[
                f"checkpoint={run}",
                "device=cpu",
                f"out={tmp_path / 'eval'}",
                "traversability.enabled=false",
                "tracking.num_commands=2",
                "tracking.repeats=1",
                "tracking.steps=3",
                "tracking.settle_steps=1",
            ],
        )
    play_overrides = [f"checkpoint={run}", "device=cpu", "steps=2", "width=64", "height=48", f"video={tmp_path}/a.mp4"]
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        play_cfg = compose("play", overrides=play_overrides)
    pytest.importorskip("imageio_ffmpeg", reason="play writes an MP4 (imageio-ffmpeg)")
    assert play(play_cfg)["frames"] == 3
    play_cfg.checkpoint = str(teacher_run)  # a teacher plays on its privileged entry
    assert play(play_cfg)["frames"] == 3
    tables = evaluate(eval_cfg)  # the student takes 5 frames: evaluate stacks them
    assert sum(row["robots"] for row in tables["tracking"]) == 2
    eval_cfg.checkpoint = str(teacher_run)  # and the teacher runs there on its privileged entry
    assert sum(row["robots"] for row in evaluate(eval_cfg)["tracking"]) == 2

    pytest.importorskip("onnx", reason="the ONNX export needs the onnx package")
    paths = export(student, tmp_path / "export", torchscript=False)
    side = OmegaConf.load(paths["sidecar"])
    assert side.input.size == 240 and side.observation.history_length == 5
    with pytest.raises(ValueError, match="distillation teacher"):
        load_policy(teacher_run)  # what export does with a teacher

    # PPO fine-tuning: a fresh PPO run whose actor starts as the student's (the same observation settings)
    finetune = compose_cfg(
        *TINY, "logger=none", "max_iterations=1", f"init_actor={run}", "obs_history=5",
        "noise.height_scan_dropout.probability=0.05", "env.critic_observation.enabled=true",
    )  # fmt: skip
    env = make_env(finetune, torch.device("cpu"))
    graph = make_training_graph(finetune, env, torch.device("cpu"))
    start_actor_from(finetune.init_actor, graph.actor, finetune)
    for key, value in state["actor"].items():
        assert torch.equal(graph.actor.state_dict()[key], value)
    metrics = train(finetune, tmp_path / "finetune")
    assert "Loss/surrogate" in metrics and ckpt.load(tmp_path / "finetune")["iteration"] == 1


def test_a_distillation_run_refuses_a_ppo_resume_a_privileged_student_and_a_bad_beta(teacher_checkpoint, tmp_path):
    with pytest.raises(ValueError, match=r"is not a distillation checkpoint.*init_actor="):
        train(student_cfg(str(teacher_checkpoint), f"resume={teacher_checkpoint}"), tmp_path / "a")
    with pytest.raises(ValueError, match="the student reads the policy's observation"):
        train(student_cfg(str(teacher_checkpoint), "algo.actor_observation=critic_observation"), tmp_path / "b")
    with pytest.raises(ValueError, match=r"distill.beta_decay=1.5 is invalid: it must be in \[0, 1\]"):
        train(student_cfg(str(teacher_checkpoint), "distill.beta_decay=1.5"), tmp_path / "c")


def test_a_distillation_past_its_time_limit_stops_with_a_checkpoint(teacher_checkpoint, tmp_path):
    """The runner boxes the student as it boxes PPO runs: time_limit_s (counted from the process's start, long past
    here) ends the first iteration with its checkpoint and exit status 75."""
    from leggedrl.runtime.stop_signal import EXIT_PREEMPTED

    cfg = student_cfg(str(teacher_checkpoint), "max_iterations=50", "save_interval=100", "time_limit_s=0.001")
    with pytest.raises(SystemExit) as stopped:
        train(cfg, tmp_path / "run")
    assert stopped.value.code == EXIT_PREEMPTED
    assert sorted(p.name for p in (tmp_path / "run").glob("model_*.pt")) == ["model_1.pt"]


# ---------------------------------------------------------------------------------------------- on a GPU


@pytest.mark.gpu
def test_a_graphed_dagger_rollout_on_cuda_stores_the_teachers_means_and_runs_the_chosen_action(teacher_checkpoint):
    """The default collector replays the whole rollout as one CUDA graph: every replay must run the DAgger
    policy afresh (teacher means of that step's privileged entry, the student's mean where beta says so)."""
    cuda = torch.device("cuda")
    cfg = student_cfg(str(teacher_checkpoint), "device=cuda", "num_envs=64", "num_steps_per_env=8")
    env = make_env(cfg, cuda)
    path, state, teacher_cfg = read_teacher(cfg)
    teacher = make_teacher(teacher_cfg, state, env, path, cuda)
    student = make_actor(env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1]).to(cuda)
    policy = DAggerPolicy(teacher, student, env.base_env.generator, 0.0)
    collector = GraphedCollector(env, policy, frames_per_batch=8 * 64)
    for beta in (0.0, 0.0, 0.0, 1.0):  # eager, capture + replay, replay, replay with the teacher in charge
        policy.set_beta(beta)
        batch = collector.rollout().clone()
    assert collector._graph is not None
    with torch.no_grad():
        expected = teacher(batch.clone())[TEACHER_ACTION_KEY]
    # the graph's GEMMs are one step (64 rows) at a time, the recomputation's 512 rows: cuBLAS may pick other kernels
    torch.testing.assert_close(batch[TEACHER_ACTION_KEY], expected, rtol=1e-4, atol=1e-5)
    torch.testing.assert_close(batch["action"], batch[TEACHER_ACTION_KEY])  # beta = 1, set after the capture


@pytest.mark.gpu
def test_a_distillation_run_on_cuda(teacher_checkpoint, tmp_path):
    cfg = student_cfg(str(teacher_checkpoint), "device=cuda", "num_envs=64", "num_steps_per_env=8", "max_iterations=4")
    metrics = train(cfg, tmp_path)
    assert torch.isfinite(torch.tensor(metrics["Loss/imitation"])) and (tmp_path / "model_4.pt").exists()
    assert load_policy(tmp_path).obs_dim == 5 * 48


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["teacher", "student"])
def test_evaluate_traversability_runs_a_teacher_and_a_history_student(tmp_path, kind):
    """The comparison the workflow ends with: evaluate's stairs test takes both (fresh networks here)."""
    from leggedrl.tools.evaluate import run_traversability, traversability_env

    overrides = TEACHER if kind == "teacher" else ("obs_history=5", "env.critic_observation.enabled=true")
    policy = load_policy(write_fresh_checkpoint(tmp_path, *TINY_STAIRS, *overrides), privileged=True)
    env = traversability_env(policy, dict(policy.config.terrain), 1, 0.75, [-0.1, 0.1], torch.device("cpu"), 0)
    table = run_traversability(env, policy, steps=2)
    assert [(row["terrain"], row["level"], row["robots"]) for row in table] == [("stairs_up", lv, 1) for lv in (0, 1)]
