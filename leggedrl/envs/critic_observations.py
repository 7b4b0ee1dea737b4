"""A privileged observation for the critic (asymmetric actor-critic): what the simulator knows and a robot
does not.

The critic is only used in training, so it may see what no sensor measures: the noise-free, undelayed
policy observation (the noise transform and the observation delay touch only `"observation"`), the
world's friction coefficient and added base mass, and the feet's contact states and forces. The env
writes it as its own TensorDict entry, `"critic_observation"`, with its own spec; the critic reads that key
when `env.critic_observation.enabled` (runtime/build.py); the actor does not (except a distillation teacher's,
`algo.actor_observation=critic_observation`, docs/distillation.md), and the export leaves it out.
Each term is one function of the env writing (N, size) values; `env.critic_observation.terms` lists them in
order (conf/train.yaml).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import torch

from leggedrl.envs.observations import finite_and_clipped_

if TYPE_CHECKING:  # pragma: no cover
    from leggedrl.envs.legged_env import LeggedEnv

FOOT_FORCE_SCALE = 0.01  # [1/N]: a standing robot's foot forces to order one


def clean_policy_observation(env: LeggedEnv) -> torch.Tensor:
    """The policy's observation before noise and delay (the env's own buffer is written clean)."""
    return env.obs_buf


def friction(env: LeggedEnv) -> torch.Tensor:
    """The world's contact friction coefficient (all robot geoms share it, docs/parity.md section 9)."""
    return env.sim.geom_friction[:, int(env.info.robot_geom_ids[0]), 0:1]


def added_base_mass(env: LeggedEnv) -> torch.Tensor:
    """[kg] the base's mass minus the model's nominal one: the payload the world drew."""
    base = env.info.base_body_id
    return env.sim.body_mass[:, base : base + 1] - float(env.sim.mj_model.body_mass[base])


def foot_contact(env: LeggedEnv) -> torch.Tensor:
    """1 where a foot touches the ground (more than 1 N normal force)."""
    return (env.state.foot_forces[..., 2].abs() > 1.0).float()


def foot_forces(env: LeggedEnv) -> torch.Tensor:
    """Each foot's net contact force, xyz, scaled by FOOT_FORCE_SCALE."""
    return env.state.foot_forces.flatten(1) * FOOT_FORCE_SCALE


CRITIC_TERMS: dict[str, Callable[[LeggedEnv], torch.Tensor]] = {
    "policy": clean_policy_observation,
    "friction": friction,
    "added_base_mass": added_base_mass,
    "foot_contact": foot_contact,
    "foot_forces": foot_forces,
}


class CriticObservation:
    """The terms' values side by side in one preallocated (N, D) buffer, written in place."""

    def __init__(self, env: LeggedEnv, terms: Sequence[str]):
        unknown = [t for t in terms if t not in CRITIC_TERMS]
        if unknown or not terms:
            raise ValueError(
                f"env.critic_observation.terms={list(terms)}: unknown {unknown or 'none given'}; "
                f"choose from {sorted(CRITIC_TERMS)}"
            )
        self.terms = [CRITIC_TERMS[t] for t in terms]
        sizes = [fn(env).shape[-1] for fn in self.terms]
        self.slices, start = [], 0
        for size in sizes:
            self.slices.append(slice(start, start + size))
            start += size
        self.buffer = torch.zeros(env.num_envs, start, device=env.device)

    @property
    def size(self) -> int:
        return self.buffer.shape[-1]

    def write(self, env: LeggedEnv) -> torch.Tensor:
        for fn, where in zip(self.terms, self.slices):
            self.buffer[:, where] = fn(env)
        # as the policy's observation: a blown-up world's NaN or huge contact forces are zeroed or clipped
        return finite_and_clipped_(self.buffer, env.clip_observations)
