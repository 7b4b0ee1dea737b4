"""Stop a run cleanly on SIGTERM / SIGINT: finish the iteration, write a checkpoint, exit.

Cluster schedulers (and `timeout`) send SIGTERM before killing a job; without this, everything since
the last periodic checkpoint is lost. The first signal only raises a flag that the training loop reads
at the end of an iteration; a second SIGINT falls through to Python's KeyboardInterrupt.
"""

from __future__ import annotations

import signal
import threading

import torch

from leggedrl.runtime import distributed


class StopSignal:
    """Context manager: `with StopSignal() as stop: ... if stop.requested(device): break`."""

    SIGNALS = (signal.SIGTERM, signal.SIGINT)

    def __init__(self) -> None:
        self._flag = False
        self._previous: dict[int, object] = {}

    def __enter__(self) -> StopSignal:
        if threading.current_thread() is threading.main_thread():  # signal handlers live there only
            for sig in self.SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def _handle(self, signum, frame) -> None:
        if self._flag and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self._flag = True

    def request(self) -> None:
        self._flag = True

    def requested(self, device: torch.device) -> bool:
        """True when this process (or, under torchrun, any rank) was asked to stop.

        Under torchrun every rank must leave the loop at the same iteration, or the next collective
        would hang: the flags are combined by one all-reduce (max) per iteration.
        """
        if not (distributed.active() and distributed.world_size() > 1):
            return self._flag
        flag = torch.tensor([float(self._flag)], device=device)
        torch.distributed.all_reduce(flag, op=torch.distributed.ReduceOp.MAX)
        return bool(flag.item())
