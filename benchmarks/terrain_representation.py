"""Choosing the terrain representation by measurement: step-face steepness and physics cost.

MuJoCo joins neighbouring heightfield samples with triangles, so a step that is vertical in the
height array becomes a ramp one sample wide in the physics. This script measures, for each
heightfield resolution:
  - the step face in the physics: vertical rays (CPU MuJoCo) every 2 mm across a step edge of the
    top-level stairs (0.21 m steps) give the surface profile; the face width is the horizontal
    distance over which the height rises from 10 % to 90 % of the step, the face angle atan(h / w);
  - the physics cost: raw MJWarp policy steps/s of the A1 on that stairs terrain (graph-captured
    substeps, zero actions after a reset), on the chosen device, against the same robot on a plane.

    python benchmarks/terrain_representation.py --scales 0.1 0.05 --num-envs 4096 device=cuda
Prints a table; benchmarks never assert.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import mujoco
import numpy as np
import torch
from hydra import compose, initialize_config_dir

from leggedrl.envs.terrain.generation import generate_terrain
from leggedrl.runtime.utils import resolve_device

CONF = str(Path(__file__).resolve().parents[1] / "conf")


def stairs_cfg(scale: float) -> dict:
    """One top-level stairs tile with a small border: enough to look at one step edge."""
    return {
        "tile_length": 8.0,
        "num_rows": 1,
        "num_cols": 1,
        "horizontal_scale": scale,
        "vertical_scale": 0.005,
        "border_size": 1.0,
        "curriculum": False,
        "level_range": [0, 0],
        "types": {"stairs": {"fn": "stairs", "proportion": 1.0, "sign": 1}},
    }


def face_profile(scale: float) -> tuple[float, float, float]:
    """(step height, face width, face angle in degrees) of the outermost step in MuJoCo's physics."""
    cfg = stairs_cfg(scale)
    cfg["curriculum"] = True  # one row at difficulty 0: use a fixed step instead
    grid = generate_terrain(
        cfg
        | {
            "types": {
                "stairs": {
                    "fn": "stairs",
                    "proportion": 1.0,
                    "sign": 1,
                    "step_height_base_m": 0.21,
                    "step_height_per_difficulty": 0.0,
                }
            }
        },
        0,
    )
    hf = grid.to_mujoco_hfield()
    spec = mujoco.MjSpec()
    spec.add_hfield(
        name="t",
        nrow=hf.nrow,
        ncol=hf.ncol,
        size=list(hf.size),
        userdata=hf.elevation.ravel().astype(np.float32).tolist(),
    )
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="t", pos=list(hf.pos))
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # Tile (0, 0) starts at world x = 0; its first step rises 0.30 m in (one tread): scan across it.
    y = grid.tile_length / 2
    xs = np.arange(0.15, 0.45, 0.002)
    geomid = np.zeros(1, dtype=np.int32)
    heights = []
    for x in xs:
        dist = mujoco.mj_ray(model, data, np.array([x, y, 5.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geomid)
        heights.append(5.0 - dist)
    h = np.array(heights) - heights[0]
    step = float(h.max())
    lo, hi = xs[np.argmax(h > 0.1 * step)], xs[np.argmax(h > 0.9 * step)]
    width = float(hi - lo)
    return step, width, math.degrees(math.atan2(0.8 * step, max(width, 1e-9)))


def physics_rate(overrides: list[str], num_envs: int, steps: int) -> tuple[float, float]:
    """(raw MJWarp policy steps/s, mean contacts per world) of the A1 for the given terrain config."""
    from leggedrl.runtime.build import make_env

    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("train", overrides=overrides)
    device = resolve_device(cfg.device)
    env = make_env(cfg, device, num_envs=num_envs, noise=False).base_env
    env.reset()
    for _ in range(25):  # compile, capture, and let the robots land (0.5 s)
        env.sim.step()
    if device.type == "cuda":
        torch.cuda.synchronize()
    t = time.perf_counter()
    for _ in range(steps):
        env.sim.step()
    if device.type == "cuda":
        torch.cuda.synchronize()
    rate = num_envs * steps / (time.perf_counter() - t)
    contacts = float(env.sim.data.nacon.numpy()[0]) / num_envs
    return rate, contacts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scales", type=float, nargs="+", default=[0.1, 0.05])
    parser.add_argument("--num-envs", type=int, default=4096)
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--no-physics", action="store_true", help="only the step-face geometry (CPU MuJoCo)")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. device=cuda")
    args = parser.parse_args()
    rows = []
    base = None if args.no_physics else physics_rate([*args.overrides, "terrain=flat"], args.num_envs, args.steps)
    for scale in args.scales:
        step, width, angle = face_profile(scale)
        row = {"scale": scale, "step": step, "width": width, "angle": angle}
        if base is not None:
            rate, contacts = physics_rate(
                [*args.overrides, "terrain=stairs_down", f"terrain.horizontal_scale={scale}"], args.num_envs, args.steps
            )
            row.update(rate=rate, contacts=contacts, cost=base[0] / rate)
        rows.append(row)
        print(row, flush=True)
    print(
        "\n| heightfield resolution | step | face width in the physics | face angle | raw MJWarp steps/s | "
        "contacts/world | cost vs plane |\n|---|---|---|---|---|---|---|"
    )
    if base is not None:
        print(f"| plane | - | - | - | {base[0]:,.0f} | {base[1]:.1f} | 1.00 |")
    for r in rows:
        phys = f"{r['rate']:,.0f} | {r['contacts']:.1f} | {r['cost']:.2f}" if "rate" in r else "- | - | -"
        print(f"| {r['scale']} m | {r['step']:.3f} m | {r['width'] * 100:.1f} cm | {r['angle']:.0f} deg | {phys} |")


if __name__ == "__main__":
    main()
