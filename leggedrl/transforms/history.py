"""The last N observations of each env as the policy's input, as a TorchRL transform (works on ANY TorchRL env).

    observation (..., D)  ->  observation (..., N * D) = [o_{t-N+1}, ..., o_{t-1}, o_t]   (newest last)

The stacked history *replaces* the observation under the same key, so the actor, the critic, the
loss, the collectors and the exporter, which all read `"observation"`, need no change, and the
models' input size follows the transformed observation spec (`make_training_graph` reads it there).

On a reset, the history of each env that is reset is filled with its first observation (rsl_rl's
and Isaac Lab's rule: no zeros that the policy never sees later); the other envs' histories are left
as they are (TorchRL's partial reset through the `"_reset"` mask).

Why not torchrl's `CatFrames` (same layout): its partial reset asks `_reset.all()` and indexes with
the boolean mask (host reads), and it allocates its buffer by rebinding it on the first call. Here
every step and reset is masked tensor arithmetic on one buffer allocated at the first reset and
written in place ever after, so a CUDA graph can capture it (leggedrl/collectors/graphed.py).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, TensorSpec, Unbounded
from torchrl.envs.transforms import Transform


class ObservationHistory(Transform):
    """Keep the last `length` observations of `in_keys` per env and write them, flattened, to `out_keys`."""

    def __init__(
        self,
        length: int,
        in_keys: Sequence = ("observation",),
        out_keys: Sequence | None = None,
        reset_key: str = "_reset",
    ):
        if not isinstance(length, int) or isinstance(length, bool) or length < 1:
            raise ValueError(f"observation history length={length!r} is invalid: it must be an integer >= 1")
        in_keys = list(in_keys)
        super().__init__(in_keys=in_keys, out_keys=list(out_keys) if out_keys is not None else in_keys)
        self.length = length
        self.reset_key = reset_key
        for i in range(len(in_keys)):
            # (*batch, length, D), oldest first; allocated at the first reset (the size comes from the env)
            self.register_buffer(self._buffer_name(i), None)

    @staticmethod
    def _buffer_name(i: int) -> str:
        return f"_history_{i}"

    def _history(self, i: int, obs: torch.Tensor) -> torch.Tensor:
        history = getattr(self, self._buffer_name(i))
        wanted = (*obs.shape[:-1], self.length, obs.shape[-1])
        if history is None or history.shape != wanted or history.device != obs.device:
            # once, before any step is recorded: filled with the first observation, as after a reset
            history = obs.unsqueeze(-2).expand(wanted).clone()
            setattr(self, self._buffer_name(i), history)
        return history

    # ------------------------------------------------------------------------------------------- step
    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        for i, (in_key, out_key) in enumerate(zip(self.in_keys, self.out_keys)):
            obs = next_tensordict.get(in_key)
            history = self._history(i, obs)
            history[..., :-1, :] = history[..., 1:, :].clone()  # shift one slot older (overlapping: copy first)
            history[..., -1, :] = obs
            next_tensordict.set(out_key, history.flatten(-2).clone())  # the buffer changes next step
        return next_tensordict

    # ------------------------------------------------------------------------------------------ reset
    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get(self.reset_key, None)
        batch = tensordict_reset.batch_size
        for i, (in_key, out_key) in enumerate(zip(self.in_keys, self.out_keys)):
            obs = tensordict_reset.get(in_key)
            history = self._history(i, obs)
            first = obs.unsqueeze(-2).expand_as(history)
            if mask is None:  # a full reset
                history.copy_(first)
            else:
                # the mask may carry trailing singleton dims ((N, 1) like "done"); reduce it to the batch
                reset = mask.reshape(*batch, -1).any(-1).reshape(*batch, 1, 1)
                history.copy_(torch.where(reset, first, history))
            tensordict_reset.set(out_key, history.flatten(-2).clone())
        return tensordict_reset

    # ------------------------------------------------------------------------------------------- spec
    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        for in_key, out_key in zip(self.in_keys, self.out_keys):
            observation_spec[out_key] = self._stacked_spec(observation_spec[in_key], in_key)
        return observation_spec

    def _stacked_spec(self, spec: TensorSpec, key) -> TensorSpec:
        shape = torch.Size((*spec.shape[:-1], spec.shape[-1] * self.length))
        if isinstance(spec, Bounded):
            low, high = (torch.cat([bound] * self.length, dim=-1) for bound in (spec.space.low, spec.space.high))
            return Bounded(low=low, high=high, shape=shape, dtype=spec.dtype, device=spec.device)
        if isinstance(spec, Unbounded):
            return Unbounded(shape=shape, dtype=spec.dtype, device=spec.device)
        raise TypeError(
            f"ObservationHistory stacks Bounded or Unbounded observations; {key!r} has a {type(spec).__name__} spec"
        )
