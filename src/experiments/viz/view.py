"""``python -m experiments view DIR``: a run, or one arena's runs side by side, in rerun's viewer.

One run directory opens its own ``recording.rrd``. A sweep directory is reduced to the runs
of one arena and one seed (every algorithm, and every other swept value, e.g. both
distances), which are combined into ONE recording: each run's entities are moved under
``/<run name>/`` and a blueprint puts the runs in columns (arena, front, progress, totals),
so all views share one time cursor on the ``evaluations`` (and ``step``) timelines. rerun
shows one recording at a time, so several recordings would not sit side by side.

The viewer is started as a new process on the file (``rerun --new FILE``), so the data
arrives as a file, not as a "Live" stream into an already running viewer. ``--web``
serves the same file to rerun's web viewer (``rerun --serve-web``) for a remote machine.

The file opens paused at its start. Up to rerun 0.44 the blueprint says so; from 0.45 a
blueprint holds no play state, so the new viewer is started on a free local port
(``rerun --port P --bind 127.0.0.1 FILE``) and paused over rerun's viewer control API
(:mod:`experiments.viz.viewer_control`).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from boxpush.atomic import atomic_write
from boxpush.errors import InputError, Typed
from experiments.launch.interrupts import handled
from experiments.rundir.layout import RECORDING, SUMMARY

from . import viewer_control

USAGE = """\
usage: python -m experiments view DIR [--arena NAME] [--seed N] [--runs NAME,...]
                                      [--web] [--web-port P] [--grpc-port P] [--save FILE]

DIR is a run directory (opens its recording) or a sweep directory (opens the runs of one
arena and seed side by side: by default the first arena and its lowest seed).
  --arena NAME     the arena to compare (a sweep with several arenas)
  --seed N         the seed to compare
  --runs A,B       exactly these run directories of the sweep, side by side
  --web            serve rerun's web viewer instead of opening the native one (remote use:
                   forward both ports, then open the printed URL)
  --web-port P     the web viewer's HTTP port (default 9090)
  --grpc-port P    the port the web viewer fetches the data from (default 9876)
  --save FILE      write the (combined) recording to FILE and open nothing
"""

MAX_RUNS = 6  # columns side by side; more would not be readable


@dataclass(frozen=True)
class RecordedRun:
    """A complete run directory with a recording."""

    name: str
    path: Path
    summary: dict[str, Any]

    @property
    def recording(self) -> Path:
        return self.path / RECORDING

    @property
    def arena(self) -> str:
        return str(self.summary.get("arena"))

    @property
    def seed(self) -> int:
        return int(self.summary.get("seed", -1))


def load_run(path: Path) -> RecordedRun | None:
    """The run in ``path``, or None when it has no recording or no readable summary.json."""
    if not (path / RECORDING).is_file() or not (path / SUMMARY).is_file():
        return None
    try:
        summary = json.loads((path / SUMMARY).read_text())
    except (OSError, ValueError):
        return None
    return RecordedRun(path.name, path, summary) if isinstance(summary, dict) else None


def recording_problem(run_dir: Path) -> str | None:
    """Why ``run_dir``'s recording.rrd cannot be shown, or None: it differs from the checksum
    its summary.json records (changed after the run), or rerun cannot read it."""
    import warnings

    from experiments.rundir.checksums import mismatched_files
    from experiments.rundir.reading import first_line, read_summary

    summary = read_summary(run_dir)
    if summary is not None and mismatched_files(run_dir, summary, [RECORDING]):
        return "differs from the checksum in summary.json (changed after the run)"
    try:
        from rerun.chunk import RrdReader

        with warnings.catch_warnings():  # a file without footer is read by a scan: fine
            warnings.simplefilter("ignore")
            next(iter(RrdReader(run_dir / RECORDING).stream()), None)
    except (RuntimeError, OSError, ValueError) as exc:
        why = first_line(exc).replace(f" at {run_dir / RECORDING}", "")
        return f"not a readable recording ({why})"
    return None


def no_display() -> str | None:
    """Why a native viewer cannot open a window here, or None (Linux: no X11 or Wayland
    display in the environment; elsewhere the viewer is left to find out)."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                  or os.environ.get("WAYLAND_DISPLAY")):
        return "no display (neither DISPLAY nor WAYLAND_DISPLAY is set)"
    return None


