"""Build the MuJoCo model of one world: the robot's MJCF + ground + contact sensors + gains.

A robot is one MJCF file (leggedrl/envs/robots/) plus one YAML (conf/robot/); this module joins
them: PD gains and torque limits from the YAML overwrite the MJCF servos, and one net-force contact
sensor per geom named in the YAML's foot / penalized / termination lists gives the contact forces
the rewards and terminations need.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from leggedrl.envs.actuators.drives import resolve_drive
from leggedrl.envs.collision_variants import apply_geom_edits, collision_edits, kept

ROBOTS_DIR = Path(__file__).parent / "robots"

# Robot geoms collide with the ground only (contype 2 / conaffinity 1 in every robot MJCF).
GROUND_CONTYPE, GROUND_CONAFFINITY = 1, 2
GROUND_FRICTION = (1.0, 0.005, 0.0001)  # sliding, torsional, rolling: the plane's (and heightfield's)
ROBOT_GEOM_PRIORITY = 1  # above the ground's 0: a contact takes the robot geom's friction


@dataclass(frozen=True)
class SceneInfo:
    """Indices the env needs to read the model's torch views."""

    joint_names: list[str]
    default_joint_pos: np.ndarray  # (J,)
    kp: np.ndarray  # (J,)
    kd: np.ndarray  # (J,)
    torque_limits: np.ndarray  # (J,)
    joint_limits: np.ndarray  # (J, 2)
    foot_sensor_adr: np.ndarray  # (F,) sensordata address of each foot's 3-d net force
    penalized_sensor_adr: np.ndarray  # (P,)
    termination_sensor_adr: np.ndarray  # (T,)
    robot_geom_ids: np.ndarray  # geoms whose friction is randomised
    base_body_id: int
    # robot geoms able to penetrate more heightfield prisms at once than MJWarp keeps (hfield_overflow_geoms)
    hfield_overflow_geoms: tuple[str, ...] = ()
    # every one of them is a termination geom: an hfield overflow then means the base met the ground
    hfield_overflow_is_a_fall: bool = False
    # env.physics.base_contact=geometry: the termination geoms (boxes and capsules, not colliding), their shapes
    # and MuJoCo sizes, for envs/terrain/ground_touch.py
    touch_geoms: tuple[int, ...] = ()
    touch_shapes: tuple[str, ...] = ()
    touch_sizes: tuple[tuple[float, float, float], ...] = ()


def available_robots() -> list[str]:
    return sorted(p.stem for p in ROBOTS_DIR.glob("*.xml"))


