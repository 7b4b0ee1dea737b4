"""Turn the composed Hydra config into the parts of the training graph.

Each part is a `_target_` in conf/: this module only fills in what a part needs from the others
(the env's observation size for the models, the critic for the value estimator, ...).
"""

from __future__ import annotations

import dataclasses
import logging
import re
from dataclasses import dataclass
from typing import Any

import torch
from hydra.utils import instantiate
from omegaconf import DictConfig
from torchrl.envs import EnvBase, TransformedEnv
from torchrl.envs.transforms import Compose, Transform

from leggedrl.envs import LeggedEnv
from leggedrl.envs.buffer_probe import probe_buffer_sizes
from leggedrl.envs.observations import per_element
from leggedrl.envs.sim import BufferSizes
from leggedrl.envs.sync_free_reset import SyncFreeResetEnv
from leggedrl.objectives import PPOUpdate
from leggedrl.recurrent import policy_recurrence, validate_recurrence
from leggedrl.runtime.config import apply_robot_overrides
from leggedrl.transforms import ObservationDropout, ObservationHistory, UniformObservationNoise

log = logging.getLogger(__name__)


def make_env(
    cfg: DictConfig, device: torch.device, num_envs: int | None = None, noise: bool = True, seed: int | None = None
) -> TransformedEnv:
    """The leggedrl env wrapped in the TorchRL transforms of `cfg.env_transforms`, in order
    (in a `SyncFreeResetEnv` with `cfg.sync_free_reset`).

    Each entry is a `_target_`: a Transform, or a factory (`_partial_: true`) called with the base env
    that returns a Transform, a list of them, or None. `noise=False` leaves out `observation_noise` (evaluation).
    `seed` replaces `cfg.env.seed` (a data-parallel rank passes `cfg.seed + rank`). The robot's
    `reward_overrides` / `height_scan_overrides` are merged into the env's settings first.
    """
    cfg = apply_robot_overrides(cfg)
    overrides = {"device": device}
    if num_envs is not None:
        overrides["num_envs"] = num_envs
    if seed is not None:
        overrides["seed"] = seed
    if "auto" in (cfg.env.buffers.nconmax, cfg.env.buffers.njmax):
        overrides["buffers"] = _probed_buffers(cfg, device, overrides)
    base: LeggedEnv = instantiate(cfg.env, _convert_="all", **overrides)
    transforms: list[Transform] = []
    for name, node in (cfg.get("env_transforms") or {}).items():
        if name == "observation_noise" and not noise:
            continue
        made = instantiate(node, _convert_="all")
        made = made if isinstance(made, Transform) else made(base)
        if made is not None:  # a factory may return several (a list: TorchRL mis-parents a nested Compose)
            transforms.extend(made if isinstance(made, list) else [made])
    wrapper = SyncFreeResetEnv if cfg.get("sync_free_reset", False) else TransformedEnv
    return wrapper(base, Compose(*transforms)).to(device)


# Worlds the buffer probe runs (at most num_envs). A world's constraint rows have a long tail, so the peak that
# njmax doubles grows with the samples: ANYmal C flailing on the rough mix peaked at 73-97 rows in 64 worlds x 100
# steps (njmax 128-194) and at 97-102 in 512-1024 worlds, and a 4096-robot run at njmax 138 lost a world to it in
# ~46 M world-steps (docs/training.md, "Contact buffers"). On CUDA the probe's eager steps are bound by their
# launches: 1024 A1 on the rough mix took 3.2 s with the probe env's build (H200, docs/benchmarks.md); on the CPU
# time grows with worlds: 64.
PROBE_WORLDS = {"cuda": 1024, "cpu": 64}


def probe_worlds(device: torch.device, num_envs: int) -> int:
    """How many worlds the buffer probe of a `num_envs` env on `device` runs."""
    return min(num_envs, PROBE_WORLDS.get(torch.device(device).type, PROBE_WORLDS["cpu"]))


