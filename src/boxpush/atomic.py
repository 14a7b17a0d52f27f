"""Atomic file writes: a reader sees a file's old bytes or its new ones, never half of either."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["atomic_write", "atomic_write_bytes", "atomic_write_text", "stage", "tmp_path"]


def tmp_path(path: Path) -> Path:
    """Where ``path`` is written before it is renamed into place: ``<name>.tmp`` beside it."""
    path = Path(path)
    return path.with_name(path.name + ".tmp")


def stage(path: Path, write: Callable[[Path], Any], *, unique: bool = False) -> Path:
    """Call ``write(tmp)`` and flush tmp to the disk; returns tmp (``path`` is not touched).

    ``unique``: a fresh tmp name (``<name>*.tmp``, mkstemp) for a file that parallel
    processes may write at once; otherwise ``tmp_path(path)``. A failure removes tmp.
    """
    path = Path(path)
    if unique:
        fd, name = tempfile.mkstemp(prefix=path.name, suffix=".tmp", dir=path.parent)
        os.close(fd)
        tmp = Path(name)
    else:
        tmp = tmp_path(path)
    try:
        write(tmp)
        with open(tmp, "rb") as fh:  # the data is on disk before a rename makes it visible
            os.fsync(fh.fileno())
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp


def atomic_write(path: Path, write: Callable[[Path], Any], *, unique: bool = False) -> Path:
    """Call ``write(tmp)`` then rename tmp to ``path``; a failure leaves ``path`` untouched."""
    path = Path(path)
    tmp = stage(path, write, unique=unique)
    try:
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    """``atomic_write`` of UTF-8 text, newlines as given."""
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8", newline=""))


def atomic_write_bytes(path: Path, data: bytes) -> Path:
    """``atomic_write`` of bytes."""
    return atomic_write(path, lambda tmp: tmp.write_bytes(data))
