"""Watch a trained policy: `python -m leggedrl.play checkpoint=PATH command=[1.0,0,0] video=walk.mp4`, or a
shipped one without training: `python -m leggedrl.play policy=a1_rough` (leggedrl/policies/; an export folder
works too; the ONNX network runs through onnxruntime).

Runs the deterministic policy (the action mean) under nominal conditions (leggedrl/tools/policy.py): no
noise, no pushes, fixed commands, robots that fall are reset where they started. Records world 0 from
a camera tracking its base. Options (conf/play.yaml): num_envs, terrain=<preset> (default: the run's
own), tile=[row,col] (start every robot at that tile's centre), steps, video, png, device.

Headless rendering uses MUJOCO_GL=egl where EGL loads, unless MUJOCO_GL is set (osmesa: Mesa's software
renderer).
"""

from __future__ import annotations

# The GL backend is fixed when mujoco is first imported, so it is chosen before any other import: EGL
# where it loads, else MuJoCo's default (tools/headless_gl.py).
from leggedrl.tools.headless_gl import prefer_egl

prefer_egl()


import hydra  # noqa: E402
import torch  # noqa: E402
from omegaconf import DictConfig, OmegaConf  # noqa: E402

from leggedrl import CONF_DIR  # noqa: E402
from leggedrl.runtime.build import make_env  # noqa: E402
from leggedrl.runtime.utils import resolve_device  # noqa: E402
from leggedrl.tools.policy import (  # noqa: E402
    act,
    fixed_commands,
    freeze_terrain_levels,
    load_any,
    nominal_env_config,
    place_on_tiles,
)
from leggedrl.tools.video import VideoWriter, WorldCamera, save_png  # noqa: E402


def play(cfg: DictConfig) -> dict[str, float]:
    """Run `cfg.steps` policy steps, writing the video (and PNG); returns a short summary."""
    if int(cfg.steps) < 1:
        raise ValueError(f"steps={cfg.steps} is invalid: it must be >= 1")
    device = resolve_device(cfg.device)
    policy = load_any(cfg.checkpoint, cfg.get("policy"), device, privileged=True)  # a teacher runs here too
    terrain = OmegaConf.to_container(cfg.terrain, resolve=True) if cfg.get("terrain") else None
    env_cfg = nominal_env_config(policy.config, int(cfg.num_envs), terrain, fixed_commands(cfg.command))
    env = make_env(env_cfg, device, noise=False)
    base = env.base_env
    if cfg.tile is not None:
        row, col = (int(v) for v in cfg.tile)
        n = base.num_envs
        place_on_tiles(base, torch.full((n,), row), torch.full((n,), col))
    else:
        freeze_terrain_levels(base)

    td = env.reset()
    velocity = torch.zeros(3, device=device)
    falls = torch.zeros((), device=device)
    radius = None if cfg.terrain_radius is None else float(cfg.terrain_radius)
    camera = WorldCamera(
        base,
        env_cfg.env.robot,
        env_cfg.env.physics,
        width=int(cfg.width),
        height=int(cfg.height),
        terrain_radius=radius,
    )
    with camera, VideoWriter(cfg.video, fps=1.0 / base.dt) as video:
        video.add(frame := camera.frame())
        for _ in range(int(cfg.steps)):
            with torch.no_grad():
                td["action"] = act(policy, td)  # a recurrent policy's state rides along in td
            stepped, td = env.step_and_maybe_reset(td)
            velocity += torch.cat([base.state.base_lin_vel[:, :2], base.state.base_ang_vel[:, 2:]], dim=1).mean(0)
            falls += stepped["next", "terminated"].sum()
            video.add(frame := camera.frame())
    if cfg.png:
        save_png(frame, cfg.png)
    mean = (velocity / int(cfg.steps)).tolist()
    return {
        "frames": video.frames,
        "fps": 1.0 / base.dt,
        "mean_vx": mean[0],
        "mean_vy": mean[1],
        "mean_yaw_rate": mean[2],
        "falls": float(falls),
    }


@hydra.main(config_path=CONF_DIR, config_name="play", version_base="1.3")
def main(cfg: DictConfig) -> None:
    summary = play(cfg)
    print(
        f"wrote {cfg.video}: {summary['frames']} frames at {summary['fps']:g} fps"
        + (f", last frame {cfg.png}" if cfg.png else "")
    )
    print(
        f"command {list(cfg.command)}; measured mean vx {summary['mean_vx']:.3f} m/s, vy {summary['mean_vy']:.3f}"
        f" m/s, yaw rate {summary['mean_yaw_rate']:.3f} rad/s over all robots; {summary['falls']:.0f} falls"
    )


if __name__ == "__main__":
    main()