def _probed_buffers(cfg: DictConfig, device: torch.device, overrides: dict) -> dict[str, int]:
    """`env.buffers` with each `auto` entry sized by a short probe of this robot on this terrain."""
    num_envs = int(overrides.get("num_envs", cfg.env.num_envs))
    probe_overrides = {**overrides, "num_envs": probe_worlds(device, num_envs)}

    def make_probe_env(sizes: BufferSizes) -> LeggedEnv:
        return instantiate(cfg.env, _convert_="all", **probe_overrides, buffers=dataclasses.asdict(sizes))

    sizes, peak = probe_buffer_sizes(make_probe_env)
    chosen = {
        key: int(getattr(sizes, key)) if cfg.env.buffers[key] == "auto" else int(cfg.env.buffers[key])
        for key in ("nconmax", "njmax")
    }
    log.info(
        "env.buffers from a probe of %d worlds: peak nconmax %d (contacts or broadphase pairs per world, at least a "
        "robot's geoms that can pair with the ground), njmax %d "
        "-> nconmax=%d njmax=%d",
        probe_overrides["num_envs"],
        peak.nconmax,
        peak.njmax,
        chosen["nconmax"],
        chosen["njmax"],
    )
    return chosen


def observation_noise(
    env: LeggedEnv, scales: dict[str, float], enabled: bool = True, height_scan_dropout: dict | None = None
) -> Transform | None:
    """legged_gym's uniform observation noise, one scale per observation component of the env's layout; then,
    with `height_scan_dropout.probability` > 0 and a height scan, scan points replaced by its `value`
    (missing readings, leggedrl/transforms/dropout.py)."""
    if not enabled:
        return None
    scales = {k: v for k, v in scales.items() if k in env.obs_layout}
    noise = UniformObservationNoise(per_element(env.obs_layout, scales), generator=env.generator)
    dropout = height_scan_dropout or {}
    if float(dropout.get("probability", 0.0)) <= 0.0 or "height_scan" not in env.obs_layout:
        return noise
    where, value = env.obs_layout["height_scan"], float(dropout.get("value", 0.0))
    return Compose(noise, ObservationDropout(float(dropout["probability"]), where, value, generator=env.generator))


def observation_history(env: EnvBase, length: int) -> Transform | None:
    """The last `length` observations as the policy's input (docs/history_latency.md); None for 1 (just the
    current one, the paper's policy)."""
    if not isinstance(length, int) or length < 1:
        raise ValueError(f"obs_history={length!r} is invalid: it must be an integer >= 1 (1: no history)")
    return ObservationHistory(length) if length > 1 else None


@dataclass
class TrainingGraph:
    actor: torch.nn.Module
    critic: torch.nn.Module
    value_estimator: torch.nn.Module
    loss: torch.nn.Module
    optimizer: torch.optim.Optimizer
    lr_scheduler: Any
    update: PPOUpdate

    def state_dict(self) -> dict[str, Any]:
        """What a checkpoint needs of the learning side: networks, optimizer (learning rate included),
        LR schedule, the update's minibatch generator."""
        return {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "optimizer": _plain_lr(self.optimizer.state_dict()),
            "lr_scheduler": self.lr_scheduler.state_dict() if self.lr_scheduler else None,
            "update_generator": self.update.generator.get_state(),
        }

    def load_state_dict(self, state: dict[str, Any], restore_rng: bool = True) -> None:
        """The learning rate lives in the optimizer's state, so it resumes where it was (rsl_rl v1.0.2
        snapped it back to the initial value, rsl_rl #221). `restore_rng=False` keeps the generator."""
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.optimizer.load_state_dict(state["optimizer"])
        if self.lr_scheduler is not None and state.get("lr_scheduler"):
            self.lr_scheduler.load_state_dict(state["lr_scheduler"])
        if restore_rng:
            self.update.generator.set_state(state["update_generator"])


def _plain_lr(optimizer_state: dict) -> dict:
    """The learning rate as a float and `capturable` off, also where the CUDA-graph update keeps the LR
    on the device (algo/update=cuda_graph), so a checkpoint resumes under either update."""
    for group in optimizer_state["param_groups"]:
        group["lr"] = float(group["lr"])
        group["capturable"] = False
    return optimizer_state


