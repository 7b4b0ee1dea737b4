"""Where a policy step's time goes, and how much GPU memory the worlds take, against num_envs.

    python benchmarks/throughput_memory.py --num-envs 1024 4096 16384 --out bench_out/throughput_h100.json \
        [robot=a1 terrain=rough ...]
    python -m leggedrl.studies throughput bench_out/     # the plots

Per num_envs, in milliseconds per policy step (all worlds together):
  physics        the `decimation` MJWarp substeps alone (graph-captured on CUDA)
  obs_rewards    the rest of the env step: state, commands, terminations, rewards, observation, resets
                 (the env step with zero actions and the physics call stubbed out)
  env_step       the whole env step with zero actions (physics + obs_rewards, as training runs it)
  policy         the stochastic actor on the batch of observations (what collection runs), no grad
and the steps/s of env step + policy. GPU memory (CUDA only): torch's peak allocation during the
measurement (the training tensors), Warp's memory-pool use with the env alive (MJWarp's Model and
Data) and the device-wide use (both, plus the CUDA context and caches). On the CPU only times.
Benchmarks print figures; they never assert.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
from pathlib import Path
from unittest import mock

import torch
import warp as wp
from hydra import compose, initialize_config_dir

from leggedrl.runtime.build import make_env, make_training_graph
from leggedrl.runtime.utils import resolve_device, seconds_per_call, seed_everything

CONF = str(Path(__file__).resolve().parents[1] / "conf")
GIB = 2**30


def ms_per_call(fn, reps: int, device: torch.device) -> float:
    """Milliseconds per call, after the untimed eager call and graph capture (`seconds_per_call`)."""
    return seconds_per_call(fn, reps, device) * 1e3


def measure(cfg, num_envs: int, device: torch.device, steps: int) -> dict[str, float]:
    """One row: the step's parts for `num_envs` worlds."""
    if device.type == "cuda":
        torch.cuda.reset_peak_memory_stats(device)
    env = make_env(cfg, device, num_envs=num_envs)
    base = env.base_env
    actor = make_training_graph(cfg, env, device).actor
    td = env.reset()
    zero = torch.zeros(num_envs, base.num_joints, device=device)

    def env_step() -> None:
        nonlocal td
        td["action"] = zero
        _, td = env.step_and_maybe_reset(td)

    def policy() -> None:
        with torch.no_grad():
            actor(td.select("observation"))

    physics = ms_per_call(base.sim.step, steps, device)
    step = ms_per_call(env_step, steps, device)
    with mock.patch.object(base.sim, "step", lambda: None):  # the env step's own work, physics left out
        obs_rewards = ms_per_call(env_step, steps, device)
    inference = ms_per_call(policy, steps, device)
    row = {
        "num_envs": num_envs,
        "physics_ms": physics,
        "obs_rewards_ms": obs_rewards,
        "env_step_ms": step,
        "policy_ms": inference,
        "steps_per_s": num_envs / ((step + inference) / 1e3),
    }
    if device.type == "cuda":
        free, total = torch.cuda.mem_get_info(device)
        row.update(
            torch_peak_gib=torch.cuda.max_memory_allocated(device) / GIB,
            warp_pool_gib=wp.get_mempool_used_mem_current(base.sim.wp_device) / GIB,
            device_used_gib=(total - free) / GIB,
        )
    return row


def markdown(rows: list[dict[str, float]]) -> str:
    columns = list(rows[0])
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        cells = (f"{r[c]:,.3f}" if isinstance(r[c], float) else str(r[c]) for c in columns)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-envs", type=int, nargs="+", default=[1024, 2048, 4096, 8192, 16384])
    parser.add_argument("--steps", type=int, default=100, help="timed calls per measurement")
    parser.add_argument("--out", type=Path, default=None, help="write the rows to this JSON file")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. robot=a1 terrain=rough")
    args = parser.parse_args()
    bad = [n for n in args.num_envs if n < 1]
    if bad or args.steps < 1:
        parser.error(f"--num-envs {bad} and --steps {args.steps} must be >= 1")
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("train", overrides=["logger=none", *args.overrides])
    device = resolve_device(cfg.device)
    seed_everything(int(cfg.seed))
    card = torch.cuda.get_device_name(device) if device.type == "cuda" else "cpu"
    print(f"# device: {card}; robot={cfg.robot.name} terrain={cfg.terrain.name} decimation={cfg.env.decimation}")
    rows = []
    for n in sorted(args.num_envs):
        rows.append(measure(cfg, n, device, args.steps))
        gc.collect()  # the last size's worlds go before the next size is measured
        if device.type == "cuda":
            torch.cuda.empty_cache()
        print(
            ", ".join(f"{k}={v:,.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in rows[-1].items()), flush=True
        )
    print("\n" + markdown(rows))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(
            json.dumps(
                {
                    "device": card,
                    "robot": str(cfg.robot.name),
                    "terrain": str(cfg.terrain.name),
                    "decimation": int(cfg.env.decimation),
                    "rows": rows,
                },
                indent=1,
            )
        )
        print(f"wrote {args.out}")


if __name__ == "__main__":
    os.environ.setdefault("WANDB_MODE", "disabled")
    main()
