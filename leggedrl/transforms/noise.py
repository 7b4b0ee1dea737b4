"""Uniform observation noise as a TorchRL transform (works on any TorchRL env).

    obs <- obs + scale * U(-1, 1)

`scale` is a float or a vector broadcastable to the observation's last dimension (legged_gym builds
one noise scale per observation element). The noise is applied to step *and* reset outputs while
`enabled` is true. It deliberately ignores nn.Module train/eval mode: `TransformedEnv` puts every
transform in eval mode when it is attached, so a noise keyed on `self.training` would be silently
off in training. Turn it off explicitly (`set_enabled(False)`) for evaluation.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from torchrl.envs.transforms import Transform


class UniformObservationNoise(Transform):
    def __init__(
        self,
        scale: float | Sequence[float] | torch.Tensor,
        in_keys: Sequence = ("observation",),
        generator: torch.Generator | None = None,
        enabled: bool = True,
    ):
        super().__init__(in_keys=list(in_keys), out_keys=list(in_keys))
        scale = torch.as_tensor(scale, dtype=torch.float32)
        if torch.any(scale < 0):
            raise ValueError(f"noise scales must be >= 0, got {scale.tolist()}")
        # a buffer so that env.to(device) moves it with the transform
        self.register_buffer("scale", scale)
        self.generator = generator
        self.enabled = enabled

    def set_enabled(self, enabled: bool) -> UniformObservationNoise:
        self.enabled = bool(enabled)
        return self

    def _apply_transform(self, obs: torch.Tensor) -> torch.Tensor:
        if not self.enabled:
            return obs
        if self.scale.numel() > 1 and self.scale.shape[-1] != obs.shape[-1]:
            raise ValueError(f"noise scale has {self.scale.shape[-1]} elements but the observation has {obs.shape[-1]}")
        u = torch.rand(obs.shape, device=obs.device, dtype=obs.dtype, generator=self.generator)
        return obs + (2.0 * u - 1.0) * self.scale.to(obs.device, obs.dtype)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        # Transform._reset is a no-op by default: without this, reset observations stay clean.
        return self._call(tensordict_reset)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict)
