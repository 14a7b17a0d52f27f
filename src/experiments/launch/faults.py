"""How a sweep stops on a fault (a killed worker, a full disk) or a signal (SIGTERM, SIGHUP).

Each becomes a ``SweepStopped``, a BaseException like KeyboardInterrupt: Hydra reports an
Exception with a traceback and exit 1, but lets a BaseException through to the launching
command, which ends the sweep as Ctrl-C does (one line, the partial report, the command
that finishes it); joblib kills its workers on any exception in the launching process.
"""

from __future__ import annotations

import errno
import signal

# errors of the storage the runs are written to: the same on every run, so the sweep stops
STORAGE_ERRNOS = {errno.ENOSPC: "no space left on the device",
                  errno.EDQUOT: "disk quota exceeded",
                  errno.EROFS: "the file system became read-only",
                  errno.EIO: "input/output error"}


class SweepStopped(BaseException):  # noqa: N818 - it is not an error of the caller's
    """The sweep stopped before its end; ``reason`` is the line's middle, ``exit_code`` the
    command's exit status."""

    def __init__(self, reason: str, exit_code: int) -> None:
        super().__init__(reason)
        self.reason = reason
        self.exit_code = exit_code


class Terminated(SweepStopped):
    """A termination signal reached the launching process."""

    def __init__(self, signum: int) -> None:
        name = signal.Signals(signum).name
        super().__init__(f"terminated by {name}", 128 + signum)
        self.signum = signum


class SweepFault(SweepStopped):
    """A fault that every further run would meet too, or that took runs in flight with it."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason, 1)


class SweepRefused(SweepStopped):
    """The sweep was refused before any job started (``reason`` is the one line)."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason, 2)


def stop_head(stop: BaseException | None) -> tuple[str, int]:
    """How a stopped sweep's line starts, and the exit code: Ctrl-C (None or a
    KeyboardInterrupt) ``interrupted``, 130; a fault ``error: <reason>``, 1; a signal
    ``terminated by SIGTERM``, 128 + the signal."""
    if isinstance(stop, SweepFault):
        return f"error: {stop.reason}", stop.exit_code
    if isinstance(stop, SweepStopped):
        return stop.reason, stop.exit_code
    return "interrupted", 130


def fault_of(exc: BaseException) -> SweepFault | None:
    """The SweepFault that ``exc`` (raised while launching or collecting jobs) means, or None
    for an error that is not a fault of the machine (a bug: left to its traceback)."""
    # loky's TerminatedWorkerError (joblib's workers) is one of these too
    from concurrent.futures.process import BrokenProcessPool

    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if isinstance(exc, BrokenProcessPool):
            return SweepFault("a worker process died (killed, or out of memory), stopping "
                              "the runs in flight")
        if isinstance(exc, OSError) and exc.errno in STORAGE_ERRNOS:
            where = f" writing {exc.filename}" if exc.filename else ""
            return SweepFault(f"{STORAGE_ERRNOS[exc.errno]}{where}")
        exc = exc.__cause__ or exc.__context__  # type: ignore[assignment]
    return None
