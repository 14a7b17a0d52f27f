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
blueprint holds no play state, so with rerun 0.46's viewer control API (``rerun.Viewer``)
the new viewer is started on a free port (``rerun --port P FILE``) and paused over it.
"""

from __future__ import annotations

import argparse
import json
import re
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from boxpush.errors import InputError, Typed

from .runfiles import RECORDING, SUMMARY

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
class Run:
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


def load_run(path: Path) -> Run | None:
    """The run in ``path``, or None when it has no recording or no readable summary.json."""
    if not (path / RECORDING).is_file() or not (path / SUMMARY).is_file():
        return None
    try:
        summary = json.loads((path / SUMMARY).read_text())
    except (OSError, ValueError):
        return None
    return Run(path.name, path, summary) if isinstance(summary, dict) else None


def find_runs(sweep: Path) -> list[Run]:
    """The sweep's complete runs with a recording, by name."""
    runs = [load_run(p) for p in sorted(sweep.iterdir()) if p.is_dir()]
    return [r for r in runs if r is not None]


def select(runs: Sequence[Run], *, arena: str | None = None, seed: int | None = None,
           names: Sequence[str] | None = None, source: str | None = None) -> list[Run]:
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


def combined_blueprint(runs: Sequence[Run], play_state: str = "paused") -> Any:
    """One column per run: its arena, its front next to its progress plot, its totals."""
    import rerun.blueprint as rrb

    from .recording import run_views, time_panel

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


def combine(runs: Sequence[Run], out: Path, *, recording_id: str,
            play_state: str = "paused") -> Path:
    """Write the runs' recordings as one recording at ``out`` (entities under /<run>/)."""
    import rerun as rr
    from rerun.chunk import RrdReader

    rec = rr.RecordingStream(application_id="boxpush", recording_id=recording_id)
    try:
        rr.set_log_time_enabled(False, recording=rec)
        rec.save(out)
        rec.send_blueprint(combined_blueprint(runs, play_state), make_active=True,
                           make_default=True)
        rec.send_recording_name(" vs ".join(r.name for r in runs))
        for run in runs:
            prefix = _part(run.name)
            chunks = RrdReader(run.recording).stream().to_chunks()
            # the file's recording properties stay the run's own; the combined file has its own
            rr.send_chunks([c.with_entity_path(_moved(c.entity_path, prefix)) for c in chunks
                            if not c.entity_path.startswith("/__properties")], recording=rec)
        rec.flush()
    except BaseException:
        rec.disconnect()
        out.unlink(missing_ok=True)
        raise
    rec.disconnect()
    return out


def viewer_command(path: Path, *, web: bool = False, web_port: int = 9090,
                   grpc_port: int = 9876, control_port: int | None = None) -> list[str]:
    """The rerun command that shows ``path``: a new native viewer, or the web viewer.

    With ``control_port`` (a free port) the new viewer listens there, for
    :func:`pause_at_start` (rerun refuses ``--new`` together with ``--port``).
    """
    base = [sys.executable, "-m", "rerun"]
    if web:
        return base + ["--serve-web", "--web-viewer-port", str(web_port), "--port",
                       str(grpc_port), str(path)]
    if control_port is not None:
        return base + ["--port", str(control_port), str(path)]
    return base + ["--new", str(path)]


def viewer_needs_pausing() -> bool:
    """Whether the file would open playing and this rerun can pause it (rerun >= 0.46).

    rerun 0.38-0.44 open it paused by the blueprint; 0.45 can do neither (it plays).
    """
    import rerun as rr

    from .recording import blueprint_holds_play_state

    return not blueprint_holds_play_state() and hasattr(rr, "Viewer")


