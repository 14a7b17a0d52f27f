"""The report on synthetic sweeps: groups by varying config keys, baseline, statistics files,
Table III verdicts and CPU, budget and CD figures, partial reports, sweep.json's missing runs."""

from __future__ import annotations

import csv
import io
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as ss

from boxpush import ModelParams, load_arena
from boxpush.errors import InputError
from experiments import cli
from experiments.report import ReportError, compare, read_sweep, write_report
from experiments.report.stats import COLUMNS
from experiments.rundir.checksums import config_hash
from experiments.rundir.layout import FRONTS, STEPS, STEPS_COLUMNS, SUMMARY, SUMMARY_KEYS
from experiments.rundir.reading import RunFileError, check_summary
from experiments.rundir.runfiles import summary_dict, summary_json

MAP1 = load_arena("map1").geometry()
MODEL = ModelParams().to_dict()


def make_run(root: Path, name: str, *, arena: str = "map1", algorithm: str = "nsga2",
             seed: int = 0, budget: int = 1000, energy: float = 100.0, steps: int = 3,
             status: str = "reached", cpu: float | None = 0.6, baseline: str | None = None,
             distance: str = "euclidean", e12: float = 3.0, t12: float = 2.0,
             report: dict | None = None, planner: dict | None = None) -> Path:
    """A complete run directory whose summary.json agrees with its steps.csv; ``e12`` and
    ``t12`` are each step's e1 + e2 and t1 + t2, ``report`` the config's report node,
    ``planner`` more planner.* keys in its config."""
    d = root / name
    d.mkdir(parents=True)
    col = {c: i for i, c in enumerate(STEPS_COLUMNS)}
    rows = []
    for k in range(steps):
        r = [0.0] * len(STEPS_COLUMNS)
        r[col["step"]] = k + 1
        r[col["x"]], r[col["y"]] = 2.0 + k, 2.0
        r[col["x_next"]], r[col["y_next"]] = 3.0 + k, 2.0
        r[col["f2"]], r[col["f1"]] = energy / steps, 10.0 * (k + 1)
        r[col["e1"]], r[col["e2"]] = e12 / 3, 2 * e12 / 3
        r[col["t1"]], r[col["t2"]] = t12 / 4, 3 * t12 / 4
        rows.append(r)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(STEPS_COLUMNS)
    w.writerows([[int(v) if i == 0 else repr(float(v)) for i, v in enumerate(r)]
                 for r in rows])
    (d / STEPS).write_text(buf.getvalue())
    (d / FRONTS).write_text("step,index,f1,f2,alpha,d1,f_rot,f_trans,d,chosen\n"
                               "1,0,10.0,5.0,0.0,0.25,5.0,5.0,1.0,1\n")
    config = {"seed": seed, "budget": {"evaluations": budget},
              "planner": {"distance": distance, "max_steps": 30, **(planner or {})},
              "arena": {"name": arena, "bounds": MAP1["bounds"]},
              "algorithm": {"name": algorithm, "pop_size": 100}}
    if baseline is not None or report is not None:
        config["report"] = {**({"baseline": baseline} if baseline is not None else {}),
                            **(report or {})}
    summary = {
        "arena": arena, "algorithm": algorithm, "seed": seed, "status": status, "message": "",
        "steps": steps, "total_energy_J": sum(r[col["f2"]] for r in rows),
        "total_time_s": sum(r[col["f1"]] for r in rows),
        "physical_energy_J": sum(r[col["e1"]] + r[col["e2"]] for r in rows),
        "physical_time_s": sum(r[col["t1"]] + r[col["t2"]] for r in rows),
        "min_clearance_m": 0.1, "evaluations": budget * steps, "wall_clock_s": 1.0,
        "distance": distance, "budget_evaluations": budget, "model": MODEL,
        "arena_geometry": MAP1, "versions": {"python": "3.11"}, "config": config,
        "config_hash": config_hash(config), "planning_cpu_s": cpu,
        "final_pose": [5.0, 2.0, 0.0]}
    (d / SUMMARY).write_text(summary_json(summary))
    return d


ENERGY = {"nsga2": 100.0, "mopso": 104.0, "smsemoa": 99.0}


