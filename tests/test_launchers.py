"""Cluster launchers give joblib's bytes; the sweep dir is made absolute and checked after."""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
from datetime import datetime
from pathlib import Path

import pytest
from hydra.core.override_parser.overrides_parser import OverridesParser

from experiments import runfiles as rf
from experiments.sweepdir import (
    SWEEP_JSON,
    SweepError,
    absolute_sweep_dir,
    check_sweep,
    quote_value,
    resume_command,
)

TINY = ["arena=map1", "algorithm=nsga2", "budget.evaluations=300", "algorithm.pop_size=20",
        "planner.max_steps=2", "output.recording=false"]
SEEDS = ["seed=0..1"]
RUNS = ["map1_nsga2_seed0", "map1_nsga2_seed1"]
HAVE_REPORT = importlib.util.find_spec("experiments.report") is not None
HAVE_RAY = importlib.util.find_spec("hydra_plugins.hydra_ray_launcher") is not None \
    and importlib.util.find_spec("ray") is not None


def _sweep(cwd: Path, *args: str, timeout: int = 600) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    cmd = [sys.executable, "-m", "experiments", "run", "-m", *SEEDS, *TINY, *args]
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)


def _value(override: str) -> str:
    """The value Hydra's own override parser reads from ``key=value``."""
    return OverridesParser.create().parse_overrides([override])[0].value()


@pytest.fixture(scope="module")
def joblib_sweep(tmp_path_factory) -> Path:
    """The tiny sweep under the default launcher (joblib), the reference bytes."""
    cwd = tmp_path_factory.mktemp("joblib")
    res = _sweep(cwd, "hydra.sweep.dir=sweep")
    assert res.returncode == 0, res.stderr
    return cwd / "sweep"


def _assert_same_runs(sweep: Path, reference: Path) -> None:
    assert sorted(p.name for p in sweep.iterdir() if p.is_dir() and p.name[0] != ".") == RUNS
    for run in RUNS:
        for name in (rf.STEPS, rf.FRONTS):
            assert (sweep / run / name).read_bytes() == (reference / run / name).read_bytes(), \
                f"{run}/{name}"
        assert rf.read_summary(sweep / run)["config_hash"] == rf.read_summary(
            reference / run)["config_hash"]
    if HAVE_REPORT:
        assert (sweep / "report.md").is_file() and (sweep / "table3.md").is_file()
        assert (sweep / "runs.csv").read_text().count("\n") == 1 + len(RUNS)


# ----------------------------------------------------------------------------- sweep dir


def test_relative_sweep_dir_becomes_absolute(tmp_path):
    args, path = absolute_sweep_dir(["-m", "seed=range(0,2)", "hydra.sweep.dir=out/s1"],
                                    cwd=tmp_path)
    assert path == tmp_path / "out" / "s1"
    assert args[:2] == ["-m", "seed=range(0,2)"] and len(args) == 3
    assert _value(args[2]) == str(tmp_path / "out" / "s1")


def test_default_sweep_dir_is_resolved_once(tmp_path):
    before = datetime.now().replace(microsecond=0)
    args, path = absolute_sweep_dir(["-m", "seed=range(0,2)", "arena=map2"], cwd=tmp_path)
    after = datetime.now()
    assert args[:3] == ["-m", "seed=range(0,2)", "arena=map2"]
    assert _value(args[-1]) == str(path) and "${" not in args[-1]
    assert path.parent == tmp_path / "results" / "sweeps"  # conf/config.yaml's default
    stamp = datetime.strptime(path.name, "%Y-%m-%d_%H-%M-%S")
    assert before <= stamp <= after


def test_absolute_dir_kept_and_duplicates_dropped(tmp_path):
    target = tmp_path / "abs" / "d"
    args, path = absolute_sweep_dir(["hydra.sweep.dir=first", "-m", f"++hydra.sweep.dir={target}",
                                     "seed=1"], cwd="/elsewhere")
    assert path == target
    assert args == ["-m", f"hydra.sweep.dir={target}", "seed=1"]


def test_interpolation_and_dots_resolved_here(tmp_path):
    args, path = absolute_sweep_dir(["hydra.sweep.dir=a/../b/${now:%Y}"], cwd=tmp_path)
    assert path == tmp_path / "b" / str(datetime.now().year)


