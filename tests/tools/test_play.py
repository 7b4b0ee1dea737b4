"""`python -m leggedrl.play` records an MP4 (and a PNG) of a fresh policy, on flat ground and on stairs.

Rendering needs offscreen OpenGL, chosen by MUJOCO_GL before mujoco is imported, so the command runs
in a subprocess with the first backend that works here (EGL, else OSMesa); without one it is skipped.
"""

from __future__ import annotations

import os
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import pytest
from conftest import TINY_STAIRS
from fresh_checkpoint import write_fresh_checkpoint

ROOT = Path(__file__).resolve().parents[2]
PROBE = "import mujoco; r = mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 16, 16); r.render(); r.close()"


@lru_cache(maxsize=1)
def offscreen_gl() -> str | None:
    """The first MUJOCO_GL backend that can render here, or None."""
    for backend in ("egl", "osmesa"):
        probe = subprocess.run(
            [sys.executable, "-c", PROBE],
            env={**os.environ, "MUJOCO_GL": backend},
            capture_output=True,
            timeout=120,
            check=False,
        )
        if probe.returncode == 0:
            return backend
    return None


def run_play(*args: str) -> subprocess.CompletedProcess:
    backend = offscreen_gl()
    if backend is None:
        pytest.skip(
            "no offscreen OpenGL: neither MUJOCO_GL=egl nor MUJOCO_GL=osmesa can create a context "
            "(install libegl1 / libosmesa6)"
        )
    pytest.importorskip("imageio_ffmpeg", reason="MP4 writing needs imageio and imageio-ffmpeg")
    return subprocess.run(
        [sys.executable, "-m", "leggedrl.play", "device=cpu", *args],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "MUJOCO_GL": backend},
    )


def frame_count(video: Path) -> int:
    import imageio.v2 as imageio

    with imageio.get_reader(video) as reader:
        return reader.count_frames()


def png_shape(path: Path) -> tuple[int, ...]:
    import matplotlib.image

    return matplotlib.image.imread(path).shape


@pytest.mark.slow
def test_play_records_a_clip_and_a_frame_on_flat_ground(tmp_path):
    checkpoint = write_fresh_checkpoint(tmp_path, "terrain=flat")
    video, png = tmp_path / "flat.mp4", tmp_path / "flat.png"
    result = run_play(
        f"checkpoint={checkpoint}", "num_envs=1", "steps=9", "command=[0.5,0.0,0.0]", f"video={video}", f"png={png}"
    )
    assert video.stat().st_size > 0 and frame_count(video) == 10  # the reset frame + 9 steps
    assert png_shape(png)[:2] == (480, 640)
    assert "10 frames at 50 fps" in result.stdout
    print(f"frame to look at: {png}")


@pytest.mark.slow  # ~35 s here: rendering 41 frames in software GL
def test_play_runs_a_shipped_policy_without_a_checkpoint(tmp_path):
    pytest.importorskip("onnxruntime", reason="running an exported policy needs onnxruntime")
    video = tmp_path / "a1.mp4"
    result = run_play(
        "policy=a1_rough",
        "terrain=flat",
        "steps=40",
        "width=160",
        "height=128",
        "command=[0.5,0.0,0.0]",
        f"video={video}",
    )
    assert frame_count(video) == 41 and "0 falls" in result.stdout
    mean_vx = float(result.stdout.split("measured mean vx ")[1].split(" ")[0])
    assert 0.2 < mean_vx < 0.7  # it walks forward (the first 0.8 s include the start from standing)


@pytest.mark.slow
def test_play_films_the_heightfield_from_a_chosen_tile(tmp_path):
    checkpoint = write_fresh_checkpoint(tmp_path, *TINY_STAIRS)
    video, png = tmp_path / "stairs.mp4", tmp_path / "stairs.png"
    run_play(
        f"checkpoint={checkpoint}", "tile=[1,0]", "steps=2", "width=320", "height=240", f"video={video}", f"png={png}"
    )
    assert frame_count(video) == 3 and png_shape(png)[:2] == (240, 320)
    print(f"frame to look at: {png}")


def test_only_terrain_chunks_near_the_robot_are_drawn():
    """Rectangle-to-point distance: a chunk is drawn when any part of it is within the radius."""
    import numpy as np

    from leggedrl.tools.video import chunks_within

    centres = np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0], [10.0, 10.0]])
    half = np.full((4, 2), 4.0)  # 8 m chunks
    near = chunks_within(np.array([1.0, 0.0]), centres, half, radius=6.0)
    # inside the first; 5 m from the second's edge; 15 m from the third's; hypot(5, 6) = 7.8 m from the corner
    assert near.tolist() == [True, True, False, False]
    assert chunks_within(np.array([1.0, 0.0]), centres, half, radius=8.0).tolist() == [True, True, False, True]


CAMERA_GROUPS = """
import sys, torch
sys.path.insert(0, "tests")
from conftest import compose_cfg
from leggedrl.runtime.build import make_env
from leggedrl.tools.video import WorldCamera
cfg = compose_cfg("device=cpu", "num_envs=1", *sys.argv[2:])
env = make_env(cfg, torch.device("cpu"), noise=False).base_env
env.reset()
radius = None if sys.argv[1] == "all" else float(sys.argv[1])
with WorldCamera(env, cfg.env.robot, cfg.env.physics, width=64, height=48, terrain_radius=radius) as camera:
    camera.frame()
    print(*camera.model.geom_group[camera.model.geom_type == 1])  # mjGEOM_HFIELD
"""


@pytest.mark.slow
@pytest.mark.parametrize("radius", ["1.0", "all"])
def test_the_camera_hides_only_the_terrain_chunks_beyond_its_radius(radius):
    backend = offscreen_gl()
    if backend is None:
        pytest.skip("no offscreen OpenGL (install libegl1 / libosmesa6)")
    # 2 x 1 tiles of 8 m with a 2 m border: 20 m x 12 m of terrain in 8 m chunks (3 x 2 of them)
    result = subprocess.run(
        # the border as heightfield chunks too, so that there are chunks on every side to hide
        [sys.executable, "-c", CAMERA_GROUPS, radius, *TINY_STAIRS, "+terrain.border_geom=hfield"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "MUJOCO_GL": backend},
    )
    groups = [int(g) for g in result.stdout.split()]
    assert len(groups) == 6
    if radius == "all":
        assert set(groups) == {0}
    else:  # 1 m reaches the chunk the robot stands on, not the chunks across the terrain
        assert 0 in groups and 5 in groups
