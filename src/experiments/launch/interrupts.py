"""Ctrl-C: in pool workers it interrupts a run in progress and is ignored between runs; in
the launching process it is held while omegaconf is at work."""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from types import FrameType


def in_pool_worker() -> bool:
    """True in a joblib (loky) worker process, where Hydra's joblib launcher runs jobs."""
    try:
        from joblib.externals.loky.backend.process import LokyProcess
    except ImportError:
        return False
    return isinstance(multiprocessing.current_process(), LokyProcess)


@contextlib.contextmanager
def interruptible_job() -> Iterator[None]:
    """Around one Hydra job.

    A terminal's Ctrl-C reaches the whole process group, pool workers included. During a job
    it interrupts the job as always (its files are cleaned up); between jobs a worker ignores
    it, so that an idle worker never prints a traceback, and the launching process reports
    the interrupt in one line. Outside a pool worker this does nothing.
    """
    if not in_pool_worker():
        yield
        return
    try:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    except ValueError:  # not the main thread: leave the signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)


HOLD_RETRY_S = 0.01  # [s] a held Ctrl-C is tried again this often


def _in_omegaconf(frame: FrameType | None) -> bool:
    """True if omegaconf's code is on the stack of the interrupted frame."""
    while frame is not None:
        if str(frame.f_globals.get("__name__", "")).startswith("omegaconf"):
            return True
        frame = frame.f_back
    return False


@contextlib.contextmanager
def interrupts_outside_omegaconf() -> Iterator[None]:
    """In the launching process: Ctrl-C raises KeyboardInterrupt as always (SIGTERM and
    SIGHUP raise experiments.launch.faults.Terminated), except while omegaconf is building or
    changing a config.

    Under the basic launcher Hydra composes each job's config in this process. An interrupt
    inside omegaconf can leave a half-built node whose repair, in omegaconf's own cleanup,
    raises another error (``'NoneType' object has no attribute '_invalidate_flags_cache'``)
    that replaces the KeyboardInterrupt: exit 1 and Hydra's message instead of the one
    line and 130. So there the interrupt is held and tried again every HOLD_RETRY_S (a
    SIGALRM timer) until omegaconf has returned.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    from .faults import Terminated

    pending: list[int] = []  # the signal held while omegaconf works

    def handler(signum: int, frame: FrameType | None) -> None:
        if signum != signal.SIGALRM:
            pending[:] = [signum]
        if _in_omegaconf(frame):
            signal.setitimer(signal.ITIMER_REAL, HOLD_RETRY_S)
            return
        signum = pending.pop() if pending else signal.SIGINT
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise Terminated(signum)

    # SIGTERM and SIGHUP end the sweep as Ctrl-C does (Terminated, exit 128 + signal): joblib
    # kills its workers, which a SIGTERM to this process alone would leave running
    ended = [signal.SIGTERM, signal.SIGHUP]
    old = {sig: signal.getsignal(sig) for sig in [signal.SIGINT, signal.SIGALRM, *ended]}
    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGALRM, handler)
    for sig in ended:
        if old[sig] is not signal.SIG_IGN:  # nohup: stays ignored
            signal.signal(sig, handler)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        for sig, previous in old.items():
            signal.signal(sig, previous)


@contextlib.contextmanager
def handled(signals: Sequence[int], handler: Callable[[int, FrameType | None], object]
            ) -> Iterator[None]:
    """``handler`` for ``signals`` inside the block, the previous handlers after it.

    In the main thread only (Python delivers signals there; elsewhere this does nothing). A
    signal the process ignores (nohup, a background job) stays ignored.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, handler) for sig in signals
                if signal.getsignal(sig) is not signal.SIG_IGN}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