def budget_sweep(root: Path, seeds: int = 5, algorithms: tuple[str, ...] = tuple(ENERGY)) -> Path:
    """map1 x algorithms x budgets 1000, 10000 x seeds; energies spread per seed."""
    for alg in algorithms:
        e = ENERGY[alg]
        for budget in (1000, 10000):
            for s in range(seeds):
                make_run(root, f"map1_{alg}_seed{s}_evaluations={budget}", algorithm=alg,
                         seed=s, budget=budget, energy=e + 0.5 * s + budget / 1e4,
                         cpu=(0.2 if alg == "mopso" else 0.7) * (1 + s / 10),
                         status="reached" if (alg, s) != ("smsemoa", 0) else "stuck")
    return root


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def budget_report(tmp_path_factory):
    root = budget_sweep(tmp_path_factory.mktemp("budget") / "sweep")
    return root, write_report(root)


def test_group_keys_are_the_varying_config_keys(budget_report):
    root, _ = budget_report
    sweep = read_sweep(root)
    # seed, algorithm.* and the arena's own keys never form groups; the budget does
    assert sweep.group_keys == ["arena", "budget.evaluations"]
    t3 = read_csv(root / "table3.csv")
    assert list(t3[0])[:4] == ["arena", "budget.evaluations", "algorithm", "method"]
    assert [(r["budget.evaluations"], r["algorithm"]) for r in t3] == [
        (b, a) for b in ("1000", "10000") for a in ("nsga2", "mopso", "smsemoa")]


def _u(x, y, axis=-1):
    return ss.mannwhitneyu(x, y, axis=axis).statistic


def test_stats_csv_columns_and_values_against_scipy(budget_report):
    root, _ = budget_report
    rows = read_csv(root / "stats.csv")
    assert list(rows[0]) == [*COLUMNS, "arena", "budget.evaluations"]
    summaries = [json.loads(p.read_text()) for p in sorted(root.glob("*/summary.json"))]
    ps: dict[str, list[tuple[int, float]]] = {}
    for i, row in enumerate(rows):
        mine = [s for s in summaries if s["algorithm"] == row["algorithm"]
                and str(s["budget_evaluations"]) == row["budget.evaluations"]]
        base = [s for s in summaries if s["algorithm"] == "nsga2"
                and str(s["budget_evaluations"]) == row["budget.evaluations"]]
        if row["metric"] == "success":
            sx = sum(s["status"] == "reached" for s in mine)
            sy = sum(s["status"] == "reached" for s in base)
            want = ss.fisher_exact([[sx, len(mine) - sx], [sy, len(base) - sy]]).pvalue
            assert row["U"] == "" and row["a12"] == "" and row["test"] == "Fisher exact"
        else:
            metric = row["metric"].removesuffix("_all_runs")
            every = row["metric"].endswith("_all_runs")  # a failed run counted as +inf
            x = [s[metric] if s["status"] == "reached" else math.inf for s in mine
                 if every or s["status"] == "reached"]
            y = [s[metric] if s["status"] == "reached" else math.inf for s in base
                 if every or s["status"] == "reached"]
            assert (int(row["n"]), int(row["n_baseline"])) == (len(x), len(y))
            res = ss.permutation_test((np.array(x), np.array(y)), _u,
                                      permutation_type="independent", n_resamples=np.inf)
            want = res.pvalue
            assert float(row["U"]) == pytest.approx(_u(x, y))
            assert float(row["a12"]) == pytest.approx(_u(x, y) / (len(x) * len(y)))
        assert float(row["p"]) == pytest.approx(want, rel=1e-9)
        if row["family"] != "none (no variation)":
            ps.setdefault(row["family"], []).append((i, want))
    # the declared family (conf: the paper's claim) holds mopso's totals at 10,000 only
    conf = [rows[i] for i, _ in ps["confirmatory"]]
    claim = {("mopso", "total_energy_J", "10000"), ("mopso", "total_time_s", "10000")}
    got = {(r["algorithm"], r["metric"], r["budget.evaluations"]) for r in conf}
    # a comparison of two equal constants is in no family, the claim's included
    none = {(r["algorithm"], r["metric"], r["budget.evaluations"]) for r in rows
            if r["family"] == "none (no variation)"}
    assert got and got == claim - none
    # Holm by hand within each family
    for fam, items in ps.items():
        assert fam == "confirmatory" or fam.startswith("exploratory: ")
        p_raw = np.asarray([p for _, p in items])
        order = np.argsort(p_raw, kind="stable")
        adj = np.maximum.accumulate(np.minimum(1, (len(p_raw) - np.arange(len(p_raw)))
                                               * p_raw[order]))
        want_holm = np.empty(len(p_raw))
        want_holm[order] = adj
        assert [float(rows[i]["p_holm"]) for i, _ in items] == pytest.approx(
            want_holm.tolist(), rel=1e-9), fam
    # smsemoa's stuck run is out of the continuous metrics but counted in success
    e = [r for r in rows if r["algorithm"] == "smsemoa" and r["metric"] == "total_energy_J"]
    assert {r["n"] for r in e} == {"4"}
    s = [r for r in rows if r["algorithm"] == "smsemoa" and r["metric"] == "success"]
    assert {r["n"] for r in s} == {"5"} and {r["median"] for r in s} == {"0.8"}
    # every primary endpoint also over every run (the stuck one ranked worst)
    assert {f"{m}_all_runs" for m in ("total_energy_J", "total_time_s", "physical_energy_J",
                                       "physical_time_s")} <= {r["metric"] for r in rows}
    md = (root / "stats.md").read_text()
    assert "### arena = map1, budget.evaluations = 1000" in md and "Friedman" in md
    assert "## The confirmatory family" in md and "Bayesian signed-rank" in md


