"""``python -m experiments view``: choosing runs, the combined recording, the viewer command."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from pymoo.algorithms.moo.nsga2 import NSGA2
from rerun.chunk import RrdReader

import boxpush
from experiments import cli
from experiments.viz import view, viewer_control
from experiments.viz.blueprint import blueprint_holds_play_state
from experiments.viz.recording import write_recording

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    """A sweep folder: map1 x {mopso, nsga2} x seeds {0, 1}, map2 nsga2 seed 0, and junk."""
    root = tmp_path_factory.mktemp("sweep")
    model = boxpush.ModelParams()
    cache: dict[str, Path] = {}
    for arena_name, alg, seed in [("map1", "mopso", 0), ("map1", "nsga2", 0),
                                  ("map1", "mopso", 1), ("map1", "nsga2", 1),
                                  ("map2", "nsga2", 0)]:
        d = root / f"{arena_name}_{alg}_seed{seed}"
        d.mkdir()
        arena = boxpush.load_arena(arena_name)
        if arena_name not in cache:  # one small plan per arena is enough to test the view
            traj = boxpush.plan(arena, NSGA2(pop_size=10), seed=0,
                                settings=boxpush.PlanSettings(evaluations=100, max_steps=2))
            cache[arena_name] = root / f"{arena_name}.rrd"
            write_recording(cache[arena_name], arena, traj, model, recording_id=arena_name,
                            summary={"algorithm": alg, "seed": seed})
        shutil.copy(cache[arena_name], d / "recording.rrd")
        summary = {"arena": arena_name, "algorithm": alg, "seed": seed, "evaluations": 200,
                   "arena_geometry": {"bounds": list(arena.bounds)}}
        (d / "summary.json").write_text(json.dumps(summary))
    (root / "map1_nsga2_seed9").mkdir()  # incomplete: no summary, no recording
    (root / "map1_nsga2_seed9" / "steps.csv").write_text("step\n")
    (root / "notes.txt").write_text("not a run")
    return root


def names(runs) -> list[str]:
    return [r.name for r in runs]


@pytest.fixture(autouse=True)
def a_display(monkeypatch):
    """The tests fake or run headless viewers: a display is not needed (see the no-display
    test for the check itself)."""
    monkeypatch.setattr(view, "no_display", lambda: None)


def _copy_sweep(sweep: Path, tmp_path: Path) -> Path:
    copy = tmp_path / "sweep"
    shutil.copytree(sweep, copy)
    return copy


def test_a_garbage_recording_in_a_sweep_is_named_and_left_out(sweep, tmp_path, monkeypatch,
                                                              capsys):
    copy = _copy_sweep(sweep, tmp_path)
    bad = copy / "map1_nsga2_seed0" / "recording.rrd"
    bad.write_bytes(os.urandom(4000))
    monkeypatch.setattr(view.subprocess, "Popen", lambda *a, **k: pytest.fail("opened a viewer"))
    out = tmp_path / "both.rrd"
    assert cli.main(["view", str(copy), "--save", str(out)]) == 0
    cap = capsys.readouterr()
    assert cap.err.splitlines()[0].startswith(f"warning: {bad}: not a readable recording (")
    assert "Traceback" not in cap.err
    paths = {c.entity_path for c in RrdReader(out).stream().to_chunks()}
    assert any(p.startswith("/map1_mopso_seed0/") for p in paths)
    assert not any(p.startswith("/map1_nsga2_seed0/") for p in paths)


@pytest.mark.parametrize("damage", ["garbage", "empty", "checksum"])
def test_a_damaged_single_recording_is_one_line_exit_2(sweep, tmp_path, monkeypatch, capsys,
                                                        damage):
    copy = _copy_sweep(sweep, tmp_path)
    run = copy / "map2_nsga2_seed0"
    rec = run / "recording.rrd"
    if damage == "garbage":
        rec.write_bytes(os.urandom(4000))
    elif damage == "empty":
        rec.write_bytes(b"")
    else:  # a readable file, but not the one the run wrote (its checksum says so)
        summary = json.loads((run / "summary.json").read_text())
        summary["files"] = {"recording.rrd": "0" * 64}
        (run / "summary.json").write_text(json.dumps(summary))
    monkeypatch.setattr(view.subprocess, "Popen", lambda *a, **k: pytest.fail("opened a viewer"))
    assert cli.main(["view", str(run), "--save", str(tmp_path / "x.rrd")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: DIR={run}: its recording.rrd ") and err.count("\n") == 1
    assert ("checksum" in err) == (damage == "checksum"), err
    assert not (tmp_path / "x.rrd").exists()


def test_no_display_is_one_line_that_suggests_web_or_save(sweep, monkeypatch, capsys):
    monkeypatch.undo()  # the real check
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(view.subprocess, "Popen", lambda *a, **k: pytest.fail("opened a viewer"))
    assert cli.main(["view", str(sweep / "map2_nsga2_seed0")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: view: no display (neither DISPLAY")
    assert "--web" in err and "--save" in err


def test_find_runs_keeps_complete_runs_with_a_recording(sweep):
    assert names(view.find_runs(sweep)) == ["map1_mopso_seed0", "map1_mopso_seed1",
                                            "map1_nsga2_seed0", "map1_nsga2_seed1",
                                            "map2_nsga2_seed0"]


def test_default_selection_is_the_first_arena_and_its_lowest_seed(sweep):
    runs = view.find_runs(sweep)
    assert names(view.select(runs)) == ["map1_mopso_seed0", "map1_nsga2_seed0"]
    assert names(view.select(runs, seed=1)) == ["map1_mopso_seed1", "map1_nsga2_seed1"]
    assert names(view.select(runs, arena="map2")) == ["map2_nsga2_seed0"]
    assert names(view.select(runs, names=["map2_nsga2_seed0", "map1_mopso_seed1"])) == [
        "map2_nsga2_seed0", "map1_mopso_seed1"]


@pytest.mark.parametrize("kwargs, key, fragment", [
    ({"arena": "map9"}, "--arena", "available: map1, map2"),
    ({"seed": 7}, "--seed", "available: 0, 1"),
    ({"names": ["map1_nsga2_seed9"]}, "--runs", "no complete run"),
])
def test_selection_errors_name_the_key_and_what_is_allowed(sweep, kwargs, key, fragment):
    with pytest.raises(view.InputError) as info:
        view.select(view.find_runs(sweep), **kwargs)
    assert info.value.key == key and fragment in info.value.rule


def test_combined_recording_puts_each_run_under_its_name_with_one_column_each(sweep, tmp_path):
    runs = view.select(view.find_runs(sweep))
    out = view.combine(runs, tmp_path / "both.rrd", recording_id="both")
    reader = RrdReader(out)
    (rec,) = reader.recordings()
    assert rec.recording_id == "both"
    chunks = reader.stream().to_chunks()
    paths = {c.entity_path for c in chunks}
    single = {c.entity_path for c in RrdReader(runs[0].recording).stream().to_chunks()}
    for run in runs:
        moved = {f"/{run.name}" if p == "/" else f"/{run.name}{p}" for p in single
                 if not p.startswith("/__properties")}
        assert moved <= paths, moved - paths
    assert not any(p.startswith("/world") or p.startswith("/optim") for p in paths)
    # the same data, only moved: the box rows of a run equal the single recording's
    def box(cs, entity):
        return sorted(v for c in cs if c.entity_path == entity
                      for v in c.to_record_batch().column("evaluations").to_pylist())
    assert box(chunks, f"/{runs[0].name}/world/box") == box(
        RrdReader(runs[0].recording).stream().to_chunks(), "/world/box")

    (bp,) = reader.blueprints()
    kinds: dict[str, list[str]] = {}
    timeline = None
    for c in reader.stream(store=bp).to_chunks():
        d = c.to_record_batch().to_pydict()
        for kind, origin in zip(d.get("ViewBlueprint:class_identifier", []),
                                d.get("ViewBlueprint:space_origin", []), strict=True):
            kinds.setdefault(kind[0], []).append(origin[0])
        if "TimePanelBlueprint:timeline" in d:
            timeline = d["TimePanelBlueprint:timeline"][0][0]
    assert sorted(kinds["3D"]) == [f"{r.name}/world" for r in runs]
    assert sorted(kinds["TimeSeries"]) == [f"{r.name}/optim/progress" for r in runs]
    assert sorted(kinds["TextDocument"]) == [f"{r.name}/run" for r in runs]
    assert len(kinds["2D"]) == len(runs)
    assert timeline == "evaluations"  # one cursor for all the runs


def test_run_names_with_symbols_become_one_entity_part():
    assert view._part("map1_mopso_seed0_distance=geodesic") == "map1_mopso_seed0_distance_geodesic"
    assert view._moved("/", "a") == "/a" and view._moved("/world/box", "a") == "/a/world/box"


def test_viewer_command_starts_a_new_viewer_on_the_file_or_serves_the_web_viewer(tmp_path):
    f = tmp_path / "x.rrd"
    cmd = view.viewer_command(f)
    assert cmd[:3] == [sys.executable, "-m", "rerun"] and "--new" in cmd and cmd[-1] == str(f)
    web = view.viewer_command(f, web=True, web_port=9191, grpc_port=9877)
    assert "--serve-web" in web and "--new" not in web
    assert web[web.index("--web-viewer-port") + 1] == "9191"
    assert web[web.index("--port") + 1] == "9877" and web[-1] == str(f)
    # a new viewer on a given free port, to be paused over rerun's control API (>= 0.46)
    ctl = view.viewer_command(f, control_port=9878)
    assert "--new" not in ctl and ctl[ctl.index("--port") + 1] == "9878" and ctl[-1] == str(f)


class FakeViewer:
    """Stands in for subprocess.Popen: a viewer that is closed at once, exit 0."""

    def __init__(self, cmd, on_start=None, **kwargs):
        self.args, self.pid = cmd, 0  # not a process: end_viewer leaves it alone
        assert kwargs.get("start_new_session"), "the viewer must run in its own session"
        if on_start is not None:
            on_start(cmd)

    def wait(self, timeout=None):
        return 0

    def poll(self):
        return 0


def test_main_opens_the_combined_file_and_waits_for_the_viewer(sweep, monkeypatch, capsys):
    seen = {}

    def on_start(cmd):
        path = Path(cmd[-1])
        seen["cmd"] = cmd
        seen["exists"] = path.is_file()
        seen["recordings"] = len(RrdReader(path).recordings())
        seen["paths"] = {c.entity_path for c in RrdReader(path).stream().to_chunks()}

    monkeypatch.setattr(view.subprocess, "Popen",
                        lambda cmd, **kw: FakeViewer(cmd, on_start, **kw))
    assert cli.main(["view", str(sweep), "--seed", "1"]) == 0
    assert seen["exists"] and seen["recordings"] == 1
    # rerun <= 0.44: a new viewer (the blueprint pauses it); >= 0.45: one on a free port
    assert ("--port" if viewer_control.needs_pausing() else "--new") in seen["cmd"]
    assert {"/map1_mopso_seed1/world/box", "/map1_nsga2_seed1/world/box"} <= seen["paths"]
    assert not Path(seen["cmd"][-1]).exists()  # the temporary file goes with the viewer
    assert "showing map1_mopso_seed1, map1_nsga2_seed1" in capsys.readouterr().err


def test_main_opens_one_run_directory_as_its_own_file(sweep, monkeypatch):
    seen = {}
    monkeypatch.setattr(view.subprocess, "Popen", lambda cmd, **kw: FakeViewer(
        cmd, lambda c: seen.setdefault("cmd", c), **kw))
    assert view.main([str(sweep / "map2_nsga2_seed0")]) == 0
    assert seen["cmd"][-1] == str(sweep / "map2_nsga2_seed0" / "recording.rrd")


def test_save_writes_the_combined_recording_and_opens_nothing(sweep, tmp_path, monkeypatch,
                                                                capsys):
    monkeypatch.setattr(view.subprocess, "Popen", lambda *a, **k: pytest.fail("opened a viewer"))
    out = tmp_path / "cmp.rrd"
    assert view.main([str(sweep), "--runs", "map1_nsga2_seed0,map2_nsga2_seed0", "--save",
                      str(out)]) == 0
    paths = {c.entity_path for c in RrdReader(out).stream().to_chunks()}
    assert {"/map1_nsga2_seed0/world/box", "/map2_nsga2_seed0/world/box"} <= paths
    assert f"wrote {out}" in capsys.readouterr().out


@pytest.mark.parametrize("args, line", [
    ([], "error: DIR=: missing"),
    (["{missing}"], "error: DIR={missing}: no such directory"),
    (["{sweep}", "--seed", "x"], "error: --seed=x: must be a non-negative integer"),
    (["{sweep}", "--seed", "4"], "error: --seed=4: no run of arena map1 with this seed"),
    (["{sweep}", "--arena", "hall"], "error: --arena=hall: no run of this arena"),
    (["{sweep}", "--web-port", "0"], "error: --web-port=0: must be a port number"),
    (["{sweep}", "--bogus"], "error: view=--bogus: unknown argument"),
    (["{sweep}", "--save", "{tmp}/out.txt"], "error: --save={tmp}/out.txt: must be a .rrd"),
    # a finished run's own recording (or any file beside its summary.json) is never replaced
    (["{sweep}", "--seed", "0", "--save", "{run}/recording.rrd"],
     "error: --save={run}/recording.rrd: is in a run's folder (it holds summary.json)"),
    (["{run}", "--seed", "0"], "error: DIR={run}: is one run"),
    (["{tmp}"], "error: DIR={tmp}: holds no run"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(sweep, tmp_path, monkeypatch, capsys,
                                                         args, line):
    monkeypatch.setattr(view.subprocess, "Popen", lambda *a, **k: pytest.fail("opened a viewer"))
    fill = {"sweep": str(sweep), "missing": str(tmp_path / "nope"), "tmp": str(tmp_path),
            "run": str(sweep / "map2_nsga2_seed0")}
    argv = [a.format(**fill) for a in args]
    before = sorted(p.name for p in tmp_path.iterdir())
    assert cli.main(["view", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith(line.format(**fill)) and err.count("\n") == 1, err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_view_is_listed_in_the_usage_and_has_help(capsys):
    assert cli.main(["--help"]) == 0
    assert "view " in capsys.readouterr().out
    assert cli.main(["view", "--help"]) == 0
    assert "--web" in capsys.readouterr().out


def test_pausing_gives_up_quietly_when_no_viewer_listens():
    stop = threading.Event()
    t0 = time.monotonic()
    assert viewer_control.place_cursor(viewer_control.free_port(), stop, timeout_s=0.5) is False
    assert time.monotonic() - t0 < 5
    stop.set()  # the viewer has closed: no waiting at all
    t0 = time.monotonic()
    assert viewer_control.place_cursor(viewer_control.free_port(), stop, timeout_s=30) is False
    assert time.monotonic() - t0 < 2
    # bounded even where a call blocks: a socket that accepts and never answers
    with socket.socket() as mute:
        mute.bind((viewer_control.HOST, 0))
        mute.listen()
        t0 = time.monotonic()
        assert viewer_control.place_cursor_within(mute.getsockname()[1], timeout_s=1.0) is False
        assert time.monotonic() - t0 < 5


VULKAN_ICD_DIRS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d")


def _client():
    # the control API is used where the blueprint cannot pause a file (rerun 0.45+); older
    # releases' experimental ViewerClient has other methods
    if not viewer_control.needs_pausing():
        pytest.skip(f"rerun {rr.__version__}: the blueprint pauses the file, view runs --new")
    return viewer_control.client_class()


def _headless_client():
    """_client(), where a headless viewer can render: rerun's headless viewer needs a Vulkan
    driver (Mesa's lavapipe: Debian's mesa-vulkan-drivers, which .ci/run installs as root);
    without one it starts, then panics at its first frame ("Failed to get render context")."""
    client = _client()
    if sys.platform.startswith("linux") and not any(
            Path(d).is_dir() and any(Path(d).glob("*.json")) for d in VULKAN_ICD_DIRS):
        pytest.skip("no Vulkan driver here (apt-get install mesa-vulkan-drivers): rerun's "
                    "headless viewer cannot render")
    return client


def _cursor(client, port):
    (rec,) = client.connect(viewer_control.url(port)).get_state().recordings
    start = next(t.start for t in rec.timelines if t.name == "evaluations")
    return rec.current_timeline, rec.current_time, start


@pytest.fixture
def headless_viewer():
    """A headless rerun viewer (rerun >= 0.45 and a Vulkan adapter, e.g. Mesa's lavapipe)."""
    client = _headless_client()
    port = viewer_control.free_port()
    try:
        viewer = client.spawn(headless=True, port=port, hide_welcome_screen=True,
                              executable_path=str(Path(sys.executable).parent / "rerun"))
    except Exception as exc:  # no graphics adapter here: nothing to test
        pytest.skip(f"no headless rerun viewer here: {exc}")
    yield client, viewer, port
    viewer.quit()


def test_a_file_that_opens_playing_is_paused_at_its_start(headless_viewer, sweep):
    client, viewer, port = headless_viewer
    viewer.open([str(sweep / "map2_nsga2_seed0" / "recording.rrd")])
    assert viewer_control.place_cursor(port, threading.Event(), timeout_s=60)
    timeline, now, start = _cursor(client, port)
    assert (timeline, now) == ("evaluations", start)
    time.sleep(1.0)  # paused: the cursor stays put (playing, it moves ~100 evaluations/s)
    assert _cursor(client, port)[1] == start
    # and at a given time
    assert viewer_control.place_cursor_within(port, at=5000, timeout_s=60)
    time.sleep(0.5)
    assert _cursor(client, port)[1] == 5000


def test_view_pauses_its_viewer_and_a_sigterm_ends_the_viewer(sweep, monkeypatch, capsys):
    # the real path of view.main on rerun >= 0.45, with a headless viewer for a window
    client = _headless_client()
    port = viewer_control.free_port()
    monkeypatch.setattr(viewer_control, "free_port", lambda: port)
    command = view.viewer_command
    monkeypatch.setattr(view, "viewer_command",
                        lambda *a, **k: command(*a, options=["--headless"], **k))
    seen: dict[str, object] = {}
    returned = threading.Event()

    def watch():
        try:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and "cursor" not in seen:
                try:
                    timeline, now, start = _cursor(client, port)
                    if now == start:
                        time.sleep(1.0)  # still there a second later: paused, not playing
                        seen["cursor"] = (timeline, _cursor(client, port)[1], start)
                except (OSError, RuntimeError, ValueError):
                    pass  # not listening yet, or no recording yet
                time.sleep(0.2)
        finally:
            if not returned.is_set():
                os.kill(os.getpid(), signal.SIGTERM)  # ends view.main like a user would

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    # whatever the watcher does (a control call can block): view.main ends within 90 s
    backstop = threading.Timer(90.0, lambda: returned.is_set() or os.kill(os.getpid(),
                                                                           signal.SIGTERM))
    backstop.start()
    try:
        code = view.main([str(sweep / "map2_nsga2_seed0")])
    finally:
        returned.set()
        backstop.cancel()
    watcher.join(10)
    assert code == 130
    timeline, now, start = seen["cursor"]
    assert (timeline, now) == ("evaluations", start)
    deadline = time.monotonic() + 10  # the viewer is gone with view.main (its group killed)
    while time.monotonic() < deadline:
        try:
            client.connect(viewer_control.url(port)).get_state()
        except (OSError, RuntimeError):
            break
        time.sleep(0.2)
    else:
        pytest.fail(f"a viewer still answers on port {port} after view.main returned")
    assert "note:" not in capsys.readouterr().err


def test_a_taken_control_port_falls_back_to_a_new_viewer_in_one_line(sweep, monkeypatch,
                                                                      capsys):
    _headless_client()
    taken = socket.socket()  # bound, not listening: rerun finds no viewer there, cannot bind
    taken.bind((viewer_control.HOST, 0))
    port = taken.getsockname()[1]
    monkeypatch.setattr(viewer_control, "free_port", lambda: port)
    command = view.viewer_command
    sleeper = [sys.executable, "-c", "import time; time.sleep(60)"]

    def commands(*a, control_port=None, **k):
        # the real rerun on the taken port; a stand-in for the fallback viewer (a real one
        # would need a window, or could crash on a loaded machine)
        if control_port is None:
            return sleeper + [str(a[0])]
        return command(*a, control_port=control_port, options=["--headless"], **k)

    monkeypatch.setattr(view, "viewer_command", commands)
    real_popen = subprocess.Popen
    launched: list[subprocess.Popen] = []

    def popen(cmd, **kw):
        launched.append(real_popen(cmd, **kw))
        return launched[-1]

    monkeypatch.setattr(view.subprocess, "Popen", popen)
    returned = threading.Event()

    def interrupt_once_the_fallback_runs():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(launched) < 2:
            time.sleep(0.1)
        time.sleep(0.5)
        if not returned.is_set():
            os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=interrupt_once_the_fallback_runs, daemon=True).start()
    try:
        code = view.main([str(sweep / "map2_nsga2_seed0")])
    finally:
        returned.set()
        taken.close()
    err = capsys.readouterr().err
    assert code == 130
    assert [p.args[:2] for p in launched] == [[sys.executable, "-m"], sleeper[:2]]
    assert launched[0].returncode != 0  # rerun could not listen on the taken port
    assert launched[1].poll() is not None  # the fallback ended with view
    assert f"note: the viewer could not listen on port {port}" in err, err
    assert err.count("note:") == 1 and "Traceback" not in err


