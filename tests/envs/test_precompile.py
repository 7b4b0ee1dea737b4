"""leggedrl/envs/precompile.py: the dry run lists what a function would launch, runs none of it, and loads it."""

from __future__ import annotations

import logging
import re
from typing import Any

import numpy as np
import pytest
import torch
import warp as wp
from conftest import TINY_ROUGH, compose_cfg

from leggedrl.envs import precompile as pc


@wp.kernel
def _fill_ones(out: wp.array(dtype=float)):
    out[wp.tid()] = 1.0


def test_the_dry_run_loads_what_would_be_launched_and_runs_none_of_it():
    out = wp.zeros(4, dtype=float, device="cpu")
    launch = wp.launch
    stats = pc.precompile([lambda: wp.launch(_fill_ones, dim=4, inputs=[out], device="cpu")], "cpu", max_workers=2)
    assert stats["modules"] == 1
    assert np.all(out.numpy() == 0.0)  # recorded, not executed
    assert wp.launch is launch  # Warp's launch is itself again afterwards
    assert any(exec_ is not None for exec_ in _fill_ones.module.execs.values())  # loaded for the CPU
    wp.launch(_fill_ones, dim=4, inputs=[out], device="cpu")
    assert np.all(out.numpy() == 1.0)


@wp.kernel
def _copy_any(src: wp.array(dtype=Any), out: wp.array(dtype=Any)):
    out[wp.tid()] = src[wp.tid()]


def test_a_generic_kernel_gets_its_overload_in_the_dry_run_so_its_first_launch_compiles_nothing():
    src, out = wp.ones(4, dtype=wp.vec3, device="cpu"), wp.zeros(4, dtype=wp.vec3, device="cpu")
    stats = pc.precompile([lambda: wp.launch(_copy_any, dim=4, inputs=[src], outputs=[out], device="cpu")], "cpu")
    assert stats["modules"] == 1 and np.all(out.numpy() == 0.0)
    loaded = dict(_copy_any.module.execs)
    assert loaded
    wp.launch(_copy_any, dim=4, inputs=[src], outputs=[out], device="cpu")
    assert np.all(out.numpy() == 1.0)
    # a new overload at launch would have changed the module and loaded it again
    assert _copy_any.module.execs.keys() == loaded.keys()
    assert all(_copy_any.module.execs[k] is loaded[k] for k in loaded)


def test_the_env_compiles_its_own_kernels_in_the_pool_of_mjwarps(monkeypatch):
    """The height scan and the ground-touch test are loaded with MJWarp's kernels, not one by one on first use."""
    from leggedrl.envs.terrain import ground_touch, height_scan
    from leggedrl.runtime.build import make_env

    timed_load, loaded = pc._timed_load, []

    def recording_load(module, *args):
        loaded.append(module.name)
        return timed_load(module, *args)

    monkeypatch.setattr(pc, "_timed_load", recording_load)
    cfg = compose_cfg("device=cpu", "num_envs=2", *TINY_ROUGH, "env.physics.base_contact=geometry")
    make_env(cfg, torch.device("cpu"))
    for kernel in (ground_touch._geoms_touch_ground, height_scan._scan_heights):
        assert kernel.module.name in loaded


def test_the_simulation_compiles_its_kernels_once():
    from leggedrl.runtime.build import make_env

    env = make_env(compose_cfg("device=cpu", "num_envs=2"), torch.device("cpu")).base_env
    assert env.sim.compile_stats["modules"] > 10  # the env has compiled them while it was built
    with pytest.raises(RuntimeError, match="compiled once, before the first step"):
        env.sim.compile_kernels()


def test_a_module_that_fails_to_load_leaves_the_kernels_to_compile_on_first_use(caplog, monkeypatch):
    out, launch = wp.zeros(4, dtype=float, device="cpu"), wp.launch

    def failing(self, *args, **kwargs):
        raise RuntimeError("compiler gone")

    monkeypatch.setattr(type(_fill_ones.module), "load", failing)
    with caplog.at_level(logging.WARNING):
        stats = pc.precompile([lambda: wp.launch(_fill_ones, dim=4, inputs=[out], device="cpu")], "cpu", max_workers=2)
    assert stats == {"modules": 0, "seconds": 0.0, "listing_seconds": 0.0, "slowest": [], "optimization_levels": {}}
    assert "compiler gone" in caplog.text and "compile on first use" in caplog.text
    assert wp.launch is launch and np.all(out.numpy() == 0.0)


def test_an_empty_launch_is_not_listed_as_warp_would_not_load_its_module():
    out = wp.zeros(4, dtype=float, device="cpu")
    empty = [
        lambda: wp.launch(_fill_ones, dim=0, inputs=[out], device="cpu"),
        lambda: wp.launch(_fill_ones, (0, 4), [out]),
    ]
    assert pc.precompile(empty, "cpu")["modules"] == 0
    assert pc.precompile([*empty, lambda: wp.launch(_fill_ones, 4, [out])], "cpu")["modules"] == 1


