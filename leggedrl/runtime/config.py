"""Schemas of the training config, registered with Hydra's ConfigStore, and the robot's overrides.

conf/train.yaml lists `train_schema` first in its defaults, so Hydra merges the YAML into these
dataclasses: a value of the wrong type (`num_envs=abc`) or an unknown choice
(`env.physics.integrator=rk9`) fails while the config is composed, with an error that names the
field (and, for a choice, the accepted values). Range checks (num_envs >= 1, ...) live in
`leggedrl.runtime.build.validate`, which runs before anything is built.

Only the top level and `env` are typed field by field; the groups (robot, terrain, algo, logger) and
free-form tables (rewards, commands, noise, ...) are typed as dictionaries so a new key there needs no
schema change.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf, open_dict


class _Choice(str, Enum):
    """A string choice: compares equal to its value, prints as its value (also in config.json)."""

    def __str__(self) -> str:
        return self.value


class Integrator(_Choice):
    euler = "euler"
    implicitfast = "implicitfast"


class Cone(_Choice):
    pyramidal = "pyramidal"
    elliptic = "elliptic"


class BaseContact(_Choice):
    """How a termination geom's touch of the ground is found (envs/scene.py, envs/terrain/ground_touch.py)."""

    auto = "auto"  # geometry on a heightfield for box and capsule termination geoms, force otherwise
    force = "force"  # the geoms collide; a contact force over 1 N ends the episode (legged_gym's rule)
    geometry = "geometry"  # box and capsule geoms that do not collide; reaching below the terrain surface ends it


class Broadphase(_Choice):
    auto = "auto"
    nxn = "nxn"
    sap_tile = "sap_tile"
    sap_segmented = "sap_segmented"


class CudaOutput(_Choice):
    auto = "auto"
    ptx = "ptx"
    cubin = "cubin"


class HfieldSideContacts(_Choice):
    """`env.physics.hfield_side_contacts`: leggedrl/envs/hfield_contacts.py."""

    drop = "drop"  # MJWarp's contacts without its vertical side correction (wrong at step faces)
    mjwarp = "mjwarp"  # MJWarp's contacts as they are


class ResumeConfig(_Choice):
    """Which config a resumed run continues with: this command line's (checked against the checkpoint's)
    or the checkpoint's own (with this command line's key=value overrides on top)."""

    composed = "composed"
    checkpoint = "checkpoint"


class Recurrence(_Choice):
    """`algo.policy.recurrent`: the memory in front of the actor's and the critic's MLP (leggedrl/recurrent.py)."""

    none = "none"
    lstm = "lstm"
    gru = "gru"


@dataclass
class PolicyConfig:
    """`algo.policy`: checked by leggedrl.recurrent.policy_recurrence (the algo group is typed as a dictionary)."""

    recurrent: Recurrence = Recurrence.none
    rnn_hidden: int = 256  # units per layer
    rnn_layers: int = 1


@dataclass
class PhysicsConfig:
    dt: float = 0.005  # [s] physics step
    integrator: Integrator = Integrator.implicitfast
    cone: Cone = Cone.pyramidal
    iterations: int = 4  # Newton solver iterations
    ls_iterations: int = 8  # line-search iterations
    broadphase: Broadphase = Broadphase.auto  # MJWarp's collision broadphase; auto: MJWarp's choice by pair count
    # threads compiling MJWarp's kernels before the first step (null: all cores); Optional: OmegaConf's spelling
    compile_workers: Optional[int] = None  # noqa: UP045
    # what Warp compiles CUDA kernels to: auto (Warp's choice, PTX on a driver as new as its toolkit), ptx, or
    # cubin (machine code for this card, built in the compile threads instead of by the driver at load)
    cuda_output: CudaOutput = CudaOutput.auto
    # drop: heightfield contacts without MJWarp's vertical side correction (which gives a foot at a step face a
    # contact up to a step deep, up or down by the direction the face looks); mjwarp: as MJWarp makes them
    hfield_side_contacts: HfieldSideContacts = HfieldSideContacts.drop
    # the compiler's optimization level (0-3) for MJWarp's heightfield collision (CCD) modules, the longest compiles of
    # a rough cold start (null: Warp's, -O3 on CUDA; NVRTC compiles them at 2 in ~0.6-0.8x the time, docs/benchmarks.md)
    hfield_ccd_optimization_level: Optional[int] = None  # noqa: UP045
    # MuJoCo's soft-contact parameters for every robot geom's contacts (null: the robot's MJCF); the robot's
    # geoms outrank the ground's (priority), so theirs are the contact's: solref [time constant s, damping
    # ratio], solimp [dmin, dmax, width m, midpoint, power] (docs/config.md)
    contact_solref: Optional[list[float]] = None  # noqa: UP045
    contact_solimp: Optional[list[float]] = None  # noqa: UP045
    cuda_graphs: bool = True  # ${cuda_graphs}: the substeps and the masked reset as CUDA graphs
    # force: the termination geoms collide and a contact force over 1 N ends the episode; geometry: they do not
    # collide (no heightfield collision for them) and one of them (boxes, capsules) reaching below the ground ends it;
    # auto: geometry on a heightfield where every termination geom is a box or a capsule, force otherwise
    base_contact: BaseContact = BaseContact.auto


