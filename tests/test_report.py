"""Tests of experiments.report on small sweeps written in the run-directory contract format."""

from __future__ import annotations

import csv
import hashlib
import json
import math
import shutil
import statistics
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
from pymoo.algorithms.moo.nsga2 import NSGA2

from boxpush import ModelParams, PlanSettings, Trajectory, arena_from_mapping, load_arena, plan
from experiments.report import (
    PAPER_TABLE3,
    ReportError,
    ReportResult,
    load_sweep,
    method_name,
    write_report,
)

STEP_COLUMNS = ("step,x,y,heading,alpha,pivot_x,pivot_y,d1,f_rot,f_trans,d,x_next,y_next,"
                "heading_next,t1,t2,t3,f1,e1,e2,e3,e4,f2,clearance,distance_to_goal,front_size,"
                "hypervolume").split(",")
FRONT_COLUMNS = "step,index,f1,f2,alpha,d1,f_rot,f_trans,d,chosen".split(",")
# A small arena where the tiny budget reaches the goal in two steps; map1 does not in 3.
NEAR = {"name": "near", "bounds": [0, 0, 8, 5], "start": [1.5, 2.5, 0], "goal": [4.5, 2.5],
        "obstacles": [[[3, 4], [4, 4], [3.5, 4.6]]]}
POP = {"nsga2": 20, "mopso": 10}  # two "methods" (both NSGA-II underneath, for speed)


