"""Recurrent actor and critic (rsl_rl's ActorCriticRecurrent): an LSTM or GRU in front of each MLP head.

`algo.policy.recurrent=lstm|gru` (docs/recurrent.md). Each network is a `RecurrentMemory` (a stack of
`rnn_layers` cells of `rnn_hidden` units) followed by the usual MLP head of leggedrl.models. The hidden
state lives in the TensorDict, batch first: `<role>_recurrent_h` (and `<role>_recurrent_c` for an LSTM),
each [*batch, rnn_layers, rnn_hidden], read at the root and written to ("next", ...), so that TorchRL's
step_mdp hands it to the next step (the env lists the states in its observation spec and zeroes them at
every reset: `recurrent_state_transforms`, an entry of conf/train.yaml's env_transforms). It is also zeroed
where `episode_start` (TorchRL's InitTracker) says a step begins an episode, which is what the replay in
the update goes by.

Two modes, chosen by TorchRL's `set_recurrent_mode` (every TorchRL loss runs its forward under
`set_recurrent_mode(True)`):
- step (collection, advantages, deployment): every element is one step from its stored state;
- sequence (the PPO update): a [envs, time] batch of whole trajectories, the RNN replayed from the state
  stored at the first step, with the masked reset before each step, so gradients flow through time.

Why not TorchRL's LSTMModule / GRUModule: in recurrent mode their default (cuDNN "pad") backend asks
`is_init[..., 1:].any()` on the host and splits the rollout into padded trajectories of data-dependent
shape, which a CUDA graph (the graphed collector and update) cannot hold, and TorchRL's TensorDictPrimer,
which puts their state into the env, asks `_reset.any()` at every reset. Here the unroll is a fixed loop
over the T steps with `masked_fill` resets: fixed shapes, no host reads, the same code on CPU and in a
captured graph. The cells are TorchRL's pure-PyTorch LSTMCell / GRUCell (torch.nn's parameters; vmap-able,
which GAE's value-network call needs, and exported to ONNX as plain matmuls).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from torch import nn
from torchrl.data import Unbounded
from torchrl.envs.transforms import InitTracker, Transform
from torchrl.modules import GRUCell, IndependentNormal, LSTMCell, ProbabilisticActor, recurrent_mode

# Not TorchRL's default "is_init": GAE ORs a root `is_init` into the next-step inputs of the value network
# (right for TorchRL's trajectory replay, wrong here: the critic evaluates each next step from the state
# stored after that step, in which the reset has already happened).
EPISODE_START_KEY = "episode_start"
CELLS = {"lstm": LSTMCell, "gru": GRUCell}


def policy_recurrence(node: Mapping[str, Any] | None) -> dict[str, Any]:
    """`algo.policy` (None: the defaults) checked against its schema (runtime/config.py PolicyConfig), as a dict."""
    from leggedrl.runtime.config import PolicyConfig, Recurrence

    choice = str((node or {}).get("recurrent", "none"))
    if choice not in {r.value for r in Recurrence}:
        raise ValueError(f"algo.policy.recurrent={choice!r} is not one of {[r.value for r in Recurrence]}")
    try:  # types, and no unknown keys
        merged = OmegaConf.merge(OmegaConf.structured(PolicyConfig), node or {})
    except OmegaConfBaseException as err:
        reason = str(err).splitlines()[0]
        keys = "recurrent, rnn_hidden, rnn_layers"
        raise ValueError(f"algo.policy.{err.full_key} is invalid: {reason} (keys: {keys})") from err
    out = OmegaConf.to_container(merged, enum_to_str=True)
    out["recurrent"] = str(out["recurrent"])
    for key in ("rnn_hidden", "rnn_layers"):
        if out[key] < 1:
            raise ValueError(f"algo.policy.{key}={out[key]} is invalid: it must be >= 1")
    return out


def validate_recurrence(cfg: DictConfig) -> None:
    """`algo.policy` is valid, and a recurrent policy's minibatches (whole trajectories of envs) can be filled."""
    algo = cfg.get("algo") or {}
    r = policy_recurrence(algo.get("policy"))
    if r["recurrent"] == "none":
        return
    minibatches = int((algo.get("update") or {}).get("num_minibatches", 1))
    if int(cfg.num_envs) < minibatches:
        raise ValueError(
            f"num_envs={cfg.num_envs} cannot fill algo.update.num_minibatches={minibatches}: a recurrent policy's "
            "minibatches are whole trajectories of envs, so num_envs must be >= num_minibatches"
        )


