"""Launching a Hydra app's command (``run``, ``fronts``): validate every job, hold the sweep's
lock, run, and end in one line (the report, what is missing, or how a stopped sweep resumes)."""

from __future__ import annotations

import contextlib
import shlex
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from boxpush.atomic import atomic_write_bytes
from boxpush.errors import InputError
from experiments.rundir.checksums import other_config_run
from experiments.rundir.progress import SWEEP_FILE, write_sweep_plan
from experiments.rundir.runfiles import unwritable

from .faults import SweepRefused, SweepStopped, stop_head
from .hydra_api import args_parser
from .interrupts import interrupts_outside_fragile_code
from .messages import UsageError, quote_value
from .prevalidate import Launch, prevalidate
from .ranges import is_override, rewrite_ranges
from .sweepdir import check_launcher, quiet_worker_restarts, with_resume_sweeper
from .sweeplock import SweepLock, SweepLocked, describe


@dataclass(frozen=True)
class AppCommand:
    """What launching needs to know of one Hydra app (experiments.run.app, .fronts.app)."""

    name: str  # the subcommand: python -m experiments <name>
    config_name: str  # its primary config in conf/
    main: Callable[[], Any]  # the @hydra.main task function
    one: str  # what one job makes: "run", "job"
    unit: str  # and several: "runs", "jobs"
    complete: Callable[[Path, list[str]], list[str]]  # the complete ones of names in a folder
    report_file: str  # the file a finished sweep's last line names
    no_report: str  # the last line when it is missing (format keys: n, out)
    namer: Callable[[Any, str], str] | None = None  # a job folder's name (default: run_name)
    partial_report: Callable[[Path], Any] | None = None  # a stopped sweep's complete jobs
    set_replace: Callable[[bool], None] | None = None  # --replace (None: not an option)


# Hydra's own modes that print or do something else than run: nothing is validated
_SKIP_VALIDATION = ("help", "hydra_help", "version", "shell_completion", "experimental_rerun",
                    "config_dir", "config_path")


def finish_command(typed_argv: Sequence[str], sweep_dir: Path, subcommand: str = "run") -> str:
    """The command that finishes (or resumes) a sweep into ``sweep_dir``."""
    kept = [a for a in typed_argv if not a.startswith(("hydra.sweep.dir=", "-m", "--multirun"))]
    return shlex.join(["python", "-m", "experiments", subcommand, "-m", *kept,
                       f"hydra.sweep.dir={sweep_dir}"])


def check_writable(path: Path, key: str) -> None:
    """Create ``path`` (and parents) and write a probe file there, or raise UsageError."""
    problem = unwritable(path)
    if problem is not None:
        raise UsageError(f"{key}={path}: cannot be {problem[0]} ({problem[1]})")


def locked_sweep(sweep_dir: Path, command: str) -> Any:
    """The sweep folder's lock, held (experiments.launch.sweeplock); a held one is a
    UsageError."""
    lock = SweepLock(sweep_dir, command)
    try:
        return lock.__enter__()
    except SweepLocked as exc:
        raise UsageError(f"hydra.sweep.dir={sweep_dir}: another sweep is running into it "
                         f"({describe(exc.holder)}); wait for it to end, or choose another "
                         "folder") from None


def _stopped(app: AppCommand, launch: Launch, multirun: bool, command: str,
             stop: BaseException | None = None) -> int:
    """Ctrl-C (``stop`` None or a KeyboardInterrupt), a signal or a fault (SweepStopped):
    one line, the partial report of the complete jobs, exit 130 (Ctrl-C) or the
    SweepStopped's code."""
    head, code = stop_head(stop)
    out = launch.output_dir
    if not multirun:
        print(f"{head}: the {app.one} was not finished, nothing complete in {out}; run it "
              "again with the same command", file=sys.stderr)
        return code
    done = app.complete(out, [name for name, _ in launch.jobs])
    report = ""
    if done and app.partial_report is not None:
        try:
            app.partial_report(out)
            report = f"; partial report {out / app.report_file}"
        except BaseException:  # the runs are safe; the report can be redone
            report = f"; report not written (python -m experiments report {out})"
    print(f"{head}: {len(done)} of {len(launch.jobs)} {app.unit} complete in {out}{report}; "
          f"finish the sweep with: {command}", file=sys.stderr)
    return code


def _after_sweep(app: AppCommand, launch: Launch, command: str) -> int:
    """The sweep's last line: the report to open, or which jobs are missing."""
    out = launch.output_dir
    names = [name for name, _ in launch.jobs]
    done = set(app.complete(out, names))
    report = out / app.report_file
    if len(done) < len(names):
        missing = [n for n in names if n not in done]
        print(f"error: {len(missing)} of {len(names)} {app.unit} missing in {out} (first: "
              f"{missing[0]}); finish the sweep with: {command}", file=sys.stderr)
        return 1
    print(f"report: {report}" if report.is_file() else
          app.no_report.format(n=len(names), out=out))
    return 0


