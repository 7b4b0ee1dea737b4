"""Actor and critic: rsl_rl's ActorCritic as TorchRL modules.

Actor: MLP (512-256-128, ELU) -> mean; a state-independent std parameter (initialised at 1.0);
Normal(mean, std) per joint, no squashing. Critic: the same MLP shape -> V(s).
Unlike rsl_rl, the std is clamped at a small positive floor, so it can never turn negative or NaN
(rsl_rl issues #33, #124).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import torch
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule
from torch import nn
from torchrl.modules import MLP, IndependentNormal, ProbabilisticActor, ValueOperator

ACTIVATIONS = {"elu": nn.ELU, "relu": nn.ReLU, "tanh": nn.Tanh, "selu": nn.SELU, "silu": nn.SiLU}


def _activation(name: str) -> type[nn.Module]:
    if name not in ACTIVATIONS:
        raise ValueError(f"activation {name!r} is not one of {sorted(ACTIVATIONS)}")
    return ACTIVATIONS[name]


def make_actor(
    obs_dim: int,
    action_dim: int,
    hidden_dims: Sequence[int] = (512, 256, 128),
    activation: str = "elu",
    init_std: float = 1.0,
    std_parameterization: str = "raw",
    obs_key: str = "observation",
    recurrent: Mapping | None = None,
) -> ProbabilisticActor:
    """Gaussian policy writing `loc`, `scale`, `action` and `action_log_prob`.

    std_parameterization: "raw" (rsl_rl: the parameter is the std) or "log" (parameter = log std).
    recurrent: `algo.policy`; with an LSTM/GRU there, the MLP reads its memory (leggedrl/recurrent.py).
    """
    if recurrent and str(recurrent.get("recurrent", "none")) != "none":
        from leggedrl.recurrent import make_recurrent_actor, policy_recurrence

        r = policy_recurrence(recurrent)
        head = make_actor(
            r["rnn_hidden"], action_dim, hidden_dims, activation, init_std, std_parameterization, "actor_memory"
        )
        return make_recurrent_actor(head, obs_dim, obs_key, r["recurrent"], r["rnn_hidden"], r["rnn_layers"])
    if init_std <= 0:
        raise ValueError(f"init_std must be > 0, got {init_std}")
    mappings = {"raw": ("none", float(init_std)), "log": ("exp", float(torch.log(torch.tensor(init_std))))}
    if std_parameterization not in mappings:
        raise ValueError(f"std_parameterization {std_parameterization!r} is not one of {sorted(mappings)}")
    scale_mapping, init_value = mappings[std_parameterization]
    net = nn.Sequential(
        MLP(
            in_features=obs_dim,
            out_features=action_dim,
            num_cells=list(hidden_dims),
            activation_class=_activation(activation),
        ),
        AddStateIndependentNormalScale(action_dim, scale_mapping=scale_mapping, init_value=init_value),
    )
    module = TensorDictModule(net, in_keys=[obs_key], out_keys=["loc", "scale"])
    return ProbabilisticActor(
        module,
        in_keys=["loc", "scale"],
        distribution_class=IndependentNormal,
        return_log_prob=True,
    )


def make_critic(
    obs_dim: int,
    hidden_dims: Sequence[int] = (512, 256, 128),
    activation: str = "elu",
    obs_key: str = "observation",
    recurrent: Mapping | None = None,
) -> ValueOperator:
    """V(s) written to `state_value`. recurrent: `algo.policy`, as for make_actor."""
    if recurrent and str(recurrent.get("recurrent", "none")) != "none":
        from leggedrl.recurrent import make_recurrent_critic, policy_recurrence

        r = policy_recurrence(recurrent)
        head = make_critic(r["rnn_hidden"], hidden_dims, activation, "critic_memory")
        return make_recurrent_critic(head, obs_dim, obs_key, r["recurrent"], r["rnn_hidden"], r["rnn_layers"])
    net = MLP(
        in_features=obs_dim, out_features=1, num_cells=list(hidden_dims), activation_class=_activation(activation)
    )
    return ValueOperator(net, in_keys=[obs_key])
