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
from pathlib import Path

import pytest

from experiments.launch.sweepdir import check_launcher, with_resume_sweeper
from experiments.rundir.layout import FRONTS, STEPS, SUMMARY
from experiments.rundir.reading import read_summary

TINY = ["arena=map1", "algorithm=nsga2", "budget.evaluations=300", "algorithm.pop_size=20",
        "planner.max_steps=2", "output.recording=false"]
SEEDS = ["seed=0..1"]
HAVE_RAY = importlib.util.find_spec("hydra_plugins.hydra_ray_launcher") is not None \
    and importlib.util.find_spec("ray") is not None


def _sweep(cwd: Path, *args: str, timeout: int = 600) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    cmd = [sys.executable, "-m", "experiments", "run", "-m", *SEEDS, *TINY, *args]
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def joblib_sweep(tmp_path_factory) -> Path:
    """The tiny sweep under the default launcher (joblib), the reference bytes."""
    cwd = tmp_path_factory.mktemp("joblib")
    res = _sweep(cwd, "hydra.sweep.dir=sweep")
    assert res.returncode == 0, res.stderr
    return cwd / "sweep"


def _runs(sweep: Path) -> list[str]:
    return sorted(p.name for p in sweep.iterdir() if p.is_dir() and p.name[0] != ".")


def _assert_same_runs(sweep: Path, reference: Path) -> None:
    runs = _runs(reference)
    assert len(runs) == 2 and _runs(sweep) == runs
    for run in runs:
        for name in (STEPS, FRONTS):
            assert (sweep / run / name).read_bytes() == (reference / run / name).read_bytes(), \
                f"{run}/{name}"
        assert read_summary(sweep / run)["config_hash"] == read_summary(
            reference / run)["config_hash"]
    assert (sweep / "report.md").is_file() and (sweep / "table3.md").is_file()
    assert (sweep / "runs.csv").read_text().count("\n") == 1 + len(runs)


# ----------------------------------------------------------------------------- launching


def test_resume_sweeper_added_unless_one_is_chosen():
    assert with_resume_sweeper(["seed=1"]) == ["seed=1", "hydra/sweeper=resume"]
    assert with_resume_sweeper(["hydra/sweeper=basic"]) == ["hydra/sweeper=basic"]


def test_missing_launcher_plugin_is_one_line(monkeypatch):
    from boxpush.errors import InputError

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "hydra_plugins.hydra_ray_launcher"
                        else real(name, *a))
    with pytest.raises(InputError) as info:
        check_launcher(["seed=1", "hydra/launcher=ray"])
    assert (info.value.key, str(info.value.value)) == ("hydra/launcher", "ray")
    assert str(info.value) == ('hydra/launcher=ray: needs hydra-ray-launcher, not installed '
                               '(pip install -e ".[ray]")')
    check_launcher(["hydra/launcher=joblib"])  # not an extra: never checked here
    check_launcher(["hydra/launcher=slurm"])   # hydra-submitit-launcher is in [dev]


@pytest.mark.skipif(HAVE_RAY, reason="ray is installed here")
def test_ray_preset_without_ray_exits_2_and_writes_nothing(tmp_path):
    res = _sweep(tmp_path, "hydra/launcher=ray", "hydra.sweep.dir=sweep")
    assert res.returncode == 2
    assert res.stderr.strip() == ('error: hydra/launcher=ray: needs hydra-ray-launcher, not '
                                  'installed (pip install -e ".[ray]")')
    assert not list(tmp_path.iterdir())


def test_runs_written_elsewhere_fail_the_sweep(tmp_path):
    # an absolute subdir sends every run out of the sweep dir, as a worker in another
    # folder did with a relative sweep dir: the command must not exit 0
    res = _sweep(tmp_path, "hydra/launcher=basic", "hydra.sweep.dir=sweep",
                 f"hydra.sweep.subdir={tmp_path}/elsewhere/${{seed}}", "planner.max_steps=1")
    assert res.returncode == 1, res.stderr
    assert "Traceback" not in res.stderr
    assert f"error: 2 of 2 runs missing in {tmp_path / 'sweep'}" in res.stderr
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