def _group_alive(pgid: int) -> bool:
    """A running (not zombie) process in group ``pgid``, by psutil (independent of view)."""
    psutil = pytest.importorskip("psutil")
    for p in psutil.process_iter(["status"]):
        try:
            if os.getpgid(p.pid) == pgid and p.info["status"] != psutil.STATUS_ZOMBIE:
                return True
        except (ProcessLookupError, psutil.Error):
            pass
    return False


@pytest.mark.parametrize("script", [
    "sleep 60 & exit 0",        # the wrapper has gone, its child (the viewer binary) lives on
    "trap '' TERM; sleep 60",   # a viewer that ignores SIGTERM: SIGKILL after the timeout
])
def test_end_viewer_ends_the_whole_group(script):
    proc = subprocess.Popen(["sh", "-c", script], start_new_session=True)
    time.sleep(0.3)
    assert _group_alive(proc.pid)
    t0 = time.monotonic()
    view.end_viewer(proc, timeout_s=0.5)
    assert not _group_alive(proc.pid) and proc.returncode is not None
    assert time.monotonic() - t0 < 5


def test_a_closed_terminal_ends_the_viewer_too(sweep, monkeypatch):
    # SIGHUP: the viewer has its own session, so only view gets it and must pass it on
    real_popen = subprocess.Popen
    launched: list[subprocess.Popen] = []

    def popen(cmd, **kw):
        launched.append(real_popen(["sleep", "60"], **kw))
        return launched[-1]

    monkeypatch.setattr(view.subprocess, "Popen", popen)
    monkeypatch.setattr(viewer_control, "needs_pausing", lambda: False)
    before = signal.signal(signal.SIGHUP, signal.SIG_DFL)  # as in a terminal (not nohup)
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGHUP))
    timer.start()
    try:
        assert view.main([str(sweep / "map2_nsga2_seed0")]) == 130
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_DFL  # restored
    finally:
        timer.cancel()
        signal.signal(signal.SIGHUP, before)
    (proc,) = launched
    assert not _group_alive(proc.pid)


