"""Ctrl-C in joblib's pool workers: interrupts a job, ignored between jobs; in the launching
process: held while omegaconf is at work."""

from __future__ import annotations

import os
import signal
import time

import pytest
from joblib import Parallel, delayed

from experiments.launch.interrupts import (
    in_pool_worker,
    interruptible_job,
    interrupts_outside_omegaconf,
)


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


def test_ctrl_c_is_held_while_omegaconf_is_at_work_then_raised():
    # a function that omegaconf's modules would run: Ctrl-C arrives inside it
    namespace = {"__name__": "omegaconf.fake", "os": os, "signal": signal}
    exec("def work(log):\n"  # noqa: S102
         "    os.kill(os.getpid(), signal.SIGINT)\n"
         "    for _ in range(10000):\n"
         "        pass\n"
         "    log.append('omegaconf done')\n", namespace)
    log = []
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGALRM)
    with pytest.raises(KeyboardInterrupt):
        with interrupts_outside_omegaconf():
            namespace["work"](log)
            log.append("back")
            time.sleep(2)  # the held interrupt is raised here, about 10 ms later
            log.append("not reached")
    assert log == ["omegaconf done", "back"]
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGALRM)) == before


def test_ctrl_c_outside_omegaconf_is_raised_at_once():
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        with interrupts_outside_omegaconf():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(2)
    assert time.perf_counter() - t0 < 1.0
