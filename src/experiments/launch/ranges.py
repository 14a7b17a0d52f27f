"""``key=A..B`` on the command line: rewritten into Hydra's ``key=range(A,B+1)``."""

from __future__ import annotations

import re
from collections.abc import Sequence

from .messages import UsageError

RANGE = re.compile(r"^([\w.+~/@-]+)=(-?\d+)\.\.(-?\d+)$")


def is_override(arg: str) -> bool:
    """A ``key=value`` argument (not one of Hydra's flags)."""
    return "=" in arg and not arg.startswith("-")


MAX_RANGE = 10_000  # values in one A..B range; a sweep is composed job by job


def rewrite_ranges(argv: Sequence[str]) -> list[str]:
    """Rewrite ``key=A..B`` into ``key=range(A,B+1)``; malformed ranges raise UsageError.

    A value counts as a range attempt when it contains ``..`` and is not a path (no ``/`` or
    ``\\``, not ``..`` itself, not quoted, no interpolation).
    """
    out = []
    for arg in argv:
        if not is_override(arg):
            out.append(arg)
            continue
        key, _, value = arg.partition("=")
        m = RANGE.match(arg)
        if m and int(m.group(2)) <= int(m.group(3)):
            if int(m.group(3)) - int(m.group(2)) + 1 > MAX_RANGE:
                raise UsageError(f"{arg}: range too large (at most {MAX_RANGE} values)")
            out.append(f"{m.group(1)}=range({m.group(2)},{int(m.group(3)) + 1})")
            continue
        path_like = ("/" in value or "\\" in value or value == ".." or "${" in value
                     or value[:1] in "'\"")
        if ".." in value and not path_like:
            raise UsageError(f"{arg}: malformed range (use {key.lstrip('+~')}=A..B with "
                             "integers A <= B)")
        out.append(arg)
    return out
