"""Fit the LSTM actuator network (legged_gym ANYmal shape) on logged joint sequences.

    python -m leggedrl.envs.actuators.fit --data FILE.npz --out NET.pt [--epochs 120 --seq-len 50 --device cpu]
    python -m leggedrl.envs.actuators.fit --generate FILE.npz [--sequences 4096 --steps 400 --seed 0]

The data file holds ``pos_error``, ``joint_vel`` and ``torque`` arrays of shape ``[S, T]``
sampled at the physics rate (see :mod:`leggedrl.envs.actuators.sea_data`, which writes such files from a
simulated series-elastic actuator). Training uses truncated back-propagation through time:
each mini-batch of whole sequences is cut into consecutive windows of ``--seq-len`` steps and
the LSTM state is carried (detached) from one window to the next, so the net learns from the
zero state of a reset onward, as it is used in the simulator. Sequences are split into train
and validation sets; validation runs each sequence in one pass. RMSEs are printed in N m.

The shipped ``leggedrl/envs/actuators/anymal_sea_lstm.pt`` came from the two commands above with
their default options (4096 x 2 s sequences, seed 0; 120 epochs: ~4.5 min on 2 CPU cores).
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import Tensor

from leggedrl.envs.actuators import ActuatorNet
from leggedrl.envs.actuators.sea_data import SEADataConfig, describe, generate_dataset, load_dataset


@dataclass
class FitConfig:
    """Training hyper-parameters."""

    epochs: int = 120
    seq_len: int = 50  # truncated-BPTT window [samples]
    batch_size: int = 128  # sequences per mini-batch
    lr: float = 1e-2  # Adam learning rate at the start (cosine-decayed to lr * 0.02)
    grad_clip: float = 1.0  # max global gradient norm
    val_fraction: float = 0.1  # share of sequences held out
    seed: int = 0
    device: str = "cpu"
    log_every: int = 5  # print train/val RMSE every this many epochs


@dataclass
class FitReport:
    """Outcome of a fit; RMSEs in N m against the measured torque (and noise-free if logged)."""

    initial_val_rmse: float
    train_rmse: float
    val_rmse: float
    val_rmse_true: float | None
    torque_std: float
    epochs: int
    seconds: float
    history: list[tuple[int, float, float]] = field(default_factory=list)  # (epoch, train, val)

    @property
    def val_relative(self) -> float:
        """Validation RMSE as a fraction of the validation torque std."""
        return self.val_rmse / self.torque_std


def sequences_to_tensors(data: dict, device: str) -> tuple[Tensor, Tensor, Tensor | None]:
    """Stack logged arrays into inputs ``[S, T, 2]``, targets ``[S, T]`` and optional clean targets."""
    inputs = np.stack([data["pos_error"], data["joint_vel"]], axis=-1).astype(np.float32)
    x = torch.from_numpy(inputs).to(device)
    y = torch.from_numpy(np.asarray(data["torque"], dtype=np.float32)).to(device)
    y_true = None
    if "torque_true" in data:
        y_true = torch.from_numpy(np.asarray(data["torque_true"], dtype=np.float32)).to(device)
    return x, y, y_true


def split_by_sequence(num_sequences: int, val_fraction: float, seed: int) -> tuple[Tensor, Tensor]:
    """Random disjoint train/validation sequence indices (at least one of each)."""
    order = torch.randperm(num_sequences, generator=torch.Generator().manual_seed(seed))
    num_val = min(max(1, round(num_sequences * val_fraction)), num_sequences - 1)
    return order[num_val:], order[:num_val]


@torch.no_grad()
def rmse(net: ActuatorNet, x: Tensor, y: Tensor) -> float:
    """RMSE [N m] of the net run over whole sequences from the zero state."""
    prediction, _ = net(x)
    return float(torch.sqrt(torch.mean((prediction - y) ** 2)))


def train_epoch(
    net: ActuatorNet, optimizer: torch.optim.Optimizer, x: Tensor, y: Tensor, cfg: FitConfig, gen: torch.Generator
) -> float:
    """One pass over the training sequences with truncated BPTT; returns the train RMSE [N m]."""
    net.train()
    scale = float(net.out_scale)
    order = torch.randperm(x.shape[0], generator=gen).to(x.device)
    squared_error, count = 0.0, 0
    for start in range(0, x.shape[0], cfg.batch_size):
        batch = order[start : start + cfg.batch_size]
        xb, yb = x[batch], y[batch]
        state = None
        for t0 in range(0, x.shape[1], cfg.seq_len):
            prediction, state = net(xb[:, t0 : t0 + cfg.seq_len], state)
            error = (prediction - yb[:, t0 : t0 + cfg.seq_len]) / scale  # unit-scale loss
            loss = torch.mean(error**2)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(net.parameters(), cfg.grad_clip)
            optimizer.step()
            state = (state[0].detach(), state[1].detach())
            squared_error += float(loss.detach()) * error.numel() * scale**2
            count += error.numel()
    net.eval()
    return math.sqrt(squared_error / count)


def fit_actuator_net(data: dict, cfg: FitConfig, net: ActuatorNet | None = None) -> tuple[ActuatorNet, FitReport]:
    """Fit ``net`` (a fresh :class:`ActuatorNet` if None) and keep the best-validation weights."""
    torch.manual_seed(cfg.seed)
    net = (net or ActuatorNet()).to(cfg.device)
    x, y, y_true = sequences_to_tensors(data, cfg.device)
    train_idx, val_idx = split_by_sequence(x.shape[0], cfg.val_fraction, cfg.seed)
    train_idx, val_idx = train_idx.to(cfg.device), val_idx.to(cfg.device)
    x_train, y_train, x_val, y_val = x[train_idx], y[train_idx], x[val_idx], y[val_idx]
    optimizer = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, T_max=max(1, cfg.epochs), eta_min=cfg.lr * 0.02)
    gen = torch.Generator().manual_seed(cfg.seed + 1)

    net.eval()
    initial_val = rmse(net, x_val, y_val)
    best_val, best_state = initial_val, {k: v.clone() for k, v in net.state_dict().items()}
    history: list[tuple[int, float, float]] = []
    started = time.perf_counter()
    for epoch in range(1, cfg.epochs + 1):
        train_rmse = train_epoch(net, optimizer, x_train, y_train, cfg, gen)
        schedule.step()
        val_rmse = rmse(net, x_val, y_val)
        history.append((epoch, train_rmse, val_rmse))
        if val_rmse < best_val:
            best_val = val_rmse
            best_state = {k: v.clone() for k, v in net.state_dict().items()}
        if epoch % cfg.log_every == 0 or epoch == cfg.epochs:
            print(
                f"epoch {epoch:4d}  train RMSE {train_rmse:7.3f} N m  val RMSE {val_rmse:7.3f} N m  "
                f"({time.perf_counter() - started:.0f} s)",
                flush=True,
            )
    net.load_state_dict(best_state)
    report = FitReport(
        initial_val_rmse=initial_val,
        train_rmse=rmse(net, x_train, y_train),
        val_rmse=best_val,
        val_rmse_true=None if y_true is None else rmse(net, x_val, y_true[val_idx]),
        torque_std=float(y_val.std()),
        epochs=cfg.epochs,
        seconds=time.perf_counter() - started,
        history=history,
    )
    return net.cpu(), report


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """Command-line options (see the module docstring)."""
    defaults = FitConfig()
    parser = argparse.ArgumentParser(description="Fit (or generate data for) the LSTM actuator net.")
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--data", type=Path, help="logged sequences (.npz) to fit on")
    mode.add_argument("--generate", type=Path, metavar="FILE", help="write simulated SEA sequences to FILE and exit")
    parser.add_argument("--out", type=Path, help="where to write the fitted net (.pt); required with --data")
    parser.add_argument("--epochs", type=int, default=defaults.epochs)
    parser.add_argument("--seq-len", type=int, default=defaults.seq_len)
    parser.add_argument("--batch-size", type=int, default=defaults.batch_size)
    parser.add_argument("--lr", type=float, default=defaults.lr)
    parser.add_argument("--val-fraction", type=float, default=defaults.val_fraction)
    parser.add_argument("--device", default=defaults.device)
    parser.add_argument("--seed", type=int, default=defaults.seed, help="split/init seed, or data seed with --generate")
    parser.add_argument("--sequences", type=int, default=SEADataConfig.num_sequences, help="with --generate")
    parser.add_argument(
        "--steps", type=int, default=SEADataConfig.num_steps, help="with --generate: samples per sequence"
    )
    parser.add_argument("--log-every", type=int, default=defaults.log_every)
    args = parser.parse_args(argv)
    if args.data is not None and args.out is None:
        parser.error("--out is required with --data")
    return args


def main(argv: list[str] | None = None) -> FitReport | None:
    """Run the CLI; returns the fit report (None after --generate)."""
    args = parse_args(argv)
    if args.generate is not None:
        data_cfg = SEADataConfig(num_sequences=args.sequences, num_steps=args.steps, seed=args.seed)
        data = generate_dataset(args.generate, data_cfg)
        print(f"wrote {args.generate}: {args.sequences} x {args.steps} samples; {describe(data)}")
        return None
    cfg = FitConfig(
        epochs=args.epochs,
        seq_len=args.seq_len,
        batch_size=args.batch_size,
        lr=args.lr,
        val_fraction=args.val_fraction,
        seed=args.seed,
        device=args.device,
        log_every=args.log_every,
    )
    data = load_dataset(args.data)
    net, report = fit_actuator_net(data, cfg)
    true_part = "" if report.val_rmse_true is None else f", vs noise-free torque {report.val_rmse_true:.3f} N m"
    print(
        f"train RMSE {report.train_rmse:.3f} N m; val RMSE {report.val_rmse:.3f} N m "
        f"({100 * report.val_relative:.1f} % of torque std {report.torque_std:.2f} N m){true_part}; "
        f"initial val RMSE {report.initial_val_rmse:.3f} N m; {report.seconds:.0f} s"
    )
    meta = {
        "train_rmse": report.train_rmse,
        "val_rmse": report.val_rmse,
        "val_rmse_true": report.val_rmse_true,
        "val_torque_std": report.torque_std,
        "data_file": Path(args.data).name,
        "fit": asdict(cfg),
        "data_params": data.get("params", {}),
    }
    net.save(args.out, meta=meta)
    print(f"wrote {args.out}")
    return report


if __name__ == "__main__":
    main()
