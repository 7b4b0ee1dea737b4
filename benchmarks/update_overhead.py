"""Fixed cost of one PPO minibatch step (loss + backward + clip + Adam + LR rule), apart from the math.

    python benchmarks/update_overhead.py [--device cuda]
A tiny network on a tiny minibatch isolates the per-minibatch framework overhead (TorchRL loss,
TensorDict, optimizer, the KL host sync); the legged_gym-sized network on the same minibatch shows
how much the network adds. Prints milliseconds per minibatch step; never asserts.
"""

from __future__ import annotations

import argparse

import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.objectives import KLAdaptiveLR

from leggedrl.models import make_actor, make_critic
from leggedrl.objectives import PPOUpdate, RslClipPPOLoss
from leggedrl.runtime.utils import seconds_per_call


def ms_per_minibatch(samples: int, hidden: tuple[int, ...], device: torch.device) -> float:
    actor, critic = make_actor(48, 12, hidden).to(device), make_critic(48, hidden).to(device)
    loss = RslClipPPOLoss(
        actor_network=actor,
        critic_network=critic,
        clip_epsilon=0.2,
        clip_value=0.2,
        loss_critic_type="l2",
        critic_coeff=1.0,
        entropy_coeff=0.01,
    )
    opt = torch.optim.Adam(loss.parameters(), lr=1e-3)
    update = PPOUpdate(loss, opt, KLAdaptiveLR(opt, 0.01))
    td = TensorDict({"observation": torch.randn(samples, 48, device=device)}, [samples], device=device)
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        actor(td)
    for key in ("advantage", "value_target", "state_value"):
        td[key] = torch.randn(samples, 1, device=device)
    steps = update.num_epochs * update.num_minibatches
    return seconds_per_call(lambda: update(td), 1, device) / steps * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--samples", type=int, nargs="+", default=[80, 98_304])
    args = parser.parse_args()
    device = torch.device(args.device)
    for samples in args.samples:
        for hidden in ((8,), (512, 256, 128)):
            ms = ms_per_minibatch(samples, hidden, device)
            print(f"device={device} minibatch={samples // 4} hidden={hidden}: {ms:.2f} ms per minibatch step")


if __name__ == "__main__":
    main()
