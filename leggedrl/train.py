"""Train a legged-robot locomotion policy with PPO: `python -m leggedrl.train robot=a1 terrain=flat`.

The story of a run, in order:
  1. compose the config (Hydra) and pick the device;
  2. build the env (MuJoCo Warp worlds + TorchRL transforms);
  3. build the training graph (actor, critic, value estimator, PPO loss, optimizer, LR schedule);
  4. optionally resume from a checkpoint;
  5. loop: collect a rollout -> advantages -> PPO update -> log -> checkpoint.

Under torchrun (`torchrun --nproc_per_node=N -m leggedrl.train ...`) every rank runs this same story
on its own device with its own `num_envs` robots and seed `seed + rank`; gradients and the KL are
averaged over the ranks every minibatch (leggedrl/distributed.py), and rank 0 alone logs and saves.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from leggedrl.runtime import checkpoint as ckpt
from leggedrl.runtime import distributed
from leggedrl.runtime.build import make_collector, make_env, make_training_graph, validate
from leggedrl.runtime.config import apply_robot_overrides
from leggedrl.runtime.run_logger import RunLogger
from leggedrl.runtime.stop_signal import StopSignal
from leggedrl.runtime.utils import seed_everything, synchronize


def train(cfg: DictConfig, run_dir: Path) -> dict[str, float]:
    """Run `cfg.max_iterations` PPO iterations; returns the last iteration's metrics."""
    validate(cfg)
    cfg = apply_robot_overrides(cfg)  # the robot's reward / height-scan settings, also in the checkpoint
    device = distributed.init(cfg.device)  # this rank's device; without torchrun: resolve_device
    rank, main_rank = distributed.rank(), distributed.is_main()
    seed = int(cfg.seed) + rank
    seed_everything(seed)

    env = make_env(cfg, device, seed=int(cfg.env.seed) + rank)
    # buffer sizes a probe chose (env.buffers.*=auto) go into the run's config: checkpoints replay them
    cfg.env.buffers.nconmax, cfg.env.buffers.njmax = env.base_env.sim.buffers.nconmax, env.base_env.sim.buffers.njmax
    sync = (
        dict(grad_sync=distributed.average_gradients, kl_sync=distributed.all_reduce_mean_)
        if distributed.active()
        else {}
    )
    graph = make_training_graph(cfg, env, device, seed=seed, **sync)
    start_iteration = 0
    if cfg.resume:
        # on the CPU: load_state_dict puts each tensor on its owner's device, and generator states
        # must stay CPU byte tensors (Generator.set_state refuses CUDA ones)
        start_iteration = restore(ckpt.load(cfg.resume, map_location="cpu"), graph, env, restore_rng=main_rank)
        if not main_rank:  # the checkpoint holds rank 0's random streams: draw fresh ones here
            reseed(graph, env, seed + distributed.world_size() * start_iteration)
    distributed.broadcast_parameters(graph.loss)  # every rank starts from rank 0's parameters
    collector = make_collector(cfg, env, graph.actor, device)
    logger = RunLogger(
        cfg.logger,
        run_dir,
        OmegaConf.to_container(cfg, resolve=True, enum_to_str=True),
        int(cfg.max_iterations),
        start_iteration,
        enabled=main_rank,
    )

    frames_per_iteration = int(cfg.num_steps_per_env) * int(cfg.num_envs) * distributed.world_size()
    metrics: dict[str, float] = {}
    batches = iter(collector)
    with StopSignal() as stop:
        try:
            for iteration in range(start_iteration, int(cfg.max_iterations)):
                metrics = run_iteration(
                    cfg, env, graph, collector, batches, logger, run_dir, device, frames_per_iteration, iteration
                )
                last = iteration == int(cfg.max_iterations) - 1
                stopping = not last and stop.requested(device)
                if main_rank and ((iteration + 1) % int(cfg.save_interval) == 0 or last or stopping):
                    save(run_dir / f"model_{iteration + 1}.pt", graph, env, cfg, iteration + 1)
                if stopping:
                    print(f"stop requested: checkpoint of iteration {iteration + 1} written, exiting", flush=True)
                    break
        finally:
            logger.close()
            collector.shutdown()
            distributed.shutdown()
    return metrics


