"""The PPO update with each minibatch step replayed as one CUDA graph (`algo/update=cuda_graph`).

Why: on the GPU the eager update is bound by the CPU issuing work, not by the GPU (profile in
docs/benchmarks.md: ~207 kernel launches and ~6.5 ms of Python per minibatch, the GPU idle
70 % of the time). Captured once, a minibatch step (gather, TorchRL's loss, KL -> learning rate,
backward, gradient clipping, Adam) is one graph launch.

What changes against `PPOUpdate`, and why it is the same algorithm:
- the learning rate lives on the device: rsl_rl's rule (÷ factor above 2·target KL, × factor for a
  KL in (0, target/2), clamped to [min_lr, max_lr]) is applied to a tensor from this minibatch's KL
  before the step, as `torchrl.objectives.KLAdaptiveLR` does on the host; its settings are read from
  that scheduler, so the config stays the same. No host read of the KL per minibatch.
- Adam runs `capturable` with that tensor as its learning rate (fused, or foreach).
- the rollout is copied once per update into fixed buffers, the permutation's slice into a fixed index
  buffer per minibatch, so the captured graph always reads the same addresses.
- with autocast=bf16 the behaviour policy's re-evaluation (PPOUpdate._behaviour_at_update_precision) reads and
  writes those buffers too, and is a graph of its own: eager, it cost more than bfloat16 saved at 4096 robots.
The first call runs eagerly (real updates through the same code: it warms up cuBLAS, autograd and the
optimizer state, which capture needs); the second captures, then replays. On the CPU every call is
eager, which is what the CPU tests check against `PPOUpdate`.
Under torchrun (the data-parallel hooks would need collectives inside the graph) it runs eagerly.
"""

from __future__ import annotations

import contextlib
import warnings

import torch
from tensordict import TensorDictBase

from leggedrl.objectives.update import LOSS_KEYS, PPOUpdate


def kl_adaptive_lr_(
    lr: torch.Tensor, kl: torch.Tensor, target_kl: float, factor: float, min_lr: float, max_lr: float
) -> torch.Tensor:
    """rsl_rl's KL-adaptive learning-rate rule on device tensors, in place (a non-finite KL keeps the LR)."""
    scale = torch.where(
        kl > 2.0 * target_kl, 1.0 / factor, torch.where((kl > 0.0) & (kl < 0.5 * target_kl), factor, 1.0)
    )
    return lr.copy_(torch.clamp(lr * scale, min_lr, max_lr))


