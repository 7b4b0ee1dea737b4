"""The geometric ground-touch test (envs/terrain/ground_touch.py) against MuJoCo's own box- and capsule-heightfield
contacts."""

from __future__ import annotations

import importlib
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest
import torch
import warp as wp
from conftest import STAIRS_AND_OBSTACLES

from leggedrl.envs.terrain.generation import HeightSampler, generate_terrain
from leggedrl.envs.terrain.ground import PlaneGround
from leggedrl.envs.terrain.ground_touch import GroundTouch, geom_orientations

HALF = (0.1335, 0.097, 0.057)  # the A1's base
SHAPES = {  # MuJoCo type and size: the A1's base box, one of ANYmal C's base capsules
    "box": (mujoco.mjtGeom.mjGEOM_BOX, HALF),
    "capsule": (mujoco.mjtGeom.mjGEOM_CAPSULE, (0.09, 0.4345, 0.0)),
}


def _scene(grid, boxes: bool, shape: str = "box") -> mujoco.MjModel:
    """The grid's heightfield pieces (as training builds them) and one free geom of `shape`, colliding with them."""
    spec = mujoco.MjSpec()
    for i, (centre, half) in enumerate(grid.flat_border_boxes() if boxes else []):
        spec.worldbody.add_geom(name=f"border_{i}", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half), pos=list(centre))
    for i, hf in enumerate(grid.to_mujoco_hfields(4.0, flat_border_as_boxes=boxes)):
        elevation = hf.elevation.ravel().tolist()
        spec.add_hfield(name=f"t{i}", nrow=hf.nrow, ncol=hf.ncol, size=list(hf.size), userdata=elevation)
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname=f"t{i}", pos=list(hf.pos))
    body = spec.worldbody.add_body(name="base")
    body.add_freejoint()
    kind, size = SHAPES[shape]
    body.add_geom(name="geom", type=kind, size=list(size), mass=1.0)
    return spec.compile()


def _poses_near_the_ground(grid, n: int, rng: np.random.Generator) -> np.ndarray:
    """Free-joint qpos of n boxes over the tiles, their centre 0-0.25 m above the local ground, tilted up to ~60°."""
    sampler = HeightSampler.from_grid(grid)
    (x0, x1), (y0, y1) = grid.inner_sample_range()
    hs, border = grid.horizontal_scale, grid.border_size
    xy = np.stack([rng.uniform(x0 * hs, x1 * hs, n), rng.uniform(y0 * hs, y1 * hs, n)], axis=1) - border
    ground = sampler.sample(torch.as_tensor(xy, dtype=torch.float32)).numpy()
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    tilt = rng.uniform(0.0, 1.0, n)
    yaw = rng.uniform(-np.pi, np.pi, n)
    qpos = np.zeros((n, 7))
    qpos[:, :2] = xy
    qpos[:, 2] = ground + rng.uniform(0.0, 0.25, n)
    for k in range(n):  # yaw, then a tilt about a random axis
        q_yaw = np.array([np.cos(yaw[k] / 2), 0.0, 0.0, np.sin(yaw[k] / 2)])
        q_tilt = np.concatenate([[np.cos(tilt[k] / 2)], np.sin(tilt[k] / 2) * axis[k]])
        mujoco.mju_mulQuat(qpos[k, 3:7], q_tilt, q_yaw)
    return qpos


def _touches(model: mujoco.MjModel, data: mujoco.MjData, box: int, qpos: np.ndarray) -> bool:
    """Whether MuJoCo finds the box penetrating the ground at qpos."""
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    return any(box in (c.geom1, c.geom2) and c.dist < 0 for c in data.contact[: data.ncon])


