"""How often a policy's torque-controlled drive (the actuator net) asks for more than the joints' torque limit.

    python scripts/torque_saturation.py --policy anymal_c_rough --terrain stairs_up [--robots-per-tile 10]
        [--steps 500] [--checkpoint RUN/model_1500.pt]

The traversability test's set-up (leggedrl.evaluate: robots at the centre of every tile, 0.75 m/s forward, CPU by
default). After each policy step the drive's torque of the last substep (the sim's ctrl, which MuJoCo then bounds
by each joint's actuatorfrcrange) is compared with that limit, over the robots still walking. Prints, per level,
the share of samples beyond the limit and the largest request, for each joint group of the robot's stiffness
keys (ANYmal: HAA, HFE, KFE). legged_gym's code leaves the net's torque unclipped where MuJoCo bounds it: this
says how often that difference acts. docs/results.md section 13 has the figures this made.
"""

from __future__ import annotations

import argparse

import torch

from leggedrl.envs.terrain.render import load_preset
from leggedrl.tools.evaluate import end_episodes, traversability_env
from leggedrl.tools.policy import PolicyInput, load_any


def joint_groups(joint_names: list[str], keys: list[str]) -> dict[str, list[int]]:
    """The joints of each gain key, matched by substring of the joint name (legged_gym's rule for PD gains)."""
    groups = {key: [i for i, name in enumerate(joint_names) if key in name] for key in keys}
    return {key: joints for key, joints in groups.items() if joints}


class SaturationCounter:
    """Per level and joint: samples, samples beyond the limit, and the largest |torque| asked for."""

    def __init__(self, levels: torch.Tensor, num_levels: int, limits: torch.Tensor):
        self.levels, self.num_levels, self.limits = levels, num_levels, limits
        self.samples = torch.zeros(num_levels)
        self.beyond = torch.zeros(num_levels, limits.numel())
        self.peak = torch.zeros(num_levels, limits.numel())

    def add(self, torque: torch.Tensor, walking: torch.Tensor) -> None:
        magnitude = torque.abs().cpu()
        for level in range(self.num_levels):
            rows = walking.cpu() & (self.levels == level)
            if rows.any():
                self.samples[level] += rows.sum()
                self.beyond[level] += (magnitude[rows] > self.limits).float().sum(0)
                self.peak[level] = torch.maximum(self.peak[level], magnitude[rows].max(0).values)

    def table(self, groups: dict[str, list[int]]) -> list[str]:
        head = " | ".join(f"{g} beyond | {g} peak [N m]" for g in groups)
        lines = [f"| level | samples | {head} |", "|---" * (2 + 2 * len(groups)) + "|"]
        share = self.beyond / self.samples.clamp(min=1)[:, None]
        for level in range(self.num_levels):
            cells = " | ".join(
                f"{share[level, js].mean():.3f} | {self.peak[level, js].max():.0f}" for js in groups.values()
            )
            lines.append(f"| {level} | {int(self.samples[level])} | {cells} |")
        return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", default=None, help="a shipped policy or an export folder")
    parser.add_argument("--checkpoint", default=None, help="or a training checkpoint (model_<it>.pt)")
    parser.add_argument("--terrain", default="stairs_up")
    parser.add_argument("--robots-per-tile", type=int, default=10)
    parser.add_argument("--cols", type=int, default=1, help="tile columns of the preset kept (1: one per level)")
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args()
    device = torch.device(args.device)
    policy = load_any(args.checkpoint, args.policy if args.checkpoint is None else None, device, privileged=True)
    terrain = {**load_preset(args.terrain), "num_cols": args.cols}
    env = traversability_env(policy, terrain, args.robots_per_tile, 0.75, [-0.1, 0.1], device, 0)
    if not env.drive.torque_controlled:
        raise SystemExit(
            f"robot {policy.config.env.robot.name!r} drives its joints by PD servos, whose "
            "request MuJoCo computes itself; this script reads a torque-controlled drive (robot.actuator: LSTMNet)"
        )
    num_levels = int(terrain["num_rows"])
    levels = torch.arange(num_levels * args.cols).repeat_interleave(args.robots_per_tile) // args.cols
    counter = SaturationCounter(levels, num_levels, env.torque_limits.cpu())

    td = env.reset()
    inputs = PolicyInput(policy)
    net_input = inputs.reset(td)
    alive = torch.ones(env.num_envs, dtype=torch.bool, device=device)
    lost = torch.zeros_like(alive)
    for _ in range(args.steps):
        with torch.no_grad():
            td["action"] = policy.mean(net_input)
        td = env.step(td)["next"]
        net_input = inputs.step(td)
        counter.add(env.sim.ctrl, alive)  # the step's last substep, before this step's falls are taken out
        end_episodes(env, td, alive, lost)
    groups = joint_groups(env.info.joint_names, list(policy.config.env.robot.stiffness))
    print(f"{args.terrain}: {env.num_envs} robots, {args.steps} steps, torque limits {env.torque_limits.tolist()}")
    print("\n".join(counter.table(groups)))


if __name__ == "__main__":
    main()