class GraphedPPOUpdate(PPOUpdate):
    def __init__(self, *args, capture: bool = True, **kwargs):
        super().__init__(*args, **kwargs)
        # Under torchrun the gradient all-reduce would have to live inside the graph: run PPOUpdate's eager
        # path there instead, as with capture=False (debugging).
        self.graphed = bool(capture) and self.grad_sync is None and self.kl_sync is None
        if not self.graphed:
            return
        if self.lr_scheduler is not None and not all(
            hasattr(self.lr_scheduler, k) for k in ("target_kl", "factor", "min_lr", "max_lr")
        ):
            raise ValueError(
                f"algo/update=cuda_graph runs the KL-adaptive rule on the device: it takes "
                f"torchrl.objectives.KLAdaptiveLR or no scheduler, got {type(self.lr_scheduler).__name__}"
            )
        self._rollout: TensorDictBase | None = None
        self._graph: torch.cuda.CUDAGraph | None = None
        self._behaviour_graph: torch.cuda.CUDAGraph | None = None

    # ------------------------------------------------------------------------------------------ setup
    def _setup(self, batch: TensorDictBase) -> None:
        device = self.device
        self._rollout = batch.clone()  # fixed buffers the graph reads; refilled in place every update
        self._size = batch.shape[0] // self.num_minibatches
        self._index = torch.zeros(self._size, dtype=torch.long, device=device)
        self._totals = torch.zeros(len(LOSS_KEYS) + 2, device=device)
        self._lr = None
        if self.lr_scheduler is not None:
            self._lr = torch.tensor(float(self.optimizer.param_groups[0]["lr"]), device=device)
        for group in self.optimizer.param_groups:
            group["capturable"] = device.type == "cuda"
            # a resumed unfused Adam keeps its step counts on the CPU, which a capturable Adam refuses
            if group["capturable"]:
                for param in group["params"]:
                    state = self.optimizer.state.get(param, {})
                    if torch.is_tensor(state.get("step")):
                        state["step"] = state["step"].to(param.device, torch.float32)
            if self._lr is not None:
                group["lr"] = self._lr  # the groups share one device tensor (rsl_rl has one group)

    def _check_batch(self, batch: TensorDictBase) -> None:
        if batch.shape != self._rollout.shape or set(batch.keys(True, True)) != set(self._rollout.keys(True, True)):
            raise ValueError(
                f"the CUDA-graph update was captured for a batch of {tuple(self._rollout.shape)} with keys "
                f"{sorted(self._rollout.keys(True, True))}; got {tuple(batch.shape)} with "
                f"{sorted(batch.keys(True, True))} (num_envs and num_steps_per_env must stay fixed)"
            )

    # ------------------------------------------------------------------------------- one minibatch
    def _adapt_lr(self, kl: torch.Tensor) -> None:
        if not self.graphed:
            return super()._adapt_lr(kl)
        if self._lr is not None:
            s = self.lr_scheduler
            kl_adaptive_lr_(self._lr, kl, s.target_kl, s.factor, s.min_lr, s.max_lr)

    @staticmethod
    def _record(work) -> torch.cuda.CUDAGraph:
        """`work()` captured as a CUDA graph: recorded only, nothing runs until a replay."""
        torch.cuda.synchronize()
        graph = torch.cuda.CUDAGraph()
        with torch.cuda.graph(graph):
            work()
        return graph

    def _capture(self) -> None:
        self.optimizer.zero_grad(set_to_none=True)  # the graph allocates the gradients it writes
        self._graph = self._record(
            lambda: self._minibatch_step(self._rollout[self._index], self._totals, zero_grad=False)
        )

    def _refresh_behaviour(self, graphed: bool) -> None:
        """The behaviour policy re-evaluated at the update's precision, in place: eager on the first call, then
        captured once and replayed. Eager, it is small operators and their Python (the actor over the whole batch,
        the distribution, the log-probabilities): with it, bf16's learning phase took 31.2 ms against fp32's 27.8 ms
        (A1 rough, 4096 robots, an H200), without it 23.5 ms (an H100; docs/benchmarks.md, 2026-12-25)."""
        if not graphed:
            self._behaviour_at_update_precision(self._rollout, in_place=True)
            return
        if self._behaviour_graph is None:  # recorded only: the replay below computes
            self._behaviour_graph = self._record(
                lambda: self._behaviour_at_update_precision(self._rollout, in_place=True)
            )
        self._behaviour_graph.replay()

    # --------------------------------------------------------------------------------------- update
    def __call__(self, batch: TensorDictBase) -> dict[str, float]:
        if not self.graphed:
            return super().__call__(batch)
        batch = batch.select(*self.minibatch_keys, strict=False)
        self._check_size(batch.shape[0])
        first = self._rollout is None
        if first:
            self._setup(batch)
        else:
            self._check_batch(batch)
            self._rollout.update_(batch)
        device = self.device
        graphed = device.type == "cuda" and not first  # the first call warms up, the second captures
        if self.autocast is not None:  # into the fixed buffers the captured step reads
            self._refresh_behaviour(graphed)
        if graphed and self._graph is None:
            self._capture()  # records only: nothing runs, nothing changes
        self._totals.zero_()
        with _warm_up_stream(device, active=not graphed):
            for index in self._minibatch_indices(batch.shape[0], device):
                self._index.copy_(index)
                if graphed:
                    self._graph.replay()
                else:
                    self._minibatch_step(self._rollout[self._index], self._totals)
        return self._means(self._totals)


@contextlib.contextmanager
def _warm_up_stream(device: torch.device, active: bool):
    """The eager calls before a capture run on a side stream, as torch's CUDA-graph recipe asks."""
    if not (active and device.type == "cuda"):
        yield
        return
    side = torch.cuda.Stream(device)
    side.wait_stream(torch.cuda.current_stream(device))
    with torch.cuda.stream(side), warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*capturable=True.*")  # Adam: running uncaptured, once
        yield
    torch.cuda.current_stream(device).wait_stream(side)
