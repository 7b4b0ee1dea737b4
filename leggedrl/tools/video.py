"""Offscreen pictures of one world of a LeggedEnv: MuJoCo's renderer on a CPU copy of its state.

MJWarp keeps the state of every world on the device; MuJoCo's renderer draws an `MjData`. So each
frame copies one world's `qpos` into a CPU `MjData` of the same model, runs `mj_forward` for the
kinematics, and renders it from a camera that tracks the robot's base. The model is compiled from the
env's robot and its own ground, heightfield included, so the terrain is in the picture.

Headless OpenGL is chosen by MUJOCO_GL before `mujoco` is first imported: `egl` on a GPU host (and
with Mesa's EGL on a CPU machine), `osmesa` for Mesa's software renderer (apt-get install libosmesa6).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from leggedrl.envs import LeggedEnv
from leggedrl.envs.scene import build_scene

CHECKER = ((0.42, 0.47, 0.52), (0.58, 0.63, 0.68))  # a checkered ground: motion shows even on flat ground
SKY = ((0.65, 0.78, 0.92), (0.15, 0.2, 0.28))
ROBOT_RGBA = (0.95, 0.55, 0.2, 1.0)
HIDDEN_GROUP = 5  # a geom group MuJoCo's default scene options do not draw


class WorldCamera:
    """Renders world `world` of `env` from a camera tracking its base, as (H, W, 3) uint8 frames.

    The render model is compiled from the same robot (`robot`, `physics`: the env's config) and the
    env's own ground, plus what only a picture needs: a checker texture on the ground and a light
    that casts shadows. Its qpos layout is the env's, which is checked.
    """

    def __init__(
        self,
        env: LeggedEnv,
        robot: Mapping[str, Any],
        physics: Mapping[str, Any],
        world: int = 0,
        width: int = 640,
        height: int = 480,
        distance: float = 2.5,
        azimuth: float = 135.0,
        elevation: float = -20.0,
        terrain_radius: float | None = 16.0,
    ):
        if not 0 <= world < env.num_envs:
            raise ValueError(f"world={world} is not one of the env's {env.num_envs} worlds")
        self.env, self.world = env, world
        self.model, _ = build_scene(robot, physics, lambda spec: _decorated_ground(spec, env.ground))
        if self.model.nq != env.sim.mj_model.nq:
            raise ValueError(
                f"render model has nq={self.model.nq}, the env's has {env.sim.mj_model.nq}: "
                "pass the env's own robot and physics config"
            )
        self.model.geom_rgba[self.model.geom_bodyid != 0] = ROBOT_RGBA
        self.model.vis.global_.offwidth = max(width, self.model.vis.global_.offwidth)
        self.model.vis.global_.offheight = max(height, self.model.vis.global_.offheight)
        self.data = mujoco.MjData(self.model)
        try:
            self.renderer = mujoco.Renderer(self.model, height, width)
        except Exception as error:  # the GL backends raise several types; all mean "no offscreen GL"
            raise RuntimeError(
                f"no offscreen OpenGL context ({type(error).__name__}: {error}); set MUJOCO_GL=egl (GPU or Mesa "
                "EGL) or MUJOCO_GL=osmesa (apt-get install libosmesa6) before mujoco is imported"
            ) from error
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.camera.trackbodyid = env.info.base_body_id
        self.camera.distance, self.camera.azimuth, self.camera.elevation = distance, azimuth, elevation
        # Only the terrain chunks within `terrain_radius` of the robot are drawn: the whole rough terrain
        # is millions of triangles, which a software renderer (OSMesa, llvmpipe) draws at seconds a frame.
        if terrain_radius is not None and terrain_radius <= 0:
            raise ValueError(f"terrain_radius={terrain_radius} is invalid: it must be > 0, or None to draw all")
        chunks = np.flatnonzero(self.model.geom_type == mujoco.mjtGeom.mjGEOM_HFIELD)
        self._chunks = chunks if terrain_radius is not None and len(chunks) > 1 else chunks[:0]
        self._chunk_xy = self.model.geom_pos[self._chunks, :2].copy()
        self._chunk_half = self.model.hfield_size[self.model.geom_dataid[self._chunks], :2].copy()
        self._chunk_group = self.model.geom_group[self._chunks].copy()
        self.terrain_radius = terrain_radius

    def frame(self) -> np.ndarray:
        """The world as it is now."""
        self.data.qpos[:] = self.env.sim.qpos[self.world].detach().cpu().numpy()
        mujoco.mj_forward(self.model, self.data)
        if len(self._chunks):
            base_xy = self.data.xpos[self.camera.trackbodyid, :2]
            near = chunks_within(base_xy, self._chunk_xy, self._chunk_half, self.terrain_radius)
            self.model.geom_group[self._chunks] = np.where(near, self._chunk_group, HIDDEN_GROUP)
        self.renderer.update_scene(self.data, camera=self.camera)
        return self.renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()

    def __enter__(self) -> WorldCamera:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class VideoWriter:
    """MP4 (H.264) through imageio's ffmpeg plugin (pip install imageio imageio-ffmpeg)."""

    def __init__(self, path: str | Path, fps: float):
        try:
            import imageio.v2 as imageio
        except ImportError as error:
            raise RuntimeError(
                "writing MP4 needs imageio and imageio-ffmpeg: pip install imageio imageio-ffmpeg"
            ) from error
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.writer = imageio.get_writer(self.path, fps=fps, codec="libx264", quality=7, macro_block_size=16)
        self.frames = 0

    def add(self, frame: np.ndarray) -> None:
        self.writer.append_data(frame)
        self.frames += 1

    def close(self) -> None:
        self.writer.close()

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def chunks_within(xy: np.ndarray, centres: np.ndarray, half_sizes: np.ndarray, radius: float) -> np.ndarray:
    """Which axis-aligned rectangles (centres, half sizes: (n, 2)) come within `radius` of point `xy`."""
    gap = np.clip(np.abs(np.asarray(xy) - centres) - half_sizes, 0.0, None)
    return np.hypot(gap[:, 0], gap[:, 1]) <= radius


def _decorated_ground(spec: mujoco.MjSpec, ground) -> None:
    """The env's ground with a checker texture, a sky, and a shadow-casting light from above."""
    ground.add_to_spec(spec)
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=list(SKY[0]),
        rgb2=list(SKY[1]),
        width=256,
        height=256,
    )
    spec.add_texture(
        name="checker",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=list(CHECKER[0]),
        rgb2=list(CHECKER[1]),
        width=256,
        height=256,
    )
    material = spec.add_material(name="checker", texrepeat=[1.0, 1.0], texuniform=True)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "checker"
    for geom in spec.worldbody.geoms:  # the ground: a plane or the terrain's heightfield chunks
        geom.material = "checker"
    spec.worldbody.add_light(
        name="sun",
        pos=[0.0, 0.0, 20.0],
        dir=[0.3, 0.3, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        castshadow=True,
        diffuse=[0.7, 0.7, 0.7],
        ambient=[0.3, 0.3, 0.3],
    )


def save_png(frame: np.ndarray, path: str | Path) -> Path:
    """One frame as a PNG (matplotlib's writer: no extra package)."""
    import matplotlib.image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    matplotlib.image.imsave(path, frame)
    return path
