"""Physical energy and time as primary endpoints: Table III's verdict cells and relative
differences, stats.md's summary and table3.tex, against scipy and the shift by hand."""

from __future__ import annotations

import itertools
import json
import math
import statistics
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as ss

from experiments.report import write_report
from experiments.report.latex import escape
from test_report_groups import make_run, read_csv

SEEDS = range(8)
# per arena and algorithm: each step's e1 + e2 and t1 + t2 at seed 0 (then + a step per seed)
E12 = {("map1", "nsga2"): 300.0, ("map1", "mopso"): 280.0,
       ("map2", "nsga2"): 300.0, ("map2", "mopso"): 296.0}
T12 = {("map1", "nsga2"): 7.0, ("map1", "mopso"): 7.1,
       ("map2", "nsga2"): 7.0, ("map2", "mopso"): 9.0}
PHYSICAL = ("physical_energy_J", "physical_time_s")
FOUR = {"confirmatory": {
    "algorithms": ["mopso"],
    "metrics": ["total_energy_J", "total_time_s", "physical_energy_J", "physical_time_s"],
    "where": {"arena": ["map1", "map2"], "budget": {"evaluations": [10000]},
              "planner": {"distance": ["euclidean"]}}}}


def physical_sweep(root: Path, report: dict | None = None) -> Path:
    """map1, map2 x nsga2, mopso x 8 seeds at the paper's budget, physical costs that vary."""
    for arena, alg in E12:
        for s in SEEDS:
            make_run(root, f"{arena}_{alg}_seed{s}", arena=arena, algorithm=alg, seed=s,
                     budget=10000, energy=100.0 + 0.7 * s + (0.2 if alg == "mopso" else 0.0),
                     e12=E12[arena, alg] + 2.3 * s, t12=T12[arena, alg] + 0.31 * s,
                     report=report)
    return root


@pytest.fixture(scope="module")
def default_report(tmp_path_factory) -> Path:
    root = physical_sweep(tmp_path_factory.mktemp("physical") / "sweep")
    write_report(root)
    return root


@pytest.fixture(scope="module")
def declared_report(tmp_path_factory) -> Path:
    root = physical_sweep(tmp_path_factory.mktemp("declared") / "sweep", FOUR)
    write_report(root)
    return root


def samples(root: Path, arena: str, alg: str, metric: str) -> list[float]:
    return [json.loads(p.read_text())[metric]
            for p in sorted(root.glob(f"{arena}_{alg}_seed*/summary.json"))]


def moses_k(n: int, m: int, alpha: float = 0.05) -> int:
    """1 + the largest c with P(U <= c) <= alpha / 2, U's null law counted over every split."""
    counts: dict[int, int] = {}
    for idx in itertools.combinations(range(1, n + m + 1), n):
        u = sum(idx) - n * (n + 1) // 2
        counts[u] = counts.get(u, 0) + 1
    total, below, c = math.comb(n + m, n), 0, -1
    for u in sorted(counts):
        if (below + counts[u]) / total > alpha / 2:
            break
        below += counts[u]
        c = u
    return c + 1


def holm(p: list[float]) -> list[float]:
    order = sorted(range(len(p)), key=lambda i: p[i])
    out, running = [0.0] * len(p), 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(p) - rank) * p[i]))
        out[i] = running
    return out


def expected_cells(root: Path, metric: str, family: list[tuple[str, str]],
                   tag: str) -> dict[str, str]:
    """The verdict cell of every (arena, metric) in ``family`` (the comparisons that Holm
    adjusts together), from scipy's exact U test and the Hodges-Lehmann shift by hand."""
    raw, tost, parts = [], [], []
    for arena, m in family:
        x, y = samples(root, arena, "mopso", m), samples(root, arena, "nsga2", m)
        assert len(set(x) | set(y)) == len(x) + len(y)  # no ties: scipy's exact law holds
        res = ss.mannwhitneyu(x, y, alternative="two-sided", method="exact")
        raw.append(res.pvalue)
        margin = 0.01 * abs(statistics.median(y))
        tost.append(max(
            ss.mannwhitneyu(x, [v - margin for v in y], alternative="greater",
                            method="exact").pvalue,
            ss.mannwhitneyu(x, [v + margin for v in y], alternative="less",
                            method="exact").pvalue))
        d = sorted(a - b for a in x for b in y)
        k = moses_k(len(x), len(y))
        base = abs(statistics.median(y))
        pct = [100 * v / base for v in (statistics.median(d), d[k - 1], d[len(d) - k])]
        parts.append((arena, m, res.statistic / (len(x) * len(y)), pct))
    p_holm, p_tost_holm = holm(raw), holm(tost)
    cells = {}
    for (arena, m, a12, pct), p, p_eq in zip(parts, p_holm, p_tost_holm, strict=True):
        if p < 0.05:
            word = "worse" if a12 > 0.5 else "better"
        else:
            word = "equivalent" if p_eq < 0.05 else "inconclusive"
        p_text = "< 0.001" if p < 0.001 else f"{p:.3f}"
        if m == metric:
            cells[arena] = (f"{word}, {pct[0]:+.1f} % [{pct[1]:+.1f}, {pct[2]:+.1f}], "
                            f"p_holm {p_text} ({tag})")
    return cells