def test_table3_verdicts_and_cpu_per_step(budget_report):
    root, _ = budget_report
    t3 = {(r["budget.evaluations"], r["algorithm"]): r for r in read_csv(root / "table3.csv")}
    stats = {(r["budget.evaluations"], r["algorithm"], r["metric"]): r
             for r in read_csv(root / "stats.csv")}
    for (budget, alg), row in t3.items():
        if alg == "nsga2":
            assert row["verdict_total_energy_J"] == "baseline"
            continue
        st = stats[(budget, alg, "total_energy_J")]
        p = float(st["p_holm"])
        if p < 0.05:
            word = "worse" if float(st["a12"]) > 0.5 else "better"
        else:
            word = "equivalent" if float(st["p_tost_holm"]) < 0.05 else "inconclusive"
        tag = "(C)" if st["family"] == "confirmatory" else "(E)"
        text = row["verdict_total_energy_J"]
        assert text.startswith(f"{word}, {float(st['shift_pct']):+.1f} % [") and \
            text.endswith(f"p_holm {p:.3f} {tag}") or p < 0.001, text
    # mopso's energies are all above nsga2's: A12 = 1 (large)
    assert float(stats[("1000", "mopso", "total_energy_J")]["a12"]) == 1.0
    # planning CPU s per step: mean over the runs of planning_cpu_s / steps, by hand
    cpu = [0.2 * (1 + s / 10) / 3 for s in range(5)]
    assert float(t3[("1000", "mopso")]["planning_cpu_s_per_step_mean"]) == pytest.approx(
        np.mean(cpu), rel=1e-12)
    assert float(t3[("1000", "mopso")]["planning_cpu_s_per_step_std"]) == pytest.approx(
        np.std(cpu, ddof=1), rel=1e-9)
    md = (root / "table3.md").read_text()
    assert "CPU s / step" in md and "| Total energy vs NSGA-II (paper: sum of f2) " in md
    assert "| budget.evaluations" in md.replace("  ", " ")


def test_budget_and_cd_figures_and_ranks(budget_report):
    root, res = budget_report
    from matplotlib.image import imread

    names = {p.name for p in res.files}
    assert "fig_budget_map1.png" in names and "ranks.csv" in names
    assert {"fig_cd.png", "fig_profiles.png", "profiles.csv", "across.csv"} <= names
    for n in ("fig_budget_map1.png", "fig_cd.png", "fig_profiles.png"):
        img = imread(root / n)
        assert img[..., :3].std() > 0.01
    ranks = [r for r in read_csv(root / "ranks.csv") if r["metric"] == "total_energy_J"]
    # blocks: the problems (arena x budget), each algorithm's median over its reached seeds
    assert {r["problems"] for r in ranks} == {"2"}
    # smsemoa is the cheapest in every block, mopso the dearest: ranks 1, 3
    mean = {r["algorithm"]: float(r["mean_rank"]) for r in ranks}
    assert mean == {"smsemoa": 1.0, "nsga2": 2.0, "mopso": 3.0}
    report = (root / "report.md").read_text()
    assert "fig_budget_map1.png" in report


