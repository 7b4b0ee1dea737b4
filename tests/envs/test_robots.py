"""Every robot (conf/robot/*.yaml + its MJCF) compiles, has the right joints and geoms, weighs what the
reference says, has the reference's standing height, and stands under its own PD gains.

CPU `mujoco` only (no MuJoCo Warp): each check is one MjModel and a 2 s simulation at dt = 5 ms.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
ROBOT_CONF = ROOT / "conf" / "robot"
ROBOTS_DIR = ROOT / "leggedrl" / "envs" / "robots"

# Reference figures from docs/robots.md section 7 ("Summary of totals and standing
# heights"): total mass [kg] and the base (root body) height above flat ground at the default pose [m],
# from forward kinematics (sections 1.3, 2.3, 3.2, 4.3, 5, 6.4 give the derivations).
REFERENCE = {
    "a1": {"mass": 12.45, "standing_height": 0.30},  # legged_gym a1.urdf
    "go1": {"mass": 13.10, "standing_height": 0.32},  # unitree_ros go1.urdf
    "anymal_b": {"mass": 30.62, "standing_height": 0.50},  # legged_gym anymal_b.urdf
    "anymal_c": {"mass": 52.13, "standing_height": 0.55},  # legged_gym anymal_c.urdf
    # section 5, payload option A (+20 % of the whole robot: 10.43 kg), the option anymal_c_arm.xml uses
    "anymal_c_arm": {"mass": 62.56, "standing_height": 0.55},
    "cassie": {"mass": 30.47, "standing_height": 0.855},  # legged_gym cassie.urdf (open chain)
}
MASS_RTOL = 0.02
# Under PD the base sags below the kinematic standing height (kp 20 on the A1 / Go1 is soft: about
# -15 % / -18 % after 2 s, the feet also creep outwards a little on MuJoCo's soft contacts): after 2 s
# the base must be within +-25 % of the reference height, upright, and must never have touched the ground.
HEIGHT_RTOL = 0.25
UPRIGHT_MIN = 0.9  # -projected_gravity_z, i.e. cos(tilt) > 0.9 (tilt < 26 deg)
SIM_TIME_S, DT = 2.0, 0.005
# Kinematic check: base height above the lowest collision point at the default pose vs docs/robots.md.
FK_HEIGHT_RTOL = 0.02

# Robots that cannot stand on their PD servos alone (the test runs and must fail: strict xfail).
# Cassie with legged_gym's gains: leaning about the toe joints needs 2 kp_toe > m g h
# = 30.5 kg * 9.81 * 0.71 m = 210 N m/rad but kp_toe = 40 (Isaac Lab's Cassie: 20), and the ankle
# (kp 200) carries the body on a 0.25 m lever (the tarsus slants forward to the toe), sags ~0.2 rad
# and moves the COM past the front of the 0.125 m toes.
# It tips forward within ~1 s; a policy balances it. Checked: no default pose in a wide grid,
# nor toe kp up to 400 with ankle kp up to 1600, stands 2 s after the legged_gym spawn at z = 1.0.
NO_PD_STANCE = {
    "cassie": "legged_gym's Cassie gains cannot balance it without a policy (toe kp 40 < m g h / 2)",
}

ROBOT_YAMLS = sorted(ROBOT_CONF.glob("*.yaml"))


def _robot_cfg(path: Path) -> dict:
    return yaml.safe_load(path.read_text())  # a robot file is its own package (robot)


def _match_gain(joint: str, gains: dict) -> float:
    """legged_gym's rule: the first key that is a substring of the joint name."""
    for key, value in gains.items():
        if key in joint:
            return float(value)
    raise AssertionError(f"no gain key of {list(gains)} matches joint {joint!r}")


def _compile(robot: dict, integrator: str = "euler") -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_file(str(ROBOTS_DIR / robot["mjcf"]))
    spec.worldbody.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1], contype=1, conaffinity=2)
    spec.option.timestep = DT
    spec.option.integrator = {
        "euler": mujoco.mjtIntegrator.mjINT_EULER,
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    }[integrator]
    return spec.compile()


def _id(model, objtype, name: str) -> int:
    return mujoco.mj_name2id(model, objtype, name)


def test_every_robot_has_a_reference():
    names = {p.stem for p in ROBOT_YAMLS}
    assert names, "no robot YAMLs found"
    assert names <= set(REFERENCE), f"add docs/robots.md figures for {sorted(names - set(REFERENCE))}"
    for p in ROBOT_YAMLS:
        assert _robot_cfg(p)["name"] == p.stem


