"""Run-directory files: exact columns, exact numbers, atomic writes, completeness."""

from __future__ import annotations

import csv
import hashlib
import json

import numpy as np
import pytest
from pymoo.algorithms.moo.nsga2 import NSGA2

import boxpush
from boxpush import atomic
from boxpush.atomic import atomic_write, atomic_write_text
from experiments.rundir.checksums import complete_summary, config_hash, damaged_files
from experiments.rundir.layout import CHECKSUMS, FRONTS_COLUMNS, STEPS_COLUMNS, SUMMARY_KEYS
from experiments.rundir.runfiles import fronts_csv, steps_csv, summary_dict, summary_json, write_run


@pytest.fixture(scope="module")
def traj():
    arena = boxpush.load_arena("map1")
    return boxpush.plan(arena, NSGA2(pop_size=20), 0,
                        boxpush.PlanSettings(evaluations=300, max_steps=2))


def _summary(traj, config=None):
    config = config or {"seed": 0, "x": 1.5}
    return summary_dict(traj, arena="map1", algorithm="nsga2", seed=0, distance="euclidean",
                           budget_evaluations=300, wall_clock_s=0.1,
                           model=boxpush.ModelParams().to_dict(),
                           arena_geometry=boxpush.load_arena("map1").geometry(), config=config)


def test_steps_csv_columns_and_values(traj):
    rows = list(csv.reader(steps_csv(traj).splitlines()))
    assert tuple(rows[0]) == STEPS_COLUMNS
    assert len(rows) == 1 + len(traj.steps)
    for row, s in zip(rows[1:], traj.steps, strict=True):
        r = dict(zip(rows[0], row, strict=True))
        assert int(r["step"]) == s.index + 1
        assert [float(r[k]) for k in ("x", "y", "heading")] == list(s.pose)
        assert [float(r[k]) for k in ("x_next", "y_next", "heading_next")] == list(s.next_pose)
        assert [float(r[k]) for k in boxpush.DECISION_NAMES] == list(s.decision)
        assert [float(r["pivot_x"]), float(r["pivot_y"])] == list(s.pivot)
        for k in boxpush.COMPONENT_NAMES:
            assert float(r[k]) == s.components[k]  # repr round-trips exactly
        assert int(r["front_size"]) == len(s.front_F)
        assert float(r["hypervolume"]) == s.hypervolume
    assert rows[1][1:3] == ["2.0", "2.0"]  # the map1 start, before the first step


def test_fronts_csv_marks_the_chosen_solution(traj):
    rows = list(csv.DictReader(fronts_csv(traj).splitlines()))
    assert tuple(rows[0]) == FRONTS_COLUMNS
    assert len(rows) == sum(len(s.front_F) for s in traj.steps)
    for s in traj.steps:
        mine = [r for r in rows if int(r["step"]) == s.index + 1]
        assert [int(r["index"]) for r in mine] == list(range(len(s.front_F)))
        chosen = [r for r in mine if r["chosen"] == "1"]
        assert len(chosen) == 1 and int(chosen[0]["index"]) == s.chosen
        assert float(chosen[0]["f1"]) == s.front_F[s.chosen, 0]
        assert [float(chosen[0][k]) for k in boxpush.DECISION_NAMES] == list(s.decision)


def test_summary_totals(traj):
    s = _summary(traj)
    assert tuple(s)[:len(SUMMARY_KEYS)] == SUMMARY_KEYS
    assert s["total_energy_J"] == pytest.approx(sum(x.components["f2"] for x in traj.steps))
    assert s["total_time_s"] == pytest.approx(sum(x.components["f1"] for x in traj.steps))
    assert s["physical_energy_J"] == pytest.approx(
        sum(x.components["e1"] + x.components["e2"] for x in traj.steps))
    assert s["physical_time_s"] == pytest.approx(
        sum(x.components["t1"] + x.components["t2"] for x in traj.steps))
    assert s["min_clearance_m"] == min(x.components["clearance"] for x in traj.steps)
    assert s["evaluations"] == sum(x.evaluations for x in traj.steps)
    assert s["model"]["epsilon_m"] == boxpush.ModelParams().epsilon_m
    assert set(s["arena_geometry"]) == {"bounds", "obstacles", "start", "goal"}
    assert {"python", "numpy", "pymoo", "hydra-core", "rerun-sdk"} <= set(s["versions"])


def test_config_hash_is_canonical():
    a = config_hash({"a": 1, "b": {"c": [1.0, 2.0], "d": "x"}})
    assert a == config_hash({"b": {"d": "x", "c": [1.0, 2.0]}, "a": 1})
    assert a != config_hash({"a": 2, "b": {"c": [1.0, 2.0], "d": "x"}})


