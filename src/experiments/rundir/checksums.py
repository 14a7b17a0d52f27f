"""Whether a run directory is complete: the config's hash, the files' SHA-256 checksums."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    pass

from .layout import CHECKSUMS, FRONTS, RECORDING, STEPS, SUMMARY_KEYS, UNHASHED_KEYS
from .reading import flatten, read_summary


def config_hash(config: Mapping[str, Any]) -> str:
    """sha256 of the canonical JSON of a resolved job config (without hydra and report)."""
    # report.* only changes the sweep's report: changing it must not re-run complete runs
    config = {k: v for k, v in config.items() if k not in UNHASHED_KEYS}
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                      allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def sha256_file(path: Path) -> str:
    """The SHA-256 of a file's bytes, as hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def mismatched_files(run_dir: Path, summary: Mapping[str, Any],
                     names: Iterable[str] | None = None) -> list[str]:
    """The files that summary.json's ``files`` lists and that exist in ``run_dir`` with other
    bytes (a file damaged or replaced after the run), sorted; ``names`` limits the check.

    A summary without ``files`` (written before checksums were recorded) has none to
    compare. A listed file that is absent is not a mismatch: the callers ask for the files
    they need. An unreadable file counts as a mismatch.
    """
    listed = summary.get(CHECKSUMS)
    if not isinstance(listed, dict):
        return []
    wanted = set(listed) if names is None else set(names) & set(listed)
    bad = []
    for name in sorted(wanted):
        path = Path(run_dir) / name
        if not path.is_file():
            continue
        try:
            if sha256_file(path) != listed[name]:
                bad.append(name)
        except OSError:
            bad.append(name)
    return bad


def complete_summary(run_dir: Path, expected_hash: str, *,
                     recording: bool = False) -> dict[str, Any] | None:
    """The summary of a complete run of the config with ``expected_hash``, else None.

    Complete: summary.json parses, has every key of SUMMARY_KEYS and the same config_hash,
    and steps.csv, fronts.csv (and recording.rrd if ``recording``) exist with the checksums
    summary.json records for them (mismatched_files; older summaries record none).
    """
    run_dir = Path(run_dir)
    summary = read_summary(run_dir)
    if summary is None or any(k not in summary for k in SUMMARY_KEYS):
        return None
    if summary.get("config_hash") != expected_hash:
        return None
    needed = needed_files(recording)
    if not all((run_dir / name).is_file() for name in needed):
        return None
    if mismatched_files(run_dir, summary, needed):
        return None
    return summary


def damaged_files(run_dir: Path, *, recording: bool = False) -> list[str]:
    """The needed result files (as complete_summary needs them) whose bytes differ from the
    checksums in ``run_dir``'s summary.json; [] when there is no summary or none differ."""
    summary = read_summary(Path(run_dir))
    if summary is None:
        return []
    return mismatched_files(run_dir, summary, needed_files(recording))


def needed_files(recording: bool) -> list[str]:
    """The result files a complete run has: steps.csv, fronts.csv, recording.rrd if asked."""
    return [STEPS, FRONTS] + ([RECORDING] if recording else [])


def other_config_run(run_dir: Path, config: Mapping[str, Any]) -> list[str] | None:
    """The keys that differ, if ``run_dir`` holds a complete run of another config; else None.

    Complete as complete_summary says (every summary key, steps.csv and fronts.csv there);
    None too for an empty, incomplete or same-config folder. Keys in UNHASHED_KEYS do not
    count (they do not make a run different).
    """
    summary = read_summary(Path(run_dir))
    if summary is None or summary.get("config_hash") == config_hash(config):
        return None
    if complete_summary(Path(run_dir), str(summary.get("config_hash"))) is None:
        return None
    old = flatten("", {k: v for k, v in (summary.get("config") or {}).items()
                       if k not in UNHASHED_KEYS})
    new = flatten("", {k: v for k, v in config.items() if k not in UNHASHED_KEYS})
    return sorted(k for k in old.keys() | new.keys() if old.get(k, "∅") != new.get(k, "∅"))