def find_runs(sweep: Path) -> list[RecordedRun]:
    """The sweep's complete runs with a recording, by name."""
    runs = [load_run(p) for p in sorted(sweep.iterdir()) if p.is_dir()]
    return [r for r in runs if r is not None]


def select(runs: Sequence[RecordedRun], *, arena: str | None = None, seed: int | None = None,
           names: Sequence[str] | None = None, source: str | None = None) -> list[RecordedRun]:
    """The runs to show side by side (see the module docstring); InputError when none fit."""
    if names:
        by_name = {r.name: r for r in runs}
        missing = [n for n in names if n not in by_name]
        if missing:
            raise InputError("--runs", Typed(",".join(names)),
                             f"no complete run with a recording named {missing[0]} (available: "
                             f"{', '.join(by_name) or 'none'})", source)
        chosen = [by_name[n] for n in names]
    else:
        arenas = sorted({r.arena for r in runs})
        if arena is None:
            arena = arenas[0]
        elif arena not in arenas:
            raise InputError("--arena", Typed(arena), f"no run of this arena (available: "
                             f"{', '.join(arenas)})", source)
        of_arena = [r for r in runs if r.arena == arena]
        seeds = sorted({r.seed for r in of_arena})
        if seed is None:
            seed = seeds[0]
        elif seed not in seeds:
            raise InputError("--seed", seed, f"no run of arena {arena} with this seed "
                             f"(available: {', '.join(map(str, seeds))})", source)
        chosen = [r for r in of_arena if r.seed == seed]
    if len(chosen) > MAX_RUNS:
        raise InputError("--runs" if names else "--seed", Typed(",".join(r.name for r in chosen))
                         if names else seed, f"{len(chosen)} runs: at most {MAX_RUNS} side by "
                         "side (pick some with --runs A,B)", source)
    return chosen


def _part(name: str) -> str:
    """A run name as one entity-path part (run names may hold '=' and other symbols)."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


def _moved(path: str, prefix: str) -> str:
    return f"/{prefix}" if path in ("", "/") else f"/{prefix}/{path.lstrip('/')}"


def combined_blueprint(runs: Sequence[RecordedRun], play_state: str = "paused") -> Any:
    """One column per run: its arena, its front next to its progress plot, its totals."""
    import rerun.blueprint as rrb

    from .blueprint import run_views, time_panel

    columns = []
    for run in runs:
        bounds = tuple(run.summary.get("arena_geometry", {}).get("bounds", (0, 0, 20, 12)))
        v = run_views(bounds, int(run.summary.get("evaluations", 0)), prefix=_part(run.name),
                      title=str(run.summary.get("algorithm", run.name)))
        columns.append(rrb.Vertical(v["arena"], rrb.Horizontal(v["front"], v["progress"]),
                                    v["summary"], row_shares=[5, 3, 2], name=run.name))
    return rrb.Blueprint(rrb.Horizontal(*columns), time_panel(play_state),
                         rrb.BlueprintPanel(state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"))


def combine(runs: Sequence[RecordedRun], out: Path, *, recording_id: str,
            play_state: str = "paused") -> Path:
    """Write the runs' recordings as one recording at ``out`` (entities under /<run>/)."""
    import rerun as rr
    from rerun.chunk import RrdReader

    from .recording import write_rrd

    rec = rr.RecordingStream(application_id="boxpush", recording_id=recording_id)
    try:
        rr.set_log_time_enabled(False, recording=rec)
        memory = rec.memory_recording()
        rec.send_blueprint(combined_blueprint(runs, play_state), make_active=True,
                           make_default=True)
        rec.send_recording_name(" vs ".join(r.name for r in runs))
        for run in runs:
            prefix = _part(run.name)
            chunks = RrdReader(run.recording).stream().to_chunks()
            # the file's recording properties stay the run's own; the combined file has its own
            rr.send_chunks([c.with_entity_path(_moved(c.entity_path, prefix)) for c in chunks
                            if not c.entity_path.startswith("/__properties")], recording=rec)
        write_rrd(rec, memory, out)
    finally:
        rec.disconnect()
    return out


