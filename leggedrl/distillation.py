"""Teacher-student distillation (DAgger): `python -m leggedrl.train +distill=student distill.teacher_checkpoint=PATH`.

A teacher is a PPO policy whose actor read the privileged, noise-free `critic_observation`
(`+preset=teacher`, envs/critic_observations.py). The student is a normal actor on the policy's
`observation` (noisy, delayed, the last `obs_history` frames stacked), so its checkpoint plays, exports and
evaluates like any PPO one. The story of a distillation run, in order (docs/distillation.md):
  1. read the teacher's checkpoint and check that it fits this run's env (robot, joints, action scale,
     control rate, observation scales, height scan, privileged terms);
  2. build the env (the same batched env as PPO's, writing both entries), the frozen teacher, the student;
  3. loop: collect a rollout with the usual collector -> imitation update -> log -> checkpoint.
In every step the collected policy writes the teacher's action mean on the privileged entry beside the
student's (`teacher_loc`), and the env runs the student's mean, or with probability beta (per world and
step, drawn from the env's generator: the rollout stays one CUDA graph) the teacher's; beta decays as
`beta_initial * beta_decay**iteration`. The update (objectives/distillation.py) regresses the student's mean
onto the stored teacher means over the whole rollout.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn

from leggedrl.objectives.distillation import TEACHER_ACTION_KEY, ImitationUpdate
from leggedrl.recurrent import policy_recurrence
from leggedrl.runtime import checkpoint as ckpt
from leggedrl.runtime.build import make_collector, make_env, validate
from leggedrl.runtime.config import apply_robot_overrides
from leggedrl.runtime.run_logger import RunLogger
from leggedrl.runtime.stop_signal import Preempted, StopSignal
from leggedrl.runtime.utils import resolve_device, seed_everything, synchronized_now
from leggedrl.tools.policy import ActionMean, first_layer_inputs

log = logging.getLogger("leggedrl.train")

# Config entries of the teacher's run that must equal this run's: each decides what the teacher's actions or
# its privileged input mean.
TEACHER_MUST_MATCH = {
    "robot.name": "robot",
    "robot.default_joint_angles": "joints, in action order",
    "robot.action_scale": "action scale",
    "env.clip_actions": "action clip",
    "env.decimation": "control rate (decimation)",
    "env.physics.dt": "physics step",
    "env.obs_scales": "observation scales",
    "env.height_scan": "height scan",
    "env.critic_observation.terms": "privileged observation terms",
}


# ---------------------------------------------------------------------------------------------- the teacher


def read_teacher(cfg: DictConfig) -> tuple[Path, dict[str, Any], DictConfig]:
    """(path, state, config) of `distill.teacher_checkpoint`, checked against this run's config."""
    if not cfg.distill.get("teacher_checkpoint"):
        raise ValueError("distill.teacher_checkpoint is not set: pass the teacher's model_<it>.pt or run directory")
    path = ckpt.resolve_checkpoint(cfg.distill.teacher_checkpoint)
    state = ckpt.load(path, map_location="cpu")
    if "actor" not in state or "config" not in state:
        raise ValueError(f"teacher checkpoint {path} lacks {sorted({'actor', 'config'} - set(state))}")
    teacher_cfg = OmegaConf.create(state["config"])
    key = str(teacher_cfg.algo.get("actor_observation", "observation"))
    if key != "critic_observation":
        raise ValueError(
            f"teacher checkpoint {path}: its actor reads {key!r}, not the privileged 'critic_observation'; train "
            "the teacher with +preset=teacher (algo.actor_observation=critic_observation)"
        )
    check_teacher_fits(teacher_cfg, cfg, path)
    return path, state, teacher_cfg


def check_teacher_fits(teacher_cfg: DictConfig, cfg: DictConfig, path: Path) -> None:
    """A ValueError naming every TEACHER_MUST_MATCH entry where the teacher's run and this one differ."""
    mine = OmegaConf.create(OmegaConf.to_container(apply_robot_overrides(cfg), resolve=True))
    mismatches = ckpt.config_mismatches(teacher_cfg, mine, TEACHER_MUST_MATCH, "teacher")
    if mismatches:
        raise ValueError(
            f"teacher checkpoint {path} does not fit this run:\n"
            + "\n".join(mismatches)
            + "\nchoose the teacher's robot, terrain and options on the command line"
        )


