"""``python -m experiments``: the ``run`` (Hydra app) and ``report`` subcommands."""

from __future__ import annotations

import re
import sys
from collections.abc import Mapping, Sequence
from typing import Any

USAGE = """\
usage: python -m experiments <command> [arguments]

commands:
  run      plan runs with the Hydra app (all of Hydra's options and overrides work)
             python -m experiments run                     one run with the defaults
             python -m experiments run arena=map2 algorithm=nsga2 seed=3
             python -m experiments run -m seed=0..9        the paper's sweep: 2 arenas x
                                                           2 algorithms x 10 seeds = 40 runs
             python -m experiments run --help              config groups and the config
             python -m experiments run --cfg job           print the composed config
  report   (re)write the report of a sweep directory
             python -m experiments report results/sweeps/2026-01-31_12-00-00
             python -m experiments report DIR --baseline mopso   compare with mopso

A=B..C in a run argument means the integers B to C inclusive (Hydra's range(B,C+1)).
"""

RANGE = re.compile(r"^([\w.+~/@-]+)=(-?\d+)\.\.(-?\d+)$")

_TYPE_WORDS = {"Integer": "an integer", "Float": "a number", "Boolean": "true or false",
               "String": "a string"}


class UsageError(ValueError):
    """Bad command-line input; the message is the one line to print after ``error: ``."""


# ----------------------------------------------------------------------------- range rewrite


def _is_override(arg: str) -> bool:
    return "=" in arg and not arg.startswith("-")


MAX_RANGE = 10_000  # values in one A..B range; a sweep is composed job by job


def rewrite_ranges(argv: Sequence[str]) -> list[str]:
    """Rewrite ``key=A..B`` into ``key=range(A,B+1)``; malformed ranges raise UsageError.

    A value counts as a range attempt when it contains ``..`` and is not a path (no ``/`` or
    ``\\``, not ``..`` itself, not quoted, no interpolation).
    """
    out = []
    for arg in argv:
        if not _is_override(arg):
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


# ----------------------------------------------------------------------------- validation


def _allowed_keys(node: Any) -> str:
    try:
        return ", ".join(str(k) for k in node.keys())
    except Exception:  # noqa: BLE001 - only for the message
        return "?"


def _value_of(key: str, overrides: Sequence[str]) -> str | None:
    for ov in reversed(overrides):
        k, sep, v = ov.lstrip("+~").partition("=")
        if sep and k == key:
            return v
    return None


def explain_hydra_error(exc: BaseException, overrides: Sequence[str]) -> str:
    """One line ``key=value: what is allowed`` for a Hydra/OmegaConf composition error."""
    from hydra.errors import MissingConfigException
    from omegaconf.errors import ConfigKeyError, OmegaConfBaseException, ValidationError

    msg = str(exc)
    first = msg.splitlines()[0] if msg else type(exc).__name__
    m = re.match(r"Error parsing override '(.*)'$", first)
    if m:
        return (f"{m.group(1)}: not a valid override (use key=value, key=A..B or key=a,b "
                "with -m; see python -m experiments run --help)")
    if isinstance(exc, MissingConfigException):
        m = re.search(r"Could not find '([^']+)/([^'/]+)'", msg)
        if m:
            group, name = m.groups()
            options = re.findall(r"^\t(\S+)$", msg.split("Config search path")[0], re.M)
            return (f"{group}={name}: unknown (available: "
                    f"{', '.join(o for o in options) or 'none'})")
        return first
    cause = exc.__cause__ if isinstance(exc.__cause__, OmegaConfBaseException) else None
    if cause is None and isinstance(exc, OmegaConfBaseException):
        cause = exc
    if cause is not None:
        key = str(getattr(cause, "full_key", "") or "")
        value = _value_of(key, overrides)
        if value is None:
            m = re.search(r"override (\S+?)=(\S*)", first)
            value = m.group(2) if m else repr(getattr(cause, "value", None))
        cause_first = str(cause).splitlines()[0] if str(cause) else type(cause).__name__
        if isinstance(cause, ConfigKeyError) or "not in '" in cause_first:
            parent = key.rpartition(".")[0] or "the config"
            return (f"{key}={value}: unknown key (allowed under {parent}: "
                    f"{_allowed_keys(getattr(cause, 'parent_node', None))})")
        if isinstance(cause, ValidationError):
            m = re.search(r"could not be converted to (\w+)", cause_first)
            if m:
                word = _TYPE_WORDS.get(m.group(1), m.group(1))
                return f"{key}={value}: must be {word}"
            if "is not a valid bool" in cause_first:
                return f"{key}={value}: must be true or false"
            if "is not a ListConfig" in cause_first:
                return f"{key}={value}: must be a list, e.g. [1.0, 2.0]"
            return f"{key}={value}: {cause_first}"
        return f"{key}={value}: {cause_first}" if key else f"{first}: {cause_first}"
    return first