def test_baseline_from_argument_and_from_config(tmp_path):
    root = budget_sweep(tmp_path / "s", seeds=3, algorithms=("nsga2", "mopso"))
    write_report(root, baseline="mopso")
    rows = read_csv(root / "stats.csv")
    assert {r["baseline"] for r in rows} == {"mopso"}
    assert {r["algorithm"] for r in rows} == {"nsga2"}
    assert read_csv(root / "table3.csv")[0]["algorithm"] == "mopso"  # the baseline first
    assert "rel_energy_kJ_vs_mopso_pct" in read_csv(root / "table3.csv")[0]
    # report.baseline in the runs' config
    root2 = tmp_path / "s2"
    for alg in ("nsga2", "mopso"):
        for s in range(3):
            make_run(root2, f"map1_{alg}_seed{s}", algorithm=alg, seed=s, baseline="mopso",
                     energy=ENERGY[alg] + s)
    write_report(root2)
    assert {r["baseline"] for r in read_csv(root2 / "stats.csv")} == {"mopso"}
    assert read_sweep(root2).group_keys == ["arena"]  # report.* is not a group key


def test_unknown_baseline_is_one_error_and_writes_nothing(tmp_path, capsys):
    root = budget_sweep(tmp_path / "s", seeds=2)
    with pytest.raises(InputError) as err:
        write_report(root, baseline="nsga3")
    assert err.value.key == "report.baseline" and "mopso, nsga2, smsemoa" in err.value.rule
    assert not (root / "report.md").exists() and not (root / "stats.csv").exists()
    assert cli.main(["report", str(root), "--baseline", "nsga3"]) == 2
    out, errtext = capsys.readouterr()
    assert errtext == ("error: --baseline=nsga3: must be one of the sweep's algorithms: "
                       "mopso, nsga2, smsemoa\n")
    assert out == "" and not (root / "report.md").exists()
    assert cli.main(["report", str(root), "--baseline"]) == 2
    assert cli.main(["report", str(root), "--baseline=mopso"]) == 0
    assert {r["baseline"] for r in read_csv(root / "stats.csv")} == {"mopso"}


def test_default_baseline_absent_skips_the_statistics(tmp_path):
    root = tmp_path / "s"
    for alg in ("mopso", "mopso_tuned"):
        for s in range(2):
            make_run(root, f"map1_{alg}_seed{s}", algorithm=alg, seed=s)
    res = write_report(root)
    assert any("No statistics" in w and "--baseline" in w for w in res.warnings)
    assert read_csv(root / "stats.csv") == []
    assert (root / "stats.csv").read_text().startswith(",".join(COLUMNS))
    assert "No statistics" in (root / "report.md").read_text()


def test_partial_report_is_marked_at_the_top(tmp_path, budget_report):
    root = budget_sweep(tmp_path / "s", seeds=2, algorithms=("nsga2", "mopso"))
    write_report(root, partial=True)
    first = (root / "report.md").read_text().splitlines()[0]
    assert first.startswith("**PARTIAL report") and "interrupted" in first
    assert (budget_report[0] / "report.md").read_text().startswith("# Sweep report")


