"""The student's imitation update of teacher-student distillation (DAgger; docs/distillation.md).

Over a collected rollout, for `num_epochs` x `num_minibatches` minibatches like the PPO update
(leggedrl/objectives/update.py): the student's action mean on the stored policy observation against the
teacher's action mean stored beside it in the same step, mean squared error over the minibatch and the
joints -> backward -> clip the gradient norm -> step.

Only the student's mean network learns: its state-independent std is not part of the loss (the rollout runs
the student's mean, leggedrl/distillation.py). The update keeps the per-minibatch losses on the device and
reads them back once, at the end of the update.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torch import nn

TEACHER_ACTION_KEY = "teacher_loc"  # the teacher's action mean, written into each step by the collected policy


def imitation_loss(student_mean: nn.Module, batch: TensorDictBase) -> torch.Tensor:
    """MSE between the student's action mean and the teacher's, over the batch and the joints."""
    return torch.nn.functional.mse_loss(student_mean(batch)["loc"], batch[TEACHER_ACTION_KEY])


class ImitationUpdate:
    """Epochs x minibatches of `imitation_loss` on a flat batch; returns the mean loss of the update."""

    def __init__(
        self,
        student_mean: nn.Module,
        optimizer: torch.optim.Optimizer,
        num_epochs: int = 5,
        num_minibatches: int = 4,
        max_grad_norm: float = 1.0,
        generator: torch.Generator | None = None,
        keys: tuple[str, ...] = ("observation", TEACHER_ACTION_KEY),
    ):
        if num_epochs < 1 or num_minibatches < 1:
            raise ValueError(
                f"distill.num_epochs={num_epochs} and distill.num_minibatches={num_minibatches} must be >= 1"
            )
        if max_grad_norm <= 0:
            raise ValueError(f"distill.max_grad_norm={max_grad_norm} is invalid: it must be > 0")
        self.student_mean = student_mean
        self.optimizer = optimizer
        self.num_epochs = num_epochs
        self.num_minibatches = num_minibatches
        self.max_grad_norm = max_grad_norm
        self.generator = generator if generator is not None else torch.Generator()
        self.keys = keys
        self.params = [p for group in optimizer.param_groups for p in group["params"]]

    def __call__(self, batch: TensorDictBase) -> dict[str, float]:
        batch = batch.select(*self.keys)
        n = batch.shape[0]
        size = n // self.num_minibatches
        if size < 1:
            raise ValueError(f"a batch of {n} samples cannot make {self.num_minibatches} minibatches")
        losses = []
        for _ in range(self.num_epochs):
            order = torch.randperm(n, device=self.generator.device, generator=self.generator).to(batch.device)
            for i in range(self.num_minibatches):
                loss = imitation_loss(self.student_mean, batch[order[i * size : (i + 1) * size]])
                self.optimizer.zero_grad(set_to_none=True)
                loss.backward()
                nn.utils.clip_grad_norm_(self.params, self.max_grad_norm)
                self.optimizer.step()
                losses.append(loss.detach())
        return {"loss_imitation": float(torch.stack(losses).mean())}
