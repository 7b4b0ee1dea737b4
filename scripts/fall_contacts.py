"""Where on the base a policy's falls touch the terrain, in the traversability test's set-up, and how the robot was
moving then.

    python scripts/fall_contacts.py --policy anymal_c_rough --terrain stairs_up [--steps 500]
        [--collision legged_gym] [--checkpoint RUN/model_1500.pt] [--robots-per-tile 1]

`--robots-per-tile` robots at the centre of every tile of the preset, 0.75 m/s forward (leggedrl.evaluate's
traversability test, CPU by default), the base colliding (`env.physics.base_contact=force`, whatever the policy was
trained with: the base's contact points are what this reads). At each fall (a base contact), the base's contact
points are taken into the base frame (at the start of the policy step, 20 ms before) and binned: front end
(x > 0.3 m), rear end (x < -0.3 m) or middle, and whether any lies within 1 cm of legged_gym's base capsule (r 0.1,
x in [-0.375, 0.375]): a fall that touched only outside it is one that shape would not have had at that moment.
Per level it also gives the base's pitch at the fall (nose up positive) and the share of falls with a leg strike
(a penalized geom, thigh or shank, over 1 N) in the `--window` policy steps before. `--collision` runs the same
policy with a collision variant of its robot (conf/robot/<robot>.yaml). docs/results.md sections 11 and 14 have
the figures this made.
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
CONTACT_N = 1.0  # legged_gym's termination and collision threshold [N]


def nose_up_pitch(quat: torch.Tensor) -> torch.Tensor:
    """The base's pitch [deg], nose up positive, of (N, 4) w, x, y, z quaternions (the z-y-x Euler angle about y,
    whose positive sense in MuJoCo's right-handed frame tips the nose down)."""
    w, x, y, z = quat.unbind(-1)
    return -torch.rad2deg(torch.asin(torch.clamp(2.0 * (w * y - z * x), -1.0, 1.0)))


class LegStrikes:
    """When each robot's legs (the penalized geoms) last carried over CONTACT_N, to ask at a fall whether they had
    within the last `window` policy steps."""

    def __init__(self, num_envs: int, window: int):
        self.window = window
        self.last = torch.full((num_envs,), -(10**9), dtype=torch.long)

    def add(self, step: int, penalized_forces: torch.Tensor, walking: torch.Tensor) -> None:
        struck = (torch.linalg.vector_norm(penalized_forces, dim=-1) > CONTACT_N).any(1) & walking
        self.last[struck.cpu()] = step

    def recent(self, step: int) -> torch.Tensor:
        return (step - self.last) <= self.window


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


def colliding_env(policy, terrain: dict, robots_per_tile: int, device: torch.device, collision: str | None = None):
    """The traversability test's env for `policy` with its base colliding (`env.physics.base_contact=force`,
    whatever the policy was trained with: the base's contact points are what this script reads), optionally with
    a collision variant of its robot."""
    OmegaConf.set_struct(policy.config, False)
    policy.config.env.physics.base_contact = "force"
    robot = policy.config.env.robot
    if collision:  # the variants as the robot's YAML has them today (an exported policy may predate them)
        robot.collision_variants = OmegaConf.load(f"{CONF_DIR}/robot/{robot.name}.yaml").get("collision_variants")
        robot.collision = collision
    return traversability_env(policy, terrain, robots_per_tile, 0.75, [-0.1, 0.1], device, 0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", default="anymal_c_rough")
    parser.add_argument("--terrain", default="stairs_up")
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--collision", default=None, help="a collision variant of the policy's robot")
    parser.add_argument("--checkpoint", default=None, help="a training checkpoint (model_<it>.pt) instead of --policy")
    parser.add_argument("--robots-per-tile", type=int, default=1)
    parser.add_argument("--window", type=int, default=10, help="policy steps before a fall searched for leg strikes")
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args()
    device = torch.device(args.device)
    policy = load_any(args.checkpoint, None if args.checkpoint else args.policy, device, privileged=True)
    name = args.checkpoint or args.policy
    env = colliding_env(policy, load_preset(args.terrain), args.robots_per_tile, device, args.collision)
    robot = policy.config.env.robot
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
    pitch_at_fall = torch.full((env.num_envs,), float("nan"))
    strikes, struck_before_fall = LegStrikes(env.num_envs, args.window), torch.zeros(env.num_envs, dtype=torch.bool)
    for step in range(args.steps):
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
        strikes.add(step, env.state.penalized_forces, was_alive)
        if not fell.any():
            continue
        fell_cpu = fell.cpu()
        pitch_at_fall[fell_cpu] = nose_up_pitch(env.state.base_quat.cpu())[fell_cpu]
        struck_before_fall[fell_cpu] = strikes.recent(step)[fell_cpu]
        n = int(data.nacon.numpy()[0])  # the contacts of the step's last substep, before the reset
        geom, world, pos = data.contact.geom.numpy()[:n], data.contact.worldid.numpy()[:n], data.contact.pos.numpy()[:n]
        on_base = np.isin(geom, base_geoms).any(axis=1)
        for w in torch.nonzero(fell).flatten().tolist():
            points = torch.as_tensor(pos[on_base & (world == w)], dtype=torch.float32, device=device)
            local = quat_rotate_inverse(pose[w, 3:7].expand(len(points), 4), points - pose[w, :3])
            falls.append((w, local.cpu().numpy()))

    levels = env.ground.levels.cpu()
    print(f"{name} on {args.terrain}, base geoms {[model.geom(g).name for g in base_geoms]}")
    fallen = ~alive.cpu() & ~lost.cpu()
    for level in range(int(levels.max()) + 1):
        sel = levels == level
        down = sel & fallen
        how = (
            f"; at the falls pitch {pitch_at_fall[down].mean():+.1f} deg (sd {pitch_at_fall[down].std():.1f}), "
            f"a leg strike within {args.window} steps before {struck_before_fall[down].float().mean():.2f}"
            if down.sum() > 1
            else ""
        )
        print(
            f"level {level}: success {crossed.cpu()[sel].float().mean():.2f}, fell "
            f"{fallen[sel].float().mean():.2f}, lost {lost.cpu()[sel].float().mean():.2f}{how}"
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