def run_iteration(cfg, env, graph, collector, batches, logger, run_dir, device, frames, iteration):
    """Collect a rollout -> advantages -> PPO update -> log; returns the iteration's metrics."""
    t0 = _now(device)
    batch = next(batches)
    t1 = _now(device)
    graph.value_estimator(batch)
    losses = graph.update(batch.reshape(-1))
    collector.update_policy_weights_()
    t2 = _now(device)

    metrics = iteration_metrics(env, graph, losses, t1 - t0, t2 - t1, frames, iteration)
    last = iteration == int(cfg.max_iterations) - 1
    if iteration % int(cfg.log_interval) == 0 or last:
        logger.log(iteration, metrics)
    logger.append_jsonl(iteration, metrics)
    if (
        distributed.is_main()
        and cfg.curriculum_image_interval
        and ((iteration + 1) % int(cfg.curriculum_image_interval) == 0 or last)
    ):
        save_curriculum_pictures(env, run_dir, iteration + 1, logger)
    return metrics


# How the per-rank episode statistics combine (distributed.reduce_stats; a single process keeps its own):
# these and the per-type overflow counts ("overflow_worlds/<type>") are summed, the rest averaged.
SUMMED_STATS = ("unstable_worlds", "overflow_worlds", "finished_episodes")


def _per_episode(key: str) -> bool:
    return key.startswith("rew_") or key in ("mean_return", "mean_episode_length")


def iteration_metrics(env, graph, losses, collect_s, learn_s, frames, iteration) -> dict[str, float]:
    stats = env.base_env.pop_episode_stats()
    overflow_types = tuple(k for k in stats if k.startswith("overflow_worlds/"))
    stats = distributed.reduce_stats(
        stats, sum_keys=SUMMED_STATS + overflow_types, count_key="finished_episodes", counted=_per_episode
    )
    losses = distributed.reduce_stats(losses)  # mean over the ranks
    metrics = {
        "perf/total_fps": frames / max(collect_s + learn_s, 1e-9),
        "perf/collection_fps": frames / max(collect_s, 1e-9),
        "perf/collection_time": collect_s,
        "perf/learning_time": learn_s,
        "perf/iteration_time": collect_s + learn_s,
        "perf/total_timesteps": frames * (iteration + 1),
        "loss/surrogate": losses["loss_objective"],
        "loss/value_function": losses["loss_critic"],
        "loss/entropy": losses["loss_entropy"],
        "policy/kl": losses["kl"],
        "policy/clip_fraction": losses["clip_fraction"],
        "policy/learning_rate": float(graph.optimizer.param_groups[0]["lr"]),  # a tensor with cuda_graph
        "policy/mean_std": float(_action_std(graph.actor).mean()),
        "sim/unstable_worlds": stats.pop("unstable_worlds"),
        "sim/overflow_worlds": stats.pop("overflow_worlds"),
        **{f"sim/{k}": stats.pop(k) for k in overflow_types},
        "train/finished_episodes": stats.pop("finished_episodes"),
    }
    if "mean_return" in stats:
        metrics["train/mean_reward"] = stats.pop("mean_return")
        metrics["train/mean_episode_length"] = stats.pop("mean_episode_length")
    metrics.update({f"episode/{k}": v for k, v in stats.items()})
    return metrics


def _action_std(actor) -> torch.Tensor:
    for name, p in actor.named_parameters():
        if name.endswith("state_independent_scale"):
            return p.detach()
    raise AttributeError("actor has no state-independent scale parameter")


def save(path: Path, graph, env, cfg: DictConfig, iteration: int) -> None:
    ckpt.save_atomic(
        {
            "iteration": iteration,
            "actor": graph.actor.state_dict(),
            "critic": graph.critic.state_dict(),
            "optimizer": _plain_lr(graph.optimizer.state_dict()),
            "lr_scheduler": graph.lr_scheduler.state_dict() if graph.lr_scheduler else None,
            "update_generator": graph.update.generator.get_state(),
            "env_generator": env.base_env.generator.get_state(),
            "ground": env.base_env.ground.state_dict(),  # the terrain curriculum's levels
            "rng": ckpt.rng_state(),
            "config": OmegaConf.to_container(cfg, resolve=True, enum_to_str=True),
        },
        path,
    )