def viewer_command(path: Path, *, web: bool = False, web_port: int = 9090,
                   grpc_port: int = 9876, control_port: int | None = None,
                   options: Sequence[str] = ()) -> list[str]:
    """The rerun command that shows ``path``: a new native viewer, or the web viewer.

    With ``control_port`` (a free port) the new viewer listens there, on the local address
    only, for :mod:`viewer_control` (rerun refuses ``--new`` together with ``--port``).
    ``options`` go to rerun as well (e.g. ``--headless``).
    """
    base = [sys.executable, "-m", "rerun", *options]
    if web:
        return base + ["--serve-web", "--web-viewer-port", str(web_port), "--port",
                       str(grpc_port), str(path)]
    if control_port is not None:
        return base + ["--port", str(control_port), "--bind", viewer_control.HOST, str(path)]
    return base + ["--new", str(path)]


def _pause_quietly(port: int, stop: threading.Event, answered: threading.Event) -> None:
    # a viewer that cannot be paused still shows the file (playing): one line, no traceback
    try:
        paused = viewer_control.place_cursor(port, stop, answered=answered)
    except Exception as exc:  # a background nicety must not raise
        paused, reason = False, f": {type(exc).__name__}: {exc}"
    else:
        reason = f" within {viewer_control.PAUSE_TIMEOUT_S:g} s"
    if not paused and not stop.is_set():
        print(f"note: could not pause the viewer at the start{reason}; it plays",
              file=sys.stderr)


def end_viewer(proc: subprocess.Popen, timeout_s: float = 5.0) -> bool:
    """End the viewer's whole process group and wait until it is gone.

    ``python -m rerun`` runs the viewer binary as a child, which outlives the wrapper when
    only the wrapper is killed (or has died), so the group is signalled even after the
    wrapper ended: SIGTERM, then SIGKILL after ``timeout_s``. A Ctrl-C, SIGTERM or SIGHUP
    meanwhile does not cut this short; True when one came (the caller may stop too).
    """
    if proc.pid <= 0:  # a stand-in, not a process (killpg(0) would signal our own group)
        return False
    if proc.returncode is not None and not _group_running(proc.pid):
        return False  # all gone already: the number may belong to another group by now
    came: list[int] = []
    with handled(_ENDING_SIGNALS, lambda signum, frame: came.append(signum)):
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                break  # the group is gone
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline:
                proc.poll()  # reap the wrapper, so the group can empty
                if not _group_running(proc.pid):
                    break
                time.sleep(0.05)
            else:
                continue  # still there: SIGKILL
            break
        proc.wait()
    return bool(came)


def _group_running(pgid: int) -> bool:
    """Whether a process of group ``pgid`` still runs. Zombies do not count: an orphaned
    viewer binary is reaped by init, which in a container may never happen."""
    procfs = Path("/proc")
    if not (procfs / "self" / "stat").is_file():  # no procfs: any member, zombie or not
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return False
        return True
    for stat in procfs.glob("[0-9]*/stat"):
        try:  # "pid (comm) state ppid pgrp ...": comm may hold spaces and parentheses
            state, _, pgrp = stat.read_text().rsplit(")", 1)[1].split()[:3]
        except (OSError, IndexError):
            continue  # the process ended while we looked
        if int(pgrp) == pgid and state != "Z":
            return True
    return False


