"""A trained policy outside training: the actor restored from a checkpoint (or an exported policy: ONNX +
policy.yaml, e.g. one shipped in leggedrl/policies/), its deterministic action (the Gaussian's mean, what a
robot runs), and the env under nominal conditions to run it in.

Export, play, evaluate and sim2sim all start here, so they agree on what "the policy" is and on what
"nominal" means: no observation noise, no pushes, no friction or mass randomisation, the default
pose at rest as the initial state, commands chosen by the caller and never resampled within an
episode, and terrain levels that never move.
"""

from __future__ import annotations

import importlib.util
import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule, TensorDictSequential
from torch import nn

from leggedrl.envs import LeggedEnv
from leggedrl.envs.observations import observation_layout
from leggedrl.envs.terrain.generation import height_scan_points
from leggedrl.policies import path_of, shipped
from leggedrl.recurrent import RecurrentActionMean, is_recurrent
from leggedrl.runtime import checkpoint as ckpt
from leggedrl.transforms import ObservationHistory

COMMAND_KEYS = ("lin_vel_x", "lin_vel_y", "ang_vel_yaw")

# Modules that moved since older checkpoints were written (the layout-by-role reorganisation): a saved
# `_target_` starting with the key is rewritten to start with the value.
MOVED_TARGETS = {
    "leggedrl.build.": "leggedrl.runtime.build.",
    "leggedrl.collect.": "leggedrl.collectors.",
}


class ActionMean(nn.Module):
    """observation -> action mean: the actor's network without its std head.

    The actor's state-independent std head passes the mean through unchanged, so dropping it leaves
    exactly the mean network: deterministic, tensor in / tensor out, traceable to TorchScript and
    ONNX. It shares the actor's parameters (no copy).
    """

    def __init__(self, actor: nn.Module):
        super().__init__()
        if is_recurrent(actor):  # its MLP alone would be a silently wrong policy
            raise TypeError("a recurrent actor takes its hidden state too: use leggedrl.recurrent.RecurrentActionMean")
        self.net = _mean_network(actor)

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        return self.net(observation)


def action_mean(actor: nn.Module) -> nn.Module:
    """The actor's deterministic action network: a RecurrentActionMean (docs/recurrent.md) or an ActionMean."""
    return RecurrentActionMean(actor) if is_recurrent(actor) else ActionMean(actor)


def _mean_network(actor: nn.Module) -> nn.Module:
    """The layers of the actor's `loc`-writing network before its AddStateIndependentNormalScale."""
    for module in actor.modules():
        if (
            isinstance(module, TensorDictModule)
            and not isinstance(module, TensorDictSequential)
            and "loc" in module.out_keys
        ):
            net = module.module
            if isinstance(net, nn.Sequential) and isinstance(net[-1], AddStateIndependentNormalScale):
                return net[:-1]
            raise TypeError(
                f"the actor's loc network must end with AddStateIndependentNormalScale (as "
                f"leggedrl.models.make_actor builds it), got {type(net).__name__}"
            )
    raise TypeError(f"{type(actor).__name__} has no TensorDictModule writing 'loc'")


@dataclass
class CheckpointPolicy:
    path: Path
    iteration: int
    config: DictConfig  # the run's resolved config
    actor: nn.Module  # the full ProbabilisticActor, eval mode
    mean: ActionMean
    obs_dim: int
    action_dim: int
    # the entry the network reads: "observation", or a distillation teacher's privileged "critic_observation"
    input_key: str = "observation"

    @property
    def name(self) -> str:
        return self.path.name


@dataclass
class ExportedPolicy:
    """An exported policy (a folder with policy.onnx + policy.yaml): the same fields play and evaluate use."""

    path: Path  # the folder
    iteration: int
    config: DictConfig  # the training run's resolved config, from policy.yaml's training_config
    mean: Callable[[torch.Tensor], torch.Tensor]  # OnnxActionMean
    obs_dim: int
    action_dim: int
    contract: dict[str, Any]  # the whole policy.yaml
    input_key = "observation"  # an export is never a privileged teacher

    @property
    def name(self) -> str:
        return self.path.name


