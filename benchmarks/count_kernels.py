"""How many kernels one rollout step issues: torch operators and MuJoCo Warp launches, on any device.

    python benchmarks/count_kernels.py [--num-envs 4] [--steps 24] [--update] [robot=a1 terrain=flat ...]

Inside the CUDA-graph rollout the device idles a moment between any two kernels, so the number of kernels
per step bounds how close the step can come to raw MJWarp (docs/benchmarks.md). This runs one collector
rollout eagerly (the code path the graph records; on the CPU too) and prints, per env step:
  - Warp kernels launched, and the `wp.launch` calls of size zero, which launch nothing (e.g. the tendon
    kernels of a model without tendons);
  - torch operators that do work (views and other aliasing operators excluded), by operator and by the
    innermost leggedrl function that issued them.
Counts, not times: it prints figures and asserts nothing. It refuses `env.compile_post_physics=true`: under
the counting mode torch.compile's code runs as eager operators (with it the count is the eager one),
so the fused kernels are only seen on a GPU, by `benchmarks/profile_iteration.py`'s device work items.
With `--update` it counts the PPO update instead: the torch operators of one minibatch step (loss, KL and
learning rate, backward, clipping, Adam), the work a graphed update replays 20 times per iteration (eager
operators again: it refuses `algo.update.compile_loss`).
"""

from __future__ import annotations

import argparse
import collections
import os
import traceback
from pathlib import Path

import numpy as np
import torch
import warp as wp
from hydra import compose, initialize_config_dir
from torch.utils._python_dispatch import TorchDispatchMode

from leggedrl.recurrent import ppo_batch
from leggedrl.runtime.build import make_collector, make_env, make_training_graph
from leggedrl.runtime.utils import resolve_device, seed_everything

CONF = str(Path(__file__).resolve().parents[1] / "conf")
PACKAGE = str(Path(__file__).resolve().parents[1] / "leggedrl")


class OperatorCounter(TorchDispatchMode):
    """Counts the torch operators that reach a kernel: by name, and by the leggedrl function that called them."""

    def __init__(self):
        super().__init__()
        self.by_name = collections.Counter()
        self.by_caller = collections.Counter()

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        if not func.is_view and func.overloadpacket not in _METADATA:
            self.by_name[func.overloadpacket.__name__] += 1
            self.by_caller[_innermost_caller()] += 1
        return func(*args, **(kwargs or {}))


_METADATA = {torch.ops.aten.sym_size, torch.ops.aten.sym_stride, torch.ops.aten.sym_numel}  # not views, no work


def _innermost_caller() -> str:
    for frame in reversed(traceback.extract_stack()[:-3]):
        if frame.filename.startswith(PACKAGE):
            return f"{Path(frame.filename).stem}.{frame.name}"
    return "(outside leggedrl: TorchRL / tensordict)"


class WarpCounter:
    """Wraps `wp.launch` while active: kernels launched (size > 0) and calls of size zero, by kernel."""

    def __init__(self):
        self.launched = collections.Counter()
        self.empty = collections.Counter()

    def __enter__(self):
        self._launch = wp.launch

        def launch(kernel, dim, *args, **kwargs):
            size = int(np.prod(dim)) if isinstance(dim, (tuple, list)) else int(dim)
            (self.launched if size > 0 else self.empty)[kernel.key] += 1
            return self._launch(kernel, dim, *args, **kwargs)

        wp.launch = launch
        return self

    def __exit__(self, *exc):
        wp.launch = self._launch


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-envs", type=int, default=4)
    parser.add_argument("--steps", type=int, default=24, help="env steps per rollout (num_steps_per_env)")
    parser.add_argument("--rows", type=int, default=15)
    parser.add_argument("--update", action="store_true", help="count one PPO minibatch step instead of an env step")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. robot=a1 terrain=flat device=cpu")
    args = parser.parse_args()
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        overrides = [f"num_envs={args.num_envs}", f"num_steps_per_env={args.steps}", *args.overrides]
        cfg = compose("train", overrides=overrides)
    if cfg.env.get("compile_post_physics"):
        raise SystemExit(
            "count_kernels.py counts eager operators, and torch.compile's code runs as such under its counting "
            "mode: leave env.compile_post_physics=false (benchmarks/profile_iteration.py counts a GPU's work items)"
        )
    if args.update and cfg.algo["update"].get("compile_loss", False) is not False:
        raise SystemExit("count_kernels.py --update counts eager operators: leave algo.update.compile_loss=false")
    device = resolve_device(cfg.device)
    seed_everything(int(cfg.seed))
    env = make_env(cfg, device)
    graph = make_training_graph(cfg, env, device)
    # eager on every device: the CUDA graph would replay without the host seeing a launch
    collector = make_collector(cfg, env, graph.actor, device)
    collector.cuda_graph = False
    batches = iter(collector)
    next(batches)  # first rollout: kernel compilation, storage allocation
    if args.update:
        count_update(cfg, graph, next(batches), args.rows)
        collector.shutdown()
        return
    operators, warp_calls = OperatorCounter(), WarpCounter()
    with warp_calls, operators:
        next(batches)
    n = args.steps
    print(f"# {device}; robot={cfg.robot.name} terrain={cfg.terrain.name} num_envs={args.num_envs}, per env step:")
    print(f"warp kernels launched: {sum(warp_calls.launched.values()) / n:.1f}")
    print(f"wp.launch calls of size zero (nothing launched): {sum(warp_calls.empty.values()) / n:.1f}")
    print(f"torch operators (views excluded): {sum(operators.by_name.values()) / n:.1f}")
    print_tables(
        {
            "torch operators by name": operators.by_name,
            "torch operators by caller": operators.by_caller,
            "warp kernels": warp_calls.launched,
        },
        n,
        args.rows,
    )
    collector.shutdown()


def print_tables(counters: dict[str, collections.Counter], per: int, rows: int) -> None:
    """Each counter's `rows` largest entries, divided by `per` (steps or minibatch steps)."""
    for title, counter in counters.items():
        print(f"\n## {title}")
        for key, count in counter.most_common(rows):
            print(f"{count / per:7.1f}  {key}")


def count_update(cfg, graph, batch, rows: int) -> None:
    """Operators of one PPO update, per minibatch step (the update's own set-up, a permutation and the
    final means, spread over its steps). The first update runs uncounted: Adam creates its state there."""
    graph.value_estimator(batch)
    flat = ppo_batch(batch, graph.actor)
    graph.update(flat.clone())
    operators = OperatorCounter()
    with operators:
        graph.update(flat)
    steps = graph.update.num_epochs * graph.update.num_minibatches
    name = type(graph.update).__name__
    print(f"# robot={cfg.robot.name} terrain={cfg.terrain.name} update={name}, per minibatch step:")
    print(f"torch operators (views excluded): {sum(operators.by_name.values()) / steps:.1f}")
    print_tables({"torch operators by name": operators.by_name, "by caller": operators.by_caller}, steps, rows)


if __name__ == "__main__":
    os.environ.setdefault("WANDB_MODE", "disabled")
    main()
