"""Ctrl-C in joblib's pool workers: interrupts a job, ignored between jobs; in the launching
process: held while fragile code runs (omegaconf, Hydra's config loading, llvmlite)."""

from __future__ import annotations

import os
import signal
import time

import pytest
from joblib import Parallel, delayed

from experiments.launch.faults import Terminated
from experiments.launch.interrupts import (
    held_in_fragile_code,
    in_pool_worker,
    interrupt_of,
    interruptible_job,
    interrupts_outside_fragile_code,
    raised_by_interrupt,
)


def _handlers() -> tuple[bool, object, object, bool]:
    interrupted = False
    with interruptible_job():
        during = signal.getsignal(signal.SIGINT)
        if in_pool_worker():
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(2)
            except KeyboardInterrupt:
                interrupted = True
    return in_pool_worker(), during, signal.getsignal(signal.SIGINT), interrupted


def test_a_pool_worker_is_interruptible_during_a_job_and_ignores_ctrl_c_after_it():
    for worker, during, after, interrupted in Parallel(n_jobs=2, backend="loky")(
            delayed(_handlers)() for _ in range(4)):
        assert worker and interrupted
        assert callable(during)
        assert after == signal.SIG_IGN


def test_outside_a_pool_worker_the_signals_are_left_alone():
    before = signal.getsignal(signal.SIGINT)
    worker, during, after, _ = _handlers()
    assert not worker and during is before and after is before


# omegaconf; the Hydra 1.3 config source whose ``finally: f.close()`` raised
# UnboundLocalError in place of a KeyboardInterrupt that arrived before ``f`` was bound;
# llvmlite, whose ctypes callback printed the KeyboardInterrupt and dropped it
@pytest.mark.parametrize("module", [
    "omegaconf.fake", "hydra._internal.core_plugins.importlib_resources_config_source",
    "hydra._internal.defaults_list", "hydra._internal.config_loader_impl",
    "llvmlite.binding.executionengine"])
def test_ctrl_c_is_held_in_fragile_code_then_raised(module):
    # a function that the fragile module would run: Ctrl-C arrives inside it
    namespace = {"__name__": module, "os": os, "signal": signal}
    exec("def work(log):\n"  # noqa: S102
         "    os.kill(os.getpid(), signal.SIGINT)\n"
         "    for _ in range(10000):\n"
         "        pass\n"
         "    log.append('omegaconf done')\n", namespace)
    log = []
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGALRM)
    with pytest.raises(KeyboardInterrupt):
        with interrupts_outside_fragile_code():
            namespace["work"](log)
            log.append("back")
            time.sleep(2)  # the held interrupt is raised here, about 10 ms later
            log.append("not reached")
    assert log == ["omegaconf done", "back"]
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGALRM)) == before


def test_ctrl_c_outside_fragile_code_is_raised_at_once():
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        with interrupts_outside_fragile_code():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(2)
    assert time.perf_counter() - t0 < 1.0


@pytest.mark.parametrize("module", ["hydra._internal.core_plugins.basic_launcher",
                                    "hydra.core.utils", "omegaconfig_lookalike",
                                    "numba.core.dispatcher"])
def test_ctrl_c_in_a_job_under_hydras_launcher_is_raised_at_once(module):
    # the launcher and run_job run the job itself: it must stay interruptible
    namespace = {"__name__": module, "os": os, "signal": signal, "time": time}
    exec("def job(log):\n"  # noqa: S102
         "    os.kill(os.getpid(), signal.SIGINT)\n"
         "    time.sleep(2)\n"
         "    log.append('not reached')\n", namespace)
    log = []
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        with interrupts_outside_fragile_code():
            namespace["job"](log)
    assert log == [] and time.perf_counter() - t0 < 1.0


def _system_error_from_interrupt() -> SystemError:
    # what CPython raises when C code (numba's dispatcher) returns a result while the
    # interrupt is set: a SystemError whose cause is the KeyboardInterrupt
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as ki:
            raise SystemError("CPUDispatcher(<function f>) returned a result with an "
                              "exception set") from ki
    except SystemError as exc:
        return exc


