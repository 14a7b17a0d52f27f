"""experiments.report.stats against scipy/statsmodels computed here and hand-worked cases."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as ss
from statsmodels.stats.multitest import multipletests

from boxpush.errors import InputError
from experiments.report.stats import (
    COLUMNS,
    a12,
    compare,
    fisher,
    holm,
    magnitude,
    mann_whitney,
    rank_comparison,
    verdict,
)

METRICS = ["total_energy_J", "steps", "success"]


def pairwise_a12(x, y) -> float:
    """A12 by counting every pair (the definition), independent of ranks."""
    wins = sum((a > b) + 0.5 * (a == b) for a, b in itertools.product(x, y))
    return wins / (len(x) * len(y))


# ---------------------------------------------------------------------------- hand-worked

def test_hand_worked_exact_u():
    # x entirely below y: U = 0; exact two-sided p = 2 * 1 / C(5, 2) = 0.2
    u, p = mann_whitney([1.0, 2.0], [3.0, 4.0, 5.0])
    assert (u, p) == (0.0, pytest.approx(0.2))
    assert a12([1.0, 2.0], [3.0, 4.0, 5.0]) == 0.0
    assert magnitude(0.0) == "large"


def test_hand_worked_ties():
    # pairs: 1 loses to all; each 2 ties the 2 (0.5) and loses to both 3s: U = 1, A12 = 1/9
    x, y = [1.0, 2.0, 2.0], [2.0, 3.0, 3.0]
    u, p = mann_whitney(x, y)
    assert u == 1.0
    assert a12(x, y) == pytest.approx(1 / 9)
    assert 0 < p < 1


def test_identical_samples():
    u, p = mann_whitney([5.0] * 4, [5.0] * 3)
    assert u == 6.0 and p == 1.0  # U = n m / 2, no evidence at all
    assert a12([5.0] * 4, [5.0] * 3) == 0.5
    assert magnitude(0.5) == "negligible"


def test_one_run_each():
    u, p = mann_whitney([1.0], [2.0])
    assert u == 0.0 and p == 1.0  # exact: P(U <= 0) = 1/2, two-sided 1
    assert a12([1.0], [2.0]) == 0.0 and a12([3.0], [2.0]) == 1.0


def test_empty_sample_gives_nan():
    u, p = mann_whitney([], [1.0, 2.0])
    assert math.isnan(u) and math.isnan(p)
    assert math.isnan(a12([], [1.0])) and magnitude(math.nan) == ""


@pytest.mark.parametrize(("value", "label"), [
    (0.5, "negligible"), (0.5599, "negligible"), (0.56, "small"), (0.44, "small"),
    (0.6399, "small"), (0.64, "medium"), (0.36, "medium"), (0.7099, "medium"),
    (0.71, "large"), (0.29, "large"), (1.0, "large"), (0.4401, "negligible")])
def test_magnitude_bounds_are_symmetric(value, label):
    assert magnitude(value) == label


def test_holm_hand_worked_and_against_statsmodels():
    # sorted 0.01, 0.03, 0.04 -> 3 * 0.01, 2 * 0.03, max(0.06, 1 * 0.04)
    assert holm([0.01, 0.04, 0.03]).tolist() == pytest.approx([0.03, 0.06, 0.06])
    rng = np.random.default_rng(1)
    p = rng.uniform(0, 0.2, 25)
    assert holm(p) == pytest.approx(multipletests(p, method="holm")[1], rel=1e-12)
    with_nan = holm([0.02, math.nan, 0.5])
    assert math.isnan(with_nan[1])
    assert with_nan[[0, 2]].tolist() == pytest.approx([0.04, 0.5])  # two tests, not three


def test_fisher_hand_worked_and_against_scipy():
    # 3/3 against 0/3: the observed table is one of C(6,3) = 20 equally likely, two-sided 2/20
    assert fisher(3, 3, 0, 3) == pytest.approx(0.1)
    assert fisher(7, 10, 2, 9) == pytest.approx(
        ss.fisher_exact([[7, 3], [2, 7]], alternative="two-sided").pvalue)
    assert fisher(3, 3, 3, 3) == 1.0


# ---------------------------------------------------------------------------- compare()

def _frame(seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for arena in ("map1", "map2"):
        for budget in (1000, 10000):
            for alg, shift in (("nsga2", 0.0), ("mopso", 0.4), ("smsemoa", -0.2)):
                for s in range(9):
                    success = int(rng.random() > 0.2)
                    rows.append({"algorithm": alg, "seed": s, "arena": arena,
                                 "budget.evaluations": str(budget), "success": success,
                                 "total_energy_J": float(np.round(rng.normal(shift, 1), 1)),
                                 "steps": float(rng.integers(9, 12))})
    return pd.DataFrame(rows)


def test_compare_matches_scipy_per_group_and_holm_over_the_sweep():
    df = _frame()
    keys = ["arena", "budget.evaluations"]
    out = compare(df, metrics=METRICS, group_keys=keys, baseline="nsga2")
    assert list(out.columns) == [*COLUMNS, *keys]
    assert len(out) == 2 * 2 * 2 * len(METRICS)  # groups x other algorithms x metrics
    assert set(out["baseline"]) == {"nsga2"} and set(out["algorithm"]) == {"mopso", "smsemoa"}
    for row in out.to_dict("records"):
        g = df[(df["arena"] == row["arena"]) & (df["budget.evaluations"]
                                                == row["budget.evaluations"])]
        mine, base = g[g["algorithm"] == row["algorithm"]], g[g["algorithm"] == "nsga2"]
        if row["metric"] == "success":
            want = ss.fisher_exact([[mine["success"].sum(), (1 - mine["success"]).sum()],
                                    [base["success"].sum(), (1 - base["success"]).sum()]])
            assert row["p"] == pytest.approx(want.pvalue, rel=1e-12)
            assert math.isnan(row["U"]) and math.isnan(row["a12"]) and row["magnitude"] == ""
            assert row["median"] == pytest.approx(mine["success"].mean())
            assert (row["n"], row["n_baseline"]) == (len(mine), len(base))
            continue
        x = mine[mine["success"] == 1][row["metric"]].to_numpy()
        y = base[base["success"] == 1][row["metric"]].to_numpy()
        assert (row["n"], row["n_baseline"]) == (len(x), len(y))  # unreached left out
        want = ss.mannwhitneyu(x, y, alternative="two-sided")
        assert row["U"] == pytest.approx(want.statistic)
        # the exact conditional permutation p (these samples have ties), by enumeration
        perm = ss.permutation_test((x, y), _u_statistic, permutation_type="independent",
                                   n_resamples=np.inf, alternative="two-sided")
        assert row["p"] == pytest.approx(perm.pvalue, rel=1e-9)
        assert row["test"] == "exact permutation (ties)"
        assert row["a12"] == pytest.approx(pairwise_a12(x, y), rel=1e-12)
        assert row["magnitude"] == magnitude(pairwise_a12(x, y))
        assert row["median"] == pytest.approx(np.median(x))
        assert row["median_baseline"] == pytest.approx(np.median(y))
    # one family by default: Holm over every comparison of the sweep at once
    assert set(out["family"]) == {"exploratory"}
    assert out["p_holm"].to_numpy() == pytest.approx(
        multipletests(out["p"].to_numpy(), method="holm")[1], rel=1e-12)


def _u_statistic(x, y, axis=-1):
    return ss.mannwhitneyu(x, y, axis=axis).statistic


def test_families_are_adjusted_apart_and_degenerate_comparisons_in_none():
    df = _frame()
    df.loc[df["arena"] == "map2", "steps"] = 10.0  # every map2 steps comparison degenerate
    keys = ["arena", "budget.evaluations"]
    out = compare(df, metrics=METRICS, group_keys=keys, baseline="nsga2",
                  family_of=lambda row: "c" if row["metric"] == "total_energy_J" else "e")
    degenerate = (out["arena"] == "map2") & (out["metric"] == "steps")
    assert (out.loc[degenerate, "family"] == "none (no variation)").all()
    assert out.loc[degenerate, "p_holm"].isna().all()
    assert (out.loc[degenerate, "verdict"] == "equivalent").all()
    for fam in ("c", "e"):
        sub = out[out["family"] == fam]
        assert len(sub) == (8 if fam == "c" else 16 - 4)
        assert sub["p_holm"].to_numpy() == pytest.approx(
            multipletests(sub["p"].to_numpy(), method="holm")[1], rel=1e-12)


def test_compare_without_groups_and_without_success_column():
    df = pd.DataFrame({"algorithm": ["a"] * 3 + ["b"] * 3,
                       "x": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]})
    out = compare(df, metrics=["x"], group_keys=[], baseline="b")
    assert list(out.columns) == list(COLUMNS)
    row = out.iloc[0]
    assert (row["algorithm"], row["n"], row["U"], row["a12"]) == ("a", 3, 0.0, 0.0)
    assert row["p"] == pytest.approx(0.1)  # exact: 2 / C(6, 3)
    assert row["p_holm"] == row["p"]  # one comparison


def test_unknown_baseline_is_an_input_error():
    with pytest.raises(InputError) as err:
        compare(_frame(), metrics=METRICS, group_keys=["arena"], baseline="nsga3")
    assert err.value.key == "report.baseline" and str(err.value.value) == "nsga3"
    assert "mopso" in err.value.rule and "nsga2" in err.value.rule


def test_group_without_reached_runs_has_n_zero():
    df = pd.DataFrame({"algorithm": ["a", "a", "b", "b"], "success": [0, 0, 1, 1],
                       "e": [1.0, 2.0, 3.0, 4.0]})
    out = compare(df, metrics=["e", "success"], group_keys=[], baseline="b")
    e = out[out["metric"] == "e"].iloc[0]
    assert e["n"] == 0 and e["n_baseline"] == 2 and math.isnan(e["p"])
    s = out[out["metric"] == "success"].iloc[0]
    assert s["p"] == pytest.approx(ss.fisher_exact([[0, 2], [2, 0]]).pvalue)
    assert s["p_holm"] == s["p"]  # the nan p is not counted by Holm


def test_verdicts():
    base = {"metric": "total_energy_J", "median": 2.0, "median_baseline": 1.0,
            "family": "confirmatory", "shift_pct": 2.06, "shift_low_pct": 0.81,
            "shift_high_pct": 3.5}
    assert verdict({**base, "p_holm": 0.003, "verdict": "worse"}) == \
        "worse, +2.1 % [+0.8, +3.5], p_holm 0.003 (C)"
    assert verdict({**base, "p_holm": 0.0001, "verdict": "better", "family": "e"}) == \
        "better, +2.1 % [+0.8, +3.5], p_holm < 0.001 (E)"
    ok = {"metric": "success", "median": 1.0, "median_baseline": 0.2, "p_holm": 0.01,
          "verdict": "better", "family": "exploratory: success"}
    assert verdict(ok, higher_is_better=True) == "better, p_holm 0.010 (E)"
    assert verdict({**base, "p_holm": math.nan, "verdict": ""}).startswith("n/a")
    same = {**base, "family": "none (no variation)", "verdict": "equivalent"}
    assert verdict(same) == "equivalent (every value the same)"


def test_verdict_column_better_worse_equivalent_inconclusive():
    rng = np.random.default_rng(5)
    y = 100 + rng.normal(0, 1, 12)
    cases = {"worse": y + 5, "better": y - 5, "equivalent": y + 0.01 * rng.normal(0, 1, 12),
             "inconclusive": y + 20 * (-1) ** np.arange(12)}  # no shift, far too spread
    for want, x in cases.items():
        df = pd.DataFrame({"algorithm": ["a"] * 12 + ["b"] * 12,
                           "e": np.concatenate([x, y])})
        row = compare(df, metrics=["e"], group_keys=[], baseline="b",
                      margin=0.01).iloc[0]
        assert row["verdict"] == want, (want, row.to_dict())


# ---------------------------------------------------------------------------- ranks

def test_rank_comparison_matches_scipy_friedman_and_hand_ranks():
    # three blocks, three algorithms; a always lowest, c always highest
    df = pd.DataFrame({"algorithm": ["a", "b", "c"] * 3, "seed": [0] * 3 + [1] * 3 + [2] * 3,
                       "arena": "m", "e": [1.0, 2.0, 3.0, 1.5, 2.5, 2.6, 0.1, 5.0, 4.0]})
    r = rank_comparison(df, metric="e", block_keys=["arena", "seed"])
    assert r is not None and r.blocks == 3
    # ranks per block: (1,2,3), (1,2,3), (1,3,2)
    assert r.mean_ranks.to_dict() == pytest.approx({"a": 1.0, "b": 7 / 3, "c": 8 / 3})
    want = ss.friedmanchisquare([1.0, 1.5, 0.1], [2.0, 2.5, 5.0], [3.0, 2.6, 4.0])
    assert r.statistic == pytest.approx(want.statistic) and r.p == pytest.approx(want.pvalue)
    assert list(r.pairwise.index) == ["a", "b", "c"]
    assert np.allclose(np.diag(r.pairwise.to_numpy()), 1.0)
    # Nemenyi CD = q_0.05(3, inf) / sqrt(2) * sqrt(k (k + 1) / (6 N)); q = 3.314 (Demsar 2006)
    assert r.cd == pytest.approx(3.314 / math.sqrt(2) * math.sqrt(3 * 4 / 18), rel=1e-3)


def test_rank_comparison_needs_three_algorithms_and_complete_blocks():
    two = pd.DataFrame({"algorithm": ["a", "b"] * 3, "seed": [0, 0, 1, 1, 2, 2],
                        "e": [1.0, 2.0, 1.0, 2.0, 1.0, 2.0]})
    assert rank_comparison(two, metric="e", block_keys=["seed"]) is None
    gaps = pd.DataFrame({"algorithm": ["a", "b", "c", "a", "b"], "seed": [0, 0, 0, 1, 1],
                         "e": [1.0, 2.0, 3.0, 1.0, 2.0]})
    assert rank_comparison(gaps, metric="e", block_keys=["seed"]) is None  # one full block


def test_rank_comparison_of_full_ties_is_no_difference():
    df = pd.DataFrame({"algorithm": ["a", "b", "c"] * 2, "seed": [0, 0, 0, 1, 1, 1],
                       "steps": [10.0] * 6})
    r = rank_comparison(df, metric="steps", block_keys=["seed"])
    assert r.mean_ranks.tolist() == [2.0, 2.0, 2.0]  # each algorithm the average rank
    assert (r.statistic, r.p) == (0.0, 1.0)
    assert (r.pairwise.to_numpy() == 1.0).all()