@dataclass
class LatencyConfig:
    """`env.latency`: per-world delays, each drawn uniformly in [lo, hi] at every reset (leggedrl/envs/latency.py)."""

    action_delay_steps: list[int] = field(default_factory=lambda: [0, 0])  # physics substeps
    observation_delay_steps: list[int] = field(default_factory=lambda: [0, 0])  # policy steps


@dataclass
class DomainRandConfig:
    """`env.domain_rand`: friction and added base mass drawn at construction, pushes, and the ranges drawn
    per world at every reset (null: off; leggedrl/envs/randomization.py, docs/randomization.md)."""

    randomize_friction: bool = True
    friction_range: list[float] = field(default_factory=lambda: [0.5, 1.25])
    added_mass_range: Any = None  # [kg] [lo, hi] added to the base, or null
    push_robots: bool = True
    push_interval_s: float = 10.0
    max_push_vel_xy: float = 1.0  # [m/s]
    com_offset_range: list[float] | None = None  # [m] half-range per axis (x, y, z), or one for all three
    link_mass_scale_range: list[float] | None = None
    kp_scale_range: list[float] | None = None
    kd_scale_range: list[float] | None = None
    motor_strength_range: list[float] | None = None
    joint_friction_range: list[float] | None = None  # [N m]
    armature_range: list[float] | None = None  # [kg m^2]


@dataclass
class EnvConfig:
    """`env` of conf/train.yaml: the arguments of `leggedrl.envs.LeggedEnv`."""

    _target_: str = "leggedrl.envs.LeggedEnv"
    robot: Any = MISSING  # ${robot}
    terrain: Any = MISSING  # ${terrain}
    num_envs: int = MISSING  # ${num_envs}
    seed: int = MISSING  # ${seed}
    episode_length_s: float = 20.0
    decimation: int = 4
    clip_actions: float = 100.0
    clip_observations: float = 100.0
    random_initial_episode_length: bool = True
    compile_post_physics: bool = False  # torch.compile the step's work after the substeps (fewer kernels)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    buffers: dict[str, Any] = field(default_factory=dict)
    commands: dict[str, Any] = field(default_factory=dict)
    rewards: dict[str, Any] = field(default_factory=dict)
    obs_scales: dict[str, Any] = field(default_factory=dict)
    height_scan: Any = None
    critic_observation: dict[str, Any] = field(default_factory=dict)  # envs/critic_observations.py
    domain_rand: DomainRandConfig = field(default_factory=DomainRandConfig)
    init_state: dict[str, Any] = field(default_factory=dict)
    latency: LatencyConfig = field(default_factory=LatencyConfig)


@dataclass
class DistillConfig:
    """`distill` (conf/distill/student.yaml): teacher-student distillation by DAgger (leggedrl/distillation.py)."""

    teacher_checkpoint: str = MISSING  # the teacher's model_<it>.pt or run directory (trained with +preset=teacher)
    beta_initial: float = 1.0  # probability that the env runs the teacher's action at iteration 0 ...
    beta_decay: float = 0.95  # ... times this per iteration
    num_epochs: int = 5  # passes over each rollout
    num_minibatches: int = 4
    learning_rate: float = 1.0e-3  # Adam
    max_grad_norm: float = 1.0


