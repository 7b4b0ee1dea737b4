"""A TransformedEnv whose `step_and_maybe_reset` never waits for the GPU.

TorchRL's `maybe_reset` asks `done.any()` every step, and its `reset` checks the result with more
`.any()` / `.all()` calls: each one is a device-to-host copy that blocks Python until the GPU has
finished the step. The CPU then cannot queue the next step's kernels while the GPU runs this one's
physics, so every step costs the CPU's issue time *plus* the GPU's time. Here the reset is asked for
every step with the done flags as the mask, and each entry the reset returns is taken where the mask
is set (`torch.where`): no branch on a GPU value, so no sync. Entries the reset does not return (the
policy's outputs the carrier still holds) are left as they are: the policy overwrites them next step.
(`TensorDictBase.where(..., pad=0)` would pad them with `torch.tensor(0, device=...)`: a blocking
host-to-device copy per entry and step, which the GPU test caught.)

The price is a masked reset every step, also when no world is done. It suits envs whose `_reset`
honours a `"_reset"` mask with masked tensor arithmetic (no boolean indexing, no host reads), for which
an all-false mask changes nothing; `LeggedEnv` is one. Select it with `sync_free_reset=true`
(`conf/train.yaml`); `benchmarks/throughput.py` compares the two.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs import TransformedEnv


class SyncFreeResetEnv(TransformedEnv):
    def maybe_reset(self, tensordict: TensorDictBase) -> TensorDictBase:
        if not self._simple_done:
            raise ValueError(
                f"{type(self).__name__} needs root 'done' and 'terminated' entries; "
                f"this env's done keys are {self.done_keys}"
            )
        done = tensordict.get("done")
        request = TensorDict({"_reset": done.clone()}, batch_size=self.batch_size, device=self.device)
        fresh = self._reset(request)
        take = done.reshape(tensordict.shape)
        for key, new in fresh.items(include_nested=True, leaves_only=True):
            old = tensordict.get(key, None)
            if old is not None:  # else an entry only the reset makes: nothing to keep
                new = torch.where(take.reshape(take.shape + (1,) * (old.dim() - take.dim())), new, old)
            tensordict.set(key, new)  # a new tensor, not in place: `old` may be in the collected batch
        return tensordict
