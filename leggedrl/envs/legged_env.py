"""LeggedEnv: a TorchRL `EnvBase` over `num_envs` MuJoCo Warp worlds of one legged robot.

One `_step` is one policy step (50 Hz): joint targets -> `decimation` physics substeps (one CUDA
graph) -> state read from zero-copy views -> commands, terminations, rewards, observation.
Episodes that end return their true final observation in `"next"`; TorchRL's `maybe_reset` then
calls `_reset` with the `"_reset"` mask and only those worlds are re-initialised.

The env owns no policy and knows nothing of learning.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import EnvBase

from leggedrl.envs import observations as obs_lib
from leggedrl.envs.actuators import resolve_drive
from leggedrl.envs.buffer_probe import overflow_advice
from leggedrl.envs.commands import VelocityCommands
from leggedrl.envs.critic_observations import CriticObservation
from leggedrl.envs.episode_stats import EpisodeStats
from leggedrl.envs.hfield_contacts import hfield_side_contacts_of
from leggedrl.envs.latency import make_delays
from leggedrl.envs.math_utils import quat_rotate_inverse, yaw_from_quat
from leggedrl.envs.randomization import PhysicsRandomizer, batched_model_fields, enabled_keys
from leggedrl.envs.rewards import RewardFunction
from leggedrl.envs.scene import build_scene
from leggedrl.envs.sim import FATAL_OVERFLOW_BITS, BufferSizes, Simulation
from leggedrl.envs.state import RobotState, column_view
from leggedrl.envs.terrain.ground import make_ground
from leggedrl.envs.terrain.ground_touch import GroundTouch, geom_orientations

log = logging.getLogger(__name__)

HFIELD_BIT = FATAL_OVERFLOW_BITS["hfield"]


class LeggedEnv(EnvBase):
    batch_locked = True

    def __init__(
        self,
        *,
        robot: Mapping[str, Any],
        terrain: Mapping[str, Any],
        num_envs: int,
        device: str | torch.device,
        seed: int,
        episode_length_s: float,
        decimation: int,
        physics: Mapping[str, Any],
        buffers: Mapping[str, int],
        commands: Mapping[str, Any],
        rewards: Mapping[str, Any],
        obs_scales: Mapping[str, float],
        domain_rand: Mapping[str, Any],
        init_state: Mapping[str, Any],
        clip_actions: float = 100.0,
        clip_observations: float = 100.0,
        height_scan: Mapping[str, Any] | None = None,
        random_initial_episode_length: bool = True,
        latency: Mapping[str, Any] | None = None,
        critic_observation: Mapping[str, Any] | None = None,
        compile_post_physics: bool = False,
    ):
        device = torch.device(device)
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if episode_length_s <= 0:
            raise ValueError(f"env.episode_length_s must be > 0, got {episode_length_s}")
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.num_envs = num_envs
        self.generator = torch.Generator(device=device)
        self.generator.manual_seed(int(seed))

        # ---- model + simulation
        self.ground = make_ground(terrain, num_envs, device, self.generator)
        self.drive = resolve_drive(robot)  # PD servos, the LSTM net, a DC motor (envs/actuators/drives.py)
        mj_model, info = build_scene(robot, physics, self.ground.add_to_spec)
        self.decimation = int(decimation)
        self.dt = self.decimation * float(physics["dt"])
        self.sim = Simulation(
            mj_model,
            num_envs,
            device,
            self.decimation,
            BufferSizes(**buffers),
            batched_fields=batched_model_fields(domain_rand, self.drive.torque_controlled),
            cuda_graphs=bool(physics.get("cuda_graphs", True)),
            broadphase=str(physics.get("broadphase", "auto")),
            compile_workers=physics.get("compile_workers"),
            cuda_output=str(physics.get("cuda_output", "auto")),
            hfield_side_contacts=hfield_side_contacts_of(physics),
            hfield_ccd_optimization_level=physics.get("hfield_ccd_optimization_level"),
        )
        self.info = info
        self._ground_touch = None  # base_contact=geometry: the test that writes _base_touch
        if info.touch_geoms:
            self._base_touch = torch.zeros(num_envs, dtype=torch.bool, device=device)
            self._ground_touch = GroundTouch(
                self.sim.data.geom_xpos,
                geom_orientations(self.sim.data),
                list(info.touch_geoms),
                list(info.touch_shapes),
                torch.tensor(info.touch_sizes),
                self.ground.surface_samples(),
                self._base_touch,
            )
        self.max_episode_length = math.ceil(episode_length_s / self.dt)
        self.episode_length_s = float(episode_length_s)
        self.random_initial_episode_length = random_initial_episode_length

        # ---- robot constants
        f32 = dict(dtype=torch.float32, device=device)
        self.num_joints = len(info.joint_names)
        self.default_joint_pos = torch.tensor(info.default_joint_pos, **f32)
        self.torque_limits = torch.tensor(info.torque_limits, **f32)
        self.soft_joint_limits = _soft_limits(info.joint_limits, float(robot["soft_dof_pos_limit"]), f32)
        self.action_scale = float(robot["action_scale"])
        self.init_height = float(robot["init_height"])
        self._qpos_idx = self.sim.joint_qpos_index(info.joint_names)
        self._qvel_idx = self.sim.joint_qvel_index(info.joint_names)
        self._foot_idx = _xyz_index(info.foot_sensor_adr, device)
        self._penalized_idx = _xyz_index(info.penalized_sensor_adr, device)
        self._termination_idx = _xyz_index(info.termination_sensor_adr, device)
        self._column_views = self._sim_column_views()
        # the rest are gathered (and copied) on every refresh of the state
        self._gathered_columns = {k: c for k, c in self._sim_columns().items() if k not in self._column_views}
        self.joint_targets = torch.zeros(num_envs, self.num_joints, **f32)
        self.clip_actions = float(clip_actions)
        self.clip_observations = float(clip_observations)
        self.gravity_dir = torch.tensor([0.0, 0.0, -1.0], **f32).expand(num_envs, 3)
        # the base's orientation at every reset, facing +x as legged_gym's (on the device once, not per reset)
        self.spawn_quat = torch.tensor([1.0, 0.0, 0.0, 0.0], **f32)

        # ---- task
        self.commands = VelocityCommands(commands, num_envs, device, self.generator)
        self.resample_steps = max(1, round(float(commands["resampling_time_s"]) / self.dt))
        self.reward_cfg = dict(rewards)
        scales = dict(rewards["scales"])
        self.reward_fn = RewardFunction(scales, self.dt, bool(rewards["only_positive_rewards"]), num_envs, device)
        self.domain_rand = dict(domain_rand)
        self.init_state = dict(init_state)
        # the initial state's uniform draws, as low + span * U(0, 1) per column: the spawn offset in [-1, 1]
        # (times the ground's xy noise), the joints' scale of the default pose, the base's 6-d velocity
        lo, hi = (float(x) for x in self.init_state["joint_pos_scale_range"])
        v = float(self.init_state["base_vel_range"])
        j = self.num_joints
        self._init_low = torch.tensor([-1.0] * 2 + [lo] * j + [-v] * 6, **f32)
        self._init_span = torch.tensor([2.0] * 2 + [hi - lo] * j + [2 * v] * 6, **f32)
        self.push_interval = max(1, round(float(domain_rand["push_interval_s"]) / self.dt))
        self._setup_height_scan(height_scan)
        self.obs_layout = obs_lib.observation_layout(self.num_joints, self.num_height_points)
        obs_dim = max(s.stop for s in self.obs_layout.values())
        self.obs_scale = obs_lib.observation_scale(self.obs_layout, obs_scales).to(device)
        self.command_obs_scale = self.obs_scale[self.obs_layout["commands"]]  # vx, vy, yaw rate (the viewer)

        # ---- actuation, with the optional per-world latency (leggedrl/envs/latency.py; None where off)
        delays = make_delays(latency, num_envs, self.num_joints, obs_dim, device, self.generator)
        self.action_delay, self.observation_delay = delays
        self.actuator_net = self._make_actuator_net()
        if self.action_delay is not None:  # the targets change within the decimation loop: set per substep
            hook = self.action_delay.substep_hook(self.joint_targets, self.sim.ctrl, drive=self.sim.before_substep)
            self.sim.set_substep_hook(hook)

        # ---- state buffers (preallocated; the step writes into them)
        n, j = num_envs, self.num_joints
        zeros = lambda *shape: torch.zeros(*shape, **f32)  # noqa: E731
        self.obs_buf = zeros(n, obs_dim)
        self._action_in = zeros(n, j)
        self._reward_out = zeros(n, 1)
        flag = lambda: torch.zeros(n, 1, dtype=torch.bool, device=device)  # noqa: E731
        self._terminated_out, self._truncated_out, self._done_out = flag(), flag(), flag()
        self._bind_state()
        if self.has_height_scan:
            self._bind_height_scan()
        # the env's own Warp kernels (the height scan, the ground-touch test) compile beside MJWarp's: after them,
        # one by one on the first step, they added their whole compile time to a cold start
        own_kernels = [f for f in (self._ground_touch, self._measure_heights) if f is not None]
        self.sim.compile_kernels(*own_kernels)
        self._stats = EpisodeStats(self.reward_fn.all_names, device, FATAL_OVERFLOW_BITS, num_envs)
        self._overflow_advised: set[str] = set()
        self._randomize_physical_parameters()
        self.randomizer = self._make_randomizer()
        # the privileged critic observation (envs/critic_observations.py), None where off
        critic = critic_observation or {}
        self.critic_obs = CriticObservation(self, list(critic.get("terms") or [])) if critic.get("enabled") else None
        self._make_specs(obs_dim)
        if compile_post_physics:
            # ~200 small operators after the substeps (state, rewards, terminations, observation) as a few fused
            # kernels, where their launch gaps idle the GPU inside the rollout graph (docs/benchmarks.md). Compiled
            # on the first step, which the graphed collector runs eagerly before it captures; the random draws
            # (commands, pushes) stay eager between the compiled parts.
            self._post_physics = torch.compile(self._post_physics, dynamic=False)

    # =========================================================================== TorchRL API
    def _make_specs(self, obs_dim: int) -> None:
        n, dev = self.num_envs, self.device
        self.observation_spec = Composite(observation=Unbounded(shape=(n, obs_dim), device=dev), shape=(n,), device=dev)
        if self.critic_obs is not None:
            self.observation_spec["critic_observation"] = Unbounded(shape=(n, self.critic_obs.size), device=dev)
        self.action_spec = Bounded(
            low=-self.clip_actions, high=self.clip_actions, shape=(n, self.num_joints), device=dev
        )
        self.reward_spec = Unbounded(shape=(n, 1), device=dev)
        flag = lambda: Bounded(0, 1, shape=(n, 1), dtype=torch.bool, device=dev)  # noqa: E731
        self.done_spec = Composite(done=flag(), terminated=flag(), truncated=flag(), shape=(n,), device=dev)

    def _set_seed(self, seed: int | None) -> None:
        self.generator.manual_seed(int(seed) if seed is not None else 0)

    def _step(self, tensordict: TensorDict) -> TensorDict:
        # detached: the physics is not differentiable, and an action with its graph would tie the env's buffers to it
        self._action_in.copy_(tensordict.get("action").detach())
        self._apply_actions()
        self.sim.step()
        self._post_physics()
        return self._outputs(
            reward=self._reward_out.clone(),
            done=self._done_out.clone(),
            terminated=self._terminated_out.clone(),
            truncated=self._truncated_out.clone(),
        )

    def _observe(self, reset: torch.Tensor | None = None) -> None:
        """The policy's observation into `obs_buf` (then through its delay line: stepped, or refilled for the
        `reset` worlds) and, before the delay, the critic's privileged one."""
        obs_lib.write_observation(self, self.obs_buf)
        if self.critic_obs is not None:  # before the delay: the critic sees the clean, current observation
            self.critic_obs.write(self)
        if self.observation_delay is None:
            return
        if reset is None:
            self.observation_delay.step_(self.obs_buf)
        else:
            self.observation_delay.reset_(reset, self.obs_buf)

    def _outputs(self, **entries: torch.Tensor) -> TensorDict:
        """A step's or reset's TensorDict: the observations (copies of the buffers) and `entries`."""
        out = TensorDict(
            {"observation": self.obs_buf.clone(), **entries}, batch_size=self.batch_size, device=self.device
        )
        if self.critic_obs is not None:
            out.set("critic_observation", self.critic_obs.buffer.clone())
        return out

    def _apply_actions(self) -> None:
        actions = self._action_in.clamp(-self.clip_actions, self.clip_actions)
        self.state.last_actions.copy_(self.state.actions)
        self.state.actions.copy_(actions)
        self.joint_targets.copy_(self.default_joint_pos + self.action_scale * actions)
        if self.actuator_net is None and self.action_delay is None:
            self.sim.ctrl.copy_(self.joint_targets)  # PD servos track the targets

    def _post_physics(self) -> None:
        """Everything after the substeps, written into fixed buffers (so it can live in a CUDA graph)."""
        self.state.episode_length += 1
        self._refresh_state()
        resample = (self.state.episode_length % self.resample_steps) == 0
        self.commands.resample(resample)
        self.commands.update_heading(yaw_from_quat(self.state.base_quat))
        if self.has_height_scan:
            self._measure_heights()

        base_contact = self._base_contact()
        unstable, fell = self._detect_unstable(base_contact)
        terminated = fell | unstable
        truncated = (self.state.episode_length >= self.max_episode_length) & ~terminated
        self.state.terminated.copy_(terminated)

        self._update_feet_contact()
        reward = self.reward_fn(self, valid=~unstable)
        self.state.feet_air_time *= ~self.state.filtered_contact
        self.state.episode_return += reward

        self._observe()
        self.state.last_joint_vel.copy_(self.state.joint_vel)
        self._push_robots()
        self._reward_out.copy_(reward.unsqueeze(-1))
        self._terminated_out.copy_(terminated.unsqueeze(-1))
        self._truncated_out.copy_(truncated.unsqueeze(-1))
        self._done_out.copy_((terminated | truncated).unsqueeze(-1))

    def _reset(self, tensordict: TensorDict | None = None, **kwargs) -> TensorDict:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        full = mask is None
        mask = torch.ones(self.num_envs, dtype=torch.bool, device=self.device) if full else mask.view(-1)
        if not full:
            self._stats.record(mask, self)
            self.ground.on_reset(mask, self.sim.qpos[:, :2], self.commands.velocity[:, :2], self.episode_length_s)
        self._reset_physics(mask)

        keep = ~mask
        self.state.episode_length *= keep
        if full and self.random_initial_episode_length:
            # legged_gym's init_at_random_ep_len: stagger the time-outs of the first episodes
            self.state.episode_length.random_(0, self.max_episode_length, generator=self.generator)
            self._stats.stagger()  # their sums will cover less than an episode: counted apart
        self.commands.resample(mask)
        for buf in (self.state.actions, self.state.last_actions, self.state.last_joint_vel, self.state.feet_air_time):
            buf *= keep.unsqueeze(1)
        self.state.episode_return *= keep
        self.reward_fn.episode_sums *= keep.unsqueeze(1)
        self.state.terminated &= keep

        self._refresh_state()
        self.commands.update_heading(yaw_from_quat(self.state.base_quat))
        if self.has_height_scan:
            self._measure_heights()
        self._observe(reset=mask)
        flags = torch.zeros(self.num_envs, 1, dtype=torch.bool, device=self.device)
        return self._outputs(done=flags, terminated=flags.clone(), truncated=flags.clone())

    def _base_contact(self) -> torch.Tensor:
        """(N,) whether a world's base touches the ground: by contact force (legged_gym's rule), or, where the scene
        finds it by geometry (`env.physics.base_contact`: geometry, or auto on a heightfield for box and capsule
        bases), by its geoms reaching below the terrain surface (one kernel launch)."""
        if self._ground_touch is None:
            return torch.any(torch.linalg.vector_norm(self.state.termination_forces, dim=-1) > 1.0, dim=1)
        self._ground_touch()
        return self._base_touch

    # =========================================================================== state
    def _refresh_state(self) -> None:
        """Everything the rewards and the observation read, from qpos/qvel/sensors.

        Written into fixed buffers (never rebound), so the attributes hold the latest state whether
        the step ran eagerly or as a captured graph.
        """
        self.state.refresh(self._derived_state())

    def _bind_state(self) -> None:
        """The declared state (envs/state.py): views of the sim's memory, and the buffers the step fills."""
        qpos, qvel = self.sim.qpos, self.sim.qvel
        views = {
            "base_pos": qpos[:, 0:3],
            "base_quat": qpos[:, 3:7],
            "base_ang_vel": qvel[:, 3:6],  # MuJoCo's free joint: angular velocity in the body frame
            "torques": self.sim.actuator_force,
            **self._column_views,
        }
        nf = len(self.info.foot_sensor_adr)
        derived = self._derived_state()
        self.state = RobotState.allocate(views, derived, self.num_joints, nf, self.num_height_points)

    def _sim_columns(self) -> dict[str, tuple[torch.Tensor, torch.Tensor]]:
        """State fields that are columns of the sim's memory: (source, column index)."""
        qpos, qvel, sens = self.sim.qpos, self.sim.qvel, self.sim.sensordata
        return {
            "joint_pos": (qpos, self._qpos_idx),
            "joint_vel": (qvel, self._qvel_idx),
            "foot_forces": (sens, self._foot_idx),
            "penalized_forces": (sens, self._penalized_idx),
            "termination_forces": (sens, self._termination_idx),
        }

    def _sim_column_views(self) -> dict[str, torch.Tensor]:
        """Those of `_sim_columns` that are one run of columns, as views: nothing to gather or copy per step."""
        views = {name: column_view(source, index) for name, (source, index) in self._sim_columns().items()}
        return {name: view for name, view in views.items() if view is not None}

    def _derived_state(self) -> dict[str, torch.Tensor]:
        qpos, qvel = self.sim.qpos, self.sim.qvel
        base_pos, base_quat = qpos[:, 0:3], qpos[:, 3:7]  # the state's views (it may not exist yet)
        ground_z = self.ground.heights(base_pos[:, :2]) if self.ground.has_heights else 0.0
        # both world-frame vectors into the base frame in one rotation (half the operators of two); the free
        # joint's linear velocity is in the world frame
        world = torch.stack((qvel[:, 0:3], self.gravity_dir), dim=1)
        base_lin_vel, projected_gravity = quat_rotate_inverse(base_quat.unsqueeze(1), world).unbind(1)
        gathered = {name: source[:, index] for name, (source, index) in self._gathered_columns.items()}
        return {
            "base_lin_vel": base_lin_vel,
            "projected_gravity": projected_gravity,
            **gathered,
            "base_height": base_pos[:, 2] - ground_z,
        }

    def _update_feet_contact(self) -> None:
        """legged_gym's air-time bookkeeping; a one-step contact dropout in stance is ignored."""
        contact = self.state.foot_forces[..., 2].abs() > 1.0
        torch.logical_or(contact, self.state.last_foot_contact, out=self.state.filtered_contact)
        self.state.last_foot_contact.copy_(contact)
        self.state.first_contact.copy_(((self.state.feet_air_time > 0) & self.state.filtered_contact).float())
        self.state.feet_air_time += self.dt

    def _detect_unstable(self, base_contact: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(unstable, fell): worlds whose state is no longer trustworthy (non-finite, exploding or buffer
        overflow), and worlds that fell (a base contact, or the heightfield overflow of a fall below).

        A heightfield overflow (one geom met more terrain prisms than MJWarp keeps: a base lying on the
        terrain) at a fall is not instability: that world ends this step as a fall whatever contacts MJWarp
        dropped, with its termination reward, and is counted apart (`hfield_overflow_at_fall`). It is a fall
        where the base touches the ground at the step's end, and also where only termination geoms can
        overflow (scene.hfield_overflow_geoms: ANYmal C's base on 0.1 m cells): then the base met the ground
        in one of the substeps, even if it has left it by the last, where the contact forces are read.
        """
        qpos, qvel = self.sim.qpos, self.sim.qvel
        # a row sum is non-finite when any entry is (NaN or inf); torch's max reductions propagate NaN and a
        # comparison with NaN is False: five kernels for "non-finite or faster than 1e3" instead of nine
        calm = torch.isfinite(qpos.sum(dim=1)) & (qvel.abs().amax(dim=1) <= 1e3)
        overflow_bits = self.sim.take_fatal_overflow()
        at_fall = overflow_bits == HFIELD_BIT  # with another overflow too, the world is lost
        if not self.info.hfield_overflow_is_a_fall:
            at_fall &= base_contact
        overflow_bits = torch.where(at_fall, 0, overflow_bits)
        overflowed = overflow_bits != 0
        unstable = ~calm | overflowed
        self._stats.count_unstable(unstable, overflowed, overflow_bits, at_fall)
        return unstable, base_contact | at_fall

    # =========================================================================== resets, randomisation
    def _reset_physics(self, mask: torch.Tensor) -> None:
        """Masked MJWarp reset, then legged_gym's randomised initial state for those worlds."""
        self.sim.reset_worlds(mask)
        n, dev, g = self.num_envs, self.device, self.generator
        qpos, qvel = self.sim.qpos, self.sim.qvel
        draws = torch.rand(n, self._init_low.numel(), device=dev, generator=g)  # one draw for all columns
        draws = torch.addcmul(self._init_low, self._init_span, draws)
        j = self.num_joints
        origin = self.ground.origins
        new_qpos = qpos.clone()
        new_qpos[:, 0:2] = torch.add(origin[:, :2], draws[:, :2], alpha=self.ground.spawn_xy_noise)
        new_qpos[:, 2] = origin[:, 2] + self.init_height
        new_qpos[:, 3:7] = self.spawn_quat
        joints = self.default_joint_pos * draws[:, 2 : 2 + j]  # multiplicative, as legged_gym
        new_qpos[:, self._qpos_idx] = joints
        new_qvel = torch.zeros_like(qvel)
        new_qvel[:, 0:6] = draws[:, 2 + j :]
        qpos.copy_(torch.where(mask.unsqueeze(1), new_qpos, qpos))
        qvel.copy_(torch.where(mask.unsqueeze(1), new_qvel, qvel))
        targets = torch.where(mask.unsqueeze(1), joints, self.joint_targets)
        self.joint_targets.copy_(targets)
        if self.action_delay is not None:
            self.action_delay.reset(mask, targets)
        if self.actuator_net is None:
            self.sim.ctrl.copy_(targets)
        else:
            self.actuator_net.reset(mask)
        if self.randomizer is not None:
            self.randomizer.reset(mask)  # CoM, link masses, gains, motor strength, joint friction, armature

    def set_spawn_yaw(self, yaw: float) -> None:
        """Every later reset starts the base turned by `yaw` [rad] about z (0: facing +x, as training does). The
        evaluation turns robots round with it: which way of the world a robot walks then differs from which way it
        faces (docs/results.md section 19)."""
        self.spawn_quat.copy_(torch.tensor([math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0)]))

    def _make_actuator_net(self):
        """The torch model of a torque-controlled `robot.actuator` (legged_gym's actuator network:
        torque = net(target - q, qdot)) at every physics substep; None for PD servos."""
        net = self.drive.make(self.num_envs, self.num_joints, self.device, scene=self.info)
        if net is None:
            return None
        net.requires_grad_(False)
        qpos, qvel, ctrl = self.sim.qpos, self.sim.qvel, self.sim.ctrl
        qpos_idx, qvel_idx = self._qpos_idx, self._qvel_idx
        joint_pos, joint_vel = self._column_views.get("joint_pos"), self._column_views.get("joint_vel")
        targets = self.joint_targets if self.action_delay is None else self.action_delay.applied

        def drive() -> None:
            q = joint_pos if joint_pos is not None else qpos[:, qpos_idx]
            qd = joint_vel if joint_vel is not None else qvel[:, qvel_idx]
            with torch.no_grad():
                ctrl.copy_(net.torque(targets - q, qd))

        self.sim.set_substep_hook(drive)
        return net

    def _randomize_physical_parameters(self) -> None:
        """Per-world friction (and optional base mass), drawn once, as in legged_gym."""
        dr, n, dev, g = self.domain_rand, self.num_envs, self.device, self.generator
        if dr.get("randomize_friction", True):
            lo, hi = dr["friction_range"]
            friction = lo + (hi - lo) * torch.rand(n, 1, device=dev, generator=g)
            geoms = torch.as_tensor(self.info.robot_geom_ids, device=dev)
            self.sim.geom_friction[:, geoms, 0] = friction
        added = dr.get("added_mass_range")
        if added:
            lo, hi = added
            self.sim.body_mass[:, self.info.base_body_id] += lo + (hi - lo) * torch.rand(n, device=dev, generator=g)

    def _make_randomizer(self) -> PhysicsRandomizer | None:
        """The reset-time randomisations of `env.domain_rand` (docs/randomization.md); None when all are off."""
        if not enabled_keys(self.domain_rand):
            return None
        f32 = dict(dtype=torch.float32, device=self.device)
        return PhysicsRandomizer(
            self.domain_rand,
            self.sim,
            base_body_id=self.info.base_body_id,
            dof_index=self._qvel_idx,
            kp=torch.tensor(self.info.kp, **f32),
            kd=torch.tensor(self.info.kd, **f32),
            torque_controlled=self.drive.torque_controlled,
            motor=self.actuator_net,
            generator=self.generator,
            drive_name=self.drive.name,
        )

    def _push_robots(self) -> None:
        """Every push_interval_s of each robot's episode, overwrite its base xy velocity."""
        if not self.domain_rand.get("push_robots", False):
            return
        push = (self.state.episode_length % self.push_interval) == 0
        v = float(self.domain_rand["max_push_vel_xy"])
        kick = v * (2 * torch.rand(self.num_envs, 2, device=self.device, generator=self.generator) - 1)
        self.sim.qvel[:, 0:2] = torch.where(push.unsqueeze(1), kick, self.sim.qvel[:, 0:2])

    # =========================================================================== height scan
    def _setup_height_scan(self, cfg: Mapping[str, Any] | None) -> None:
        self.has_height_scan = bool(cfg) and bool(cfg.get("enabled", False))
        self.num_height_points = 0
        self._measure_heights = None  # bound to the state in _bind_height_scan
        if not self.has_height_scan:
            return
        from leggedrl.envs.terrain.generation import height_scan_points

        pts = height_scan_points(tuple(cfg["x_range"]), tuple(cfg["y_range"]), float(cfg["step"]))
        self.height_points = torch.as_tensor(pts, dtype=torch.float32, device=self.device)
        self.num_height_points = self.height_points.shape[0]

    def _bind_height_scan(self) -> None:
        """The ground's scan of the base-frame points into `state.measured_heights` (a heightfield: one kernel,
        terrain/height_scan.py), bound once to the state's views."""
        self._measure_heights = self.ground.height_scan(
            self.height_points, self.state.base_pos, self.state.base_quat, self.state.measured_heights
        )

    # =========================================================================== checkpoints
    def state_dict(self) -> dict[str, Any]:
        """What a resumed run needs of the env: its random stream and the terrain curriculum's levels."""
        return {"env_generator": self.generator.get_state(), "ground": self.ground.state_dict()}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Call before the first reset, so every robot starts on its restored tile. Levels saved for another
        number of robots (or none) leave fresh levels, with a warning."""
        self.generator.set_state(state["env_generator"])
        restore_ground(state.get("ground"), self.ground)

    # =========================================================================== logging
    @property
    def unstable(self) -> torch.Tensor:
        """The worlds the last step found unstable (bool (N,)): they terminate, and are not falls."""
        return self._stats.unstable

    def pop_episode_stats(self) -> dict[str, float]:
        """Means over the episodes that ended since the last call (one host sync)."""
        stats = self._stats.pop(self.episode_length_s)
        stats.update({k: float(v) for k, v in self.ground.stats().items()})
        self._advise_on_overflow(stats)
        return stats

    def _advise_on_overflow(self, stats: dict[str, float]) -> None:
        """Say once per buffer which setting to raise when worlds overflow it (they are reset and counted)."""
        counts = {k.removeprefix("overflow_worlds/"): v for k, v in stats.items() if k.startswith("overflow_worlds/")}
        fresh = {k: v for k, v in counts.items() if v > 0 and k not in self._overflow_advised}
        for line in overflow_advice(fresh, self.sim.buffers):
            log.warning(line)
        self._overflow_advised.update(fresh)


def restore_ground(saved: Mapping[str, Any] | None, ground) -> None:
    """The curriculum's levels from a checkpoint, where they fit this ground."""
    if not saved:  # a plane, or a checkpoint from before the levels were saved
        if ground.state_dict():
            log.warning(
                "the checkpoint holds no terrain levels (saved before they were kept); "
                "the robots start from fresh levels"
            )
        return
    try:
        ground.load_state_dict(saved)
    except ValueError as err:  # e.g. resumed with another num_envs: the robots start from fresh levels
        log.warning("terrain curriculum not restored (%s); the robots start from fresh levels", err)


def _xyz_index(adr: np.ndarray, device) -> torch.Tensor:
    """(K, 3) sensordata indices of K 3-d force sensors."""
    return torch.as_tensor(adr, device=device).unsqueeze(1) + torch.arange(3, device=device)


def _soft_limits(limits: np.ndarray, soft: float, f32: dict) -> torch.Tensor:
    """legged_gym: midpoint +- soft * half-range."""
    lim = torch.tensor(limits, **f32)
    mid, half = lim.mean(dim=1), (lim[:, 1] - lim[:, 0]) / 2
    return torch.stack([mid - soft * half, mid + soft * half], dim=1)