def show(cmd: list[str], *, control_port: int | None = None,
         fallback: list[str] | None = None) -> int:
    """Run the viewer until it is closed; the viewer's exit code (130 on Ctrl-C or SIGTERM).

    The viewer runs in its own session, so a Ctrl-C reaches this process only, which ends
    the viewer's process group. With ``control_port`` the viewer is paused at the start
    once it listens. A viewer that fails without ever answering there (the port taken
    after all) is replaced by ``fallback`` (``rerun --new``), unpaused, with one line.
    """
    stop, answered = threading.Event(), threading.Event()
    proc: subprocess.Popen | None = None
    try:
        proc = subprocess.Popen(cmd, start_new_session=True)
        if control_port is not None:
            threading.Thread(target=_pause_quietly, args=(control_port, stop, answered),
                             daemon=True).start()
        code = proc.wait()
        if (control_port is not None and code != 0 and not answered.is_set() and fallback
                and not viewer_control.port_is_free(control_port)):
            stop.set()  # the pausing thread gives up silently
            print(f"note: the viewer could not listen on port {control_port} (exit {code}); "
                  "starting one with --new, which plays", file=sys.stderr)
            proc = subprocess.Popen(fallback, start_new_session=True)
            code = proc.wait()
        return code
    except KeyboardInterrupt:
        if proc is not None:
            end_viewer(proc)
        return 130
    finally:
        stop.set()