def build_scene(robot: Mapping[str, Any], physics: Mapping[str, Any], ground) -> tuple[mujoco.MjModel, SceneInfo]:
    """Compile robot + ground into one MjModel and return it with the indices the env needs.

    `ground(spec)` adds the terrain geoms (plane or heightfield) to the spec's worldbody.
    With `robot.actuator` PDServos the servos are PD position actuators; with a torque-controlled
    drive (LSTMNet) they become plain torque motors (ctrl = torque) driven by its model every substep.
    """
    drive = resolve_drive(robot)
    path = ROBOTS_DIR / robot["mjcf"]
    if not path.exists():
        raise ValueError(f"robot MJCF {robot['mjcf']!r} not found; available: {available_robots()}")
    spec = mujoco.MjSpec.from_file(str(path))
    removed = apply_geom_edits(spec, collision_edits(robot))
    _override_torque_limits(spec, robot)
    termination = kept(robot["termination_geoms"], removed)
    _set_physics_options(spec, physics)
    solref, solimp = _contact_parameters(physics)
    robot_geom_specs = list(spec.geoms)  # before the ground joins them
    ground(spec)
    by_geometry = _base_contact_by_geometry(spec, physics, termination)
    if by_geometry:
        _stop_colliding(spec, robot, termination)
    for geom in robot_geom_specs:
        # The robot's friction wins over the ground's, so the per-world randomised value is the
        # contact's coefficient (MuJoCo would otherwise take the max of the two geoms). The same
        # priority makes the robot geom's solref / solimp the contact's.
        geom.priority = ROBOT_GEOM_PRIORITY
        if solref is not None:
            geom.solref = solref
        if solimp is not None:
            geom.solimp = solimp
    sensor_names = {"termination_geoms": []}  # by geometry the termination geoms need no force sensor
    for group in ("foot_geoms", "penalized_geoms") + (() if by_geometry else ("termination_geoms",)):
        names = kept(robot[group], removed)
        if robot[group] and not names:
            raise ValueError(f"robot.collision={robot.get('collision')!r} removes every geom of robot.{group}")
        sensor_names[group] = [_add_net_force_sensor(spec, g) for g in names]

    model = spec.compile()
    joints = list(robot["default_joint_angles"].keys())
    _check_names(model, mujoco.mjtObj.mjOBJ_JOINT, joints, model.njnt, "joint")
    jnt_ids = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints])
    act_jnt = model.actuator_trnid[:, 0]
    if model.nu != len(joints) or not np.array_equal(act_jnt, jnt_ids):
        raise ValueError(
            f"robot {robot['name']!r}: the MJCF must have one actuator per joint in the YAML's "
            f"default_joint_angles order {joints}"
        )
    kp = _match_gains(joints, robot["stiffness"], "stiffness")
    kd = _match_gains(joints, robot["damping"], "damping")
    # MuJoCo position servo: force = kp * (ctrl - q) - kd * qdot, limited by the joint's
    # actuatorfrcrange: legged_gym's PD with torque clipping, evaluated every substep.
    if not drive.torque_controlled:
        model.actuator_gainprm[:, 0] = kp
        model.actuator_biasprm[:, :3] = np.stack([np.zeros_like(kp), -kp, -kd], axis=1)
    else:  # torque motors; the joint's actuatorfrcrange still bounds the net's output
        model.actuator_gainprm[:, 0] = 1.0
        model.actuator_biasprm[:, :3] = 0.0
    torque_limits = model.jnt_actfrcrange[jnt_ids, 1].copy()
    if np.any(torque_limits <= 0):
        raise ValueError(f"robot {robot['name']!r}: every joint needs actuatorfrcrange (torque limit)")

    robot_geoms = [
        i
        for i in range(model.ngeom)
        if model.geom_bodyid[i] != 0  # everything not on the world body
    ]
    base_body = robot.get("base_body", "base")
    _check_names(model, mujoco.mjtObj.mjOBJ_BODY, [base_body], model.nbody, "body")
    touch = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in termination] if by_geometry else []
    info = SceneInfo(
        joint_names=joints,
        default_joint_pos=np.array([robot["default_joint_angles"][j] for j in joints], dtype=np.float64),
        kp=kp,
        kd=kd,
        torque_limits=torque_limits,
        joint_limits=model.jnt_range[jnt_ids].copy(),
        foot_sensor_adr=_sensor_adr(model, sensor_names["foot_geoms"]),
        penalized_sensor_adr=_sensor_adr(model, sensor_names["penalized_geoms"]),
        termination_sensor_adr=_sensor_adr(model, sensor_names["termination_geoms"]),
        robot_geom_ids=np.array(robot_geoms, dtype=np.int64),
        base_body_id=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, base_body),
        **_hfield_overflow(model, robot_geoms, termination),
        touch_geoms=tuple(touch),
        touch_shapes=tuple(TOUCH_SHAPES[int(model.geom_type[g])] for g in touch),
        touch_sizes=tuple(tuple(float(v) for v in model.geom_size[g]) for g in touch),
    )
    return model, info


def _override_torque_limits(spec: mujoco.MjSpec, robot: Mapping[str, Any]) -> None:
    """`robot.torque_limits` (null: the MJCF's actuatorfrcrange): a number, or a mapping matched by substring of the
    joint name as the gains are, that becomes each joint's symmetric actuatorfrcrange, which bounds the torque of
    every drive (the PD servos and the actuator net's motors alike)."""
    limits = robot.get("torque_limits")
    if limits is None:
        return
    joints = list(robot["default_joint_angles"])
    mapping = limits if isinstance(limits, Mapping) else {"": limits}  # "" is in every name
    for name, limit in zip(joints, _match_gains(joints, mapping, "torque_limits"), strict=True):
        if limit <= 0:
            raise ValueError(f"robot.torque_limits: joint {name!r} gets {limit}; a limit must be > 0 [N m]")
        joint = spec.joint(name)
        if joint is None:
            raise ValueError(f"robot.torque_limits: the MJCF has no joint {name!r}")
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        joint.actfrcrange = [-limit, limit]


