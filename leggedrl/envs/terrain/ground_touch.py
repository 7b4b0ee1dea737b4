"""Whether a box or a capsule reaches into the ground, by geometry: the base-contact test without the base colliding.

MuJoCo Warp tests a colliding box against every heightfield prism under it that rises above the box's lowest
point, one GJK run per prism. On the A1's rough rollout the base box, which touches the ground only when an episode
ends, takes 11 % of the GPU time (docs/benchmarks.md, H100, 2026-12-22). With `env.physics.base_contact=geometry`
the termination geoms do not collide, and this kernel tells after each step which worlds' boxes or capsules reach
below the terrain surface: one thread per world, no GJK.

The surface is the heightfield's as MuJoCo builds it: the grid's samples joined into two triangles per cell, split
along the diagonal from sample (i, j) to (i + 1, j + 1) (MJWarp's prisms and MuJoCo's ray casts both), flat beyond
the grid's edge. z - h(x, y) is linear on each
piece of the box that the triangles' vertical walls cut out, so its minimum over the box lies at a vertex of a
piece: a box corner, a box edge crossing a wall, or a vertical line through a grid sample meeting the box's
underside. The kernel evaluates all three, so the test is exact up to float32 rounding. A capsule touches where its
axis dips below the surface (the same walk along a segment) or comes closer than its radius to one of the
triangles under it (segment-triangle distances). tests/envs/terrain/test_ground_touch.py checks both against
MuJoCo's own contacts.
"""

from __future__ import annotations

from typing import Any

import torch
import warp as wp

# Nothing differentiates this test: without the adjoint code Warp would also generate, the module compiles ~12x
# faster on CUDA (65 s -> 5.5 s for sm_90 with NVRTC), which was the longest part of a rough cold start.
wp.set_module_options({"enable_backward": False})


@wp.func
def _surface_height(heights: wp.array2d(dtype=float), u: float, v: float) -> float:
    """The surface at grid coordinates (u, v) (sample units): the triangle of the cell that holds the point."""
    i = wp.clamp(int(wp.floor(u)), 0, heights.shape[0] - 2)
    j = wp.clamp(int(wp.floor(v)), 0, heights.shape[1] - 2)
    fu = wp.clamp(u - float(i), 0.0, 1.0)
    fv = wp.clamp(v - float(j), 0.0, 1.0)
    h00 = heights[i, j]
    h11 = heights[i + 1, j + 1]
    if fu >= fv:  # the triangle (i, j), (i + 1, j), (i + 1, j + 1)
        h10 = heights[i + 1, j]
        return h00 + fu * (h10 - h00) + fv * (h11 - h10)
    h01 = heights[i, j + 1]  # the triangle (i, j), (i, j + 1), (i + 1, j + 1)
    return h00 + fv * (h01 - h00) + fu * (h11 - h01)


@wp.func
def _below(heights: wp.array2d(dtype=float), p: wp.vec3, origin: float, spacing: float) -> bool:
    return p[2] < _surface_height(heights, (p[0] + origin) / spacing, (p[1] + origin) / spacing)


@wp.func
def _edge_below(heights: wp.array2d(dtype=float), p0: wp.vec3, p1: wp.vec3, origin: float, spacing: float) -> bool:
    """Whether the segment p0-p1 dips below the surface where it crosses a triangle's wall (u, v or u - v whole)."""
    u0 = (p0[0] + origin) / spacing
    v0 = (p0[1] + origin) / spacing
    du = (p1[0] + origin) / spacing - u0
    dv = (p1[1] + origin) / spacing - v0
    for family in range(3):  # walls of constant u, of constant v, and the diagonals u - v
        a = u0
        d = du
        if family == 1:
            a = v0
            d = dv
        elif family == 2:
            a = u0 - v0
            d = du - dv
        if wp.abs(d) > 1.0e-9:
            first = int(wp.ceil(wp.min(a, a + d)))
            last = int(wp.floor(wp.max(a, a + d)))
            for n in range(first, last + 1):
                t = wp.clamp((float(n) - a) / d, 0.0, 1.0)
                if _below(heights, p0 + t * (p1 - p0), origin, spacing):
                    return True
    return False


