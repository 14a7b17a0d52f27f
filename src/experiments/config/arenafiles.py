"""Where arena files are found: the repository's conf/, hydra.searchpath and $BOXPUSH_ARENA_DIR."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from boxpush.arena import env_config_roots

from .schema import CONF_DIR


def searchpath_roots(searchpath: Sequence[str]) -> list[Path]:
    """The local folders of Hydra search-path entries (``file://DIR``; others are skipped)."""
    out = []
    for entry in searchpath:
        entry = str(entry)
        if entry.startswith("file://"):
            out.append(Path(entry[len("file://"):]).expanduser())
    return out


def env_searchpath() -> list[str]:
    """``hydra.searchpath`` entries for $BOXPUSH_ARENA_DIR (raises ArenaError if malformed)."""
    return [f"file://{root}" for root in env_config_roots()]


def config_roots(searchpath: Sequence[str] = ()) -> list[Path]:
    """Config roots in Hydra's order: the repository's conf/, then the search path's."""
    return [CONF_DIR, *searchpath_roots(searchpath)]


def arena_files(name: str, searchpath: Sequence[str] = ()) -> list[Path]:
    """Every file of ``arena=name`` on the config roots, in Hydra's order (distinct files)."""
    out: list[Path] = []
    for root in config_roots(searchpath):
        path = root / "arena" / f"{name}.yaml"
        if path.is_file() and not any(path.samefile(p) for p in out):
            out.append(path)
    return out


def find_arena_file(name: str, searchpath: Sequence[str] = ()) -> Path | None:
    """The file Hydra composes for ``arena=name``, or None if there is none."""
    found = arena_files(name, searchpath)
    return found[0] if found else None