def _run_main(app: AppCommand, argv: Sequence[str]) -> None:
    sys.argv = [f"python -m experiments {app.name}", *argv]
    app.main()


def launch(app: AppCommand, argv: Sequence[str]) -> int:
    """``python -m experiments <app> [-m] [overrides]``: validate every job, then hand the
    (range-rewritten) arguments to the Hydra app; the exit code."""
    # --replace: ours, not Hydra's; a single run may then replace a complete run of another
    # config in its folder (refused otherwise: nothing a finished run wrote is lost unasked)
    replace = app.set_replace is not None and "--replace" in argv
    if app.set_replace is not None:
        argv = [a for a in argv if a != "--replace"]
    args_list = rewrite_ranges(argv)
    as_typed = dict(zip(args_list, argv, strict=True))
    try:
        args = args_parser(f"python -m experiments {app.name}").parse_args(args_list)
    except SystemExit as exc:  # argparse already printed its one-line usage error
        return int(exc.code or 2)
    modes = [flag for flag, on in (("--run", args.run), ("-m", args.multirun),
                                   ("--cfg", args.cfg), ("--info", args.info),
                                   ("--shell-completion", args.shell_completion)) if on]
    if len(modes) > 1:
        raise UsageError(f"{' '.join(modes)}: only one of --run, -m/--multirun, --cfg, --info "
                         "and --shell-completion at a time")
    if any(getattr(args, name, None) for name in _SKIP_VALIDATION):
        _run_main(app, args_list)
        return 0
    multirun = bool(args.multirun)
    overrides = list(args.overrides)
    typed = [as_typed.get(o, o) for o in overrides]
    launch = prevalidate(overrides, multirun, args.config_name or app.config_name, typed=typed,
                         namer=app.namer if multirun else None)
    key = "hydra.sweep.dir" if multirun else "hydra.run.dir"
    extra = [f"hydra.searchpath=[{','.join(launch.searchpath)}]"] if launch.searchpath else []
    options = [a for a in args_list if not is_override(a)]  # Hydra's flags and their values
    kept = [o for o in overrides if not o.startswith((f"{key}=", "hydra.searchpath="))]
    if args.cfg or args.info:  # prints the config or Hydra's info: nothing is run or written
        _run_main(app, [*options, *kept, *extra])
        return 0
    if multirun:  # the launcher's plugin is installed; a re-run sends only missing jobs
        quiet_worker_restarts()
        if app.set_replace is not None:
            app.set_replace(replace)
        try:
            check_launcher(overrides)
        except InputError as exc:
            raise UsageError(exc.line()) from None
        kept = with_resume_sweeper(kept)
    if not multirun and launch.config is not None and not replace:
        _refuse_other_config(launch)
    check_writable(launch.output_dir, key)
    extra.append(f"{key}={quote_value(str(launch.output_dir))}")  # ${now} is resolved once
    command = finish_command(argv, launch.output_dir, app.name)
    with contextlib.ExitStack() as stack:
        plan_file, previous_plan = launch.output_dir / SWEEP_FILE, None
        if multirun:
            stack.push(locked_sweep(launch.output_dir, command))
            previous_plan = plan_file.read_bytes() if plan_file.is_file() else b""
            write_sweep_plan(launch.output_dir, command,
                             [{"name": n, "overrides": o} for n, o in launch.jobs])
        try:
            with interrupts_outside_fragile_code():
                _run_main(app, [*options, *kept, *extra])
        except KeyboardInterrupt:
            return _stopped(app, launch, multirun, command)
        except SweepRefused as exc:  # before any job started: the folder as it was
            if previous_plan:
                atomic_write_bytes(plan_file, previous_plan)
            elif previous_plan is not None:
                plan_file.unlink(missing_ok=True)
            raise UsageError(exc.reason) from None
        except SweepStopped as exc:  # SIGTERM, SIGHUP, a killed worker, a full disk
            return _stopped(app, launch, multirun, command, exc)
        return _after_sweep(app, launch, command) if multirun else 0


def _refuse_other_config(launch: Launch) -> None:
    """A single run into a folder that holds a complete run of another config: refused."""
    assert launch.config is not None
    differ = other_config_run(launch.output_dir, launch.config)
    if differ is not None:
        shown = ", ".join(differ[:6]) + (f" and {len(differ) - 6} more" if len(differ) > 6
                                         else "")
        raise UsageError(f"hydra.run.dir={launch.output_dir}: holds a complete run of "
                         f"another config (differs in: {shown or 'its hash'}); choose "
                         "another folder, delete that run, or pass --replace")
