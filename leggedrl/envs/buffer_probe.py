"""MJWarp's contact and constraint buffer sizes from a short probe of the robot on its terrain.

MJWarp allocates its contact pool (`nconmax` per world, shared by all worlds) and constraint rows (`njmax`, per
world) once; a world that needs more overflows, is reset and counted by the env. The pool holds the broadphase's
candidate pairs as well as the contacts, and the pairs can be the more: every robot geom inside a heightfield's
bounding box is a pair with it, touching or not (ANYmal C at the bottom of a stairs pit: 16-18 pairs, no
contact yet). Past the pool, MJWarp flags a broadphase overflow in every world at once, so the probe sizes
`nconmax` from the larger of the two, and never below the pairs of a robot wholly inside one ground geom's box:
flailing robots on a hill top keep most geoms above the terrain (ANYmal C: 5 pairs), and the ones that walk
down the stairs bring all 19 into it. Sizes set by hand per terrain are either wasteful (memory, and every
constraint kernel loops over the rows) or too small for another robot. `env.buffers.nconmax: auto` /
`njmax: auto` instead runs a few worlds of the real env with generous buffers for a short while under random,
large actions (robots that flail and fall make more contacts than walking ones), takes the peak use, and adds
headroom.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np
import torch

from leggedrl.envs.sim import BufferSizes

PROBE_CAPACITY = BufferSizes(nconmax=128, njmax=1024)  # large enough that the probe itself never overflows
HEADROOM = 2.0  # peak use x this: walking robots spread over the terrain meet what a few probed ones did not
MIN_SIZES = BufferSizes(nconmax=8, njmax=32)


def ground_pairs_per_robot(mj_model: mujoco.MjModel) -> int:
    """Broadphase pairs of one robot inside one ground geom's bounding box: its geoms that can collide with a
    geom of the world body (contype/conaffinity), each a pair whether it touches or not."""
    ground = mj_model.geom_bodyid == 0
    ground_type = np.bitwise_or.reduce(mj_model.geom_contype[ground])
    ground_affinity = np.bitwise_or.reduce(mj_model.geom_conaffinity[ground])
    robot_type, robot_affinity = mj_model.geom_contype[~ground], mj_model.geom_conaffinity[~ground]
    return int((((robot_type & ground_affinity) | (robot_affinity & ground_type)) != 0).sum())


def probe_buffer_sizes(
    make_probe_env: Callable[[BufferSizes], object],
    steps: int = 100,
    action_std: float = 2.0,
    headroom: float = HEADROOM,
) -> tuple[BufferSizes, BufferSizes]:
    """(sizes to use, peak use seen): `make_probe_env(sizes)` builds a small LeggedEnv with those buffers. The
    peak pool per world is at least `ground_pairs_per_robot`.

    Host reads happen here, once, before training starts; the training env is built afterwards.
    """
    env = make_probe_env(PROBE_CAPACITY)
    sim, n = env.sim, env.num_envs
    generator = torch.Generator(device=env.device).manual_seed(0)
    td = env.reset()
    peak_pool, peak_rows = 0, 0  # the pool: contacts or broadphase pairs, whichever is more
    for _ in range(steps):
        action = action_std * torch.randn(n, env.num_joints, device=env.device, generator=generator)
        _, td = env.step_and_maybe_reset(td.set("action", action))
        peak_pool = max(peak_pool, int(sim.active_contacts()), int(sim.broadphase_pairs()))
        peak_rows = max(peak_rows, int(sim.constraint_rows().max()))
    if sim.take_fatal_overflow().any():
        raise RuntimeError(f"the buffer probe overflowed its own capacity {PROBE_CAPACITY}; raise PROBE_CAPACITY")
    pool = max(math.ceil(peak_pool / n), ground_pairs_per_robot(sim.mj_model))
    peak = BufferSizes(nconmax=pool, njmax=peak_rows)
    sizes = BufferSizes(
        nconmax=max(MIN_SIZES.nconmax, math.ceil(peak.nconmax * headroom)),
        njmax=max(MIN_SIZES.njmax, math.ceil(peak.njmax * headroom)),
    )
    return sizes, peak


# Which setting to raise for each fatal overflow type the env counts (sim.FATAL_OVERFLOW_BITS).
OVERFLOW_SETTING = {
    "nefc": "env.buffers.njmax",
    "njmax_nnz": "env.buffers.njmax",
    "narrowphase": "env.buffers.nconmax",
    "broadphase": "env.buffers.nconmax",
}


def overflow_advice(counts: dict[str, float], sizes: BufferSizes) -> list[str]:
    """One line per overflowed buffer: how many worlds, the setting to raise and a size that would do."""
    current = {"env.buffers.njmax": sizes.njmax, "env.buffers.nconmax": sizes.nconmax}
    lines = []
    for name, worlds in counts.items():
        if worlds <= 0:
            continue
        setting = OVERFLOW_SETTING.get(name)
        if setting is None:  # not a buffer size, e.g. hfield: more heightfield prisms than MJWarp keeps
            lines.append(f"{worlds:.0f} worlds overflowed MJWarp's {name} limit (not a buffer setting)")
        else:
            lines.append(
                f"{worlds:.0f} worlds overflowed MJWarp's {name} buffer: {setting}={current[setting]} is too "
                f"small, try {setting}={2 * current[setting]}"
            )
    return lines
