"""Where on the base a policy's falls touch the terrain, in the traversability test's set-up.

    python scripts/fall_contacts.py --policy anymal_c_rough --terrain stairs_up [--steps 500]
        [--collision legged_gym]

One robot at the centre of every tile of the preset, 0.75 m/s forward (leggedrl.evaluate's traversability
test, CPU by default). At each fall (a base contact), the base's contact points are taken into the base frame
(at the start of the policy step, 20 ms before) and binned: front end (x > 0.3 m), rear end (x < -0.3 m) or
middle, and whether any lies within 1 cm of legged_gym's base capsule (r 0.1, x in [-0.375, 0.375]): a fall that
touched only outside it is one that shape would not have had at that moment. `--collision` runs the same
policy with a collision variant of its robot (conf/robot/<robot>.yaml). Prints success and fall rates per
level, then the table. docs/results.md section 11 has the figures this made.
"""

from __future__ import annotations

import argparse
import math

import mujoco
import numpy as np
import torch
from omegaconf import OmegaConf

from leggedrl import CONF_DIR
from leggedrl.envs.math_utils import quat_rotate_inverse
from leggedrl.envs.terrain import curriculum
from leggedrl.envs.terrain.render import load_preset
from leggedrl.tools.evaluate import end_episodes, traversability_env
from leggedrl.tools.policy import PolicyInput, load_any

END_X = 0.3  # [m] a contact farther along the base axis than this is at an end


def legged_gym_capsule() -> tuple[float, float]:
    """legged_gym's ANYmal C base, (radius, half-length along the base x axis), from the one place it is written:
    the `legged_gym` collision variant of conf/robot/anymal_c.yaml (docs/robots.md 4.4)."""
    base = OmegaConf.load(f"{CONF_DIR}/robot/anymal_c.yaml").collision_variants.legged_gym.base
    start, end = base.fromto[:3], base.fromto[3:]
    if base.type != "capsule" or list(start) != [-end[0], 0, 0] or list(end[1:]) != [0, 0]:
        raise ValueError(f"expected a capsule along the base x axis, centred on it; the variant has {base}")
    return float(base.size[0]), float(end[0])


CAPSULE_RADIUS, CAPSULE_HALF_LENGTH = legged_gym_capsule()


def within_capsule(point: np.ndarray, tolerance: float = 0.01) -> bool:
    x, y, z = point
    on_axis = min(max(x, -CAPSULE_HALF_LENGTH), CAPSULE_HALF_LENGTH)
    return math.dist((x, y, z), (on_axis, 0.0, 0.0)) <= CAPSULE_RADIUS + tolerance


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", default="anymal_c_rough")
    parser.add_argument("--terrain", default="stairs_up")
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--collision", default=None, help="a collision variant of the policy's robot")
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args()
    device = torch.device(args.device)
    policy = load_any(None, args.policy, device, privileged=True)
    robot = policy.config.env.robot
    if args.collision:  # the variants as the robot's YAML has them today (an exported policy may predate them)
        OmegaConf.set_struct(policy.config, False)
        robot.collision_variants = OmegaConf.load(f"{CONF_DIR}/robot/{robot.name}.yaml").get("collision_variants")
        robot.collision = args.collision
    env = traversability_env(policy, load_preset(args.terrain), 1, 0.75, [-0.1, 0.1], device, 0)
    model, data = env.sim.mj_model, env.sim.data
    base_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.get("base_body", "base"))
    base_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == base_body]

    td = env.reset()
    inputs = PolicyInput(policy)
    net_input = inputs.reset(td)
    start = env.state.base_pos[:, :2].clone()
    alive = torch.ones(env.num_envs, dtype=torch.bool, device=device)
    crossed, lost = torch.zeros_like(alive), torch.zeros_like(alive)
    falls = []  # (world, base-frame contact points)
    for _ in range(args.steps):
        pose = env.sim.qpos[:, :7].clone()
        with torch.no_grad():
            td["action"] = policy.mean(net_input)
        td = env.step(td)["next"]
        net_input = inputs.step(td)
        was_alive = alive.clone()
        end_episodes(env, td, alive, lost)
        fell = was_alive & ~alive & ~lost
        walked = torch.linalg.vector_norm(env.state.base_pos[:, :2] - start, dim=1)
        crossed |= alive & curriculum.walked_off(walked, env.ground.grid.tile_length)
        if not fell.any():
            continue
        n = int(data.nacon.numpy()[0])  # the contacts of the step's last substep, before the reset
        geom, world, pos = data.contact.geom.numpy()[:n], data.contact.worldid.numpy()[:n], data.contact.pos.numpy()[:n]
        on_base = np.isin(geom, base_geoms).any(axis=1)
        for w in torch.nonzero(fell).flatten().tolist():
            points = torch.as_tensor(pos[on_base & (world == w)], dtype=torch.float32, device=device)
            local = quat_rotate_inverse(pose[w, 3:7].expand(len(points), 4), points - pose[w, :3])
            falls.append((w, local.cpu().numpy()))

    levels = env.ground.levels.cpu()
    print(f"{args.policy} on {args.terrain}, base geoms {[model.geom(g).name for g in base_geoms]}")
    for level in range(int(levels.max()) + 1):
        sel = levels == level
        print(
            f"level {level}: success {crossed.cpu()[sel].float().mean():.2f}, fell "
            f"{(~alive & ~lost).cpu()[sel].float().mean():.2f}, lost {lost.cpu()[sel].float().mean():.2f}"
        )
    rows: dict[int, list[int]] = {}
    for w, points in falls:
        row = rows.setdefault(int(levels[w]), [0, 0, 0, 0, 0])
        row[0] += 1
        row[1] += not any(within_capsule(p) for p in points)
        x = max(points, key=lambda p: abs(p[0]))[0] if len(points) else 0.0
        row[2 if x > END_X else 3 if x < -END_X else 4] += 1
    print(f"\n{len(falls)} falls with a base contact, {env.num_envs} robots, {args.steps} steps\n")
    print("| level | falls | none within legged_gym's capsule | front end | rear end | middle |")
    print("|---|---|---|---|---|---|")
    for level in sorted(rows):
        print(f"| {level} | " + " | ".join(map(str, rows[level])) + " |")
    print("| all | " + " | ".join(str(sum(r[i] for r in rows.values())) for i in range(5)) + " |")


if __name__ == "__main__":
    main()