@pytest.mark.parametrize("name", ["with space", "it's", "a,b", "x=y", "back\\slash", "end\\",
                                  "q\\'x"])
def test_awkward_paths_are_quoted_for_hydra(tmp_path, name):
    target = tmp_path / name
    override = f"hydra.sweep.dir={quote_value(str(target))}"
    assert _value(override) == str(target)
    args, path = absolute_sweep_dir([override], cwd="/")
    assert path == target and _value(args[0]) == str(target)


def test_resume_sweeper_added_unless_one_is_chosen():
    from experiments.sweepdir import with_resume_sweeper

    assert with_resume_sweeper(["-m", "seed=1"]) == ["-m", "seed=1", "hydra/sweeper=resume"]
    assert with_resume_sweeper(["-m", "hydra/sweeper=basic"]) == ["-m", "hydra/sweeper=basic"]


def test_resume_command_names_the_sweep_dir(tmp_path):
    cmd = resume_command(["-m", "seed=0..9", "hydra.sweep.dir=rel", "hydra/launcher=slurm"],
                         tmp_path / "s")
    assert cmd == (f"python -m experiments run -m seed=0..9 hydra/launcher=slurm "
                   f"hydra.sweep.dir={tmp_path / 's'}")


def test_missing_launcher_plugin_is_one_line(monkeypatch):
    from boxpush.errors import InputError
    from experiments import sweepdir

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "hydra_plugins.hydra_ray_launcher"
                        else real(name, *a))
    with pytest.raises(InputError) as info:
        sweepdir.check_launcher("hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher",
                                "ray")
    assert (info.value.key, str(info.value.value)) == ("hydra/launcher", "ray")
    assert str(info.value) == ('hydra/launcher=ray: needs hydra-ray-launcher, not installed '
                               '(pip install -e ".[ray]")')
    sweepdir.check_launcher("hydra_plugins.hydra_joblib_launcher.joblib_launcher."
                            "JoblibLauncher", "joblib")  # not an extra: never checked here


@pytest.mark.skipif(HAVE_RAY, reason="ray is installed here")
def test_ray_preset_without_ray_exits_2_and_writes_nothing(tmp_path):
    res = _sweep(tmp_path, "hydra/launcher=ray", "hydra.sweep.dir=sweep")
    assert res.returncode == 2
    assert res.stderr.strip() == ('error: hydra/launcher=ray: needs hydra-ray-launcher, not '
                                  'installed (pip install -e ".[ray]")')
    assert not list(tmp_path.iterdir())


# ----------------------------------------------------------------------------- sweep check


def _fake_run(run_dir: Path, *, complete: bool = True) -> None:
    run_dir.mkdir(parents=True)
    (run_dir / rf.STEPS).write_text("step\n")
    (run_dir / rf.FRONTS).write_text("step\n")
    if complete:
        (run_dir / rf.SUMMARY).write_text(json.dumps({k: 0 for k in rf.SUMMARY_KEYS}))


def test_check_counts_complete_runs(tmp_path):
    _fake_run(tmp_path / "a")
    _fake_run(tmp_path / "b")
    _fake_run(tmp_path / "c", complete=False)             # killed before summary.json
    (tmp_path / ".submitit").mkdir()                       # not a run
    assert check_sweep(tmp_path, 2).ok
    check = check_sweep(tmp_path, 3, command="python -m experiments run -m x")
    assert not check.ok and (check.expected, check.found) == (3, 2)
    err = check.error()
    assert isinstance(err, SweepError) and err.n_missing == 1 and err.expected == 3
    assert str(err) == (f"hydra.sweep.dir={tmp_path}: 1 of 3 runs missing; re-run to redo "
                        "them: python -m experiments run -m x")


def test_check_all_missing_is_an_error(tmp_path):
    check = check_sweep(tmp_path / "nothing", 4)
    assert not check.ok and check.found == 0
    line = str(check.error())
    assert "\n" not in line and line.startswith(
        f"hydra.sweep.dir={tmp_path / 'nothing'}: none of the 4 runs is there")