def _check_additions(overrides: Sequence[str]) -> None:
    """The schema is fixed: ``+key=`` and ``~key`` may only add or delete Hydra settings."""
    for ov in overrides:
        if ov.startswith("~") and not ov[1:].startswith(("hydra.", "hydra/")):
            key = ov[1:].partition("=")[0]
            raise UsageError(f"{ov}: cannot delete keys from the config (allowed: setting a "
                             f"value, {key}=VALUE)")
        if ov.startswith("+") and not ov.lstrip("+").startswith(("hydra.", "hydra/")):
            key = ov.lstrip("+").partition("=")[0]
            raise UsageError(f"{ov}: cannot add keys to the config (allowed: existing keys, "
                             f"e.g. {key}=VALUE if {key} exists; see run --cfg job)")


def _compose(overrides: list[str], config_name: str) -> Any:
    from hydra import compose

    try:
        return compose(config_name, overrides=overrides, return_hydra_config=True)
    except Exception as exc:  # noqa: BLE001 - every composition error becomes one line
        raise UsageError(explain_hydra_error(exc, overrides)) from None


def _check_composed(cfg: Any) -> None:
    from .app import ConfigError, plain_config, validate

    choices = dict(cfg.hydra.runtime.choices)
    try:
        config = plain_config(cfg)
        validate(config, choices)
    except ConfigError as exc:
        raise UsageError(str(exc)) from None
    except Exception as exc:  # noqa: BLE001 - e.g. a missing mandatory value
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UsageError(first) from None


