"""MJWarp's heightfield contacts at a step's face, with leggedrl's patch (leggedrl/envs/hfield_contacts.py), against
MuJoCo's own: a foot sphere touching a riser is pushed alike whichever way the riser faces."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest
import torch

from leggedrl.envs import hfield_contacts
from leggedrl.envs.terrain.generation import heights_to_mujoco_hfield

STEP = 0.2  # [m] a top-level stair
RADIUS = 0.03  # [m] about a foot's sphere


def _step_model(facing: int, axis: int = 0) -> mujoco.MjModel:
    """A 0.2 m step on a 0.1 m grid, rising over the cell [0, 0.1] of `axis` (0: x, 1: y) towards + (facing=+1) or
    over [-0.1, 0] towards - (facing=-1), with a free sphere."""
    heights = np.zeros((21, 21), np.float32)
    rising = [slice(None), slice(None)]
    rising[axis] = slice(11, None) if facing > 0 else slice(None, 10)
    heights[tuple(rising)] = STEP
    hf = heights_to_mujoco_hfield(heights, 0.1, (-1.0, -1.0), 0.005)
    spec = mujoco.MjSpec()
    spec.add_hfield(name="t", nrow=hf.nrow, ncol=hf.ncol, size=list(hf.size), userdata=hf.elevation.ravel().tolist())
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="t", pos=list(hf.pos))
    body = spec.worldbody.add_body()
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[RADIUS, 0, 0])
    return spec.compile()


def _pushes(facing: int, points: np.ndarray, axis: int = 0, device: str = "cpu") -> tuple[np.ndarray, np.ndarray]:
    """Per sphere position (distance into the riser's cell from its foot, height of the centre): the sum of the
    contacts' normal times depth in world axes, the riser's axis mirrored back to a riser facing +; from MJWarp (on
    `device`) and from MuJoCo."""
    import mujoco_warp as mjw
    import warp as wp

    model = _step_model(facing, axis)
    data = mujoco.MjData(model)
    n = len(points)
    qpos = np.zeros((n, 7), np.float32)
    qpos[:, axis] = facing * points[:, 0]
    qpos[:, 1 - axis] = 0.05
    qpos[:, 2] = points[:, 1]
    qpos[:, 3] = 1.0
    with wp.ScopedDevice(device):
        warp_model = mjw.put_model(model)
        warp_data = mjw.put_data(model, data, nworld=n, nconmax=8 * n, njmax=32 * n)
        warp_data.qpos.assign(qpos)
        mjw.kinematics(warp_model, warp_data)
        mjw.collision(warp_model, warp_data)
    count = int(warp_data.nacon.numpy()[0])
    world = warp_data.contact.worldid.numpy()[:count]
    normal = warp_data.contact.frame.numpy()[:count, 0]
    depth = -warp_data.contact.dist.numpy()[:count]
    mirror = np.ones(3)
    mirror[axis] = facing
    warp_push = np.stack([(normal[world == i] * depth[world == i, None]).sum(0) for i in range(n)]) * mirror
    mujoco_push = np.zeros((n, 3))
    for i in range(n):
        data.qpos[:] = qpos[i]
        mujoco.mj_forward(model, data)
        for c in data.contact[: data.ncon]:
            mujoco_push[i] += c.frame[:3] * -c.dist
    return warp_push, mujoco_push * mirror


# the sphere's centre 0 ... 8 cm into the riser's cell at the step's lower half: touching the riser, up to ~2 cm deep
AT_THE_RISER = np.array([(x, z) for x in np.arange(0.0, 0.09, 0.01) for z in (0.04, 0.05, 0.07)])


def test_a_sphere_at_a_riser_is_pushed_alike_whichever_way_the_riser_faces():
    """Mirrored risers push a mirrored sphere alike (along the step and up; MJWarp's cells are split along one
    diagonal, so sideways only mirrored in sign), and never up by more than MuJoCo's own contacts do."""
    hfield_contacts.configure("drop")
    plus, mujoco_plus = _pushes(1, AT_THE_RISER)
    minus, mujoco_minus = _pushes(-1, AT_THE_RISER)
    assert (np.linalg.norm(mujoco_plus, axis=1) > 0).sum() >= 10
    # MJWarp's unpatched corner fallback gave +0.18 m up facing -x and -0.02 m down facing +x at (0.01, 0.05)
    np.testing.assert_allclose(plus[:, [0, 2]], minus[:, [0, 2]], atol=5e-3)
    np.testing.assert_allclose(np.abs(plus[:, 1]), np.abs(minus[:, 1]), atol=5e-3)
    assert (plus[:, 2] <= mujoco_plus[:, 2] + 0.01).all(), "no contact deeper than the step's geometry"


def test_risers_facing_the_four_ways_of_the_grid_push_alike():
    """Along x or y, rising towards + or -: the same push along the riser and up (MJWarp as it is lifted the sphere
    by 0.175 m on average at risers rising towards -x or -y, by 0.006 m towards +x or +y)."""
    hfield_contacts.configure("drop")
    along_and_up = []
    for axis in (0, 1):
        for facing in (1, -1):
            push = _pushes(facing, AT_THE_RISER, axis)[0]
            along_and_up.append(push[:, [axis, 2]])
    for other in along_and_up[1:]:
        np.testing.assert_allclose(other, along_and_up[0], atol=5e-3)


@pytest.mark.gpu
def test_the_gpu_kernels_push_alike_at_risers_facing_the_four_ways_and_no_deeper_than_mujoco():
    """The patch edits the functions' Python source, which Warp generates CUDA code from as it does C++: on CUDA the
    four ways of the grid push alike and never up by more than MuJoCo's own contacts. Against MuJoCo, not Warp's CPU
    backend: the GPU host's Warp has no CPU compiler (2026-12-25, H100: 'wp_compile_cpp' of None)."""
    hfield_contacts.configure("drop")
    along_and_up = []
    for axis in (0, 1):
        for facing in (1, -1):
            push, mujoco_push = _pushes(facing, AT_THE_RISER, axis, device="cuda:0")
            assert (push[:, 2] <= mujoco_push[:, 2] + 0.01).all(), f"deeper than the step, axis {axis} facing {facing}"
            along_and_up.append(push[:, [axis, 2]])
    assert (np.linalg.norm(along_and_up[0], axis=1) > 0).sum() >= 10  # the spheres do touch the riser
    for other in along_and_up[1:]:
        np.testing.assert_allclose(other, along_and_up[0], atol=5e-3)


def test_an_env_asks_for_its_configs_mode(monkeypatch):
    """The default config asks the simulation for "drop", a config from before the key for "mjwarp" (the session's
    mode was set by conftest, so the calls are recorded rather than read back from the process)."""
    from conftest import compose_cfg
    from omegaconf import OmegaConf

    from leggedrl.runtime.build import make_env

    asked = []
    real = hfield_contacts.configure
    monkeypatch.setattr(hfield_contacts, "configure", lambda mode: asked.append(mode) or real(mode))
    cfg = compose_cfg("device=cpu", "num_envs=1", "terrain=flat")
    assert cfg.env.physics.hfield_side_contacts == "drop"
    make_env(cfg, torch.device("cpu"))
    old = OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))
    del old.env.physics.hfield_side_contacts
    make_env(old, torch.device("cpu"))
    assert asked == ["drop", "mjwarp"]
    assert hfield_contacts.installed()  # and this session's MJWarp is patched


