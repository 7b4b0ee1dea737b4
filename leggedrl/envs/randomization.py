"""Per-world physical parameters drawn anew for the worlds being reset: base CoM, link masses, PD gains,
motor strength, joint friction and armature (`env.domain_rand`, docs/randomization.md).

Each parameter lives in a MuJoCo Warp model field batched per world (`batched_model_fields` says which
fields `Simulation` must batch), or, for a DC motor's gains, in the actuator model's per-world buffers.
Every family is one function that draws values for all worlds from the env's generator and writes them
only where the reset mask is set (`torch.where` into the fixed views): no host reads, no rebinding, so
a reset inside a captured CUDA graph redraws them on every replay. Friction and the base's added mass
are drawn once at construction by the env itself, as legged_gym does; these come on top of them.

Every key is off (null) by default; with all of them off no `PhysicsRandomizer` is built and nothing
here runs: the env is what it was without this module.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import torch

# The keys of `env.domain_rand` this module draws, and what a value must be.
SCALE_KEYS = ("link_mass_scale_range", "kp_scale_range", "kd_scale_range", "motor_strength_range")
ABSOLUTE_KEYS = ("joint_friction_range", "armature_range")
COM_KEY = "com_offset_range"
RESET_KEYS = (COM_KEY, *SCALE_KEYS, *ABSOLUTE_KEYS)
GAIN_KEYS = ("kp_scale_range", "kd_scale_range")
DEFAULT_BATCHED_FIELDS = ("geom_friction", "body_mass")  # friction and added base mass, drawn at construction


def enabled_keys(domain_rand: Mapping[str, Any]) -> list[str]:
    """The reset-time randomisations that are on (their range is not null)."""
    return [key for key in RESET_KEYS if domain_rand.get(key) is not None]


def batched_model_fields(domain_rand: Mapping[str, Any], torque_controlled: bool) -> tuple[str, ...]:
    """The MJWarp model fields to batch per world: today's two, plus those the enabled keys write."""
    check_domain_rand(domain_rand)
    on = set(enabled_keys(domain_rand))
    fields = list(DEFAULT_BATCHED_FIELDS)
    if COM_KEY in on:
        fields.append("body_ipos")
    if "link_mass_scale_range" in on:
        fields.append("body_inertia")
    if "joint_friction_range" in on:
        fields.append("dof_frictionloss")
    if "armature_range" in on:
        fields.append("dof_armature")
    # servos carry kp, kd (and a motor strength folded into both) in gain and bias; torque motors carry
    # the motor strength as their gain (force = gain * ctrl)
    servo_gains = not torque_controlled and on & {*GAIN_KEYS, "motor_strength_range"}
    if servo_gains or (torque_controlled and "motor_strength_range" in on):
        fields.append("actuator_gainprm")
    if servo_gains:
        fields.append("actuator_biasprm")
    return tuple(fields)


# ------------------------------------------------------------------------------------------- draws
def uniform(low: torch.Tensor | float, high: torch.Tensor | float, shape, generator: torch.Generator, device):
    """Uniform in [low, high) of `shape`, from `generator`."""
    return low + (high - low) * torch.rand(shape, device=device, generator=generator)


def write_masked(view: torch.Tensor, mask: torch.Tensor, value: torch.Tensor) -> None:
    """`view[w] = value[w]` for the worlds `w` where `mask` (N,) is set, in place (graph-safe)."""
    world_mask = mask.view(-1, *([1] * (view.dim() - 1)))
    view.copy_(torch.where(world_mask, value, view))


def randomize_base_com(
    body_ipos: torch.Tensor,
    nominal: torch.Tensor,
    base_body_id: int,
    half_range: torch.Tensor,
    mask: torch.Tensor,
    generator: torch.Generator,
) -> None:
    """The base's centre of mass (its `body_ipos`, in the body frame) moved by U(-r, r) per axis [m]."""
    n = body_ipos.shape[0]
    offset = uniform(-half_range, half_range, (n, 3), generator, body_ipos.device)
    write_masked(body_ipos[:, base_body_id], mask, nominal[base_body_id] + offset)


def randomize_link_masses(
    body_mass: torch.Tensor,
    body_inertia: torch.Tensor,
    nominal_mass: torch.Tensor,
    nominal_inertia: torch.Tensor,
    scale_range: Sequence[float],
    mask: torch.Tensor,
    generator: torch.Generator,
) -> None:
    """Every robot body's mass (all bodies but the world, body 0) times its own U(lo, hi) scale, and its
    rotational inertia by the same factor (a denser link of the same shape, as Isaac Lab's default)."""
    n, nbody = body_mass.shape
    scale = uniform(scale_range[0], scale_range[1], (n, nbody - 1), generator, body_mass.device)
    write_masked(body_mass[:, 1:], mask, nominal_mass[:, 1:] * scale)
    write_masked(body_inertia[:, 1:], mask, nominal_inertia[1:] * scale.unsqueeze(-1))