def sweep_jobs(overrides: Sequence[str], params: Mapping[str, Any]) -> list[list[str]]:
    """The override lists of a multirun's jobs, as Hydra's basic sweeper expands them."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    args = [f"{k}={v}" for k, v in params.items()] + list(overrides)
    parsed = OverridesParser.create().parse_overrides(args)
    batches = BasicSweeper.split_arguments(parsed, None)
    return [list(job) for job in batches[0]]


def prevalidate(overrides: Sequence[str], multirun: bool, config_name: str = "config") -> int:
    """Compose and validate every job a run command would start; returns the job count.

    Raises UsageError with a one-line message on the first bad job. For a multirun, jobs
    that differ only in ``seed`` are composed once (each seed value is still checked).
    """
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from .config import CONF_DIR

    overrides = list(overrides)
    _check_additions(overrides)
    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except Exception as exc:  # noqa: BLE001
        raise UsageError(explain_hydra_error(exc, overrides)) from None
    sweeps = [o for o in parsed if o.is_sweep_override()]
    if sweeps and not multirun:
        o = sweeps[0]
        raise UsageError(f"{o.input_line}: a sweep needs -m (python -m experiments run -m "
                         f"{o.input_line})")
    fixed = [o.input_line for o in parsed if not o.is_sweep_override()]
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        base = _compose(fixed, config_name)
        if not multirun:
            _check_composed(base)
            return 1
        try:
            jobs = sweep_jobs(overrides, dict(base.hydra.sweeper.params or {}))
        except Exception as exc:  # noqa: BLE001
            raise UsageError(explain_hydra_error(exc, overrides)) from None
        seen: set[tuple[str, ...]] = set()
        algorithms: set[str] = set()
        baselines: set[str] = set()
        for job in jobs:
            for ov in job:
                key, _, value = ov.partition("=")
                if key == "seed" and not re.fullmatch(r"\d+", value):
                    raise UsageError(f"seed={value}: must be a non-negative integer")
            rest = tuple(ov for ov in job if ov.partition("=")[0] != "seed")
            if rest in seen:
                continue
            seen.add(rest)
            composed = _compose(job, config_name)
            _check_composed(composed)
            algorithms.add(str(composed.algorithm.name))
            baselines.add(str(composed.report.baseline))
    GlobalHydra.instance().clear()
    _check_baseline(overrides, algorithms, baselines)
    return len(jobs)


def _check_baseline(overrides: Sequence[str], algorithms: set[str], baselines: set[str]) -> None:
    """A report.baseline the user set must be one of the sweep's algorithms (the default,
    nsga2, may be absent: the report then skips the statistics and says so)."""
    from boxpush.errors import InputError, Typed

    if not any(ov.lstrip("+~").partition("=")[0] == "report.baseline" for ov in overrides):
        return
    for b in sorted(baselines - algorithms):
        raise UsageError(InputError("report.baseline", Typed(b), "must be one of the sweep's "
                                    f"algorithms: {', '.join(sorted(algorithms))}").line())


# ----------------------------------------------------------------------------- commands


_SKIP_VALIDATION = ("help", "hydra_help", "version", "shell_completion", "experimental_rerun",
                    "config_dir", "config_path")


def cmd_run(argv: Sequence[str]) -> int:
    """Validate, then hand the (range-rewritten) arguments to the Hydra app."""
    from hydra._internal.utils import get_args_parser

    args_list = rewrite_ranges(argv)
    try:
        parser = get_args_parser()
        parser.prog = "python -m experiments run"
        args = parser.parse_args(args_list)
    except SystemExit as exc:  # argparse already printed its one-line usage error
        return int(exc.code or 2)
    modes = [flag for flag, on in (("--run", args.run), ("-m", args.multirun),
                                   ("--cfg", args.cfg), ("--info", args.info),
                                   ("--shell-completion", args.shell_completion)) if on]
    if len(modes) > 1:
        raise UsageError(f"{' '.join(modes)}: only one of --run, -m/--multirun, --cfg, --info "
                         "and --shell-completion at a time")
    if not any(getattr(args, name, None) for name in _SKIP_VALIDATION):
        try:
            prevalidate(args.overrides, bool(args.multirun), args.config_name or "config")
        except UsageError as exc:  # speak of what the user typed, not Hydra's range(...)
            msg = str(exc)
            for typed, rewritten in zip(argv, args_list, strict=False):
                if typed != rewritten:
                    msg = msg.replace(rewritten, typed)
            raise UsageError(msg) from None
    from .app import main

    sys.argv = ["python -m experiments run", *args_list]
    main()
    return 0


REPORT_USAGE = "usage: python -m experiments report SWEEP_DIR [--baseline NAME]"


def cmd_report(argv: Sequence[str]) -> int:
    from pathlib import Path

    from boxpush.errors import InputError

    args = list(argv)
    if any(a in ("-h", "--help") for a in args):
        print(f"{REPORT_USAGE}\n\n  --baseline NAME  algorithm.name every other algorithm is "
              "compared with\n                   (default: the runs' report.baseline, nsga2)")
        return 0
    baseline = None
    for i, a in enumerate(args):
        if a == "--baseline" or a.startswith("--baseline="):
            value = a.partition("=")[2] if "=" in a else (args[i + 1] if i + 1 < len(args)
                                                           else "")
            if not value or value.startswith("-"):
                raise UsageError(f"--baseline: needs an algorithm name ({REPORT_USAGE})")
            baseline = value
            del args[i:i + (1 if "=" in a else 2)]
            break
    if len(args) != 1 or args[0].startswith("-"):
        raise UsageError(f"report {' '.join(argv)}: needs exactly one sweep directory "
                         f"({REPORT_USAGE})")
    sweep = Path(args[0])
    if not sweep.is_dir():
        raise UsageError(f"DIR={args[0]}: no such directory (give a sweep directory, e.g. "
                         "results/sweeps/<date>_<time>)")
    try:
        from .report import ReportError, write_report
    except ImportError as exc:
        raise UsageError(f"report: experiments.report is not available ({exc})") from None
    try:
        result = write_report(sweep, baseline=baseline)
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


COMMANDS = {"run": cmd_run, "report": cmd_report}


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch to a subcommand; bad input prints ``error: ...`` on one line, returns 2."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(USAGE, end="")
        return 0 if argv else 2
    command, rest = argv[0], argv[1:]
    if command not in COMMANDS:
        print(f"error: command {command!r}: unknown (available: {', '.join(COMMANDS)}); "
              "see python -m experiments --help", file=sys.stderr)
        return 2
    try:
        return COMMANDS[command](rest)
    except UsageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
