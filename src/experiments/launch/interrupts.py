"""Ctrl-C: in pool workers it interrupts a run in progress and is ignored between runs;
everywhere it is held while fragile code runs (omegaconf, Hydra's config loading,
llvmlite)."""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from types import FrameType
from typing import Any


def in_pool_worker() -> bool:
    """True in a joblib (loky) worker process, where Hydra's joblib launcher runs jobs."""
    try:
        from joblib.externals.loky.backend.process import LokyProcess
    except ImportError:
        return False
    return isinstance(multiprocessing.current_process(), LokyProcess)


def interrupt_of(exc: BaseException | None) -> BaseException | None:
    """The KeyboardInterrupt or the Terminated (SIGTERM, SIGHUP) that ``exc`` is, or that was
    being handled when it was raised: its ``__cause__`` and ``__context__`` chains hold it (a
    library's cleanup that failed on the signal, or C code that returned a result with the
    signal's exception set: SystemError); None for any other error."""
    from .faults import Terminated

    todo, seen = [exc], set()
    while todo:
        e = todo.pop()
        if e is None or id(e) in seen:
            continue
        if isinstance(e, (KeyboardInterrupt, Terminated)):
            return e
        seen.add(id(e))
        todo += [e.__cause__, e.__context__]
    return None


def raised_by_interrupt(exc: BaseException | None) -> bool:
    """True for a KeyboardInterrupt or Terminated, or an error one of them caused."""
    return interrupt_of(exc) is not None


def reraise_as_signal(exc: BaseException) -> None:
    """Raise the signal that caused ``exc`` as itself (a new KeyboardInterrupt, or Terminated
    with the same signal), from ``exc``; return if no signal caused it."""
    from .faults import Terminated

    signal_exc = interrupt_of(exc)
    if isinstance(signal_exc, Terminated):
        raise Terminated(signal_exc.signum) from exc
    if signal_exc is not None:
        raise KeyboardInterrupt from exc


@contextlib.contextmanager
def interruptible_job() -> Iterator[None]:
    """Around one Hydra job.

    An error that an interrupt or a SIGTERM caused (interrupt_of: numba's dispatcher,
    interrupted, returns "a result with an exception set", a SystemError) is raised as the
    KeyboardInterrupt or Terminated it is, so the sweep ends in its one line, not in Hydra's
    traceback.

    A terminal's Ctrl-C reaches the whole process group, pool workers included. During a job
    it interrupts the job as always (its files are cleaned up; held in fragile code, as in
    interrupts_outside_fragile_code); between jobs a worker ignores it, so that an idle
    worker never prints a traceback, and the launching process reports the interrupt in one
    line. Outside a pool worker the signals are left alone.
    """
    try:
        if not in_pool_worker() or threading.current_thread() is not threading.main_thread():
            yield
            return
        try:
            with held_in_fragile_code(ended=False):
                yield
        finally:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
    except Exception as exc:
        reraise_as_signal(exc)
        raise


HOLD_RETRY_S = 0.01  # [s] a held Ctrl-C is tried again this often


# Code whose own cleanup fails when an interrupt arrives inside it: an import (a C extension
# turns the interrupt into an ImportError and leaves its module half made); omegaconf and
# Hydra's composition (the override parser, the config loader, the defaults list, the config
# repository and its sources); llvmlite, whose ctypes callbacks (numba's compiler and cache)
# cannot pass an exception on, so Python prints it and drops the interrupt. Hydra's
# launchers and run_job are not among them, so a job itself stays interruptible.
FRAGILE_MODULES = ("importlib._bootstrap", "importlib._bootstrap_external", "llvmlite",
                   "omegaconf", "hydra.core.override_parser", "hydra.grammar",
                   "hydra._internal.config_loader_impl", "hydra._internal.config_repository",
                   "hydra._internal.defaults_list",
                   "hydra._internal.core_plugins.importlib_resources_config_source",
                   "hydra._internal.core_plugins.file_config_source",
                   "hydra._internal.core_plugins.structured_config_source")


def _in_fragile_code(frame: FrameType | None) -> bool:
    """True if code of FRAGILE_MODULES is on the stack of the interrupted frame."""
    while frame is not None:
        name = str(frame.f_globals.get("__name__", ""))
        if any(name == m or name.startswith(m + ".") for m in FRAGILE_MODULES):
            return True
        frame = frame.f_back
    return False


def interrupts_outside_fragile_code() -> contextlib.AbstractContextManager[None]:
    """In the launching process: Ctrl-C raises KeyboardInterrupt as always (SIGTERM and
    SIGHUP raise experiments.launch.faults.Terminated), except while code of FRAGILE_MODULES
    runs: omegaconf, Hydra's config loading, llvmlite.

    Under the basic launcher Hydra composes each job's config in this process, and the first
    job compiles (or loads) numba's kernels. An interrupt there can raise another error in
    the interrupted code's own cleanup, which replaces the KeyboardInterrupt: in omegaconf
    the repair of a half-built node (``'NoneType' object has no attribute
    '_invalidate_flags_cache'``), in Hydra 1.3's config source a ``finally: f.close()``
    before ``f`` was bound (``UnboundLocalError``). That is exit 1 and a traceback instead of
    the one line and 130. In llvmlite's ctypes callbacks it is printed and dropped: the
    sweep goes on. So there the interrupt is held and tried again every HOLD_RETRY_S (a
    SIGALRM timer) until that code has returned.
    """
    return held_in_fragile_code(ended=True)


class _Hold:
    """The one holding handler of the process and its state, shared by nested holds: the
    signal held (``pending``) survives a hold's end inside another, and a hold that ends
    with a signal still held raises it there."""

    def __init__(self) -> None:
        self.depth = 0
        self.pending: list[int] = []  # the signal held while fragile code runs

    def handler(self, signum: int, frame: FrameType | None) -> None:
        if signum != signal.SIGALRM:
            again = bool(self.pending) and self.pending[-1] == signum
            self.pending[:] = [signum]
            if again:  # the second Ctrl-C while one is held: no more waiting
                self.deliver()
        if not self.pending:  # a stray timer: nothing is held
            return
        if _in_fragile_code(frame):
            signal.setitimer(signal.ITIMER_REAL, HOLD_RETRY_S)
            return
        self.deliver()

    def deliver(self) -> None:
        """Raise the held signal: KeyboardInterrupt, or Terminated for SIGTERM and SIGHUP."""
        from .faults import Terminated

        signum = self.pending.pop()
        self.pending.clear()
        signal.setitimer(signal.ITIMER_REAL, 0)
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise Terminated(signum)


_HOLD = _Hold()
_MASKED = {signal.SIGINT, signal.SIGALRM, signal.SIGTERM, signal.SIGHUP}


@contextlib.contextmanager
def held_in_fragile_code(ended: bool = False) -> Iterator[None]:
    """SIGINT raises KeyboardInterrupt outside FRAGILE_MODULES and is held inside them (a
    second SIGINT while one is held raises at once); with ``ended``, SIGTERM and SIGHUP raise
    Terminated the same way. Main thread only. Nested holds share one handler and one held
    signal; the handlers are installed and restored with the signals blocked, so that none
    arrives half-way."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    stops = [signal.SIGTERM, signal.SIGHUP] if ended else []
    mine = ([signal.SIGINT, signal.SIGALRM] if _HOLD.depth == 0 else []) + [
        sig for sig in stops if signal.getsignal(sig) != _HOLD.handler]
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _MASKED)
    old: dict[int, Any] = {}
    try:
        for sig in mine:
            old[sig] = signal.getsignal(sig)
            # SIGTERM and SIGHUP end the sweep as Ctrl-C does (Terminated, exit 128 +
            # signal): joblib kills its workers, which a SIGTERM to this process alone would
            # leave running; a signal the process ignores (nohup) stays ignored
            if sig in (signal.SIGINT, signal.SIGALRM) or old[sig] is not signal.SIG_IGN:
                signal.signal(sig, _HOLD.handler)
        _HOLD.depth += 1
    except BaseException:
        _restore(old, blocked)
        raise
    try:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)  # inside: a signal now is handled
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_BLOCK, _MASKED)
        _HOLD.depth -= 1
        held: list[int] = []
        if _HOLD.depth == 0:
            signal.setitimer(signal.ITIMER_REAL, 0)
            held, _HOLD.pending[:] = _HOLD.pending[:], []
        _restore(old, blocked)
        if held:  # held to the end of the last hold: it is raised here, not lost
            _HOLD.pending[:] = held
            _HOLD.deliver()


def _restore(old: dict[int, Any], mask: Any) -> None:
    """The handlers in ``old`` back, then the signal mask ``mask``."""
    try:
        for sig, previous in old.items():
            signal.signal(sig, previous)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)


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