class OnnxActionMean:
    """observation (B, D) tensor -> action (B, J) tensor on the same device, through onnxruntime on the CPU."""

    def __init__(self, path: Path, input_name: str, output_name: str):
        if importlib.util.find_spec("onnxruntime") is None:
            raise RuntimeError(
                f"running the exported policy {path} needs onnxruntime: pip install onnxruntime "
                "(or the package's export extra: pip install 'leggedrl[export]')"
            )
        import onnxruntime

        self.session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        self.input_name, self.output_name = input_name, output_name

    def __call__(self, observation: torch.Tensor) -> torch.Tensor:
        obs = observation.detach().to("cpu", torch.float32).numpy()
        (action,) = self.session.run([self.output_name], {self.input_name: obs})
        return torch.from_numpy(np.asarray(action)).to(observation.device)


Policy = CheckpointPolicy | ExportedPolicy


def act(policy: Policy, tensordict: TensorDictBase) -> torch.Tensor:
    """The policy's deterministic action for the env's TensorDict. A recurrent policy (docs/recurrent.md) also
    reads its hidden state there and writes the next one to tensordict["next", ...] for the env to carry."""
    return act_with(policy.mean, getattr(policy, "input_key", "observation"), tensordict)


def act_with(mean: nn.Module, input_key: str, tensordict: TensorDictBase) -> torch.Tensor:
    """`act` for an action-mean network (ActionMean or RecurrentActionMean) reading `input_key`."""
    if isinstance(mean, RecurrentActionMean):
        return mean.act(tensordict)
    return mean(tensordict[input_key])


def policy_dims(config: DictConfig) -> tuple[int, int]:
    """(network input size, action size) of the run's policy, from its config alone: the observation's size
    times the number of observations it takes (its history)."""
    layout = observation_layout_of(config)
    frame = max(s.stop for s in layout.values())
    return frame * history_length_of(config), len(config.env.robot.default_joint_angles)


def history_length_of(config: DictConfig) -> int:
    """How many observations the run's policy takes, concatenated oldest first (`obs_history`,
    leggedrl/transforms/history.py); 1 for a run without a history."""
    node = (config.get("env_transforms") or {}).get("obs_history") or {}
    return int(node.get("length", 1))


def refuse_history(policy: Policy, tool: str) -> None:
    """`tool` builds one observation per step itself: a policy that takes a history cannot run there."""
    length = history_length_of(policy.config)
    if length > 1:
        raise ValueError(
            f"{tool} feeds the policy one observation per step, but {policy.name} takes the last {length} "
            f"(it was trained with obs_history={length}); run it with python -m leggedrl.play, whose env stacks them"
        )


class PolicyInput:
    """The network input of `policy` from the outputs of a bare LeggedEnv (no transforms): its entry, stacked
    over the last steps like the training env's obs_history (leggedrl/transforms/history.py) where the policy
    takes a history. `reset(td)` after the env's reset, `step(td)` after each step; each returns the input."""

    def __init__(self, policy: Policy):
        self.key = policy.input_key
        # the training env's history stacks "observation" only
        length = history_length_of(policy.config) if self.key == "observation" else 1
        self.history = ObservationHistory(length, in_keys=[self.key]) if length > 1 else None

    def reset(self, td: TensorDictBase) -> torch.Tensor:
        if self.history is not None:
            self.history._reset(None, td)  # every slot holds the first observation
        return td[self.key]

    def step(self, td: TensorDictBase) -> torch.Tensor:
        if self.history is not None:
            self.history._call(td)
        return td[self.key]


def observation_layout_of(config: DictConfig) -> dict[str, slice]:
    """The observation layout of the run's env (proprioception + the height scan if enabled)."""
    return observation_layout(len(config.env.robot.default_joint_angles), len(scan_points_of(config)))


def scan_points_of(config: DictConfig) -> list[list[float]]:
    """Base-frame (x, y) height-scan points of the run's env, [] for a blind policy."""
    scan = config.env.get("height_scan")
    if not scan or not scan.get("enabled", False):
        return []
    return height_scan_points(tuple(scan.x_range), tuple(scan.y_range), float(scan.step)).tolist()