class RecurrentMemory(TensorDictModuleBase):
    """`in_key` -> `out_key` through `num_layers` LSTM/GRU cells; the hidden state in the TensorDict."""

    def __init__(self, cell: str, input_size: int, hidden_size: int, num_layers: int, in_key, out_key, role: str):
        super().__init__()
        if cell not in CELLS:
            raise ValueError(f"recurrent cell {cell!r} is not one of {sorted(CELLS)}")
        self.cell, self.hidden_size, self.num_layers = cell, int(hidden_size), int(num_layers)
        self.cells = nn.ModuleList(
            CELLS[cell](input_size if i == 0 else hidden_size, hidden_size) for i in range(num_layers)
        )
        self.state_keys = state_keys(role, cell)
        self.in_keys = [in_key, EPISODE_START_KEY, *self.state_keys]
        self.out_keys = [out_key, *(("next", k) for k in self.state_keys)]

    def zero_state(self, batch_shape: Sequence[int], device=None, dtype=torch.float32) -> list[torch.Tensor]:
        shape = (*batch_shape, self.num_layers, self.hidden_size)
        return [torch.zeros(shape, device=device, dtype=dtype) for _ in self.state_keys]

    def step(self, x: torch.Tensor, states: Sequence[torch.Tensor]) -> tuple[torch.Tensor, list[torch.Tensor]]:
        """One step of flat inputs x [B, D] from states, each [B, layers, hidden]; returns (features, states)."""
        layer_in, new = x, [[] for _ in states]
        for i, cell in enumerate(self.cells):
            if self.cell == "lstm":
                h, c = cell(layer_in, (states[0][:, i], states[1][:, i]))
                new[0].append(h)
                new[1].append(c)
            else:
                h = cell(layer_in, states[0][:, i])
                new[0].append(h)
            layer_in = h
        return layer_in, [torch.stack(s, dim=1) for s in new]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        x = tensordict.get(self.in_keys[0])
        start = tensordict.get(EPISODE_START_KEY)  # [*batch, 1] bool
        states = [tensordict.get(k, None) for k in self.state_keys]
        if any(s is None for s in states):  # an env without recurrent_state_transforms: start from zeros
            states = self.zero_state(tensordict.shape, x.device, x.dtype)
            for key, state in zip(self.state_keys, states):
                tensordict.set(key, state)
        if recurrent_mode():
            tensordict.set(self.out_keys[0], self._unroll(x, start, states))
            return tensordict
        batch = x.shape[:-1]
        reset = start.reshape(-1, 1, 1)
        flat = [s.reshape(-1, self.num_layers, self.hidden_size).masked_fill(reset, 0.0) for s in states]
        features, new = self.step(x.reshape(-1, x.shape[-1]), flat)
        tensordict.set(self.out_keys[0], features.reshape(*batch, self.hidden_size))
        for key, state in zip(self.out_keys[1:], new):
            tensordict.set(key, state.reshape(*batch, self.num_layers, self.hidden_size))
        return tensordict

    def _unroll(self, x: torch.Tensor, start: torch.Tensor, states: Sequence[torch.Tensor]) -> torch.Tensor:
        """Features of [envs, T] trajectories, replayed from the states stored at t = 0."""
        if x.dim() != 3:
            raise ValueError(
                f"the recurrent {self.cell} replays [envs, time] trajectories; got a batch of {tuple(x.shape[:-1])} "
                "(the PPO update of a recurrent policy takes the [num_envs, num_steps_per_env] rollout, unflattened)"
            )
        current = [s[:, 0] for s in states]
        out = []
        for t in range(x.shape[1]):
            reset = start[:, t].reshape(-1, 1, 1)
            features, current = self.step(x[:, t], [s.masked_fill(reset, 0.0) for s in current])
            out.append(features)
        return torch.stack(out, dim=1)


def _memories(module: nn.Module) -> list[RecurrentMemory]:
    return [m for m in module.modules() if isinstance(m, RecurrentMemory)]


def is_recurrent(module: nn.Module) -> bool:
    return bool(_memories(module))


def make_recurrent_actor(head: ProbabilisticActor, obs_dim: int, obs_key, cell: str, hidden: int, layers: int):
    """`head` (leggedrl.models.make_actor built on the memory's output) behind a recurrent memory."""
    memory = RecurrentMemory(cell, obs_dim, hidden, layers, obs_key, "actor_memory", "actor")
    loc_scale = head.module[0]  # the TensorDictModule writing loc and scale
    return ProbabilisticActor(
        TensorDictSequential(memory, loc_scale),
        in_keys=["loc", "scale"],
        distribution_class=IndependentNormal,
        return_log_prob=True,
    )


def make_recurrent_critic(head: TensorDictModuleBase, obs_dim: int, obs_key, cell: str, hidden: int, layers: int):
    """`head` (leggedrl.models.make_critic built on the memory's output) behind a recurrent memory."""
    memory = RecurrentMemory(cell, obs_dim, hidden, layers, obs_key, "critic_memory", "critic")
    return TensorDictSequential(memory, head)