def test_an_ignored_signal_stays_ignored(sweep, monkeypatch):
    # under nohup SIGHUP is ignored: view must not make a hang-up end the viewer
    monkeypatch.setattr(view.subprocess, "Popen", lambda cmd, **kw: FakeViewer(cmd, **kw))
    seen = {}
    monkeypatch.setattr(view, "show", lambda *a, **k: seen.setdefault(
        "hup", signal.getsignal(signal.SIGHUP)) and 0)
    before = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        view.main([str(sweep / "map2_nsga2_seed0")])
        assert seen["hup"] is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGHUP, before)


def test_ctrl_c_before_the_viewer_is_one_line_and_leaves_no_file(sweep, tmp_path, monkeypatch,
                                                                  capsys):
    written = []

    def interrupted(runs, out, **kw):
        out.write_bytes(b"half")
        written.append(out)
        raise KeyboardInterrupt

    monkeypatch.setattr(view, "combine", interrupted)
    monkeypatch.setattr(view.subprocess, "Popen", lambda *a, **k: pytest.fail("opened a viewer"))
    assert view.main([str(sweep), "--seed", "0"]) == 130
    err = capsys.readouterr().err
    assert err == "interrupted: no viewer was started\n"
    (out,) = written
    assert not out.exists() and not out.parent.exists()  # the temporary folder went too