def make_teacher(teacher_cfg: DictConfig, state: Mapping[str, Any], env, path: Path, device) -> nn.Module:
    """The teacher's actor on this env's privileged entry, frozen, as a module writing its action mean."""
    key = "critic_observation"
    if key not in env.observation_spec.keys():
        raise ValueError("distillation needs the privileged entry: set env.critic_observation.enabled=true")
    obs_dim, action_dim = env.observation_spec[key].shape[-1], env.action_spec.shape[-1]
    trained_on = first_layer_inputs(state["actor"])
    if trained_on != obs_dim:
        raise ValueError(
            f"teacher checkpoint {path}: its actor takes {trained_on} privileged inputs, this env writes {obs_dim}"
        )
    actor = instantiate(teacher_cfg.algo.actor, _convert_="all")(obs_dim=obs_dim, action_dim=action_dim, obs_key=key)
    actor.load_state_dict(state["actor"])
    actor.to(device).eval().requires_grad_(False)
    return TensorDictModule(ActionMean(actor), in_keys=[key], out_keys=[TEACHER_ACTION_KEY])


def start_from_teacher_std(student: nn.Module, student_cfg: DictConfig, teacher_state, teacher_cfg) -> None:
    """Set the student's action std to the teacher's. The imitation loss leaves the std alone (the rollout runs
    means), so this is the std a PPO fine-tune of the student starts exploring with, instead of `init_std`."""
    saved = [v for k, v in teacher_state["actor"].items() if k.endswith("state_independent_scale")]
    params = [p for name, p in student.named_parameters() if name.endswith("state_independent_scale")]
    if len(saved) != 1 or len(params) != 1 or saved[0].shape != params[0].shape:
        raise ValueError("the teacher's and the student's actors must each have one action-std parameter per joint")

    def is_log(cfg: DictConfig) -> bool:
        return str(cfg.algo.actor.get("std_parameterization", "raw")) == "log"

    std = saved[0].exp() if is_log(teacher_cfg) else saved[0]
    with torch.no_grad():
        params[0].copy_(std.log() if is_log(student_cfg) else std)


# ---------------------------------------------------------------------------------------------- the rollout policy


class DAggerPolicy(nn.Module):
    """teacher mean -> student (loc, scale, action) -> the action the env runs: the teacher's mean with
    probability `beta` (per world and step), else the student's mean. Random draws from `generator` (the env's:
    the graphed collector registers it); `beta` is a buffer set in place between rollouts."""

    def __init__(self, teacher: nn.Module, student: nn.Module, generator: torch.Generator, beta: float):
        super().__init__()
        self.teacher, self.student, self.generator = teacher, student, generator
        self.register_buffer("beta", torch.tensor(float(beta), device=generator.device))

    def set_beta(self, beta: float) -> None:
        self.beta.fill_(float(beta))

    def forward(self, td):
        td = self.student(self.teacher(td))
        loc, teacher = td["loc"], td[TEACHER_ACTION_KEY]
        draw = torch.rand((*loc.shape[:-1], 1), device=loc.device, generator=self.generator)
        td["action"] = torch.where(draw < self.beta, teacher, loc)
        return td


def beta_at(distill: DictConfig, iteration: int) -> float:
    """The probability that the env runs the teacher's action in `iteration`'s rollout."""
    return float(distill.beta_initial) * float(distill.beta_decay) ** iteration


def _loc_module(actor: nn.Module) -> nn.Module:
    """The student's TensorDictModule writing `loc` (and `scale`) from its observation: what the loss trains."""
    for module in actor.modules():
        if isinstance(module, TensorDictModule) and not isinstance(module, TensorDictSequential):
            if "loc" in module.out_keys:
                return module
    raise TypeError(f"the student actor ({type(actor).__name__}) has no TensorDictModule writing 'loc'")


@dataclass
class DistillationGraph:
    """The learning side of a distillation run, in the shape train.save expects."""

    actor: nn.Module  # the student
    optimizer: torch.optim.Optimizer
    update: ImitationUpdate
    teacher: dict[str, Any]  # where the teacher came from

    def state_dict(self) -> dict[str, Any]:
        return {
            "actor": self.actor.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "update_generator": self.update.generator.get_state(),
            "teacher": self.teacher,
        }


