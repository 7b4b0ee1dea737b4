"""Uniform observation noise as a TorchRL transform (works on any TorchRL env).

    obs <- obs + scale * U(-1, 1)

`scale` is a float or a vector broadcastable to the observation's last dimension (legged_gym builds
one noise scale per observation element). The noise is applied to step *and* reset outputs, only in
training mode: `env.eval()` turns it off for evaluation and deployment checks.
"""

from __future__ import annotations

from typing import Sequence

import torch
from tensordict import TensorDictBase
from torchrl.envs.transforms import Transform


class UniformObservationNoise(Transform):
    def __init__(
        self,
        scale: float | Sequence[float] | torch.Tensor,
        in_keys: Sequence = ("observation",),
        generator: torch.Generator | None = None,
    ):
        super().__init__(in_keys=list(in_keys), out_keys=list(in_keys))
        scale = torch.as_tensor(scale, dtype=torch.float32)
        if torch.any(scale < 0):
            raise ValueError(f"noise scales must be >= 0, got {scale.tolist()}")
        # a buffer so that env.to(device) moves it with the transform
        self.register_buffer("scale", scale)
        self.generator = generator

    def _apply_transform(self, obs: torch.Tensor) -> torch.Tensor:
        if not self.training:
            return obs
        if self.scale.numel() > 1 and self.scale.shape[-1] != obs.shape[-1]:
            raise ValueError(
                f"noise scale has {self.scale.shape[-1]} elements but the observation has {obs.shape[-1]}"
            )
        u = torch.rand(obs.shape, device=obs.device, dtype=obs.dtype, generator=self.generator)
        return obs + (2.0 * u - 1.0) * self.scale.to(obs.device, obs.dtype)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        # Transform._reset is a no-op by default: without this, reset observations stay clean.
        return self._call(tensordict_reset)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict)
