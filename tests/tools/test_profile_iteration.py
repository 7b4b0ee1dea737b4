"""benchmarks/profile_iteration.py's attribution of MJWarp's heightfield collision kernels to geom types."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import torch
import warp as wp
from conftest import TEST_BUFFERS, TINY_ROUGH, compose_cfg, load_script

from leggedrl.runtime.build import make_env

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "profile_iteration.py"


# the base box in the collision (on heightfields the default finds its touch by geometry instead)
BASE_COLLIDES = ("env.physics.base_contact=force",)


def _module():
    return load_script(SCRIPT)


def test_each_heightfield_kernel_is_named_by_the_geom_type_it_collides_and_timed_by_its_name():
    """The A1 meets the terrain with its base box (when it collides: base_contact=force), its thigh and calf
    capsules and its foot spheres: one MJWarp kernel each, which the profiler knows only by a hash; each kernel's
    time is summed under its geom type."""
    cfg = compose_cfg("device=cpu", "num_envs=2", *TINY_ROUGH, *TEST_BUFFERS, *BASE_COLLIDES)
    env = make_env(cfg, torch.device("cpu"))
    td = env.reset()
    original = wp.launch
    with _module().HeightfieldKernels() as heightfield:
        td["action"] = torch.zeros(2, env.base_env.num_joints)
        env.step(td)
    assert wp.launch is original
    assert set(heightfield.kernels) == {"box", "capsule", "sphere"}
    names = {kind: kernel.get_mangled_name() for kind, kernel in heightfield.kernels.items()}
    assert len(set(names.values())) == 3
    events = [
        SimpleNamespace(key=f"{names['sphere']}_cuda_kernel_forward", self_device_time_total=3000.0),
        SimpleNamespace(key=f"{names['sphere']}_cuda_kernel_forward", self_device_time_total=1000.0),
        SimpleNamespace(key=f"{names['box']}_cuda_kernel_forward", self_device_time_total=500.0),
        SimpleNamespace(key="_nxn_broadphase__locals__kernel_0123abcd_cuda_kernel_forward", self_device_time_total=9e9),
    ]
    assert heightfield.by_type(events) == {"box": 0.5, "capsule": 0.0, "sphere": 4.0}


def test_on_the_cpu_each_launch_is_timed_under_its_geom_type():
    cfg = compose_cfg("device=cpu", "num_envs=2", *TINY_ROUGH, *TEST_BUFFERS, *BASE_COLLIDES)
    env = make_env(cfg, torch.device("cpu"))
    env.reset()
    with _module().HeightfieldKernels(timed=True) as timed:
        env.base_env.sim.step()
    assert set(timed.seconds) == {"box", "capsule", "sphere", "other"}
    assert all(seconds > 0 for seconds in timed.seconds.values())


def test_with_the_base_found_by_geometry_no_heightfield_kernel_collides_the_box():
    cfg = compose_cfg("device=cpu", "num_envs=2", *TINY_ROUGH, *TEST_BUFFERS)  # base_contact=auto: geometry here
    env = make_env(cfg, torch.device("cpu"))
    env.reset()
    with _module().HeightfieldKernels(timed=True) as timed:
        env.base_env.sim.step()
    assert set(timed.seconds) == {"capsule", "sphere", "other"}
