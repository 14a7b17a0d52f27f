"""End to end: run(cfg) writes a complete, reproducible run directory; sweeps skip finished runs."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from boxpush.errors import InputError
from conftest import compose_config
from experiments.run.app import run
from experiments.rundir.layout import STEPS_COLUMNS, SUMMARY_KEYS
from experiments.rundir.reading import read_summary

TINY = ["budget.evaluations=300", "algorithm.pop_size=20", "planner.max_steps=3"]


def _cfg(*overrides: str):
    return compose_config(*overrides)


def _run(out: Path, *overrides: str) -> dict:
    cfg = _cfg(*TINY, *overrides)
    return run(cfg, output_dir=out, choices=dict(cfg.hydra.runtime.choices))


@pytest.mark.parametrize("algorithm", ["mopso", "nsga2"])
def test_single_run_writes_every_file(tmp_path, algorithm):
    summary = _run(tmp_path, f"algorithm={algorithm}", "output.recording=false")
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk == summary
    for key in SUMMARY_KEYS:
        assert key in summary, key
    assert (summary["arena"], summary["algorithm"], summary["seed"]) == ("map1", algorithm, 0)
    assert summary["status"] in ("reached", "max_steps", "stuck")
    assert 1 <= summary["steps"] <= 3
    assert summary["budget_evaluations"] == 300
    assert isinstance(summary["planning_cpu_s"], float) and summary["planning_cpu_s"] > 0
    assert summary["evaluations"] >= 300 * summary["steps"] * 0.9
    assert summary["config"]["algorithm"]["pop_size"] == 20
    assert set(summary["model"]) >= {"mass_kg", "epsilon_m", "k_penalty", "d_max_m"}
    assert summary["arena_geometry"]["start"] == [2.0, 2.0, 0.0]
    assert len(summary["arena_geometry"]["obstacles"]) == 4
    with open(tmp_path / "steps.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == STEPS_COLUMNS and len(rows) == summary["steps"] + 1
    energy = sum(float(r[rows[0].index("f2")]) for r in rows[1:])
    assert energy == pytest.approx(summary["total_energy_J"])
    with open(tmp_path / "fronts.csv", newline="") as fh:
        fronts = list(csv.DictReader(fh))
    assert sum(r["chosen"] == "1" for r in fronts) == summary["steps"]
    assert not (tmp_path / "recording.rrd").exists()
    assert not list(tmp_path.glob("*.tmp"))


def test_same_config_gives_identical_files_and_skips(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    _run(a, "seed=3", "output.recording=false")
    _run(b, "seed=3", "output.recording=false")
    for name in ("steps.csv", "fronts.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    c = tmp_path / "c"
    _run(c, "seed=4", "output.recording=false")
    assert (a / "steps.csv").read_bytes() != (c / "steps.csv").read_bytes()

    stamps = {p.name: p.stat().st_mtime_ns for p in a.iterdir()}
    again = _run(a, "seed=3", "output.recording=false")  # complete: not run again
    assert {p.name: p.stat().st_mtime_ns for p in a.iterdir()} == stamps
    assert again == json.loads((a / "summary.json").read_text())


def test_other_config_into_the_same_dir_replaces_it(tmp_path):
    first = _run(tmp_path, "seed=3", "output.recording=false")
    second = _run(tmp_path, "seed=3", "output.recording=false", "planner.max_steps=1")
    assert second["config_hash"] != first["config_hash"]
    assert json.loads((tmp_path / "summary.json").read_text()) == second
    assert len((tmp_path / "steps.csv").read_text().splitlines()) == 1 + second["steps"]


def test_recording_is_written(tmp_path):
    _run(tmp_path, "planner.max_steps=1")
    assert (tmp_path / "recording.rrd").stat().st_size > 0
    assert not list(tmp_path.glob("*.tmp"))


def test_bad_config_writes_nothing(tmp_path):
    with pytest.raises(InputError, match=r"^model\.mass_kg=-1\.0: must be > 0$") as info:
        _run(tmp_path, "model.mass_kg=-1")
    assert (info.value.key, info.value.value) == ("model.mass_kg", -1.0)
    assert not tmp_path.exists() or not list(tmp_path.iterdir())


def test_tiny_multirun_names_dirs_and_skips_on_rerun(tmp_path):
    sweep = tmp_path / "sweep"
    args = [sys.executable, "-m", "experiments", "run", "-m", "seed=0..1", "arena=map1",
            "algorithm=nsga2", "budget.evaluations=300", "algorithm.pop_size=20",
            "planner.max_steps=2", f"hydra.sweep.dir={sweep}", "hydra/launcher=basic"]
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    res = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr
    runs = sorted(p.name for p in sweep.iterdir() if p.is_dir() and p.name[0] != ".")
    # every overridden key but arena, algorithm and seed is part of the name
    tail = "_pop_size=20_evaluations=300_max_steps=2"
    assert runs == [f"map1_nsga2_seed0{tail}", f"map1_nsga2_seed1{tail}"]
    for r in runs:
        assert read_summary(sweep / r)["status"] in ("reached", "max_steps", "stuck")
    assert (sweep / "report.md").is_file() and (sweep / "table3.md").is_file()

    # the same config in this process gives the same bytes as the sweep's job
    here = tmp_path / "here"
    cfg = _cfg("arena=map1", "algorithm=nsga2", "seed=1", "budget.evaluations=300",
               "algorithm.pop_size=20", "planner.max_steps=2")
    run(cfg, output_dir=here, choices=dict(cfg.hydra.runtime.choices))
    for name in ("steps.csv", "fronts.csv"):
        assert (here / name).read_bytes() == (sweep / runs[1] / name).read_bytes()
    assert read_summary(here)["config_hash"] == read_summary(
        sweep / runs[1])["config_hash"]

    stamps = {r: (sweep / r / "summary.json").stat().st_mtime_ns for r in runs}
    (sweep / runs[1] / "summary.json").unlink()  # as if killed before the end
    res = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr
    assert (sweep / runs[0] / "summary.json").stat().st_mtime_ns == stamps[runs[0]]
    # the resume sweeper leaves the complete run out (hydra/sweeper=basic: skipped in the job)
    assert "resume: 1 of 2 runs are complete" in res.stdout + res.stderr
    assert "#0 : arena=map1 algorithm=nsga2 seed=1" in res.stdout + res.stderr
    assert "seed=0 budget" not in res.stdout + res.stderr
    assert read_summary(sweep / runs[1]) is not None  # redone