# ---------------------------------------------------------------------------------------------- the run


def distill(cfg: DictConfig, run_dir: Path, since: float | None = None) -> dict[str, float]:
    """Run `cfg.max_iterations` DAgger iterations; returns the last iteration's metrics. `since`: the process's
    start (`time.perf_counter()`), where `time_limit_s` counts from (default: this call)."""
    from leggedrl.train import save  # the same checkpoint as PPO's (train.py imports this module lazily)

    _refuse_unsupported(cfg)
    resume_state = None
    if cfg.resume:  # found, read and checked against the config before anything is built, as in train.py

        def refuse_a_ppo_run(path: Path, state: dict) -> None:
            if "teacher" not in state:
                raise ValueError(
                    f"resume={cfg.resume}: {path} is not a distillation checkpoint (no teacher); to start PPO "
                    "from a student's actor use init_actor= without +distill"
                )

        # +distill=student chose this story: not an override to apply
        cfg, _, resume_state = ckpt.resume(cfg, run_dir, refuse_a_ppo_run, story_group="distill")
    validate(cfg)
    teacher_path, teacher_state, teacher_cfg = read_teacher(cfg)
    cfg = apply_robot_overrides(cfg)
    device = resolve_device(cfg.device)
    seed = int(cfg.seed)
    seed_everything(seed)

    env = make_env(cfg, device, seed=int(cfg.env.seed))
    cfg.env.buffers.nconmax, cfg.env.buffers.njmax = env.base_env.sim.buffers.nconmax, env.base_env.sim.buffers.njmax
    teacher = make_teacher(teacher_cfg, teacher_state, env, teacher_path, device)
    obs_dim, action_dim = env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1]
    student = instantiate(cfg.algo.actor, _convert_="all")(obs_dim=obs_dim, action_dim=action_dim).to(device)
    start_from_teacher_std(student, cfg, teacher_state, teacher_cfg)
    dist = cfg.distill
    optimizer = torch.optim.Adam(student.parameters(), lr=float(dist.learning_rate))
    generator = torch.Generator(device=device)
    generator.manual_seed(seed)
    update = ImitationUpdate(
        _loc_module(student),
        optimizer,
        int(dist.num_epochs),
        int(dist.num_minibatches),
        float(dist.max_grad_norm),
        generator,
    )
    graph = DistillationGraph(
        student, optimizer, update, {"checkpoint": str(teacher_path), "iteration": int(teacher_state["iteration"])}
    )
    start_iteration = 0 if resume_state is None else restore(resume_state, graph, env)
    policy = DAggerPolicy(teacher, student, env.base_env.generator, beta_at(dist, start_iteration))
    collector = make_collector(cfg, env, policy, device)
    config = OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    logger = RunLogger(cfg.logger, run_dir, config, int(cfg.max_iterations), start_iteration)
    log.info("distilling teacher %s (iteration %d) into a student", teacher_path, graph.teacher["iteration"])

    frames = int(cfg.num_steps_per_env) * int(cfg.num_envs)
    metrics: dict[str, float] = {}
    stopped_at = None
    batches = iter(collector)
    with StopSignal(cfg.get("time_limit_s"), since=since) as stop:
        try:
            for iteration in range(start_iteration, int(cfg.max_iterations)):
                beta = beta_at(dist, iteration)
                policy.set_beta(beta)
                t0 = synchronized_now(device)
                batch = next(batches)
                t1 = synchronized_now(device)
                losses = update(batch.reshape(-1))
                t2 = synchronized_now(device)
                metrics = distillation_metrics(env, losses, beta, t1 - t0, t2 - t1, frames, iteration)
                last = iteration == int(cfg.max_iterations) - 1
                if iteration % int(cfg.log_interval) == 0 or last:
                    logger.log(iteration, metrics)
                logger.append_jsonl(iteration, metrics)
                stopping = not last and stop.requested(device)
                path = run_dir / f"model_{iteration + 1}.pt"
                if (iteration + 1) % int(cfg.save_interval) == 0 or last or stopping:
                    save(path, graph, env, cfg, iteration + 1)
                if stopping:
                    stopped_at = path
                    log.warning("stopped on request: %s written; resume with resume=%s", path, run_dir)
                    break
        finally:
            logger.close()
            collector.shutdown()
    if stopped_at is not None:
        raise Preempted(stopped_at)
    return metrics


