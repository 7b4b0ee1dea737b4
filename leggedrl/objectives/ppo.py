"""rsl_rl's PPO loss on TorchRL's ClipPPOLoss, with the analytic Gaussian KL.

`ClipPPOLoss(clip_epsilon=0.2, clip_value=0.2, loss_critic_type="l2", critic_coeff=1.0,
entropy_coeff=0.01)` already computes rsl_rl v1.0.2's loss exactly (surrogate, clipped value loss,
entropy bonus). What differs is the KL it reports: TorchRL's `kl_approx` is the sample estimate
mean(log pi_old(a) - log pi_new(a)), which is noisy and can be negative; rsl_rl's adaptive learning
rate is driven by the closed-form KL(pi_old || pi_new) of the two diagonal Gaussians. This subclass
reports that one under `kl_approx`, so `KLAdaptiveLR.step(loss_td["kl_approx"])` is the paper's rule.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torch.distributions import Normal
from torchrl.objectives import ClipPPOLoss


def gaussian_kl(old_loc, old_scale, new_loc, new_scale) -> torch.Tensor:
    """KL(N(old) || N(new)) summed over the action dimensions, one value per sample."""
    var_ratio = (old_scale / new_scale) ** 2
    mean_term = ((old_loc - new_loc) / new_scale) ** 2
    return 0.5 * torch.sum(var_ratio + mean_term - 1.0 - torch.log(var_ratio), dim=-1)


class RslClipPPOLoss(ClipPPOLoss):
    """ClipPPOLoss whose `kl_approx` output is the analytic KL between behaviour and current policy.

    The behaviour policy's `loc`/`scale` come from the rollout; they are read before the actor
    re-runs on the minibatch, because that re-run overwrites those keys.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # TorchRL keeps clip_value as a device buffer and tests it with `if self.clip_value:` twice per
        # call: a host read of the GPU each time, and impossible inside a CUDA graph. A Python float
        # gives the same clamp.
        clip = self._buffers.pop("clip_value", None)
        if clip is not None:
            self.clip_value = float(clip)

    def _log_weight(self, tensordict: TensorDictBase, adv_shape: torch.Size):
        old_loc, old_scale = tensordict.get("loc"), tensordict.get("scale")
        log_weight, dist, _, log_is_weight = super()._log_weight(tensordict, adv_shape)
        with torch.no_grad():
            base = getattr(dist, "base_dist", dist)
            kl = gaussian_kl(old_loc, old_scale, base.loc, base.scale).unsqueeze(-1)
        return log_weight, dist, kl, log_is_weight

    def _get_entropy(self, dist, adv_shape: torch.Size) -> torch.Tensor:
        """The Gaussian's entropy in closed form, as rsl_rl. It is finite for any std > 0 (the actor's
        std is clamped positive), so TorchRL's `entropy.isfinite().all()` check, a host read of the GPU
        every minibatch that a CUDA graph cannot hold, is skipped for this policy."""
        base = getattr(dist, "base_dist", dist)
        if isinstance(base, Normal):
            return dist.entropy().unsqueeze(-1)
        return super()._get_entropy(dist, adv_shape)