class RecurrentStateEntries(Transform):
    """The policy's hidden states as entries of the env: in its observation spec, so that TorchRL's step_mdp
    carries each step's ("next", key) to the next step's root (and a collector from one rollout to the next),
    and zeros from every reset. Graph-safe: a reset writes zeros for every world (the sync-free reset takes them
    where a world is done, TorchRL's reset merges them for the reset worlds), nothing reads the host."""

    def __init__(self, shapes: Mapping[str, Sequence[int]]):
        super().__init__(in_keys=[], out_keys=list(shapes))
        self.shapes = {key: tuple(int(n) for n in shape) for key, shape in shapes.items()}

    def transform_observation_spec(self, observation_spec):
        for key, shape in self.shapes.items():
            observation_spec[key] = Unbounded(
                shape=(*observation_spec.shape, *shape), device=observation_spec.device, dtype=torch.float32
            )
        return observation_spec

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        batch, device = tensordict_reset.batch_size, tensordict_reset.device
        for key, shape in self.shapes.items():
            tensordict_reset.set(key, torch.zeros((*batch, *shape), device=device))
        return tensordict_reset

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        for key in self.shapes:  # a policy that wrote no new state (not a recurrent one): the state stays
            if key not in next_tensordict.keys():
                next_tensordict.set(key, tensordict.get(key))
        return next_tensordict


def state_keys(role: str, cell: str) -> list[str]:
    """The TensorDict keys of the hidden state of `role` (actor, critic): h, and c for an LSTM."""
    return [f"{role}_recurrent_{p}" for p in (("h", "c") if cell == "lstm" else ("h",))]


def recurrent_state_transforms(env, policy: Mapping[str, Any] | None = None) -> list[Transform] | None:
    """For a recurrent `algo.policy`: TorchRL's InitTracker writing `episode_start` (True at an episode's first
    step; graph-safe: a reset copies the `_reset` mask, a step writes zeros) and the actor's and critic's
    hidden states as env entries (RecurrentStateEntries). None for an MLP policy."""
    r = policy_recurrence(policy)
    if r["recurrent"] == "none":
        return None
    shape = (r["rnn_layers"], r["rnn_hidden"])
    shapes = {key: shape for role in ("actor", "critic") for key in state_keys(role, r["recurrent"])}
    return [InitTracker(init_key=EPISODE_START_KEY), RecurrentStateEntries(shapes)]


def rollout_policy(actor: nn.Module, critic: nn.Module) -> nn.Module:
    """What the collector runs each step: the actor, and for a recurrent critic its memory as well, whose hidden
    state must advance step by step (rsl_rl evaluates its critic during the rollout too). The value head is left
    out: the advantages re-evaluate it from the stored states."""
    memories = _memories(critic)
    return TensorDictSequential(actor, *memories) if memories else actor


def ppo_batch(batch: TensorDictBase, actor: nn.Module) -> TensorDictBase:
    """The rollout as the PPO update takes it: [num_envs, T] for a recurrent policy (its minibatches are whole
    trajectories of envs, replayed through time), else flat transitions."""
    return batch if is_recurrent(actor) else batch.reshape(-1)


class RecurrentActionMean(nn.Module):
    """(observation [B, D], *state [B, layers, hidden]) -> (action mean [B, J], *next state): the recurrent actor
    without its std head, tensor in / tensor out for TorchScript and ONNX. The caller keeps the state: zeros at
    the start of every episode, then each step's output state as the next step's input."""

    def __init__(self, actor: nn.Module):
        super().__init__()
        from leggedrl.tools.policy import _mean_network

        memories = _memories(actor)
        if len(memories) != 1:
            raise TypeError(f"a recurrent actor has one RecurrentMemory, found {len(memories)}")
        self.memory = memories[0]
        self.head = _mean_network(actor)
        self.state_names = list(self.memory.state_keys)

    def zero_state(self, batch: int = 1) -> list[torch.Tensor]:
        device = next(self.parameters()).device
        return self.memory.zero_state((batch,), device)

    def forward(self, observation: torch.Tensor, *state: torch.Tensor):
        if len(state) != len(self.state_names):
            raise TypeError(
                f"this recurrent policy takes (observation, {', '.join(self.state_names)}); got {len(state)} state "
                "tensor(s) (evaluate and sim2sim feed one observation per step and do not run it yet; play does)"
            )
        features, new = self.memory.step(observation, state)
        return (self.head(features), *new)

    def act(self, tensordict: TensorDictBase) -> torch.Tensor:
        """The action mean for an env's TensorDict: the state read from it (zeroed at `episode_start`), the next
        one written to its ("next", ...) entries, which the env carries to the next step (tools/play.py)."""
        features = self.memory(tensordict).get(self.memory.out_keys[0])
        return self.head(features)


def recurrent_contract(mean: RecurrentActionMean) -> dict[str, Any]:
    """policy.yaml's `recurrent_state` section: what a robot must keep between steps."""
    m = mean.memory
    return {
        "cell": m.cell,
        "layers": m.num_layers,
        "size": m.hidden_size,
        "inputs": list(mean.state_names),
        "outputs": [f"next_{name}" for name in mean.state_names],
        "shape": ["batch", m.num_layers, m.hidden_size],
        "rule": (
            "each input state starts at zeros and is set to zeros at the start of every episode (a reset); "
            "every step feeds back the outputs next_<name> as the next step's inputs <name>"
        ),
    }


def recurrence_of(config: DictConfig) -> str:
    """'none', 'lstm' or 'gru': the run's policy memory, from its config (configs before the option: none)."""
    return policy_recurrence((config.get("algo") or {}).get("policy"))["recurrent"]