def restore(state: Mapping[str, Any], graph: DistillationGraph, env) -> int:
    """Load a distillation checkpoint into the student, its optimizer and generator, the env and the global random
    streams (before the env's first reset); returns the iteration to continue from."""
    state = ckpt.fit_generator_states(
        state, {"update_generator": graph.update.generator, "env_generator": env.base_env.generator}
    )
    graph.actor.load_state_dict(state["actor"])
    graph.optimizer.load_state_dict(state["optimizer"])
    graph.update.generator.set_state(state["update_generator"])
    env.base_env.load_state_dict(state)
    ckpt.set_rng_state(state["rng"])
    return int(state["iteration"])


# What a PPO run that starts from a student's actor (`init_actor=`) must share with the student's run.
INIT_ACTOR_MUST_MATCH = {
    "robot.name": "robot",
    "robot.default_joint_angles": "joints, in action order",
    "env.height_scan": "height scan",
    "env_transforms.obs_history.length": "observation history (obs_history)",
    "algo.actor.hidden_dims": "actor network shape",
    "algo.actor.activation": "actor activation",
    "algo.actor.std_parameterization": "actor std parameterization",
}


def start_actor_from(checkpoint: str | Path, actor: nn.Module, cfg: DictConfig) -> Path:
    """Load the actor of `checkpoint` (a distilled student's, or any PPO run's) into this PPO run's fresh actor:
    `init_actor=` (docs/distillation.md: PPO fine-tuning of a student). The critic, optimizer and iteration
    start fresh; `resume=` is the way to continue a run instead."""
    path = ckpt.resolve_checkpoint(checkpoint)
    state = ckpt.load(path, map_location="cpu")
    saved = OmegaConf.create(state.get("config") or {})
    mine = OmegaConf.create(OmegaConf.to_container(apply_robot_overrides(cfg), resolve=True))
    mismatches = ckpt.config_mismatches(saved, mine, INIT_ACTOR_MUST_MATCH, "checkpoint")
    if mismatches:
        raise ValueError(
            f"init_actor={checkpoint}: the actor of {path} does not fit this run:\n" + "\n".join(mismatches)
        )
    try:
        actor.load_state_dict(state["actor"])
    except RuntimeError as err:  # e.g. another observation layout than the config comparison covers
        raise ValueError(f"init_actor={checkpoint}: the actor of {path} does not fit this run's actor: {err}") from err
    log.info("the actor starts from %s (iteration %d); critic and optimizer start fresh", path, state["iteration"])
    return path


def _refuse_unsupported(cfg: DictConfig) -> None:
    for key in ("beta_initial", "beta_decay"):
        value = float(cfg.distill[key])
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"distill.{key}={value} is invalid: it must be in [0, 1]")
    if int(os.environ.get("WORLD_SIZE", 1)) > 1:
        raise ValueError("distillation runs in one process: launch it without torchrun")
    key = str(cfg.algo.get("actor_observation", "observation"))
    if key != "observation":
        raise ValueError(
            f"algo.actor_observation={key}: the student reads the policy's observation; drop +preset=teacher"
        )
    recurrent = policy_recurrence(cfg.algo.get("policy"))["recurrent"]
    if recurrent != "none":
        raise ValueError(
            f"algo.policy.recurrent={recurrent}: the student is an MLP over the observation history "
            "(docs/distillation.md); set algo.policy.recurrent=none and obs_history=N for its memory"
        )


def distillation_metrics(env, losses, beta, collect_s, learn_s, frames, iteration) -> dict[str, float]:
    """The iteration's metrics: the imitation loss, beta, and the env's episode statistics under train.py's names."""
    from leggedrl.train import episode_metrics, perf_metrics

    stats = env.base_env.pop_episode_stats()
    learning = {"Loss/imitation": losses["loss_imitation"], "Distill/beta": beta}
    return {**perf_metrics(collect_s, learn_s, frames, iteration), **learning, **episode_metrics(stats)}
