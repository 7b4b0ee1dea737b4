"""benchmarks/count_kernels.py's counters: what they count as a kernel and what they leave out."""

from __future__ import annotations

from pathlib import Path

import torch
import warp as wp
from conftest import load_script

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "count_kernels.py"


def _module():
    return load_script(SCRIPT)


@wp.kernel
def _add_one(x: wp.array(dtype=float)):
    x[wp.tid()] += 1.0


def test_a_warp_launch_of_size_zero_is_counted_apart_and_launches_nothing():
    counter = _module().WarpCounter()
    original = wp.launch
    x = wp.zeros(3, dtype=float, device="cpu")
    with counter:
        wp.launch(_add_one, dim=3, inputs=[x], device="cpu")
        wp.launch(_add_one, dim=0, inputs=[x], device="cpu")
        wp.launch(_add_one, dim=(2, 0), inputs=[x], device="cpu")
    assert counter.launched == {_add_one.key: 1}
    assert counter.empty == {_add_one.key: 2}
    assert x.numpy().tolist() == [1.0, 1.0, 1.0]
    assert wp.launch is original


def test_views_are_not_operators_and_work_is_counted_by_its_caller():
    counter = _module().OperatorCounter()
    x = torch.arange(6.0)
    with counter:
        y = x.view(2, 3)[0].unsqueeze(0)  # views: no kernel
        z = (y + 1.0) * 2.0
        z.copy_(y)
    assert counter.by_name == {"add": 1, "mul": 1, "copy_": 1}
    assert sum(counter.by_caller.values()) == 3
    assert list(counter.by_caller) == ["(outside leggedrl: TorchRL / tensordict)"]