def test_the_report_times_the_listing_and_the_loading():
    out = wp.zeros(4, dtype=float, device="cpu")
    stats = pc.precompile([lambda: wp.launch(_fill_ones, dim=4, inputs=[out], device="cpu")], "cpu", max_workers=0)
    assert 0.0 <= stats["listing_seconds"] <= stats["seconds"]
    # the one module loaded is the slowest, timed within the whole
    ((seconds, name),) = stats["slowest"]
    assert name == _fill_ones.module.name and 0.0 <= seconds <= stats["seconds"]


def test_a_function_that_cannot_be_listed_leaves_warp_as_it_was(caplog):
    launch = wp.launch

    def broken():
        raise RuntimeError("not listable")

    with caplog.at_level(logging.WARNING):
        stats = pc.precompile([broken], "cpu")
    assert stats == {"modules": 0, "seconds": 0.0, "listing_seconds": 0.0, "slowest": [], "optimization_levels": {}}
    assert "compile on first use" in caplog.text and wp.launch is launch


def test_the_simulation_lists_its_step_and_reset_and_the_dry_run_leaves_its_state():
    from leggedrl.runtime.build import make_env

    env = make_env(compose_cfg("device=cpu", "num_envs=2"), torch.device("cpu")).base_env
    env.reset()
    qpos = env.sim.qpos.clone()
    before = pc.TOTALS["modules"]
    stats = pc.precompile([env.sim._substeps, env.sim._masked_reset], "cpu")
    assert env.sim.compile_stats["modules"] > 10  # MJWarp's step and reset: dozens of modules
    assert stats["modules"] >= env.sim.compile_stats["modules"] and pc.TOTALS["modules"] == before + stats["modules"]
    torch.testing.assert_close(env.sim.qpos, qpos)  # nothing ran


def test_the_sort_and_sweep_broadphases_are_chosen_and_collide_like_all_pairs():
    import mujoco_warp as mjw

    from leggedrl.runtime.build import make_env

    qpos = {}
    for broadphase in ("nxn", "sap_tile", "sap_segmented"):
        cfg = compose_cfg("device=cpu", "num_envs=2", *TINY_ROUGH, f"env.physics.broadphase={broadphase}")
        env = make_env(cfg, torch.device("cpu"), noise=False, seed=0).base_env
        env.reset()
        for _ in range(10):
            env.sim.ctrl.copy_(env.default_joint_pos)
            env.sim.step()
        qpos[broadphase] = env.sim.qpos.clone()
    assert env.sim.model.opt.broadphase == mjw.BroadphaseType.SAP_SEGMENTED
    for broadphase in ("sap_tile", "sap_segmented"):
        torch.testing.assert_close(qpos[broadphase], qpos["nxn"], atol=1e-4, rtol=0, msg=broadphase)


def test_the_cuda_output_reaches_warp():
    """`env.physics.cuda_output` sets what Warp compiles CUDA kernels to (the CPU compiles as always); an unknown
    one is refused at compose time (tests/runtime/test_config.py)."""
    from leggedrl.runtime.build import make_env

    saved = wp.config.cuda_output
    try:
        make_env(compose_cfg("device=cpu", "num_envs=1", "env.physics.cuda_output=cubin"), torch.device("cpu"))
        assert wp.config.cuda_output == "cubin"
        make_env(compose_cfg("device=cpu", "num_envs=1"), torch.device("cpu"))
        assert wp.config.cuda_output is None  # auto: Warp chooses by driver and toolkit
    finally:
        wp.config.cuda_output = saved


@wp.func
def _long_polynomial(x: float):
    # a callee's source counts toward its caller's module: this one makes `_big`'s module the larger
    y = x * x + 2.0 * x + 1.0
    y = y * y + 3.0 * y + 2.0
    y = y * y + 4.0 * y + 3.0
    y = y * y + 5.0 * y + 4.0
    return y


@wp.kernel(module="unique")
def _small(out: wp.array(dtype=float)):
    out[wp.tid()] = 1.0


@wp.kernel(module="unique")
def _big(out: wp.array(dtype=float)):
    out[wp.tid()] = _long_polynomial(float(wp.tid()))


def test_the_pool_starts_the_largest_modules_first_and_keeps_the_name_order_where_it_cannot_size_them():
    """On a cold cache the pool ends with its last long compile: the modules with the most source (kernels and
    their callees) go first. Objects Warp's hashing cannot size keep their order."""
    pairs = [(_small.module, 256), (_big.module, 256)]
    assert pc.source_size(_big.module, 256) > pc.source_size(_small.module, 256) > 0
    assert pc.largest_first(pairs) == pairs[::-1]

    class NotAModule:
        name = "not a module"

    odd = [(NotAModule(), 256), (_small.module, 256)]
    assert pc.largest_first(odd) == odd


@wp.kernel(module="unique")
def _opt_level_probe(out: wp.array(dtype=float)):
    out[wp.tid()] = 2.0


@wp.kernel(module="unique")
def _opt_level_loaded_before(out: wp.array(dtype=float)):
    out[wp.tid()] = 3.0