@dataclass
class TrainConfig:
    """The top level of conf/train.yaml."""

    num_envs: int = 4096
    # auto | cuda | cpu | cuda:N; a string because cuda:N is open-ended (checked by validate())
    device: str = "auto"
    seed: int = 1
    max_iterations: int = 1500
    num_steps_per_env: int = 24
    save_interval: int = 50
    time_limit_s: float | None = None  # stop as on SIGTERM once the run is this old (a job's wall-clock limit)
    resume: str | None = None  # a checkpoint, a run directory or `latest`
    resume_config: ResumeConfig = ResumeConfig.composed
    init_actor: str | None = None  # a checkpoint whose actor a fresh run starts from (docs/distillation.md)
    log_root: str = "logs"  # run directories: <log_root>/<run_name>/<date>
    run_name: str = MISSING
    log_interval: int = 1
    curriculum_image_interval: int = 250
    video_interval: int = 0  # iterations between training videos (0: never)
    video: dict[str, Any] = field(default_factory=dict)
    sync_free_reset: bool = True  # needed by the CUDA-graph rollout
    cuda_graphs: bool = True  # false: every launch eager (debugging)
    env: EnvConfig = field(default_factory=EnvConfig)
    env_transforms: dict[str, Any] = field(default_factory=dict)
    noise: dict[str, Any] = field(default_factory=dict)
    obs_history: int = 1  # observations stacked as the policy's input (1: the current one only)
    # config groups, each its own package
    robot: dict[str, Any] = field(default_factory=dict)
    terrain: dict[str, Any] = field(default_factory=dict)
    algo: dict[str, Any] = field(default_factory=dict)
    logger: dict[str, Any] = field(default_factory=dict)
    study: Any = None  # a sweep study's table (conf/sweep/*.yaml), read by leggedrl.studies
    distill: DistillConfig | None = None  # set by +distill=student: the run distils a teacher instead of PPO


def register() -> None:
    """Put the schemas into Hydra's ConfigStore (`- train_schema` in conf/train.yaml's defaults)."""
    ConfigStore.instance().store(name="train_schema", node=TrainConfig)


register()  # on import: leggedrl.train and the tests import this module before composing


# Keys of a robot file that adjust the env's settings for that robot, and where they land.
ROBOT_OVERRIDES = {
    "reward_overrides": "rewards",
    "height_scan_overrides": "height_scan",
    "domain_rand_overrides": "domain_rand",
}


def apply_robot_overrides(cfg: DictConfig) -> DictConfig:
    """The config with `robot.reward_overrides` merged into `env.rewards`, `robot.height_scan_overrides`
    into `env.height_scan` and `robot.domain_rand_overrides` into `env.domain_rand` (a copy; `cfg` is left
    as it is).

    A robot file lives in its own package (`robot`) and says what it changes in these keys; this
    is the one place that merges them, so the env, the checkpoint and the tools see the same values.
    Applying it twice gives the same result (robot values win over the task defaults both times).
    """
    robot = cfg.get("robot") or {}
    if not any(robot.get(key) for key in ROBOT_OVERRIDES):
        return cfg
    _refuse_shadowed_overrides(robot, _command_line_overrides())
    out = copy.deepcopy(cfg)
    with open_dict(out):
        for key, target in ROBOT_OVERRIDES.items():
            overrides = robot.get(key)
            if overrides:
                base = out.env.get(target) or {}
                out.env[target] = OmegaConf.merge(base, overrides)
    return out


def _command_line_overrides() -> list[str]:
    """The `key=value` overrides of the running Hydra app; none when composed through the compose API."""
    from hydra.core.hydra_config import HydraConfig

    return list(HydraConfig.get().overrides.task) if HydraConfig.initialized() else []


def _refuse_shadowed_overrides(robot: DictConfig, overrides: list[str]) -> None:
    """A command-line `env.rewards.X=...` that the robot's `reward_overrides.X` would replace is an error
    naming the key to use instead (otherwise the robot's value would silently win)."""
    for override in overrides:
        key = override.split("=", 1)[0].lstrip("+~")
        for robot_key, target in ROBOT_OVERRIDES.items():
            prefix = f"env.{target}."
            if key.startswith(prefix) and OmegaConf.select(robot, f"{robot_key}.{key[len(prefix) :]}") is not None:
                raise ValueError(
                    f"{key} is set by robot {robot.get('name')!r} in robot.{robot_key}, which is merged over "
                    f"env.{target}: override robot.{robot_key}.{key[len(prefix) :]} instead"
                )
