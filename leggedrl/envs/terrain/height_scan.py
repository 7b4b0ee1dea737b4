"""The height scan as one Warp kernel: scan points to the world by the base's yaw, then the terrain lookup.

The same arithmetic as `generation.scan_points_world` followed by `HeightSampler.sample` (the readable
reference, and what the tools use), fused: in torch it is about 35 operators per scan and the env scans twice
per step (after the physics and after the masked reset), each a node in the rollout's CUDA graph with its own
launch gap. One launch over (worlds, points) reads the base pose from the sim's memory and writes the heights
into the env's buffer in place, so a captured graph replays it like any MJWarp kernel.

A point within a float32 rounding of a pixel edge can land on the neighbouring pixel where the kernel's
compiler fuses a multiply and an add that torch rounds apart: a different but equally valid sample of the same
rule (tests/envs/terrain/test_height_scan.py).
"""

from __future__ import annotations

import torch
import warp as wp

from leggedrl.envs.terrain.generation import HeightSampler

# never differentiated: no adjoint code to generate and compile
wp.set_module_options({"enable_backward": False})


@wp.kernel
def _scan_heights(
    points: wp.array(dtype=wp.vec2),  # (P,) base-frame xy
    base_pos: wp.array2d(dtype=float),  # (N, 3) world
    base_quat: wp.array2d(dtype=float),  # (N, 4) w, x, y, z
    lowest: wp.array2d(dtype=float),  # (X, Y): HeightSampler.lowest_of_three
    border: float,
    horizontal_scale: float,
    heights: wp.array2d(dtype=float),  # (N, P) out
):
    world, p = wp.tid()
    # yaw only, as legged_gym's quat_apply_yaw: the quaternion's x and y zeroed and renormalized
    w = base_quat[world, 0]
    z = base_quat[world, 3]
    norm_sq = wp.max(w * w + z * z, 1.0e-12)
    cos_yaw = (w * w - z * z) / norm_sq
    sin_yaw = 2.0 * w * z / norm_sq
    local = points[p]
    x = cos_yaw * local[0] - sin_yaw * local[1] + base_pos[world, 0]
    y = sin_yaw * local[0] + cos_yaw * local[1] + base_pos[world, 1]
    # int() truncates toward zero, as torch's .long() in the reference
    px = wp.clamp(int((x + border) / horizontal_scale), 0, lowest.shape[0] - 1)
    py = wp.clamp(int((y + border) / horizontal_scale), 0, lowest.shape[1] - 1)
    heights[world, p] = lowest[px, py]


class HeightScan:
    """Writes the terrain heights under `local_points` of every world's base into `out` on each call.

    Bound once to the env's tensors (the base pose as views of the sim's qpos, the output buffer): a call is one
    kernel launch, with no allocation, on the stream the sim and torch share.
    """

    def __init__(
        self,
        sampler: HeightSampler,
        local_points: torch.Tensor,
        base_pos: torch.Tensor,
        base_quat: torch.Tensor,
        out: torch.Tensor,
    ):
        n, p = base_pos.shape[0], local_points.shape[0]
        if tuple(out.shape) != (n, p):
            raise ValueError(f"height scan output of shape {tuple(out.shape)}; expected (num_envs, points) = {(n, p)}")
        wp.init()  # a no-op once MJWarp or anything else has initialized Warp
        self._points = local_points.contiguous()  # kept alive: the Warp arrays below alias torch memory
        self._lowest = sampler.lowest_of_three
        self._inputs = [
            wp.from_torch(self._points, dtype=wp.vec2),
            wp.from_torch(base_pos),
            wp.from_torch(base_quat),
            wp.from_torch(self._lowest),
            sampler.border_size,
            sampler.horizontal_scale,
        ]
        self._out = wp.from_torch(out)
        self._dim = (n, p)
        self._device = wp.device_from_torch(out.device)

    def __call__(self) -> None:
        wp.launch(_scan_heights, dim=self._dim, inputs=self._inputs, outputs=[self._out], device=self._device)