def test_the_mode_is_process_wide_and_a_later_request_for_the_other_is_logged(caplog):
    assert hfield_contacts.configure("drop") == "drop"
    with caplog.at_level("WARNING", logger="leggedrl.envs.hfield_contacts"):
        assert hfield_contacts.configure("mjwarp") == "drop"
    assert "already simulates with 'drop'" in caplog.text and "process of its own" in caplog.text
    with pytest.raises(ValueError, match=r"\['drop', 'mjwarp'\]"):
        hfield_contacts.configure("off")


def test_a_config_from_before_the_choice_keeps_mjwarps_contacts_and_says_so(caplog, monkeypatch):
    """A checkpoint's or an exported policy's config without the key was trained with MJWarp's contacts as they are."""
    monkeypatch.setattr(hfield_contacts, "_told_of_an_old_config", False)  # said once per process
    assert hfield_contacts.hfield_side_contacts_of({"hfield_side_contacts": "drop"}) == "drop"
    with caplog.at_level("WARNING", logger="leggedrl.envs.hfield_contacts"):
        assert hfield_contacts.hfield_side_contacts_of({"dt": 0.005}) == "mjwarp"
    assert "predates env.physics.hfield_side_contacts" in caplog.text


@pytest.mark.slow
def test_mjwarp_as_it_is_puts_a_riser_contact_at_a_corners_height():
    """Why the patch exists, in a process of MJWarp's own: a sphere at a riser facing -x gets a contact as deep as the
    step, one facing +x a contact pulling it down. Fails once an MJWarp fixes its fallback (then the patch can go)."""
    script = textwrap.dedent(
        f"""
        import numpy as np, sys
        sys.path.insert(0, {str(__import__("pathlib").Path(__file__).parent)!r})
        from test_hfield_contacts import _pushes
        points = np.array([(0.01, 0.05)])
        print(float(_pushes(-1, points)[0][0, 2]), float(_pushes(1, points)[0][0, 2]))
        """
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout.split()
    facing_minus_x, facing_plus_x = float(out[-2]), float(out[-1])
    assert facing_minus_x > 0.15  # a step's height up: the fallback's corner at the step's top
    assert facing_plus_x < 0.0  # pulled down: the corner at the step's foot
