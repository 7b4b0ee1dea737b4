"""Evaluate a trained policy: `python -m leggedrl.evaluate checkpoint=PATH terrain=stairs_up`, or a shipped
one: `python -m leggedrl.evaluate policy=a1_rough` (leggedrl/policies/, or an export folder).

Traversability, the paper's test: every tile of the terrain preset gets `robots_per_tile` robots at
its exact centre, facing +x, commanded 0.75 m/s forward and a lateral velocity drawn from
U[-0.1, 0.1] m/s, no yaw rate, all fixed for one episode under nominal conditions (leggedrl/tools/policy.py)
with the levels fixed. A robot succeeds when its base gets farther than half a tile from where it
started (it crossed its tile: the curriculum's promotion rule) before any base contact. The result is
the success rate per terrain type x level, against the level's physical parameter (step height,
obstacle height, slope). `terrain=rough` evaluates all the paper's types at once.

Tracking: on flat ground, robots commanded vx over the training range (vy = yaw rate = 0; speeds the training
zeroes left out), each started from the training's reset distribution; the mean velocity errors after a
settling time, per |vx| bin, over the robots that did not fall.

Writes <out>/traversability.{csv,md,png} and <out>/tracking.{csv,md,png}.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import hydra
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDict

from leggedrl import CONF_DIR
from leggedrl.envs import LeggedEnv
from leggedrl.envs.observations import write_observation
from leggedrl.envs.terrain import curriculum
from leggedrl.envs.terrain.generation import parse_terrain_types
from leggedrl.envs.terrain.ground import ground_class
from leggedrl.envs.terrain.levels import level_parameter
from leggedrl.envs.terrain.render import load_preset
from leggedrl.runtime.build import make_env
from leggedrl.runtime.utils import resolve_device
from leggedrl.tools import report as eval_report
from leggedrl.tools.policy import CheckpointPolicy, Policy, PolicyInput, load_any, nominal_env_config, place_on_tiles

log = logging.getLogger(__name__)

# ---------------------------------------------------------------------------------------------- traversability


def traversability_env(
    policy: Policy,
    terrain: Mapping[str, Any],
    robots_per_tile: int,
    forward: float,
    lateral: Sequence[float],
    device: torch.device,
    seed: int,
    facing: float = 0.0,
) -> LeggedEnv:
    """An env with `robots_per_tile` robots at the centre of every tile of `terrain`, tile by tile, each turned by
    `facing` [rad] (0: facing +x)."""
    if robots_per_tile < 1:
        raise ValueError(f"robots_per_tile={robots_per_tile} is invalid: it must be >= 1")
    ground = ground_class(terrain)
    if not ground.has_heights:
        raise ValueError(
            f"terrain {terrain.get('name')!r} (ground {ground.__name__}) has no tiles to cross; "
            "choose a heightfield preset (terrain=stairs_up, rough, ...) or traversability.enabled=false"
        )
    if not terrain.get("curriculum", True):
        raise ValueError("terrain.curriculum=false lays difficulties out at random: rows are not levels")
    num_rows, num_cols = int(terrain["num_rows"]), int(terrain["num_cols"])
    # every row is tested, whatever placement range the preset was written for (rough: [0, 9] of 10 rows)
    terrain = {**terrain, "level_range": [0, num_rows - 1]}
    commands = {"lin_vel_x": (forward, forward), "lin_vel_y": tuple(lateral), "ang_vel_yaw": (0.0, 0.0)}
    env_cfg = nominal_env_config(policy.config, num_rows * num_cols * robots_per_tile, terrain, commands, seed)
    env = make_env(env_cfg, device, noise=False).base_env
    tile = torch.arange(num_rows * num_cols).repeat_interleave(robots_per_tile)
    place_on_tiles(env, tile // num_cols, tile % num_cols)
    env.set_spawn_yaw(facing)
    return env


def run_traversability(env: LeggedEnv, policy: Policy, steps: int | None = None) -> list[dict[str, Any]]:
    """One episode (or `steps` policy steps) from a full reset; success rates per terrain type x level."""
    steps = _episode_steps(env, steps)
    grid = env.ground.grid
    td = env.reset()
    inputs = PolicyInput(policy)  # its entry, stacked over the last steps for a policy that takes a history
    net_input = inputs.reset(td)
    start = env.state.base_pos[:, :2].clone()
    alive = torch.ones(env.num_envs, dtype=torch.bool, device=env.device)
    crossed, lost = torch.zeros_like(alive), torch.zeros_like(alive)
    for _ in range(steps):
        with torch.no_grad():
            td["action"] = policy.mean(net_input)
        td = env.step(td)["next"]
        net_input = inputs.step(td)
        end_episodes(env, td, alive, lost)
        walked = torch.linalg.vector_norm(env.state.base_pos[:, :2] - start, dim=1)
        crossed |= alive & curriculum.walked_off(walked, grid.tile_length)
    _warn_of_lost_robots(env, lost, "traversability")
    fell = ~alive & ~lost
    return traversability_table(env, crossed.cpu().numpy(), fell.cpu().numpy(), lost.cpu().numpy())


def end_episodes(env: LeggedEnv, td: TensorDict, alive: torch.Tensor, lost: torch.Tensor) -> None:
    """Robots whose episode ended this step leave `alive`; those ended by an unstable world join `lost`."""
    ended = alive & td["terminated"].view(-1)
    lost |= ended & env.unstable
    alive &= ~ended


def _warn_of_lost_robots(env: LeggedEnv, lost: torch.Tensor, test: str) -> None:
    """A world lost to a non-finite state or a buffer overflow is the simulation's failure, not a fall: it is
    counted apart (unstable_rate) and said here, with the MJWarp buffer to enlarge if one overflowed."""
    env.pop_episode_stats()  # logs which buffer overflowed and a size that would do
    count = int(lost.sum())
    if count:
        log.warning(
            "%s: %d of %d robots ended in an unstable world (counted in unstable_rate, not as falls)",
            test,
            count,
            env.num_envs,
        )


def traversability_table(
    env: LeggedEnv, crossed: np.ndarray, fell: np.ndarray, unstable: np.ndarray
) -> list[dict[str, Any]]:
    """One row per (terrain type, level) with robots: success rate, falls, robots lost to unstable worlds and
    the level's parameter."""
    grid = env.ground.grid
    terrain_types = parse_terrain_types(env.ground.cfg["types"])
    rows, cols = env.ground.levels.cpu().numpy(), env.ground.cols.cpu().numpy()
    tile_type = grid.tile_types[rows, cols]
    table = []
    for type_index, name in enumerate(grid.type_names):
        for level in range(grid.num_rows):
            robots = (tile_type == type_index) & (rows == level)
            if not robots.any():
                continue
            difficulty = float(grid.difficulty[level])
            parameter = level_parameter(terrain_types[type_index], difficulty, grid.vertical_scale)
            table.append(
                {
                    "terrain": name,
                    "level": level,
                    "difficulty": difficulty,
                    "parameter": parameter.name,
                    "value": round(parameter.value, 4),
                    "unit": parameter.unit,
                    "robots": int(robots.sum()),
                    "success_rate": float(crossed[robots].mean()),
                    "fall_rate": float(fell[robots].mean()),
                    "unstable_rate": float(unstable[robots].mean()),
                }
            )
    return table


