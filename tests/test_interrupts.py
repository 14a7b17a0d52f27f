"""Ctrl-C in joblib's pool workers: interrupts a job, ignored between jobs."""

from __future__ import annotations

import signal

from joblib import Parallel, delayed

from experiments.interrupts import in_pool_worker, interruptible_job


def _handlers() -> tuple[bool, object, object]:
    with interruptible_job():
        during = signal.getsignal(signal.SIGINT)
    return in_pool_worker(), during, signal.getsignal(signal.SIGINT)


def test_a_pool_worker_is_interruptible_during_a_job_and_ignores_ctrl_c_after_it():
    for worker, during, after in Parallel(n_jobs=2, backend="loky")(
            delayed(_handlers)() for _ in range(4)):
        assert worker
        assert during is signal.default_int_handler
        assert after == signal.SIG_IGN


def test_outside_a_pool_worker_the_signals_are_left_alone():
    before = signal.getsignal(signal.SIGINT)
    worker, during, after = _handlers()
    assert not worker and during is before and after is before
