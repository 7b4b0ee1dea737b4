"""The curriculum's pictures of a training run, drawn on a worker thread.

Every `curriculum_image_interval` iterations a run writes where its robots are on the terrain grid and how many
stand on each (type, level): the paper's curriculum figure. Drawing the pair takes ~1 s of host time (measured
on an H100 host: 0.9-1.4 s each, 6.5 s of a 1500-iteration A1 rough run), during which the GPU would wait for
the next rollout. So the training thread only copies the state the pictures need (the robots' positions and
the level histogram, a few KB) and a single worker thread draws them while training goes on. A picture that
fails to draw raises in the training thread, at the next submit or at close; none is dropped silently.
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

from leggedrl.runtime.run_logger import RunLogger


class CurriculumPictures:
    """`submit(env, iteration)` snapshots the curriculum and queues its two PNGs under `<run_dir>/curriculum/`;
    the logger gets each picture once it is drawn (W&B shows them; the other loggers keep the files)."""

    def __init__(self, run_dir: Path, logger: RunLogger):
        self.out = Path(run_dir) / "curriculum"
        self.logger = logger
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="curriculum_pictures")
        self._pending: list[tuple[int, Future]] = []

    def submit(self, env, iteration: int) -> None:
        ground = env.base_env.ground
        if not hasattr(ground, "level_histogram"):
            return  # flat ground: no levels
        self._log_finished()
        # copied here, on the training thread: the worker must not read state the next rollout changes
        xy = env.base_env.sim.qpos[:, :2].cpu().numpy()  # the sim's own state (valid in every step mode)
        histogram = ground.level_histogram().cpu().numpy()
        self._pending.append((iteration, self._pool.submit(self._draw, ground.grid, xy, histogram, iteration)))

    def _draw(self, grid, xy, histogram, iteration: int) -> tuple[Path, Path]:
        # imported here, on the worker: matplotlib's import (~0.4 s) stays out of every run's start-up
        from leggedrl.envs.terrain.render import render_level_distribution, render_terrain

        self.out.mkdir(parents=True, exist_ok=True)
        positions = render_terrain(
            grid,
            self.out / f"robots_{iteration:05d}.png",
            robot_xy=xy,
            title=f"{len(xy)} robots after {iteration} iterations",
        )
        levels = render_level_distribution(
            histogram, grid.type_names, self.out / f"levels_{iteration:05d}.png", title=f"iteration {iteration}"
        )
        return positions, levels

    def _log_finished(self, wait: bool = False) -> None:
        still = []
        for iteration, future in self._pending:
            if wait or future.done():
                positions, levels = future.result()  # a drawing error surfaces here
                self.logger.log_image(iteration, "curriculum/robots", positions)
                self.logger.log_image(iteration, "curriculum/levels", levels)
            else:
                still.append((iteration, future))
        self._pending = still

    def close(self) -> None:
        """Wait for the pictures still being drawn (the run's last among them) and log them."""
        try:
            self._log_finished(wait=True)
        finally:
            self._pool.shutdown(wait=True)
