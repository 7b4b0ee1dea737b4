"""The rotation helpers against their definitions."""

import math

import torch

from leggedrl.envs.math_utils import quat_rotate, quat_rotate_inverse, wrap_to_pi, yaw_from_quat


def random_unit_quats(n: int, seed: int = 0) -> torch.Tensor:
    q = torch.randn(n, 4, generator=torch.Generator().manual_seed(seed), dtype=torch.float64)
    return q / q.norm(dim=1, keepdim=True)


def test_yaw_is_the_heading_of_the_body_x_axis():
    q = random_unit_quats(1000)
    x_axis = quat_rotate(q, torch.tensor([1.0, 0.0, 0.0], dtype=q.dtype).expand(len(q), 3))
    expected = torch.atan2(x_axis[:, 1], x_axis[:, 0])
    torch.testing.assert_close(yaw_from_quat(q), expected)


def test_yaw_of_a_pure_yaw_rotation_is_its_angle():
    angles = torch.linspace(-3.1, 3.1, 63, dtype=torch.float64)
    q = torch.stack(
        [torch.cos(angles / 2), torch.zeros_like(angles), torch.zeros_like(angles), torch.sin(angles / 2)], 1
    )
    torch.testing.assert_close(yaw_from_quat(q), angles)


def test_rotate_inverse_undoes_rotate():
    q = random_unit_quats(100, seed=1)
    v = torch.randn(100, 3, generator=torch.Generator().manual_seed(2), dtype=torch.float64)
    torch.testing.assert_close(quat_rotate_inverse(q, quat_rotate(q, v)), v)


def test_wrap_to_pi_lands_in_the_half_open_interval():
    angles = torch.tensor([-7.0, -math.pi, 0.0, 3.0, math.pi + 0.1, 10.0], dtype=torch.float64)
    wrapped = wrap_to_pi(angles)
    assert bool(((wrapped >= -math.pi) & (wrapped < math.pi)).all())
    torch.testing.assert_close(torch.cos(wrapped), torch.cos(angles))
    torch.testing.assert_close(torch.sin(wrapped), torch.sin(angles))
