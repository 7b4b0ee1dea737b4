"""envs/state.py: which state fields can be views of the simulation's memory."""

from __future__ import annotations

import torch

from leggedrl.envs.state import column_view


def test_a_run_of_columns_is_a_view_and_any_other_index_is_refused():
    source = torch.arange(20.0).reshape(2, 10)
    forces = torch.tensor([[3, 4, 5], [6, 7, 8]])  # two 3-d sensors, one after the other
    view = column_view(source, forces)
    assert view.shape == (2, 2, 3) and torch.equal(view, source[:, forces])
    source[1, 4] = -1.0
    assert view[1, 0, 1] == -1.0  # the same memory, always current
    assert column_view(source, torch.tensor([7, 8, 9])).shape == (2, 3)
    for index in (torch.tensor([2, 1]), torch.tensor([1, 3]), torch.tensor([[0, 1, 2], [6, 7, 8]])):
        assert column_view(source, index) is None  # out of order, gaps: gathered instead
    assert column_view(source, torch.zeros(0, 3, dtype=torch.long)).shape == (2, 0, 3)  # a robot without such geoms
