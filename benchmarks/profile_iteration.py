"""Where the time of one training iteration goes: torch.profiler over a rollout and a PPO update.

    python benchmarks/profile_iteration.py [--num-envs 4096] [robot=a1 terrain=flat ...]

For raw MJWarp (the rollout's `num_steps_per_env` x `decimation` substeps and nothing else, one graph launch per
env step: the ceiling of the rollout's busy fraction), the rollout (one collector batch) and the update (epochs x
minibatches) separately it prints the wall time, the GPU busy time (sum of kernel times; Warp's graph launches
show as one entry), the ratio of the two (below 1: the GPU waits for Python, or idles between the kernels of a
graph), the number of device work items (kernels, copies, memsets; per env step for the rollout) with the mean
idle time per item, and the top operators by self CPU and by self device time. On terrain with heightfields it also
prints the device time of MJWarp's heightfield collision kernels by the geom type each collides with the terrain
(their profiler names carry only a hash). A script that prints figures; it asserts nothing.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import time
from pathlib import Path

import mujoco
import torch
import warp as wp
from hydra import compose, initialize_config_dir
from torch.profiler import ProfilerActivity, profile

from leggedrl.runtime.build import make_collector, make_env, make_training_graph
from leggedrl.runtime.utils import resolve_device, seed_everything, synchronize

CONF = str(Path(__file__).resolve().parents[1] / "conf")


def profiled(name: str, fn, device, rows: int, steps: int = 0):
    """`steps`: the env steps inside `fn`, to report its device work per step. Returns the profiler's events."""
    activities = [ProfilerActivity.CPU] + ([ProfilerActivity.CUDA] if device.type == "cuda" else [])
    synchronize(device)
    with profile(activities=activities) as prof:
        t = time.perf_counter()
        fn()
        synchronize(device)
        wall = time.perf_counter() - t
    events = prof.key_averages()
    device_us = sum(e.self_device_time_total for e in events) if device.type == "cuda" else 0.0
    print(
        f"\n## {name}: wall {wall * 1e3:.1f} ms (under the profiler), device busy {device_us / 1e3:.1f} ms "
        f"({device_us / 1e6 / wall:.0%} of wall)"
    )
    # kernels, copies and memsets, also those inside a replayed CUDA graph: where one graph launch leaves the
    # device idle, the idle time is the gaps between these
    items = sum(e.count for e in events if e.self_device_time_total > 0)
    if items:
        per_step = f", {items / steps:,.0f} per env step" if steps else ""
        idle_us = max(wall * 1e6 - device_us, 0.0)
        print(f"device work items: {items:,}{per_step}; idle {idle_us / items:.2f} us per item on average")
    print(events.table(sort_by="self_cpu_time_total", row_limit=rows, max_name_column_width=60))
    if device.type == "cuda":
        print(events.table(sort_by="self_device_time_total", row_limit=rows, max_name_column_width=60))
    return events


