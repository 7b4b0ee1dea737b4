"""MuJoCo Warp simulation: one model, `num_envs` worlds, zero-copy torch views.

This is the only module that talks to MuJoCo Warp. Everything above it sees torch tensors that
alias the MJWarp arrays (`wp.to_torch` shares memory), so reading `qpos` or writing `ctrl`
costs no copy and no host round trip.

On CUDA the `decimation` physics substeps of one policy step are captured once into a CUDA graph
and replayed; the masked reset is captured too. On the CPU (tests) the same
calls run eagerly.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import torch
import warp as wp

wp.config.log_level = wp.LOG_WARNING  # no banner / per-module load messages

import mujoco_warp as mjw  # noqa: E402

from leggedrl.envs import hfield_contacts  # noqa: E402
from leggedrl.envs.precompile import optimization_levels_of, precompile  # noqa: E402

# Overflow bits that mean "this world's result is wrong", by the name the logs use (iteration limits
# only mean "not fully converged" and are expected with few solver iterations). HFIELD: one geom met
# more heightfield prisms than MJWarp keeps (50), e.g. ANYmal C's base box lying on the terrain: the env
# lets such a world end as the fall it is when its base touches the ground (LeggedEnv._detect_unstable).
FATAL_OVERFLOW_BITS = {
    name.lower(): int(getattr(mjw.OverflowType, name))
    for name in ("NEFC", "NJMAX_NNZ", "BROADPHASE", "NARROWPHASE", "CCD", "HFIELD", "EPA_HORIZON")
}
_FATAL_OVERFLOW = sum(FATAL_OVERFLOW_BITS.values())


BROADPHASES = {
    "nxn": mjw.BroadphaseType.NXN,
    "sap_tile": mjw.BroadphaseType.SAP_TILE,
    "sap_segmented": mjw.BroadphaseType.SAP_SEGMENTED,
}

CUDA_OUTPUTS = {"auto": None, "ptx": "ptx", "cubin": "cubin"}  # None: Warp decides by driver and toolkit

_SENSOR_OFF = int(mjw.DisableBit.SENSOR)

_WARMED_UP = object()  # marks a graph slot whose kernels are compiled but not yet captured


@dataclass(frozen=True)
class BufferSizes:
    """Per-world contact and constraint capacity (MJWarp allocates these once)."""

    nconmax: int  # contacts (and broadphase pairs) per world, on average over a pool shared by all worlds
    njmax: int  # constraint rows per world, a hard cap


def wp_device(device: torch.device) -> str:
    """The Warp device name for a torch device."""
    if device.type == "cuda":
        return f"cuda:{device.index if device.index is not None else torch.cuda.current_device()}"
    return "cpu"


class Simulation:
    """Batched MJWarp `Model` + `Data` with torch views and graph-captured stepping."""

    def __init__(
        self,
        mj_model: mujoco.MjModel,
        num_envs: int,
        device: torch.device,
        decimation: int,
        buffers: BufferSizes,
        batched_fields: tuple[str, ...] = ("geom_friction", "body_mass"),
        cuda_graphs: bool = True,
        compile_workers: int | None = None,
        broadphase: str = "auto",
        cuda_output: str = "auto",
        hfield_side_contacts: str = "drop",
        hfield_ccd_optimization_level: int | None = None,
    ):
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if decimation < 1:
            raise ValueError(f"decimation must be >= 1, got {decimation}")
        self.mj_model = mj_model
        self.num_envs = num_envs
        self.buffers = buffers
        self.decimation = decimation
        self.device = device
        self.cuda_graphs = cuda_graphs and device.type == "cuda"
        self.wp_device = wp_device(device)
        if cuda_output not in CUDA_OUTPUTS:
            raise ValueError(f"cuda_output {cuda_output!r} is not one of {list(CUDA_OUTPUTS)}")
        # process-wide and read when a module loads: PTX leaves the machine code to the driver, which builds it
        # at load (and caches it outside Warp's kernel cache); cubin builds it in the compile threads
        wp.config.cuda_output = CUDA_OUTPUTS[cuda_output]
        hfield_contacts.configure(hfield_side_contacts)  # process-wide too, before the first kernel is built
        with wp.ScopedDevice(self.wp_device):
            self.model = mjw.put_model(mj_model, batch_sizes={f: num_envs for f in batched_fields})
            # Overflows are counted and handled by the env; MJWarp's per-kernel printing would flood.
            self.model.opt.warn_overflow = 0
            if broadphase != "auto":
                if broadphase not in BROADPHASES:
                    raise ValueError(f"broadphase {broadphase!r} is not one of {['auto', *BROADPHASES]}")
                self.model.opt.broadphase = BROADPHASES[broadphase]
            self.data = mjw.make_data(mj_model, nworld=num_envs, nconmax=buffers.nconmax, njmax=buffers.njmax)
            self._disableflags = int(self.model.opt.disableflags)  # the model's own; substeps add SENSOR
        self._wp_stream = None
        if device.type == "cuda":
            # One stream for Warp and torch: kernels of both stay ordered without syncs, and graph
            # capture needs a stream other than the legacy default stream torch starts on.
            torch.cuda.synchronize(device)
            self._wp_stream = wp.get_stream(self.wp_device)
            torch.cuda.set_stream(wp.stream_to_torch(self._wp_stream))
        self._bind_views()
        self._reset_mask_wp = wp.from_torch(self.reset_mask)
        self._step_graph = None
        self._reset_graph = None
        # Optional torch work before every substep (an actuator network writing `ctrl`); with it the
        # step is captured by torch's graph API, so torch's kernels and Warp's share one graph.
        self.before_substep = None
        self._compile_workers = compile_workers
        # the heightfield CCD modules' compiler level (None: Warp's): their compile bounds a rough cold start's pool
        self._optimization_levels = optimization_levels_of(hfield_ccd_optimization_level)
        self.compile_stats = None  # set by compile_kernels, which the owner calls once its own kernels are bound

    def compile_kernels(self, *others) -> dict:
        """Compile (or load from the cache) every kernel of the step and the masked reset, and those `others`
        launch (functions of no arguments: an env's own Warp kernels on this sim's memory), side by side in one
        pool rather than one by one on first use. Once, before the first step (a kernel not compiled here compiles
        on first use): `precompile` explains what its dry run does and does not.
        """
        if self.compile_stats is not None or self._step_graph is not None:
            raise RuntimeError("the kernels are compiled once, before the first step")
        functions = [lambda: mjw.step(self.model, self.data), self._masked_reset, *others]
        self.compile_stats = precompile(functions, self.wp_device, self._compile_workers, self._optimization_levels)
        return self.compile_stats

    # ----------------------------------------------------------------------------- views
    def _bind_views(self) -> None:
        """Torch tensors that alias MJWarp memory (no copies; writes go straight to the sim)."""
        d, m = self.data, self.model
        t = wp.to_torch
        self.qpos = t(d.qpos)  # (N, nq)
        self.qvel = t(d.qvel)  # (N, nv); free joint: linear vel in world frame, angular in body frame
        self.ctrl = t(d.ctrl)  # (N, nu) servo position targets, or torques with an actuator net
        self.actuator_force = t(d.actuator_force)  # (N, nu) of the last substep
        self.sensordata = t(d.sensordata)  # (N, nsensordata)
        self.overflow = t(d.overflow)  # (N,) bitmask, accumulated by MJWarp
        self._nacon = t(d.nacon)  # (1,) active contacts over all worlds, after the last collision pass
        self._ncollision = t(d.ncollision)  # (1,) broadphase pairs over all worlds, same pool as the contacts
        self._nefc = t(d.nefc)  # (N,) constraint rows per world
        self.geom_friction = t(m.geom_friction)  # (N, ngeom, 3) batched per world
        self.body_mass = t(m.body_mass)  # (N, nbody) batched per world
        self.reset_mask = torch.zeros(self.num_envs, dtype=torch.bool, device=self.device)

    def batched_view(self, field: str) -> torch.Tensor:
        """A torch view of a model field batched per world (`batched_fields`): (N, ...), writes reach the sim."""
        view = wp.to_torch(getattr(self.model, field))
        if view.shape[0] != self.num_envs:
            raise ValueError(f"model field {field!r} is not batched per world: name it in Simulation(batched_fields=)")
        return view

    # ----------------------------------------------------------------------------- stepping
    def set_substep_hook(self, hook) -> None:
        """Torch work to run before every physics substep (an actuator writing `ctrl` from the state).

        Set while building the env, before the first step: the step's CUDA graph records the hook's
        kernels when it is captured, so a hook set later would never run on CUDA.
        """
        if self._step_graph is not None:
            raise RuntimeError("the substep hook must be set before the first step (its graph is already recorded)")
        self.before_substep = hook

    def _substeps(self) -> None:
        for i in range(self.decimation):
            if self.before_substep is not None:
                self.before_substep()
            # The env reads the sensors (the contact forces) once per policy step, after the last substep:
            # the substeps before it skip MJWarp's sensor stages, several kernels each (the flag is read when
            # a stage launches, so a captured graph keeps the choice per substep).
            last = i == self.decimation - 1
            self.model.opt.disableflags = self._disableflags if last else self._disableflags | _SENSOR_OFF
            mjw.step(self.model, self.data)

    def _masked_reset(self) -> None:
        mjw.reset_data(self.model, self.data, reset=self._reset_mask_wp)

    def _run(self, fn, graph_attr: str) -> None:
        """Run `fn` eagerly on CPU. On CUDA: the first call runs eagerly (compiling every kernel,
        which must not happen during a capture), the second captures a graph, later calls replay it.
        """
        with wp.ScopedDevice(self.wp_device):
            # inside a caller's capture (`capture`, e.g. a whole rollout) the launches join its graph
            if not self.cuda_graphs or torch.cuda.is_current_stream_capturing():
                fn()
                return
            graph = getattr(self, graph_attr)
            if graph is None:
                setattr(self, graph_attr, _WARMED_UP)
                fn()
                return
            if graph is _WARMED_UP:
                torch_work = self.before_substep is not None and graph_attr == "_step_graph"
                graph = self._capture(fn, with_torch=torch_work)
                setattr(self, graph_attr, graph)
            if isinstance(graph, torch.cuda.CUDAGraph):
                graph.replay()
            else:
                wp.capture_launch(graph, stream=self._wp_stream)

    def _capture(self, fn, with_torch: bool):
        """A CUDA graph of `fn`: Warp's capture, or torch's when `fn` also launches torch kernels."""
        if not with_torch:
            with wp.ScopedCapture(stream=self._wp_stream) as capture:
                fn()
            return capture.graph
        return self.capture(fn)

    def capture(self, fn, generators: tuple[torch.Generator, ...] = ()) -> torch.cuda.CUDAGraph:
        """One CUDA graph of `fn`'s torch and Warp launches, on the stream both share (CUDA only).

        `fn` must have run eagerly once before (Warp compiles kernels on first use, which a capture
        cannot do). Draws from each of `generators` inside `fn` advance on every replay like eager
        draws (torch's graph-safe RNG); torch's default CUDA generator is registered by torch itself.
        Nothing runs during the capture: state changes only when the graph is replayed.
        """
        if self._wp_stream is None:
            raise RuntimeError(f"Simulation.capture needs a CUDA device, this one is on {self.device}")
        graph = torch.cuda.CUDAGraph()
        for generator in generators:
            graph.register_generator_state(generator)
        with wp.ScopedDevice(self.wp_device):
            with torch.cuda.graph(graph, stream=wp.stream_to_torch(self._wp_stream)):
                with wp.ScopedCapture(stream=self._wp_stream, external=True):
                    fn()
        return graph

    def step(self) -> None:
        """Advance every world by `decimation` physics substeps (one policy step)."""
        self._run(self._substeps, "_step_graph")

    def reset_worlds(self, mask: torch.Tensor) -> None:
        """Restore `qpos0`, zero velocities etc. for the masked worlds only (others untouched).

        The caller then writes its randomised initial qpos/qvel; no forward pass is needed: the
        env's observations are computed from qpos/qvel, and the next step recomputes the rest.
        """
        self.reset_mask.copy_(mask)
        self._run(self._masked_reset, "_reset_graph")

    def active_contacts(self) -> torch.Tensor:
        """Contacts in use over all worlds (a 0-d tensor), against a pool of `nconmax x num_envs`."""
        return self._nacon[0]

    def broadphase_pairs(self) -> torch.Tensor:
        """Broadphase candidate pairs over all worlds (a 0-d tensor), held in the same `nconmax x num_envs`
        pool as the contacts: when they overflow it, MJWarp flags every world (a broadphase overflow)."""
        return self._ncollision[0]

    def constraint_rows(self) -> torch.Tensor:
        """Constraint rows in use per world (N,), against `njmax` each."""
        return self._nefc

    def take_fatal_overflow(self) -> torch.Tensor:
        """The fatal overflow bits (`FATAL_OVERFLOW_BITS`) each world raised since the last call
        (int (N,), 0 where none); clears the flags."""
        bits = self.overflow & _FATAL_OVERFLOW
        self.overflow.zero_()
        return bits

    # ----------------------------------------------------------------------------- names
    def joint_qpos_index(self, joint_names: list[str]) -> torch.Tensor:
        return self._index(joint_names, mujoco.mjtObj.mjOBJ_JOINT, self.mj_model.jnt_qposadr)

    def joint_qvel_index(self, joint_names: list[str]) -> torch.Tensor:
        return self._index(joint_names, mujoco.mjtObj.mjOBJ_JOINT, self.mj_model.jnt_dofadr)

    def _index(self, names, objtype, table) -> torch.Tensor:
        ids = [self.object_id(objtype, n) for n in names]
        return torch.tensor([int(table[i]) for i in ids], dtype=torch.long, device=self.device)

    def object_id(self, objtype, name: str) -> int:
        i = mujoco.mj_name2id(self.mj_model, objtype, name)
        if i < 0:
            kind = mujoco.mjtObj(objtype).name.removeprefix("mjOBJ_").lower()
            valid = [mujoco.mj_id2name(self.mj_model, objtype, k) for k in range(_count(self.mj_model, objtype))]
            raise ValueError(f"unknown {kind} {name!r}; the model has: {valid}")
        return i


def _count(m: mujoco.MjModel, objtype) -> int:
    return {
        mujoco.mjtObj.mjOBJ_JOINT: m.njnt,
        mujoco.mjtObj.mjOBJ_BODY: m.nbody,
        mujoco.mjtObj.mjOBJ_GEOM: m.ngeom,
        mujoco.mjtObj.mjOBJ_ACTUATOR: m.nu,
        mujoco.mjtObj.mjOBJ_SENSOR: m.nsensor,
    }[objtype]
