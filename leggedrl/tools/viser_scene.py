"""A MuJoCo model's world drawn in a viser scene: the robot as primitives that follow its bodies, the ground
as a grid (plane) or as meshes of its heightfield chunks.

The scene poses the robot from a `qpos` with MuJoCo's forward kinematics (`mj_kinematics` on a CPU
`MjData`), so it draws any world of a batched env from that world's `qpos` alone.
"""

from __future__ import annotations

import logging

import mujoco
import numpy as np

from leggedrl.tools.video import ROBOT_RGBA, chunks_within

log = logging.getLogger(__name__)
TERRAIN_RGB = (120, 130, 142)
DRAWN_GEOM_GROUPS = 3  # MuJoCo's viewer draws groups 0-2 by default; higher groups hold hidden geoms


class ViserScene:
    """The followed world in a viser scene: one frame per robot body, holding its geoms as primitives,
    and the ground (a grid for the plane, one mesh per heightfield chunk, sent when the robot comes near)."""

    def __init__(
        self, server, model: mujoco.MjModel, data: mujoco.MjData, base_body: int, terrain_radius: float | None
    ):
        if terrain_radius is not None and terrain_radius <= 0:
            raise ValueError(f"terrain_radius={terrain_radius} is invalid: it must be > 0, or None to send all")
        self.server, self.model, self.data, self.base_body = server, model, data, base_body
        self.terrain_radius = terrain_radius
        self.bodies = self._add_robot()
        self.chunks = np.flatnonzero(model.geom_type == mujoco.mjtGeom.mjGEOM_HFIELD)
        self.chunk_xy = model.geom_pos[self.chunks, :2].copy()
        self.chunk_half = model.hfield_size[model.geom_dataid[self.chunks], :2].copy()
        self.chunk_handles: dict[int, object] = {}
        # static boxes of the ground (a flat border as boxes: terrain.border_geom=box), sent once
        for geom in np.flatnonzero((model.geom_bodyid == 0) & (model.geom_type == mujoco.mjtGeom.mjGEOM_BOX)):
            pose = {"position": model.geom_pos[geom], "wxyz": model.geom_quat[geom]}
            add_geom_primitive(server.scene, f"/terrain/box{geom}", model, int(geom), TERRAIN_RGB, pose)
        if np.any(model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE):
            server.scene.add_grid(
                "/ground", width=200.0, height=200.0, cell_size=0.5, section_size=2.0, plane_opacity=0.0
            )

    def _add_robot(self) -> dict[int, object]:
        """A frame per body with drawable geoms (not the world body: that is the ground)."""
        model, scene = self.model, self.server.scene
        color = tuple(int(255 * c) for c in ROBOT_RGBA[:3])
        frames: dict[int, object] = {}
        for geom in range(model.ngeom):
            body = int(model.geom_bodyid[geom])
            if body == 0 or model.geom_group[geom] >= DRAWN_GEOM_GROUPS or model.geom_rgba[geom, 3] == 0:
                continue
            if body not in frames:
                frames[body] = scene.add_frame(f"/robot/body{body}", show_axes=False)
            pose = {"position": model.geom_pos[geom], "wxyz": model.geom_quat[geom]}
            add_geom_primitive(scene, f"/robot/body{body}/geom{geom}", model, geom, color, pose)
        return frames

    def show(self, qpos: np.ndarray) -> np.ndarray:
        """Pose the robot at `qpos`; returns its base body's position."""
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self.data)
        with self.server.atomic():  # all bodies move in the same frame
            for body, frame in self.bodies.items():
                frame.position = self.data.xpos[body]
                frame.wxyz = self.data.xquat[body]
        base = self.data.xpos[self.base_body].copy()
        self._show_terrain_near(base[:2])
        return base

    def _show_terrain_near(self, xy: np.ndarray) -> None:
        if not len(self.chunks):
            return
        if self.terrain_radius is None:
            near = np.ones(len(self.chunks), dtype=bool)
        else:
            near = chunks_within(xy, self.chunk_xy, self.chunk_half, self.terrain_radius)
        for i, (geom, visible) in enumerate(zip(self.chunks, near)):
            handle = self.chunk_handles.get(i)
            if handle is None and visible:
                vertices, faces = heightfield_mesh(self.model, int(geom))
                self.chunk_handles[i] = self.server.scene.add_mesh_simple(
                    f"/terrain/chunk{i}",
                    vertices,
                    faces,
                    color=TERRAIN_RGB,
                    flat_shading=True,
                    position=self.model.geom_pos[geom],
                    wxyz=self.model.geom_quat[geom],
                )
            elif handle is not None and handle.visible != bool(visible):
                handle.visible = bool(visible)