def parse(argv: Sequence[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m experiments view", add_help=False)
    parser.add_argument("dir", nargs="?")
    parser.add_argument("--arena")
    parser.add_argument("--seed")
    parser.add_argument("--runs")
    parser.add_argument("--web", action="store_true")
    parser.add_argument("--web-port", default="9090")
    parser.add_argument("--grpc-port", default="9876")
    parser.add_argument("--save")
    parser.add_argument("-h", "--help", action="store_true")
    args, unknown = parser.parse_known_args(list(argv))
    if unknown:
        raise InputError("view", Typed(" ".join(unknown)), "unknown argument (see python -m "
                         "experiments view --help)")
    return args


def _port(key: str, value: str) -> int:
    if not re.fullmatch(r"\d+", value) or not 0 < int(value) < 65536:
        raise InputError(key, Typed(value), "must be a port number, 1 to 65535")
    return int(value)


def plan_view(args: argparse.Namespace) -> tuple[list[RecordedRun], Path | None]:
    """Check the arguments; the runs to show, or ([], recording) for a single run directory."""
    if not args.dir:
        raise InputError("DIR", Typed(""), "missing: give a run or sweep directory (usage: "
                         "python -m experiments view DIR)")
    directory = Path(args.dir)
    if not directory.is_dir():
        raise InputError("DIR", Typed(args.dir), "no such directory (give a run directory or a "
                         "sweep directory, e.g. results/sweeps/<date>_<time>)")
    seed = None
    if args.seed is not None:
        if not re.fullmatch(r"\d+", args.seed):
            raise InputError("--seed", Typed(args.seed), "must be a non-negative integer")
        seed = int(args.seed)
    if (directory / RECORDING).is_file():
        if args.arena or seed is not None or args.runs:
            raise InputError("DIR", Typed(args.dir), "is one run: --arena, --seed and --runs "
                             "need a sweep directory")
        problem = recording_problem(directory)
        if problem is not None:
            raise InputError("DIR", Typed(args.dir), f"its {RECORDING} {problem}; run it again "
                             "to remake it")
        return [], directory / RECORDING
    runs = find_runs(directory)
    if not runs:
        raise InputError("DIR", Typed(args.dir), f"holds no run with {RECORDING} and "
                         f"{SUMMARY} (a run or sweep directory written with "
                         "output.recording=true)")
    names = [n for n in (args.runs or "").split(",") if n] or None
    chosen = select(runs, arena=args.arena, seed=seed, names=names, source=str(directory))
    shown = []
    for run in chosen:  # a damaged recording is named and left out
        problem = recording_problem(run.path)
        if problem is None:
            shown.append(run)
        else:
            print(f"warning: {run.recording}: {problem}; left out", file=sys.stderr)
    if not shown:
        raise InputError("DIR", Typed(args.dir), "none of the chosen runs has a readable "
                         f"{RECORDING} (see the warnings above); run them again to remake them")
    return shown, None


def main(argv: Sequence[str]) -> int:
    """Open the viewer; bad input: one line ``error: ...`` on stderr, exit code 2.

    Ctrl-C (or SIGTERM) ends the viewer and removes the temporary file: exit 130, and one
    line ``interrupted`` when it came before the viewer was up.
    """
    # SIGTERM and a closed terminal (SIGHUP: the viewer is in its own session and would not
    # get it) end like Ctrl-C: the viewer is ended and the temporary file removed
    try:
        with handled(_ENDING_SIGNALS, _terminate):
            return _main(argv)
    except KeyboardInterrupt:
        print("interrupted: no viewer was started", file=sys.stderr)
        return 130


def _main(argv: Sequence[str]) -> int:
    try:
        args = parse(argv)
        if args.help:
            print(USAGE, end="")
            return 0
        web_port = _port("--web-port", args.web_port)
        grpc_port = _port("--grpc-port", args.grpc_port)
        runs, single = plan_view(args)
        if args.save:
            save = Path(args.save)
            if (save.suffix != ".rrd" or not save.parent.is_dir()
                    or (save.exists() and not save.is_file())):
                raise InputError("--save", Typed(args.save), "must be a .rrd file in an "
                                 "existing directory")
            if (save.parent / SUMMARY).is_file():  # a finished run's own recording.rrd
                raise InputError("--save", Typed(args.save), "is in a run's folder (it holds "
                                 f"{SUMMARY}); save the recording elsewhere")
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    reason = None if args.web or args.save else no_display()
    if reason is not None:  # before anything is combined for a viewer that cannot open
        print(f"error: view: {reason}, so the native viewer cannot open a window; use "
              "--web (rerun's web viewer, forward its ports) or --save FILE.rrd (open it "
              "elsewhere)", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="boxpush-view-") as tmp:
        try:
            target = _write(runs, single, Path(args.save) if args.save else None, Path(tmp))
        except OSError as exc:  # e.g. a read-only folder for --save
            where = f"--save={args.save}" if args.save else f"temporary folder {tmp}"
            print(f"error: {where}: cannot write the recording ({exc.strerror or exc})",
                  file=sys.stderr)
            return 2
        shown = ", ".join(r.name for r in runs) if runs else str(single)
        if args.save:
            print(f"wrote {target} ({shown})")
            return 0
        control_port = (viewer_control.free_port()
                        if not args.web and viewer_control.needs_pausing() else None)
        cmd = viewer_command(target, web=args.web, web_port=web_port, grpc_port=grpc_port,
                             control_port=control_port)
        print(f"showing {shown}" + (f"; web viewer on port {web_port}, data on port "
                                    f"{grpc_port} (forward both; Ctrl-C stops)" if args.web
                                    else ""), file=sys.stderr)
        # wait: the temporary file must outlive the viewer that reads it
        return show(cmd, control_port=control_port, fallback=viewer_command(target))


def _write(runs: Sequence[RecordedRun], single: Path | None, save: Path | None, tmp: Path) -> Path:
    """The file to show: one run's own recording (copied to ``save``), or the runs combined."""
    if single is not None:
        if save is None:
            return single
        return atomic_write(save, lambda tmp: tmp.write_bytes(single.read_bytes()))
    name = "_vs_".join(_part(r.name) for r in runs)
    target = save or tmp / f"{name}.rrd"
    combine(runs, target, recording_id=f"view_{name}")
    return target


_ENDING_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def _terminate(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt
