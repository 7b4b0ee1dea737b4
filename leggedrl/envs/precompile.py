"""Compile MuJoCo Warp's kernels in parallel before the first step.

Warp compiles a kernel the first time it is launched, so the first `mjw.step` compiles a few hundred
kernels one after another (a minute and more on a cold cache; heightfield collisions add as much again).
MJWarp puts most kernels in modules of their own, so they can be compiled side by side: `precompile`
runs the given functions once with every launch recorded instead of executed, then loads the recorded
modules, every (module, block size) pair in one pool of threads (what `wp.force_load` does for one block
size). A launch of size zero is not recorded: Warp would not load its module either. The dry run executes
no kernel, but Warp's memsets and copies (`array.zero_`, `wp.copy`) do run: call it on a fresh simulation,
before its first step. A kernel it missed (a branch not taken on the host) is simply compiled on first
use, as without it, and so is everything where the listing or the loading fails (a warning says so).
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import time
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import ThreadPoolExecutor

import warp as wp
from warp._src.context import _normalize_launch_dim, _resolve_launch_block_dim

log = logging.getLogger(__name__)

# what every `precompile` call of this process loaded, for the start-up report of a run; "slowest": the
# modules that took longest, as (seconds, name): on a cold cache the longest one bounds the whole pool
TOTALS = {"modules": 0, "seconds": 0.0, "listing_seconds": 0.0, "slowest": []}
SLOWEST_KEPT = 3
# MJWarp's heightfield collision modules (one per geom type against the heightfield, built by
# collision_convex.ccd_hfield_kernel_builder): the longest compiles of a rough cold start, 21-58 s each on NVRTC
HFIELD_CCD_MODULES = r"ccd_hfield_kernel"
OPTIMIZATION_LEVELS = (0, 1, 2, 3)


def optimization_levels_of(hfield_ccd_level: int | None) -> dict[str, int]:
    """{module-name pattern: compiler optimization level} for `precompile` from
    `env.physics.hfield_ccd_optimization_level` (None: none, every module at Warp's level)."""
    if hfield_ccd_level is None:
        return {}
    if hfield_ccd_level not in OPTIMIZATION_LEVELS:
        choices = [None, *OPTIMIZATION_LEVELS]
        raise ValueError(f"env.physics.hfield_ccd_optimization_level={hfield_ccd_level!r} is not one of {choices}")
    return {HFIELD_CCD_MODULES: int(hfield_ccd_level)}


def set_optimization_levels(modules, levels: Mapping[str, int]) -> dict[str, int]:
    """Give each module whose name matches a pattern of `levels` that compiler optimization level (Warp's module option,
    part of the module's hash: the kernel cache keeps both builds apart); returns {module name: level} of those set.

    A module that is only hashed gets the level and is hashed anew (`mark_modified`): Warp hashes a `module="unique"`
    kernel's module when the kernel is defined, to name it, and MJWarp's heightfield CCD kernels are such, so before
    this they all kept Warp's level (2026-12-25, H100). A module loaded already keeps the level it was built with: it
    is logged and left out of the result."""
    chosen = {}
    for module in modules:
        level = next((lv for pattern, lv in levels.items() if re.search(pattern, module.name)), None)
        if level is None:
            continue
        if module.options.get("optimization_level") != level:
            if getattr(module, "execs", None):
                log.info("%s was loaded before: it keeps its compiler level, not %d", module.name, level)
                continue
            module.options["optimization_level"] = level
            module.mark_modified()  # the hash it was named with held the old level: the next load hashes the new one
        chosen[module.name] = level
    return chosen


@contextlib.contextmanager
def _recorded_launches(device: wp.context.Device) -> Iterator[dict[int, set]]:
    """Replace Warp's launch functions by recorders: {block_dim: {module, ...}} of what would have run."""
    modules: dict[int, set] = {}
    saved = {name: getattr(wp, name) for name in ("launch", "launch_tiled", "capture_while", "capture_if")}

    def launch(kernel, *args, block_dim=None, **kwargs):
        dim = kwargs.get("dim", args[0] if args else None)
        if dim is not None and _normalize_launch_dim(dim)[1] == 0:
            return  # Warp skips an empty launch without loading its module
        if kernel.is_generic:
            # Warp adds a generic kernel's overload for these argument types at launch; added only after the
            # module's load, it would change the module and compile it all again on first use
            inputs = kwargs.get("inputs", args[1] if len(args) > 1 else [])
            outputs = kwargs.get("outputs", args[2] if len(args) > 2 else [])
            kernel.add_overload(kernel.infer_argument_types([*inputs, *outputs]))
        modules.setdefault(_resolve_launch_block_dim(device, block_dim), set()).add(kernel.module)

    def launch_tiled(kernel, *args, block_dim=None, **kwargs):
        launch(kernel, *args, block_dim=block_dim, **kwargs)  # the grid's size decides as for a launch

    def capture_while(condition, while_body, stream=None, **kwargs):
        while_body(**kwargs)  # once: the body's launches are all the loop can add

    def capture_if(condition, on_true=None, on_false=None, stream=None, **kwargs):
        for branch in (on_true, on_false):
            if callable(branch):
                branch(**kwargs)

    for name, fn in (("launch", launch), ("launch_tiled", launch_tiled), ("capture_while", capture_while)):
        setattr(wp, name, fn)
    wp.capture_if = capture_if
    try:
        yield modules
    finally:
        for name, fn in saved.items():
            setattr(wp, name, fn)


def precompile(
    functions: list[Callable[[], None]],
    device: str,
    max_workers: int | None = None,
    optimization_levels: Mapping[str, int] | None = None,
) -> dict:
    """Compile (or load from Warp's kernel cache) every module `functions` launch, in parallel.

    Returns {"modules": how many (module, block size) pairs, "seconds": wall time of the listing and the
    loading (the listing compiles what `wp.get_suggested_block_size` asks for on CUDA, one at a time),
    "listing_seconds": of the listing alone, "slowest": the longest loads as (seconds, module name),
    "optimization_levels": {module name: level} set by `optimization_levels`}.
    `max_workers`: None for the number of CPU cores this process may use, 0 for one after another.
    `optimization_levels`: {module-name pattern: compiler level} for the listed modules whose names match (a module
    the listing misses compiles on first use at Warp's level).
    """
    workers = len(os.sched_getaffinity(0)) if max_workers is None else int(max_workers)
    if workers < 0:
        raise ValueError(f"compile workers must be >= 0 (0: serial, None: every core), got {max_workers}")
    start = time.perf_counter()
    with wp.ScopedDevice(device):
        dev = wp.get_device()
        try:
            with _recorded_launches(dev) as recorded:
                for fn in functions:
                    fn()
            listed = time.perf_counter()
            pairs = sorted(((m, b) for b, ms in recorded.items() for m in ms), key=lambda p: (p[0].name, p[1]))
            # before anything hashes the modules (the order below does): Warp keeps the options a module is first
            # hashed with, and compiles with those
            levels = optimization_levels or {}
            chosen = set_optimization_levels(dict.fromkeys(m for m, _ in pairs), levels) if levels else {}
            pairs = largest_first(pairs)
            if workers <= 1:
                durations = [_timed_load(module, dev, block_dim) for module, block_dim in pairs]
            else:
                with ThreadPoolExecutor(max_workers=workers) as pool:
                    durations = [f.result() for f in [pool.submit(_timed_load, m, dev, b) for m, b in pairs]]
        except Exception as err:  # only speed is at stake: the kernels then compile on first use, as without this
            log.warning(
                "the kernels could not be compiled ahead of the first step (%r): they compile on first use", err
            )
            return {"modules": 0, "seconds": 0.0, "listing_seconds": 0.0, "slowest": [], "optimization_levels": {}}
    seconds = time.perf_counter() - start
    slowest = sorted(zip(durations, (m.name for m, _ in pairs)), reverse=True)[:SLOWEST_KEPT]
    stats = {
        "modules": len(pairs),
        "seconds": seconds,
        "listing_seconds": listed - start,
        "slowest": slowest,
        "optimization_levels": chosen,
    }
    TOTALS["modules"] += stats["modules"]
    TOTALS["seconds"] += seconds
    TOTALS["listing_seconds"] += stats["listing_seconds"]
    TOTALS["slowest"] = sorted(TOTALS["slowest"] + slowest, reverse=True)[:SLOWEST_KEPT]
    return stats


def source_size(module, block_dim: int) -> int:
    """Characters of Python source in a module's kernels and every function they call: what its compile grows
    with (rank correlation 0.88 with the compile time over the rough env's modules, Warp's CPU backend)."""
    module.get_module_hash(block_dim)  # hashes the kernels and their callees (cached: the load reuses it)
    hasher = module.hashers[block_dim]
    functions = [f.adj for f in hasher.function_hashes if getattr(f, "adj", None) is not None]
    kernels = [k.adj for k in hasher.unique_kernels.values()]
    return sum(len(adj.source or "") for adj in functions + kernels)


def largest_first(pairs: list) -> list:
    """(module, block size) pairs ordered by source size, largest first: on a cold cache the pool ends with its
    last long compile, so the long ones start at once (by name, MJWarp's heightfield CCD modules, the longest,
    started a quarter into the pool). Unchanged where Warp's hashing internals differ (only speed is at stake)."""
    try:
        sizes = [source_size(module, block_dim) for module, block_dim in pairs]
    except (AttributeError, KeyError, TypeError) as err:
        log.debug("compile order by name (source sizes unavailable: %r)", err)
        return pairs
    return [pair for _, pair in sorted(zip(sizes, pairs), key=lambda item: -item[0])]


def _timed_load(module, device: wp.context.Device, block_dim: int) -> float:
    """Load (compile, or read from the cache) one module; its wall time, its compile's on a cold cache."""
    start = time.perf_counter()
    module.load(device, block_dim=block_dim)
    return time.perf_counter() - start
