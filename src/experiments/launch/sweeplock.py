"""One sweep at a time per folder: a lock on ``<sweep>/.sweep.lock`` held while it launches.

The lock is an ``flock`` on an open file, so the kernel releases it when the launching
process ends in any way (exit, Ctrl-C, SIGKILL): a dead sweep never leaves a lock behind.
The file holds who took it (pid, host, start time, command) for the message a second
sweep gets; it is removed when the sweep ends normally. A file left by a killed sweep is
not a lock (nobody holds it) and is taken over. On a shared file system the lock works
where the file system supports ``flock`` across machines (NFSv4, Lustre, BeeGFS with its
default settings); every launcher keeps the launching process alive while its jobs run.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
import time
from pathlib import Path

LOCK_FILE = ".sweep.lock"


class SweepLocked(Exception):
    """Another sweep holds the folder's lock; ``holder`` is what it wrote (may be empty)."""

    def __init__(self, sweep_dir: Path, holder: dict[str, object]) -> None:
        self.sweep_dir = sweep_dir
        self.holder = holder
        super().__init__(f"{sweep_dir}: another sweep is running into it ({describe(holder)})")


def describe(holder: dict[str, object]) -> str:
    """``pid 123 on host, started 2026-12-17 10:00:00 UTC: python -m ...`` (what is known)."""
    parts = []
    if holder.get("pid") is not None:
        parts.append(f"pid {holder['pid']}" + (f" on {holder['host']}" if holder.get("host")
                                               else ""))
    started = holder.get("started_unix")
    if isinstance(started, (int, float)):
        parts.append("started " + time.strftime("%Y-%m-%d %H:%M:%S UTC",
                                                time.gmtime(float(started))))
    text = ", ".join(parts) or "its owner wrote nothing yet"
    return f"{text}: {holder['command']}" if holder.get("command") else text


def _holder(fd: int) -> dict[str, object]:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        data = json.loads(os.read(fd, 1 << 16).decode("utf-8") or "{}")
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


class SweepLock:
    """``with SweepLock(sweep_dir, command):`` holds the folder's lock (the folder is made);
    entering raises SweepLocked if another live process holds it."""

    def __init__(self, sweep_dir: Path, command: str) -> None:
        self.path = Path(sweep_dir) / LOCK_FILE
        self.command = command
        self.fd: int | None = None

    def __enter__(self) -> SweepLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _holder(fd)
                os.close(fd)
                raise SweepLocked(self.path.parent, holder) from None
            except BaseException:
                os.close(fd)
                raise
            try:  # removed by an ending sweep between open and flock: take a fresh file
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        self.fd = fd
        info = {"pid": os.getpid(), "host": socket.gethostname(),
                "started_unix": time.time(), "command": self.command}
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(info) + "\n").encode("utf-8"), 0)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.fd is None:
            return
        with contextlib.suppress(OSError):
            self.path.unlink()  # while still held: the next sweep makes a fresh file
        os.close(self.fd)
        self.fd = None