def _plain_lr(optimizer_state: dict) -> dict:
    """The learning rate as a float and `capturable` off, also where the CUDA-graph update keeps the LR
    on the device (algo/update=cuda_graph), so a checkpoint resumes under either update."""
    for group in optimizer_state["param_groups"]:
        group["lr"] = float(group["lr"])
        group["capturable"] = False
    return optimizer_state


def restore(state: dict, graph, env, restore_rng: bool = True) -> int:
    """Load a checkpoint into the training graph; returns the iteration to continue from.

    The learning rate lives in the optimizer's state, so it resumes where it was (rsl_rl v1.0.2
    snapped it back to the initial value, rsl_rl #221). `restore_rng=False` leaves the random
    generators and the curriculum's levels alone (ranks other than 0: the checkpoint holds rank 0's).
    The levels come back only where the env has as many robots as the run that saved them;
    call this before the env's first reset, so every robot starts on its restored tile.
    """
    graph.actor.load_state_dict(state["actor"])
    graph.critic.load_state_dict(state["critic"])
    graph.optimizer.load_state_dict(state["optimizer"])
    if graph.lr_scheduler is not None and state.get("lr_scheduler"):
        graph.lr_scheduler.load_state_dict(state["lr_scheduler"])
    if restore_rng:
        graph.update.generator.set_state(state["update_generator"])
        env.base_env.generator.set_state(state["env_generator"])
        ckpt.set_rng_state(state["rng"])
        _restore_ground(state.get("ground"), env.base_env.ground)
    return int(state["iteration"])


def _restore_ground(saved: dict | None, ground) -> None:
    if not saved:  # a plane, or a checkpoint from before the levels were saved
        if ground.state_dict():
            print(
                "the checkpoint holds no terrain levels (saved before they were kept); "
                "the robots start from fresh levels",
                flush=True,
            )
        return
    try:
        ground.load_state_dict(saved)
    except ValueError as err:  # e.g. resumed with another num_envs: the robots start from fresh levels
        print(f"terrain curriculum not restored ({err}); the robots start from fresh levels", flush=True)


def reseed(graph, env, seed: int) -> None:
    """Fresh random streams (global, env, update) from `seed`."""
    seed_everything(seed)
    env.base_env.generator.manual_seed(seed)
    graph.update.generator.manual_seed(seed)


def save_curriculum_pictures(env, run_dir: Path, iteration: int, logger: RunLogger) -> None:
    """Where the robots are on the terrain grid, and robots per (type, level) (the paper's figure)."""
    ground = env.base_env.ground
    if not hasattr(ground, "level_histogram"):
        return  # flat ground: no levels
    from leggedrl.envs.terrain.render import render_level_distribution, render_terrain

    out = run_dir / "curriculum"
    out.mkdir(parents=True, exist_ok=True)
    xy = env.base_env.sim.qpos[:, :2].cpu().numpy()  # the sim's own state (valid in every step mode)
    positions = render_terrain(
        ground.grid,
        out / f"robots_{iteration:05d}.png",
        robot_xy=xy,
        title=f"{len(xy)} robots after {iteration} iterations",
    )
    levels = render_level_distribution(
        ground.level_histogram(),
        ground.grid.type_names,
        out / f"levels_{iteration:05d}.png",
        title=f"iteration {iteration}",
    )
    logger.log_image(iteration, "curriculum/robots", positions)
    logger.log_image(iteration, "curriculum/levels", levels)


def _now(device: torch.device) -> float:
    synchronize(device)
    return time.perf_counter()


@hydra.main(config_path="../conf", config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> float:
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    metrics = train(cfg, run_dir)
    # The return value lets Hydra sweepers (e.g. Optuna) optimise the final reward.
    return metrics.get("train/mean_reward", -math.inf)


if __name__ == "__main__":
    if int(os.environ.get("RANK", 0)) > 0:
        # Ranks other than 0 write nothing: no run directory, no .hydra/ files, no log file of their own.
        sys.argv += ["hydra.run.dir=.", "hydra.output_subdir=null", "hydra/job_logging=disabled"]
    main()