@wp.func
def _rotation(q: wp.quat) -> wp.mat33:
    """MuJoCo's quaternion (w, x, y, z, as MJWarp stores it in a wp.quat) as a rotation matrix."""
    w = q[0]
    x = q[1]
    y = q[2]
    z = q[3]
    return wp.mat33(
        w * w + x * x - y * y - z * z, 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
        2.0 * (x * y + w * z), w * w - x * x + y * y - z * z, 2.0 * (y * z - w * x),
        2.0 * (x * z - w * y), 2.0 * (y * z + w * x), w * w - x * x - y * y + z * z,
    )  # fmt: skip


@wp.func
def _rotation(m: wp.mat33) -> wp.mat33:
    """A rotation matrix as it is (older MJWarp, 4.0 among them, keeps geom_xmat; newer, 4.2, geom_xquat)."""
    return m


@wp.func
def _box_touches(
    heights: wp.array2d(dtype=float), centre: wp.vec3, rot: wp.mat33, e: wp.vec3, origin: float, spacing: float
) -> bool:
    """A box (half sizes e) reaches below the surface: its corners, its edges where they cross a triangle's wall,
    and the lowest box point over each grid sample under it."""
    hit = bool(False)  # noqa: UP018  (Warp reassigns in loops only what a type's constructor declared)
    axes = wp.mat33(  # rows: the box's half-axes in the world
        rot[0, 0] * e[0], rot[1, 0] * e[0], rot[2, 0] * e[0],
        rot[0, 1] * e[1], rot[1, 1] * e[1], rot[2, 1] * e[1],
        rot[0, 2] * e[2], rot[1, 2] * e[2], rot[2, 2] * e[2],
    )  # fmt: skip
    lo = wp.vec2(1.0e30, 1.0e30)
    hi = wp.vec2(-1.0e30, -1.0e30)
    for k in range(8):  # corners
        s = wp.vec3(float((k & 1) * 2 - 1), float(((k >> 1) & 1) * 2 - 1), float(((k >> 2) & 1) * 2 - 1))
        p = centre + s[0] * axes[0] + s[1] * axes[1] + s[2] * axes[2]
        hit = hit or _below(heights, p, origin, spacing)
        lo = wp.vec2(wp.min(lo[0], p[0]), wp.min(lo[1], p[1]))
        hi = wp.vec2(wp.max(hi[0], p[0]), wp.max(hi[1], p[1]))
    for k in range(12):  # edges: along axis k // 4, the other two axes' signs from k % 4
        a = k // 4
        b1 = (a + 1) % 3
        b2 = (a + 2) % 3
        s1 = float((k & 1) * 2 - 1)
        s2 = float(((k >> 1) & 1) * 2 - 1)
        mid = centre + s1 * axes[b1] + s2 * axes[b2]
        hit = hit or _edge_below(heights, mid - axes[a], mid + axes[a], origin, spacing)
    # the grid samples under the box: the lowest box point on each one's vertical line
    i0 = wp.max(int(wp.ceil((lo[0] + origin) / spacing)), 0)
    i1 = wp.min(int(wp.floor((hi[0] + origin) / spacing)), heights.shape[0] - 1)
    j0 = wp.max(int(wp.ceil((lo[1] + origin) / spacing)), 0)
    j1 = wp.min(int(wp.floor((hi[1] + origin) / spacing)), heights.shape[1] - 1)
    up = wp.vec3(rot[2, 0], rot[2, 1], rot[2, 2])  # the world's z in the box frame
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            sample = wp.vec3(float(i) * spacing - origin, float(j) * spacing - origin, 0.0)
            q = wp.transpose(rot) @ (sample - centre)
            z_lo = float(-1.0e30)  # noqa: UP018
            z_hi = float(1.0e30)  # noqa: UP018
            for axis in range(3):
                if wp.abs(up[axis]) < 1.0e-9:
                    if wp.abs(q[axis]) > e[axis]:
                        z_lo = 1.0e30  # the line misses the slab
                else:
                    t1 = (-e[axis] - q[axis]) / up[axis]
                    t2 = (e[axis] - q[axis]) / up[axis]
                    z_lo = wp.max(z_lo, wp.min(t1, t2))
                    z_hi = wp.min(z_hi, wp.max(t1, t2))
            if z_lo <= z_hi and z_lo < heights[i, j]:
                hit = True
    return hit


