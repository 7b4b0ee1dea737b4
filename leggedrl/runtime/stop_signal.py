"""Stop a run cleanly on SIGTERM / SIGINT or at a time limit: finish the iteration, write a checkpoint, exit 75.

Cluster schedulers (and `timeout`) send SIGTERM before killing a job; without this, everything since
the last periodic checkpoint is lost. The first signal (SIGTERM, or a first Ctrl-C) only raises a flag
that the training loop reads at the end of an iteration; a second one raises KeyboardInterrupt at once.
The handlers are TorchRL's `torchrl.checkpoint.StopOnSignal`; what this module adds is the combination
of the flags of all ranks under torchrun, the exit status, and a time limit that asks for the same stop
without a signal (`time_limit_s`: a job's wall-clock limit, or a box whose SIGTERM may not arrive).

A run stopped this way exits with EXIT_PREEMPTED = 75 (EX_TEMPFAIL of sysexits.h: "try again later"),
so a job script can tell "stopped early with a checkpoint, resume me" from success (0) and failure (1).
"""

from __future__ import annotations

import logging
import signal
import threading
import time

import torch
from torchrl.checkpoint import StopOnSignal

from leggedrl.runtime import distributed

log = logging.getLogger(__name__)

EXIT_PREEMPTED = 75  # EX_TEMPFAIL


class Preempted(SystemExit):
    """Raised after the checkpoint of a stopped run is written; exits the process with EXIT_PREEMPTED."""

    def __init__(self, checkpoint) -> None:
        super().__init__(EXIT_PREEMPTED)
        self.checkpoint = checkpoint


class StopSignal:
    """Context manager: `with StopSignal() as stop: ... if stop.requested(device): break`."""

    def __init__(self, time_limit_s: float | None = None, since: float | None = None) -> None:
        """`time_limit_s`: a stop is also requested once `time.perf_counter()` passes `since` (default: now) plus
        this many seconds, without any signal (a job's wall-clock limit, or a time box whose SIGTERM might not
        arrive)."""
        self._signals = StopOnSignal(on_request=self._announce)
        self._flag = False  # set by request(): a stop asked from code (tests, one rank of many)
        start = time.perf_counter() if since is None else since
        self._time_limit_s = time_limit_s
        self._deadline = None if time_limit_s is None else start + float(time_limit_s)
        self._was_blocked: set[signal.Signals] = set()

    def __enter__(self) -> StopSignal:
        self._signals.__enter__()
        # A process inherits its parent's blocked signals across exec, and a handler never runs for a signal that
        # every thread blocks: `timeout`'s SIGTERM would wait until its SIGKILL and the run lose everything since
        # its last save. So the handled signals are unblocked in this thread for the loop, and blocked again after.
        if threading.current_thread() is threading.main_thread():
            handled = set(self._signals.signals)
            self._was_blocked = handled & set(signal.pthread_sigmask(signal.SIG_UNBLOCK, handled))
            if self._was_blocked:
                log.info("unblocked %s for the stop request", ", ".join(sorted(s.name for s in self._was_blocked)))
        return self

    def __exit__(self, *exc) -> None:
        if self._was_blocked:
            signal.pthread_sigmask(signal.SIG_BLOCK, self._was_blocked)
            self._was_blocked = set()
        self._signals.__exit__(*exc)

    @staticmethod
    def _announce(name: str) -> None:
        log.warning("%s received: stopping after this iteration's checkpoint (send it again to stop now)", name)

    def request(self) -> None:
        self._flag = True

    def requested(self, device: torch.device) -> bool:
        """True when this process (or, under torchrun, any rank) was asked to stop.

        Under torchrun every rank must leave the loop at the same iteration, or the next collective
        would hang: the flags are combined by one all-reduce (max) per iteration.
        """
        if self._deadline is not None and not self._flag and time.perf_counter() >= self._deadline:
            log.warning("time_limit_s=%g reached: stopping after this iteration's checkpoint", self._time_limit_s)
            self._flag = True
        local = self._flag or self._signals.requested
        if not (distributed.active() and distributed.world_size() > 1):
            return local
        flag = torch.tensor([float(local)], device=device)
        torch.distributed.all_reduce(flag, op=torch.distributed.ReduceOp.MAX)
        return bool(flag.item())