def free_port() -> int:
    """A TCP port nobody listens on now (the OS's pick)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def pause_at_start(port: int, stop: threading.Event, timeout_s: float = 60.0) -> bool:
    """Pause the viewer on ``port`` at the start of its recording's ``evaluations`` timeline.

    Waits (until ``stop`` is set or ``timeout_s``) for the viewer to listen and to have
    loaded the file; True once paused. rerun >= 0.46 (``rerun.Viewer``); False before.
    """
    import rerun as rr

    from .recording import EVAL_TIMELINE

    if not hasattr(rr, "Viewer"):
        return False
    deadline = time.monotonic() + timeout_s
    viewer = None
    while not stop.is_set() and time.monotonic() < deadline:
        try:
            viewer = viewer or rr.Viewer.connect(f"rerun+http://127.0.0.1:{port}/proxy")
            state = viewer.get_state()
            starts = [t.start for r in state.recordings for t in r.timelines
                      if t.name == EVAL_TIMELINE and t.start is not None]
            if starts and not state.loading:
                viewer.set_time(EVAL_TIMELINE, sequence=min(starts), play_state="paused")
                return True
        except (OSError, RuntimeError):  # ConnectionError: the viewer is not listening yet
            pass
        stop.wait(0.2)
    return False


def _pause_quietly(port: int, stop: threading.Event) -> None:
    # a viewer that cannot be paused still shows the file (playing): one line, no traceback
    try:
        paused = pause_at_start(port, stop)
    except Exception as exc:  # noqa: BLE001 - a background nicety must not raise
        paused = False
        reason = f"{type(exc).__name__}: {exc}"
    else:
        reason = "the viewer did not answer"
    if not paused and not stop.is_set():
        print(f"note: could not pause the viewer at the start ({reason}); it plays",
              file=sys.stderr)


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


def plan_view(args: argparse.Namespace) -> tuple[list[Run], Path | None]:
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
        return [], directory / RECORDING
    runs = find_runs(directory)
    if not runs:
        raise InputError("DIR", Typed(args.dir), f"holds no run with {RECORDING} and "
                         f"{SUMMARY} (a run or sweep directory written with "
                         "output.recording=true)")
    names = [n for n in (args.runs or "").split(",") if n] or None
    return select(runs, arena=args.arena, seed=seed, names=names, source=str(directory)), None


def main(argv: Sequence[str]) -> int:
    """Open the viewer; bad input: one line ``error: ...`` on stderr, exit code 2."""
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
            if save.suffix != ".rrd" or not save.parent.is_dir():
                raise InputError("--save", Typed(args.save), "must be a .rrd file in an "
                                 "existing directory")
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="boxpush-view-") as tmp:
        if single is not None:
            target = single
            if args.save:
                Path(args.save).write_bytes(single.read_bytes())
                target = Path(args.save)
        else:
            name = "_vs_".join(_part(r.name) for r in runs)
            target = Path(args.save) if args.save else Path(tmp) / f"{name}.rrd"
            combine(runs, target, recording_id=f"view_{name}")
        shown = ", ".join(r.name for r in runs) if runs else str(single)
        if args.save:
            print(f"wrote {target} ({shown})")
            return 0
        control_port = free_port() if not args.web and viewer_needs_pausing() else None
        cmd = viewer_command(target, web=args.web, web_port=web_port, grpc_port=grpc_port,
                             control_port=control_port)
        print(f"showing {shown}" + (f"; web viewer on port {web_port}, data on port "
                                    f"{grpc_port} (forward both; Ctrl-C stops)" if args.web
                                    else ""), file=sys.stderr)
        stop = threading.Event()
        if control_port is not None:
            threading.Thread(target=_pause_quietly, args=(control_port, stop),
                             daemon=True).start()
        # a SIGTERM ends like Ctrl-C: the viewer is killed and the temporary file removed
        previous = signal.signal(signal.SIGTERM, _terminate)
        try:
            # wait: the temporary file must outlive the viewer that reads it
            return subprocess.run(cmd, check=False).returncode
        except KeyboardInterrupt:
            return 130
        finally:
            stop.set()
            signal.signal(signal.SIGTERM, previous)


def _terminate(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt
