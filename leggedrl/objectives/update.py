"""One PPO update over a collected batch: epochs x minibatches, adaptive LR, grad clipping.

The order is rsl_rl's: per minibatch, loss -> LR from this minibatch's KL -> backward -> clip ->
step. rsl_rl draws one permutation per update and reuses it for every epoch
(`reshuffle_each_epoch=False`).

Data-parallel training plugs in through two optional callables, so this module needs no
torch.distributed: `kl_sync(kl) -> kl` averages the minibatch KL over the ranks before the LR step
(every rank then computes the same learning rate), `grad_sync(params)` averages the gradients after
backward and before clipping (see leggedrl/runtime/distributed.py). Without them the update is single-process.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Callable

import torch
from tensordict import TensorDictBase
from torch import nn

LOSS_KEYS = ("loss_objective", "loss_critic", "loss_entropy")
COMPILE_LOSS_CHOICES = (False, True, "auto")  # auto: on a GPU; on the CPU the compile costs more than it saves
# the networks' matmuls in the update's forward and backward in bfloat16 (no loss scaling needed, unlike float16)
AUTOCAST_CHOICES = (None, "bf16")
# What the clipped PPO loss reads from a minibatch (the rest of a rollout, e.g. the next-step
# observations used by GAE, need not be gathered 20 times per update).
MINIBATCH_KEYS = (
    "observation",
    "action",
    "action_log_prob",
    "loc",
    "scale",
    "advantage",
    "value_target",
    "state_value",
)


class PPOUpdate:
    def __init__(
        self,
        loss_module: nn.Module,
        optimizer: torch.optim.Optimizer,
        lr_scheduler=None,
        num_epochs: int = 5,
        num_minibatches: int = 4,
        max_grad_norm: float = 1.0,
        reshuffle_each_epoch: bool = False,
        generator: torch.Generator | None = None,
        minibatch_keys: tuple = MINIBATCH_KEYS,
        grad_sync: Callable[[list[nn.Parameter]], None] | None = None,
        kl_sync: Callable[[torch.Tensor], torch.Tensor] | None = None,
        compile_loss: bool | str = False,
        autocast: str | None = None,
    ):
        if num_epochs < 1 or num_minibatches < 1:
            raise ValueError(f"num_epochs and num_minibatches must be >= 1, got {num_epochs}, {num_minibatches}")
        self.loss_module = loss_module
        self.optimizer = optimizer
        self.lr_scheduler = lr_scheduler
        self.num_epochs = num_epochs
        self.num_minibatches = num_minibatches
        self.max_grad_norm = max_grad_norm
        self.reshuffle_each_epoch = reshuffle_each_epoch
        self.generator = generator
        self.grad_sync = grad_sync
        self.kl_sync = kl_sync
        self.params = [p for g in optimizer.param_groups for p in g["params"]]
        # plus whatever the actor and critic read (e.g. another observation key)
        model_keys = [
            k
            for net in ("actor_network", "critic_network")
            for k in getattr(getattr(loss_module, net, None), "in_keys", [])
        ]
        self.minibatch_keys = tuple(dict.fromkeys([*minibatch_keys, *model_keys]))
        # compile_loss: the loss's ~90 small operators and their ~90 gradients fused by torch.compile (TorchRL's
        # ClipPPOLoss traces as one graph: 14 kernels + 22 matmuls on the CPU, docs/benchmarks.md); it compiles
        # on the first minibatch, which GraphedPPOUpdate runs eagerly before it captures.
        if compile_loss not in COMPILE_LOSS_CHOICES:
            raise ValueError(f"algo.update.compile_loss={compile_loss!r} is not one of {COMPILE_LOSS_CHOICES}")
        # autocast=bf16: the update's matmuls read and write bfloat16 (torch.autocast), halving the activations an
        # update stores and reads back: at 16384 robots the update is bound by an H100's memory (docs/benchmarks.md).
        # The parameters, the optimizer and the rollout stay float32, and so do the distributions and losses
        # (autocast runs them in float32 from the bfloat16 network outputs).
        if autocast not in AUTOCAST_CHOICES:
            raise ValueError(f"algo.update.autocast={autocast!r} is not one of {AUTOCAST_CHOICES}")
        self.autocast = autocast
        self._precision = (
            functools.partial(torch.autocast, self.device.type, dtype=torch.bfloat16, cache_enabled=False)
            if autocast == "bf16"
            else contextlib.nullcontext
        )
        if compile_loss is True or (compile_loss == "auto" and self.device.type == "cuda"):  # auto: GPUs only
            self._loss_terms = torch.compile(self._loss_terms, dynamic=False)

    @property
    def device(self) -> torch.device:
        """Where the update runs: the model's device, not the batch's (a TensorDict may carry no device,
        and a permutation drawn elsewhere would not match the generator)."""
        return self.params[0].device

    def __call__(self, batch: TensorDictBase) -> dict[str, float]:
        """`batch` is flat ([num_samples]); returns the mean of each loss term over all updates."""
        batch = batch.select(*self.minibatch_keys, strict=False)
        self._check_size(batch.shape[0])
        if self.autocast is not None:
            self._behaviour_at_update_precision(batch, in_place=False)
        totals = torch.zeros(len(LOSS_KEYS) + 2, device=self.device)  # + kl, clip_fraction
        for index in self._minibatch_indices(batch.shape[0], self.device):
            self._minibatch_step(batch[index], totals)
        return self._means(totals)

    def _behaviour_at_update_precision(self, batch: TensorDictBase, in_place: bool) -> None:
        """The behaviour policy's log-probabilities, mean and std re-evaluated by the update's own bfloat16 networks,
        in place of the rollout's float32 ones, before the first epoch. PPO's ratio compares the two: against the
        rollout's figures bfloat16's rounding alone moved it by 2 % on average, 6 % at the 95th percentile and up
        to 31 % with the weights unchanged (a quarter of the clip range and beyond; scripts/bf16_error.py,
        docs/results.md 21.2). Re-evaluated, the ratio is exactly 1 until a step changes the weights, as in fp32.
        `in_place`: into the batch's own tensors (the graphed update's fixed buffers), else as new entries."""
        keys = self.loss_module.tensor_keys
        with torch.no_grad(), self._precision():
            # on a shallow copy: the actor writes its outputs (loc, scale) into the tensordict it reads
            log_prob, dist, _ = self.loss_module._get_cur_log_prob(batch.copy())
        base = getattr(dist, "base_dist", dist)
        fresh = {keys.sample_log_prob: log_prob, "loc": base.loc, "scale": base.scale}
        for key, value in fresh.items():
            if key not in batch.keys():
                continue
            old = batch.get(key)
            value = value.to(old.dtype).reshape(old.shape)
            if in_place:
                old.copy_(value)
            else:
                batch.set(key, value)

    def _check_size(self, n: int) -> None:
        if n // self.num_minibatches < 1:
            raise ValueError(f"{n} samples cannot fill {self.num_minibatches} minibatches")

    def _minibatch_indices(self, n: int, device):
        """The sample indices of every minibatch of the update, epoch after epoch."""
        size = n // self.num_minibatches
        perm = self._permutation(n, device)
        for _ in range(self.num_epochs):
            if self.reshuffle_each_epoch:
                perm = self._permutation(n, device)
            for k in range(self.num_minibatches):
                yield perm[k * size : (k + 1) * size]

    def _minibatch_step(self, minibatch: TensorDictBase, totals: torch.Tensor, zero_grad: bool = True) -> None:
        """Loss -> learning rate from this minibatch's KL -> backward -> clip -> step; adds to `totals`."""
        loss, kl, terms, clip_fraction = self._loss_terms(minibatch)
        if self.kl_sync is not None:
            kl = self.kl_sync(kl)
        self._adapt_lr(kl)
        if zero_grad:
            self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.grad_sync is not None:
            self.grad_sync(self.params)
        nn.utils.clip_grad_norm_(self.params, self.max_grad_norm)
        self.optimizer.step()
        totals += torch.stack([*terms, kl, clip_fraction])

    def _loss_terms(self, minibatch: TensorDictBase):
        """The loss to minimise, the minibatch's KL (the learning rate's input), and what the update reports:
        the `LOSS_KEYS` terms and the clip fraction (TorchRL's loss gives the KL and the fraction as scalars)."""
        with self._precision():
            out = self.loss_module(minibatch)
        objective, critic, entropy = (out.get(key).float() for key in LOSS_KEYS)
        terms = (objective.detach(), critic.detach(), entropy.detach())
        return (
            objective + critic + entropy,
            out.get("kl_approx").detach().float(),
            terms,
            out.get("clip_fraction").detach().float(),
        )

    def _adapt_lr(self, kl: torch.Tensor) -> None:
        if self.lr_scheduler is not None:
            self.lr_scheduler.step(kl)  # one host sync per minibatch, as rsl_rl

    def _means(self, totals: torch.Tensor) -> dict[str, float]:
        means = (totals / (self.num_epochs * self.num_minibatches)).tolist()
        return dict(zip([*LOSS_KEYS, "kl", "clip_fraction"], means))

    def _permutation(self, n: int, device) -> torch.Tensor:
        return torch.randperm(n, device=device, generator=self.generator)
