"""Watch a policy live and steer it: `python -m leggedrl.view checkpoint=PATH` (or `policy=a1_rough`).

The checkpoint's deterministic policy runs a few worlds under nominal conditions (leggedrl/tools/policy.py)
at about real time, on the run's terrain. The velocity command is read from the viewer every step, for
all worlds alike; falls are reset as in play. Two viewers (conf/view.yaml `viewer=`):

- `viser` (default): a 3D scene served to a browser (pip install viser), so it works from a remote GPU
  machine through an SSH tunnel. Sliders set vx, vy and the yaw rate; a picker chooses the world shown.
- `mujoco`: MuJoCo's own window (needs a local display); the arrow keys change vx and the yaw rate.

Both draw a CPU `MjData` of the env's model (robot + the env's own ground) with world i's `qpos` and the
forward kinematics (`mj_kinematics`) applied, as leggedrl/tools/video.py does for its camera.
"""

from __future__ import annotations

import copy
import logging
import os
import sys
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import hydra
import mujoco
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from leggedrl.runtime.build import make_env
from leggedrl.runtime.utils import resolve_device
from leggedrl.tools.policy import (
    COMMAND_KEYS,
    fixed_commands,
    freeze_terrain_levels,
    load_any,
    nominal_env_config,
    place_on_tiles,
)
from leggedrl.tools.video import ROBOT_RGBA
from leggedrl.tools.viser_scene import ViserScene

log = logging.getLogger(__name__)
CONF_DIR = Path(__file__).resolve().parents[2] / "conf"
VIEWERS = ("viser", "mujoco")
CAMERA_OFFSET = np.array([-1.8, -1.8, 1.5])  # [m] from the robot's base, for a client that connects
# MuJoCo viewer keys (GLFW codes) -> (command index, change): up/down vx, left/right yaw rate.
ARROW_KEYS = {265: (0, 0.1), 264: (0, -0.1), 263: (2, 0.1), 262: (2, -0.1)}


