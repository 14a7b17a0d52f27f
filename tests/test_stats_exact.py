"""The report's exact tests, intervals, power and tests across problems, each against an
independent computation: scipy with the method named, enumeration of every permutation or
sign flip, hand-worked critical values, baycomp itself, brute-force loops."""

from __future__ import annotations

import itertools
import math

import baycomp
import numpy as np
import pandas as pd
import pytest
from scipy import stats as ss

from boxpush.errors import InputError
from experiments.report import exact
from experiments.report.across import bayesian_signed_rank
from experiments.report.effects import SEED, a12_interval, detectable_a12
from experiments.report.families import family_function, parse
from experiments.report.latex import escape, stats_tex, table3_tex
from experiments.report.profiles import profiles, ratios
from experiments.report.stats import compare


def _u(x, y, axis=-1):
    return ss.mannwhitneyu(x, y, axis=axis).statistic


# ---------------------------------------------------------------------------- Mann-Whitney

@pytest.mark.parametrize("n,m,seed", [(10, 10, 0), (7, 12, 1), (12, 5, 2), (3, 4, 3),
                                      (30, 30, 4)])
def test_mann_whitney_without_ties_is_scipys_exact(n, m, seed):
    rng = np.random.default_rng(seed)
    x, y = rng.normal(0.7, 1, n), rng.normal(0, 1, m)
    r = exact.mann_whitney(x, y)
    assert r.test == exact.EXACT
    assert r.u == ss.mannwhitneyu(x, y).statistic
    for alt, got in (("two-sided", r.p_two_sided), ("greater", r.p_greater),
                     ("less", r.p_less)):
        assert got == pytest.approx(ss.mannwhitneyu(x, y, method="exact",
                                                    alternative=alt).pvalue, rel=1e-9)


@pytest.mark.parametrize("x,y", [([1, 2, 2, 3, 5, 5, 5], [2, 3, 3, 4, 6, 6]),
                                 ([10, 10, 10, 11], [10, 10, 12, 12, 12]),
                                 ([0.5, 0.5, 1, 1, 1, 2, 3, 3], [1, 2, 2, 2, 4, 4, 4])])
def test_mann_whitney_with_ties_is_the_exact_permutation_test(x, y):
    x, y = np.asarray(x, float), np.asarray(y, float)
    r = exact.mann_whitney(x, y)
    assert r.test == exact.PERMUTATION
    for alt, got in (("two-sided", r.p_two_sided), ("greater", r.p_greater),
                     ("less", r.p_less)):
        want = ss.permutation_test((x, y), _u, permutation_type="independent",
                                   n_resamples=np.inf, alternative=alt).pvalue
        assert got == pytest.approx(want, rel=1e-9)


def test_hand_worked_complete_separation():
    # every x below every y: U = 0, and only 1 of the C(20, 10) splits is as extreme each way
    r = exact.mann_whitney(np.arange(10.0), np.arange(10.0) + 100)
    assert r.u == 0 and r.p_two_sided == pytest.approx(2 / math.comb(20, 10))
    assert exact.smallest_p(10, 10) == pytest.approx(1.0825088224469e-05)
    # what the normal approximation gave for the same samples (scipy's default here)
    assert ss.mannwhitneyu(np.arange(10.0), np.arange(10.0) + 100).pvalue > 1e-4


def test_large_samples_fall_back_to_the_normal_approximation(monkeypatch):
    monkeypatch.setattr(exact, "EXACT_LIMIT", 10)
    rng = np.random.default_rng(0)
    x, y = np.round(rng.normal(0.3, 1, 40), 1), np.round(rng.normal(0, 1, 40), 1)
    r = exact.mann_whitney(x, y)
    assert r.test == exact.NORMAL
    assert r.p_two_sided == pytest.approx(ss.mannwhitneyu(x, y, method="asymptotic").pvalue,
                                          rel=1e-9)


# ---------------------------------------------------------------------------- Hodges-Lehmann

def test_moses_critical_values_against_the_tables():
    # Mann-Whitney critical U at alpha 0.05 two-sided: 23 for 10 vs 10, 3 for 5 vs 6, 127
    # for 20 vs 20 (e.g. Siegel & Castellan's table); k is one more. 4 vs 4: P(U = 0) =
    # 1/70 <= 0.025 < P(U <= 1); 3 vs 3: P(U = 0) = 1/20 > 0.025, so no interval.
    assert exact._no_tie_critical(10, 10, 0.05) == 24
    assert exact._no_tie_critical(5, 6, 0.05) == 4
    assert exact._no_tie_critical(20, 20, 0.05) == 128
    assert exact._no_tie_critical(4, 4, 0.05) == 1
    assert exact._no_tie_critical(3, 3, 0.05) is None