MATMUL_PRECISIONS = ("highest", "high", "medium")


def apply_matmul_precision(precision: str, device: torch.device) -> str:
    """Set torch's float32 matmul precision (process-wide: the networks are the only fp32 GEMMs) and return it.
    TF32 and bf16 are for a GPU's tensor cores; the CPU keeps exact fp32, so that CPU results (the tests, CI)
    do not depend on whether the CPU has such units."""
    if precision not in MATMUL_PRECISIONS:
        raise ValueError(f"algo.matmul_precision={precision!r} is invalid: it must be one of {MATMUL_PRECISIONS}")
    applied = precision if device.type == "cuda" else "highest"
    torch.set_float32_matmul_precision(applied)
    return applied


def make_training_graph(
    cfg: DictConfig, env: EnvBase, device: torch.device, seed: int | None = None, grad_sync=None, kl_sync=None
) -> TrainingGraph:
    """`seed` (default `cfg.seed`) seeds the update's minibatch generator; `grad_sync` / `kl_sync` are
    PPOUpdate's data-parallel hooks (leggedrl/runtime/distributed.py), None for a single process."""
    algo = cfg.algo
    apply_matmul_precision(algo.get("matmul_precision", "highest"), device)
    obs_dim = env.observation_spec["observation"].shape[-1]
    action_dim = env.action_spec.shape[-1]
    actor_key = actor_observation_key(algo, env)
    # a teacher for distillation reads the privileged entry (docs/distillation.md)
    privileged = {} if actor_key == "observation" else {"obs_key": actor_key}
    if privileged:
        obs_dim = env.observation_spec[actor_key].shape[-1]
    actor = _complete(algo.actor, obs_dim=obs_dim, action_dim=action_dim, **privileged).to(device)
    # the privileged critic reads its own entry (env.critic_observation, envs/critic_observations.py)
    critic_key = "critic_observation" if "critic_observation" in env.observation_spec.keys() else "observation"
    critic_dim = env.observation_spec[critic_key].shape[-1]
    critic = _complete(algo.critic, obs_dim=critic_dim, obs_key=critic_key).to(device)
    value_estimator = _complete(algo.value_estimator, critic=critic)
    loss = _complete(algo.loss, actor_network=actor, critic_network=critic).to(device)
    optimizer = _complete(algo.optimizer, params=list(loss.parameters()))
    lr_scheduler = _complete(algo.lr_scheduler, optimizer=optimizer) if algo.lr_scheduler else None
    generator = torch.Generator(device=device)
    generator.manual_seed(int(cfg.seed if seed is None else seed))
    if "cuda_graph" in algo["update"]:  # the flag of configs written before the algo/update group
        raise ValueError("algo.update.cuda_graph is gone: choose the update class with algo/update=cuda_graph|eager")
    compiled = {}
    if algo["update"].get("compile_loss") == "auto" and policy_recurrence(algo.get("policy"))["recurrent"] != "none":
        compiled = {"compile_loss": False}  # auto compiles what a GPU has timed and tested: the feed-forward policy
    update = _complete(
        algo["update"],
        loss_module=loss,
        optimizer=optimizer,
        lr_scheduler=lr_scheduler,
        generator=generator,
        grad_sync=grad_sync,
        kl_sync=kl_sync,
        **compiled,
    )
    return TrainingGraph(actor, critic, value_estimator, loss, optimizer, lr_scheduler, update)


ACTOR_OBSERVATIONS = ("observation", "critic_observation")


def actor_observation_key(algo: DictConfig, env: EnvBase) -> str:
    """The entry the actor reads (`algo.actor_observation`): the policy's `observation` (what a robot has), or
    `critic_observation`, the privileged one of a teacher to distil (leggedrl/distillation.py)."""
    key = str(algo.get("actor_observation", "observation"))
    if key not in ACTOR_OBSERVATIONS:
        raise ValueError(f"algo.actor_observation={key!r} is invalid: it must be one of {ACTOR_OBSERVATIONS}")
    if key not in env.observation_spec.keys():
        raise ValueError(
            f"algo.actor_observation={key} needs the env to write it: set env.critic_observation.enabled=true"
        )
    return key