def _ran(sweep: Path) -> set[str]:
    """submitit job folders whose task ran to a result (a resubmitted job leaves one more
    folder without one: capped_local resubmits when submitit's controller dies first)."""
    return {p.name for p in (sweep / ".submitit").iterdir()
            if p.name != "%j" and list(p.glob("*_result.pkl"))}


def test_local_submitit_matches_joblib(tmp_path, joblib_sweep):
    res = _sweep(tmp_path, "hydra/launcher=local_submitit", "hydra.sweep.dir=sweep")
    assert res.returncode == 0, res.stderr
    sweep = tmp_path / "sweep"
    _assert_same_runs(sweep, joblib_sweep)
    assert len(_ran(sweep)) == 2
    assert "submitit local: 2 jobs, at most 2 at once" in res.stdout + res.stderr
    # the [k/N] progress is counted in the shared folder; submitit prints it in the job logs
    logs = "".join(p.read_text() for p in (sweep / ".submitit").glob("*/*_log.out"))
    assert sorted(re.findall(r"^\[(\d)/2\] ", logs, re.M)) == ["1", "2"]
    assert json.loads((sweep / "sweep.json").read_text())["jobs"][0]["name"] in _runs(sweep)
    assert f"dir: {sweep}\n" in (sweep / "multirun.yaml").read_text()  # absolute, literal


@pytest.mark.slow
def test_local_submitit_resumes(tmp_path, joblib_sweep):
    res = _sweep(tmp_path, "hydra/launcher=local_submitit", "hydra.sweep.dir=sweep")
    assert res.returncode == 0, res.stderr
    sweep = tmp_path / "sweep"
    # a run that died before summary.json is redone, the complete one is skipped
    runs = _runs(sweep)
    stamp = (sweep / runs[0] / SUMMARY).stat().st_mtime_ns
    jobs = _ran(sweep)
    (sweep / runs[1] / SUMMARY).unlink()
    res = _sweep(tmp_path, "hydra/launcher=local_submitit", "hydra.sweep.dir=sweep")
    assert res.returncode == 0, res.stderr
    assert (sweep / runs[0] / SUMMARY).stat().st_mtime_ns == stamp
    _assert_same_runs(sweep, joblib_sweep)
    # only the missing run was sent: one new submitit job, none for the complete run
    assert len(_ran(sweep) - jobs) == 1
    assert "resume: 1 of 2 runs are complete" in res.stdout + res.stderr

    # all complete: nothing is sent, the report is rewritten, exit 0
    jobs = _ran(sweep)
    res = _sweep(tmp_path, "hydra/launcher=local_submitit", "hydra.sweep.dir=sweep")
    assert res.returncode == 0, res.stderr
    assert _ran(sweep) == jobs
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


def test_resume_composes_only_jobs_that_match_a_finished_run_folder(tmp_path):
    from hydra_plugins.boxpush_plugins.resume_sweeper import finished_overrides

    assert finished_overrides(tmp_path) == set()  # a fresh sweep: no job is composed
    done = tmp_path / "map1_mopso_seed1"
    (done / ".hydra").mkdir(parents=True)
    (done / "summary.json").write_text("{}")
    (done / ".hydra" / "overrides.yaml").write_text("- seed=1\n- arena=map1\n")
    (tmp_path / "unfinished" / ".hydra").mkdir(parents=True)  # no summary.json: not counted
    (tmp_path / "unfinished" / ".hydra" / "overrides.yaml").write_text("- seed=2\n")
    assert finished_overrides(tmp_path) == {("arena=map1", "seed=1")}
    # a finished folder without its overrides: every job must be checked
    (tmp_path / "bare").mkdir()
    (tmp_path / "bare" / "summary.json").write_text("{}")
    assert finished_overrides(tmp_path) is None