def test_hodges_lehmann_hand_worked():
    x, y = [4.0, 6.0, 9.0, 13.0], [1.0, 2.0, 3.0, 5.0]
    d = sorted(a - b for a in x for b in y)  # 16 differences
    sh = exact.hodges_lehmann(x, y)
    assert sh.estimate == np.median(d) == 4.5
    assert (sh.low, sh.high) == (d[0], d[-1]) == (-1.0, 12.0)  # k = 1 for 4 vs 4
    assert exact.hodges_lehmann([1.0, 2, 3], [4.0, 5, 6]).low == -math.inf


def test_hodges_lehmann_interval_is_the_set_of_shifts_the_exact_test_keeps():
    rng = np.random.default_rng(7)
    x, y = rng.normal(1, 1, 10), rng.normal(0, 1, 11)
    sh = exact.hodges_lehmann(x, y)
    for delta in np.linspace(sh.low - 1, sh.high + 1, 81):
        if min(abs(delta - sh.low), abs(delta - sh.high)) < 1e-6:
            continue
        kept = ss.mannwhitneyu(x - delta, y, method="exact").pvalue > 0.05
        assert kept == (sh.low < delta < sh.high), delta


def test_tost_is_two_one_sided_exact_tests():
    rng = np.random.default_rng(3)
    x, y = rng.normal(100.1, 0.3, 12), rng.normal(100, 0.3, 12)
    want = max(ss.mannwhitneyu(x, y - 1, method="exact", alternative="greater").pvalue,
               ss.mannwhitneyu(x, y + 1, method="exact", alternative="less").pvalue)
    assert exact.tost(x, y, 1.0) == pytest.approx(want, rel=1e-9)
    assert exact.tost(x, y, 1.0) < 0.05  # inside +-1: equivalent
    assert exact.tost(x + 3, y, 1.0) > 0.5


# ---------------------------------------------------------------------------- signed ranks

def _flip_p(d):
    """Two-sided signed-rank p by enumerating every sign flip (zeros dropped)."""
    d = np.asarray([v for v in d if v != 0], float)
    r = ss.rankdata(np.abs(d))
    t = r[d > 0].sum()
    all_t = [sum(ri for ri, s in zip(r, signs, strict=True) if s)
             for signs in itertools.product((0, 1), repeat=len(d))]
    ge = np.mean([v >= t - 1e-9 for v in all_t])
    le = np.mean([v <= t + 1e-9 for v in all_t])
    return min(1.0, 2 * min(ge, le))


def test_wilcoxon_exact_against_scipy_and_enumeration():
    rng = np.random.default_rng(11)
    d = rng.normal(0.5, 1, 12)
    w = exact.wilcoxon(d)
    assert w.test == exact.SIGNED_EXACT
    assert w.p == pytest.approx(ss.wilcoxon(d, method="exact").pvalue, rel=1e-9)
    tied = [1, -2, 2, 3, 3, -1, 4, 0, 5, 0.5]
    assert exact.wilcoxon(tied).p == pytest.approx(_flip_p(tied), rel=1e-9)
    assert exact.wilcoxon([0.0, 0.0]).n == 0


# ---------------------------------------------------------------------------- A12 and power

def test_a12_bootstrap_against_a_brute_force_loop():
    rng = np.random.default_rng(2)
    x, y = np.round(rng.normal(0.5, 1, 9), 1), np.round(rng.normal(0, 1, 7), 1)
    lo, hi = a12_interval(x, y, resamples=300)
    # the same draws, A12 by counting pairs of the resampled values
    draws = np.random.default_rng(SEED)
    ix, iy = draws.integers(0, 9, size=(300, 9)), draws.integers(0, 7, size=(300, 7))
    values = []
    for a, b in zip(ix, iy, strict=True):
        xs, ys = x[a], y[b]  # resampled with replacement
        values.append(np.mean([(p > q) + 0.5 * (p == q) for p in xs for q in ys]))
    assert (lo, hi) == pytest.approx(tuple(np.quantile(values, [0.025, 0.975])), rel=1e-12)


def test_detectable_a12_has_the_power_it_claims():
    a = detectable_a12(10, 10, 0.0125)
    # an independent simulation at that A12 with scipy's exact test: about 80 % rejected
    rng = np.random.default_rng(99)
    shift = math.sqrt(2) * ss.norm.ppf(a)
    hits = [ss.mannwhitneyu(rng.normal(shift, 1, 10), rng.normal(0, 1, 10),
                            method="exact").pvalue <= 0.0125 for _ in range(600)]
    assert abs(np.mean(hits) - 0.8) < 0.06
    # a level below the smallest attainable p detects nothing
    assert math.isnan(detectable_a12(3, 3, 0.01))
    assert detectable_a12(30, 30, 0.0125) < a  # more seeds see smaller effects