def test_moses_k_matches_the_printed_table():
    # two-sided 5 % critical values of U (8 vs 8: 13; 10 vs 10: 23), plus one
    assert moses_k(8, 8) == 14 and moses_k(6, 5) == 4


@pytest.mark.parametrize("metric", PHYSICAL)
def test_physical_verdict_cells_against_scipy(default_report, metric):
    """The default family (the paper's claim) leaves the physical endpoints exploratory:
    Holm over both arenas of the metric, tagged (E)."""
    t3 = {(r["arena"], r["algorithm"]): r for r in read_csv(default_report / "table3.csv")}
    want = expected_cells(default_report, metric, [("map1", metric), ("map2", metric)], "E")
    for arena in ("map1", "map2"):
        assert t3[arena, "nsga2"][f"verdict_{metric}"] == "baseline"
        assert t3[arena, "mopso"][f"verdict_{metric}"] == want[arena]
    # map1's physical energy: every MOPSO run below every NSGA-II run; map2's physical time:
    # MOPSO's mostly above
    first = {"physical_energy_J": ("map1", "better, "), "physical_time_s": ("map2", "worse, ")}
    arena, word = first[metric]
    assert want[arena].startswith(word)


def test_physical_relative_differences_by_hand(default_report):
    t3 = {(r["arena"], r["algorithm"]): r for r in read_csv(default_report / "table3.csv")}
    for arena in ("map1", "map2"):
        for stem, metric in (("physical_energy_kJ", "physical_energy_J"),
                             ("physical_time_s", "physical_time_s")):
            x = np.mean(samples(default_report, arena, "mopso", metric))
            y = np.mean(samples(default_report, arena, "nsga2", metric))
            got = t3[arena, "mopso"][f"rel_{stem}_vs_nsga2_pct"]
            assert float(got) == pytest.approx(100 * (x - y) / y, rel=1e-9)
            assert t3[arena, "nsga2"][f"rel_{stem}_vs_nsga2_pct"] == ""


def test_table3_columns_keep_the_old_ones_first(default_report):
    cols = list(read_csv(default_report / "table3.csv")[0])
    old = ["verdict_total_energy_J", "verdict_total_time_s", "collision_rate",
           "perceived_energy_gap_pct_mean"]
    assert cols[-len(old) - 4:-4] == old
    assert cols[-4:] == ["rel_physical_energy_kJ_vs_nsga2_pct",
                         "rel_physical_time_s_vs_nsga2_pct",
                         "verdict_physical_energy_J", "verdict_physical_time_s"]


def test_markdown_and_tex_show_the_four_endpoints_in_order(default_report):
    t3 = {(r["arena"], r["algorithm"]): r for r in read_csv(default_report / "table3.csv")}
    md = (default_report / "table3.md").read_text()
    header = next(line for line in md.splitlines() if line.startswith("| World map"))
    heads = ["Total energy vs NSGA-II (paper: sum of f2)",
             "Total time vs NSGA-II (paper: sum of f1)",
             "Physical energy vs NSGA-II (E1 + E2)", "Physical time vs NSGA-II (t1 + t2)"]
    where = [header.index(h) for h in heads]
    assert where == sorted(where)
    rel = [line for line in md.splitlines() if line.startswith("| World map")][1]
    where = [rel.index(f"{h} vs NSGA-II") for h in
             ("Total energy", "Total time", "Steps", "Physical energy", "Physical time")]
    assert where == sorted(where)
    tex = (default_report / "table3.tex").read_text()
    stats_md = (default_report / "stats.md").read_text()
    summary = stats_md.split("## Primary endpoints", 1)[1].split("\n## ", 1)[0]
    for arena in ("map1", "map2"):
        for metric in ("total_energy_J", "total_time_s", *PHYSICAL):
            cell = t3[arena, "mopso"][f"verdict_{metric}"]
            assert cell and f"| {cell} " in md and escape(cell) in tex
            assert f"| {cell} " in summary
    for h in heads:
        assert escape(h) in tex
    # the counts over the groups: map1's physical energy is better
    row = next(line for line in summary.splitlines() if "| Physical energy (E1 + E2) " in line)
    better = sum(t3[a, "mopso"]["verdict_physical_energy_J"].startswith("better")
                 for a in ("map1", "map2"))
    assert [c.strip() for c in row.strip("|").split("|")][2] == str(better)


@pytest.mark.parametrize("metric", PHYSICAL)
def test_a_declared_family_makes_them_confirmatory(declared_report, metric):
    """conf/experiment/confirmatory.yaml's declaration: the four endpoints on both arenas in
    one family (total time is a constant here, so in none), Holm over all of them, (C)."""
    family = [(a, m) for m in ("total_energy_J", *PHYSICAL) for a in ("map1", "map2")]
    want = expected_cells(declared_report, metric, family, "C")
    t3 = {(r["arena"], r["algorithm"]): r for r in read_csv(declared_report / "table3.csv")}
    fams = {(r["arena"], r["metric"]): r["family"]
            for r in read_csv(declared_report / "stats.csv") if r["algorithm"] == "mopso"}
    assert {k for k, f in fams.items() if f == "confirmatory"} == set(family)
    for arena in ("map1", "map2"):
        assert t3[arena, "mopso"][f"verdict_{metric}"] == want[arena]