# ---------------------------------------------------------------------------------------------- tracking


def tracking_commands(policy: Policy, num_commands: int) -> torch.Tensor:
    """`num_commands` vx spread evenly over the training range, less those the training never gives: a
    command at or below `commands.zero_threshold` is zeroed at every resampling (the robot learns to stand
    instead), so the policy has not learnt to walk that slowly."""
    if num_commands < 1:
        raise ValueError(f"tracking.num_commands={num_commands} must be >= 1")
    commands = policy.config.env.commands
    low, high = (float(v) for v in commands.ranges.lin_vel_x)
    vx = torch.linspace(low, high, num_commands)
    untrained = (vx.abs() > 1e-6) & (vx.abs() <= float(commands.zero_threshold) + 1e-6)
    if untrained.any():
        log.info(
            "tracking: vx %s m/s left out: commands of |v| <= zero_threshold=%s are zeroed in training",
            [round(float(v), 3) for v in vx[untrained]],
            commands.zero_threshold,
        )
    if untrained.all():
        raise ValueError(
            f"tracking.num_commands={num_commands} over lin_vel_x=[{low}, {high}] gives only commands the training "
            f"zeroes (|v| <= zero_threshold={commands.zero_threshold}); use more commands"
        )
    return vx[~untrained]


def tracking_env(
    policy: Policy, num_commands: int, repeats: int, device: torch.device, seed: int
) -> tuple[LeggedEnv, torch.Tensor]:
    """Flat ground, one robot per (vx command, repeat); vx spans the training range (`tracking_commands`).
    Dynamics and observations are nominal, but each robot starts from the training's reset distribution
    (joint positions scaled, base velocities drawn), seeded: nominal starts would make the repeats copies."""
    if repeats < 1:
        raise ValueError(f"tracking.repeats={repeats} must be >= 1")
    vx = tracking_commands(policy, num_commands).repeat(repeats)
    env_cfg = nominal_env_config(policy.config, len(vx), load_preset("flat"), seed=seed, training_starts=True)
    env = make_env(env_cfg, device, noise=False).base_env
    commands = torch.zeros(len(vx), 3, device=device)
    commands[:, 0] = vx.to(device)
    return env, commands


