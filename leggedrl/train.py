"""Train a legged-robot locomotion policy with PPO: `python -m leggedrl.train robot=a1 terrain=flat`.

The story of a run, in order:
  1. compose the config (Hydra); with `resume=`, find and read the checkpoint and check it fits the config
     (runtime/checkpoint.py), then pick the device;
  2. build the env (MuJoCo Warp worlds + TorchRL transforms);
  3. build the training graph (actor, critic, value estimator, PPO loss, optimizer, LR schedule);
  4. load the checkpoint's state into it when resuming;
  5. loop: collect a rollout -> advantages -> PPO update -> log -> checkpoint.

Exit status: 0 done; 75 stopped by SIGTERM / a first Ctrl-C / `time_limit_s` after writing a checkpoint
(resume it); 1 an error (a run that fails before its first iteration leaves no run directory). Everything
the run logs also goes to <run_dir>/train.log (docs/training.md).

Under torchrun (`torchrun --nproc_per_node=N -m leggedrl.train ...`) every rank runs this same story
on its own device with its own `num_envs` robots and seed `seed + rank`; gradients and the KL are
averaged over the ranks every minibatch (leggedrl/runtime/distributed.py), and rank 0 alone logs and saves.
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
import re
import shutil
import sys
import time
from pathlib import Path

PROCESS_START = time.perf_counter()  # the cold-start figure counts from here to the first iteration's end

# Training videos render offscreen; MuJoCo picks its GL backend when first imported (tools/video.py), so
# it is chosen before any other import: EGL where it loads, else MuJoCo's default (tools/headless_gl.py).
from leggedrl.tools.headless_gl import prefer_egl  # noqa: E402

prefer_egl()

import hydra  # noqa: E402
import torch  # noqa: E402
from hydra.core.hydra_config import HydraConfig  # noqa: E402
from omegaconf import DictConfig, OmegaConf  # noqa: E402
from tqdm.contrib.logging import logging_redirect_tqdm  # noqa: E402

from leggedrl.envs import precompile  # noqa: E402
from leggedrl.recurrent import ppo_batch, rollout_policy  # noqa: E402
from leggedrl.runtime import checkpoint as ckpt  # noqa: E402
from leggedrl.runtime import distributed  # noqa: E402
from leggedrl.runtime.build import make_collector, make_env, make_training_graph, validate  # noqa: E402
from leggedrl.runtime.config import apply_robot_overrides  # noqa: E402
from leggedrl.runtime.curriculum_pictures import CurriculumPictures  # noqa: E402
from leggedrl.runtime.run_logger import CONFIG_FILE, RunLogger  # noqa: E402
from leggedrl.runtime.stop_signal import EXIT_PREEMPTED, Preempted, StopSignal  # noqa: E402
from leggedrl.runtime.utils import seed_everything, synchronized_now  # noqa: E402
from leggedrl.tools.training_video import TrainingVideos  # noqa: E402

log = logging.getLogger("leggedrl.train")  # the same name under `python -m` (where __name__ is __main__)


PATH_SAFE_MAX_CHARS = 200  # a file system's name limit is 255 bytes; Hydra puts `<job num>_` in front


def _since_start() -> float:
    """Seconds since the process started (the start-up log lines: where a cold start's time goes)."""
    return time.perf_counter() - PROCESS_START


def path_safe(text: str) -> str:
    """`text` as one plain path component: `/` becomes `.`, anything but letters, digits and `._+-` `_`
    (Hydra's sweep subdir, conf/train.yaml: a list value such as [512,256] would bring `,` `[` `]`).

    A name over PATH_SAFE_MAX_CHARS (a multirun with many overrides) is cut and ends in a hash of the whole
    text, so that it stays unique and creatable; the run's full overrides are in its .hydra/overrides.yaml."""
    safe = re.sub(r"[^A-Za-z0-9._+-]", "_", text.replace("/", "."))
    if len(safe) <= PATH_SAFE_MAX_CHARS:
        return safe
    digest = hashlib.sha1(text.encode()).hexdigest()[:10]
    return f"{safe[: PATH_SAFE_MAX_CHARS - len(digest) - 2]}__{digest}"


OmegaConf.register_new_resolver("path_safe", path_safe, replace=True)


def train(cfg: DictConfig, run_dir: Path) -> dict[str, float]:
    """Run `cfg.max_iterations` PPO iterations; returns the last iteration's metrics.

    A stop requested by SIGTERM / a first Ctrl-C, or by `time_limit_s` seconds after the process started, ends the
    iteration, writes its checkpoint and raises Preempted (SystemExit with code 75, runtime/stop_signal.py).
    """
    if cfg.get("distill") is not None:  # +distill=student: teacher-student distillation instead of PPO
        from leggedrl.distillation import distill

        return distill(cfg, run_dir, since=PROCESS_START)
    # the checkpoint is found, read and checked against the config before anything is built
    cfg, resume_path, resume_state = load_resume(cfg, run_dir) if cfg.resume else (cfg, None, None)
    validate(cfg)
    cfg = apply_robot_overrides(cfg)  # the robot's reward / height-scan settings, also in the checkpoint
    device = distributed.init(cfg.device)  # this rank's device; without torchrun: resolve_device
    rank, main_rank = distributed.rank(), distributed.is_main()
    seed = int(cfg.seed) + rank
    seed_everything(seed)

    log.info("start-up: imports and config done %.1f s after the start", _since_start())
    env = make_env(cfg, device, seed=int(cfg.env.seed) + rank)
    log.info("start-up: env built (with its buffer probe) %.1f s after the start", _since_start())
    # buffer sizes a probe chose (env.buffers.*=auto) go into the run's config: checkpoints replay them
    cfg.env.buffers.nconmax, cfg.env.buffers.njmax = env.base_env.sim.buffers.nconmax, env.base_env.sim.buffers.njmax
    sync = (
        dict(grad_sync=distributed.average_gradients, kl_sync=distributed.all_reduce_mean_)
        if distributed.active()
        else {}
    )
    graph = make_training_graph(cfg, env, device, seed=seed, **sync)
    if cfg.get("init_actor") and resume_state is None:  # e.g. PPO fine-tuning of a distilled student
        from leggedrl.distillation import start_actor_from

        start_actor_from(cfg.init_actor, graph.actor, cfg)
    start_iteration = 0
    if resume_state is not None:
        # on the CPU: load_state_dict puts each tensor on its owner's device, and generator states
        # must stay CPU byte tensors (Generator.set_state refuses CUDA ones)
        try:
            start_iteration = restore(resume_state, graph, env, restore_rng=main_rank)
        except RuntimeError as err:  # e.g. a size mismatch the config comparison could not foresee
            raise ValueError(f"checkpoint {resume_path} does not fit this run's networks: {err}") from err
        if not main_rank:  # the checkpoint holds rank 0's random streams: draw fresh ones here
            reseed(graph, env, seed + distributed.world_size() * start_iteration)
    distributed.broadcast_parameters(graph.loss)  # every rank starts from rank 0's parameters
    collector = make_collector(cfg, env, rollout_policy(graph.actor, graph.critic), device)
    logger = RunLogger(
        cfg.logger,
        run_dir,
        OmegaConf.to_container(cfg, resolve=True, enum_to_str=True),
        int(cfg.max_iterations),
        start_iteration,
        enabled=main_rank,
    )

    videos = TrainingVideos.from_config(cfg, run_dir, device) if main_rank else None
    pictures = CurriculumPictures(run_dir, logger) if main_rank and cfg.curriculum_image_interval else None
    log.info("start-up: training graph, collector and logger built %.1f s after the start", _since_start())
    frames_per_iteration = int(cfg.num_steps_per_env) * int(cfg.num_envs) * distributed.world_size()
    metrics: dict[str, float] = {}
    stopped_at = None
    batches = iter(collector)
    with (
        StopSignal(cfg.get("time_limit_s"), since=PROCESS_START) as stop,  # SIGTERM, Ctrl-C, the time limit
        logging_redirect_tqdm(),  # log records go around the progress bar
    ):
        try:
            for iteration in range(start_iteration, int(cfg.max_iterations)):
                metrics = run_iteration(
                    cfg, env, graph, collector, batches, logger, pictures, device, frames_per_iteration, iteration
                )
                last = iteration == int(cfg.max_iterations) - 1
                if iteration == start_iteration:
                    log.info(
                        "first iteration done %.1f s after the start (MJWarp kernels: %d modules loaded in %.1f s,"
                        " %.1f s of it listing them; slowest %s)",
                        _since_start(),
                        precompile.TOTALS["modules"],
                        precompile.TOTALS["seconds"],
                        precompile.TOTALS["listing_seconds"],
                        ", ".join(f"{name} {sec:.1f} s" for sec, name in precompile.TOTALS["slowest"]) or "none",
                    )
                if videos is not None and (iteration + 1) % int(cfg.video_interval) == 0:
                    videos.record(iteration + 1, graph.actor, logger.metrics_logger)
                stopping = not last and stop.requested(device)
                path = run_dir / f"model_{iteration + 1}.pt"
                if main_rank and ((iteration + 1) % int(cfg.save_interval) == 0 or last or stopping):
                    save(path, graph, env, cfg, iteration + 1)
                if stopping:
                    stopped_at = path
                    log.warning(
                        "stopped on request: %s written; resume with resume=%s (exit code %d)",
                        path,
                        run_dir,
                        EXIT_PREEMPTED,
                    )
                    break
        finally:
            closing = time.perf_counter()
            if videos is not None:
                videos.close()
            if pictures is not None:
                pictures.close()  # the pictures still being drawn, the last iteration's among them
            logger.close()
            collector.shutdown()
            distributed.shutdown()
            # after this line the command leaves at once (exit_at_once), or through its error or stop
            log.info("shut down in %.1f s, %.1f s after the start", time.perf_counter() - closing, _since_start())
    if stopped_at is not None:
        raise Preempted(stopped_at)
    return metrics


def load_resume(cfg: DictConfig, run_dir: Path) -> tuple[DictConfig, Path, dict]:
    """`cfg.resume`'s checkpoint: (the run's config as the checkpoint had it, its path, its state)."""

    def refuse_a_student(path: Path, state: dict) -> None:  # a student's checkpoint has no critic to go on with
        if "teacher" in state:
            raise ValueError(
                f"resume={cfg.resume}: {path} is a distillation checkpoint; go on distilling with "
                f"+distill=student resume={cfg.resume}, or start PPO from its actor with init_actor={path}"
            )

    return ckpt.resume(cfg, run_dir, refuse_a_student)


def run_iteration(cfg, env, graph, collector, batches, logger, pictures, device, frames, iteration):
    """Collect a rollout -> advantages -> PPO update -> log; returns the iteration's metrics."""
    t0 = synchronized_now(device)
    batch = next(batches)
    t1 = synchronized_now(device)
    graph.value_estimator(batch)
    losses = graph.update(ppo_batch(batch, graph.actor))  # flat, or whole trajectories for a recurrent policy
    collector.update_policy_weights_()
    t2 = synchronized_now(device)

    metrics = iteration_metrics(env, graph, losses, t1 - t0, t2 - t1, frames, iteration)
    last = iteration == int(cfg.max_iterations) - 1
    if iteration % int(cfg.log_interval) == 0 or last:
        logger.log(iteration, metrics)
    logger.append_jsonl(iteration, metrics)
    if pictures is not None and ((iteration + 1) % int(cfg.curriculum_image_interval) == 0 or last):
        pictures.submit(env, iteration + 1)  # drawn on a worker thread while training goes on
    return metrics


# How the per-rank episode statistics combine (distributed.reduce_stats; a single process keeps its own):
# these, and the counts of COUNTED_STATS' prefixes (per overflow type, end reason, terrain type) are summed,
# the rest averaged.
SUMMED_STATS = (
    "unstable_worlds",
    "overflow_worlds",
    "hfield_overflow_at_fall",
    "finished_episodes",
    "staggered_episodes",
)
COUNTED_STATS = ("overflow_worlds/", "termination/", "top_level_episodes/", "top_level_crossed/")


def _per_episode(key: str) -> bool:
    return key.startswith("rew_") or key in ("mean_return", "mean_episode_length")


def iteration_metrics(env, graph, losses, collect_s, learn_s, frames, iteration) -> dict[str, float]:
    """The iteration's metrics under rsl_rl / Isaac Lab names (docs/training.md lists them)."""
    stats = env.base_env.pop_episode_stats()
    counted = tuple(k for k in stats if k.startswith(COUNTED_STATS))
    stats = distributed.reduce_stats(
        stats, sum_keys=SUMMED_STATS + counted, count_key="finished_episodes", counted=_per_episode
    )
    losses = distributed.reduce_stats(losses)  # mean over the ranks
    learning = {
        "Loss/surrogate": losses["loss_objective"],
        "Loss/value_function": losses["loss_critic"],
        "Loss/entropy": losses["loss_entropy"],
        "Policy/kl": losses["kl"],
        "Policy/clip_fraction": losses["clip_fraction"],
        "Policy/learning_rate": float(graph.optimizer.param_groups[0]["lr"]),  # a tensor with cuda_graph
        "Policy/mean_noise_std": float(_action_std(graph.actor).mean()),
    }
    return {**perf_metrics(collect_s, learn_s, frames, iteration), **learning, **episode_metrics(stats)}


def perf_metrics(collect_s: float, learn_s: float, frames: int, iteration: int) -> dict[str, float]:
    """An iteration's Perf/* metrics from its collection and learning times."""
    return {
        "Perf/total_fps": frames / max(collect_s + learn_s, 1e-9),
        "Perf/collection_fps": frames / max(collect_s, 1e-9),
        "Perf/collection_time": collect_s,
        "Perf/learning_time": learn_s,
        "Perf/iteration_time": collect_s + learn_s,
        "Perf/total_timesteps": frames * (iteration + 1),
    }


def episode_metrics(stats: dict[str, float]) -> dict[str, float]:
    """The env's episode statistics (`pop_episode_stats`) under their metric names."""
    metrics = {
        "Sim/unstable_worlds": stats.pop("unstable_worlds"),
        "Sim/overflow_worlds": stats.pop("overflow_worlds"),
        "Train/finished_episodes": stats.pop("finished_episodes"),
        # of them, those begun with a staggered step counter (a run's or a resume's first): cut short
        "Train/staggered_episodes": stats.pop("staggered_episodes"),
    }
    if "mean_return" in stats:
        metrics["Train/mean_reward"] = stats.pop("mean_return")
        metrics["Train/mean_episode_length"] = stats.pop("mean_episode_length")
    for key, value in stats.items():
        metrics[_metric_name(key)] = value
    # the share of the episodes on a type's top level that crossed it, where there were any
    for key, episodes in stats.items():
        if key.startswith("top_level_episodes/") and episodes > 0:
            kind = key.removeprefix("top_level_episodes/")
            metrics[f"Curriculum/top_level_success/{kind}"] = stats[f"top_level_crossed/{kind}"] / episodes
    return metrics


def _metric_name(stat: str) -> str:
    """An env statistic's metric name (rew_<term>, termination/<reason>, terrain_level[/<type>], ...)."""
    if stat.startswith("rew_"):
        return f"Episode_Reward/{stat.removeprefix('rew_')}"
    if stat.startswith("termination/"):
        return f"Episode_Termination/{stat.removeprefix('termination/')}"
    if stat.startswith("terrain_level"):
        return "Curriculum/terrain_levels" + stat.removeprefix("terrain_level")
    if stat.startswith("top_level_"):
        return f"Curriculum/{stat}"
    return f"Sim/{stat}" if stat.startswith(("overflow_worlds/", "hfield_overflow")) else f"Episode/{stat}"


def _action_std(actor) -> torch.Tensor:
    for name, p in actor.named_parameters():
        if name.endswith("state_independent_scale"):
            return p.detach()
    raise AttributeError("actor has no state-independent scale parameter")


def save(path: Path, graph, env, cfg: DictConfig, iteration: int) -> None:
    """A checkpoint assembled from its owners: the training graph, the env, the global random streams, the config."""
    ckpt.save_atomic(
        {
            "iteration": iteration,
            **graph.state_dict(),
            **env.base_env.state_dict(),
            "rng": ckpt.rng_state(),
            "config": OmegaConf.to_container(cfg, resolve=True, enum_to_str=True),
            # what resume_config=checkpoint continues from: overrides then reach interpolated entries
            "config_unresolved": OmegaConf.to_container(cfg, resolve=False, enum_to_str=True),
        },
        path,
    )


def restore(state: dict, graph, env, restore_rng: bool = True) -> int:
    """Load a checkpoint into the training graph and the env; returns the iteration to continue from.

    `restore_rng=False` leaves the random generators and the curriculum's levels alone (ranks other than 0:
    the checkpoint holds rank 0's). Call this before the env's first reset.
    """
    generators = {"update_generator": graph.update.generator, "env_generator": env.base_env.generator}
    state = ckpt.fit_generator_states(state, generators)  # a checkpoint of a run on another kind of device
    graph.load_state_dict(state, restore_rng=restore_rng)
    if restore_rng:
        env.base_env.load_state_dict(state)
        ckpt.set_rng_state(state["rng"])
    return int(state["iteration"])


def reseed(graph, env, seed: int) -> None:
    """Fresh random streams (global, env, update) from `seed`."""
    seed_everything(seed)
    env.base_env.generator.manual_seed(seed)
    graph.update.generator.manual_seed(seed)


@hydra.main(config_path="../conf", config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> float:
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        metrics = train(cfg, run_dir)
    except Preempted:
        raise
    except BaseException:
        if int(os.environ.get("RANK", 0)) == 0:  # the other ranks write into no directory of their own
            remove_if_unused(run_dir, str(cfg.run_name))
        raise
    # The return value lets Hydra sweepers (e.g. Optuna) optimise the final reward.
    return metrics.get("Train/mean_reward", -math.inf)


def remove_if_unused(run_dir: Path, run_name: str) -> bool:
    """Remove the run directory of a run that failed before its first iteration: what is there is only
    what the run itself writes before then (Hydra's files, the config, a logger's empty files), and
    `resume=latest` must not pick it. A directory holding anything else (a checkpoint, metrics.jsonl,
    files of the user's: `hydra.run.dir` may name any directory) is left alone."""
    own = {".hydra", "train.log", CONFIG_FILE, "wandb", "curriculum", run_name}  # run_name/: TensorBoard, CSV
    if not run_dir.is_dir() or run_dir.resolve() == Path.cwd().resolve():
        return False
    if any(entry.name not in own for entry in run_dir.iterdir()):
        return False
    root = logging.getLogger()
    for handler in list(root.handlers):  # Hydra's train.log handler: closed before its directory goes
        if isinstance(handler, logging.FileHandler) and Path(handler.baseFilename).parent == run_dir.resolve():
            root.removeHandler(handler)
            handler.close()
    shutil.rmtree(run_dir, ignore_errors=True)
    try:
        run_dir.parent.rmdir()  # <log_root>/<run_name>/ too, when this was its only run
    except OSError:
        pass
    print(f"the run failed before its first iteration: removed its directory {run_dir}", file=sys.stderr)
    return True


def exit_at_once(code: int = 0) -> None:
    """Leave without the interpreter's teardown. By now every run of the command (all of a multirun's) has written
    and closed what it writes; what the teardown does then, garbage-collecting the CUDA graphs, Warp's and MuJoCo's
    objects and torch's caches, writes nothing and took 4.6 s of a one-iteration CPU run here (the whole command 22.0
    s). On an H200 a rough run's process ended ~8 s after its last pictures (docs/benchmarks.md, 2026-12-25 14:07),
    before this existed. The log handlers and streams are flushed first."""
    logging.shutdown()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    if int(os.environ.get("RANK", 0)) > 0:
        # Ranks other than 0 write nothing: no run directory, no .hydra/ files, no log file of their own.
        sys.argv += ["hydra.run.dir=.", "hydra.output_subdir=null", "hydra/job_logging=disabled"]
    main()  # an error or a stop leaves through SystemExit with its exit code, past the line below
    exit_at_once()
