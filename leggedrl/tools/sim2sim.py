"""Sim-to-sim check: `python -m leggedrl.sim2sim policy=a1_rough` (or checkpoint=PATH).

Runs an exported policy (policy.onnx) through its deployment contract (policy.yaml, docs/deployment.md) in
plain MuJoCo on the CPU (mujoco.MjModel from the robot's MJCF plus a ground plane, not MuJoCo Warp), the way
a robot would: the observation built from the state as the contract says, the network at the control rate,
the PD law at the physics rate with the joint targets held over the substeps. This side reads only
policy.yaml and the MJCF, so a missing or wrong field in the contract shows up as a robot that falls or
does not track.

It reports, for a fixed command (default 0.5 m/s forward) on flat ground: the velocity tracking error after
a settling time, falls (a base contact, the base tipped past `fall_tilt_deg`, or optionally the base below
`fall_height`), and, against the training env
(LeggedEnv on Warp's CPU backend, one world, nominal conditions as leggedrl.tools.policy.nominal_env_config
sets them) started from the same state with the same command, the per-step difference of the actions the
policy chose in each. See docs/sim2sim.md.
"""

from __future__ import annotations

import hashlib
import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import hydra
import mujoco
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

import leggedrl
from leggedrl.envs.collision_variants import apply_geom_edits
from leggedrl.envs.terrain.render import load_preset
from leggedrl.runtime.build import make_env
from leggedrl.tools.policy import (
    ExportedPolicy,
    fixed_commands,
    load_exported,
    load_policy,
    nominal_env_config,
    refuse_history,
)

PACKAGE_ROOT = Path(leggedrl.__file__).resolve().parent.parent  # policy.yaml's robot.mjcf is relative to it
PD_MODES = ("explicit", "servo")
INTEGRATORS = {"euler": mujoco.mjtIntegrator.mjINT_EULER, "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}
CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}
# Robot geoms are contype 2 / conaffinity 1 in every robot MJCF: this ground collides with them only.
GROUND_CONTYPE, GROUND_CONAFFINITY = 1, 2


def _choose(options: dict, value: str, field_name: str):
    if value not in options:
        raise ValueError(f"policy.yaml {field_name}={value!r} is not one of {sorted(options)}")
    return options[value]