def run_tracking(
    env: LeggedEnv, policy: Policy, commands: torch.Tensor, steps: int, settle_steps: int
) -> dict[str, np.ndarray]:
    """Per robot: its command and the mean base-frame velocities / absolute errors after settling."""
    steps = _episode_steps(env, steps)
    if not 0 <= settle_steps < steps:
        raise ValueError(f"tracking.settle_steps={settle_steps} must be in [0, steps={steps})")
    env.reset()
    env.commands.values[:, :3] = commands
    td = TensorDict(
        {"observation": write_observation(env, env.obs_buf).clone()}, batch_size=env.batch_size, device=env.device
    )  # the reset's observation, with these commands in it
    if env.critic_obs is not None:  # and the privileged one (a distillation teacher reads it)
        td["critic_observation"] = env.critic_obs.write(env).clone()
    inputs = PolicyInput(policy)
    net_input = inputs.reset(td)
    alive = torch.ones(env.num_envs, dtype=torch.bool, device=env.device)
    lost = torch.zeros_like(alive)
    sums = torch.zeros(env.num_envs, 4, device=env.device)  # vx, |vx error|, |vy error|, |yaw rate error|
    for t in range(steps):
        with torch.no_grad():
            td["action"] = policy.mean(net_input)
        td = env.step(td)["next"]
        net_input = inputs.step(td)
        end_episodes(env, td, alive, lost)
        if t >= settle_steps:
            vx, vy, wz = env.state.base_lin_vel[:, 0], env.state.base_lin_vel[:, 1], env.state.base_ang_vel[:, 2]
            sample = torch.stack(
                [vx, (vx - commands[:, 0]).abs(), (vy - commands[:, 1]).abs(), (wz - commands[:, 2]).abs()], dim=1
            )
            sums += sample * alive.unsqueeze(1)
    means = (sums / (steps - settle_steps)).cpu().numpy()
    _warn_of_lost_robots(env, lost, "tracking")
    return {
        "command_vx": commands[:, 0].cpu().numpy(),
        "mean_vx": means[:, 0],
        "vx_abs_error": means[:, 1],
        "vy_abs_error": means[:, 2],
        "yaw_rate_abs_error": means[:, 3],
        "fell": (~alive & ~lost).cpu().numpy(),
        "unstable": lost.cpu().numpy(),
    }


