"""The equal-CPU budgets: the calibration table's interpolation, budget.equal_cpu's composition
(its bad values: test_cli.py), and the report's groups of an equal-CPU sweep."""

from __future__ import annotations

import csv
import json

import pandas as pd

from experiments.config.equal_cpu import TABLE, budget_at, levels, reference_budget, table_rows
from experiments.report import read_sweep, write_report
from experiments.rundir.checksums import config_hash
from experiments.rundir.layout import SUMMARY
from experiments.rundir.runfiles import summary_json
from test_report_groups import make_run


def _committed() -> dict[str, dict[str, int]]:
    """The committed table read with csv alone (not through the module under test)."""
    out: dict[str, dict[str, int]] = {}
    with open(TABLE, newline="") as fh:
        for row in csv.DictReader(fh):
            out.setdefault(row["level"], {})[row["algorithm"]] = int(row["evaluations"])
    return out


def test_budget_at_hand_worked():
    # CPU proportional to evaluations: 0.2 s lies at 2,000 between 1,000 and 4,000
    assert budget_at([1000, 4000], [0.1, 0.4], 0.2) == 2000
    # a decade of evaluations per decade of CPU: 0.3 s -> 10^(3 + log10 3) = 3,000
    assert budget_at([1000, 10000], [0.1, 1.0], 0.3) == 3000
    # CPU ~ evaluations^0.5 between the points: 0.2 s -> 1,000 * 2^2 = 4,000
    assert budget_at([1000, 16000], [0.1, 0.4], 0.2) == 4000
    # rounded to whole generations of 100: 1,540 -> 1,500, 1,560 -> 1,600
    assert budget_at([1000, 2000], [0.1, 0.2], 0.154) == 1500
    assert budget_at([1000, 2000], [0.1, 0.2], 0.156) == 1600
    # outside the measured range: no budget (no extrapolation)
    assert budget_at([1000, 2000], [0.1, 0.2], 0.5) is None
    assert budget_at([1000, 2000], [0.1, 0.2], 0.05) is None
    # the order of the points does not matter
    assert budget_at([4000, 1000], [0.4, 0.1], 0.2) == 2000


def test_table_rows_levels_and_reference():
    curves = {"nsga2": {1000: 0.2, 2000: 0.4},
              "mopso": {10000: 0.05, 20000: 0.1, 40000: 0.2, 80000: 0.4},
              "slow": {1000: 0.3, 2000: 0.6}}
    rows = table_rows(curves, "nsga2", [1000, 2000])
    got = {(r["level"], r["algorithm"]): r["evaluations"] for r in rows}
    assert got == {("nsga2@1000", "mopso"): 40000, ("nsga2@1000", "nsga2"): 1000,
                   ("nsga2@2000", "mopso"): 80000, ("nsga2@2000", "nsga2"): 2000,
                   ("nsga2@2000", "slow"): 1300}  # 0.4 s: 1000 * 2^(log2(4/3)) = 1333
    assert ("nsga2@1000", "slow") not in got  # 0.2 s is below its measured range


def test_composed_budget_is_the_tables(compose_cfg):
    table = _committed()
    assert table, "conf/equal_cpu.csv is empty"
    assert levels() == table
    for level, budgets in table.items():
        for alg, want in budgets.items():
            cfg = compose_cfg("+experiment=equal_cpu", f"budget.equal_cpu={level}",
                              f"algorithm={alg}")
            assert cfg.budget.evaluations == want
            assert cfg.budget.equal_cpu == level


def test_equal_cpu_sweep_groups_across_budgets(tmp_path):
    """Runs at one equal-CPU level are one group although their evaluations differ; two
    levels are two groups."""
    for level, budgets in (("nsga2@1000", {"nsga2": 1000, "mopso": 20000}),
                           ("nsga2@2000", {"nsga2": 2000, "mopso": 40000})):
        for alg, b in budgets.items():
            for seed in range(2):
                d = make_run(tmp_path, f"map1_{alg}_seed{seed}_{level}", algorithm=alg,
                             seed=seed, budget=b)
                s = json.loads((d / SUMMARY).read_text())
                s["config"]["budget"]["equal_cpu"] = level
                s["config_hash"] = config_hash(s["config"])
                (d / SUMMARY).write_text(summary_json(s))
    sweep = read_sweep(tmp_path)
    assert sweep.group_keys == ["arena", "budget.equal_cpu"]
    groups = {sweep.group_of(r) for r in sweep.runs}
    assert groups == {("map1", "nsga2@1000"), ("map1", "nsga2@2000")}


def test_reference_budget():
    assert reference_budget("nsga2@10000") == 10000
    assert reference_budget("my@alg@500") == 500
    assert reference_budget("nsga2") is None and reference_budget("nsga2@x") is None


def test_declared_budget_reads_an_equal_cpu_group_at_its_level(tmp_path):
    """A family declared at budget.evaluations 10000 takes the equal-CPU group nsga2@10000
    (whose optimisers run other evaluations) and not the group nsga2@1000."""
    confirmatory = {"algorithms": ["mopso"], "metrics": ["total_energy_J"],
                    "where": {"arena": ["map1"], "budget": {"evaluations": [10000]}}}
    for level, budgets in (("nsga2@1000", {"nsga2": 1000, "mopso": 20000}),
                           ("nsga2@10000", {"nsga2": 10000, "mopso": 200000})):
        for alg, b in budgets.items():
            for seed in range(4):
                d = make_run(tmp_path, f"map1_{alg}_seed{seed}_{level}", algorithm=alg,
                             seed=seed, budget=b, energy=100.0 + seed + (alg == "mopso"))
                s = json.loads((d / SUMMARY).read_text())
                s["config"]["budget"]["equal_cpu"] = level
                s["config"]["report"] = {"baseline": "nsga2", "confirmatory": confirmatory}
                s["config_hash"] = config_hash(s["config"])
                (d / SUMMARY).write_text(summary_json(s))
    write_report(tmp_path)
    stats = pd.read_csv(tmp_path / "stats.csv")
    rows = stats[stats["metric"] == "total_energy_J"].set_index("budget.equal_cpu")
    assert rows.loc["nsga2@10000", "family"] == "confirmatory"
    assert rows.loc["nsga2@1000", "family"] == "exploratory: total_energy_J"