class MujocoRobot:
    """The robot of a policy.yaml in plain MuJoCo: MJCF + plane, physics options and PD law from the contract."""

    def __init__(self, contract: dict[str, Any], pd: str = "explicit", check_mjcf_sha256: bool = True):
        if pd not in PD_MODES:
            raise ValueError(f"pd={pd!r} is not one of {PD_MODES}")
        robot, physics, ground = contract["robot"], contract["physics"], contract["ground"]
        if robot["actuator"] != "pd":
            raise ValueError(
                f"robot {robot['name']!r} is driven by an actuator network ({robot['actuator_net']}), which the "
                "contract does not carry; sim2sim runs PD-controlled policies only"
            )
        mjcf = PACKAGE_ROOT / robot["mjcf"]
        if not mjcf.is_file():
            raise FileNotFoundError(f"policy.yaml's robot.mjcf {robot['mjcf']!r} is not under {PACKAGE_ROOT}")
        digest = hashlib.sha256(mjcf.read_bytes()).hexdigest()
        if check_mjcf_sha256 and digest != robot["mjcf_sha256"]:
            raise ValueError(
                f"{mjcf} has sha256 {digest}, the policy was trained on {robot['mjcf_sha256']}: the robot model "
                "changed since the export (check_mjcf_sha256=false runs it anyway)"
            )
        spec = mujoco.MjSpec.from_file(str(mjcf))
        apply_geom_edits(spec, robot.get("collision_edits") or {})
        spec.option.timestep = float(physics["timestep"])
        spec.option.integrator = _choose(INTEGRATORS, physics["integrator"], "physics.integrator")
        spec.option.cone = _choose(CONES, physics["cone"], "physics.cone")
        spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
        spec.option.iterations = int(physics["iterations"])
        spec.option.ls_iterations = int(physics["ls_iterations"])
        spec.option.gravity = list(physics["gravity"])
        contact = physics.get("robot_contact", {})
        for geom in spec.geoms:
            geom.priority = int(ground["robot_geom_priority"])
            if "solref" in contact:
                geom.solref = list(contact["solref"])
            if "solimp" in contact:
                geom.solimp = list(contact["solimp"])
        spec.worldbody.add_geom(
            name="sim2sim_ground",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[0, 0, 1],
            friction=list(ground["friction"]),
            contype=GROUND_CONTYPE,
            conaffinity=GROUND_CONAFFINITY,
        )
        self.model = model = spec.compile()
        self.data = mujoco.MjData(model)
        self.ground_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "sim2sim_ground")

        joints = contract["joints"]
        names = joints["names"]
        jnt = np.array([self._id(mujoco.mjtObj.mjOBJ_JOINT, n) for n in names])
        self.qpos_idx, self.qvel_idx = model.jnt_qposadr[jnt], model.jnt_dofadr[jnt]
        act_of_joint = {int(j): a for a, j in enumerate(model.actuator_trnid[:, 0])}
        missing = [n for n, j in zip(names, jnt) if int(j) not in act_of_joint]
        if missing:
            raise ValueError(f"{mjcf.name} has no actuator on joints {missing}")
        self.act_idx = np.array([act_of_joint[int(j)] for j in jnt])
        self.kp, self.kd = np.asarray(joints["stiffness"]), np.asarray(joints["damping"])
        self.torque_limits = np.asarray(joints["torque_limits"])
        # the contract's limits bound the joints as training's did (robot.torque_limits may differ from the MJCF's)
        model.jnt_actfrclimited[jnt] = 1
        model.jnt_actfrcrange[jnt] = np.stack([-self.torque_limits, self.torque_limits], axis=1)
        self.default_q = np.asarray(joints["default_joint_angles"])
        self.pd = pd
        a = self.act_idx
        model.actuator_ctrllimited[a] = 0
        if pd == "servo":  # training's servo: damping integrated implicitly by the integrator
            model.actuator_gainprm[a, 0] = self.kp
            model.actuator_biasprm[a, :3] = np.stack([np.zeros_like(self.kp), -self.kp, -self.kd], axis=1)
        else:  # torque motors: the PD law is evaluated here, as on a robot
            model.actuator_gainprm[a, 0] = 1.0
            model.actuator_biasprm[a, :3] = 0.0

        base = self._id(mujoco.mjtObj.mjOBJ_BODY, robot["base_body"])
        free = [j for j in range(model.njnt) if model.jnt_bodyid[j] == base and model.jnt_type[j] == 0]
        if not free:
            raise ValueError(f"body {robot['base_body']!r} of {mjcf.name} has no free joint")
        self.base_qpos, self.base_qvel = model.jnt_qposadr[free[0]], model.jnt_dofadr[free[0]]
        self.termination_geoms = {self._id(mujoco.mjtObj.mjOBJ_GEOM, g) for g in robot["termination_geoms"]}

    def _id(self, objtype, name: str) -> int:
        i = mujoco.mj_name2id(self.model, objtype, name)
        if i < 0:
            raise ValueError(f"policy.yaml names {mujoco.mjtObj(objtype).name} {name!r}, which the MJCF lacks")
        return i

    def reset(self, base_height: float, joint_pos: np.ndarray) -> None:
        mujoco.mj_resetData(self.model, self.data)
        q = self.data.qpos
        q[self.base_qpos : self.base_qpos + 3] = [0.0, 0.0, base_height]
        q[self.base_qpos + 3 : self.base_qpos + 7] = [1.0, 0.0, 0.0, 0.0]
        q[self.qpos_idx] = joint_pos
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def step(self, q_target: np.ndarray, substeps: int) -> None:
        """`substeps` physics steps with the joint targets held; the PD law runs before each."""
        ctrl = self.data.ctrl
        for _ in range(substeps):
            if self.pd == "servo":
                ctrl[self.act_idx] = q_target
            else:
                q, qd = self.data.qpos[self.qpos_idx], self.data.qvel[self.qvel_idx]
                tau = self.kp * (q_target - q) - self.kd * qd
                ctrl[self.act_idx] = np.clip(tau, -self.torque_limits, self.torque_limits)
            mujoco.mj_step(self.model, self.data)

    # ---- state, as the contract defines it
    @property
    def base_pos(self) -> np.ndarray:
        return self.data.qpos[self.base_qpos : self.base_qpos + 3]

    @property
    def base_quat(self) -> np.ndarray:
        return self.data.qpos[self.base_qpos + 3 : self.base_qpos + 7]

    def base_lin_vel(self) -> np.ndarray:
        """The free joint's linear velocity is in the world frame: rotate it into the base frame."""
        out = np.zeros(3)
        mujoco.mju_rotVecQuat(out, self.data.qvel[self.base_qvel : self.base_qvel + 3], _conjugate(self.base_quat))
        return out

    def base_ang_vel(self) -> np.ndarray:
        return self.data.qvel[self.base_qvel + 3 : self.base_qvel + 6].copy()  # already in the base frame

    def projected_gravity(self) -> np.ndarray:
        out = np.zeros(3)
        mujoco.mju_rotVecQuat(out, np.array([0.0, 0.0, -1.0]), _conjugate(self.base_quat))
        return out

    def yaw(self) -> float:
        w, x, y, z = self.base_quat
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))

    def base_contact(self) -> bool:
        """A termination geom touching the ground (training's termination: base contact)."""
        for c in self.data.contact[: self.data.ncon]:
            pair = {int(c.geom1), int(c.geom2)}
            if self.ground_geom in pair and pair & self.termination_geoms and c.dist <= 0:
                return True
        return False