def test_a_save_that_cannot_be_written_is_one_line_exit_2(sweep, tmp_path, monkeypatch, capsys):
    from experiments.viz import recording

    def refuse(path, *a, **k):  # as for a read-only folder (root may write anywhere here)
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(recording, "open", refuse, raising=False)
    out = tmp_path / "cmp.rrd"
    assert view.main([str(sweep), "--seed", "0", "--save", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --save={out}: cannot write the recording") and \
        err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()
    (tmp_path / "dir.rrd").mkdir()  # a folder where the file should go
    assert view.main([str(sweep), "--save", str(tmp_path / "dir.rrd")]) == 2
    assert "must be a .rrd file" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.skipif(blueprint_holds_play_state() and shutil.which("xvfb-run") is None,
                    reason="rerun <= 0.44 needs xvfb-run (apt-get install xvfb "
                    "mesa-vulkan-drivers)")
def test_screenshots_of_the_native_viewer_render(tmp_path):
    # plans two map2 runs and a geodesic one, then takes five screenshots (minutes)
    out = tmp_path / "shots"
    proc = subprocess.run([sys.executable, str(ROOT / "scripts" / "screenshots.py"), "--out",
                           str(out)], cwd=ROOT, capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == ["geodesic_middle.png", "nsga2_end.png", "nsga2_first.png",
                    "nsga2_middle.png", "view_middle.png"]
    from PIL import Image
    for p in out.glob("*.png"):
        img = np.asarray(Image.open(p).convert("RGB"))
        assert img.reshape(-1, 3).std(axis=0).max() > 5, p  # not one flat colour

    def arena_panel(name):  # the arena view (top left), at one scale for every rerun
        img = Image.open(out / name).convert("L").resize((800, 500))
        return np.asarray(img, dtype=float)[40:330, :410]

    # the end shot shows the whole path where the first shows the start: the cursor was
    # placed (a viewer left at its start gives two identical arenas, as rerun 0.46 did
    # before the control API was used)
    changed = np.abs(arena_panel("nsga2_end.png") - arena_panel("nsga2_first.png")) > 40
    assert changed.mean() > 0.003, changed.mean()
