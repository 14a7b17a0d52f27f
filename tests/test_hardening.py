"""The command line as a user meets it: nothing lost, no traceback, a sweep you can watch."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from boxpush import ModelParams, PlanSettings, load_arena
from boxpush.errors import InputError
from boxpush.feasibility import goal_unreachable_reason
from experiments import cli
from experiments.launch import prevalidate as pv
from experiments.launch.messages import UsageError, quote_value
from experiments.rundir.checksums import complete_summary

ROOT = Path(__file__).resolve().parents[1]
TINY = ["budget.evaluations=200", "algorithm.pop_size=20", "planner.max_steps=2",
        "output.recording=false"]


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("HYDRA_FULL_ERROR", "BOXPUSH_ARENA_DIR")}
    env.update(extra)
    return env


def _run(*args: str, cwd: Path, env: dict[str, str] | None = None,
         warnings: str | None = None) -> subprocess.CompletedProcess[str]:
    pre = [sys.executable] + (["-W", warnings] if warnings else [])
    return subprocess.run([*pre, "-m", "experiments", "run", *args], cwd=cwd,
                          env=env or _env(), capture_output=True, text=True, timeout=300)


def _in_process(*args: str, capsys: pytest.CaptureFixture[str]) -> subprocess.CompletedProcess:
    """``python -m experiments run ARGS`` in this process (bad input stops before any run)."""
    code = cli.main(["run", *args])
    cap = capsys.readouterr()
    return subprocess.CompletedProcess(args, code, cap.out, cap.err)


def _one_error_line(res: subprocess.CompletedProcess[str], start: str) -> str:
    assert res.returncode == 2, (res.stdout[-2000:], res.stderr[-2000:])
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {start}"), res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    return lines[0]


def _run_dirs(sweep: Path) -> list[str]:
    return sorted(p.name for p in sweep.iterdir() if p.is_dir() and not p.name.startswith("."))


def _arena_file(root: Path, name: str, text: str) -> Path:
    (root / "arena").mkdir(parents=True, exist_ok=True)
    path = root / "arena" / f"{name}.yaml"
    path.write_text(text)
    return path


# --------------------------------------------------------------------------- nothing is lost


def test_swept_keys_get_their_own_run_directories(tmp_path):
    sweep = tmp_path / "sweep"
    res = _run("-m", "planner.distance=euclidean,geodesic", "arena=map1", "algorithm=mopso",
               "seed=0", *TINY, f"hydra.sweep.dir={sweep}", cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    # keys sorted by their full name, shortened to the last part
    dirs = _run_dirs(sweep)
    assert dirs == [f"map1_mopso_seed0_pop_size=20_evaluations=200_recording=False_distance={d}"
                    "_max_steps=2" for d in ("euclidean", "geodesic")]
    distances = {json.loads((sweep / d / "summary.json").read_text())["distance"] for d in dirs}
    assert distances == {"euclidean", "geodesic"}
    plan = json.loads((sweep / "sweep.json").read_text())
    assert sorted(j["name"] for j in plan["jobs"]) == dirs
    # progress lines: k from 1 to N, each once; the last line names the report
    ks = re.findall(r"^\[(\d+)/2\] ", res.stdout, re.M)
    assert sorted(ks) == ["1", "2"]
    assert res.stdout.strip().splitlines()[-1] == f"report: {sweep / 'report.md'}"


def test_the_default_sweep_keeps_todays_names(tmp_path):
    launch = pv.prevalidate(["seed=range(0,2)"], True)
    assert sorted(n for n, _ in launch.jobs) == sorted(
        f"{a}_{g}_seed{s}" for a in ("map1", "map2") for g in ("mopso", "nsga2")
        for s in (0, 1))


def test_jobs_that_would_share_a_directory_are_refused(tmp_path, capsys):
    out = tmp_path / "out"
    res = _in_process("-m", "model.mass_kg=40,40", f"hydra.sweep.dir={out}", capsys=capsys)
    line = _one_error_line(res, "jobs [")
    assert line.count("model.mass_kg=40") == 2 and "would share the run directory" in line
    assert not out.exists()


def test_a_hydra_setting_cannot_be_swept(tmp_path, capsys):
    out = tmp_path / "a,b"
    res = _in_process("-m", f"hydra.sweep.dir={out}", capsys=capsys)
    _one_error_line(res, f"hydra.sweep.dir={out}: Hydra's settings cannot be swept")


def _start(args: list[str], cwd: Path) -> subprocess.Popen[str]:
    # SIGINT as a terminal's Ctrl-C sends it to the whole process group; a child of a
    # non-interactive shell would inherit "ignore SIGINT", so it is reset here
    return subprocess.Popen([sys.executable, "-m", "experiments", "run", *args], cwd=cwd,
                            env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


@pytest.mark.parametrize("launcher", ["basic", pytest.param("joblib", marks=pytest.mark.slow)])
def test_ctrl_c_one_line_partial_report_exit_130_then_resume(tmp_path, launcher):
    sweep = tmp_path / "sweep"
    args = ["-m", "seed=0..7", "arena=map1", "algorithm=mopso", "budget.evaluations=1000",
            "planner.max_steps=4", "output.recording=false", f"hydra/launcher={launcher}",
            f"hydra.sweep.dir={sweep}"]
    proc = _start(args, tmp_path)
    t0 = time.time()
    while time.time() - t0 < 200:
        done = list(sweep.glob("*/summary.json")) if sweep.is_dir() else []
        if len(done) >= 2 or proc.poll() is not None:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=200)
    if proc.returncode == 0:
        pytest.skip("the sweep finished before the interrupt arrived")
    assert proc.returncode == 130, err[-3000:]
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err + out, err[-3000:]
    m = re.match(r"interrupted: (\d+) of 8 runs complete in (.+?); partial report .*; "
                 r"finish the sweep with: (.*)$", lines[0])
    assert m, lines[0]
    complete = int(m.group(1))
    assert complete == len(list(sweep.glob("*/summary.json"))) >= 2
    assert not list(sweep.rglob("*.tmp"))
    assert "PARTIAL" in (sweep / "report.md").read_text()
    # the printed command finishes the sweep: only the missing runs are run
    cmd = m.group(3).split()
    assert cmd[:5] == ["python", "-m", "experiments", "run", "-m"]
    res = subprocess.run([sys.executable, *cmd[1:]], cwd=tmp_path, env=_env(),
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    assert len(list(sweep.glob("*/summary.json"))) == 8
    assert res.stdout.count("skipped (complete") == complete
    assert "PARTIAL" not in (sweep / "report.md").read_text()


def _wait_for(path: Path, proc: subprocess.Popen[str], timeout: float = 200) -> None:
    t0 = time.time()
    while not path.exists() and proc.poll() is None and time.time() - t0 < timeout:
        time.sleep(0.05)
    assert path.exists(), proc.communicate(timeout=60)


def _short_runs(sweep: Path, runs: int) -> list[str]:
    """A sweep of ``runs`` short runs (about a second each) under the basic launcher."""
    return ["-m", f"seed=0..{runs - 1}", "arena=map1", "algorithm=mopso",
            "budget.evaluations=1000", "planner.max_steps=3", "output.recording=false",
            "hydra/launcher=basic", f"hydra.sweep.dir={sweep}"]


def test_a_second_sweep_into_a_running_sweeps_folder_is_one_line(tmp_path):
    sweep = tmp_path / "sweep"
    args = _short_runs(sweep, 16)  # long enough to outlast the second command's start
    first = _start(args, tmp_path)
    try:
        _wait_for(sweep / "sweep.json", first)
        plan = (sweep / "sweep.json").read_bytes()
        second = _run(*args, cwd=tmp_path)
        line = _one_error_line(second, f"hydra.sweep.dir={sweep}: another sweep is running "
                                       f"into it (pid {first.pid} on ")
        assert "wait for it to end, or choose another folder" in line
        assert (sweep / "sweep.json").read_bytes() == plan  # the first sweep's plan is kept
    finally:
        out, err = first.communicate(timeout=300)
    assert first.returncode == 0, err[-3000:]
    assert out.count("[") >= 16 and "[17/16]" not in out  # counted once, by one sweep
    assert not (sweep / ".sweep.lock").exists()


def test_a_killed_sweep_leaves_no_lock_and_resumes(tmp_path):
    sweep = tmp_path / "sweep"
    args = _short_runs(sweep, 4)
    first = _start(args, tmp_path)
    _wait_for(sweep / ".sweep.lock", first)
    os.killpg(first.pid, signal.SIGKILL)
    first.communicate(timeout=60)
    again = _run(*args, cwd=tmp_path)
    assert again.returncode == 0, again.stderr[-3000:]
    assert len(list(sweep.glob("*/summary.json"))) == 4


def _procs() -> dict[int, tuple[int, str, str]]:
    """pid -> (parent pid, state, command line) of every process, from /proc."""
    out = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            state, ppid = stat.read_text().rsplit(")", 1)[1].split()[:2]
            cmd = (stat.parent / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except (OSError, ValueError, IndexError):
            continue
        out[int(stat.parent.name)] = (int(ppid), state, cmd)
    return out


def _worker_pids(parent: int) -> list[int]:
    """The joblib (loky) worker processes under the sweep's process ``parent``."""
    procs = _procs()

    def under(pid: int) -> bool:
        while pid in procs and pid > 1:
            pid = procs[pid][0]
            if pid == parent:
                return True
        return False

    return [pid for pid, (_, state, cmd) in procs.items()
            if state != "Z" and under(pid) and "LokyProcess" in cmd]