def add_geom_primitive(scene, name: str, model: mujoco.MjModel, geom: int, color, pose: dict):
    """Geom `geom` as viser's nearest primitive (box, sphere, capsule, cylinder, ellipsoid, mesh)."""
    import trimesh  # a viser dependency

    kind, size = mujoco.mjtGeom(int(model.geom_type[geom])), model.geom_size[geom]
    types = mujoco.mjtGeom
    if kind == types.mjGEOM_BOX:
        return scene.add_box(name, color=color, dimensions=2 * size, **pose)
    if kind == types.mjGEOM_SPHERE:
        return scene.add_icosphere(name, radius=float(size[0]), color=color, **pose)
    if kind == types.mjGEOM_ELLIPSOID:
        return scene.add_icosphere(name, radius=1.0, color=color, scale=tuple(size), **pose)
    if kind in (types.mjGEOM_CAPSULE, types.mjGEOM_CYLINDER):  # MuJoCo's axis: z, half length size[1]
        make = trimesh.creation.capsule if kind == types.mjGEOM_CAPSULE else trimesh.creation.cylinder
        shape = make(radius=float(size[0]), height=2 * float(size[1]))
        return scene.add_mesh_simple(name, shape.vertices, shape.faces, color=color, **pose)
    if kind == types.mjGEOM_MESH:
        mesh = int(model.geom_dataid[geom])
        v0, nv = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        f0, nf = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
        vertices, faces = model.mesh_vert[v0 : v0 + nv], model.mesh_face[f0 : f0 + nf]
        return scene.add_mesh_simple(name, vertices, faces, color=color, **pose)
    log.warning("geom %d of type %s is not drawn (no viser primitive for it)", geom, kind.name)
    return None


def heightfield_mesh(model: mujoco.MjModel, geom: int) -> tuple[np.ndarray, np.ndarray]:
    """The top surface of heightfield geom `geom` as (vertices, triangles) in the geom's frame.

    MuJoCo's heightfield: `nrow` x `ncol` elevations in [0, 1], rows along +y and columns along +x,
    spanning [-size_x, size_x] x [-size_y, size_y], at height elevation * size_z above the geom.
    """
    field = int(model.geom_dataid[geom])
    nrow, ncol = int(model.hfield_nrow[field]), int(model.hfield_ncol[field])
    start = int(model.hfield_adr[field])
    elevation = model.hfield_data[start : start + nrow * ncol].reshape(nrow, ncol)
    size_x, size_y, size_z, _ = model.hfield_size[field]
    x, y = np.meshgrid(np.linspace(-size_x, size_x, ncol), np.linspace(-size_y, size_y, nrow))
    vertices = np.stack([x, y, elevation * size_z], axis=-1).reshape(-1, 3).astype(np.float32)
    corner = (np.arange(nrow - 1)[:, None] * ncol + np.arange(ncol - 1)[None, :]).ravel()
    # two counter-clockwise triangles (seen from above) per grid cell
    faces = np.concatenate(
        [
            np.stack([corner, corner + 1, corner + ncol + 1], axis=1),
            np.stack([corner, corner + ncol + 1, corner + ncol], axis=1),
        ]
    ).astype(np.uint32)
    return vertices, faces