def test_write_run_then_complete(traj, tmp_path):
    s = _summary(traj)
    written = write_run(tmp_path, traj, s)
    assert [p.name for p in written] == ["steps.csv", "fronts.csv", "summary.json"]
    assert not list(tmp_path.glob("*.tmp"))
    written_summary = json.loads((tmp_path / "summary.json").read_text())
    files = written_summary.pop(CHECKSUMS)
    assert written_summary == s
    # the checksums are those of the bytes written, computed independently here
    assert files == {name: hashlib.sha256((tmp_path / name).read_bytes()).hexdigest()
                     for name in ("steps.csv", "fronts.csv")}
    assert complete_summary(tmp_path, s["config_hash"])[CHECKSUMS] == files
    assert complete_summary(tmp_path, "0" * 64) is None  # another config
    assert complete_summary(tmp_path, s["config_hash"], recording=True) is None
    (tmp_path / "fronts.csv").unlink()
    assert complete_summary(tmp_path, s["config_hash"]) is None


def test_truncated_summary_is_not_complete(traj, tmp_path):
    s = _summary(traj)
    write_run(tmp_path, traj, s)
    text = (tmp_path / "summary.json").read_text()
    (tmp_path / "summary.json").write_text(text[: len(text) // 2])
    assert complete_summary(tmp_path, s["config_hash"]) is None


def test_failed_write_keeps_the_previous_run(traj, tmp_path):
    old = _summary(traj, {"seed": 0, "old": True})
    write_run(tmp_path, traj, old)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}

    def broken_recording(path):
        path.write_bytes(b"partial")
        raise RuntimeError("disk full")

    new = _summary(traj, {"seed": 0, "old": False})
    with pytest.raises(RuntimeError):
        write_run(tmp_path, traj, new, recording=broken_recording)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before  # no .tmp left
    assert complete_summary(tmp_path, old["config_hash"]) is not None


@pytest.mark.parametrize("damage", ["flip", "truncate", "append", "swap"])
def test_a_damaged_result_file_makes_the_run_incomplete(traj, tmp_path, damage):
    s = _summary(traj)
    write_run(tmp_path, traj, s)
    steps = tmp_path / "steps.csv"
    data = steps.read_bytes()
    if damage == "flip":  # one digit changed: the CSV still parses
        i = data.index(b".") + 1
        data = data[:i] + bytes([(data[i] - 48 + 1) % 10 + 48]) + data[i + 1:]
    elif damage == "truncate":
        data = data[: len(data) // 2]
    elif damage == "append":
        data = data + data.splitlines(keepends=True)[-1]
    else:  # another run's file of the same name
        data = (tmp_path / "fronts.csv").read_bytes()
    steps.write_bytes(data)
    assert complete_summary(tmp_path, s["config_hash"]) is None
    assert damaged_files(tmp_path) == ["steps.csv"]
    write_run(tmp_path, traj, s)  # running it again repairs it
    assert complete_summary(tmp_path, s["config_hash"]) is not None
    assert damaged_files(tmp_path) == []


def test_a_summary_without_checksums_is_complete_as_before(traj, tmp_path):
    s = _summary(traj)
    write_run(tmp_path, traj, s)
    (tmp_path / "summary.json").write_text(summary_json(s))  # as older code wrote it
    assert complete_summary(tmp_path, s["config_hash"]) == s
    assert damaged_files(tmp_path) == []


def test_unserialisable_summary_writes_nothing(traj, tmp_path):
    bad = dict(_summary(traj), wall_clock_s=float("nan"))
    with pytest.raises(ValueError):
        write_run(tmp_path, traj, bad)
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_text(tmp_path):
    p = tmp_path / "a.txt"
    atomic_write_text(p, "one")

    def fail(tmp):
        tmp.write_text("half")
        raise OSError("killed")

    with pytest.raises(OSError):
        atomic_write(p, fail)
    assert p.read_text() == "one" and not atomic.tmp_path(p).exists()


def test_zero_step_run_has_null_clearance(tmp_path):
    empty = boxpush.Trajectory(arena_name="map1", seed=0, steps=[], status="reached",
                               final_pose=np.array([1.0, 2.0, 0.0]))
    s = _summary(empty)
    assert s["steps"] == 0 and s["min_clearance_m"] is None and s["total_energy_J"] == 0.0
    write_run(tmp_path, empty, s)
    assert (tmp_path / "steps.csv").read_text() == ",".join(STEPS_COLUMNS) + "\n"
