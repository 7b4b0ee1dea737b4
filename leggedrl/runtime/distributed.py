"""Data-parallel training over torch.distributed: `torchrun --nproc_per_node=N -m leggedrl.train ...`.

Each rank simulates its own `num_envs` robots on its own device and computes gradients on its own
rollout; the gradients (and the KL that drives the adaptive learning rate) are averaged over the ranks
every minibatch, so the parameters stay identical everywhere without ever being sent again. Rank 0
alone logs and writes checkpoints.

Launched without torchrun (no WORLD_SIZE in the environment) nothing here touches torch.distributed:
every helper is then a no-op, so a single-process run behaves exactly as it does without this module.
NCCL's own settings (NVLink multicast included) are left as the environment gives them.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Collection, Iterable, Mapping

import torch
import torch.distributed as dist

from leggedrl.runtime.utils import resolve_device

_owns_group = False  # whether `init` created the process group (and `shutdown` should destroy it)


def launched() -> bool:
    """Whether this process was started by torchrun (or another launcher setting WORLD_SIZE)."""
    return "WORLD_SIZE" in os.environ


def init(device: str = "auto") -> torch.device:
    """Join the process group torchrun describes (RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR/PORT).

    Returns this rank's device: `cuda:LOCAL_RANK` when `device` resolves to CUDA (NCCL), else the
    CPU (gloo). Without torchrun it is just `resolve_device(device)`.
    """
    global _owns_group
    resolved = resolve_device(device)
    if not launched():
        return resolved
    if resolved.type == "cuda":
        resolved = torch.device("cuda", int(os.environ.get("LOCAL_RANK", 0)))
        torch.cuda.set_device(resolved)
    if not dist.is_initialized():
        if resolved.type == "cuda":
            dist.init_process_group("nccl", device_id=resolved)
        else:
            dist.init_process_group("gloo")
        _owns_group = True
    return resolved


def shutdown() -> None:
    global _owns_group
    if _owns_group and dist.is_initialized():
        dist.destroy_process_group()
    _owns_group = False


def active() -> bool:
    return dist.is_available() and dist.is_initialized()


def rank() -> int:
    return dist.get_rank() if active() else 0


def world_size() -> int:
    return dist.get_world_size() if active() else 1


def is_main() -> bool:
    return rank() == 0


def all_reduce_mean_(tensor: torch.Tensor) -> torch.Tensor:
    """Average `tensor` over the ranks, in place (bit-identical result on every rank); returns it."""
    if active() and world_size() > 1:
        dist.all_reduce(tensor, op=dist.ReduceOp.SUM)
        tensor.div_(world_size())
    return tensor


def average_gradients(params: Iterable[torch.nn.Parameter]) -> None:
    """Replace every parameter's gradient by its mean over the ranks: one all-reduce of one flat bucket.

    A parameter without a gradient counts as a zero gradient, so every rank sends the same layout.
    """
    if not (active() and world_size() > 1):
        return
    params = [p for p in params if p.requires_grad]
    for p in params:
        if p.grad is None:
            p.grad = torch.zeros_like(p)
    bucket = torch.cat([p.grad.reshape(-1) for p in params])
    all_reduce_mean_(bucket)
    offset = 0
    for p in params:
        n = p.grad.numel()
        p.grad.copy_(bucket[offset : offset + n].view_as(p.grad))
        offset += n


def broadcast_parameters(module: torch.nn.Module, src: int = 0) -> None:
    """Copy rank `src`'s parameters and buffers to every rank, so all ranks start identical."""
    if not (active() and world_size() > 1):
        return
    with torch.no_grad():
        for tensor in [*module.parameters(), *module.buffers()]:
            dist.broadcast(tensor.data, src=src)


def reduce_stats(
    stats: Mapping[str, float],
    sum_keys: Collection[str] = (),
    count_key: str | None = None,
    counted: Callable[[str], bool] = lambda key: False,
) -> dict[str, float]:
    """Combine one dict of float statistics per rank into the statistics of all ranks together.

    - a key in `sum_keys` is a total: summed over the ranks;
    - a key for which `counted(key)` holds is a mean over the `stats[count_key]` items (e.g. finished
      episodes) of its rank: averaged weighted by those counts (a rank without the key had none);
    - any other key is a mean over equally many items per rank (e.g. robots): plain mean over the ranks
      that report it.

    The dicts may hold different keys (a rank with no finished episode has no per-episode means), so
    they are gathered as objects: one small exchange per call. Every rank gets the same result.
    """
    if not (active() and world_size() > 1):
        return dict(stats)
    gathered: list[dict[str, float]] = [None] * world_size()  # type: ignore[list-item]
    dist.all_gather_object(gathered, dict(stats))
    keys = list(dict.fromkeys(k for s in gathered for k in s))  # rank 0's order first
    out: dict[str, float] = {}
    for key in keys:
        have = [s for s in gathered if key in s]
        if key in sum_keys:
            out[key] = sum(float(s[key]) for s in have)
        elif count_key is not None and counted(key):
            total = sum(float(s[count_key]) for s in have)
            out[key] = sum(float(s[key]) * float(s[count_key]) for s in have) / total if total > 0 else 0.0
        else:
            out[key] = sum(float(s[key]) for s in have) / len(have)
    return out