def _conjugate(q: np.ndarray) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


class ContractObservation:
    """The observation vector of policy.yaml, from a MujocoRobot's state; the ground is the plane z = 0."""

    def __init__(self, contract: dict[str, Any]):
        obs = contract["observation"]
        self.size, self.clip = int(obs["size"]), float(obs["clip"])
        self.components = obs["components"]
        self.scale = np.zeros(self.size)
        for c in self.components.values():
            self.scale[c["start"] : c["stop"]] = c["scale"]
        self.offset, self.scan_clip = float(obs["height_scan_offset"]), float(obs["height_scan_clip"])
        self.default_q = np.asarray(contract["joints"]["default_joint_angles"])

    def __call__(self, robot: MujocoRobot, command: np.ndarray, last_action: np.ndarray) -> np.ndarray:
        raw = {
            "base_lin_vel": robot.base_lin_vel(),
            "base_ang_vel": robot.base_ang_vel(),
            "projected_gravity": robot.projected_gravity(),
            "commands": command,
            "joint_pos": robot.data.qpos[robot.qpos_idx] - self.default_q,
            "joint_vel": robot.data.qvel[robot.qvel_idx],
            "actions": last_action,
        }
        out = np.zeros(self.size)
        for name, c in self.components.items():
            if name == "height_scan":  # terrain_z = 0 under every scan point on the plane
                out[c["start"] : c["stop"]] = np.clip(robot.base_pos[2] - self.offset, -self.scan_clip, self.scan_clip)
            else:
                out[c["start"] : c["stop"]] = raw[name]
        return np.clip(out * self.scale, -self.clip, self.clip).astype(np.float32)


@dataclass
class Episode:
    """One run of the policy: per-step measurements (lists of floats)."""

    actions: list[np.ndarray] = field(default_factory=list)
    observations: list[np.ndarray] = field(default_factory=list)
    velocity: list[np.ndarray] = field(default_factory=list)  # vx, vy (base frame), yaw rate after each step
    fell_at: int | None = None