def make_collector(cfg: DictConfig, env: EnvBase, policy: torch.nn.Module, device: torch.device):
    """`cfg.algo.collector` called with what every collector gets from the run: the env, the policy,
    one iteration's frames, and the run's device for collecting and storing (everything on the env's
    device; LeanCollector always collects there and takes the two only to share the call)."""
    frames = int(cfg.num_steps_per_env) * env.batch_size.numel()
    return _complete(
        cfg.algo.collector,
        create_env_fn=env,
        policy=policy,
        frames_per_batch=frames,
        device=device,
        storing_device=device,
    )


def _complete(node: DictConfig, **parts):
    """Instantiate a `_partial_` config node and call it with the parts only the run knows."""
    return instantiate(node, _convert_="all")(**parts)


DEVICE_PATTERN = re.compile(r"auto|cpu|cuda(:\d+)?")


def validate(cfg: DictConfig) -> None:
    """Fail early, naming the field, on values that cannot work. Types and choices are checked by the
    schema (leggedrl/runtime/config.py) when the config is composed; ranges are checked here."""
    if not DEVICE_PATTERN.fullmatch(str(cfg.device)):
        raise ValueError(f"device={cfg.device!r} is invalid: it must be one of auto, cuda, cpu, cuda:N")
    checks = {
        "num_envs": (cfg.num_envs, lambda v: v >= 1, ">= 1"),
        "max_iterations": (cfg.max_iterations, lambda v: v >= 1, ">= 1"),
        "num_steps_per_env": (cfg.num_steps_per_env, lambda v: v >= 1, ">= 1"),
        "save_interval": (cfg.save_interval, lambda v: v >= 1, ">= 1"),
        "env.physics.dt": (cfg.env.physics.dt, lambda v: v > 0, "> 0"),
        "env.decimation": (cfg.env.decimation, lambda v: v >= 1, ">= 1"),
        "env.episode_length_s": (cfg.env.episode_length_s, lambda v: v > 0, "> 0"),
    }
    if cfg.get("time_limit_s") is not None:
        checks["time_limit_s"] = (cfg.time_limit_s, lambda v: v > 0, "> 0 seconds, or null for no limit")
    for field, (value, ok, rule) in checks.items():
        if not isinstance(value, (int, float)) or not ok(value):
            raise ValueError(f"{field}={value!r} is invalid: it must be {rule}")
    validate_recurrence(cfg)  # algo.policy: recurrent, rnn_hidden, rnn_layers
    if cfg.get("distill") is None:  # a distillation's update has its own distill.num_minibatches
        check_minibatches(cfg)


def check_minibatches(cfg: DictConfig) -> None:
    """The rollout must fill `algo.update.num_minibatches`; samples left over by an uneven split sit out each
    epoch (rsl_rl's rule: minibatches of samples // num_minibatches), which is said once, not left silent."""
    algo = cfg.get("algo") or {}
    minibatches = int((algo.get("update") or {}).get("num_minibatches", 1))
    if policy_recurrence(algo.get("policy"))["recurrent"] != "none":  # minibatches of whole env trajectories
        samples, unit = int(cfg.num_envs), f"env trajectories (num_envs={cfg.num_envs})"
    else:
        samples = int(cfg.num_envs) * int(cfg.num_steps_per_env)
        unit = f"samples (num_envs={cfg.num_envs} x num_steps_per_env={cfg.num_steps_per_env})"
    if samples < minibatches:
        raise ValueError(
            f"algo.update.num_minibatches={minibatches} is invalid: a rollout of {samples} {unit} cannot fill them"
        )
    if samples % minibatches:
        log.warning(
            "a rollout of %d %s does not split evenly into algo.update.num_minibatches=%d: %d sit out each epoch",
            samples,
            unit,
            minibatches,
            samples % minibatches,
        )