def test_sweep_json_counts_missing_runs_and_names_the_command(tmp_path):
    root = tmp_path / "s"
    jobs = []
    for alg in ("nsga2", "mopso"):
        for s in range(3):
            name = f"map1_{alg}_seed{s}"
            jobs.append({"name": name, "overrides": [f"algorithm={alg}", f"seed={s}"]})
            if (alg, s) == ("mopso", 2):
                continue  # never started
            d = make_run(root, name, algorithm=alg, seed=s)
            if (alg, s) == ("mopso", 1):
                (d / "summary.json").unlink()  # died before its summary
    command = "python -m experiments run -m seed=0..2 arena=map1 hydra.sweep.dir=" + str(root)
    (root / "sweep.json").write_text(json.dumps({"command": command, "jobs": jobs}))
    write_report(root)
    md = (root / "report.md").read_text()
    assert ("Expected runs (sweep.json): 6; complete: 4; not complete: 2 (never started: 1; "
            "started but without a complete summary.json: 1).") in md
    assert f"`{command}`" in md
    status = {r["run_dir"] or "missing": r["status"] for r in read_csv(root / "runs.csv")}
    assert status["map1_mopso_seed1"] == "incomplete" and status["missing"] == "missing"
    missing = [r for r in read_csv(root / "runs.csv") if r["status"] == "missing"]
    assert [(r["algorithm"], r["seed"]) for r in missing] == [("mopso", "2")]
    # all complete: no command to finish
    (root / "sweep.json").write_text(json.dumps({"command": command, "jobs": jobs[:3]}))
    write_report(root)
    md = (root / "report.md").read_text()
    assert "complete: 3; not complete: 0" in md and "Finish the sweep" not in md


def test_same_seed_in_two_budgets_is_not_a_duplicate(tmp_path):
    root = tmp_path / "s"
    make_run(root, "map1_nsga2_seed0", budget=1000)
    make_run(root, "map1_nsga2_seed0_evaluations=2000", budget=2000)
    res = write_report(root)
    assert not any("same config" in w for w in res.warnings)
    assert [r["status"] for r in read_csv(root / "runs.csv")] == ["reached", "reached"]


def test_two_varying_keys_and_numeric_order(tmp_path):
    root = tmp_path / "s"
    for budget in (10000, 2000):
        for dist in ("geodesic", "euclidean"):
            for alg in ("nsga2", "mopso"):
                make_run(root, f"map1_{alg}_seed0_{budget}_{dist}", algorithm=alg,
                         budget=budget, distance=dist)
    write_report(root)
    rows = read_csv(root / "table3.csv")
    assert list(rows[0])[:3] == ["arena", "budget.evaluations", "planner.distance"]
    assert [(r["budget.evaluations"], r["planner.distance"]) for r in rows[::2]] == [
        ("2000", "euclidean"), ("2000", "geodesic"), ("10000", "euclidean"),
        ("10000", "geodesic")]  # 2000 before 10000: numbers in numeric order


def test_compare_is_exported_and_reports_still_raise_report_error(tmp_path):
    import pandas as pd

    df = pd.DataFrame({"algorithm": ["a", "b"], "m": [1.0, 2.0]})
    assert math.isnan(compare(df, metrics=["m"], group_keys=[], baseline="a")["p"][0]) is False
    with pytest.raises(ReportError):
        write_report(tmp_path / "nope")


def test_report_settings_do_not_change_the_config_hash():
    config = {"seed": 0, "algorithm": {"name": "nsga2"}}
    with_report = {**config, "report": {"baseline": "mopso"}}
    # a report setting must not make complete runs look like another config on resume
    assert config_hash(with_report) == config_hash(config)
    assert config_hash({**config, "seed": 1}) != config_hash(config)


def test_summary_dict_carries_planning_cpu_after_the_required_keys():
    from pymoo.algorithms.moo.nsga2 import NSGA2

    from boxpush import PlanSettings, plan

    arena = load_arena("map1")
    traj = plan(arena, NSGA2(pop_size=10), 0, PlanSettings(evaluations=20, max_steps=1))
    s = summary_dict(traj, arena="map1", algorithm="nsga2", seed=0, distance="euclidean",
                        budget_evaluations=20, wall_clock_s=0.1, model=MODEL,
                        arena_geometry=MAP1, config={"seed": 0}, planning_cpu_s=1.25)
    assert tuple(s)[:len(SUMMARY_KEYS)] == SUMMARY_KEYS
    assert s["planning_cpu_s"] == 1.25 and check_summary(s) is s
    bad = {**s, "planning_cpu_s": -1.0}
    with pytest.raises(RunFileError, match="planning_cpu_s"):
        check_summary(bad)


def test_run_command_refuses_a_baseline_that_is_not_swept(capsys):
    code = cli.main(["run", "-m", "seed=0", "arena=map1", "algorithm=mopso",
                     "report.baseline=nsga2"])
    err = capsys.readouterr().err
    assert code == 2
    assert err == "error: report.baseline=nsga2: must be one of the sweep's algorithms: mopso\n"


