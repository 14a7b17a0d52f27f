"""Typed errors for bad input: each carries its parts (key, value, rule, source) and one format."""

from __future__ import annotations

import string
from collections.abc import Callable
from typing import Any


def show_value(value: Any) -> str:
    """How a value is echoed in a message: as typed for text, ``repr`` for everything else."""
    if isinstance(value, Typed):
        return str(value)
    return repr(value)


class Typed(str):
    """A value exactly as the user typed it (echoed without quotes)."""


class InputError(ValueError):
    """A user-supplied value breaks a rule.

    ``key`` is the config key (``planner.geodesic_cell_m``, ``arena.start``), ``value`` the
    offending value (wrap it in ``Typed`` to echo text as typed), ``rule`` what is allowed or
    why it fails, ``source`` the file the value came from, if any. ``str(err)`` is the one
    line printed after ``error: ``; code never parses it, it reads the fields.
    """

    def __init__(self, key: str, value: Any, rule: str, source: str | None = None) -> None:
        self.key = key
        self.value = value
        self.rule = rule
        self.source = source
        super().__init__(self.line())

    def line(self) -> str:
        text = f"{self.key}={show_value(self.value)}: {self.rule}" if self.key else self.rule
        return f"{text} ({self.source})" if self.source else text

    def __str__(self) -> str:
        return self.line()

    def __reduce__(self) -> tuple[Any, ...]:  # picklable across launcher processes
        return (type(self), (self.key, self.value, self.rule, self.source))


class ArgumentError(InputError):
    """An argument of a boxpush function or class breaks a rule, named in the core's terms.

    ``name`` is the parameter (or settings field) as the checking code calls it (``w``,
    ``reevaluate``, ``cell_m``), ``value`` and ``rule`` as for InputError: ``str(err)`` is
    ``name=value: rule``. When ``refs`` names other parameters, ``rule`` is a
    ``string.Template`` with one ``$ref`` per name. A caller that knows under which names its
    user gave those values (config keys) says it with ``renamed``: nothing is parsed.
    """

    def __init__(self, name: str, value: Any, rule: str, refs: tuple[str, ...] = (),
                 source: str | None = None) -> None:
        self.name = name
        self.refs = tuple(refs)
        self.template = rule
        super().__init__(name, value, self._rule(lambda ref: ref), source)

    def _rule(self, key: Callable[[str], str]) -> str:
        if not self.refs:
            return self.template
        return string.Template(self.template).safe_substitute({r: key(r) for r in self.refs})

    def renamed(self, key: Callable[[str], str],
                error: type[InputError] = InputError) -> InputError:
        """The same error under the caller's names: ``key(name)`` for the parameter and for
        every parameter its rule refers to."""
        return error(key(self.name), self.value, self._rule(key), self.source)

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.name, self.value, self.template, self.refs, self.source))


def reject_unknown_keys(values: dict[str, Any], known: set[str],
                        error: type[ArgumentError] = ArgumentError) -> None:
    """Raise ``error`` (named by the key) for the first key of ``values`` (sorted) that is not
    in ``known``."""
    unknown = sorted(set(values) - known)
    if unknown:
        raise error(unknown[0], values[unknown[0]],
                    f"unknown key (allowed: {', '.join(sorted(known))})")


class CacheNotWritten(UserWarning):
    """A cache file could not be written: the run goes on, the next one rebuilds it.

    ``folder`` is the cache folder, ``reason`` the OS error's text; ``str(w)`` is one line.
    """

    def __init__(self, folder: str, reason: str) -> None:
        self.folder = folder
        self.reason = reason
        super().__init__(f"lattice cache not written in {folder} ({reason}): every run "
                         "rebuilds the lattice; LatticeSettings.cache_dir (or "
                         "$BOXPUSH_LATTICE_CACHE) names a writable folder")
