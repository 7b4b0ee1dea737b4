"""Throughput of each layer of the stack, against raw MuJoCo Warp of the same model.

    python benchmarks/throughput.py --num-envs 1024 4096 8192 [robot=a1 terrain=flat ...]

For each num_envs it prints (policy steps/s = env transitions per second, decimation substeps each):
  raw       MJWarp alone: `decimation` graph-captured substeps, nothing else (the ceiling)
  env       LeggedEnv.step_and_maybe_reset with zero actions (obs, rewards, resets, transforms)
  collect   the collector with the policy (what training collects)
  update    one PPO update of num_envs x 24 samples (5 epochs x 4 minibatches), in ms
  train     end-to-end training iterations (collect + GAE + update), steps/s
Each rate also as a ratio to raw. Benchmarks print figures; they never assert.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir

from leggedrl.collectors import GraphedCollector
from leggedrl.runtime.build import make_collector, make_env, make_training_graph
from leggedrl.runtime.utils import resolve_device, seconds_per_call, seed_everything, synchronize

CONF = str(Path(__file__).resolve().parents[1] / "conf")


class ZeroPolicy(torch.nn.Module):
    """Zero joint offsets (the default pose): the env's cost without the policy's."""

    def __init__(self, num_joints: int):
        super().__init__()
        self.num_joints = num_joints

    def forward(self, td):
        td["action"] = torch.zeros(*td.batch_size, self.num_joints, device=td.device)
        return td


def bench(cfg, num_envs: int, device, steps: int, iterations: int) -> dict[str, float]:
    env = make_env(cfg, device, num_envs=num_envs)
    base = env.base_env
    n = num_envs
    row: dict[str, float] = {"num_envs": n}

    # raw physics: the env's own Simulation, substeps only
    base.reset()
    raw_s = seconds_per_call(base.sim.step, steps, device)
    row["raw"] = n / raw_s
    row["raw_physics_steps_per_s"] = n * base.decimation / raw_s

    # env step with zero actions
    td = env.reset()
    zero = torch.zeros(n, base.num_joints, device=device)

    def env_step():
        nonlocal td
        td["action"] = zero
        _, td = env.step_and_maybe_reset(td)

    row["env"] = n / seconds_per_call(env_step, steps, device)

    # the env step as the graphed collector runs it (zero actions, CUDA graph on CUDA): the physics'
    # share of a step once the CPU no longer issues each kernel
    T = int(cfg.num_steps_per_env)
    zero_rollout = GraphedCollector(
        env, ZeroPolicy(base.num_joints), frames_per_batch=n * T, cuda_graph=bool(cfg.sync_free_reset)
    )
    row["env_graph"] = n * T / seconds_per_call(zero_rollout.rollout, max(2, steps // T), device)
    zero_rollout.shutdown()

    graph = make_training_graph(cfg, env, device)
    collector = make_collector(cfg, env, graph.actor, device)
    batches = iter(collector)
    collect_s = seconds_per_call(lambda: next(batches), max(2, steps // T), device)
    row["collect"] = n * T / collect_s

    batch = next(batches)
    graph.value_estimator(batch)
    flat = batch.reshape(-1).clone()
    update_s = seconds_per_call(lambda: graph.update(flat), 3, device)
    row["update_ms"] = update_s * 1e3

    def iteration():
        b = next(batches)
        graph.value_estimator(b)
        graph.update(b.reshape(-1))

    row["train"] = n * T / seconds_per_call(iteration, iterations, device)
    if device.type == "cuda":
        row["gpu_mem_gib"] = torch.cuda.max_memory_allocated(device) / 2**30
    collector.shutdown()
    for k in ("env", "env_graph", "collect", "train"):
        row[f"{k}/raw"] = row[k] / row["raw"]
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    # str, then split below: `--num-envs 4096 terrain=flat` must not read the override as a num_envs
    parser.add_argument("--num-envs", nargs="+", default=["1024", "4096", "8192"])
    parser.add_argument("--steps", type=int, default=200, help="timed env steps per measurement")
    parser.add_argument("--iterations", type=int, default=3, help="timed training iterations")
    parser.add_argument(
        "--variant",
        action="append",
        default=[],
        metavar="NAME=OVERRIDES",
        help="a named set of extra overrides, e.g. --variant 'eager=cuda_graphs=false sync_free_reset=false'; "
        "repeatable; the default config is always measured first as 'default'",
    )
    parser.add_argument("--json", type=str, default=None, help="also write the rows to this file")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides for every variant, e.g. robot=a1 terrain=flat")
    args = parser.parse_args()
    args.overrides += [v for v in args.num_envs if not v.isdigit()]
    args.num_envs = [int(v) for v in args.num_envs if v.isdigit()]
    if not args.num_envs:
        parser.error("--num-envs needs at least one number")
    variants = {"default": []}
    for spec in args.variant:
        name, _, extra = spec.partition("=")
        variants[name] = extra.split()
    cfgs = {}
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        for name, extra in variants.items():
            cfgs[name] = compose("train", overrides=[*args.overrides, *extra])
    # MJWarp's kernels are generated once per process (leggedrl/envs/hfield_contacts.py), and a Warp module keeps
    # the compiler level it was first hashed with (leggedrl/envs/precompile.py): a mixed table would time one twice
    for key in ("hfield_side_contacts", "hfield_ccd_optimization_level"):
        modes = {name: str(c.env.physics.get(key)) for name, c in cfgs.items()}
        if len(set(modes.values())) > 1:
            parser.error(
                f"the variants ask for different env.physics.{key} ({modes}), which one process cannot run: "
                f"measure each in a command of its own (env.physics.{key}=... among the overrides)"
            )
    cfg = cfgs["default"]
    device = resolve_device(cfg.device)
    seed_everything(int(cfg.seed))
    card = torch.cuda.get_device_name(device) if device.type == "cuda" else "cpu"
    print(
        f"# device: {card}; robot={cfg.robot.name} terrain={cfg.terrain.name} "
        f"decimation={cfg.env.decimation} dt={cfg.env.physics.dt}; variants: "
        + "; ".join(f"{k}: {' '.join(v) or '(defaults)'}" for k, v in variants.items())
    )
    # Compile every kernel once (MJWarp JIT: tens of seconds on a cold cache) so that it is reported
    # as the cold-start cost and not hidden in the first row.
    t = time.perf_counter()
    warm = make_env(cfg, device, num_envs=16)
    td = warm.reset()
    for _ in range(3):
        td["action"] = torch.zeros(16, warm.base_env.num_joints, device=device)
        _, td = warm.step_and_maybe_reset(td)
    synchronize(device)
    print(f"# build + kernel compile + 3 steps: {time.perf_counter() - t:.1f} s", flush=True)
    del warm, td
    rows = []
    for n in args.num_envs:
        for name, vcfg in cfgs.items():
            r = {"variant": name, **bench(vcfg, n, device, args.steps, args.iterations)}
            rows.append(r)
            print(
                f"{name} num_envs={n}: raw {r['raw']:,.0f}  env {r['env']:,.0f} ({r['env/raw']:.2f})  "
                f"env in graph {r['env_graph']:,.0f} ({r['env_graph/raw']:.2f})  "
                f"collect {r['collect']:,.0f} ({r['collect/raw']:.2f})  update {r['update_ms']:.1f} ms  "
                f"train {r['train']:,.0f} ({r['train/raw']:.2f})",
                flush=True,
            )
            torch.cuda.empty_cache() if device.type == "cuda" else None
    header = (
        "| variant | num_envs | raw MJWarp steps/s | env step (÷raw) | env step in graph (÷raw) "
        "| collect steps/s (÷raw) | PPO update ms | train steps/s (÷raw) |"
    )
    print("\n" + header + "\n|" + "---|" * 8)
    for r in rows:
        print(
            f"| {r['variant']} | {r['num_envs']} | {r['raw']:,.0f} | {r['env']:,.0f} ({r['env/raw']:.2f}) | "
            f"{r['env_graph']:,.0f} ({r['env_graph/raw']:.2f}) | "
            f"{r['collect']:,.0f} ({r['collect/raw']:.2f}) | {r['update_ms']:.1f} | "
            f"{r['train']:,.0f} ({r['train/raw']:.2f}) |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps({"device": card, "rows": rows}, indent=1))


if __name__ == "__main__":
    os.environ.setdefault("WANDB_MODE", "disabled")
    main()