def _either_side_of_the_first_touch(model: mujoco.MjModel, qpos: np.ndarray, gap: float):
    """Each pose lowered to where MuJoCo's first contact begins (bisection on the height), then put `gap` below and
    above it: the box's poses (xpos, xquat) there. Lowering a box into a height field only deepens the contact, so
    MuJoCo says touching below and not above; which feature of the box and the surface meets first (a corner, an
    edge across a step's ramp, a grid sample under the box) is what the kernel has to get right."""
    data = mujoco.MjData(model)
    box = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "geom")
    poses = {"below": ([], []), "above": ([], [])}
    for q in qpos:
        q = q.copy()
        lo, hi = q[2] - 1.0, q[2] + 1.2  # deep in, and clear even of a tilted capsule's end
        assert _touches(model, data, box, np.r_[q[:2], lo, q[3:]])
        assert not _touches(model, data, box, np.r_[q[:2], hi, q[3:]])
        for _ in range(24):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if not _touches(model, data, box, np.r_[q[:2], mid, q[3:]]) else (mid, hi)
        for side, z, expected in (("below", lo - gap, True), ("above", hi + gap, False)):
            assert _touches(model, data, box, np.r_[q[:2], z, q[3:]]) == expected
            poses[side][0].append(data.geom_xpos.copy())
            poses[side][1].append(_quats(data.geom_xmat))
    return {side: (np.array(xpos), np.array(xquat)) for side, (xpos, xquat) in poses.items()}


def _quats(xmat: np.ndarray) -> np.ndarray:
    """MjData's geom_xmat rows as MuJoCo quaternions (w, x, y, z), the form MJWarp keeps the geoms' poses in."""
    out = np.zeros((len(xmat), 4))
    for g, mat in enumerate(xmat):
        mujoco.mju_mat2Quat(out[g], mat)
    return out


def _kernel_says(grid, model, shape: str, xpos: np.ndarray, xquat: np.ndarray) -> np.ndarray:
    geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "geom")
    out = torch.zeros(len(xpos), dtype=torch.bool)
    poses = (wp.array(xpos.astype(np.float32), dtype=wp.vec3), wp.array(xquat.astype(np.float32), dtype=wp.quat))
    surface = (torch.as_tensor(grid.heights, dtype=torch.float32), grid.border_size, grid.horizontal_scale)
    GroundTouch(*poses, [geom], [shape], torch.tensor([SHAPES[shape][1]]), surface, out)()
    return out.numpy()


@pytest.mark.parametrize(
    "border_boxes, shape",
    [(True, "box"), (False, "box"), (True, "capsule")],
    ids=["box-border_boxes", "box-border_hfield", "capsule-border_boxes"],
)
def test_the_geom_touches_the_ground_exactly_where_mujoco_finds_the_first_contact(border_boxes, shape):
    grid = generate_terrain({"types": STAIRS_AND_OBSTACLES, "border_size": 1.0, "num_rows": 3, "num_cols": 2}, seed=0)
    model = _scene(grid, border_boxes, shape)
    qpos = _poses_near_the_ground(grid, 400, np.random.default_rng(0))

    sides = _either_side_of_the_first_touch(model, qpos, gap=5e-4)
    below = _kernel_says(grid, model, shape, *sides["below"])
    above = _kernel_says(grid, model, shape, *sides["above"])

    missed, phantom = np.flatnonzero(~below), np.flatnonzero(above)
    assert missed.size == 0 and phantom.size == 0, (
        f"of {len(qpos)} poses 0.5 mm into the ground {missed.size} were not found touching "
        f"(first {qpos[missed][:2]}), and of the same 0.5 mm clear of it {phantom.size} were "
        f"(first {qpos[phantom][:2]})"
    )


@pytest.mark.parametrize("orientation", ["quat", "mat33"])
@pytest.mark.parametrize("shape", ["box", "capsule"])
def test_over_the_plane_a_geom_touches_only_below_its_lowest_point(shape, orientation):
    """The plane as the flat ground gives it (one 10 km cell): the geom touches once its lowest point (a box's
    lowest corner, a capsule's lower end less its radius) is below zero, at any yaw and tilt; with the orientations
    as quaternions (MJWarp 4.2's geom_xquat) or as matrices (4.0's geom_xmat)."""
    size = SHAPES[shape][1]
    n = 64
    rng = np.random.default_rng(1)
    xquat = rng.normal(size=(n, 4))
    xquat /= np.linalg.norm(xquat, axis=1, keepdims=True)
    xmat = np.stack([_rotation(q) for q in xquat])
    if shape == "box":
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * np.array(size)
        lowest = np.min(np.einsum("nij,kj->nki", xmat, corners)[..., 2], axis=1)  # below the centre
    else:
        lowest = -np.abs(xmat[:, 2, 2]) * size[1] - size[0]  # the lower end of the axis, less the radius
    centre_z = -lowest + rng.choice([-1e-3, 1e-3], n)  # the lowest point 1 mm below or above the plane
    xpos = np.zeros((n, 1, 3), dtype=np.float32)
    xpos[:, 0, 2] = centre_z
    xpos[:, 0, :2] = rng.uniform(-3.0, 3.0, (n, 2))
    out = torch.zeros(n, dtype=torch.bool)
    if orientation == "quat":
        rotations = wp.array(xquat[:, None].astype(np.float32), dtype=wp.quat)
    else:
        rotations = wp.array(xmat[:, None].astype(np.float32), dtype=wp.mat33)
    poses = (wp.array(xpos, dtype=wp.vec3), rotations)
    plane = PlaneGround({}, n, torch.device("cpu"), torch.Generator()).surface_samples()
    GroundTouch(*poses, [0], [shape], torch.tensor([size]), plane, out)()
    assert np.array_equal(out.numpy(), centre_z < -lowest)