class HeightfieldKernels:
    """While active, records which geom type each of MJWarp's heightfield collision kernels collides with the terrain.

    MJWarp builds one such kernel per (heightfield, geom type) pair, and the profiler names them by a hash only
    (`ccd_hfield_kernel_builder__locals__ccd_hfield_kernel_<hash>`); the geom types are the builder's arguments,
    which the kernel's function keeps as closure constants. `by_type(events)` then sums each kernel's device time.
    """

    MARK = "ccd_hfield_kernel"

    def __init__(self, timed: bool = False):
        self.kernels: dict[str, object] = {}  # geom type -> kernel
        # timed (the CPU, where the profiler does not see Warp's kernels): each launch waited for and timed,
        # seconds by geom type, every other kernel under "other"
        self.timed = timed
        self.seconds: dict[str, float] = {}

    def __enter__(self):
        self._launch = wp.launch

        def launch(kernel, *args, **kwargs):
            kind = self.geom_type(kernel) if self.MARK in getattr(kernel, "key", "") else None
            if kind is not None:
                self.kernels.setdefault(kind, kernel)
            if not self.timed:
                return self._launch(kernel, *args, **kwargs)
            start = time.perf_counter()
            out = self._launch(kernel, *args, **kwargs)
            wp.synchronize()
            self.seconds[kind or "other"] = self.seconds.get(kind or "other", 0.0) + time.perf_counter() - start
            return out

        wp.launch = launch
        return self

    def __exit__(self, *exc):
        wp.launch = self._launch

    @staticmethod
    def geom_type(kernel) -> str | None:
        """The non-heightfield geom type of the kernel's pair (`sphere`, `capsule`, `box`, ...), None if unknown."""
        func = getattr(kernel, "func", None)
        if func is None or func.__closure__ is None:
            return None
        constants = dict(zip(func.__code__.co_freevars, (c.cell_contents for c in func.__closure__)))
        types = [constants.get(k) for k in ("geomtype1", "geomtype2")]
        if any(not isinstance(t, int) for t in types):
            return None
        other = [t for t in types if t != mujoco.mjtGeom.mjGEOM_HFIELD]
        return mujoco.mjtGeom(other[0]).name.removeprefix("mjGEOM_").lower() if other else "hfield"

    def by_type(self, events) -> dict[str, float]:
        """Device time [ms] of each recorded kernel in `events` (a profiler's key_averages), by geom type."""
        out = {}
        for kind, kernel in sorted(self.kernels.items()):
            name = kernel.get_mangled_name()  # the profiler's kernel name starts with it
            out[kind] = sum(e.self_device_time_total for e in events if e.key.startswith(name)) / 1e3
        return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-envs", type=int, default=4096)
    parser.add_argument("--warmup", type=int, default=3, help="training iterations before profiling")
    parser.add_argument("--rows", type=int, default=20)
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. robot=a1 terrain=flat")
    args = parser.parse_args()
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("train", overrides=[f"num_envs={args.num_envs}", *args.overrides])
    device = resolve_device(cfg.device)
    seed_everything(int(cfg.seed))
    env = make_env(cfg, device)
    graph = make_training_graph(cfg, env, device)
    collector = make_collector(cfg, env, graph.actor, device)
    batches = iter(collector)
    heightfield = HeightfieldKernels()
    for i in range(args.warmup):  # compile kernels, capture graphs, warm the allocator
        with heightfield if i == 0 else contextlib.nullcontext():  # the first rollout launches from Python
            batch = next(batches)
        graph.value_estimator(batch)
        graph.update(batch.reshape(-1))
    synchronize(device)
    print(
        f"# {torch.cuda.get_device_name(device) if device.type == 'cuda' else 'cpu'}; "
        f"robot={cfg.robot.name} terrain={cfg.terrain.name} num_envs={args.num_envs}"
    )

    holder = {}
    steps = int(cfg.num_steps_per_env)
    sim = env.base_env.sim

    def raw_physics():  # the rollout's substeps alone: the busy fraction MJWarp's own kernel sequence reaches
        for _ in range(steps):
            sim.step()

    for name, fn in (
        ("raw MJWarp (the rollout's substeps alone)", raw_physics),
        ("rollout (collector batch)", lambda: holder.update(batch=next(batches))),
    ):
        events = profiled(name, fn, device, args.rows, steps)
        if heightfield.kernels and device.type == "cuda":
            times = heightfield.by_type(events)
            print("heightfield collision by geom type: " + ", ".join(f"{k} {v:.1f} ms" for k, v in times.items()))
    if heightfield.kernels and device.type == "cpu":  # the profiler does not see Warp's CPU kernels: time them
        with HeightfieldKernels(timed=True) as timed:
            raw_physics()
        total = sum(timed.seconds.values())
        print(
            "\nWarp kernel time of the rollout's substeps by heightfield geom type (CPU, each launch timed): "
            + ", ".join(f"{k} {v / total:.1%}" for k, v in sorted(timed.seconds.items(), key=lambda kv: -kv[1]))
        )
    profiled("GAE", lambda: graph.value_estimator(holder["batch"]), device, args.rows)
    flat = holder["batch"].reshape(-1)
    profiled("PPO update", lambda: graph.update(flat), device, args.rows)
    collector.shutdown()


if __name__ == "__main__":
    os.environ.setdefault("WANDB_MODE", "disabled")
    main()