def randomize_dof_values(
    view: torch.Tensor,
    dof_index: torch.Tensor,
    value_range: Sequence[float],
    mask: torch.Tensor,
    generator: torch.Generator,
) -> None:
    """Each actuated joint's value of a per-dof field (friction loss [N m], armature [kg m^2]) drawn
    from U(lo, hi), independently per joint and world."""
    n = view.shape[0]
    values = uniform(value_range[0], value_range[1], (n, dof_index.numel()), generator, view.device)
    view[:, dof_index] = torch.where(mask.unsqueeze(1), values, view[:, dof_index])


def draw_scales(value_range: Sequence[float] | None, shape, generator: torch.Generator, device) -> torch.Tensor | None:
    """Per-joint scales from U(lo, hi), or None when the range is off (a scale of exactly 1)."""
    if value_range is None:
        return None
    return uniform(value_range[0], value_range[1], shape, generator, device)


def randomize_servo_gains(
    gainprm: torch.Tensor,
    biasprm: torch.Tensor,
    kp: torch.Tensor,
    kd: torch.Tensor,
    kp_scale: torch.Tensor | None,
    kd_scale: torch.Tensor | None,
    strength: torch.Tensor | None,
    mask: torch.Tensor,
) -> None:
    """MuJoCo position servos (force = kp * ctrl - kp * q - kd * qdot): each world's kp and kd times
    their scales; a motor strength s scales the whole force, so it multiplies both gains."""
    kp_w = kp * _or_one(kp_scale) * _or_one(strength)
    kd_w = kd * _or_one(kd_scale) * _or_one(strength)
    write_masked(gainprm[..., 0], mask, kp_w.expand_as(gainprm[..., 0]))
    write_masked(biasprm[..., 1], mask, (-kp_w).expand_as(biasprm[..., 1]))
    write_masked(biasprm[..., 2], mask, (-kd_w).expand_as(biasprm[..., 2]))


def randomize_motor_gains(
    motor: Any, kp: torch.Tensor, kd: torch.Tensor, kp_scale, kd_scale, mask: torch.Tensor
) -> None:
    """A torch actuator model's per-world gains (`DCMotorActuator.kp`, `.kd`, each (N, J)) times their scales."""
    if kp_scale is not None:
        write_masked(motor.kp, mask, kp * kp_scale)
    if kd_scale is not None:
        write_masked(motor.kd, mask, kd * kd_scale)


def randomize_motor_strength(gainprm: torch.Tensor, strength: torch.Tensor, mask: torch.Tensor) -> None:
    """Torque motors (force = gain * ctrl): the gain is the motor strength, so the drive's torque is scaled
    before MuJoCo clips it to the joint's torque limit."""
    write_masked(gainprm[..., 0], mask, strength)


def _or_one(scale: torch.Tensor | None) -> torch.Tensor | float:
    return 1.0 if scale is None else scale


# ------------------------------------------------------------------------------------------- checks
def check_domain_rand(domain_rand: Mapping[str, Any]) -> None:
    """Clear errors for a malformed range (the key, the value, what is accepted)."""
    for key in (*SCALE_KEYS, *ABSOLUTE_KEYS):
        value = domain_rand.get(key)
        if value is None:
            continue
        low, high = _pair(key, value)
        if key in SCALE_KEYS and low <= 0:
            raise ValueError(f"env.domain_rand.{key}={list(value)}: scales must be > 0")
        if key in ABSOLUTE_KEYS and low < 0:
            raise ValueError(f"env.domain_rand.{key}={list(value)}: values must be >= 0")
    com = domain_rand.get(COM_KEY)
    if com is not None:
        values = [float(v) for v in (com if isinstance(com, Sequence) and not isinstance(com, str) else [com])]
        if len(values) not in (1, 3) or min(values) < 0:
            raise ValueError(
                f"env.domain_rand.{COM_KEY}={com!r}: give one or three (x, y, z) half-ranges >= 0 [m], "
                "e.g. [0.05, 0.05, 0.02]"
            )