def _rotation(q: np.ndarray) -> np.ndarray:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, q)
    return mat.reshape(3, 3)


def test_bad_surface_and_sizes_are_named():
    poses = (wp.zeros((1, 1), dtype=wp.vec3), wp.zeros((1, 1), dtype=wp.quat))
    out = torch.zeros(1, dtype=torch.bool)
    with pytest.raises(ValueError, match=r"surface samples of shape \(1, 5\)"):
        GroundTouch(*poses, [0], ["box"], torch.tensor([HALF]), (torch.zeros(1, 5), 0.0, 0.1), out)
    with pytest.raises(ValueError, match=r"geom sizes of shape \(1, 2\)"):
        GroundTouch(*poses, [0], ["box"], torch.tensor([[0.1, 0.1]]), (torch.zeros(2, 2), 0.0, 0.1), out)
    with pytest.raises(ValueError, match=r"geom shapes \['sphere'\]: one per geom, each of \['box', 'capsule'\]"):
        GroundTouch(*poses, [0], ["sphere"], torch.tensor([HALF]), (torch.zeros(2, 2), 0.0, 0.1), out)


def test_a_thin_capsule_through_a_block_touches_though_both_its_ends_are_clear():
    """Both ends above the ground and no triangle edge within the radius: only the walk along the axis, across the
    triangles' walls, finds the part of the axis inside the block."""
    heights = torch.zeros(6, 6)
    heights[2:4, 2:4] = 1.0  # a 1 m block on samples 2-3 (the grid's spacing is 1 m)
    xpos = np.array([[[2.5, 2.37, 0.5]]], dtype=np.float32)  # centre in the block, off its cells' diagonals
    xquat = np.array([[[np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0]]], dtype=np.float32)  # axis along x
    out = torch.zeros(1, dtype=torch.bool)
    poses = (wp.array(xpos, dtype=wp.vec3), wp.array(xquat, dtype=wp.quat))
    GroundTouch(*poses, [0], ["capsule"], torch.tensor([[0.001, 2.0, 0.0]]), (heights, 0.0, 1.0), out)()
    assert out.item()
    xpos[0, 0, 2] = 1.01  # the same capsule 1 cm over the block
    GroundTouch(wp.array(xpos, dtype=wp.vec3), poses[1], [0], ["capsule"], torch.tensor([[0.001, 2.0, 0.0]]),
                (heights, 0.0, 1.0), out)()  # fmt: skip
    assert not out.item()


def test_the_orientations_are_taken_in_the_form_the_installed_mujoco_warp_keeps():
    quats, mats = wp.zeros((1, 1), dtype=wp.quat), wp.zeros((1, 1), dtype=wp.mat33)
    assert geom_orientations(SimpleNamespace(geom_xquat=quats, geom_xmat=mats)) is quats  # MJWarp 4.2
    assert geom_orientations(SimpleNamespace(geom_xmat=mats)) is mats  # MJWarp 4.0, the GPU host's
    with pytest.raises(AttributeError, match="neither geom_xquat nor geom_xmat"):
        geom_orientations(SimpleNamespace(geom_xpos=quats))


@pytest.mark.parametrize("module_name", ["ground_touch", "height_scan"])
def test_the_envs_own_kernels_compile_without_adjoint_code(module_name):
    """Nothing differentiates them; with the adjoint, the ground-touch module took 62 s of NVRTC on an H100, the
    longest part of a rough cold start (docs/benchmarks.md)."""
    module = importlib.import_module(f"leggedrl.envs.terrain.{module_name}")
    assert wp.get_module(module.__name__).options["enable_backward"] is False
