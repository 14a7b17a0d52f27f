"""``python -m experiments``: the ``run`` (Hydra app) and ``report`` subcommands."""

from __future__ import annotations

import contextlib
import re
import shlex
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from boxpush.errors import InputError, Typed
from experiments.launch.messages import error_line, quote_value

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
  fronts   every optimiser at the same fixed states, front quality (a Hydra app like run)
             python -m experiments fronts -m seed=0..9     map1, map2 x mopso, nsga2
  report   (re)write the report of a sweep directory
             python -m experiments report results/sweeps/2026-01-31_12-00-00
             python -m experiments report DIR --baseline mopso   compare with mopso
  view     open a run, or one arena's runs side by side, in rerun (view --help; --web)

A=B..C in a run argument means the integers B to C inclusive (Hydra's range(B,C+1)).
"""

RANGE = re.compile(r"^([\w.+~/@-]+)=(-?\d+)\.\.(-?\d+)$")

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


def _check_additions(overrides: Sequence[str]) -> None:
    """The schema is fixed: ``+key=`` and ``~key`` may only add or delete Hydra settings."""
    for ov in overrides:
        bare = ov.lstrip("+~")
        if bare.startswith(("hydra.", "hydra/")) or bare.partition("=")[0] == "experiment":
            continue  # Hydra's own settings and the experiment overlays (conf/experiment/)
        if ov.startswith("~"):
            key = ov[1:].partition("=")[0]
            raise UsageError(f"{ov}: cannot delete keys from the config (allowed: setting a "
                             f"value, {key}=VALUE)")
        if ov.startswith("+"):
            key = bare.partition("=")[0]
            raise UsageError(f"{ov}: cannot add keys to the config (allowed: existing keys, "
                             f"e.g. {key}=VALUE if {key} exists; see run --cfg job)")


@dataclass
class Launch:
    """What a validated run command will do."""

    jobs: list[tuple[str, list[str]]]  # (run directory name, the job's overrides)
    output_dir: Path  # the sweep directory (-m) or the run directory, absolute
    searchpath: list[str]  # hydra.searchpath, including $BOXPUSH_ARENA_DIR's roots
    config: dict[str, Any] | None = None  # a single run's plain config (None for -m)


def _compose(overrides: list[str], config_name: str, typed: Sequence[str]) -> Any:
    from hydra import compose

    try:
        return compose(config_name, overrides=overrides, return_hydra_config=True)
    except Exception as exc:  # noqa: BLE001 - every composition error becomes one line
        raise UsageError(error_line(exc, typed)) from None


def _value_key(override: str) -> str | None:
    """The key of an override that only sets a value (``budget.evaluations=1000``, ``seed=3``);
    None for a config-group choice, an addition or deletion, or a Hydra setting."""
    key, sep, _ = override.partition("=")
    if (not sep or key.startswith(("+", "~", "hydra")) or "/" in key
            or ("." not in key and key != "seed")):
        return None
    return key


class Composer:
    """Composes the jobs of a sweep, the way Hydra does, faster.

    Jobs that choose the same config groups and set the same keys differ only in values.
    The first such job is composed by Hydra (about 0.3 s); the others are copies of it with
    their values set through OmegaConf, which checks them against the same structured schema
    (about 0.05 s). Anything else, and any value the shortcut cannot set, is composed by
    Hydra, so its error message is Hydra's. No shipped config interpolates a value outside
    ``hydra.``, so a copy resolves as a composition would (tests/test_hardening.py compares
    the two on the extended grid). The resume sweeper uses it too.
    """

    def __init__(self, compose: Callable[[list[str]], Any]) -> None:
        self.compose = compose  # Hydra's composition of one job's overrides
        self.first: dict[tuple[Any, ...], Any] = {}

    def __call__(self, job: Sequence[str]) -> Any:
        import copy

        from hydra.core.override_parser.overrides_parser import OverridesParser
        from omegaconf import OmegaConf, read_write

        values = [ov for ov in job if _value_key(ov) is not None]
        groups = tuple(ov for ov in job if _value_key(ov) is None)
        kind = (groups, tuple(sorted(str(_value_key(ov)) for ov in values)))
        if kind in self.first:
            try:
                cfg = copy.deepcopy(self.first[kind])
                for o in OverridesParser.create().parse_overrides(values):
                    OmegaConf.update(cfg, o.key_or_group, o.value(), merge=False)
                with read_write(cfg.hydra):  # what the run directory's name is made of
                    cfg.hydra.overrides.task = [ov for ov in job
                                                if not ov.startswith(("hydra.", "hydra/"))]
                return cfg
            except Exception:  # noqa: BLE001, S110 - Hydra's composition says it properly
                pass
        cfg = self.compose(list(job))
        self.first.setdefault(kind, cfg)
        return cfg


def _validated(cfg: Any, job: Sequence[str]) -> tuple[str, str]:
    """Validate one composed job; returns its (arena, algorithm) names."""
    from experiments.config.arenafiles import find_arena_file
    from experiments.config.validation import plain_config, validate

    try:
        config = plain_config(cfg)
        choices = dict(cfg.hydra.runtime.choices)
        path = find_arena_file(str(choices.get("arena")), list(cfg.hydra.searchpath or []))
        validate(config, choices, overrides=job, arena_file=str(path) if path else None)
    except InputError as exc:
        raise UsageError(exc.line()) from None
    except Exception as exc:  # noqa: BLE001 - an OmegaConf error (e.g. a missing value)
        raise UsageError(error_line(exc, job)) from None
    return str(config["arena"]["name"]), str(config["algorithm"]["name"])


def _precheck_arena_files(parsed: Sequence[Any], searchpath: Sequence[str]) -> None:
    """Read every arena file named on the command line with boxpush's own checks.

    Hydra would report a malformed file in its composition terms ("Missing mandatory
    value: name"); this names the file and the key or value instead. The arenas a sweep
    gets from its config (an overlay's sweeper params) are checked by prevalidate.
    """
    for o in parsed:
        if o.key_or_group != "arena" or o.is_delete():
            continue
        names = list(o.sweep_string_iterator()) if o.is_sweep_override() else [o.value()]
        for name in names:
            check_arena_name(str(name), searchpath)


def check_arena_name(name: str, searchpath: Sequence[str]) -> None:
    """Raise InputError if two arena files have the name ``name`` (Hydra would take the first,
    silently) or its file is malformed or names another arena."""
    from boxpush.arena import arena_from_mapping, read_arena_file
    from experiments.config.arenafiles import arena_files

    found = arena_files(name, searchpath)
    if not found:
        return  # Hydra reports an unknown arena with the available ones
    if len(found) > 1:
        raise InputError("arena", Typed(name), "two arena files have this name: "
                         f"{found[0]} and {found[1]} (rename one; Hydra would use the first)")
    path = found[0]
    data = read_arena_file(path)
    arena_from_mapping(data, source=str(path), name=name, check_free=False)
    got = data.get("name")
    if got != name:
        raise InputError("arena.name", got, f"must equal the file's name {name!r}", str(path))


def _searchpath(parsed: Sequence[Any]) -> list[str]:
    """The user's hydra.searchpath entries, then $BOXPUSH_ARENA_DIR's roots."""
    from experiments.config.arenafiles import env_searchpath

    user: list[str] = []
    for o in parsed:
        if o.key_or_group == "hydra.searchpath" and not o.is_sweep_override():
            value = o.value()
            user = [str(v) for v in value] if isinstance(value, list) else [str(value)]
    return user + [e for e in env_searchpath() if e not in user]


def sweep_jobs(overrides: Sequence[str], params: Mapping[str, Any]) -> list[list[str]]:
    """The override lists of a multirun's jobs, as Hydra's basic sweeper expands them."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    args = [f"{k}={v}" for k, v in params.items()] + list(overrides)
    parsed = OverridesParser.create().parse_overrides(args)
    batches = BasicSweeper.split_arguments(parsed, None)
    return [list(job) for job in batches[0]]


def _seed_of(job: Sequence[str]) -> str | None:
    for ov in job:
        key, _, value = ov.partition("=")
        if key == "seed":
            if not re.fullmatch(r"\d+", value):
                raise UsageError(f"seed={value}: must be a non-negative integer")
            return value
    return None


VALIDATION_TALK_CONFIGS = 20  # a sweep with this many distinct configs says it validates
COMPOSE_S = 0.15  # [s] composing (Composer) and checking one config, 2-core machine
PROGRESS_EVERY_S = 10.0


def _duration(seconds: float) -> str:
    from experiments.rundir.progress import duration_text

    return duration_text(seconds)


def prevalidate(overrides: Sequence[str], multirun: bool, config_name: str = "config",
                typed: Sequence[str] | None = None,
                namer: Callable[[Any, str], str] | None = None) -> Launch:
    """Compose and validate every job a run command would start.

    Raises UsageError with a one-line message on the first bad job, or when two jobs would
    share a run directory. For a multirun, jobs that differ only in ``seed`` are composed
    once (each seed value is still checked). ``typed`` is ``overrides`` as the user typed
    them (before range rewriting), used in messages. ``namer(cfg, seed)`` names a job's
    directory from its composed config (default: experiments.rundir.runnames.run_name).
    """
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from experiments.config.schema import CONF_DIR
    from experiments.rundir.runnames import run_name

    overrides = list(overrides)
    typed = list(typed if typed is not None else overrides)
    as_typed = dict(zip(overrides, typed, strict=True))
    _check_additions(typed)
    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except Exception as exc:  # noqa: BLE001
        raise UsageError(error_line(exc, typed)) from None
    sweeps = [o for o in parsed if o.is_sweep_override()]
    for o in sweeps:
        if str(o.key_or_group).startswith("hydra"):
            line = as_typed.get(o.input_line, o.input_line)
            raise UsageError(f"{line}: Hydra's settings cannot be swept (quote a value that "
                             "has commas: hydra.sweep.dir='DIR')")
    if sweeps and not multirun:
        line = as_typed.get(sweeps[0].input_line, sweeps[0].input_line)
        raise UsageError(f"{line}: a sweep needs -m (python -m experiments run -m {line})")
    try:
        searchpath = _searchpath(parsed)
        _precheck_arena_files(parsed, searchpath)
    except InputError as exc:
        raise UsageError(exc.line()) from None
    extra = [f"hydra.searchpath=[{','.join(searchpath)}]"] if searchpath else []
    fixed = [o.input_line for o in parsed if not o.is_sweep_override()
             and o.key_or_group != "hydra.searchpath"] + extra
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            base = _compose(fixed, config_name, typed)
            output_dir = Path(str(base.hydra.sweep.dir if multirun else base.hydra.run.dir))
            if not multirun:
                from experiments.config.validation import plain_config

                arena, algorithm = _validated(base, typed)
                return Launch(jobs=[(run_name(arena, algorithm, base.seed), overrides)],
                              output_dir=_absolute(output_dir), searchpath=searchpath,
                              config=plain_config(base))
            try:
                jobs = sweep_jobs([o for o in overrides
                                   if not o.startswith("hydra.searchpath=")] + extra,
                                  dict(base.hydra.sweeper.params or {}))
            except Exception as exc:  # noqa: BLE001
                raise UsageError(error_line(exc, typed)) from None
            names: dict[tuple[str, ...], tuple[str, str]] = {}
            composed: dict[tuple[str, ...], Any] = {}
            distinct = len({tuple(ov for ov in job if ov.partition("=")[0] != "seed")
                            for job in jobs})
            # checking a config costs about 0.1-0.3 s: a big grid says what it is doing
            talk = distinct >= VALIDATION_TALK_CONFIGS
            if talk:
                print(f"sweep of {len(jobs)} jobs: validating its {distinct} distinct configs "
                      f"(about {_duration(distinct * COMPOSE_S)})", flush=True)
            t0 = last = time.monotonic()
            compose_job = Composer(lambda job: _compose(job, config_name, typed))
            arenas_checked: set[str] = set()
            baselines: set[str] = set()
            launch: list[tuple[str, list[str]]] = []
            owner: dict[str, list[str]] = {}
            for job in jobs:
                seed = _seed_of(job)
                rest = tuple(ov for ov in job if ov.partition("=")[0] != "seed")
                if rest not in names:
                    cfg = compose_job(job)
                    arena_choice = str(cfg.hydra.runtime.choices.get("arena"))
                    if arena_choice not in arenas_checked:  # e.g. from an overlay's params
                        arenas_checked.add(arena_choice)
                        try:
                            check_arena_name(arena_choice, searchpath)
                        except InputError as exc:
                            raise UsageError(exc.line()) from None
                    names[rest] = _validated(cfg, [as_typed.get(o, o) for o in job])
                    composed[rest] = cfg
                    if talk and time.monotonic() - last >= PROGRESS_EVERY_S:
                        last = time.monotonic()
                        print(f"validated {len(names)} of {distinct} configs "
                              f"({_duration(last - t0)})", flush=True)
                    baselines.add(str(cfg.report.baseline))
                    seed = seed if seed is not None else str(cfg.seed)
                arena, algorithm = names[rest]
                task = [ov for ov in job if not ov.startswith("hydra.")]
                seed_text = seed if seed is not None else "0"
                name = (run_name(arena, algorithm, seed_text, task) if namer is None
                        else namer(composed[rest], seed_text))
                if name in owner:
                    raise UsageError(
                        f"jobs [{' '.join(owner[name])}] and [{' '.join(task)}] would share the "
                        f"run directory {name}: give them different values")
                owner[name] = task
                launch.append((name, task))
            _check_baseline(overrides, {alg for _, alg in names.values()}, baselines)
            if talk:
                print(f"validated {distinct} configs in {_duration(time.monotonic() - t0)}; "
                      "starting", flush=True)
    finally:
        GlobalHydra.instance().clear()
    return Launch(jobs=launch, output_dir=_absolute(output_dir), searchpath=searchpath)


def _absolute(path: Path) -> Path:
    """The output directory, absolute and resolved once here (workers may run elsewhere)."""
    return path if path.is_absolute() else Path.cwd() / path


def check_writable(path: Path, key: str) -> None:
    """Create ``path`` (and parents) and write a probe file there, or raise UsageError."""
    from experiments.rundir.runfiles import unwritable

    problem = unwritable(path)
    if problem is not None:
        raise UsageError(f"{key}={path}: cannot be {problem[0]} ({problem[1]})")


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


def finish_command(typed_argv: Sequence[str], sweep_dir: Path, subcommand: str = "run") -> str:
    """The command that finishes (or resumes) a sweep into ``sweep_dir``."""
    kept = [a for a in typed_argv if not a.startswith(("hydra.sweep.dir=", "-m", "--multirun"))]
    return shlex.join(["python", "-m", "experiments", subcommand, "-m", *kept,
                       f"hydra.sweep.dir={sweep_dir}"])


def _stopped(launch: Launch, multirun: bool, command: str,
             stop: BaseException | None = None) -> int:
    """Ctrl-C (``stop`` None or a KeyboardInterrupt), a signal or a fault (SweepStopped):
    one line, the report of the complete runs marked partial, exit 130 (Ctrl-C) or the
    SweepStopped's code."""
    from experiments.launch.faults import stop_head
    from experiments.rundir.progress import complete_runs

    head, code = stop_head(stop)
    out = launch.output_dir
    if not multirun:
        print(f"{head}: the run was not finished, nothing complete in {out}; run it "
              "again with the same command", file=sys.stderr)
        return code
    done = complete_runs(out, [name for name, _ in launch.jobs])
    report = ""
    if done:
        try:
            from .report import write_report

            write_report(out, partial=True)
            report = f"; partial report {out / 'report.md'}"
        except BaseException:  # noqa: BLE001 - the runs are safe; the report can be redone
            report = f"; report not written (python -m experiments report {out})"
    print(f"{head}: {len(done)} of {len(launch.jobs)} runs complete in {out}{report}; "
          f"finish the sweep with: {command}", file=sys.stderr)
    return code


def _after_sweep(launch: Launch, command: str) -> int:
    """The sweep's last line: the report to open, or which runs are missing."""
    from experiments.rundir.progress import complete_runs

    out = launch.output_dir
    names = [name for name, _ in launch.jobs]
    done = complete_runs(out, names)
    report = out / "report.md"
    if len(done) < len(names):
        missing = [n for n in names if n not in set(done)]
        print(f"error: {len(missing)} of {len(names)} runs missing in {out} (first: "
              f"{missing[0]}); finish the sweep with: {command}", file=sys.stderr)
        return 1
    print(f"report: {report}" if report.is_file() else
          f"all {len(names)} runs complete in {out}; no report was written (make it: "
          f"python -m experiments report {out})")
    return 0


def cmd_run(argv: Sequence[str]) -> int:
    """Validate, then hand the (range-rewritten) arguments to the Hydra app."""
    from hydra._internal.utils import get_args_parser

    # --replace: ours, not Hydra's; a single run may then replace a complete run of another
    # config in its folder (refused otherwise: nothing a finished run wrote is lost unasked)
    replace = "--replace" in argv
    argv = [a for a in argv if a != "--replace"]
    args_list = rewrite_ranges(argv)
    as_typed = dict(zip(args_list, argv, strict=True))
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
    from experiments.launch.faults import SweepRefused, SweepStopped
    from experiments.launch.interrupts import interrupts_outside_omegaconf
    from experiments.run.app import main
    from experiments.rundir.runfiles import atomic_write

    if any(getattr(args, name, None) for name in _SKIP_VALIDATION):
        sys.argv = ["python -m experiments run", *args_list]
        main()
        return 0
    multirun = bool(args.multirun)
    overrides = list(args.overrides)
    typed = [as_typed.get(o, o) for o in overrides]
    launch = prevalidate(overrides, multirun, args.config_name or "config", typed=typed)
    key = "hydra.sweep.dir" if multirun else "hydra.run.dir"
    extra = [f"hydra.searchpath=[{','.join(launch.searchpath)}]"] if launch.searchpath else []
    options = [a for a in args_list if not _is_override(a)]  # Hydra's flags and their values
    kept = [o for o in overrides if not o.startswith((f"{key}=", "hydra.searchpath="))]
    if args.cfg or args.info:  # prints the config or Hydra's info: nothing is run or written
        sys.argv = ["python -m experiments run", *options, *kept, *extra]
        main()
        return 0
    if multirun:  # the launcher's plugin is installed; a re-run sends only missing runs
        from experiments.launch.sweepdir import (
            check_launcher,
            quiet_worker_restarts,
            with_resume_sweeper,
        )

        quiet_worker_restarts()
        from hydra_plugins.boxpush_plugins.resume_sweeper import ResumeSweeper

        ResumeSweeper.replace = replace

        try:
            check_launcher(overrides)
        except InputError as exc:
            raise UsageError(exc.line()) from None
        kept = with_resume_sweeper(kept)
    if not multirun and launch.config is not None and not replace:
        from experiments.rundir.runfiles import other_config_run

        differ = other_config_run(launch.output_dir, launch.config)
        if differ is not None:
            shown = ", ".join(differ[:6]) + (f" and {len(differ) - 6} more" if len(differ) > 6
                                             else "")
            raise UsageError(f"hydra.run.dir={launch.output_dir}: holds a complete run of "
                             f"another config (differs in: {shown or 'its hash'}); choose "
                             "another folder, delete that run, or pass --replace")
    check_writable(launch.output_dir, key)
    extra.append(f"{key}={quote_value(str(launch.output_dir))}")
    command = finish_command(argv, launch.output_dir)
    with contextlib.ExitStack() as stack:
        previous_plan = None
        if multirun:
            from experiments.rundir.progress import SWEEP_FILE, write_sweep_plan

            stack.push(locked_sweep(launch.output_dir, command))
            plan_file = launch.output_dir / SWEEP_FILE
            previous_plan = plan_file.read_bytes() if plan_file.is_file() else b""
            write_sweep_plan(launch.output_dir, command,
                             [{"name": n, "overrides": o} for n, o in launch.jobs])
        sys.argv = ["python -m experiments run", *options, *kept, *extra]
        try:
            with interrupts_outside_omegaconf():
                main()
        except KeyboardInterrupt:
            return _stopped(launch, multirun, command)
        except SweepRefused as exc:  # before any job started: the folder as it was
            if previous_plan:
                atomic_write(plan_file, lambda tmp: tmp.write_bytes(previous_plan))
            elif previous_plan is not None:
                plan_file.unlink(missing_ok=True)
            raise UsageError(exc.reason) from None
        except SweepStopped as exc:  # SIGTERM, SIGHUP, a killed worker, a full disk
            return _stopped(launch, multirun, command, exc)
        return _after_sweep(launch, command) if multirun else 0


def locked_sweep(sweep_dir: Path, command: str) -> Any:
    """The sweep folder's lock, held (experiments.launch.sweeplock); a held one is a UsageError."""
    from experiments.launch.sweeplock import SweepLock, SweepLocked, describe

    lock = SweepLock(sweep_dir, command)
    try:
        return lock.__enter__()
    except SweepLocked as exc:
        raise UsageError(f"hydra.sweep.dir={sweep_dir}: another sweep is running into it "
                         f"({describe(exc.holder)}); wait for it to end, or choose another "
                         "folder") from None


REPORT_USAGE = "usage: python -m experiments report SWEEP_DIR [--baseline NAME] [--out DIR]"


def cmd_report(argv: Sequence[str]) -> int:
    from pathlib import Path

    from boxpush.errors import InputError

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
        from .report import ReportError, write_report
    except ImportError as exc:
        raise UsageError(f"report: experiments.report is not available ({exc})") from None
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


def cmd_view(argv: Sequence[str]) -> int:
    from experiments.viz.view import main as view_main

    return view_main(argv)


def cmd_fronts(argv: Sequence[str]) -> int:
    from experiments.fronts.app import cli_main

    return cli_main(argv)


COMMANDS = {"run": cmd_run, "report": cmd_report, "view": cmd_view, "fronts": cmd_fronts}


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
