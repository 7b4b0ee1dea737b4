"""Videos of the policy during training: every `video_interval` iterations, a short clip of it walking.

The clip is filmed in a separate env of one world under nominal conditions (tools/policy.py: no noise or
pushes, a fixed command), never in the training worlds: their state, random streams and the captured
rollout stay exactly as without videos. The actor's mean action drives it (the parameters are shared, so
each clip shows the policy of that iteration). Each clip is written to `<run_dir>/videos/` as an MP4 and
handed to the metrics logger (W&B: `wandb.Video`; TensorBoard and CSV: TorchRL's `log_video`).

Rendering needs an offscreen OpenGL context (MUJOCO_GL=egl or osmesa, see tools/video.py) and imageio-ffmpeg;
without them the first clip logs a warning and videos are switched off: a run never stops for a picture.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

log = logging.getLogger(__name__)


class TrainingVideos:
    def __init__(
        self,
        cfg: DictConfig,
        run_dir: Path,
        device: torch.device,
        steps: int = 200,
        width: int = 480,
        height: int = 360,
        command: tuple[float, float, float] = (1.0, 0.0, 0.0),
    ):
        if steps < 1:
            raise ValueError(f"video.steps={steps} is invalid: it must be >= 1")
        self.cfg, self.run_dir, self.device = cfg, Path(run_dir), device
        self.steps, self.width, self.height = int(steps), int(width), int(height)
        self.command = tuple(float(v) for v in command)
        self._env = self._camera = self._mean = self._input_key = None
        self.enabled = True

    @classmethod
    def from_config(cls, cfg: DictConfig, run_dir: Path, device: torch.device) -> TrainingVideos | None:
        """None unless `cfg.video_interval` > 0."""
        if not int(cfg.get("video_interval") or 0):
            return None
        options: Mapping[str, Any] = OmegaConf.to_container(cfg.get("video") or {}, resolve=True)
        return cls(cfg, run_dir, device, **options)

    def _build(self, actor: torch.nn.Module) -> None:
        from leggedrl.runtime.build import actor_observation_key, make_env
        from leggedrl.tools.policy import action_mean, fixed_commands, freeze_terrain_levels, nominal_env_config
        from leggedrl.tools.video import WorldCamera

        config = OmegaConf.create(OmegaConf.to_container(self.cfg, resolve=True, enum_to_str=True))
        env_cfg = nominal_env_config(config, 1, None, fixed_commands(self.command))
        self._env = make_env(env_cfg, self.device, noise=False)
        freeze_terrain_levels(self._env.base_env)
        self._camera = WorldCamera(
            self._env.base_env, env_cfg.env.robot, env_cfg.env.physics, width=self.width, height=self.height
        )
        # what the run's actor reads: a teacher's the privileged entry, a recurrent one its state too (tools/policy.py)
        self._mean = action_mean(actor)
        self._input_key = actor_observation_key(config.algo, self._env)

    @torch.no_grad()
    def record(self, iteration: int, actor: torch.nn.Module, metrics_logger) -> Path | None:
        """Film `steps` policy steps; returns the MP4's path (None when videos are off)."""
        if not self.enabled:
            return None
        try:
            if self._env is None:
                self._build(actor)
            frames = self._film()
            path = self._write(frames, iteration)
        except Exception as error:  # no GL context, no ffmpeg, ...: say so once, keep training
            log.warning("training videos are off: %s: %s", type(error).__name__, error)
            self.enabled = False
            return None
        _log_video(metrics_logger, frames, iteration, path, fps=1.0 / self._env.base_env.dt)
        return path

    def _film(self) -> np.ndarray:
        from leggedrl.tools.policy import act_with

        td = self._env.reset()
        frames = [self._camera.frame()]
        for _ in range(self.steps):
            td["action"] = act_with(self._mean, self._input_key, td)
            _, td = self._env.step_and_maybe_reset(td)
            frames.append(self._camera.frame())
        return np.stack(frames)  # (T, H, W, 3) uint8

    def _write(self, frames: np.ndarray, iteration: int) -> Path:
        from leggedrl.tools.video import VideoWriter

        path = self.run_dir / "videos" / f"iteration_{iteration:05d}.mp4"
        with VideoWriter(path, fps=1.0 / self._env.base_env.dt) as video:
            for frame in frames:
                video.add(frame)
        return path

    def close(self) -> None:
        if self._camera is not None:
            self._camera.close()


def _log_video(metrics_logger, frames: np.ndarray, iteration: int, path: Path, fps: float) -> None:
    """The clip to the run's metrics logger, under `Video/policy`; a logger that cannot take it is skipped."""
    if metrics_logger is None:
        return
    from torchrl.record.loggers import WandbLogger

    try:
        if isinstance(metrics_logger, WandbLogger):
            import wandb

            metrics_logger.experiment.log({"Video/policy": wandb.Video(str(path), format="mp4")}, step=iteration)
        else:  # TorchRL's loggers take (batch, T, C, H, W) uint8
            video = torch.from_numpy(frames).permute(0, 3, 1, 2).unsqueeze(0)
            metrics_logger.log_video("Video/policy", video, step=iteration, fps=int(round(fps)))
    except Exception as error:  # e.g. TensorBoard without moviepy: the MP4 is in the run directory anyway
        log.warning(
            "the %s logger did not take the video (%s); it is at %s", type(metrics_logger).__name__, error, path
        )