def test_reference_report_keeps_table3_and_steps(tmp_path):
    """The report of results/reference keeps the committed Table III, step tables and
    statistics (new columns only after the old ones)."""
    ref = Path(__file__).resolve().parents[1] / "results" / "reference"
    dst = tmp_path / "reference"
    shutil.copytree(ref, dst, ignore=shutil.ignore_patterns("*.png", "*.md"))
    write_report(dst)
    for name in ("table3.csv", "steps.csv", "runs.csv", "stats.csv"):
        old, new = read_csv(ref / name), read_csv(dst / name)
        assert len(old) == len(new)
        assert list(new[0])[:len(old[0])] == list(old[0]), name
        assert [{k: r[k] for k in o} for r, o in zip(new, old, strict=True)] == old, name
    # the verdict column of Table III says what stats.csv holds (map2's energy: worse, in
    # the confirmatory family)
    stats = {(r["arena"], r["metric"]): r for r in read_csv(dst / "stats.csv")}
    e = stats[("map2", "total_energy_J")]
    assert e["family"] == "confirmatory"
    shown = f"{e['verdict']}, {float(e['shift_pct']):+.1f} % ["
    assert shown in (dst / "table3.md").read_text()


def test_a_key_older_runs_lack_is_the_schema_default_so_they_form_one_group(tmp_path):
    root = tmp_path / "sweep"
    for alg in ("nsga2", "mopso"):
        # seed 0 made before planner.decision existed, seed 1 after (at its default)
        make_run(root, f"map1_{alg}_seed0", algorithm=alg, seed=0,
                 energy=ENERGY[alg])
        make_run(root, f"map1_{alg}_seed1", algorithm=alg, seed=1, energy=ENERGY[alg] + 1,
                 planner={"decision": "front", "decision_scale": None})
    sweep = read_sweep(root)
    assert sweep.group_keys == ["arena"]
    old = next(r for r in sweep.runs if r.name == "map1_nsga2_seed0")
    assert old.summary["config"]["planner"]["decision"] == "front"
    assert old.summary["config"]["planner"]["decision_scale"] is None
    # the file on disk is not touched
    assert "decision" not in json.loads((root / old.name / SUMMARY).read_text())["config"][
        "planner"]
    write_report(root)
    t3 = read_csv(root / "table3.csv")
    assert [r["algorithm"] for r in t3] == ["nsga2", "mopso"]
    assert all(r["runs"] == "2" for r in t3), t3
    report = (root / "report.md").read_text()
    row = next(line for line in report.splitlines() if "| planner.decision " in line)
    assert "front" in row and "differs" not in row and "not set" not in row
    # another value of the key is a group of its own; the older runs are in the default's
    make_run(root, "map1_nsga2_seed2_decision=fixed", seed=2,
             planner={"decision": "fixed", "decision_scale": None})
    sweep = read_sweep(root)
    assert sweep.group_keys == ["arena", "planner.decision"]
    assert {r.name: r.group["planner.decision"] for r in sweep.runs if r.finished} == {
        "map1_nsga2_seed0": "front", "map1_nsga2_seed1": "front", "map1_mopso_seed0": "front",
        "map1_mopso_seed1": "front", "map1_nsga2_seed2_decision=fixed": "fixed"}


def test_an_older_run_and_a_newer_one_of_the_same_config_are_duplicates(tmp_path):
    root = tmp_path / "sweep"
    make_run(root, "map1_nsga2_seed0")
    make_run(root, "map1_nsga2_seed0_decision=front", planner={"decision": "front",
                                                              "decision_scale": None})
    sweep = read_sweep(root)
    assert [r.status for r in sweep.runs] == ["reached", "duplicate"]


def test_a_folder_of_older_runs_only_reads_as_before(tmp_path):
    from experiments.report.schema_defaults import fill_missing_defaults

    root = tmp_path / "sweep"
    for s in range(2):
        make_run(root, f"map1_nsga2_seed{s}", seed=s)
    sweep = read_sweep(root)
    assert all("decision" not in r.summary["config"]["planner"] for r in sweep.runs)
    assert fill_missing_defaults(sweep.runs) == []