class PolicyLoop:
    """The policy stepping `num_envs` worlds, with a command and a followed world set from outside.

    `command` and `world` may be assigned from another thread (a GUI callback) at any time; `step()`
    writes the command into every world's command buffer before the policy acts, so the next
    observation carries it. Commands are never resampled (nominal conditions), so it holds.
    """

    def __init__(self, cfg: DictConfig):
        self.device = resolve_device(cfg.device)
        self.policy = load_any(cfg.checkpoint, cfg.get("policy"), self.device)
        terrain = OmegaConf.to_container(cfg.terrain, resolve=True) if cfg.get("terrain") else None
        self.env_cfg = nominal_env_config(self.policy.config, int(cfg.num_envs), terrain, fixed_commands(cfg.command))
        self.env = make_env(self.env_cfg, self.device, noise=False)
        self.base = self.env.base_env
        if cfg.tile is not None:
            row, col = (int(v) for v in cfg.tile)
            n = self.base.num_envs
            place_on_tiles(self.base, torch.full((n,), row), torch.full((n,), col))
        else:
            freeze_terrain_levels(self.base)
        self.command = tuple(float(v) for v in cfg.command)
        self.world = 0
        self.steps = 0
        self.lock = threading.Lock()  # one step at a time (a GUI "reset" button runs in another thread)
        self.td = self.env.reset()
        self.acted_on = self.td["observation"]

    @property
    def dt(self) -> float:
        return float(self.base.dt)

    def set_world(self, world: int) -> None:
        if not 0 <= world < self.base.num_envs:
            raise ValueError(f"world={world} is not one of the env's worlds 0..{self.base.num_envs - 1}")
        self.world = world

    def step(self) -> None:
        """Command in, one policy step, fallen robots reset."""
        with self.lock, torch.no_grad():
            command = torch.tensor(self.command, dtype=torch.float32, device=self.device)
            self.base.commands.values[:, :3] = command  # what the env rewards and observes from now on
            # ... and what the policy sees already now, also in a world just reset (a reset draws the
            # initial command). The policy's input is the env's observation layout (load_policy).
            observation = self.td["observation"]
            observation[:, self.base.obs_layout["commands"]] = command * self.base.command_obs_scale
            self.td["action"] = self.policy.mean(observation)
            self.acted_on = observation
            _, self.td = self.env.step_and_maybe_reset(self.td)
            self.base.commands.values[:, :3] = command  # over the initial command a reset in the step drew
            self.steps += 1

    def reset(self) -> None:
        with self.lock:
            self.td = self.env.reset()

    def qpos(self) -> np.ndarray:
        """The followed world's generalized positions (float64, for MuJoCo)."""
        return self.base.sim.qpos[self.world].detach().cpu().numpy().astype(np.float64)

    def measured_velocity(self) -> tuple[float, float, float]:
        """The followed world's base vx, vy [m/s] (base frame) and yaw rate [rad/s]."""
        lin, ang = self.base.state.base_lin_vel[self.world], self.base.state.base_ang_vel[self.world]
        return float(lin[0]), float(lin[1]), float(ang[2])

    def commanded(self) -> tuple[float, float, float]:
        """The followed world's command buffer: what the env rewards and observes."""
        return tuple(float(v) for v in self.base.commands.velocity[self.world])

    def observed_command(self) -> tuple[float, float, float]:
        """The command in the observation the policy last acted on (followed world, unscaled)."""
        layout = self.base.obs_layout["commands"]
        observed = self.acted_on[self.world, layout] / self.base.command_obs_scale
        return tuple(float(v) for v in observed)

    def render_model(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """A copy of the env's CPU model (robot + ground, one world), robot painted as in videos, and a
        data to pose it with. A copy: MuJoCo's viewer lets its user edit the model it shows."""
        model = copy.copy(self.base.sim.mj_model)
        model.geom_rgba[model.geom_bodyid != 0] = ROBOT_RGBA
        return model, mujoco.MjData(model)

    def command_bounds(self) -> list[tuple[float, float]]:
        """Per command: the range the policy was trained on, widened to hold 0 and the initial command."""
        ranges = self.policy.config.env.commands.ranges
        return [
            (min(float(ranges[k][0]), 0.0, c), max(float(ranges[k][1]), 0.0, c))
            for k, c in zip(COMMAND_KEYS, self.command)
        ]


def run_paced(step: Callable[[], None], dt: float, real_time: bool, keep_going: Callable[[], bool]) -> None:
    """Call `step` while `keep_going()`, at most once per `dt` when `real_time` (never catching up)."""
    deadline = time.perf_counter()
    while keep_going():
        step()
        if real_time:
            deadline += dt
            lag = deadline - time.perf_counter()
            if lag > 0:
                time.sleep(lag)
            else:  # slower than real time: carry on from now rather than rushing to catch up
                deadline = time.perf_counter()


class ViserViewer:
    """The viser server, its GUI bound to a PolicyLoop, and the scene it keeps up to date."""

    def __init__(self, cfg: DictConfig, loop: PolicyLoop | None = None):
        try:
            import viser
        except ImportError as error:
            raise RuntimeError("viewer=viser needs viser: pip install viser (or pip install -e '.[view]')") from error
        self.cfg = cfg
        self.loop = loop if loop is not None else PolicyLoop(cfg)
        self.server = viser.ViserServer(host=str(cfg.host), port=int(cfg.port), verbose=False)
        try:
            self.server.scene.set_up_direction("+z")
            model, data = self.loop.render_model()
            radius = None if cfg.terrain_radius is None else float(cfg.terrain_radius)
            self.scene = ViserScene(self.server, model, data, self.loop.base.info.base_body_id, radius)
            self._add_gui()
            self._last_base = self.scene.show(self.loop.qpos())
        except Exception:
            self.server.stop()  # its threads would outlive the error
            raise
        self.server.on_client_connect(self._aim_camera)
        self.stopped = threading.Event()
        self.idle = threading.Event()  # set while no run() is in progress
        self.idle.set()

    @property
    def url(self) -> str:
        return f"http://{self.server.get_host()}:{self.server.get_port()}"

    def _add_gui(self) -> None:
        gui, loop = self.server.gui, self.loop
        policy = loop.policy
        gui.add_markdown(f"**{policy.config.env.robot.name}**, `{policy.path.name}` (iteration {policy.iteration})")
        labels = ("vx [m/s]", "vy [m/s]", "yaw rate [rad/s]")
        self.sliders = [
            gui.add_slider(label, min=lo, max=hi, step=0.05, initial_value=value)
            for label, (lo, hi), value in zip(labels, loop.command_bounds(), loop.command)
        ]
        for slider in self.sliders:
            slider.on_update(lambda _event: self._read_command())
        stop = gui.add_button("stop (zero command)")
        stop.on_click(lambda _event: self._zero_command())
        self.world_picker = gui.add_dropdown("world", [str(i) for i in range(loop.base.num_envs)], initial_value="0")
        self.world_picker.on_update(lambda _event: loop.set_world(int(self.world_picker.value)))
        self.follow = gui.add_checkbox("camera follows", initial_value=bool(self.cfg.follow))
        reset = gui.add_button("reset robots")
        reset.on_click(lambda _event: loop.reset())
        self.readout = gui.add_markdown("")

    def _read_command(self) -> None:
        self.loop.command = tuple(float(s.value) for s in self.sliders)

    def _zero_command(self) -> None:
        self.loop.command = (0.0, 0.0, 0.0)
        for slider in self.sliders:
            slider.value = 0.0  # the page shows it

    def frame(self) -> None:
        """One policy step, then the scene and the readout."""
        self.loop.step()
        base = self.scene.show(self.loop.qpos())
        if self.follow.value:
            self._move_cameras(base - self._last_base)
        self._last_base = base
        if self.loop.steps % 10 == 0:  # 5 Hz is plenty for text
            vx, vy, yaw = self.loop.measured_velocity()
            self.readout.content = f"measured: vx {vx:+.2f} m/s, vy {vy:+.2f} m/s, yaw rate {yaw:+.2f} rad/s"

    def _aim_camera(self, client) -> None:
        """A new client's camera: behind and to the side of the followed robot, looking at it."""
        with client.atomic():  # viser moves look_at along with position, so position goes first
            client.camera.position = self._last_base + CAMERA_OFFSET
            client.camera.look_at = self._last_base

    def _move_cameras(self, shift: np.ndarray) -> None:
        """Carry every client's camera along with the robot, keeping the view the user chose."""
        if not np.any(shift):
            return
        for client in self.server.get_clients().values():
            client.camera.position = client.camera.position + shift  # viser shifts look_at with it

    def run(self, steps: int | None = None) -> None:
        """Step and show until `steps` policy steps ran, or `stop()` is called."""
        if steps is not None and steps < 1:
            raise ValueError(f"steps={steps} is invalid: it must be >= 1, or None to run until stopped")
        start = self.loop.steps

        def keep_going() -> bool:
            return not self.stopped.is_set() and (steps is None or self.loop.steps - start < steps)

        self.idle.clear()
        try:
            run_paced(self.frame, self.loop.dt, bool(self.cfg.real_time), keep_going)
        finally:
            self.idle.set()

    def stop(self) -> None:
        self.stopped.set()

    def close(self, timeout_s: float = 60.0) -> None:
        """Stop running (waiting for a run in another thread to finish its step), then the server."""
        self.stop()
        if not self.idle.wait(timeout_s):
            raise TimeoutError(f"the viewer's run() did not stop within {timeout_s} s")
        self.server.stop()


# ============================================================================================ mujoco
def run_mujoco_viewer(cfg: DictConfig) -> None:
    """MuJoCo's passive viewer on the followed world; arrow keys: up/down vx, left/right yaw rate."""
    import mujoco.viewer

    loop = PolicyLoop(cfg)
    model, data = loop.render_model()

    def on_key(key: int) -> None:
        if key in ARROW_KEYS:
            index, change = ARROW_KEYS[key]
            command = list(loop.command)
            command[index] = round(command[index] + change, 3)
            loop.command = tuple(command)
            log.info("command vx %.2f vy %.2f yaw rate %.2f", *loop.command)

    steps = None if cfg.steps is None else int(cfg.steps)
    with mujoco.viewer.launch_passive(model, data, key_callback=on_key) as window:
        window.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        window.cam.trackbodyid = loop.base.info.base_body_id
        window.cam.distance = 2.5

        def frame() -> None:
            loop.step()
            with window.lock():
                data.qpos[:] = loop.qpos()
                mujoco.mj_kinematics(model, data)
                mujoco.mj_comPos(model, data)  # the tracking camera aims at the base's subtree centre of mass
            window.sync()

        def keep_going() -> bool:
            return window.is_running() and (steps is None or loop.steps < steps)

        run_paced(frame, loop.dt, bool(cfg.real_time), keep_going)


def require_display(platform: str = sys.platform, environ: Mapping[str, str] = os.environ) -> None:
    """MuJoCo's window needs a display; without one GLFW fails after the policy and env are built and MuJoCo
    exits with only "could not initialize GLFW". Say so first, with the way that works headless."""
    if platform.startswith("linux") and not (environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY")):
        raise RuntimeError(
            "viewer=mujoco opens a window, and this machine has no display (DISPLAY and WAYLAND_DISPLAY are "
            "unset); use viewer=viser (the default: a web page, reachable through ssh -L PORT:localhost:PORT)"
        )


def view(cfg: DictConfig) -> None:
    """Run the viewer `cfg.viewer` until it is closed (or Ctrl-C, or `cfg.steps` policy steps)."""
    if cfg.viewer not in VIEWERS:
        raise ValueError(f"viewer={cfg.viewer!r} is not one of {VIEWERS}")
    if cfg.viewer == "mujoco":
        require_display()
        run_mujoco_viewer(cfg)
        return
    logging.getLogger("websockets").setLevel(logging.WARNING)  # one line per connection otherwise
    viewer = ViserViewer(cfg)
    port = viewer.server.get_port()
    print(f"viewer at {viewer.url} (from another machine: ssh -L {port}:localhost:{port} HOST, then open it)")
    try:
        viewer.run(None if cfg.steps is None else int(cfg.steps))
    except KeyboardInterrupt:
        pass
    finally:
        viewer.close()


# An absolute path: hydra resolves a relative one against the calling *module* under `python -m
# leggedrl.view` (leggedrl.tools -> a package "conf", which does not exist).
@hydra.main(config_path=str(CONF_DIR), config_name="view", version_base="1.3")
def main(cfg: DictConfig) -> None:
    view(cfg)


if __name__ == "__main__":
    main()