def test_an_error_caused_by_an_interrupt_is_raised_as_the_interrupt_in_a_job():
    err = _system_error_from_interrupt()
    assert raised_by_interrupt(err) and raised_by_interrupt(KeyboardInterrupt())
    with pytest.raises(KeyboardInterrupt) as info:
        with interruptible_job():
            raise err
    assert info.value.__cause__ is err
    # an error raised while handling an interrupt, not from it: still the interrupt
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            f = None
            f.close()  # the Hydra 1.3 config source's finally, in short
    except AttributeError as exc:
        assert raised_by_interrupt(exc)


def test_an_error_caused_by_sigterm_is_raised_as_terminated_in_a_job():
    """SIGTERM (a scheduler's preemption, `timeout`) inside numba code: the same SystemError,
    whose cause is Terminated; the job raises Terminated (a BaseException Hydra lets through
    to the sweep's one line), with the same signal."""
    try:
        try:
            raise Terminated(signal.SIGTERM)
        except Terminated as term:
            raise SystemError("<function _numba_unpickle> returned a result with an "
                              "exception set") from term
    except SystemError as exc:
        err = exc
    assert isinstance(interrupt_of(err), Terminated) and raised_by_interrupt(err)
    with pytest.raises(Terminated) as info:
        with interruptible_job():
            raise err
    assert info.value.signum == signal.SIGTERM and info.value.exit_code == 143
    assert info.value.__cause__ is err and interrupt_of(ValueError("x")) is None


def test_any_other_error_in_a_job_is_raised_as_it_is():
    with pytest.raises(ValueError, match="bad") as info:
        with interruptible_job():
            raise ValueError("bad")
    assert not raised_by_interrupt(info.value)
    try:
        try:
            raise ValueError("first")
        except ValueError:
            raise RuntimeError("second") from None
    except RuntimeError as exc:
        assert not raised_by_interrupt(exc)


def _fragile(body: str, module: str = "omegaconf.fake"):
    """A function of a fragile module: ``body`` (lines, indented 4) runs inside it."""
    namespace = {"__name__": module, "os": os, "signal": signal, "time": time}
    exec("def work(log):\n" + body + "    log.append('fragile done')\n", namespace)  # noqa: S102
    return namespace["work"]


def _handlers_now() -> tuple[object, ...]:
    return tuple(signal.getsignal(s) for s in (signal.SIGINT, signal.SIGALRM, signal.SIGTERM,
                                                signal.SIGHUP))


def test_nested_holds_pass_a_held_interrupt_on_to_the_outer_one():
    work = _fragile("    os.kill(os.getpid(), signal.SIGINT)\n")
    log: list[str] = []
    before = _handlers_now()
    with pytest.raises(KeyboardInterrupt):
        with held_in_fragile_code():  # as __main__ holds around every command
            with interrupts_outside_fragile_code():  # as launch holds around the sweep
                work(log)  # held here; the inner hold ends before the 10 ms retry
            log.append("inner ended")
            time.sleep(2)  # the retry raises it here
            log.append("not reached")
    assert log == ["fragile done", "inner ended"]
    assert _handlers_now() == before


def test_an_interrupt_held_to_the_end_of_the_last_hold_is_raised_there():
    work = _fragile("    os.kill(os.getpid(), signal.SIGINT)\n")
    log: list[str] = []
    before = _handlers_now()
    with pytest.raises(KeyboardInterrupt):
        with held_in_fragile_code():
            work(log)  # the block ends while the interrupt is still held
        log.append("not reached")
    assert log == ["fragile done"]
    assert _handlers_now() == before


def test_a_second_ctrl_c_while_one_is_held_is_raised_at_once():
    work = _fragile("    os.kill(os.getpid(), signal.SIGINT)\n"
                    "    for _ in range(1000):\n"
                    "        pass\n"
                    "    os.kill(os.getpid(), signal.SIGINT)\n"
                    "    for _ in range(1000):\n"
                    "        pass\n")
    log: list[str] = []
    with pytest.raises(KeyboardInterrupt):
        with held_in_fragile_code():
            work(log)
    assert log == []  # raised inside the fragile code: the user asked twice
