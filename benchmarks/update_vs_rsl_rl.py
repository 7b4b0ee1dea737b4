"""Our PPO update against rsl_rl's on the same batch: the design target "≤ rsl_rl's time on the same card".

    python benchmarks/update_vs_rsl_rl.py [--num-envs 4096] [--steps 24] [--device cuda]

Both updates run the paper's settings (5 epochs x 4 minibatches, 512-256-128 ELU actor and critic, 48
observations, 12 actions, clipped value loss, KL-adaptive learning rate, grad clip 1.0) on a synthetic
rollout of num_envs x steps transitions; the time of `update()` alone is compared (rollout storage and
returns are rsl_rl's own). Variants of ours: the default eager `PPOUpdate` and, on CUDA, the CUDA-graph
update (`algo/update=cuda_graph`). rsl_rl (`pip install rsl-rl-lib==2.3.3 GitPython`) is only needed here.
Prints ms per update and the ratio to rsl_rl; benchmarks never assert.
"""

from __future__ import annotations

import argparse
import time

import torch
from tensordict import TensorDict
from torchrl.objectives import KLAdaptiveLR

from leggedrl.models import make_actor, make_critic
from leggedrl.objectives import GraphedPPOUpdate, PPOUpdate, RslClipPPOLoss
from leggedrl.runtime.utils import seconds_per_call, synchronize

OBS, ACT, HIDDEN = 48, 12, [512, 256, 128]


def rsl_rl_update(num_envs: int, steps: int, device: torch.device):
    from rsl_rl.algorithms import PPO
    from rsl_rl.modules import ActorCritic

    policy = ActorCritic(
        OBS, OBS, ACT, actor_hidden_dims=HIDDEN, critic_hidden_dims=HIDDEN, activation="elu", init_noise_std=1.0
    ).to(device)
    ppo = PPO(
        policy,
        num_learning_epochs=5,
        num_mini_batches=4,
        clip_param=0.2,
        gamma=0.99,
        lam=0.95,
        value_loss_coef=1.0,
        entropy_coef=0.01,
        learning_rate=1e-3,
        max_grad_norm=1.0,
        use_clipped_value_loss=True,
        schedule="adaptive",
        desired_kl=0.01,
        device=str(device),
    )
    ppo.init_storage("rl", num_envs, steps, [OBS], [OBS], [ACT])
    g = torch.Generator(device).manual_seed(0)

    def fill():
        for _ in range(steps):
            obs = torch.randn(num_envs, OBS, device=device, generator=g)
            ppo.act(obs, obs)
            rewards = torch.randn(num_envs, device=device, generator=g)
            dones = torch.rand(num_envs, device=device, generator=g) < 0.001
            ppo.process_env_step(rewards, dones, {})
        ppo.compute_returns(torch.randn(num_envs, OBS, device=device, generator=g))

    def timed_update(reps: int) -> float:
        """Seconds per `ppo.update()`, the storage refilled (untimed) before each: an update consumes it."""
        total = 0.0
        for i in range(reps + 2):  # two warm-ups
            fill()
            synchronize(device)
            t = time.perf_counter()
            ppo.update()
            synchronize(device)
            total += (time.perf_counter() - t) if i >= 2 else 0.0
        return total / reps

    return timed_update


def our_batch(num_envs: int, steps: int, device: torch.device, actor) -> TensorDict:
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    n = num_envs * steps
    g = torch.Generator(device).manual_seed(0)
    td = TensorDict({"observation": torch.randn(n, OBS, device=device, generator=g)}, [n], device=device)
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        actor(td)
    for key in ("advantage", "value_target", "state_value"):
        td[key] = torch.randn(n, 1, device=device, generator=g)
    return td


def our_update(update_class, num_envs: int, steps: int, device: torch.device):
    actor, critic = make_actor(OBS, ACT, HIDDEN).to(device), make_critic(OBS, HIDDEN).to(device)
    loss = RslClipPPOLoss(
        actor_network=actor,
        critic_network=critic,
        clip_epsilon=0.2,
        clip_value=0.2,
        loss_critic_type="l2",
        critic_coeff=1.0,
        entropy_coeff=0.01,
    )
    opt = torch.optim.Adam(loss.parameters(), lr=1e-3, fused=device.type == "cuda")
    update = update_class(
        loss,
        opt,
        KLAdaptiveLR(opt, 0.01),
        num_epochs=5,
        num_minibatches=4,
        generator=torch.Generator(device).manual_seed(0),
    )
    batch = our_batch(num_envs, steps, device, actor)
    return lambda: update(batch)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-envs", type=int, default=4096)
    parser.add_argument("--steps", type=int, default=24)
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    args = parser.parse_args()
    device = torch.device(args.device)
    card = torch.cuda.get_device_name(device) if device.type == "cuda" else "cpu"
    n = args.num_envs * args.steps
    print(f"# {card}; {n:,} samples per update (5 epochs x 4 minibatches), 512-256-128 ELU")
    try:
        rsl_timed_update = rsl_rl_update(args.num_envs, args.steps, device)
    except ImportError as e:
        raise SystemExit(f"rsl_rl is not installed ({e}): pip install rsl-rl-lib==2.3.3 GitPython") from e
    rsl_ms = rsl_timed_update(args.reps) * 1e3
    rows = [("rsl_rl 2.3.3 PPO.update", rsl_ms)]
    variants = [("leggedrl PPOUpdate", PPOUpdate)]
    if device.type == "cuda":
        variants.append(("leggedrl GraphedPPOUpdate (cuda_graph)", GraphedPPOUpdate))
    for name, cls in variants:
        # seconds_per_call's untimed warm-ups cover the CUDA-graph update's eager call and capture
        ms = seconds_per_call(our_update(cls, args.num_envs, args.steps, device), args.reps, device) * 1e3
        rows.append((name, ms))
    print("\n| update | ms | ÷ rsl_rl |\n|---|---|---|")
    for name, ms in rows:
        print(f"| {name} | {ms:.1f} | {ms / rsl_ms:.2f} |")


if __name__ == "__main__":
    main()