# ---------------------------------------------------------------------------- Bayesian test

@pytest.mark.parametrize("n,rope", [(3, 0.01), (8, 0.01), (15, 0.0), (20, 0.02)])
def test_bayesian_signed_rank_is_baycomps(n, rope):
    d = np.random.default_rng(n).normal(0.01, 0.02, n)
    mine = bayesian_signed_rank(d, rope)
    ref = baycomp.SignedRankTest.probs(np.zeros(n), d, rope, random_state=0)
    ref = ref if rope > 0 else (ref[0], 0.0, ref[1])
    assert mine == pytest.approx(tuple(float(v) for v in ref), abs=1e-12)


# ---------------------------------------------------------------------------- families

def test_parse_names_the_key_of_a_bad_declaration():
    known = ["total_energy_J", "total_time_s"]
    spec = parse({"algorithms": ["mopso"], "metrics": ["total_energy_J"],
                  "where": {"arena": ["map1"], "budget": {"evaluations": [10000]}}}, known)
    assert spec.where == (("arena", ("map1",)), ("budget.evaluations", ("10000",)))
    for bad, key in (({"algorithms": "mopso"}, "report.confirmatory.algorithms"),
                     ({"metrics": ["energy"]}, "report.confirmatory.metrics"),
                     ({"where": [1]}, "report.confirmatory.where"),
                     ({"algorithm": ["x"]}, "report.confirmatory.algorithm")):
        with pytest.raises(InputError) as err:
            parse(bad, known)
        assert err.value.key == key
    assert parse(None, known) is None


def test_family_function_reads_group_keys_then_the_common_config():
    spec = parse({"algorithms": ["mopso"], "metrics": ["e"],
                  "where": {"arena": ["map1"], "planner": {"distance": ["euclidean"]}}}, ["e"])
    fam = family_function(spec, ["arena"], {"planner.distance": "euclidean"})
    assert fam({"algorithm": "mopso", "metric": "e", "arena": "map1"}) == "confirmatory"
    assert fam({"algorithm": "mopso", "metric": "e", "arena": "map2"}) == "exploratory: e"
    assert fam({"algorithm": "nsga2", "metric": "e", "arena": "map1"}) == "exploratory: e"
    other = family_function(spec, ["arena"], {"planner.distance": "lattice"})
    assert other({"algorithm": "mopso", "metric": "e", "arena": "map1"}) == "exploratory: e"


# ---------------------------------------------------------------------------- profiles, LaTeX

def test_performance_profile_by_hand():
    frame = pd.DataFrame({
        "algorithm": ["a", "a", "b", "b"], "arena": "m", "budget.evaluations": "100",
        "success": [1, 1, 1, 0], "total_energy_J": [100.0, 104.0, 101.5, 50.0],
        "physical_energy_J": [2.0, 2.1, 1.6, 1.0], "physical_time_s": [20.0, 21.0, 23.0, 9.0],
        "planning_cpu_s_per_step": [1.0, 3.0, 2.0, 2.0]})
    r = ratios(frame, ["arena", "budget.evaluations"])
    # best reached: 100 (b's 50 did not reach the goal and is never within)
    assert r["ratio"].tolist() == [1.0, 1.04, 1.015, math.inf]
    assert ratios(frame, ["arena"], "physical_energy_J")["ratio"].tolist() == [
        2.0 / 1.6, 2.1 / 1.6, 1.0, math.inf]
    prof = profiles(frame, ["arena", "budget.evaluations"], "a").set_index("algorithm")
    assert prof.loc["a", "within_1.01"] == 0.5 and prof.loc["a", "within_1.05"] == 1.0
    assert prof.loc["b", "within_1.05"] == 0.5 and prof.loc["b", "within_1.10"] == 0.5
    assert prof.loc["a", "planning_cpu_s_per_step_median"] == 2.0
    # physical energy: best 1.6 (b's); a's 2.0 and 2.1 are 1.25 and 1.31 times it
    assert prof.loc["a", "physical_energy_J_within_1.10"] == 0.0
    assert prof.loc["b", "physical_energy_J_within_1.01"] == 0.5
    # physical time: best 20 (a's); a's 21 is within 1.05, b's 23 within none
    assert prof.loc["a", "physical_time_s_within_1.01"] == 0.5
    assert prof.loc["a", "physical_time_s_within_1.05"] == 1.0
    assert prof.loc["b", "physical_time_s_within_1.10"] == 0.0
    # total energy's columns first, under the names they had before the physical ones
    assert list(prof.columns)[3:6] == ["within_1.01", "within_1.05", "within_1.10"]