BASE_CONTACTS = ("auto", "force", "geometry")  # env.physics.base_contact
# the shapes envs/terrain/ground_touch.py tests against the ground, by MuJoCo geom type
TOUCH_SHAPES = {int(mujoco.mjtGeom.mjGEOM_BOX): "box", int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule"}


def _base_contact_by_geometry(spec: mujoco.MjSpec, physics: Mapping[str, Any], termination: list[str]) -> bool:
    """Whether the termination geoms' touch of the ground is found by geometry (env.physics.base_contact).

    auto: by geometry on a heightfield when every termination geom is a box or a capsule (there MuJoCo's
    collision of the base with each prism under it costs ~10 % of the rollout: docs/benchmarks.md), by force on a
    plane (one primitive test, nothing to save) or for other shapes (Cassie's pelvis)."""
    mode = _choose({m: m for m in BASE_CONTACTS}, str(physics.get("base_contact", "auto")), "env.physics.base_contact")
    if mode != "auto":
        return mode == "geometry"
    on_heightfield = any(g.type == mujoco.mjtGeom.mjGEOM_HFIELD for g in spec.geoms)
    return on_heightfield and all(int(spec.geom(name).type) in TOUCH_SHAPES for name in termination)


def _stop_colliding(spec: mujoco.MjSpec, robot: Mapping[str, Any], names: list[str]) -> None:
    """Take the termination geoms out of the collision (base_contact=geometry): each must be a box or a capsule,
    the shapes envs/terrain/ground_touch.py tests against the ground."""
    for name in names:
        geom = spec.geom(name)
        if int(geom.type) not in TOUCH_SHAPES:
            kind = mujoco.mjtGeom(geom.type).name.removeprefix("mjGEOM_").lower()
            raise ValueError(
                f"env.physics.base_contact=geometry tests termination geoms of shapes {sorted(TOUCH_SHAPES.values())}; "
                f"robot {robot.get('name')!r} has termination geom {name!r} of type {kind!r}: use "
                f"env.physics.base_contact=force for it"
            )
        geom.contype = 0
        geom.conaffinity = 0


def hfield_overflow_geoms(model: mujoco.MjModel, geom_ids) -> list[str]:
    """The geoms of `geom_ids` that can meet more than mjMAXCONPAIR (50) prisms of a heightfield they collide with.

    MuJoCo Warp tests a geom against the two triangular prisms of every heightfield cell under its bounding box
    and keeps at most mjMAXCONPAIR of those in contact; a geom whose box can never hold more prisms than that
    never overflows. Its horizontal box is at most 2 (rbound + margin) wide in any pose, so it spans at most
    ceil(2 (rbound + margin) / spacing) + 1 cells per axis: an upper bound, so a geom left out cannot overflow."""
    out = []
    for g in geom_ids:
        reach = 2.0 * (model.geom_rbound[g] + model.geom_margin[g])
        for h in np.flatnonzero(model.geom_type == mujoco.mjtGeom.mjGEOM_HFIELD):
            collide = (model.geom_contype[g] & model.geom_conaffinity[h]) or (
                model.geom_contype[h] & model.geom_conaffinity[g]
            )
            data = model.geom_dataid[h]
            ncol, nrow = model.hfield_ncol[data], model.hfield_nrow[data]
            dx, dy = 2.0 * model.hfield_size[data, 0] / (ncol - 1), 2.0 * model.hfield_size[data, 1] / (nrow - 1)
            prisms = 2 * (math.ceil(reach / dx) + 1) * (math.ceil(reach / dy) + 1)
            if collide and prisms > mujoco.mjMAXCONPAIR:
                out.append(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(g)))
                break
    return out


