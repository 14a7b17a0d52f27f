"""The sweep's [k/N] line and its ETA: runs in flight are counted, dead markers are not."""

import os
import time

from experiments import progress
from experiments.progress import mark_started, report_finished, write_sweep_plan


def _plan(tmp_path, n):
    return write_sweep_plan(tmp_path, "cmd", [{"name": f"r{i}", "overrides": []}
                                              for i in range(n)])


def _started_ago(tmp_path, name, seconds):
    path = mark_started(tmp_path, name)
    path.write_text(repr(time.time() - seconds))
    return path


def test_eta_divides_by_the_runs_in_flight(tmp_path):
    _plan(tmp_path, 10)
    for name in ("r0", "r1", "r2"):  # three workers, each 60 s into its run
        _started_ago(tmp_path, name, 60)
    line = report_finished(tmp_path, "r0", {"status": "reached", "steps": 3,
                                            "wall_clock_s": 59.0}, skipped=False)
    # mean run 60 s, 9 left, 3 in flight (the two others and the next job): 180 s, not 9 min
    assert line.startswith("[1/10] r0: reached, 3 steps, 59.0 s; ETA 3m0")
    assert not (tmp_path / progress.PROGRESS_DIR / f"{_token(tmp_path)}-running" / "r0").exists()


def test_eta_alone_and_after_skips(tmp_path):
    _plan(tmp_path, 4)
    line = report_finished(tmp_path, "r3", {"status": "reached", "steps": 1}, skipped=True)
    assert line.endswith("ETA ?")  # nothing has run yet
    _started_ago(tmp_path, "r0", 20)
    line = report_finished(tmp_path, "r0", {"status": "reached", "steps": 1,
                                            "wall_clock_s": 19.0}, skipped=False)
    assert line.startswith("[2/4] ") and line.endswith("ETA 40s")  # one worker: 2 x 20 s


def test_a_dead_jobs_marker_is_not_counted(tmp_path):
    _plan(tmp_path, 5)
    dead = _started_ago(tmp_path, "r4", 3600)  # a job killed an hour ago left its marker
    _started_ago(tmp_path, "r0", 10)
    line = report_finished(tmp_path, "r0", {"status": "reached", "steps": 1}, skipped=False)
    assert line.endswith("ETA 40s") and dead.exists()  # 4 left x 10 s, one worker


def _token(tmp_path):
    return progress.read_sweep_plan(tmp_path).token


def test_a_sweep_leaves_no_marker_and_counts_every_run(tmp_path):
    # end to end: two runs, two workers; every marker is gone when the sweep ends
    import subprocess
    import sys

    sweep = tmp_path / "s"
    res = subprocess.run([sys.executable, "-m", "experiments", "run", "-m", "seed=0,1",
                          "arena=map1", "algorithm=mopso", "algorithm.pop_size=20",
                          "budget.evaluations=200", "output.recording=false",
                          "planner.max_steps=2", f"hydra.sweep.dir={sweep}"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert res.returncode == 0, res.stderr[-2000:]
    running = sweep / progress.PROGRESS_DIR / f"{_token(sweep)}-running"
    assert running.is_dir() and not any(running.iterdir())
    claims = sorted((sweep / progress.PROGRESS_DIR / _token(sweep)).iterdir())
    assert [p.name for p in claims] == ["1", "2"]
    assert all(p.read_text().startswith("ran ") for p in claims)