def tracking_table(per_robot: Mapping[str, np.ndarray], bins: Sequence[float]) -> list[dict[str, Any]]:
    """Mean errors per |vx command| bin, over the robots whose episode never ended; fall rate (and the rate
    of robots lost to unstable worlds) over all of them."""
    edges = np.asarray(bins, dtype=np.float64)
    if edges.ndim != 1 or len(edges) < 2 or np.any(np.diff(edges) <= 0):
        raise ValueError(f"tracking.bins={list(bins)} must be at least two increasing edges")
    speed = np.abs(per_robot["command_vx"])
    outside = (speed < edges[0] - 1e-6) | (speed > edges[-1] + 1e-6)
    if outside.any():
        raise ValueError(f"tracking.bins={list(bins)} do not cover |vx| = {sorted(set(speed[outside].round(3)))}")
    index = np.clip(np.searchsorted(edges, speed, side="right") - 1, 0, len(edges) - 2)
    never_ended = eval_report.standing_robots(per_robot)
    table = []
    for b in range(len(edges) - 1):
        robots = index == b
        if not robots.any():
            continue
        standing = robots & never_ended
        row = {
            "abs_vx_from": float(edges[b]),
            "abs_vx_to": float(edges[b + 1]),
            "robots": int(robots.sum()),
            "fall_rate": float(per_robot["fell"][robots].mean()),
            "unstable_rate": float(per_robot["unstable"][robots].mean()),
        }
        for key in ("vx_abs_error", "vy_abs_error", "yaw_rate_abs_error"):
            row[key] = float(per_robot[key][standing].mean()) if standing.any() else float("nan")
        table.append(row)
    return table


def _episode_steps(env: LeggedEnv, steps: int | None) -> int:
    """`steps`, or a whole episode when None; never past the time-out (no resets happen here)."""
    if steps is None:
        return env.max_episode_length
    if not 1 <= int(steps) <= env.max_episode_length:
        raise ValueError(f"steps={steps} is invalid: it must be in [1, {env.max_episode_length}] (one episode)")
    return int(steps)


# ---------------------------------------------------------------------------------------------- command line


def evaluate(cfg: DictConfig) -> dict[str, list[dict[str, Any]]]:
    """Both tests as configured (conf/evaluate.yaml); writes the tables and plots, returns the tables."""
    device = resolve_device(cfg.device)
    policy = load_any(cfg.checkpoint, cfg.get("policy"), device, privileged=True)  # a teacher runs here too
    terrain = OmegaConf.to_container(cfg.terrain if cfg.get("terrain") else policy.config.terrain, resolve=True)
    # beside a checkpoint; for an exported policy (maybe inside the installed package) in the working directory
    home = policy.path.parent / "eval" if isinstance(policy, CheckpointPolicy) else Path("eval") / policy.name
    out = Path(cfg.out) if cfg.out else home / str(terrain["name"])
    label = f"{policy.config.env.robot.name}, {policy.name} (iteration {policy.iteration})"
    tables: dict[str, list[dict[str, Any]]] = {}
    if cfg.traversability.enabled:
        t = cfg.traversability
        env = traversability_env(
            policy,
            terrain,
            int(t.robots_per_tile),
            float(t.forward_command),
            list(t.lateral_command),
            device,
            int(cfg.seed),
            float(t.get("facing", 0.0)),
        )
        tables["traversability"] = run_traversability(env, policy, t.steps)
        eval_report.write_table(tables["traversability"], out / "traversability")
        eval_report.plot_traversability(
            tables["traversability"], out / "traversability.png", f"traversability on '{terrain['name']}': {label}"
        )
    if cfg.tracking.enabled:
        t = cfg.tracking
        env, commands = tracking_env(policy, int(t.num_commands), int(t.repeats), device, int(cfg.seed))
        per_robot = run_tracking(env, policy, commands, int(t.steps), int(t.settle_steps))
        tables["tracking"] = tracking_table(per_robot, list(t.bins))
        eval_report.write_table(tables["tracking"], out / "tracking")
        eval_report.plot_tracking(per_robot, tables["tracking"], out / "tracking.png", f"flat-ground tracking: {label}")
    for name, table in tables.items():
        print(f"\n## {name}  ({out / name}.csv)\n\n{eval_report.markdown(table)}")
    return tables


@hydra.main(config_path=CONF_DIR, config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    evaluate(cfg)


if __name__ == "__main__":
    main()
