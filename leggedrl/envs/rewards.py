"""Reward terms: each a small pure function of the env's state (`env.state`, envs/state.py RobotState) and
its constants, returning one value per world (N,).

A term is enabled by giving it a non-zero scale in `env.rewards.scales` (YAML). Scales are
multiplied by the policy dt, as in legged_gym, so the logged per-second episode rates of the
tracking terms are directly comparable to their scales (1.0 = perfect tracking for a whole episode).

The paper's nine terms (Rudin et al. 2021, "Definition of reward terms"; docs/parity.md section 6)
map to: tracking_lin_vel, tracking_ang_vel, lin_vel_z, ang_vel_xy, dof_acc + dof_vel (joint motion),
torques, action_rate, collision, feet_air_time; plus termination.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING

import torch

if TYPE_CHECKING:  # pragma: no cover
    from leggedrl.envs.legged_env import LeggedEnv


def tracking_lin_vel(env: LeggedEnv) -> torch.Tensor:
    """exp(-|v*_xy - v_xy|^2 / sigma): follow the commanded planar velocity (base frame)."""
    error = torch.sum(torch.square(env.commands.velocity[:, :2] - env.state.base_lin_vel[:, :2]), dim=1)
    return torch.exp(-error / env.reward_cfg["tracking_sigma"])


def tracking_ang_vel(env: LeggedEnv) -> torch.Tensor:
    """exp(-(w*_z - w_z)^2 / sigma): follow the commanded yaw rate."""
    error = torch.square(env.commands.velocity[:, 2] - env.state.base_ang_vel[:, 2])
    return torch.exp(-error / env.reward_cfg["tracking_sigma"])


def lin_vel_z(env: LeggedEnv) -> torch.Tensor:
    """v_z^2: no bouncing of the base."""
    return torch.square(env.state.base_lin_vel[:, 2])


def ang_vel_xy(env: LeggedEnv) -> torch.Tensor:
    """|w_xy|^2: no rolling or pitching rates."""
    return torch.sum(torch.square(env.state.base_ang_vel[:, :2]), dim=1)


def orientation(env: LeggedEnv) -> torch.Tensor:
    """|g_xy|^2 of the projected gravity: keep the base level."""
    return torch.sum(torch.square(env.state.projected_gravity[:, :2]), dim=1)


def torques(env: LeggedEnv) -> torch.Tensor:
    """|tau|^2 of the last physics substep."""
    return torch.sum(torch.square(env.state.torques), dim=1)


def dof_vel(env: LeggedEnv) -> torch.Tensor:
    """|qdot|^2 (first half of the paper's joint-motion term)."""
    return torch.sum(torch.square(env.state.joint_vel), dim=1)


def dof_acc(env: LeggedEnv) -> torch.Tensor:
    """|qddot|^2 by finite difference over one policy step (second half of joint motion)."""
    return torch.sum(torch.square((env.state.last_joint_vel - env.state.joint_vel) / env.dt), dim=1)


def action_rate(env: LeggedEnv) -> torch.Tensor:
    """|a_t - a_{t-1}|^2: smooth actions."""
    return torch.sum(torch.square(env.state.last_actions - env.state.actions), dim=1)


def collision(env: LeggedEnv) -> torch.Tensor:
    """Number of penalized bodies (thighs, calves) touching anything with more than 0.1 N."""
    force = torch.linalg.vector_norm(env.state.penalized_forces, dim=-1)
    return torch.sum((force > 0.1).float(), dim=1)


def termination(env: LeggedEnv) -> torch.Tensor:
    """1 when the episode ended by a failure, not by the time limit."""
    return env.state.terminated.float()


def dof_pos_limits(env: LeggedEnv) -> torch.Tensor:
    """Sum of joint-position excursions beyond the soft limits."""
    low, high = env.soft_joint_limits[:, 0], env.soft_joint_limits[:, 1]
    below = (low - env.state.joint_pos).clamp(min=0.0)
    above = (env.state.joint_pos - high).clamp(min=0.0)
    return torch.sum(below + above, dim=1)


def torque_limits(env: LeggedEnv) -> torch.Tensor:
    """Sum of torques beyond soft_torque_limit times the limit."""
    excess = env.state.torques.abs() - env.torque_limits * env.reward_cfg["soft_torque_limit"]
    return torch.sum(excess.clamp(min=0.0), dim=1)


def base_height(env: LeggedEnv) -> torch.Tensor:
    """(h - h*)^2 of the base above the terrain."""
    return torch.square(env.state.base_height - env.reward_cfg["base_height_target"])


def feet_air_time(env: LeggedEnv) -> torch.Tensor:
    """Sum over feet of (air time - 0.5 s) at touchdown: rewards long steps (zero when standing)."""
    moving = torch.linalg.vector_norm(env.commands.velocity[:, :2], dim=1) > 0.1
    return torch.sum((env.state.feet_air_time - 0.5) * env.state.first_contact, dim=1) * moving


def feet_contact_forces(env: LeggedEnv) -> torch.Tensor:
    """Foot contact force beyond max_contact_force (hard landings)."""
    force = torch.linalg.vector_norm(env.state.foot_forces, dim=-1)
    return torch.sum((force - env.reward_cfg["max_contact_force"]).clamp(min=0.0), dim=1)


def stand_still(env: LeggedEnv) -> torch.Tensor:
    """Joint deviation from the default pose while the command is (near) zero."""
    still = torch.linalg.vector_norm(env.commands.velocity[:, :2], dim=1) < 0.1
    return torch.sum(torch.abs(env.state.joint_pos - env.default_joint_pos), dim=1) * still


def no_fly(env: LeggedEnv) -> torch.Tensor:
    """Bipeds: 1 when exactly one foot is in contact (legged_gym's Cassie term)."""
    contact = env.state.foot_forces[..., 2].abs() > 0.1
    return (torch.sum(contact.int(), dim=1) == 1).float()


REWARD_TERMS: dict[str, Callable[[LeggedEnv], torch.Tensor]] = {
    f.__name__: f
    for f in (
        tracking_lin_vel,
        tracking_ang_vel,
        lin_vel_z,
        ang_vel_xy,
        orientation,
        torques,
        dof_vel,
        dof_acc,
        action_rate,
        collision,
        termination,
        dof_pos_limits,
        torque_limits,
        base_height,
        feet_air_time,
        feet_contact_forces,
        stand_still,
        no_fly,
    )
}


class RewardFunction:
    """Weighted sum of the enabled terms, with per-term episode sums for logging."""

    def __init__(self, scales: Mapping[str, float], dt: float, only_positive: bool, num_envs: int, device):
        unknown = sorted(set(scales) - set(REWARD_TERMS))
        if unknown:
            raise ValueError(f"unknown reward terms {unknown}; available: {sorted(REWARD_TERMS)}")
        enabled = {k: float(v) * dt for k, v in scales.items() if float(v) != 0.0}
        self.names = [k for k in enabled if k != "termination"]
        self.terms = [REWARD_TERMS[k] for k in self.names]
        self.scales = torch.tensor([enabled[k] for k in self.names], device=device)
        self.termination_scale = enabled.get("termination", 0.0)
        self.only_positive = only_positive
        self.all_names = self.names + (["termination"] if self.termination_scale else [])
        self.episode_sums = torch.zeros(num_envs, len(self.all_names), device=device)

    def __call__(self, env: LeggedEnv, valid: torch.Tensor) -> torch.Tensor:
        """Total reward per world; worlds not `valid` (blown up: reset and counted by the env) get
        zero for every term, so their huge or non-finite values never reach the episode sums."""
        values = torch.stack([term(env) for term in self.terms], dim=1) * self.scales
        values = torch.where(valid.unsqueeze(1), torch.nan_to_num(values, nan=0.0, posinf=0.0, neginf=0.0), 0.0)
        total = values.sum(dim=1)
        if self.only_positive:
            # legged_gym: clip the sum at zero, then add the termination penalty after the clip
            total = total.clamp(min=0.0)
        if self.termination_scale:
            term = termination(env) * self.termination_scale * valid
            total = total + term
            values = torch.cat([values, term.unsqueeze(1)], dim=1)
        self.episode_sums += values
        return total