def load_policy(
    checkpoint: str | Path, device: torch.device | str = "cpu", privileged: bool = False
) -> CheckpointPolicy:
    """Rebuild the actor from a training checkpoint (a file or a run directory: the newest one).

    A teacher whose actor reads the privileged observation (`algo.actor_observation=critic_observation`,
    docs/distillation.md) loads only with `privileged=True` (play, evaluate: they run it in simulation);
    the tools that serve a robot refuse it, since no robot measures that entry."""
    path = ckpt.resolve_checkpoint(checkpoint)
    state = ckpt.load(path, map_location=device)
    missing = sorted({"actor", "config"} - set(state))
    if missing:
        raise ValueError(f"{path} is not a leggedrl training checkpoint: it lacks {missing}")
    config = upgrade_config(OmegaConf.create(state["config"]), str(path))
    obs_dim, action_dim = policy_dims(config)
    input_key = str(config.algo.get("actor_observation", "observation"))
    if input_key != "observation":
        if not privileged:
            raise ValueError(
                f"{path} is a distillation teacher: its actor reads the privileged {input_key!r}, which no robot "
                "measures; distil it into a student (python -m leggedrl.train +distill=student "
                f"distill.teacher_checkpoint={path}, docs/distillation.md) and use the student's checkpoint"
            )
        obs_dim = first_layer_inputs(state["actor"])  # the privileged entry's size depends on the env's terms
    privileged = {} if input_key == "observation" else {"obs_key": input_key}
    actor = instantiate(config.algo.actor, _convert_="all")(obs_dim=obs_dim, action_dim=action_dim, **privileged)
    actor.load_state_dict(state["actor"])
    actor.to(device).eval()
    iteration = int(state.get("iteration", 0))
    mean = action_mean(actor)
    return CheckpointPolicy(path, iteration, config, actor, mean, obs_dim, action_dim, input_key)


def first_layer_inputs(actor_state: Mapping[str, torch.Tensor]) -> int:
    """The input size of an actor's network: the columns of its first weight matrix."""
    for value in actor_state.values():
        if value.dim() == 2:
            return int(value.shape[1])
    raise ValueError("the actor's state holds no weight matrix")


def load_exported(source: str | Path) -> ExportedPolicy:
    """An exported policy: a shipped name (leggedrl.policies.shipped()) or a folder with policy.onnx + policy.yaml."""
    folder = Path(source)
    if not (folder / "policy.yaml").is_file():
        if str(source) not in shipped():
            raise ValueError(
                f"policy={source!r} is neither a shipped policy {shipped()} nor a folder with policy.onnx and "
                "policy.yaml (the output of python -m leggedrl.export)"
            )
        folder = path_of(str(source))
    contract = OmegaConf.to_container(OmegaConf.load(folder / "policy.yaml"), resolve=True)
    if "training_config" not in contract:
        raise ValueError(
            f"{folder / 'policy.yaml'} (format {contract.get('format')!r}) has no training_config: re-export it "
            "with the current exporter (python -m leggedrl.export checkpoint=...)"
        )
    if "recurrent_state" in contract:
        raise ValueError(
            f"{folder} holds a recurrent policy (policy.yaml: recurrent_state): the tools run an exported policy "
            "one observation per step, without its hidden state; play its checkpoint instead (docs/recurrent.md)"
        )
    config = upgrade_config(OmegaConf.create(contract["training_config"]), str(folder / "policy.yaml"))
    obs_dim, action_dim = policy_dims(config)
    if (contract["input"]["size"], contract["output"]["size"]) != (obs_dim, action_dim):
        raise ValueError(
            f"{folder}: the network maps {contract['input']['size']} -> {contract['output']['size']} but its "
            f"training config gives observations of {obs_dim} and actions of {action_dim}"
        )
    mean = OnnxActionMean(folder / contract["files"]["onnx"], contract["input"]["name"], contract["output"]["name"])
    iteration = int(contract["source"]["iteration"])
    return ExportedPolicy(folder, iteration, config, mean, obs_dim, action_dim, contract)


def load_any(
    checkpoint: str | Path | None,
    policy: str | Path | None,
    device: torch.device | str = "cpu",
    privileged: bool = False,
) -> Policy:
    """The policy a command names: `checkpoint=` (a training checkpoint or run directory) or `policy=` (a
    shipped name or an export folder), exactly one of them. `privileged`: see `load_policy`."""
    if (checkpoint is None) == (policy is None):
        raise ValueError(
            f"give exactly one of checkpoint=PATH (a training checkpoint) or policy=NAME|DIR (shipped: {shipped()}, "
            f"or an export folder); got checkpoint={checkpoint!r}, policy={policy!r}"
        )
    return load_policy(checkpoint, device, privileged) if checkpoint is not None else load_exported(policy)