def test_latex_tables_are_booktabs_and_escaped():
    assert escape("mopso_tuned 5 % & #1") == r"mopso\_tuned 5 \% \& \#1"
    rng = np.random.default_rng(0)
    df = pd.DataFrame({"algorithm": ["my_alg"] * 6 + ["nsga2"] * 6, "arena": "map_1",
                       "e": np.concatenate([rng.normal(1, 1, 6), rng.normal(0, 1, 6)])})
    st = compare(df, metrics=["e"], group_keys=["arena"], baseline="nsga2")
    tex = stats_tex(st, ["arena"], "nsga2")
    assert "\\toprule" in tex and "\\bottomrule" in tex and "longtable" in tex
    assert "MY\\_ALG" in tex and "map\\_1" in tex
    t3 = pd.DataFrame([{"arena": "map_1", "method": "A_b", "energy_kJ_mean": 1.0,
                        "energy_kJ_std": 0.5, "time_s_mean": 2.0, "time_s_std": math.nan,
                        "steps_mean": 3.0, "steps_std": 0.0, "reached": 2, "runs": 3,
                        "physical_energy_kJ_mean": 0.1, "physical_energy_kJ_std": 0.0,
                        "physical_time_s_mean": 1.0, "physical_time_s_std": 0.1,
                        "verdict_total_energy_J": "worse, +2.0 % [+1.0, +3.0]",
                        "verdict_total_time_s": "baseline",
                        "verdict_physical_energy_J": "better, -5.0 % [-7.0, -3.0]",
                        "verdict_physical_time_s": "inconclusive"}])
    tex = table3_tex(t3, ["arena"], "nsga2")
    assert "1.000 $\\pm$ 0.500" in tex and "2.00 $\\pm$ --" in tex and "\\midrule" in tex
    assert "+2.0 \\% [+1.0, +3.0]" in tex and "-5.0 \\% [-7.0, -3.0]" in tex
    # the header row: the paper's totals first, then the physical endpoints
    head = next(line for line in tex.splitlines() if line.startswith("World map"))
    where = [head.index(h) for h in ("Total energy vs NSGA-II", "Total time vs NSGA-II",
                                     "Physical energy vs NSGA-II", "Physical time vs NSGA-II")]
    assert where == sorted(where)


def test_a_bad_report_declaration_fails_before_any_run(tmp_path):
    from experiments.config.validation import ConfigError, check_report

    check_report({"confirmatory": {"metrics": ["total_energy_J"]}, "equivalence_margin": 0.05})
    check_report({"confirmatory": None})
    with pytest.raises(ConfigError) as err:
        check_report({"confirmatory": {"metrics": ["energy"]}})
    assert err.value.key == "report.confirmatory.metrics"
    with pytest.raises(ConfigError) as err:
        check_report({"equivalence_margin": 1.5})
    assert err.value.key == "report.equivalence_margin"


def _signed_rank_cdf_by_enumeration(n: int) -> list[float]:
    """P(T+ <= t) for t = 0 .. n(n+1)/2, counted over all 2**n sign vectors."""
    counts = [0] * (n * (n + 1) // 2 + 1)
    for signs in itertools.product((0, 1), repeat=n):
        counts[sum(r for r, s in zip(range(1, n + 1), signs, strict=True) if s)] += 1
    total, acc, cdf = 2 ** n, 0, []
    for c in counts:
        acc += c
        cdf.append(acc / total)
    return cdf


@pytest.mark.parametrize("n", [6, 9, 12])
def test_paired_shift_is_tukeys_interval_of_the_walsh_averages(n):
    from experiments.report.exact import paired_shift

    d = np.random.default_rng(n).normal(0.3, 1.0, n)
    cdf = _signed_rank_cdf_by_enumeration(n)
    k = max(t + 1 for t in range(len(cdf)) if cdf[t] <= 0.025)  # P(T+ <= k - 1) <= 0.025
    walsh = sorted((d[i] + d[j]) / 2 for i in range(n) for j in range(i, n))
    sh = paired_shift(d)
    assert sh.estimate == pytest.approx(float(np.median(walsh)))
    assert (sh.low, sh.high) == (walsh[k - 1], walsh[len(walsh) - k])


def test_paired_shift_textbook_critical_values_and_too_few_pairs():
    from experiments.report.exact import _signed_rank_critical, paired_shift

    # two-sided 5 % lower critical values of T (Hollander & Wolfe): n=10: 8, 15: 25, 30: 137
    assert [_signed_rank_critical(n, 0.05) for n in (10, 15, 30)] == [9, 26, 138]
    sh = paired_shift([1.0, 2.0, 3.0, 4.0, 5.0])  # P(T+ = 0) = 1/32 > 0.025: no interval
    assert sh.estimate == 3.0 and (sh.low, sh.high) == (-math.inf, math.inf)