def _versions() -> dict[str, str]:
    out = {"python": "3.11"}
    for dist in ("boxpush", "numpy", "pandas", "pymoo", "hydra-core", "omegaconf", "rerun-sdk"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "unknown"
    return out


def write_run(sweep: Path, arena, algorithm: str, seed: int, traj: Trajectory,
              model: ModelParams, budget: int, max_steps: int) -> Path:
    """A run directory exactly as docs/contracts.md describes (without the rerun file)."""
    d = sweep / f"{arena.name}_{algorithm}_seed{seed}"
    (d / ".hydra").mkdir(parents=True)
    (d / ".hydra" / "overrides.yaml").write_text(
        f"- arena={arena.name}\n- algorithm={algorithm}\n- seed={seed}\n")
    rows, fronts = [], []
    for k, s in enumerate(traj.steps, start=1):
        c, dec = s.components, s.decision
        vals = [k, *s.pose, dec[0], *s.pivot, dec[1], dec[2], dec[3], dec[4], *s.next_pose,
                *(c[n] for n in ("t1", "t2", "t3", "f1", "e1", "e2", "e3", "e4", "f2",
                                 "clearance", "distance_to_goal")),
                len(s.front_F), s.hypervolume]
        rows.append([repr(int(v)) if i == 0 else repr(float(v)) for i, v in enumerate(vals)])
        rows[-1][-2] = str(len(s.front_F))
        for i, (F, X) in enumerate(zip(s.front_F, s.front_X, strict=True)):
            fronts.append([str(k), str(i), repr(float(F[0])), repr(float(F[1])),
                           *(repr(float(x)) for x in X), str(int(i == s.chosen))])
    for name, header, body in (("steps.csv", STEP_COLUMNS, rows),
                               ("fronts.csv", FRONT_COLUMNS, fronts)):
        with open(d / name, "w", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(header)
            w.writerows(body)
    config = {"arena": arena.name, "algorithm": {"name": algorithm, "pop_size": POP[algorithm]},
              # one config for every run: the run cut at 2 steps stands for a short run of the
              # same config (a varying max_steps would make a group of its own)
              "seed": seed, "budget": {"evaluations": budget}, "planner": {"max_steps": 3}}
    summary = {
        "arena": arena.name, "algorithm": algorithm, "seed": seed, "status": traj.status,
        "message": traj.message, "steps": len(traj.steps),
        "total_energy_J": traj.total("f2"), "total_time_s": traj.total("f1"),
        "physical_energy_J": traj.total("e1") + traj.total("e2"),
        "physical_time_s": traj.total("t1") + traj.total("t2"),
        "min_clearance_m": traj.min_clearance, "evaluations": traj.evaluations,
        "wall_clock_s": 0.5, "distance": "euclidean", "budget_evaluations": budget,
        "model": model.to_dict(), "arena_geometry": arena.geometry(), "versions": _versions(),
        "config": config,
        "config_hash": hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest(),
    }
    (d / "summary.json").write_text(json.dumps(summary, indent=2))
    return d


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    """2 arenas x 2 algorithms x 3 seeds; one map1 run is cut at 2 steps (step 3 has n=2)."""
    sweep = tmp_path_factory.mktemp("pristine") / "2026-01-01_00-00-00"
    sweep.mkdir()
    (sweep / "multirun.yaml").write_text("hydra: {}\n")
    model = ModelParams()
    for arena in (load_arena("map1"), arena_from_mapping(NEAR, name="near")):
        for alg in ("nsga2", "mopso"):
            for seed in (1, 2, 3):
                max_steps = 2 if (arena.name, alg, seed) == ("map1", "mopso", 3) else 3
                traj = plan(arena, NSGA2(pop_size=POP[alg]), seed,
                            PlanSettings(evaluations=300, max_steps=max_steps), model=model)
                write_run(sweep, arena, alg, seed, traj, model, 300, max_steps)
    return sweep


@pytest.fixture
def sweep(pristine, tmp_path) -> Path:
    dst = tmp_path / pristine.name
    shutil.copytree(pristine, dst)
    return dst


@pytest.fixture(scope="module")
def reported(pristine, tmp_path_factory) -> tuple[Path, ReportResult]:
    """One report of the pristine sweep, shared by the tests that only read it."""
    dst = tmp_path_factory.mktemp("reported") / pristine.name
    shutil.copytree(pristine, dst)
    return dst, write_report(dst)


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def summaries(sweep: Path) -> list[dict]:
    out = []
    for p in sorted(sweep.glob("*/summary.json")):
        try:
            out.append(json.loads(p.read_text()))
        except json.JSONDecodeError:
            pass
    return out


def num(s: str) -> float:
    return math.nan if s == "" else float(s)


# ---------------------------------------------------------------------------- tables

def test_table3_equals_independent_means_over_reached_runs(reported):
    sweep, res = reported
    assert isinstance(res, ReportResult) and res.warnings == []
    rows = {(r["arena"], r["algorithm"]): r for r in read_csv(sweep / "table3.csv")}
    assert set(rows) == {(a, g) for a in ("map1", "near") for g in ("nsga2", "mopso")}
    summ = summaries(sweep)
    assert any(s["status"] == "reached" for s in summ)
    checked = 0
    for (arena, alg), row in rows.items():
        mine = [s for s in summ if s["arena"] == arena and s["algorithm"] == alg]
        ok = [s for s in mine if s["status"] == "reached"]
        assert int(row["runs"]) == len(mine) and int(row["reached"]) == len(ok)
        assert num(row["success_rate"]) == pytest.approx(len(ok) / len(mine))
        for col, key, scale in (("energy_kJ", "total_energy_J", 1e-3),
                                ("time_s", "total_time_s", 1.0), ("steps", "steps", 1.0),
                                ("physical_energy_kJ", "physical_energy_J", 1e-3),
                                ("physical_time_s", "physical_time_s", 1.0)):
            vals = [s[key] * scale for s in ok]
            if len(vals) >= 2:
                assert num(row[f"{col}_mean"]) == pytest.approx(statistics.mean(vals), rel=1e-12)
                assert num(row[f"{col}_std"]) == pytest.approx(statistics.stdev(vals), rel=1e-9,
                                                                 abs=1e-12)
                checked += 1
            elif not vals:  # nobody reached the goal: blanks, but the row is there
                assert row[f"{col}_mean"] == "" and row[f"{col}_std"] == ""
    assert checked >= 5
    assert rows[("map1", "nsga2")]["energy_kJ_mean"] == ""  # map1 is not reached in 3 steps
    # relative difference MOPSO vs NSGA-II, in %
    for arena in ("near",):
        m = [s["total_energy_J"] for s in summ if s["arena"] == arena
             and s["algorithm"] == "mopso" and s["status"] == "reached"]
        n = [s["total_energy_J"] for s in summ if s["arena"] == arena
             and s["algorithm"] == "nsga2" and s["status"] == "reached"]
        want = 100 * (statistics.mean(m) - statistics.mean(n)) / statistics.mean(n)
        got = num(rows[(arena, "mopso")]["rel_energy_kJ_vs_nsga2_pct"])
        assert got == pytest.approx(want, rel=1e-9)
        assert rows[(arena, "nsga2")]["rel_energy_kJ_vs_nsga2_pct"] == ""
    # the paper's order: NSGA-II before MOPSO on each map
    order = [(r["arena"], r["method"]) for r in read_csv(sweep / "table3.csv")]
    assert order == [("map1", "NSGA-II"), ("map1", "MOPSO"), ("near", "NSGA-II"),
                     ("near", "MOPSO")]
    md = (sweep / "table3.md").read_text()
    assert "| World map | Method | Total Energy (kJ) | Total Time (s) | Total No of steps" in \
        md.replace("  ", " ").replace("  ", " ")


def test_steps_table_counts_and_means(reported):
    sweep, res = reported
    per: dict[tuple[str, str, int], list[dict[str, str]]] = {}
    for d in sorted(sweep.glob("*_seed*")):
        s = json.loads((d / "summary.json").read_text())
        for row in read_csv(d / "steps.csv"):
            per.setdefault((s["arena"], s["algorithm"], int(row["step"])), []).append(row)
    got = {(r["arena"], r["algorithm"], int(r["step"])): r for r in read_csv(sweep / "steps.csv")}
    assert set(got) == set(per)
    assert int(got[("map1", "mopso", 3)]["n"]) == 2  # one run was cut at two steps
    assert int(got[("map1", "mopso", 1)]["n"]) == 3
    for key, rows in per.items():
        g = got[key]
        assert int(g["n"]) == len(rows)
        f2 = [float(r["f2"]) for r in rows]
        f1 = [float(r["f1"]) for r in rows]
        phys = [float(r["e1"]) + float(r["e2"]) for r in rows]
        assert num(g["energy_J_mean"]) == pytest.approx(statistics.mean(f2), rel=1e-12)
        assert num(g["time_s_mean"]) == pytest.approx(statistics.mean(f1), rel=1e-12)
        assert num(g["physical_energy_J_mean"]) == pytest.approx(statistics.mean(phys),
                                                                 rel=1e-12)
        if len(rows) > 1:
            assert num(g["energy_J_std"]) == pytest.approx(statistics.stdev(f2), rel=1e-9)
    md = (sweep / "steps.md").read_text()
    assert "## MOPSO, map1" in md and "## NSGA-II, near" in md


def test_runs_csv_one_row_per_run_flattened(reported):
    sweep, res = reported
    rows = read_csv(sweep / "runs.csv")
    assert len(rows) == 12
    assert [(r["arena"], r["algorithm"], r["seed"]) for r in rows] == sorted(
        [(r["arena"], r["algorithm"], r["seed"]) for r in rows],
        key=lambda t: (t[0], t[1] != "nsga2", int(t[2])))
    r = rows[0]
    assert r["model.epsilon_m"] == repr(ModelParams().epsilon_m)
    assert r["versions.numpy"] == np.__version__
    assert json.loads(r["arena_geometry"])["bounds"] == [0.0, 0.0, 20.0, 12.0]
    assert r["status"] in ("reached", "max_steps", "stuck") and r["seed"] == "1"


# ---------------------------------------------------------------------------- bad runs

def test_missing_incomplete_and_damaged_runs_are_reported(sweep):
    shutil.rmtree(sweep / "near_mopso_seed2")  # missing
    inc = sweep / "near_nsga2_seed3"
    (inc / "summary.json").unlink()  # incomplete: crashed before summary.json
    (inc / "fronts.csv").rename(inc / "fronts.csv.tmp")
    bad = sweep / "map1_nsga2_seed2" / "summary.json"
    bad.write_text('{"arena": "map1", "algorithm": ')  # damaged
    res = write_report(sweep)
    assert any(str(bad) in w and "not valid JSON" in w for w in res.warnings)
    status = {(r["arena"], r["algorithm"], r["seed"]): r for r in read_csv(sweep / "runs.csv")}
    assert len(status) == 12
    assert status[("near", "mopso", "2")]["status"] == "missing"
    assert status[("near", "mopso", "2")]["run_dir"] == ""
    assert status[("near", "nsga2", "3")]["status"] == "incomplete"
    assert "no summary.json" in status[("near", "nsga2", "3")]["problem"]
    assert status[("map1", "nsga2", "2")]["status"] == "incomplete"
    assert "damaged" in status[("map1", "nsga2", "2")]["problem"]
    t3 = {(r["arena"], r["algorithm"]): r for r in read_csv(sweep / "table3.csv")}
    assert (t3[("near", "mopso")]["missing"], t3[("near", "mopso")]["runs"]) == ("1", "2")
    assert (t3[("near", "nsga2")]["incomplete"], t3[("near", "nsga2")]["runs"]) == ("1", "2")
    assert t3[("map1", "nsga2")]["incomplete"] == "1"
    report = (sweep / "report.md").read_text()
    section = report.split("## Runs that are missing")[1].split("## Warnings")[0]
    assert "near_nsga2_seed3" in section and "incomplete" in section
    assert "missing" in section and "map1_nsga2_seed2" in section
    assert "max_steps" in section  # finished but not reached runs are listed too
    assert str(bad) in report.split("## Warnings")[1]


def test_incomplete_run_identity_from_overrides_or_dir_name(sweep):
    d = sweep / "map1_mopso_tuned_seed7"
    d.mkdir()
    (d / "steps.csv.tmp").write_text("step\n")
    d2 = sweep / "whatever_name"
    (d2 / ".hydra").mkdir(parents=True)
    (d2 / ".hydra" / "overrides.yaml").write_text("- arena=near\n- algorithm=nsga2\n- seed=9\n")
    runs, _ = load_sweep(sweep)
    by_name = {r.name: r for r in runs if r.name}
    r = by_name["map1_mopso_tuned_seed7"]
    assert (r.arena, r.algorithm, r.seed, r.status) == ("map1", "mopso_tuned", 7, "incomplete")
    r2 = by_name["whatever_name"]
    assert (r2.arena, r2.algorithm, r2.seed) == ("near", "nsga2", 9)
    # the new algorithm and seeds create missing combinations in the cartesian product
    missing = {(r.arena, r.algorithm, r.seed) for r in runs if r.status == "missing"}
    assert ("near", "mopso_tuned", 1) in missing and ("map1", "nsga2", 9) in missing
    res = write_report(sweep)
    t3 = {(r["arena"], r["method"]) for r in read_csv(sweep / "table3.csv")}
    assert ("map1", "MOPSO_TUNED") in t3 and ("near", "MOPSO_TUNED") in t3
    assert res.files


def test_damaged_csv_files_warn_and_do_not_crash(sweep):
    steps = sweep / "near_nsga2_seed1" / "steps.csv"
    text = steps.read_text().splitlines()
    cols = text[0].split(",")
    i = cols.index("f2")
    steps.write_text("\n".join(",".join(c for j, c in enumerate(line.split(",")) if j != i)
                               for line in text) + "\n")  # column f2 dropped
    fronts = sweep / "near_mopso_seed1" / "fronts.csv"
    fronts.write_bytes(b"step,index\n1,\"unterminated\n\xff\xfe")
    summ = sweep / "map1_mopso_seed1" / "summary.json"
    s = json.loads(summ.read_text())
    s["total_energy_J"] += 1.0  # disagrees with steps.csv
    summ.write_text(json.dumps(s))
    res = write_report(sweep)
    assert any(str(steps) in w and "f2" in w for w in res.warnings)
    assert any(str(fronts) in w for w in res.warnings)
    assert any("map1_mopso_seed1" in w and "total_energy_J" in w for w in res.warnings)
    got = {(r["arena"], r["algorithm"], int(r["step"])): r for r in read_csv(sweep / "steps.csv")}
    assert got[("near", "nsga2", 1)]["n"] == "2"  # the damaged steps.csv is left out
    t3 = {(r["arena"], r["algorithm"]): r for r in read_csv(sweep / "table3.csv")}
    assert t3[("near", "nsga2")]["runs"] == "3"  # its summary still counts
    assert (sweep / "fig_fronts_near.png").is_file()


def test_summary_with_missing_keys_is_incomplete(sweep):
    p = sweep / "near_mopso_seed3" / "summary.json"
    s = json.loads(p.read_text())
    del s["total_time_s"]
    s["steps"] = "two"
    p.write_text(json.dumps(s))
    res = write_report(sweep)
    assert any(str(p) in w and "total_time_s" in w for w in res.warnings)
    row = [r for r in read_csv(sweep / "runs.csv") if r["run_dir"] == "near_mopso_seed3"][0]
    assert row["status"] == "incomplete"


def test_bad_sweep_dirs_raise_report_error(tmp_path):
    with pytest.raises(ReportError, match="does not exist"):
        write_report(tmp_path / "nope")
    (tmp_path / "logs").mkdir()
    (tmp_path / "multirun.yaml").write_text("x: 1\n")
    with pytest.raises(ReportError, match="no run directories"):
        write_report(tmp_path)
    assert not (tmp_path / "report.md").exists()
    assert issubclass(ReportError, ValueError)


# ---------------------------------------------------------------------------- report.md, figures

def test_report_md_has_paper_table3_config_and_versions(reported):
    sweep, res = reported
    md = (sweep / "report.md").read_text()
    paper = md.split("## Table III as published")[1].split("\n## ")[0]
    for world, meth, e, t, n in PAPER_TABLE3:
        assert f"| {world} " in paper and f"{e:.3f}" in paper and f"{t:.2f}" in paper
        assert meth in paper and str(n) in paper
    assert "38.115" in paper and "857.94" in paper and "52.886" in paper
    assert "predicted remaining cost" in md and "E1 + E2" in md
    assert str(sweep) in md
    assert "epsilon_m" in md and "pymoo" in md and metadata.version("pymoo") in md
    assert "Seeds: 1, 2, 3" in md
    assert "fig_trajectories_map1.png" in md and "fig_fronts_near.png" in md
    assert "## Table III: NSGA-II vs MOPSO (this sweep)" in md


def test_figures_are_valid_pngs(reported):
    sweep, res = reported
    from matplotlib.image import imread

    for arena in ("map1", "near"):
        for kind in ("trajectories", "fronts"):
            p = sweep / f"fig_{kind}_{arena}.png"
            assert p in res.files
            assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            img = imread(p)
            assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
            assert img[..., :3].std() > 0.01  # not a blank image
    assert not list(sweep.glob("*.tmp"))


def test_output_is_deterministic(reported):
    sweep, _ = reported
    names = ("table3.csv", "table3.md", "steps.csv", "steps.md", "runs.csv", "report.md")
    first = {n: (sweep / n).read_bytes() for n in names}
    write_report(sweep)
    assert first == {n: (sweep / n).read_bytes() for n in names}


def test_method_names():
    assert method_name("mopso") == "MOPSO"
    assert method_name("nsga2") == "NSGA-II"
    assert method_name("mopso_tuned") == "MOPSO_TUNED"


def test_forty_runs_are_all_counted(sweep):
    # 40 runs: copy the 12 real ones under more seeds
    src = sorted(sweep.glob("*_seed*"))
    for k, d in enumerate(src * 3):
        seed = 10 + k
        s = json.loads((d / "summary.json").read_text())
        if seed - 10 >= 28:
            break
        dst = sweep / f"{s['arena']}_{s['algorithm']}_seed{seed}"
        shutil.copytree(d, dst)
        s["seed"] = seed
        (dst / "summary.json").write_text(json.dumps(s))
        (dst / ".hydra" / "overrides.yaml").unlink()
    runs, _ = load_sweep(sweep)
    assert len([r for r in runs if r.name]) == 40
    write_report(sweep)  # its time is measured by benchmarks/report_scale.py, not here
    t3 = read_csv(sweep / "table3.csv")
    assert sum(int(r["runs"]) + int(r["incomplete"]) for r in t3) == 40


def test_sweep_of_only_unidentifiable_incomplete_runs_still_reports(tmp_path):
    (tmp_path / "foo" / ".hydra").mkdir(parents=True)
    (tmp_path / "bar").mkdir()
    (tmp_path / "bar" / "recording.rrd").write_bytes(b"")
    (tmp_path / "bar" / "summary.json").write_text("[1, 2]")
    res = write_report(tmp_path)
    assert any("bar/summary.json" in w and "JSON object" in w for w in res.warnings)
    assert any(w.endswith("directory name") and "foo" in w for w in res.warnings)
    rows = read_csv(tmp_path / "runs.csv")
    assert [(r["run_dir"], r["status"]) for r in rows] == [("bar", "incomplete"),
                                                           ("foo", "incomplete")]
    assert "| foo " in (tmp_path / "report.md").read_text()


def test_reads_what_experiments_runfiles_writes(pristine, tmp_path):
    runfiles = pytest.importorskip("experiments.rundir.runfiles")
    arena = arena_from_mapping(NEAR, name="near")
    model = ModelParams()
    traj = plan(arena, NSGA2(pop_size=POP["nsga2"]), 1, PlanSettings(evaluations=300, max_steps=3),
                model=model)
    # this file's helper writes the same bytes as the pipeline's writer
    assert runfiles.steps_csv(traj) == (pristine / "near_nsga2_seed1" / "steps.csv").read_text()
    assert runfiles.fronts_csv(traj) == (pristine / "near_nsga2_seed1" /
                                         "fronts.csv").read_text()
    config = {"arena": "near", "algorithm": {"name": "nsga2"}, "seed": 1}
    summary = runfiles.summary_dict(
        traj, arena="near", algorithm="nsga2", seed=1, distance="euclidean",
        budget_evaluations=300, wall_clock_s=0.1, model=model.to_dict(),
        arena_geometry=arena.geometry(), config=config)
    runfiles.write_run(tmp_path / "near_nsga2_seed1", traj, summary)
    res = write_report(tmp_path)
    assert res.warnings == []
    row = read_csv(tmp_path / "table3.csv")[0]
    assert num(row["energy_kJ_mean"]) == pytest.approx(traj.total("f2") / 1000, rel=1e-12)
    assert row["energy_kJ_std"] == ""  # a single run has no sample std
    assert "final_pose" in read_csv(tmp_path / "runs.csv")[0]


def test_duplicate_run_is_flagged_and_not_counted_twice(sweep):
    shutil.copytree(sweep / "near_mopso_seed1", sweep / "zz_copy")
    res = write_report(sweep)
    assert any("zz_copy" in w and "near_mopso_seed1" in w for w in res.warnings)
    t3 = {(r["arena"], r["algorithm"]): r for r in read_csv(sweep / "table3.csv")}
    assert t3[("near", "mopso")]["runs"] == "3"
    dup = [r for r in read_csv(sweep / "runs.csv") if r["run_dir"] == "zz_copy"]
    assert dup and dup[0]["status"] == "duplicate"


def test_sweep_without_fronts_files_warns_once_and_keeps_tables(sweep):
    # what a clone of results/reference looks like: fronts.csv stays out of git
    for f in sweep.glob("*/fronts.csv"):
        f.unlink()
    result = write_report(sweep)
    fronts = [w for w in result.warnings if "fronts.csv" in w]
    assert len(fronts) == 1 and "missing in all" in fronts[0]
    assert (sweep / "table3.md").is_file() and (sweep / "steps.md").is_file()
    assert not list(sweep.glob("fig_fronts_*.png"))
    assert list(sweep.glob("fig_trajectories_*.png"))


def test_settings_only_some_runs_have_are_shown_as_varying(sweep):
    # an algorithm's own option must not be listed as common to all runs
    for f in sorted(sweep.glob("*/summary.json"))[:1]:
        d = json.loads(f.read_text())
        d["config"]["algorithm"]["only_here"] = 1
        f.write_text(json.dumps(d))
    write_report(sweep)
    line = next(ln for ln in (sweep / "report.md").read_text().splitlines()
                if "algorithm.only_here" in ln)
    assert "(not set)" in line and "differs between runs" in line