@pytest.mark.parametrize("path", ROBOT_YAMLS, ids=lambda p: p.stem)
def test_model_matches_yaml(path: Path):
    robot = _robot_cfg(path)
    model = _compile(robot)
    joints = list(robot["default_joint_angles"])
    assert model.nu == len(joints)
    jnt_ids = [_id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
    assert min(jnt_ids) >= 0, f"missing joints: {[j for j, i in zip(joints, jnt_ids) if i < 0]}"
    # one position servo per joint, in the YAML order (scene.build_scene relies on it)
    np.testing.assert_array_equal(model.actuator_trnid[:, 0], jnt_ids)
    assert np.all(model.actuator_biastype == mujoco.mjtBias.mjBIAS_AFFINE)
    # hinge DOFs only besides the free root
    assert model.nv == 6 + len(joints) and model.njnt == 1 + len(joints)
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    # MJCF servo gains are consistent with the YAML (the loader overwrites them anyway)
    kp = np.array([_match_gain(j, robot["stiffness"]) for j in joints])
    kd = np.array([_match_gain(j, robot["damping"]) for j in joints])
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], kp)
    np.testing.assert_allclose(model.actuator_biasprm[:, 2], -kd)
    # every joint has a torque limit; every default angle lies inside the joint range
    assert np.all(model.jnt_actfrcrange[jnt_ids, 1] > 0)
    q0 = np.array([robot["default_joint_angles"][j] for j in joints])
    lo, hi = model.jnt_range[jnt_ids].T
    limited = model.jnt_limited[jnt_ids].astype(bool)
    assert np.all(~limited | ((lo <= q0) & (q0 <= hi)))
    # named geoms, base body and IMU site
    for group in ("foot_geoms", "penalized_geoms", "termination_geoms"):
        for g in robot[group]:
            assert _id(model, mujoco.mjtObj.mjOBJ_GEOM, g) >= 0, f"{group}: no geom {g!r}"
    assert robot["foot_geoms"] and robot["termination_geoms"]
    base = _id(model, mujoco.mjtObj.mjOBJ_BODY, robot.get("base_body", "base"))
    assert base == 1 and model.body_jntnum[base] == 1
    assert _id(model, mujoco.mjtObj.mjOBJ_SITE, "imu") >= 0
    # robot geoms collide with the ground only (no self-collisions); visual-only geoms with nothing
    robot_geoms = model.geom_bodyid != 0
    visual = (model.geom_contype == 0) & (model.geom_conaffinity == 0)
    assert np.any(robot_geoms & ~visual)
    assert np.all(model.geom_contype[robot_geoms & ~visual] == 2)
    assert np.all(model.geom_conaffinity[robot_geoms & ~visual] == 1)
    # total mass
    ref = REFERENCE[robot["name"]]["mass"]
    mass = model.body_mass.sum()
    assert abs(mass - ref) <= MASS_RTOL * ref, f"mass {mass:.3f} kg vs docs/robots.md {ref} kg"


def _geom_lowest_z(model: mujoco.MjModel, data: mujoco.MjData) -> dict[int, float]:
    """Lowest point of each robot collision geom (spheres, capsules and boxes only)."""
    low = {}
    for g in np.flatnonzero(model.geom_bodyid != 0):
        size, z, rot = model.geom_size[g], data.geom_xpos[g, 2], data.geom_xmat[g].reshape(3, 3)
        kind = model.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            low[g] = z - size[0]
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            low[g] = z - abs(rot[2, 2]) * size[1] - size[0]
        elif kind == mujoco.mjtGeom.mjGEOM_BOX:
            low[g] = z - np.abs(rot[2]) @ size
        else:
            raise AssertionError(f"geom type {kind} not expected in a primitive-only robot")
    return low


