"""The sweep's [k/N] line and its ETA: runs in flight are counted, dead markers are not."""

import json
import os
import time

from experiments.rundir import progress
from experiments.rundir.progress import mark_started, report_finished, write_sweep_plan


def _plan(tmp_path, n, kinds=None):
    kinds = kinds or ["algorithm=mopso"] * n
    return write_sweep_plan(tmp_path, "cmd", [{"name": f"r{i}", "overrides": [kinds[i],
                                                                           f"seed={i}"]}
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
    # 9 left x 60 s over 3 at once (180 run-seconds in the 60 s since they started)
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
    assert sorted(json.loads(p.read_text())["name"] for p in claims) == sorted(
        p.name for p in sweep.iterdir() if p.is_dir() and not p.name.startswith("."))
    assert all(json.loads(p.read_text())["outcome"] == "ran" for p in claims)


def test_the_eta_is_steady_when_two_workers_finish_close_together(tmp_path, monkeypatch):
    # two workers, 100 s runs, one 1 s behind the other; the second finishes while the first
    # worker's next job has not started yet (Hydra's job setup): once 1 run in flight, once 2
    _plan(tmp_path, 20)
    clock = [1000.0]
    monkeypatch.setattr(progress.time, "time", lambda: clock[0])
    etas = []
    for i in range(0, 8, 2):
        t = 1000.0 + 100.0 * (i // 2)
        clock[0] = t
        _started_ago(tmp_path, f"r{i}", 0.0)
        clock[0] = t + 1.0
        _started_ago(tmp_path, f"r{i + 1}", 0.0)
        clock[0] = t + 100.0
        etas.append(report_finished(tmp_path, f"r{i}", {"status": "reached", "steps": 1},
                                    skipped=False))
        clock[0] = t + 101.0
        etas.append(report_finished(tmp_path, f"r{i + 1}", {"status": "reached", "steps": 1},
                                    skipped=False))
    seconds = [_seconds(line) for line in etas]
    # 2 at once from first to last: (20 - k) x 100 s / 2, within a few percent
    for k, sec in enumerate(seconds, start=1):
        assert abs(sec - (20 - k) * 50.0) <= 0.05 * (20 - k) * 50.0, (k, etas)


def test_the_eta_counts_each_kind_of_run_at_its_own_length(tmp_path, monkeypatch):
    # r0..r3 are nsga2 (50 s), r4..r7 mopso (10 s); one worker
    kinds = ["algorithm=nsga2"] * 4 + ["algorithm=mopso"] * 4
    _plan(tmp_path, 8, kinds)
    clock = [0.0]
    monkeypatch.setattr(progress.time, "time", lambda: clock[0])

    def one(name, seconds):
        _started_ago(tmp_path, name, 0.0)
        clock[0] += seconds
        return report_finished(tmp_path, name, {"status": "reached", "steps": 1},
                               skipped=False)

    one("r4", 10)
    line = one("r0", 50)
    assert line.startswith("[2/8] ") and _seconds(line) == 3 * 50 + 3 * 10, line
    for name in ("r1", "r2", "r3"):
        line = one(name, 50)
    # 3 mopso runs left: 30 s, where the mean of all runs so far (42 s) would say 126 s
    assert _seconds(line) == 30, line


def _seconds(line):
    import re

    m = re.search(r"ETA (?:(\d+)h)?(?:(\d+)m)?(?:(\d+)s)?$", line)
    assert m, line
    h, mi, sec = (int(g) if g else 0 for g in m.groups())
    return 3600 * h + 60 * mi + sec