def _pair(key: str, value: Any) -> tuple[float, float]:
    try:
        low, high = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"env.domain_rand.{key}={value!r}: expected [low, high] or null (off)") from None
    if low > high:
        raise ValueError(f"env.domain_rand.{key}={list(value)}: low > high")
    return low, high


# ------------------------------------------------------------------------------------------- the env's part
class PhysicsRandomizer:
    """The enabled reset-time randomisations of one env, with the nominal values they scale.

    `sim`: the env's `Simulation` (built with `batched_model_fields`); `kp`, `kd` (J,): the robot's gains;
    `dof_index` (J,): the actuated joints' dofs; `motor`: the torch actuator model of a torque-controlled
    drive (None for servos).
    """

    def __init__(
        self,
        domain_rand: Mapping[str, Any],
        sim: Any,
        *,
        base_body_id: int,
        dof_index: torch.Tensor,
        kp: torch.Tensor,
        kd: torch.Tensor,
        torque_controlled: bool,
        motor: Any,
        generator: torch.Generator,
        drive_name: str,
    ):
        check_domain_rand(domain_rand)
        self.on = set(enabled_keys(domain_rand))
        self.ranges = {key: [float(v) for v in _as_list(domain_rand[key])] for key in self.on}
        if self.on & set(GAIN_KEYS) and torque_controlled and not hasattr(motor, "kp"):
            raise ValueError(
                f"env.domain_rand.kp_scale_range / kd_scale_range need gains: PDServos or DCMotor, "
                f"not the {drive_name!r} drive of this robot (its torques come from a network)"
            )
        self.sim, self.generator, self.motor = sim, generator, motor
        self.torque_controlled = torque_controlled
        self.base_body_id = int(base_body_id)
        self.dof_index = dof_index
        self.kp, self.kd = kp, kd
        dev = sim.device
        num_joints = dof_index.numel()
        self._gain_shape = (sim.num_envs, num_joints)
        # nominal values, after the construction-time draws (the base's added mass is part of its mass)
        self.nominal_mass = sim.body_mass.clone()
        if COM_KEY in self.on:
            self.body_ipos = sim.batched_view("body_ipos")
            self.nominal_ipos = self.body_ipos[0].clone()
            half = self.ranges[COM_KEY]
            self.com_half_range = torch.tensor(half * 3 if len(half) == 1 else half, device=dev)
        if "link_mass_scale_range" in self.on:
            self.body_inertia = sim.batched_view("body_inertia")
            self.nominal_inertia = self.body_inertia[0].clone()
        if "joint_friction_range" in self.on:
            self.dof_frictionloss = sim.batched_view("dof_frictionloss")
        if "armature_range" in self.on:
            self.dof_armature = sim.batched_view("dof_armature")
        fields = batched_model_fields(domain_rand, torque_controlled)
        if "actuator_gainprm" in fields:
            self.gainprm = sim.batched_view("actuator_gainprm")
        if "actuator_biasprm" in fields:
            self.biasprm = sim.batched_view("actuator_biasprm")

    def reset(self, mask: torch.Tensor) -> None:
        """Draw every enabled parameter for all worlds; write it where `mask` (N,) is set."""
        g, dev, on, r = self.generator, self.sim.device, self.on, self.ranges
        if COM_KEY in on:
            randomize_base_com(self.body_ipos, self.nominal_ipos, self.base_body_id, self.com_half_range, mask, g)
        if "link_mass_scale_range" in on:
            randomize_link_masses(
                self.sim.body_mass,
                self.body_inertia,
                self.nominal_mass,
                self.nominal_inertia,
                r["link_mass_scale_range"],
                mask,
                g,
            )
        if "joint_friction_range" in on:
            randomize_dof_values(self.dof_frictionloss, self.dof_index, r["joint_friction_range"], mask, g)
        if "armature_range" in on:
            randomize_dof_values(self.dof_armature, self.dof_index, r["armature_range"], mask, g)
        if not on & {*GAIN_KEYS, "motor_strength_range"}:
            return
        keys = (*GAIN_KEYS, "motor_strength_range")
        kp_scale, kd_scale, strength = (draw_scales(r.get(k), self._gain_shape, g, dev) for k in keys)
        if not self.torque_controlled:
            randomize_servo_gains(self.gainprm, self.biasprm, self.kp, self.kd, kp_scale, kd_scale, strength, mask)
            return
        randomize_motor_gains(self.motor, self.kp, self.kd, kp_scale, kd_scale, mask)
        if strength is not None:
            randomize_motor_strength(self.gainprm, strength, mask)


def _as_list(value: Any) -> list:
    return list(value) if isinstance(value, Sequence) and not isinstance(value, str) else [value]