def upgrade_config(config: DictConfig, source: str) -> DictConfig:
    """A saved run config brought to the current code: moved `_target_` modules renamed; a clear error when
    the env section lacks an argument the current LeggedEnv requires."""

    def rename(node: Any) -> Any:
        if isinstance(node, dict):
            out = {k: rename(v) for k, v in node.items()}
            target = out.get("_target_")
            if isinstance(target, str):
                for old, new in MOVED_TARGETS.items():
                    if target.startswith(old):
                        out["_target_"] = new + target[len(old) :]
            return out
        if isinstance(node, list):
            return [rename(v) for v in node]
        return node

    upgraded = OmegaConf.create(rename(OmegaConf.to_container(config, resolve=True)))
    required = [
        name
        for name, p in inspect.signature(LeggedEnv.__init__).parameters.items()
        if p.kind is p.KEYWORD_ONLY and p.default is inspect.Parameter.empty and name not in ("num_envs", "device")
    ]
    missing = [name for name in required if name not in upgraded.get("env", {})]
    if missing:
        raise ValueError(
            f"the config saved in {source} predates the current env: env lacks {missing}; add them from "
            "conf/train.yaml (the values the run used) or retrain"
        )
    return upgraded


def nominal_env_config(
    config: DictConfig,
    num_envs: int,
    terrain: Mapping[str, Any] | None = None,
    commands: Mapping[str, tuple[float, float]] | None = None,
    seed: int | None = None,
    training_starts: bool = False,
) -> DictConfig:
    """The run's config changed to run its policy under nominal conditions (see the module docstring).

    `terrain` (a preset as a dict) replaces the run's terrain; the observation keeps the run's height
    scan setting, since it is part of the policy. `commands` maps lin_vel_x / lin_vel_y / ang_vel_yaw
    to the (low, high) range each world's command is drawn from at reset; (v, v) fixes it. Without
    it the run's ranges stay. Heading mode is off: the yaw-rate command is used as given. `seed`
    replaces the env's seed (initial commands, terrain assignment). `training_starts` keeps the run's reset
    distribution (joint positions scaled, base velocities drawn) instead of the nominal start pose.
    """
    if num_envs < 1:
        raise ValueError(f"num_envs={num_envs} is invalid: it must be >= 1")
    cfg = OmegaConf.create(OmegaConf.to_container(config, resolve=True))
    env = cfg.env
    cfg.num_envs = env.num_envs = int(num_envs)
    if seed is not None:
        env.seed = int(seed)
    if terrain is not None:
        cfg.terrain = env.terrain = dict(terrain)
        env.buffers.update(nconmax="auto", njmax="auto")  # another terrain: probe the buffers it needs
    cfg.noise.enabled = False
    env.random_initial_episode_length = False
    env.domain_rand.push_robots = False
    env.domain_rand.randomize_friction = False
    env.domain_rand.added_mass_range = None
    if not training_starts:
        env.init_state.joint_pos_scale_range = [1.0, 1.0]
        env.init_state.base_vel_range = 0.0
    env.commands.heading_command = False
    env.commands.resampling_time_s = 2.0 * float(env.episode_length_s)  # never within an episode
    if commands is not None:
        unknown = sorted(set(commands) - set(COMMAND_KEYS))
        if unknown:
            raise ValueError(f"unknown command(s) {unknown}; valid: {list(COMMAND_KEYS)}")
        for key, (low, high) in commands.items():
            if low > high:
                raise ValueError(f"command range {key}=[{low}, {high}] has low > high")
            env.commands.ranges[key] = [float(low), float(high)]
        env.commands.zero_threshold = 0.0  # a small command is meant, not noise to zero
    return cfg


def fixed_commands(command: list[float] | tuple[float, ...]) -> dict[str, tuple[float, float]]:
    """[vx, vy, yaw rate] -> command ranges that always draw exactly these values."""
    values = [float(v) for v in command]
    if len(values) != 3:
        raise ValueError(f"command={list(command)} must be [vx, vy, yaw_rate] (3 numbers)")
    return {key: (v, v) for key, v in zip(COMMAND_KEYS, values)}


def place_on_tiles(env: LeggedEnv, rows: torch.Tensor, cols: torch.Tensor) -> None:
    """Put world i exactly at the centre of terrain tile (rows[i], cols[i]) from the next reset on,
    and switch the curriculum off so that no reset moves it."""
    _heightfield(env).place(rows, cols)


def freeze_terrain_levels(env: LeggedEnv) -> None:
    """Keep every robot on its current terrain level across resets (no curriculum)."""
    if env.ground.has_heights:
        env.ground.curriculum = False


def _heightfield(env: LeggedEnv):
    if not env.ground.has_heights:
        raise ValueError(
            "this env stands on the flat plane, which has no terrain tiles; choose a heightfield "
            "terrain preset (e.g. terrain=stairs_up)"
        )
    return env.ground