def run_mujoco(
    policy: ExportedPolicy,
    command: np.ndarray,
    steps: int,
    pd: str = "explicit",
    heading: float | None = None,
    fall_height: float | None = None,
    joint_pos_scale: np.ndarray | None = None,
    check_mjcf_sha256: bool = True,
    fall_tilt_deg: float = 60.0,
) -> Episode:
    """The exported policy for `steps` control steps in plain MuJoCo, from the contract's initial state.

    A fall is training's termination (a termination geom on the ground), or the base tipped by more than
    `fall_tilt_deg`, or, where `fall_height` is given, the base below it. No height rule by default: a policy
    may walk crouched (the A1 flat one at 0.21 m, half its spawn height) without falling."""
    contract = policy.contract
    robot = MujocoRobot(contract, pd, check_mjcf_sha256)
    observe = ContractObservation(contract)
    init, act = contract["initial_state"], contract["action"]
    commands = contract["commands"]
    decimation = int(contract["control"]["decimation"])
    joint_pos = robot.default_q * (1.0 if joint_pos_scale is None else joint_pos_scale)
    robot.reset(float(init["base_height"]), joint_pos)
    fall_height = -math.inf if fall_height is None else float(fall_height)
    # projected gravity's z is -cos(tilt): upright -1, on its side 0
    tipped_z = -math.cos(math.radians(float(fall_tilt_deg)))
    last_action = np.asarray(init["last_action"], dtype=np.float64)
    command = np.asarray(command, dtype=np.float64).copy()
    yaw_range = commands["ranges"]["ang_vel_yaw"]
    episode = Episode()
    for t in range(steps):
        if heading is not None:  # the contract's heading rule turns a heading target into a yaw rate
            error = (heading - robot.yaw() + math.pi) % (2 * math.pi) - math.pi
            command[2] = np.clip(float(commands["heading_gain"]) * error, *yaw_range)
        obs = observe(robot, command, last_action)
        with torch.no_grad():
            action = policy.mean(torch.from_numpy(obs[None]))[0].numpy().astype(np.float64)
        action = np.clip(action, -float(act["clip"]), float(act["clip"]))
        robot.step(robot.default_q + float(act["scale"]) * action, decimation)
        last_action = action
        episode.observations.append(obs)
        episode.actions.append(action)
        v = robot.base_lin_vel()
        episode.velocity.append(np.array([v[0], v[1], robot.base_ang_vel()[2]]))
        if robot.base_contact() or robot.projected_gravity()[2] > tipped_z or robot.base_pos[2] < fall_height:
            episode.fell_at = t
            break
    return episode


def run_training_env(policy: ExportedPolicy, command: np.ndarray, steps: int) -> Episode:
    """The same policy in the training env (LeggedEnv, Warp's CPU backend, one world, nominal conditions)."""
    env_cfg = nominal_env_config(policy.config, 1, load_preset("flat"), fixed_commands(list(command)))
    env = make_env(env_cfg, torch.device("cpu"), noise=False).base_env
    td = env.reset()
    episode = Episode()
    for t in range(steps):
        with torch.no_grad():
            td["action"] = policy.mean(td["observation"])
        episode.observations.append(td["observation"][0].numpy().copy())
        episode.actions.append(td["action"][0].clamp(-env.clip_actions, env.clip_actions).numpy().astype(np.float64))
        td = env.step(td)["next"]
        v = torch.cat([env.state.base_lin_vel[0, :2], env.state.base_ang_vel[0, 2:]])
        episode.velocity.append(v.numpy().astype(np.float64))
        if bool(td["terminated"].any()):
            episode.fell_at = t
            break
    return episode


def tracking_summary(episode: Episode, command: np.ndarray, settle_steps: int) -> dict[str, float]:
    """Mean velocities and mean absolute errors against `command` after `settle_steps`."""
    v = np.asarray(episode.velocity)[settle_steps:]
    if len(v) == 0:
        return {"mean_vx": math.nan, "mean_vy": math.nan, "mean_yaw_rate": math.nan, "vx_abs_error": math.nan}
    err = np.abs(v - np.asarray(command)[None])
    return {
        "mean_vx": float(v[:, 0].mean()),
        "mean_vy": float(v[:, 1].mean()),
        "mean_yaw_rate": float(v[:, 2].mean()),
        "vx_abs_error": float(err[:, 0].mean()),
        "vy_abs_error": float(err[:, 1].mean()),
        "yaw_rate_abs_error": float(err[:, 2].mean()),
        "mean_vx_error": float(abs(v[:, 0].mean() - command[0])),
    }


def action_difference(a: Episode, b: Episode) -> np.ndarray:
    """Per step, the mean over joints of |action_a - action_b|, over the steps both ran."""
    n = min(len(a.actions), len(b.actions))
    return np.array([np.abs(a.actions[t] - b.actions[t]).mean() for t in range(n)])