@wp.func
def _segments_distance_sq(p1: wp.vec3, q1: wp.vec3, p2: wp.vec3, q2: wp.vec3) -> float:
    """Squared distance between the segments p1-q1 and p2-q2 (Ericson, Real-Time Collision Detection, 5.1.9)."""
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = wp.dot(d1, d1)
    e = wp.dot(d2, d2)
    f = wp.dot(d2, r)
    s = float(0.0)  # noqa: UP018
    t = float(0.0)  # noqa: UP018
    if a <= 1.0e-12 and e <= 1.0e-12:
        return wp.dot(r, r)
    if a <= 1.0e-12:
        t = wp.clamp(f / e, 0.0, 1.0)
    else:
        c = wp.dot(d1, r)
        if e <= 1.0e-12:
            s = wp.clamp(-c / a, 0.0, 1.0)
        else:
            b = wp.dot(d1, d2)
            denom = a * e - b * b
            if denom > 1.0e-12:
                s = wp.clamp((b * f - c * e) / denom, 0.0, 1.0)
            t = (b * s + f) / e
            if t < 0.0:
                t = 0.0
                s = wp.clamp(-c / a, 0.0, 1.0)
            elif t > 1.0:
                t = 1.0
                s = wp.clamp((b - c) / a, 0.0, 1.0)
    gap = (p1 + s * d1) - (p2 + t * d2)
    return wp.dot(gap, gap)


@wp.func
def _segment_triangle_distance_sq(p: wp.vec3, q: wp.vec3, a: wp.vec3, b: wp.vec3, c: wp.vec3) -> float:
    """Squared distance between the segment p-q and the triangle abc, for a segment that does not cross it: the
    closest pair then holds a triangle edge, or an end of the segment over the triangle's face."""
    best = wp.min(
        _segments_distance_sq(p, q, a, b), wp.min(_segments_distance_sq(p, q, b, c), _segments_distance_sq(p, q, c, a))
    )
    v0 = b - a
    v1 = c - a
    normal = wp.cross(v0, v1)
    area2 = wp.dot(normal, normal)
    if area2 > 1.0e-18:
        d00 = wp.dot(v0, v0)
        d01 = wp.dot(v0, v1)
        d11 = wp.dot(v1, v1)
        denom = d00 * d11 - d01 * d01
        for k in range(2):
            end = p
            if k == 1:
                end = q
            v2 = end - a
            d20 = wp.dot(v2, v0)
            d21 = wp.dot(v2, v1)
            u = (d11 * d20 - d01 * d21) / denom
            w = (d00 * d21 - d01 * d20) / denom
            if u >= 0.0 and w >= 0.0 and u + w <= 1.0:
                height = wp.dot(v2, normal)
                best = wp.min(best, height * height / area2)
    return best


@wp.func
def _capsule_touches(
    heights: wp.array2d(dtype=float), centre: wp.vec3, rot: wp.mat33, e: wp.vec3, origin: float, spacing: float
) -> bool:
    """A capsule (radius e[0], half length e[1] along its z) reaches below the surface: its axis dips below it, or
    comes closer than the radius to a triangle under it."""
    axis = wp.vec3(rot[0, 2], rot[1, 2], rot[2, 2]) * e[1]
    p = centre - axis
    q = centre + axis
    if _below(heights, p, origin, spacing) or _below(heights, q, origin, spacing):
        return True
    if _edge_below(heights, p, q, origin, spacing):
        return True
    radius = e[0]
    lowest = wp.min(p[2], q[2]) - radius
    i0 = wp.max(int(wp.floor((wp.min(p[0], q[0]) - radius + origin) / spacing)), 0)
    i1 = wp.min(int(wp.floor((wp.max(p[0], q[0]) + radius + origin) / spacing)), heights.shape[0] - 2)
    j0 = wp.max(int(wp.floor((wp.min(p[1], q[1]) - radius + origin) / spacing)), 0)
    j1 = wp.min(int(wp.floor((wp.max(p[1], q[1]) + radius + origin) / spacing)), heights.shape[1] - 2)
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            h00 = heights[i, j]
            h10 = heights[i + 1, j]
            h01 = heights[i, j + 1]
            h11 = heights[i + 1, j + 1]
            if wp.max(wp.max(h00, h10), wp.max(h01, h11)) >= lowest:  # else no point of the cell is near enough
                x0 = float(i) * spacing - origin
                y0 = float(j) * spacing - origin
                a = wp.vec3(x0, y0, h00)
                c = wp.vec3(x0 + spacing, y0 + spacing, h11)
                lower = _segment_triangle_distance_sq(p, q, a, wp.vec3(x0 + spacing, y0, h10), c)
                upper = _segment_triangle_distance_sq(p, q, a, wp.vec3(x0, y0 + spacing, h01), c)
                if wp.min(lower, upper) < radius * radius:
                    return True
    return False


