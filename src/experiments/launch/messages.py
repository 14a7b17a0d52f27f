"""One line for every bad-input error, formatted in one place from the error's own fields."""

from __future__ import annotations

import dataclasses
import re
import types
import typing
from collections.abc import Sequence
from typing import Any

from boxpush.errors import InputError


class UsageError(ValueError):
    """Bad command-line input; the message is the one line to print after ``error: ``."""


_TYPE_WORDS: dict[Any, str] = {int: "an integer", float: "a number", bool: "true or false",
                               str: "a string"}


def typed_value(key: str, overrides: Sequence[str]) -> str | None:
    """The value the user typed for ``key`` (the last override of it), if any."""
    for ov in reversed(overrides):
        k, sep, v = ov.lstrip("+~").partition("=")
        if sep and k == key:
            return v
    return None


def _field_type(object_type: Any, key: Any) -> Any:
    if not (isinstance(object_type, type) and dataclasses.is_dataclass(object_type)):
        return None
    try:
        return typing.get_type_hints(object_type).get(str(key))
    except Exception:  # a schema we cannot introspect: no type word
        return None


def _type_word(tp: Any) -> str | None:
    if tp in _TYPE_WORDS:
        return _TYPE_WORDS[tp]
    origin = typing.get_origin(tp)
    if origin in (list, tuple, Sequence):
        return "a list, e.g. [1.0, 2.0]"
    if origin in (typing.Union, types.UnionType):
        words = [_type_word(a) for a in typing.get_args(tp) if a is not type(None)]
        if len(words) == 1 and words[0]:
            return f"{words[0]} or null"
    return None


def _allowed(object_type: Any, parent: Any) -> str:
    if isinstance(object_type, type) and dataclasses.is_dataclass(object_type):
        return ", ".join(f.name for f in dataclasses.fields(object_type))
    try:
        return ", ".join(str(k) for k in parent.keys())
    except Exception:  # only for the message
        return "?"


def omegaconf_line(cause: Any, overrides: Sequence[str]) -> str:
    """``key=value: rule`` from an OmegaConf error's fields (full_key, key, object_type...)."""
    from omegaconf.errors import (
        ConfigAttributeError,
        ConfigKeyError,
        MissingMandatoryValue,
        ValidationError,
    )

    key = str(cause.full_key or cause.key or "")
    typed = typed_value(key, overrides)
    value = typed if typed is not None else repr(cause.value)
    if isinstance(cause, MissingMandatoryValue):
        return f"{key}: missing (must be set)"
    if isinstance(cause, (ConfigAttributeError, ConfigKeyError)):
        parent = key.rpartition(".")[0] or "the config"
        return (f"{key}={value}: unknown key (allowed under {parent}: "
                f"{_allowed(cause.object_type, cause.parent_node)})")
    if isinstance(cause, ValidationError):
        tp = _field_type(cause.object_type, cause.key)
        if tp is None and isinstance(cause.key, int):  # an element: the list's element type
            tp = next(iter(typing.get_args(cause.ref_type)), None)
        word = _type_word(tp)
        if word:
            return f"{key}={value}: must be {word}"
    # OmegaConf's msg carries its context (full_key, reference_type...) on further lines
    rule = str(cause.msg).splitlines()[0] if cause.msg else type(cause).__name__
    return f"{key}={value}: {rule}" if key else rule


def quote_value(text: str) -> str:
    """A Hydra override value that stays one plain string (paths with spaces, commas,
    non-ASCII letters, quotes...).

    Hydra's grammar takes only ASCII letters, digits and a few symbols unquoted. In its
    single-quoted strings a backslash is literal unless it precedes a quote or ends the
    string: only those runs are doubled, and quotes are escaped.
    """
    if re.fullmatch(r"[\w./:@%+-]+", text, flags=re.ASCII):
        return text
    body = re.sub(r"(\\+)(?='|$)", lambda m: m.group(1) * 2, text).replace("'", "\\'")
    return f"'{body}'"


def _needs_quotes(override: str) -> bool:
    key, sep, value = override.partition("=")
    return bool(sep) and bool(value) and value[0] not in "'\"[" and (
        not value.isascii() or "'" in value or '"' in value)


def _chain(exc: BaseException) -> list[BaseException]:
    """``exc`` and every exception it was raised from or during, nearest first."""
    out: list[BaseException] = []
    todo: list[BaseException | None] = [exc]
    while todo:
        err = todo.pop(0)
        if err is not None and all(err is not e for e in out):
            out.append(err)
            todo += [err.__cause__, err.__context__]
    return out


def hydra_line(exc: BaseException, overrides: Sequence[str]) -> str:
    """One line for a Hydra composition or override-parsing error."""
    from hydra.errors import MissingConfigException, OverrideParseException
    from omegaconf.errors import OmegaConfBaseException

    if isinstance(exc, OverrideParseException):
        if _needs_quotes(exc.override):  # a name or path with letters like ü, or a quote
            key, _, value = exc.override.partition("=")
            return (f"{exc.override}: Hydra takes non-ASCII letters and quotes only inside a "
                    f"quoted value; write {key}={quote_value(value)} (quoted for the shell too)")
        return (f"{exc.override}: not a valid override (use key=value, key=A..B or key=a,b "
                "with -m; see python -m experiments run --help)")
    if isinstance(exc, MissingConfigException) and exc.missing_cfg_file:
        group, _, name = str(exc.missing_cfg_file).rpartition("/")
        if group:
            return (f"{group}={name}: unknown (available: "
                    f"{', '.join(exc.options or []) or 'none'})")
    # a resolver's own error (e.g. budget.equal_cpu's) names its key; OmegaConf wraps it
    for err in _chain(exc):
        if isinstance(err, InputError):
            return err.line()
    for err in (exc, exc.__cause__, exc.__context__):
        if isinstance(err, OmegaConfBaseException):
            return omegaconf_line(err, overrides)
    text = str(exc)
    return text.splitlines()[0] if text else type(exc).__name__


def error_line(exc: BaseException, overrides: Sequence[str] = ()) -> str:
    """The one line printed after ``error: `` for any bad-input error.

    ``overrides`` are the job's overrides as the user typed them (values are echoed from
    there, so ``seed=0..9`` reads as typed, not as Hydra's ``range(0,10)``).
    """
    return exc.line() if isinstance(exc, InputError) else hydra_line(exc, overrides)