def sim2sim(cfg: DictConfig) -> dict[str, Any]:
    """The check as conf/sim2sim.yaml configures it; returns the summary (also printed by main)."""
    policy = _exported(cfg)
    refuse_history(policy, "sim2sim")
    dt = float(policy.contract["control"]["policy_dt"])
    steps = int(round(float(cfg.duration_s) / dt))
    settle = int(round(float(cfg.settle_s) / dt))
    if steps < 1 or not 0 <= settle < steps:
        raise ValueError(f"duration_s={cfg.duration_s} and settle_s={cfg.settle_s} must give 0 <= settle < steps")
    if int(cfg.episodes) < 1:
        raise ValueError(f"episodes={cfg.episodes} is invalid: it must be >= 1")
    command = np.asarray([float(v) for v in cfg.command])
    if command.shape != (3,):
        raise ValueError(f"command={list(cfg.command)} must be [vx, vy, yaw_rate]")
    rng = np.random.default_rng(int(cfg.seed))
    heading = None if cfg.heading is None else float(cfg.heading)
    episodes = []
    for k in range(int(cfg.episodes)):
        # episode 0 starts exactly in the contract's initial state; later ones perturb the joints as training did
        lo, hi = 1.0 - float(cfg.init_joint_noise), 1.0 + float(cfg.init_joint_noise)
        scale = None if k == 0 else rng.uniform(lo, hi, policy.action_dim)
        episodes.append(
            run_mujoco(
                policy,
                command,
                steps,
                cfg.pd,
                heading,
                cfg.fall_height,
                scale,
                bool(cfg.check_mjcf_sha256),
                float(cfg.fall_tilt_deg),
            )
        )
    first = episodes[0]
    summary: dict[str, Any] = {
        "policy": str(cfg.policy if cfg.policy is not None else cfg.checkpoint),
        "robot": policy.contract["robot"]["name"],
        "command": command.tolist(),
        "steps": steps,
        "pd": cfg.pd,
        "mujoco": tracking_summary(first, command, settle),
        "fall_rate": float(np.mean([e.fell_at is not None for e in episodes])),
        "episodes": len(episodes),
        "first_fall_step": first.fell_at,
    }
    if cfg.compare_training_env:
        if heading is not None:
            raise ValueError("compare_training_env runs the yaw-rate command as given: set heading=null")
        reference = run_training_env(policy, command, steps)
        diff = action_difference(first, reference)
        n = min(len(first.observations), len(reference.observations))
        summary["training_env"] = tracking_summary(reference, command, settle) | {"fell_at": reference.fell_at}
        summary["initial_observation_max_abs_difference"] = float(
            np.abs(first.observations[0] - reference.observations[0]).max()
        )
        summary["action_difference"] = {
            "first_step": float(diff[0]),
            "max_first_10_steps": float(diff[:10].max()),
            "mean": float(diff.mean()),
            "max": float(diff.max()),
            "steps_compared": int(n),
        }
        summary["per_step_action_difference"] = diff.tolist()
    return summary


def _exported(cfg: DictConfig) -> ExportedPolicy:
    """policy= as given; checkpoint= is exported first, so the check always runs the ONNX + contract."""
    if (cfg.checkpoint is None) == (cfg.policy is None):
        from leggedrl.policies import shipped

        raise ValueError(
            f"give exactly one of checkpoint=PATH or policy=NAME|DIR (shipped: {shipped()}); "
            f"got checkpoint={cfg.checkpoint!r}, policy={cfg.policy!r}"
        )
    if cfg.policy is not None:
        return load_exported(cfg.policy)
    from leggedrl.tools.export import export

    with tempfile.TemporaryDirectory(prefix="leggedrl_sim2sim_") as out:
        export(load_policy(cfg.checkpoint, "cpu"), Path(out), torchscript=False)
        return load_exported(out)  # onnxruntime has read the network: the folder may go


# An absolute path: `python -m leggedrl.<tool>` runs this from another module, which a relative one breaks.
@hydra.main(config_path=str(Path(__file__).resolve().parents[2] / "conf"), config_name="sim2sim", version_base="1.3")
def main(cfg: DictConfig) -> None:
    summary = sim2sim(cfg)
    per_step = summary.pop("per_step_action_difference", None)
    print(OmegaConf.to_yaml(OmegaConf.create(summary)))
    if cfg.out:
        out = Path(cfg.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(OmegaConf.create(summary | {"per_step_action_difference": per_step}), out)
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