@pytest.mark.parametrize("path", ROBOT_YAMLS, ids=lambda p: p.stem)
def test_kinematic_standing_height(path: Path):
    """Default pose, base at z = 0: the lowest collision point lies docs/robots.md's standing height below the
    base, and it is a foot's."""
    robot = _robot_cfg(path)
    model = _compile(robot)
    data = mujoco.MjData(model)
    data.qpos[:7] = [0, 0, 0, 1, 0, 0, 0]
    for j, q in robot["default_joint_angles"].items():
        data.qpos[model.jnt_qposadr[_id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]] = q
    mujoco.mj_kinematics(model, data)
    low = _geom_lowest_z(model, data)
    height = -min(low.values())
    ref = REFERENCE[robot["name"]]["standing_height"]
    assert abs(height - ref) <= FK_HEIGHT_RTOL * ref, f"FK standing height {height:.4f} m vs docs/robots.md {ref} m"
    feet = [_id(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in robot["foot_geoms"]]
    assert min(low[f] for f in feet) <= min(low.values()) + 1e-9, "the lowest point is not on a foot"


def _stand_params():
    params = []
    for path in ROBOT_YAMLS:
        reason = NO_PD_STANCE.get(path.stem)
        marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
        params.append(pytest.param(path, id=path.stem, marks=marks))
    return params


@pytest.mark.parametrize("integrator", ["euler", "implicitfast"])
@pytest.mark.parametrize("path", _stand_params())
def test_stands_under_pd(path: Path, integrator: str):
    robot = _robot_cfg(path)
    model = _compile(robot, integrator)
    joints = list(robot["default_joint_angles"])
    kp = np.array([_match_gain(j, robot["stiffness"]) for j in joints])
    kd = np.array([_match_gain(j, robot["damping"]) for j in joints])
    model.actuator_gainprm[:, 0] = kp
    model.actuator_biasprm[:, 1] = -kp
    model.actuator_biasprm[:, 2] = -kd
    q0 = np.array([robot["default_joint_angles"][j] for j in joints])

    data = mujoco.MjData(model)
    data.qpos[:7] = [0, 0, robot["init_height"], 1, 0, 0, 0]
    qadr = [model.jnt_qposadr[_id(model, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in joints]
    data.qpos[qadr] = q0
    data.ctrl[:] = q0

    ground = _id(model, mujoco.mjtObj.mjOBJ_GEOM, "ground")
    term = {_id(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in robot["termination_geoms"]}
    feet = {_id(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in robot["foot_geoms"]}
    base = _id(model, mujoco.mjtObj.mjOBJ_BODY, robot.get("base_body", "base"))
    for step in range(int(round(SIM_TIME_S / DT))):
        mujoco.mj_step(model, data)
        pairs = {(c.geom1, c.geom2) for c in data.contact[: data.ncon]}
        touching = {g1 if g2 == ground else g2 for g1, g2 in pairs if ground in (g1, g2)}
        assert not (touching & term), f"termination geom touches the ground at t={step * DT:.3f}s"

    assert np.all(np.isfinite(data.qpos))
    ref = REFERENCE[robot["name"]]["standing_height"]
    height = data.xpos[base, 2]
    assert abs(height - ref) <= HEIGHT_RTOL * ref, f"base height {height:.3f} m vs docs/robots.md {ref} m"
    projected_gravity_z = -data.xmat[base].reshape(3, 3)[2, 2]
    assert projected_gravity_z < -UPRIGHT_MIN, f"not upright: projected gravity z {projected_gravity_z:.3f}"
    assert feet <= touching, "not every foot is on the ground"


def test_anymal_c_arm_is_anymal_c_plus_payload():
    """anymal_c_arm.xml repeats anymal_c.xml (MJCF include cannot add a child to the base): the robot
    parts must stay identical, the only addition being the rigid 10.43 kg payload body."""
    plain = _compile({"mjcf": "anymal_c.xml"})
    arm = _compile({"mjcf": "anymal_c_arm.xml"})
    for b in range(1, plain.nbody):
        name = mujoco.mj_id2name(plain, mujoco.mjtObj.mjOBJ_BODY, b)
        a = _id(arm, mujoco.mjtObj.mjOBJ_BODY, name)
        for field in ("body_pos", "body_mass", "body_ipos", "body_inertia", "body_iquat"):
            np.testing.assert_allclose(getattr(arm, field)[a], getattr(plain, field)[b], err_msg=f"{name} {field}")
    for g in range(plain.ngeom):
        name = mujoco.mj_id2name(plain, mujoco.mjtObj.mjOBJ_GEOM, g)
        a = _id(arm, mujoco.mjtObj.mjOBJ_GEOM, name)
        for field in ("geom_type", "geom_size", "geom_pos", "geom_quat"):
            np.testing.assert_allclose(getattr(arm, field)[a], getattr(plain, field)[g], err_msg=f"{name} {field}")
    for field in ("jnt_range", "jnt_axis", "jnt_actfrcrange", "dof_armature", "actuator_gainprm"):
        np.testing.assert_allclose(getattr(arm, field), getattr(plain, field), err_msg=field)
    payload = _id(arm, mujoco.mjtObj.mjOBJ_BODY, "arm")
    assert arm.body_parentid[payload] == _id(arm, mujoco.mjtObj.mjOBJ_BODY, "base")
    assert arm.body_jntnum[payload] == 0 and arm.body_mass[payload] == pytest.approx(10.43)
    assert arm.nbody == plain.nbody + 1 and arm.ngeom == plain.ngeom + 1
