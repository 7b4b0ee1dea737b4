"""How far the bfloat16 update's forward pass is from fp32's, on a trained policy's own rollout.

    python scripts/bf16_error.py --checkpoint logs/a1_rough/<date>/model_1500.pt [--num-envs 1024] [--steps 40]

`algo.update.autocast=bf16` runs the update's networks in bfloat16 while the rollout's log-probabilities stay float32,
so PPO's ratio exp(log p_bf16 - log p_fp32) carries the rounding before any step is taken. This rolls the
checkpoint's policy out on its own terrain (on the CPU, whose autocast rounds as a GPU's does) and prints how far that
ratio is from 1, against PPO's clip range, and how far the critic's values move (docs/results.md 21.2).
"""

from __future__ import annotations

import argparse
import contextlib

import torch
from omegaconf import OmegaConf
from torchrl.envs.utils import ExplorationType, set_exploration_type

import leggedrl.runtime.config  # noqa: F401  (registers the schema the saved config was composed with)
from leggedrl.runtime import checkpoint as ckpt
from leggedrl.runtime.build import make_env, make_training_graph


def precision_error(actor, critic, batch, device_type: str = "cpu") -> dict[str, torch.Tensor]:
    """|ratio - 1| of every sample's action under bfloat16 autocast against float32, and |value_bf16 - value_fp32|."""

    def forward(bf16: bool):
        precision = torch.autocast(device_type, dtype=torch.bfloat16) if bf16 else contextlib.nullcontext()
        with torch.no_grad(), precision:
            log_prob = actor.get_dist(batch.clone()).log_prob(batch["action"]).float()
            value = critic(batch.clone())["state_value"].float()
        return log_prob, value

    log_prob32, value32 = forward(False)
    log_prob16, value16 = forward(True)
    return {
        "ratio_error": ((log_prob16 - log_prob32).exp() - 1).abs().flatten(),
        "value_error": (value16 - value32).abs().flatten(),
        "value": value32.abs().flatten(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoint", required=True, help="a model_<iteration>.pt, or a run directory")
    parser.add_argument("--num-envs", type=int, default=1024)
    parser.add_argument("--steps", type=int, default=40, help="policy steps of the rollout")
    args = parser.parse_args()
    state = ckpt.load(args.checkpoint, map_location="cpu")
    cfg = OmegaConf.create(state["config"])
    cfg.device = "cpu"
    env = make_env(cfg, torch.device("cpu"), num_envs=args.num_envs, seed=0)
    graph = make_training_graph(cfg, env, torch.device("cpu"))
    graph.actor.load_state_dict(state["actor"])
    graph.critic.load_state_dict(state["critic"])
    # sampled actions, as the collector's: at the distribution's mean a rounding of the mean moves log p only to
    # second order, which would hide the ratio's error
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        batch = env.rollout(args.steps, graph.actor, break_when_any_done=False).reshape(-1)
    errors = precision_error(graph.actor, graph.critic, batch)
    clip = float(cfg.algo.loss.get("clip_epsilon", 0.2))
    ratio, value_error, value = errors["ratio_error"], errors["value_error"], errors["value"]
    print(f"{ratio.numel()} samples ({args.num_envs} robots x {args.steps} steps), iteration {state['iteration']}")
    print(
        f"|ratio - 1| from bf16: mean {ratio.mean():.5f}, 95th percentile {ratio.quantile(0.95):.5f}, "
        f"max {ratio.max():.5f} (clip range {clip})"
    )
    print(
        f"|value_bf16 - value_fp32|: mean {value_error.mean():.5f}, 95th percentile {value_error.quantile(0.95):.5f} "
        f"(mean |value| {value.mean():.3f})"
    )


if __name__ == "__main__":
    main()
