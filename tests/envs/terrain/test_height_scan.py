"""The fused height-scan kernel against the torch reference (scan_points_world + HeightSampler.sample)."""

from __future__ import annotations

import math

import torch
from conftest import STAIRS_AND_OBSTACLES

from leggedrl.envs.terrain.generation import HeightSampler, generate_terrain, height_scan_points, scan_points_world
from leggedrl.envs.terrain.height_scan import HeightScan


def random_bases(n: int, extent: tuple[float, float], generator: torch.Generator):
    """Bases anywhere over (and a little past) the terrain, at any orientation, as views of a qpos-like array."""
    qpos = torch.zeros(n, 19)
    qpos[:, 0:2] = torch.rand(n, 2, generator=generator) * torch.tensor(extent) * 1.1 - 0.05 * torch.tensor(extent)
    qpos[:, 2] = 0.5
    quat = torch.randn(n, 4, generator=generator)
    qpos[:, 3:7] = quat / quat.norm(dim=1, keepdim=True)
    return qpos[:, 0:3], qpos[:, 3:7]


def test_the_kernel_scans_what_the_torch_reference_scans_except_on_pixel_edges():
    grid = generate_terrain({"types": STAIRS_AND_OBSTACLES, "border_size": 1.0, "num_rows": 3, "num_cols": 2}, seed=0)
    sampler = HeightSampler.from_grid(grid)
    extent = (grid.heights.shape[0] * grid.horizontal_scale, grid.heights.shape[1] * grid.horizontal_scale)
    base_pos, base_quat = random_bases(256, extent, torch.Generator().manual_seed(0))
    points = height_scan_points()
    out = torch.full((256, points.shape[0]), float("nan"))

    HeightScan(sampler, points, base_pos, base_quat, out)()

    world = scan_points_world(points, base_pos, base_quat)
    expected = sampler.sample(world)
    differ = out != expected
    assert not out.isnan().any() and expected.abs().max() > 0.1  # stairs and obstacles under the scan
    # a disagreement only where a point lies within float32 rounding of a pixel edge
    pixel = (world + sampler.border_size) / sampler.horizontal_scale
    to_edge = (pixel - pixel.round()).abs().amin(dim=-1)
    assert differ.float().mean() < 1e-3, float(differ.float().mean())
    assert (to_edge[differ] < 1e-3).all(), to_edge[differ]


def test_the_kernel_writes_in_place_and_follows_the_bases_it_is_bound_to():
    """Bound once: moving the base (the sim's qpos, in place) moves the next scan; a yaw of 90 degrees turns
    the scan grid, a roll does not."""
    heights = torch.zeros(40, 40)
    heights[20:, :] = 0.3  # a step up at x = 2.0 m (border 0, 0.1 m pixels)
    sampler = HeightSampler(heights.numpy(), horizontal_scale=0.1, border_size=0.0)
    base_pos, base_quat = random_bases(2, (1.0, 1.0), torch.Generator().manual_seed(1))
    points = torch.tensor([[0.5, 0.0], [0.0, 0.5]])
    out = torch.zeros(2, 2)
    scan = HeightScan(sampler, points, base_pos, base_quat, out)

    half = math.sqrt(0.5)
    base_pos[:] = torch.tensor([1.75, 1.0, 0.5])
    base_quat[0] = torch.tensor([1.0, 0.0, 0.0, 0.0])
    base_quat[1] = torch.tensor([half, 0.0, 0.0, half])  # yaw 90: the forward point now looks to +y
    scan()  # world 0 looks at (2.25, 1.0), up the step, and (1.75, 1.5); world 1 at (1.75, 1.5) and (1.25, 1.0)
    assert torch.equal(out, torch.tensor([[0.3, 0.0], [0.0, 0.0]]))

    base_quat[1] = torch.tensor([half, half, 0.0, 0.0])  # roll only: the grid keeps its heading
    base_pos[1, 0] = 1.6
    scan()
    assert torch.equal(out, torch.tensor([[0.3, 0.0], [0.3, 0.0]]))