BOX = wp.constant(0)  # the shapes the kernel tests (`kinds`)
CAPSULE = wp.constant(1)


@wp.kernel
def _geoms_touch_ground(
    geom_xpos: wp.array2d(dtype=wp.vec3),  # (N, ngeom) MJWarp data, world frame
    geom_xrot: wp.array2d(dtype=Any),  # (N, ngeom) orientations: wp.quat (w, x, y, z) or wp.mat33
    geoms: wp.array(dtype=int),  # (G,) geom ids
    kinds: wp.array(dtype=int),  # (G,) BOX or CAPSULE
    sizes: wp.array(dtype=wp.vec3),  # (G,) MuJoCo's geom_size: half sizes; radius and half length
    heights: wp.array2d(dtype=float),  # (X, Y) surface samples [m], sample (i, j) at (i, j) * spacing - origin
    origin: float,
    spacing: float,
    touch: wp.array(dtype=wp.bool),  # (N,) out
):
    world = wp.tid()
    hit = bool(False)  # noqa: UP018
    for k in range(geoms.shape[0]):
        g = geoms[k]
        centre = geom_xpos[world, g]
        rot = _rotation(geom_xrot[world, g])
        if kinds[k] == BOX:
            hit = hit or _box_touches(heights, centre, rot, sizes[k], origin, spacing)
        else:
            hit = hit or _capsule_touches(heights, centre, rot, sizes[k], origin, spacing)
    touch[world] = hit


for _orientation in (wp.quat, wp.mat33):
    wp.overload(_geoms_touch_ground, {"geom_xrot": wp.array2d(dtype=_orientation)})

SHAPES = {"box": BOX, "capsule": CAPSULE}


def geom_orientations(data) -> wp.array:
    """The geoms' world orientations of MJWarp `data`, in the form the installed MJWarp keeps: geom_xquat (4.2)
    or geom_xmat (4.0); the kernel takes either."""
    for name in ("geom_xquat", "geom_xmat"):
        if hasattr(data, name):
            return getattr(data, name)
    raise AttributeError(f"MJWarp data of type {type(data).__name__} has neither geom_xquat nor geom_xmat")


class GroundTouch:
    """Writes into `out` (N,) bool, on each call, whether any of the geoms `geoms` (boxes and capsules) reaches below
    the ground.

    Bound once to MJWarp's geom poses (which hold the last substep's kinematics, the same instant as the contact
    sensors they replace) and to the ground's surface samples: a call is one kernel launch, with no allocation,
    on the stream the sim and torch share, so a captured graph replays it.
    """

    def __init__(
        self,
        geom_xpos: wp.array,
        geom_xrot: wp.array,
        geoms: list[int],
        shapes: list[str],
        sizes: torch.Tensor,
        surface: tuple[torch.Tensor, float, float],
        out: torch.Tensor,
    ):
        heights, origin, spacing = surface
        if heights.dim() != 2 or min(heights.shape) < 2:
            raise ValueError(f"ground surface samples of shape {tuple(heights.shape)}; expected (X >= 2, Y >= 2)")
        if tuple(sizes.shape) != (len(geoms), 3):
            raise ValueError(f"geom sizes of shape {tuple(sizes.shape)}; expected ({len(geoms)}, 3)")
        unknown = [s for s in shapes if s not in SHAPES]
        if len(shapes) != len(geoms) or unknown:
            raise ValueError(f"geom shapes {shapes}: one per geom, each of {sorted(SHAPES)}")
        device = out.device
        # kept alive: the Warp arrays below alias their memory
        self._ids = torch.as_tensor(geoms, dtype=torch.int32, device=device)
        self._kinds = torch.as_tensor([SHAPES[s] for s in shapes], dtype=torch.int32, device=device)
        self._sizes = sizes.to(device=device, dtype=torch.float32).contiguous()
        self._heights = heights.to(device=device, dtype=torch.float32).contiguous()
        self._inputs = [
            geom_xpos,
            geom_xrot,
            wp.from_torch(self._ids),
            wp.from_torch(self._kinds),
            wp.from_torch(self._sizes, dtype=wp.vec3),
            wp.from_torch(self._heights),
            float(origin),
            float(spacing),
        ]
        self._out = wp.from_torch(out)
        self._dim = out.shape[0]
        self._device = wp.device_from_torch(device)

    def __call__(self) -> None:
        wp.launch(_geoms_touch_ground, dim=self._dim, inputs=self._inputs, outputs=[self._out], device=self._device)
