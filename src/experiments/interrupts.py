"""Ctrl-C in pool workers: it interrupts a run in progress and is ignored between runs."""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
from collections.abc import Iterator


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
