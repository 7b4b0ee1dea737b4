"""Random dropout of observation elements as a TorchRL transform (works on any TorchRL env).

    obs[..., where] <- fill_value   for each element, independently, with probability `probability`

A missing reading of a sensor (a height-scan point the depth camera did not see, Miki et al. 2021) as
the policy would get it: a fixed value in place of the reading, drawn afresh every step (and at reset).
`where` is a slice of the observation's last dimension (e.g. the height scan's slice of the env's layout).
The draw is one `torch.rand` from `generator` (the env's, which a CUDA-graph rollout registers) and a
`torch.where`: no host read, no state. Like the noise transform it ignores nn.Module train/eval mode
(`TransformedEnv` puts transforms in eval mode); evaluation leaves it out with the noise.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from torchrl.envs.transforms import Transform


class ObservationDropout(Transform):
    def __init__(
        self,
        probability: float,
        where: slice,
        fill_value: float = 0.0,
        in_keys: Sequence = ("observation",),
        generator: torch.Generator | None = None,
    ):
        if not 0.0 <= float(probability) <= 1.0:
            raise ValueError(f"dropout probability={probability!r} is invalid: it must be in [0, 1]")
        super().__init__(in_keys=list(in_keys), out_keys=list(in_keys))
        self.probability = float(probability)
        self.where = where
        self.fill_value = float(fill_value)
        self.generator = generator

    def _apply_transform(self, obs: torch.Tensor) -> torch.Tensor:
        part = obs[..., self.where]
        dropped = torch.rand(part.shape, device=obs.device, generator=self.generator) < self.probability
        out = obs.clone()
        out[..., self.where] = torch.where(dropped, torch.full_like(part, self.fill_value), part)
        return out

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)  # the reset's observation too (Transform._reset leaves it alone)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict)