def _hfield_overflow(model: mujoco.MjModel, geom_ids, termination_geoms: list[str]) -> dict[str, Any]:
    names = hfield_overflow_geoms(model, geom_ids)
    return {
        "hfield_overflow_geoms": tuple(names),
        "hfield_overflow_is_a_fall": bool(names) and set(names) <= set(termination_geoms),
    }


def plane_ground(spec: mujoco.MjSpec) -> None:
    """An infinite plane at z = 0 with unit friction (legged_gym's 'plane' terrain)."""
    spec.worldbody.add_geom(
        name="ground",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0, 0, 1],
        friction=list(GROUND_FRICTION),
        contype=GROUND_CONTYPE,
        conaffinity=GROUND_CONAFFINITY,
    )


def _set_physics_options(spec: mujoco.MjSpec, physics: Mapping[str, Any]) -> None:
    opt = spec.option
    opt.timestep = float(physics["dt"])
    if opt.timestep <= 0:
        raise ValueError(f"env.physics.dt must be > 0, got {opt.timestep}")
    integrators = {"euler": mujoco.mjtIntegrator.mjINT_EULER, "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}
    cones = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}
    opt.integrator = _choose(integrators, physics["integrator"], "env.physics.integrator")
    opt.cone = _choose(cones, physics["cone"], "env.physics.cone")
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.iterations = int(physics["iterations"])
    opt.ls_iterations = int(physics["ls_iterations"])
    # Energy / contact sensors of other kinds are not needed; warmstart kept on (default).


def _contact_parameters(physics: Mapping[str, Any]) -> tuple[list[float] | None, list[float] | None]:
    """`env.physics.contact_solref` / `contact_solimp`, checked (None: keep the MJCF's)."""
    solref, solimp = physics.get("contact_solref"), physics.get("contact_solimp")
    if solref is not None:
        solref = [float(v) for v in solref]
        if len(solref) != 2 or solref[0] <= 0 or solref[1] <= 0:
            raise ValueError(
                f"env.physics.contact_solref={solref} is invalid: it must be [time constant > 0 s, damping ratio > 0]"
            )
    if solimp is not None:
        solimp = [float(v) for v in solimp]
        if len(solimp) != 5 or not (0 < solimp[0] <= solimp[1] < 1) or solimp[2] <= 0:
            raise ValueError(
                f"env.physics.contact_solimp={solimp} is invalid: it must be [dmin, dmax, width, midpoint, power] "
                "with 0 < dmin <= dmax < 1 and width > 0"
            )
    return solref, solimp


def _choose(options: dict, value: str, field: str):
    if value not in options:
        raise ValueError(f"{field}={value!r} is not one of {sorted(options)}")
    return options[value]


def _add_net_force_sensor(spec: mujoco.MjSpec, geom: str) -> str:
    """A contact sensor that reports the net contact force on `geom` (world frame, 3 values)."""
    name = f"contact_{geom}"
    sensor = spec.add_sensor(
        name=name,
        type=mujoco.mjtSensor.mjSENS_CONTACT,
        objtype=mujoco.mjtObj.mjOBJ_GEOM,
        objname=geom,
    )
    sensor.intprm[0] = 2  # data = "force"
    sensor.intprm[1] = 3  # reduce = "netforce": all matching contacts summed in the world frame
    sensor.intprm[2] = 1  # one synthetic contact
    return name


def _sensor_adr(model: mujoco.MjModel, names: list[str]) -> np.ndarray:
    return np.array(
        [model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, n)] for n in names],
        dtype=np.int64,
    )


def _check_names(model, objtype, names, count, kind) -> None:
    valid = [mujoco.mj_id2name(model, objtype, i) for i in range(count)]
    for n in names:
        if n not in valid:
            raise ValueError(f"unknown {kind} {n!r}; the model has: {[v for v in valid if v]}")


def _match_gains(joints: list[str], gains: Mapping[str, float], field: str) -> np.ndarray:
    """legged_gym's rule: a joint takes the gain of the first key that is a substring of its name."""
    out = []
    for j in joints:
        match = [float(v) for k, v in gains.items() if k in j]
        if not match:
            raise ValueError(f"robot.{field}: no key matches joint {j!r}; keys are {list(gains)}")
        out.append(match[0])
    return np.array(out, dtype=np.float64)