def test_check_reads_sweep_json_names(tmp_path):
    _fake_run(tmp_path / "r0")
    _fake_run(tmp_path / "other")                          # an extra run does not count
    (tmp_path / SWEEP_JSON).write_text(json.dumps({
        "command": "python -m experiments run -m seed=0..2 hydra.sweep.dir=D",
        "jobs": [{"name": f"r{i}", "overrides": [f"seed={i}"]} for i in range(3)]}))
    check = check_sweep(tmp_path, 99)                      # sweep.json wins over the count
    assert (check.expected, check.found, check.missing) == (3, 1, ("r1", "r2"))
    assert str(check.error()).endswith(
        "2 of 3 runs missing (r1, r2); re-run to redo them: python -m experiments run -m "
        "seed=0..2 hydra.sweep.dir=D")


def test_runs_written_elsewhere_fail_the_sweep(tmp_path):
    # an absolute subdir sends every run out of the sweep dir, as a worker in another
    # folder did with a relative sweep dir: the command must not exit 0
    res = _sweep(tmp_path, "hydra/launcher=basic", "hydra.sweep.dir=sweep",
                 f"hydra.sweep.subdir={tmp_path}/elsewhere/${{seed}}", "planner.max_steps=1")
    assert res.returncode == 1, res.stderr
    assert "Traceback" not in res.stderr
    ours = [ln for ln in res.stderr.splitlines() if ln.startswith("error: hydra.sweep.dir=")]
    assert ours == [ln for ln in ours if "none of the 2 runs is there" in ln] and len(ours) == 1
    assert f"hydra.sweep.dir={tmp_path / 'sweep'}" in ours[0]
    assert sorted(p.name for p in (tmp_path / "elsewhere").iterdir()) == ["0", "1"]


# ----------------------------------------------------------------------------- launchers


def test_capped_launcher_never_exceeds_its_cap():
    from hydra_plugins.boxpush_plugins.capped_local import CappedLocalLauncher

    running, peak, lock = [0], [0], threading.Lock()

    class Inner:  # stands in for submitit's LocalLauncher: one job per launch() call
        def launch(self, jobs, idx):
            with lock:
                running[0] += 1
                peak[0] = max(peak[0], running[0])
            time.sleep(0.05)
            with lock:
                running[0] -= 1
            return [(idx, list(jobs[0]))]

    launcher = CappedLocalLauncher(max_parallel=3)
    launcher.inner = Inner()
    jobs = [[f"seed={i}"] for i in range(10)]
    out = launcher.launch(jobs, initial_job_idx=5)
    assert out == [(5 + i, [f"seed={i}"]) for i in range(10)]  # every job once, in order
    assert peak[0] == 3


@pytest.mark.parametrize("bad", [0, -1, True, 1.5])
def test_capped_launcher_rejects_a_bad_cap(bad):
    from boxpush.errors import InputError
    from hydra_plugins.boxpush_plugins.capped_local import CappedLocalLauncher

    with pytest.raises(InputError) as info:
        CappedLocalLauncher(max_parallel=bad)
    assert info.value.key == "hydra.launcher.max_parallel" and info.value.value == bad


def test_local_submitit_matches_joblib(tmp_path, joblib_sweep):
    res = _sweep(tmp_path, "hydra/launcher=local_submitit", "hydra.sweep.dir=sweep")
    assert res.returncode == 0, res.stderr
    sweep = tmp_path / "sweep"
    _assert_same_runs(sweep, joblib_sweep)
    assert len([p for p in (sweep / ".submitit").iterdir() if p.name != "%j"]) == 2
    assert "submitit local: 2 jobs, at most 2 at once" in res.stdout + res.stderr
    assert f"dir: {sweep}\n" in (sweep / "multirun.yaml").read_text()  # absolute, literal