def test_a_compiler_level_reaches_the_modules_whose_names_match_hashed_or_not(caplog):
    """`env.physics.hfield_ccd_optimization_level` sets Warp's module option of the matching modules and has them
    hashed anew: Warp hashes a `module="unique"` kernel's module when it is defined (MJWarp's CCD kernels are such),
    and compiles with the options of the module's hash; a module loaded before keeps its level."""
    out = wp.zeros(4, dtype=float, device="cpu")
    wp.launch(_opt_level_loaded_before, dim=4, inputs=[out], device="cpu")  # loaded, so hashed, at Warp's level
    _opt_level_probe.module.get_module_hash()  # hashed, not loaded: as a unique module is from its definition on
    launches = [lambda k=k: wp.launch(k, dim=4, inputs=[out], device="cpu") for k in (_opt_level_probe, _fill_ones)]
    launches.append(lambda: wp.launch(_opt_level_loaded_before, dim=4, inputs=[out], device="cpu"))
    with caplog.at_level(logging.INFO, logger=pc.__name__):
        stats = pc.precompile(launches, "cpu", max_workers=2, optimization_levels={"_opt_level_": 1})
    assert stats["optimization_levels"] == {_opt_level_probe.module.name: 1}
    assert _opt_level_probe.module.options["optimization_level"] == 1
    # set before the pool hashed it: Warp compiles with the options of a module's first hash
    assert all(o["optimization_level"] == 1 for o in _opt_level_probe.module.resolved_options.values())
    assert _fill_ones.module.options["optimization_level"] is None  # not matched: Warp's level
    assert _opt_level_loaded_before.module.options["optimization_level"] is None
    assert f"{_opt_level_loaded_before.module.name} was loaded before" in caplog.text
    wp.launch(_opt_level_probe, dim=4, inputs=[out], device="cpu")
    assert np.all(out.numpy() == 2.0)


# In a process of its own: this one's tests have loaded MJWarp's CCD modules, and a loaded module keeps its level
_CCD_LEVEL_CHILD = """
import json, sys
import torch
from hydra import compose, initialize_config_dir
import leggedrl.runtime.config  # registers the schema
from leggedrl.envs import hfield_contacts, precompile as pc
from leggedrl.runtime.build import make_env

hfield_contacts.configure("drop")
real, calls = pc.set_optimization_levels, []

def record(modules, levels):  # the rest as without the option: no recompile of the CCD modules on this CPU
    modules = list(modules)
    saved = {m: m.options.get("optimization_level") for m in modules}
    hashed = [m.name for m in modules if m.hashers]
    chosen = real(modules, levels)
    calls.append(dict(levels=dict(levels), names=[m.name for m in modules], hashed=hashed, chosen=chosen,
                      rehashed=[m.name for m in modules if m.name in chosen and not m.hashers]))
    for module, level in saved.items():  # back to Warp's level: the pool then loads the build it has
        if module.options.get("optimization_level") != level:
            module.options["optimization_level"] = level
            module.mark_modified()
    return {}

pc.set_optimization_levels = record
with initialize_config_dir(config_dir=sys.argv[1], version_base="1.3"):
    cfg = compose("train", overrides=sys.argv[2:])
make_env(cfg, torch.device("cpu"))
print("CALL", json.dumps(calls[0]))
"""


def test_the_heightfield_ccd_level_is_checked_and_reaches_mjwarps_ccd_modules():
    """The option's pattern matches the heightfield CCD modules a rough env compiles (MJWarp's names), every one of
    them takes the level although Warp hashed it when MJWarp defined its kernel (until 2026-12-25 none did: the
    H100's -O2 cold start compiled them at -O3), and only an optimization level 0-3 (or null) is taken."""
    import json
    import subprocess
    import sys

    from conftest import CONF, TEST_BUFFERS, subprocess_env

    assert pc.optimization_levels_of(None) == {}
    with pytest.raises(ValueError, match=r"hfield_ccd_optimization_level=5 is not one of \[None, 0, 1, 2, 3\]"):
        pc.optimization_levels_of(5)
    overrides = [*TEST_BUFFERS, "device=cpu", "num_envs=2", *TINY_ROUGH, "env.physics.hfield_ccd_optimization_level=2"]
    done = subprocess.run(
        [sys.executable, "-c", _CCD_LEVEL_CHILD, CONF, *overrides],
        capture_output=True, text=True, env=subprocess_env(), timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    call = json.loads(next(line for line in done.stdout.splitlines() if line.startswith("CALL "))[5:])
    assert call["levels"] == {pc.HFIELD_CCD_MODULES: 2}
    ccd = [name for name in call["names"] if re.search(pc.HFIELD_CCD_MODULES, name)]
    assert ccd and all("hfield" in name for name in ccd)
    assert set(ccd) <= set(call["hashed"])  # MJWarp's case: hashed before the pool, by Warp, to name the module
    assert call["chosen"] == dict.fromkeys(ccd, 2)
    assert sorted(call["rehashed"]) == sorted(ccd)
