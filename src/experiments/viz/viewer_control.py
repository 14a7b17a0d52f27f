"""Placing a running rerun viewer's time cursor over rerun's viewer control API (0.45+).

Up to rerun 0.44 a recording's blueprint holds the time panel's play state, so a file opens
paused. rerun 0.45 dropped it from blueprints; there a file opens playing unless a client
pauses the viewer: ``rerun.experimental.ViewerClient`` up to 0.45, ``rerun.Viewer`` from
0.46 (the same methods). ``view`` pauses its viewer at the start; the screenshots script
puts a headless viewer at each shot's time.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

HOST = "127.0.0.1"  # the viewer is started with --bind HOST: its control API stays local
PAUSE_TIMEOUT_S = 60.0  # [s] how long a viewer may take to listen and show its file

T = TypeVar("T")


_METHODS = ("connect", "get_state", "set_time", "save_screenshot")  # the ones used here


def client_class() -> Any | None:
    """rerun's viewer control client class, or None where this rerun has none with the
    methods used here (older releases' experimental ``ViewerClient`` has others)."""
    import rerun as rr

    def usable(cls: Any) -> bool:
        return cls is not None and all(hasattr(cls, m) for m in _METHODS)

    if usable(getattr(rr, "Viewer", None)):
        return rr.Viewer
    # only where there is no rerun.Viewer: 0.46 deprecates the experimental name
    experimental = getattr(getattr(rr, "experimental", None), "ViewerClient", None)
    return experimental if usable(experimental) else None


def needs_pausing() -> bool:
    """Whether a file would open playing (rerun >= 0.45) and a client can pause it."""
    from .blueprint import blueprint_holds_play_state

    return not blueprint_holds_play_state() and client_class() is not None


def free_port() -> int:
    """A TCP port nobody listens on at ``HOST`` now (the OS's pick)."""
    with socket.socket() as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


def port_is_free(port: int) -> bool:
    """Whether ``port`` can be bound at ``HOST`` now."""
    try:
        with socket.socket() as s:
            s.bind((HOST, port))
        return True
    except OSError:
        return False


def call_within(fn: Callable[[], T], timeout_s: float) -> T:
    """``fn()`` on a worker thread: its result, or its exception raised here.

    TimeoutError after ``timeout_s`` (the worker, a daemon, is left to itself): a viewer
    that accepts a connection and never answers blocks a control call for good.
    """
    outcome: list[tuple[bool, Any]] = []

    def work() -> None:
        try:
            outcome.append((True, fn()))
        except BaseException as exc:  # handed to the caller below
            outcome.append((False, exc))

    worker = threading.Thread(target=work, daemon=True)
    worker.start()
    worker.join(timeout_s)
    if not outcome:
        raise TimeoutError(f"no answer within {timeout_s:g} s")
    ok, value = outcome[0]
    if not ok:
        raise value
    return value


def url(port: int) -> str:
    return f"rerun+http://{HOST}:{port}/proxy"


def place_cursor(port: int, stop: threading.Event, *, at: int | None = None,
                 timeout_s: float = PAUSE_TIMEOUT_S,
                 answered: threading.Event | None = None) -> bool:
    """Pause the viewer on ``port`` at ``at`` on the ``evaluations`` timeline (None: its start).

    Retries until the viewer listens and shows a recording with that timeline, until
    ``stop`` is set or ``timeout_s`` has passed; True once placed. ``answered`` is set once
    the viewer has answered at all. A viewer that accepts a connection and never answers
    blocks a call for good (measured: still blocked after 120 s):
    :func:`place_cursor_within` bounds the wait.
    """
    from .blueprint import EVAL_TIMELINE

    client = client_class()
    if client is None:
        return False
    deadline = time.monotonic() + timeout_s
    viewer = None
    while not stop.is_set() and time.monotonic() < deadline:
        try:
            viewer = viewer or client.connect(url(port))
            state = viewer.get_state()
            if answered is not None:
                answered.set()
            starts = [t.start for r in state.recordings for t in r.timelines
                      if t.name == EVAL_TIMELINE and t.start is not None]
            if starts:
                viewer.set_time(EVAL_TIMELINE, sequence=min(starts) if at is None else at,
                                play_state="paused")
                return True
        except (OSError, RuntimeError):  # ConnectionError: the viewer is not listening yet
            pass
        stop.wait(0.2)
    return False


def place_cursor_within(port: int, *, at: int | None = None,
                        timeout_s: float = PAUSE_TIMEOUT_S) -> bool:
    """:func:`place_cursor` on a worker thread, given up after ``timeout_s`` in any case."""
    stop = threading.Event()
    try:
        return call_within(lambda: place_cursor(port, stop, at=at, timeout_s=timeout_s),
                           timeout_s + 1.0)
    except TimeoutError:
        return False
    finally:
        stop.set()
