"""``python -m experiments report``: (re)write a sweep folder's report from its run files."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from boxpush.errors import InputError
from experiments.launch.messages import UsageError

from .sweep import ReportError
from .write import write_report

REPORT_USAGE = "usage: python -m experiments report SWEEP_DIR [--baseline NAME] [--out DIR]"


def main(argv: Sequence[str]) -> int:
    """``python -m experiments report SWEEP_DIR [--baseline NAME] [--out DIR]``."""
    args = list(argv)
    if any(a in ("-h", "--help") for a in args):
        print(f"{REPORT_USAGE}\n\n  --baseline NAME  algorithm.name every other algorithm is "
              "compared with\n                   (default: the runs' report.baseline, nsga2)"
              "\n  --out DIR        write the report into DIR instead of SWEEP_DIR (for a "
              "sweep\n                   folder that cannot be written)")
        return 0
    options: dict[str, str | None] = {"--baseline": None, "--out": None}
    for flag, what in (("--baseline", "an algorithm name"), ("--out", "a folder")):
        for i, a in enumerate(args):
            if a == flag or a.startswith(f"{flag}="):
                value = a.partition("=")[2] if "=" in a else (args[i + 1] if i + 1 < len(args)
                                                               else "")
                if not value or value.startswith("-"):
                    raise UsageError(f"{flag}: needs {what} ({REPORT_USAGE})")
                options[flag] = value
                del args[i:i + (1 if "=" in a else 2)]
                break
    baseline, out = options["--baseline"], options["--out"]
    if len(args) != 1 or args[0].startswith("-"):
        raise UsageError(f"report {' '.join(argv)}: needs exactly one sweep directory "
                         f"({REPORT_USAGE})")
    sweep = Path(args[0])
    if not sweep.is_dir():
        raise UsageError(f"DIR={args[0]}: no such directory (give a sweep directory, e.g. "
                         "results/sweeps/<date>_<time>)")
    try:
        result = write_report(sweep, baseline=baseline, out=out)
    except ReportError as exc:
        raise UsageError(str(exc).splitlines()[0] if str(exc) else "report failed") from None
    except InputError as exc:  # the option the user typed, from the error's fields
        key = "--baseline" if baseline is not None and exc.key == "report.baseline" else exc.key
        raise UsageError(InputError(key, exc.value, exc.rule, exc.source).line()) from None
    for f in result.files:
        print(f"wrote {f}")
    for w in result.warnings:
        print(f"warning: {w}", file=sys.stderr)
    return 0