def _alive(pids: list[int]) -> list[int]:
    procs = _procs()
    return [p for p in pids if p in procs and procs[p][1] != "Z"]


def _ended_like_ctrl_c(proc: subprocess.Popen[str], sweep: Path, head: str, code: int) -> str:
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == code, err[-3000:]
    assert "Traceback" not in err + out, err[-3000:]
    last = err.strip().splitlines()[-1]
    m = re.match(rf"{re.escape(head)}[^:]*: (\d+) of 8 runs complete in (.+?)"
                 r"(; partial report .*)?; finish the sweep with: (.*)$", last)
    assert m, last
    assert int(m.group(1)) == len(list(sweep.glob("*/summary.json")))
    return m.group(4)


def _finish(command: str, cwd: Path, sweep: Path) -> None:
    cmd = command.split()
    res = subprocess.run([sys.executable, *cmd[1:]], cwd=cwd, env=_env(), capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert len(list(sweep.glob("*/summary.json"))) == 8


JOBLIB_SWEEP = ["-m", "seed=0..7", "arena=map1", "algorithm=mopso", "budget.evaluations=2000",
                "planner.max_steps=6", "output.recording=false", "hydra/launcher=joblib"]


def _workers_once(proc: subprocess.Popen[str], ready: Callable[[], bool]) -> list[int]:
    """The sweep's joblib workers, once ``ready()`` holds and a worker is seen (200 s at most)."""
    t0 = time.time()
    while time.time() - t0 < 200 and proc.poll() is None:
        if ready() and _worker_pids(proc.pid):
            break
        time.sleep(0.05)
    workers = _worker_pids(proc.pid)
    assert workers, "no joblib worker seen"
    return workers


def _assert_gone(workers: list[int]) -> None:
    deadline = time.time() + 10
    while time.time() < deadline and _alive(workers):
        time.sleep(0.1)
    assert not _alive(workers), f"workers outlived the sweep: {_alive(workers)}"


@pytest.mark.slow
def test_sigterm_ends_the_sweep_and_its_workers_in_one_line(tmp_path):
    sweep = tmp_path / "sweep"
    proc = _start([*JOBLIB_SWEEP, f"hydra.sweep.dir={sweep}"], tmp_path)
    workers = _workers_once(proc, lambda: bool(list(sweep.glob("*/summary.json"))))
    os.kill(proc.pid, signal.SIGTERM)  # the main process only, as a scheduler does
    command = _ended_like_ctrl_c(proc, sweep, "terminated by SIGTERM", 143)
    _assert_gone(workers)
    _finish(command, tmp_path, sweep)


@pytest.mark.slow
def test_a_killed_worker_ends_the_sweep_in_one_line_with_the_finishing_command(tmp_path):
    sweep = tmp_path / "sweep"
    proc = _start([*JOBLIB_SWEEP, f"hydra.sweep.dir={sweep}"], tmp_path)

    def a_run_in_flight() -> bool:
        progress = sweep / ".progress"
        return progress.is_dir() and any(p.name.endswith("-running") and any(p.iterdir())
                                         for p in progress.iterdir())

    workers = _workers_once(proc, a_run_in_flight)
    os.kill(workers[0], signal.SIGKILL)
    command = _ended_like_ctrl_c(proc, sweep, "error: a worker process died", 1)
    _assert_gone(workers)
    _finish(command, tmp_path, sweep)


def _tmpfs(path: Path, size: str) -> None:
    path.mkdir()
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                         capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a small file system here ({res.stderr.strip()})")


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a small tmpfs needs root")
def test_a_full_disk_ends_the_sweep_in_one_line_and_keeps_the_complete_runs(tmp_path):
    small = tmp_path / "small"
    _tmpfs(small, "1m")
    try:
        sweep = small / "sweep"
        args = ["-m", "seed=0..7", "arena=map1", "algorithm=mopso", "budget.evaluations=300",
                "algorithm.pop_size=20", "planner.max_steps=3", "hydra/launcher=basic",
                f"hydra.sweep.dir={sweep}"]  # with recordings: about 230 kB a run
        res = _run(*args, cwd=tmp_path)
        assert res.returncode == 1, res.stderr[-3000:]
        assert "Traceback" not in res.stderr + res.stdout
        last = res.stderr.strip().splitlines()[-1]
        m = re.match(r"error: no space left on the device( writing \S+)?: (\d+) of 8 runs complete "
                     rf"in {re.escape(str(sweep))}; report not written .*; finish the sweep "
                     r"with: (.*)$", last)
        assert m, last
        complete = int(m.group(2))
        assert 1 <= complete < 8
        assert len(res.stderr.strip().splitlines()) == 1, res.stderr
        for summary in sweep.glob("*/summary.json"):  # what is there is whole
            assert complete_summary(summary.parent, json.loads(summary.read_text())[
                "config_hash"], recording=True) is not None
        assert not (sweep / "report.md").exists()  # no half report that looks complete
        assert not list(sweep.glob("*.tmp")) and not list(sweep.glob(".report-*"))
    finally:
        subprocess.run(["umount", str(small)], check=False)


# ----------------------------------------------------------------------- bad input: one line


def test_geodesic_grid_that_cannot_fit_is_refused(tmp_path):
    out = tmp_path / "out"
    res = _run("planner.distance=geodesic", "planner.geodesic_cell_m=1e-5",
               f"hydra.run.dir={out}", cwd=tmp_path)
    line = _one_error_line(res, "planner.geodesic_cell_m=1e-05: the geodesic grid of arena map1")
    assert "2.4e+12 cells" in line and "planner.geodesic_max_cells=4000000" in line
    assert not out.exists()


def test_huge_arena_geodesic_grid_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    res = _in_process("planner.distance=geodesic", "arena.bounds=[0,0,1e7,12]",
                      f"hydra.run.dir={out}", capsys=capsys)
    _one_error_line(res, "planner.geodesic_cell_m=0.1: the geodesic grid of arena map1 "
                         "(1e+07 m x 12 m) would have 1.21e+10 cells")
    assert not out.exists()


ENCLOSED = """name: encl
bounds: [0, 0, 20, 12]
start: [2, 2, 0]
goal: [15, 8]
obstacles:
  - [[13, 6], [17, 6], [17, 6.3], [13, 6.3]]
  - [[13, 9.7], [17, 9.7], [17, 10], [13, 10]]
  - [[13, 6.3], [13.3, 6.3], [13.3, 9.7], [13, 9.7]]
  - [[16.7, 6.3], [17, 6.3], [17, 9.7], [16.7, 9.7]]
"""
NEAR_WALL = "name: wall\nbounds: [0, 0, 20, 12]\nstart: [2, 2, 0]\ngoal: [19.9, 6]\n"


@pytest.mark.parametrize("distance", ["euclidean", "geodesic"])
@pytest.mark.parametrize("name, text, why", [
    ("encl", ENCLOSED, "connects to the start"),
    ("wall", NEAR_WALL, "has room for the box"),
])
def test_unreachable_goal_is_refused_before_any_run(tmp_path, distance, name, text, why,
                                                    capsys):
    path = _arena_file(tmp_path / "conf", name, text)
    out = tmp_path / "out"
    res = _in_process(f"hydra.searchpath=[file://{tmp_path / 'conf'}]", f"arena={name}",
                      f"planner.distance={distance}", f"hydra.run.dir={out}", capsys=capsys)
    line = _one_error_line(res, "arena.goal=")
    assert f"arena {name} cannot be solved from start=[2.0, 2.0, 0.0]" in line
    assert why in line and line.endswith(f"({path})")
    assert not out.exists()


def test_the_reachability_check_is_never_wrong_on_reachable_goals():
    # the paper's arenas and a gap exactly as wide as the disc plus a hair: all reachable
    for name in ("map1", "map2"):
        assert goal_unreachable_reason(load_arena(name), ModelParams()) is None
    from boxpush import arena_from_mapping

    r = 0.45  # half the box's width plus min_clearance_m
    gap = 2 * r + 0.01
    wall = {"bounds": [0, 0, 20, 12], "start": [2, 6, 0], "goal": [18, 6],
            "obstacles": [[[10, 0], [10.5, 0], [10.5, 6 - gap / 2], [10, 6 - gap / 2]],
                          [[10, 6 + gap / 2], [10.5, 6 + gap / 2], [10.5, 12], [10, 12]]]}
    assert goal_unreachable_reason(arena_from_mapping(wall), ModelParams()) is None
    closed = dict(wall, obstacles=[[[10, 0], [10.5, 0], [10.5, 12], [10, 12]]])
    assert "connects" in goal_unreachable_reason(arena_from_mapping(closed), ModelParams())


def test_the_reachability_answer_is_shared_by_jobs_of_one_geometry_only(monkeypatch):
    # a sweep checks every job: one geometry is computed once, and any change of the
    # geometry, the box or epsilon is computed again (never an answer from another arena)
    from boxpush import arena_from_mapping, feasibility
    from boxpush.arena import ArenaError

    calls = []
    real = feasibility.goal_unreachable_reason
    monkeypatch.setattr(feasibility, "goal_unreachable_reason",
                        lambda a, m: calls.append(a.goal) or real(a, m))
    monkeypatch.setattr(feasibility, "_REASONS", {})
    wall = {"bounds": [0, 0, 20, 12], "start": [2, 6, 0], "goal": [18, 6],
            "obstacles": [[[10, 0], [10.5, 0], [10.5, 5], [10, 5]],
                          [[10, 7], [10.5, 7], [10.5, 12], [10, 12]]]}
    for _ in range(3):
        feasibility.check_goal_reachable(arena_from_mapping(wall), ModelParams())
    assert len(calls) == 1
    closed = dict(wall, obstacles=[[[10, 0], [10.5, 0], [10.5, 12], [10, 12]]])
    with pytest.raises(ArenaError):
        feasibility.check_goal_reachable(arena_from_mapping(closed), ModelParams())
    near_wall = dict(wall, goal=[19.9, 6])
    with pytest.raises(ArenaError):
        feasibility.check_goal_reachable(arena_from_mapping(near_wall), ModelParams())
    wide = ModelParams(min_clearance_m=1.2)  # the disc (radius 1.6 m) no longer passes the 2 m gap
    with pytest.raises(ArenaError):
        feasibility.check_goal_reachable(arena_from_mapping(wall), wide)
    assert len(calls) == 4


@pytest.mark.parametrize("make, why", [
    (lambda t: Path("/proc/boxpush-test/x"), "cannot be created"),
    (lambda t: (t / "file").write_text("x") and t / "file" / "sub", "cannot be created "
                                                                    "(Not a directory)"),
])
def test_output_dir_that_cannot_be_made_is_named(tmp_path, make, why, capsys):
    path = make(tmp_path)
    res = _run("-m", "seed=0", f"hydra.sweep.dir={path}", cwd=tmp_path)
    line = _one_error_line(res, f"hydra.sweep.dir={path}: ")
    assert why in line
    res = _in_process(f"hydra.run.dir={path}", capsys=capsys)
    _one_error_line(res, f"hydra.run.dir={path}: ")


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder")
def test_read_only_output_dir_is_named(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    res = _in_process("-m", "seed=0", f"hydra.sweep.dir={ro / 'x'}", capsys=capsys)
    _one_error_line(res, f"hydra.sweep.dir={ro / 'x'}: cannot be created (Permission denied)")


@pytest.mark.parametrize("text, start, rule", [
    ("name: bad\nbounds: [0, 0, 20, 12]\nstart: [2, 2, 0]\ngoal: [15, 6]\ncolour: red\n",
     "arena.colour='red': ", "unknown key (allowed: bounds, description"),
    ("- [0, 0, 20, 12]\n- [2, 2, 0]\n", "arena=bad: ", "holds a list, not a mapping"),
    ("", "arena=bad: ", "the arena file is empty"),
    ("# nothing but a comment\n", "arena=bad: ", "the arena file is empty"),
    ("name: bad\nbounds: [0, 0, 20, 12]\nstart: [2, 2, 0]\ngoal: [15, 6]\nobstacles:\n"
     "  - [[5, 5], [6, .nan], [5, 7]]\n", "arena.obstacles[0]=[[5, 5], [6, nan], [5, 7]]: ",
     "vertex 1 [6.0, nan] is not finite"),
    ("name: bad\nbounds: [0, 0, 20, .inf]\nstart: [2, 2, 0]\ngoal: [15, 6]\n",
     "arena.bounds=[0, 0, 20, inf]: ", "not finite: inf"),
    ("bounds: [0, 0, 20, 12]\nstart: [2, 2, 0]\ngoal: [15, 6]\n", "arena.name=None: ",
     "must equal the file's name 'bad'"),
    ("name: bad\nbounds: [0, 0, 20, 12\n", "arena=bad: ", "not valid YAML"),
])
def test_bad_arena_files_name_the_file_and_the_key(tmp_path, text, start, rule, capsys):
    path = _arena_file(tmp_path / "conf", "bad", text)
    out = tmp_path / "out"
    args = (f"hydra.searchpath=[file://{tmp_path / 'conf'}]", "arena=bad", f"hydra.run.dir={out}")
    # the real command once (the unknown-key case), the same code path in process otherwise
    res = (_run(*args, cwd=tmp_path) if "colour" in text else _in_process(*args, capsys=capsys))
    line = _one_error_line(res, start)
    assert rule in line and line.endswith(f"({path})"), line
    assert not out.exists()


@pytest.mark.parametrize("algorithm", ["mopso", "nsga2"])
def test_extreme_legal_values_print_no_numpy_warning(tmp_path, algorithm):
    res = _run("model.d_max_m=1e6", "model.k_penalty=1e9", "model.f_trans_max_n=1e9",
               f"algorithm={algorithm}", *TINY, f"hydra.run.dir={tmp_path / 'out'}",
               cwd=tmp_path, warnings="error::RuntimeWarning")
    assert res.returncode == 0, res.stderr[-3000:]
    assert "Warning" not in res.stderr and "Traceback" not in res.stderr
    assert (tmp_path / "out" / "summary.json").is_file()


def test_values_that_would_overflow_are_refused(tmp_path, capsys):
    res = _in_process("model.k_energy=1e300", f"hydra.run.dir={tmp_path / 'out'}", capsys=capsys)
    _one_error_line(res, "model.k_energy=1e+300: must be at most 1e+09 in magnitude")


def test_a_long_step_logs_its_progress(caplog):
    import logging

    from pymoo.algorithms.moo.nsga2 import NSGA2

    from boxpush import planner

    arena = load_arena("map1")
    with caplog.at_level(logging.INFO, logger="boxpush.planner"):
        old = planner.PROGRESS_EVERY_S
        planner.PROGRESS_EVERY_S = 0.0  # every iteration counts as long here
        try:
            planner.plan(arena, NSGA2(pop_size=20), 0, PlanSettings(evaluations=60, max_steps=1))
        finally:
            planner.PROGRESS_EVERY_S = old
    lines = [r.getMessage() for r in caplog.records if "evaluations after" in r.getMessage()]
    assert lines and lines[0].startswith("step 1: ") and " of 60 evaluations" in lines[0]


def test_stuck_message_counts_steps_from_one(monkeypatch):
    from pymoo.algorithms.moo.nsga2 import NSGA2

    from boxpush import planner

    real = planner.minimize
    calls = {"n": 0}

    def fake(problem, algorithm, *args, **kwargs):
        calls["n"] += 1
        res = real(problem, algorithm, *args, **kwargs)
        if calls["n"] == 2:  # the second step finds nothing
            res.F = res.X = None
        return res

    monkeypatch.setattr(planner, "minimize", fake)
    traj = planner.plan(load_arena("map1"), NSGA2(pop_size=20), 0,
                        PlanSettings(evaluations=40, max_steps=5))
    assert traj.status == "stuck" and len(traj.steps) == 1
    assert traj.message.startswith("step 2: the optimiser found no collision-free move")


# ------------------------------------------------------------------- arena files from anywhere


HALL = "name: hall3\nbounds: [0, 0, 20, 12]\nstart: [2, 2, 0]\ngoal: [6, 3]\n"


@pytest.mark.parametrize("how", ["searchpath", "env_root", "env_arena_dir"])
def test_arenas_from_anywhere(tmp_path, how):
    conf = tmp_path / "mine"
    _arena_file(conf, "hall3", HALL)
    out = tmp_path / "out"
    args, env = ["arena=hall3", *TINY, f"hydra.run.dir={out}"], _env()
    if how == "searchpath":
        args.append(f"hydra.searchpath=[file://{conf}]")
    else:
        env["BOXPUSH_ARENA_DIR"] = str(conf if how == "env_root" else conf / "arena")
    res = _run(*args, cwd=tmp_path, env=env)
    assert res.returncode == 0, res.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["arena"] == "hall3" and summary["arena_geometry"]["goal"] == [6.0, 3.0]
    if how != "searchpath":  # boxpush.load_arena honours the variable the same way
        code = ("import boxpush; a = boxpush.load_arena('hall3'); print(a.source)")
        res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, timeout=60)
        assert res.stdout.strip() == str(conf / "arena" / "hall3.yaml"), res.stderr


def test_a_malformed_arena_dir_variable_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("BOXPUSH_ARENA_DIR", str(tmp_path))
    res = _in_process("arena=hall3", f"hydra.run.dir={tmp_path / 'out'}", capsys=capsys)
    _one_error_line(res, f"BOXPUSH_ARENA_DIR={tmp_path}: must be a folder named arena")


# ---------------------------------------------------------------------- errors are values


def test_errors_carry_their_parts():
    err = InputError("planner.geodesic_cell_m", 1e-5, "must be larger", "here.yaml")
    assert (err.key, err.value, err.rule, err.source) == ("planner.geodesic_cell_m", 1e-5,
                                                          "must be larger", "here.yaml")
    assert str(err) == "planner.geodesic_cell_m=1e-05: must be larger (here.yaml)"
    import pickle

    back = pickle.loads(pickle.dumps(err))
    assert (back.key, back.value, back.rule, back.source) == (err.key, err.value, err.rule,
                                                              err.source)
    with pytest.raises(InputError) as info:
        ModelParams(mass_kg=-1.0)
    assert (info.value.key, info.value.value, info.value.rule) == ("mass_kg", -1.0,
                                                                   "must be > 0")


@pytest.mark.parametrize("text", ["/tmp/a b,c", "back\\slash", "end\\", "it's", "q\\'x",
                                  "/plain/path-1.2", "${x}", "/tmp/rü", "ärena_ü",
                                  "/tmp/sw'ü"])
def test_quoted_output_dir_reads_back_as_typed(text):
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_override("k=" + quote_value(text))
    assert parsed.value() == text


def test_an_unwritable_lattice_cache_is_one_warning_line_and_the_run_completes(tmp_path):
    (tmp_path / "file").write_text("x")
    folder = tmp_path / "file" / "sub"
    res = _run("arena=utrap", "planner.distance=lattice", f"planner.lattice_cache_dir={folder}",
               "budget.evaluations=500", "planner.max_steps=2", f"hydra.run.dir={tmp_path / 'r'}",
               cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    out = res.stdout + res.stderr
    lines = [line for line in out.splitlines() if "lattice cache not written" in line]
    assert len(lines) == 1 and f"in {folder} (Not a directory)" in lines[0]
    assert "[WARNING]" in lines[0] and "Traceback" not in out and "UserWarning" not in out
    assert (tmp_path / "r" / "summary.json").is_file()


# ----------------------------------------------------------------- issue 18: values, report


@pytest.mark.parametrize(("override", "key"), [
    ("algorithm.w=nan", "algorithm.w"),
    ("algorithm.grid_fitness_x=inf", "algorithm.grid_fitness_x"),
    ("algorithm.pm_eta=-inf", "algorithm.pm_eta"),
])
def test_non_finite_algorithm_options_are_refused_before_any_run(tmp_path, override, key,
                                                                 capsys):
    res = _in_process(override, f"hydra.run.dir={tmp_path / 'run'}", *TINY, capsys=capsys)
    line = _one_error_line(res, f"{key}=")
    assert "finite" in line
    assert not (tmp_path / "run").exists()


def test_non_finite_operator_options_are_refused(tmp_path, capsys):
    res = _in_process("algorithm=nsga2", "algorithm.crossover.eta=inf",
                      f"hydra.run.dir={tmp_path / 'run'}", *TINY, capsys=capsys)
    assert "finite" in _one_error_line(res, "algorithm.crossover.eta=")


@pytest.mark.parametrize("seed", ["99999999999999999999", "9223372036854775808"])
def test_seeds_beyond_what_numpy_and_the_report_take_are_refused(tmp_path, seed, capsys):
    res = _in_process(f"seed={seed}", f"hydra.run.dir={tmp_path / 'run'}", *TINY,
                      capsys=capsys)
    assert "2^63" in _one_error_line(res, f"seed={seed}")


def test_the_largest_seed_runs_and_reports(tmp_path):
    sweep = tmp_path / "sweep"
    res = _run("-m", "seed=9223372036854775807", "arena=map1", "algorithm=mopso",
               f"hydra.sweep.dir={sweep}", *TINY, cwd=ROOT)
    assert res.returncode == 0, res.stderr[-2000:]
    assert (sweep / "report.md").is_file() and "Traceback" not in res.stderr


def _report(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "experiments", "report", *args], cwd=ROOT,
                          env=_env(), capture_output=True, text=True, timeout=300)


def test_report_of_a_read_only_folder_is_one_line_and_out_writes_elsewhere(tmp_path):
    import shutil

    sweep = tmp_path / "sweep"
    shutil.copytree(ROOT / "results" / "reference", sweep,
                    ignore=shutil.ignore_patterns("*.png", "*.md", "*.csv"))
    before = sorted(p.relative_to(sweep) for p in sweep.rglob("*"))
    ro = _read_only(sweep)
    try:
        res = _report(str(sweep))
        assert res.returncode == 2, res.stderr[-2000:]
        line = res.stderr.strip().splitlines()[-1]
        assert line.startswith("error: ") and "--out" in line and "Traceback" not in res.stderr
        assert sorted(p.relative_to(sweep) for p in sweep.rglob("*")) == before
        out = tmp_path / "elsewhere"
        res = _report(str(sweep), "--out", str(out))
        assert res.returncode == 0, res.stderr[-2000:]
        assert (out / "report.md").is_file() and (out / "table3.csv").is_file()
        assert sorted(p.relative_to(sweep) for p in sweep.rglob("*")) == before
    finally:
        ro.undo()


def test_report_into_a_run_folder_is_refused_and_the_run_kept(tmp_path):
    """--out naming one of the sweep's runs (or a sweep folder that is a run's): the
    report's steps.csv (Tables I and II) would replace the run's, which a resume would then
    take for incomplete and redo."""
    import shutil

    sweep = tmp_path / "sweep"
    shutil.copytree(ROOT / "results" / "reference", sweep,
                    ignore=shutil.ignore_patterns("*.png", "*.md", "*.csv"))
    run = next(p.parent for p in sorted(sweep.glob("*/summary.json")))
    shutil.copy(ROOT / "results" / "reference" / run.name / "steps.csv", run / "steps.csv")
    before = {p: p.read_bytes() for p in run.rglob("*") if p.is_file()}
    res = _report(str(sweep), "--out", str(run))
    assert res.returncode == 2, res.stderr[-2000:]
    assert res.stderr.strip().splitlines() == [
        f"error: {run}: is a run's folder (it holds summary.json); the report would replace "
        "its steps.csv: write it elsewhere with --out DIR"]
    assert {p: p.read_bytes() for p in run.rglob("*") if p.is_file()} == before
    # a sweep of runs inside a run's folder (hydra.sweep.dir=<a run>): its report is refused
    shutil.copytree(sweep / next(p.name for p in sweep.iterdir() if p != run and p.is_dir()),
                    run / "inner")
    res = _report(str(run))
    assert res.returncode == 2 and "is a run's folder" in res.stderr, res.stderr[-2000:]
    assert {p: p.read_bytes() for p in run.rglob("*") if p.is_file() and
            "inner" not in p.parts} == before


class _ReadOnly:
    def __init__(self, root: Path, mount: bool) -> None:
        self.root, self.mount = root, mount

    def undo(self) -> None:
        if self.mount:
            subprocess.run(["umount", str(self.root)], check=False)
        else:
            for p in [self.root, *self.root.rglob("*")]:
                p.chmod(0o755 if p.is_dir() else 0o644)


def _read_only(root: Path) -> _ReadOnly:
    """Make a folder read-only, for root too (a read-only bind mount), else by its modes."""
    if os.geteuid() == 0:
        ok = subprocess.run(["mount", "--bind", str(root), str(root)],
                            capture_output=True).returncode == 0 and subprocess.run(
            ["mount", "-o", "remount,bind,ro", str(root)], capture_output=True).returncode == 0
        if ok:
            return _ReadOnly(root, True)
        pytest.skip("root cannot make a read-only folder here (no bind mount)")
    for p in [*root.rglob("*"), root]:
        p.chmod(0o555 if p.is_dir() else 0o444)
    return _ReadOnly(root, False)


# ----------------------------------------------------------------- issue 18: arena files


def _laughs(levels: int = 12) -> str:
    lines = ["name: laughs", "bounds: [0, 0, 20, 12]", "start: [2, 2, 0]", "goal: [15, 6]",
             "a0: &a0 [[5, 5], [6, 5], [5, 6]]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels)]
    return "\n".join([*lines, f"obstacles: *a{levels - 1}"]) + "\n"


def test_an_arena_file_with_aliases_is_refused_at_once(tmp_path):
    path = _arena_file(tmp_path / "conf", "laughs", _laughs())
    t0 = time.monotonic()
    res = _run("arena=laughs", f"hydra.searchpath=[file://{tmp_path / 'conf'}]",
               f"hydra.run.dir={tmp_path / 'out'}", cwd=tmp_path)
    line = _one_error_line(res, "arena=laughs: uses YAML anchors or aliases")
    assert line.endswith(f"({path})") and time.monotonic() - t0 < 60
    assert not (tmp_path / "out").exists()
    with pytest.raises(InputError, match="anchors or aliases"):
        load_arena(path)  # the Python API reads it the same way


def test_an_arena_file_over_the_size_limit_is_refused(tmp_path, monkeypatch):
    path = _arena_file(tmp_path / "conf", "big", "# " + "x" * 1_100_000 + "\n")
    with pytest.raises(InputError, match=r"1,100,003 bytes, over the limit of 1,000,000"):
        load_arena(path)
    monkeypatch.setenv("BOXPUSH_MAX_ARENA_BYTES", "2000000")  # raised: then read as usual
    with pytest.raises(InputError, match="the arena file is empty"):
        load_arena(path)
    monkeypatch.setenv("BOXPUSH_MAX_ARENA_BYTES", "lots")
    with pytest.raises(InputError, match="BOXPUSH_MAX_ARENA_BYTES=lots: must be a positive"):
        load_arena(path)


@pytest.mark.parametrize("how", ["searchpath", "env"])
def test_an_arena_file_that_shadows_a_shipped_one_is_named_with_both_paths(tmp_path, how,
                                                                            capsys):
    mine = _arena_file(tmp_path / "conf", "slalom",
                       (ROOT / "conf" / "arena" / "slalom.yaml").read_text())
    args = ["-m", "arena=map1,slalom", "seed=0", f"hydra.sweep.dir={tmp_path / 'out'}"]
    if how == "searchpath":
        res = _in_process(*args, f"hydra.searchpath=[file://{tmp_path / 'conf'}]",
                          capsys=capsys)
    else:
        res = _run(*args, cwd=tmp_path, env=_env(BOXPUSH_ARENA_DIR=str(tmp_path / "conf")))
    line = _one_error_line(res, "arena=slalom: two arena files have this name: ")
    assert str(ROOT / "conf" / "arena" / "slalom.yaml") in line and str(mine) in line
    assert not (tmp_path / "out").exists()


def test_an_arena_that_a_sweep_gets_from_its_overlay_is_checked_for_shadowing(tmp_path,
                                                                              capsys):
    # +experiment=extended sweeps its arenas from hydra.sweeper.params, not the command line
    mine = _arena_file(tmp_path / "conf", "slalom",
                       (ROOT / "conf" / "arena" / "slalom.yaml").read_text())
    res = _in_process("-m", "+experiment=extended", "seed=0",
                      f"hydra.searchpath=[file://{tmp_path / 'conf'}]",
                      f"hydra.sweep.dir={tmp_path / 'out'}", capsys=capsys)
    line = _one_error_line(res, "arena=slalom: two arena files have this name: ")
    assert str(mine) in line and not (tmp_path / "out").exists()


# ----------------------------------------------------------------- issue 18: nothing lost


def test_a_complete_run_of_another_config_is_never_replaced_unasked(tmp_path):
    out = tmp_path / "run"
    first = _run(*TINY, f"hydra.run.dir={out}", cwd=tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    results = ("summary.json", "steps.csv", "fronts.csv")
    before = {name: (out / name).read_bytes() for name in results}
    again = _run(*TINY, f"hydra.run.dir={out}", cwd=tmp_path)  # the same config: skipped
    assert again.returncode == 0 and "skipped, complete" in again.stdout + again.stderr
    other = _run(*TINY, "seed=1", "model.k_time=21", f"hydra.run.dir={out}", cwd=tmp_path)
    line = _one_error_line(other, f"hydra.run.dir={out}: holds a complete run of another "
                                  "config (differs in: ")
    assert "model.k_time, seed" in line and "--replace" in line
    assert {name: (out / name).read_bytes() for name in results} == before
    replaced = _run(*TINY, "seed=1", "model.k_time=21", f"hydra.run.dir={out}", "--replace",
                    cwd=tmp_path)
    assert replaced.returncode == 0, replaced.stderr[-2000:]
    assert json.loads((out / "summary.json").read_text())["seed"] == 1


def test_a_damaged_result_file_is_named_and_resume_runs_it_again(tmp_path):
    sweep = tmp_path / "sweep"
    args = ["-m", "seed=0,1", "arena=map1", "algorithm=nsga2", *TINY,
            f"hydra.sweep.dir={sweep}", "hydra/launcher=basic"]
    first = _run(*args, cwd=tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    runs = _run_dirs(sweep)
    damaged = sweep / runs[1] / "steps.csv"
    good = damaged.read_bytes()
    i = good.index(b".") + 1  # one digit changed: the file still parses as a CSV
    damaged.write_bytes(good[:i] + bytes([(good[i] - 47) % 10 + 48]) + good[i + 1:])
    report = _report(str(sweep))
    assert report.returncode == 0 and "Traceback" not in report.stderr
    assert f"{sweep / runs[1]}: steps.csv differ(s) from the checksum" in report.stderr
    again = _run(*args, cwd=tmp_path)
    assert again.returncode == 0, again.stderr[-2000:]
    text = again.stdout + again.stderr
    assert "resume: 1 of 2 runs are complete" in text
    assert f"steps.csv in {sweep / runs[1]} differ(s) from the checksum" in text
    assert damaged.read_bytes() == good  # the same config and seed: the same bytes again


def test_the_fast_composition_of_a_grid_equals_hydras(hydra_conf):
    # prevalidate and the resume sweeper compose a grid's jobs by copying the first job of a
    # kind and setting values: the configs must be exactly Hydra's own compositions
    from omegaconf import OmegaConf

    from experiments.config.validation import plain_config

    jobs = [["+experiment=extended", f"arena={a}", f"algorithm={g}",
             f"budget.evaluations={e}", f"planner.distance={d}", f"seed={s}"]
            for a in ("map1", "utrap") for g in ("mopso_tuned", "nsga2")
            for e in (1000, 5000) for d in ("euclidean", "lattice") for s in (0, 7)]
    jobs.append(["arena=map1", "algorithm=mopso", "algorithm.w=0.25", "seed=1"])
    jobs.append(["arena=map1", "algorithm=mopso", "algorithm.w=0.75", "seed=2"])
    with hydra_conf():
        fast = pv.Composer(lambda job: pv._compose(job, "config", job))
        for job in jobs:
            full = pv._compose(job, "config", job)
            quick = fast(job)
            assert plain_config(quick) == plain_config(full), job
            for key in ("sweep.subdir", "overrides.task", "runtime.choices"):
                assert OmegaConf.select(quick.hydra, key) == OmegaConf.select(
                    full.hydra, key), (key, job)
        assert len(fast.first) == 5  # 2 arenas x 2 algorithms, and mopso: Hydra once each
        # a value the schema refuses is left to Hydra, whose message names it
        with pytest.raises(UsageError, match="budget.evaluations"):
            fast(["+experiment=extended", "arena=map1", "algorithm=nsga2",
                  "budget.evaluations=many", "planner.distance=euclidean", "seed=0"])


def test_a_big_sweep_says_it_validates_before_its_first_run(tmp_path, capsys):
    values = ",".join(str(100 * k) for k in range(1, 25)) + ",0"  # the 25th is refused
    res = _in_process("-m", f"budget.evaluations={values}", "arena=map1", "algorithm=mopso",
                      f"hydra.sweep.dir={tmp_path / 's'}", capsys=capsys)
    _one_error_line(res, "budget.evaluations=0: must be a positive integer")
    assert res.stdout.splitlines()[0].startswith(
        "sweep of 25 jobs: validating its 25 distinct configs (about ")
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("override, key", [
    ("arena=ärena_ü", "arena"), ("hydra.sweep.dir=/tmp/sw'ü", "hydra.sweep.dir"),
    ("hydra.run.dir=/tmp/rü", "hydra.run.dir")])
def test_a_name_hydra_cannot_take_unquoted_says_how_to_quote_it(override, key, capsys):
    from hydra.core.override_parser.overrides_parser import OverridesParser

    res = _in_process(override, capsys=capsys)
    line = _one_error_line(res, f"{override}: Hydra takes non-ASCII letters and quotes only "
                                "inside a quoted value; write ")
    suggested = line.split("; write ", 1)[1].split(" (quoted for the shell")[0]
    parsed = OverridesParser.create().parse_override(suggested)
    assert (parsed.key_or_group, parsed.value()) == (key, override.partition("=")[2])


def test_a_quoted_non_ascii_run_folder_is_used_as_typed(tmp_path):
    out = tmp_path / "rü n"
    res = _run(*TINY, f"hydra.run.dir='{out}'", cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    assert (out / "summary.json").is_file()


@pytest.mark.parametrize("override, start", [
    ("planner.lattice_headings=100000", "planner.lattice_headings=100000: the lattice of "),
    ("planner.lattice_cell_m=0.001", "planner.lattice_cell_m=0.001: the lattice of ")])
def test_a_too_large_lattice_names_the_key_that_was_set(tmp_path, capsys, override, start):
    res = _in_process("planner.distance=lattice", override, f"hydra.run.dir={tmp_path / 'o'}",
                      capsys=capsys)
    assert "would have" in _one_error_line(res, start)


def test_a_sweep_never_replaces_a_complete_run_of_another_config_unasked(tmp_path):
    # the same overrides, but the config changed under them (here: an arena file edited
    # between the sweep and its re-run), so the runs in the folder are of another config
    arenas = tmp_path / "arenas"
    path = _arena_file(arenas, "box1", (ROOT / "conf" / "arena" / "map1.yaml").read_text()
                       .replace("name: map1", "name: box1"))
    sweep = tmp_path / "sweep"
    args = ["-m", "seed=0,1", "arena=box1", "algorithm=mopso", *TINY,
            f"hydra.sweep.dir={sweep}", "hydra/launcher=basic"]
    env = _env(BOXPUSH_ARENA_DIR=str(arenas / "arena"))
    first = _run(*args, cwd=tmp_path, env=env)
    assert first.returncode == 0, first.stderr[-2000:]
    before = {p: p.read_bytes() for p in sweep.rglob("*") if p.is_file()}
    path.write_text(path.read_text().replace("goal: [18.0, 10.0]", "goal: [17.0, 10.0]"))
    again = _run(*args, cwd=tmp_path, env=env)
    line = _one_error_line(again, f"hydra.sweep.dir={sweep}: 2 run folder(s) hold a complete "
                                  "run of another config (first: box1_mopso_seed0")
    assert "arena.goal" in line and "--replace" in line
    assert {p: p.read_bytes() for p in sweep.rglob("*") if p.is_file()} == before
    replaced = _run(*args, "--replace", cwd=tmp_path, env=env)
    assert replaced.returncode == 0, replaced.stderr[-2000:]
    assert json.loads((sweep / "box1_mopso_seed0_pop_size=20_evaluations=200_recording=False"
                       "_max_steps=2" / "summary.json").read_text())["config"]["arena"][
        "goal"] == [17.0, 10.0]


def test_joblibs_worker_restart_warning_is_silenced_and_others_are_not():
    import warnings

    from experiments.launch.sweepdir import quiet_worker_restarts

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        quiet_worker_restarts()
        warnings.warn("A worker stopped while some jobs were given to the executor. This can "
                      "be caused by a too short worker timeout or by a memory leak.",
                      UserWarning, stacklevel=1)
        warnings.warn("something else", UserWarning, stacklevel=1)
    assert [str(w.message) for w in seen] == ["something else"]


def _grid_arena_text(n: int, vertices: int = 4) -> str:
    """An arena of ``n`` small obstacles on a lattice (regular ``vertices``-gons), start and
    goal in free corners."""
    import math

    k = math.ceil(math.sqrt(n))
    size = 4.0 * k + 4
    lines = [f"name: many\nbounds: [0.0, 0.0, {size}, {size}]\nstart: [1.5, 1.5, 0.0]\n"
             f"goal: [{size - 1.5}, {size - 1.5}]\nobstacles:"]
    for m in range(n):
        cx, cy = 4.5 + 4.0 * (m // k), 4.5 + 4.0 * (m % k)
        pts = [[round(cx + 0.5 * math.cos(2 * math.pi * v / vertices), 9),
                round(cy + 0.5 * math.sin(2 * math.pi * v / vertices), 9)]
               for v in range(vertices)]
        lines.append(f"  - {pts}")
    return "\n".join(lines) + "\n"


def test_an_arena_with_too_many_obstacles_or_vertices_is_one_line(tmp_path, monkeypatch,
                                                                   capsys):
    many = _arena_file(tmp_path / "conf", "many", _grid_arena_text(2_001))
    with pytest.raises(InputError, match=r"^arena.obstacles=<2,001 obstacles>: more than "
                                         r"2,000 obstacles \(\$BOXPUSH_MAX_ARENA_OBSTACLES"):
        load_arena(many)
    monkeypatch.setenv("BOXPUSH_MAX_ARENA_OBSTACLES", "3000")
    assert len(load_arena(many).obstacles) == 2_001
    round_one = _arena_file(tmp_path / "conf", "round", _grid_arena_text(2, vertices=300))
    with pytest.raises(InputError, match=r"^arena.obstacles\[0\]=<300 vertices>: more than 256"):
        load_arena(round_one)
    monkeypatch.setenv("BOXPUSH_MAX_OBSTACLE_VERTICES", "400")
    assert len(load_arena(round_one).obstacles[0]) == 300


def test_the_reachability_check_of_thousands_of_obstacles_takes_seconds(tmp_path, monkeypatch):
    # 2,000 obstacles: the check once took minutes (every obstacle against the whole grid)
    from boxpush import ModelParams

    arena = load_arena(_arena_file(tmp_path / "conf", "many", _grid_arena_text(2_000)))
    assert goal_unreachable_reason(arena, ModelParams()) is None