@pytest.mark.slow
def test_local_submitit_resumes(tmp_path, joblib_sweep):
    res = _sweep(tmp_path, "hydra/launcher=local_submitit", "hydra.sweep.dir=sweep")
    assert res.returncode == 0, res.stderr
    sweep = tmp_path / "sweep"
    # a run that died before summary.json is redone, the complete one is skipped
    stamp = (sweep / RUNS[0] / rf.SUMMARY).stat().st_mtime_ns
    jobs = {p.name for p in (sweep / ".submitit").iterdir()}
    (sweep / RUNS[1] / rf.SUMMARY).unlink()
    res = _sweep(tmp_path, "hydra/launcher=local_submitit", "hydra.sweep.dir=sweep")
    assert res.returncode == 0, res.stderr
    assert (sweep / RUNS[0] / rf.SUMMARY).stat().st_mtime_ns == stamp
    _assert_same_runs(sweep, joblib_sweep)
    # only the missing run was sent: one new submitit job, none for the complete run
    assert len({p.name for p in (sweep / ".submitit").iterdir()} - jobs) == 1
    assert "resume: 1 of 2 runs are complete" in res.stdout + res.stderr

    # all complete: nothing is sent, the report is rewritten, exit 0
    jobs = {p.name for p in (sweep / ".submitit").iterdir()}
    res = _sweep(tmp_path, "hydra/launcher=local_submitit", "hydra.sweep.dir=sweep")
    assert res.returncode == 0, res.stderr
    assert {p.name for p in (sweep / ".submitit").iterdir()} == jobs
    _assert_same_runs(sweep, joblib_sweep)


@pytest.mark.skipif(not HAVE_RAY, reason="ray not installed (pip install -e '.[dev,ray]')")
def test_ray_local_matches_joblib(tmp_path, joblib_sweep):
    res = _sweep(tmp_path, "hydra/launcher=ray", "hydra.sweep.dir=sweep")
    assert res.returncode == 0, res.stderr
    _assert_same_runs(tmp_path / "sweep", joblib_sweep)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.skipif(not HAVE_RAY, reason="ray not installed (pip install -e '.[dev,ray]')")
def test_ray_existing_cluster_started_elsewhere(tmp_path, joblib_sweep):
    # the two measured pitfalls: object_store_memory passed to an existing cluster, and a
    # relative sweep dir resolved against the folder where `ray start` ran
    head_dir, here = tmp_path / "head", tmp_path / "here"
    head_dir.mkdir()
    here.mkdir()
    port = _free_port()
    ray = shutil.which("ray", path=os.path.dirname(sys.executable)) or "ray"
    ray_tmp = tempfile.mkdtemp(prefix="bpray", dir="/tmp")  # short: Ray's socket paths
    head = subprocess.Popen([ray, "start", "--head", f"--port={port}", "--num-cpus=2",
                             "--include-dashboard=false", "--disable-usage-stats",
                             f"--temp-dir={ray_tmp}", "--block"],
                            cwd=head_dir, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        res = None
        for _ in range(30):  # the head takes a few seconds to accept clients
            res = _sweep(here, "hydra/launcher=ray", "hydra.sweep.dir=sweep",
                         f"hydra.launcher.ray.init.address=127.0.0.1:{port}", timeout=300)
            if res.returncode == 0 or "object_store_memory" in res.stderr:
                break
            time.sleep(2)
        assert res.returncode == 0, res.stderr
        assert not (head_dir / "sweep").exists()
        _assert_same_runs(here / "sweep", joblib_sweep)
    finally:
        head.terminate()  # --block: ending `ray start` stops the cluster it started
        head.wait(timeout=60)
        shutil.rmtree(ray_tmp, ignore_errors=True)


@pytest.mark.cluster
@pytest.mark.skipif(shutil.which("srun") is None, reason="no Slurm (scripts/start_slurm.sh)")
def test_slurm_matches_joblib(tmp_path, joblib_sweep):
    partition = os.environ.get("BOXPUSH_SLURM_PARTITION")  # else the cluster's default
    extra = [f"hydra.launcher.partition={partition}"] if partition else []
    res = _sweep(tmp_path, "hydra/launcher=slurm", "hydra.sweep.dir=sweep",
                 "hydra.launcher.timeout_min=10", *extra, timeout=900)
    assert res.returncode == 0, res.stderr
    sweep = tmp_path / "sweep"
    _assert_same_runs(sweep, joblib_sweep)
    logs = sorted(p.name for p in (sweep / ".submitit").iterdir())
    assert sum(bool(re.fullmatch(r"\d+_\d+", n)) for n in logs) == 2  # one array task per run
