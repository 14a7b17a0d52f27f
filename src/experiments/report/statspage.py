"""stats.md: the primary endpoints' verdicts and the declared family first, then the families'
power, the tests across problems, every comparison per group, the ranks and the profiles."""

from __future__ import annotations

import math

import pandas as pd

from . import across, profiles
from .analysis import ALL_RUNS, POWER, Statistics
from .effects import BOOTSTRAP, SEED
from .markdown import ENDPOINTS, md, verdict_header
from .naming import Names, method_name
from .stats import ALPHA, CONFIRMATORY, DEGENERATE, SUCCESS, VERDICTS, Ranks, signed, verdict
from .tables import VERDICT_METRICS

METHOD = (
    "**Tests.** Per group (the config keys that vary apart from the seed) and metric, each "
    "algorithm against the baseline. Continuous metrics: the two-sided Mann-Whitney U test "
    "with exact p values, `test` names which: *exact Mann-Whitney* (no ties: the exact "
    "distribution of U), *exact permutation (ties)* (ties: every assignment of the pooled "
    "values to the two samples, counted, not sampled, so no seed), *normal approximation* "
    "(only when counting would cost more than 10^8 operations: beyond about 60 runs per "
    "sample). `success`: Fisher's exact test of the success counts (its median columns hold "
    "the success rates). U is the algorithm's statistic. Runs that did not reach the goal "
    "are left out of the continuous metrics, as in Table III; n counts what was compared; "
    "`total_energy_J_all_runs`, `total_time_s_all_runs`, `physical_energy_J_all_runs` and "
    "`physical_time_s_all_runs` (present when a run failed) keep every run, a failed one "
    "ranked worst (+inf). Lower is better except for success.",
    "",
    "**Primary endpoints.** The paper's total energy and total time (sums of the chosen "
    "solutions' f2 and f1: mostly the predicted remaining cost and the clearance penalty) and "
    "the physical energy and physical time (sums of E1 + E2 and t1 + t2: what the robots "
    "spend). Each has a verdict in Table III and in the summary below; which of them are "
    "confirmatory is what `report.confirmatory` declares.",
    "",
    "**Families.** The confirmatory family is declared in the config (`report.confirmatory`, "
    "default the paper's claim); Holm adjusts p within it only. Every other comparison is "
    "exploratory, Holm-adjusted within the family of its metric. A comparison of two "
    "samples that hold one and the same value is in no family (family *none (no "
    "variation)*), and raises no multiplier.",
    "",
    "**Effect sizes.** The Hodges-Lehmann shift (median of the pairwise differences "
    "algorithm - baseline) with its distribution-free 95 % interval (Moses: order "
    "statistics at the exact Mann-Whitney critical value), in the metric's unit and in % of "
    "the baseline's median; the Vargha-Delaney A12 = P(X > Y) + P(X = Y) / 2 with a "
    f"percentile bootstrap 95 % interval ({BOOTSTRAP} resamples, seed {SEED}) and its "
    "magnitude (negligible < 0.56 <= small < 0.64 <= medium < 0.71 <= large).",
    "",
    "**Verdicts.** *better* / *worse*: p_holm < 0.05 in its family (direction from A12); "
    "else *equivalent* when two one-sided Mann-Whitney tests (TOST, exact) put the shift "
    "inside +-margin (`report.equivalence_margin` times the baseline's median) with "
    "Holm-adjusted p_tost_holm < 0.05 in the same family; else *inconclusive*. The power "
    "table says, for each family, the smallest A12 its first Holm step detects with "
    f"{POWER:.0%} power (normal location shift, seeded simulation with the exact critical "
    "value): an inconclusive comparison could not have seen an effect smaller than that.",
)


def _num(v: float, nd: int = 6) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, float) and math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{nd}g}"


def _p(v: float) -> str:
    if v is None or math.isnan(v):
        return ""
    return f"{v:.2e}" if v < 1e-3 else f"{v:.4f}"


def _interval(v: float, lo: float, hi: float, fmt: str = ".3g") -> str:
    """"+165 [-55.5, +643]": the estimate and its interval, signed, in one format."""
    if v is None or not math.isfinite(v):
        return ""
    return f"{signed(v, fmt)} [{signed(lo, fmt)}, {signed(hi, fmt)}]"


def comparison_view(sub: pd.DataFrame, keys: list[str], base: str, names: Names,
                    with_keys: bool = False) -> pd.DataFrame:
    """The columns a reader needs of compare() rows."""
    cols: dict[str, object] = {}
    if with_keys:
        cols.update({k: sub[k] for k in keys})
    cols.update({
        "Metric": sub["metric"], "Method": sub["algorithm"].map(names),
        "n": [f"{a} / {b}" for a, b in zip(sub["n"], sub["n_baseline"], strict=True)],
        "Median": [_num(v) for v in sub["median"]],
        f"Median {base}": [_num(v) for v in sub["median_baseline"]],
        "HL shift [95 % CI]": [_interval(v, lo, hi) for v, lo, hi in zip(
            sub["shift"], sub["shift_low"], sub["shift_high"], strict=True)],
        "Shift % [95 % CI]": [_interval(v, lo, hi, ".2f") for v, lo, hi in zip(
            sub["shift_pct"], sub["shift_low_pct"], sub["shift_high_pct"], strict=True)],
        "A12 [95 % CI]": ["" if not math.isfinite(a) else f"{a:.3f} [{lo:.3f}, {hi:.3f}]"
                          for a, lo, hi in zip(sub["a12"], sub["a12_low"], sub["a12_high"],
                                               strict=True)],
        "Test": sub["test"], "p": [_p(v) for v in sub["p"]],
        "Family": sub["family"], "p_holm": [_p(v) for v in sub["p_holm"]],
        "p_tost_holm": [_p(v) for v in sub["p_tost_holm"]],
        "Verdict": sub["verdict"]})
    return pd.DataFrame(cols)


def _detectable(family: str, value: float, smallest: float) -> str:
    if family == DEGENERATE:
        return ""
    if math.isnan(smallest):
        return "n/a (Fisher)"
    if math.isnan(value):
        return "none (its level is below the smallest exact p)"
    return f">= {value:.3f} (or <= {1 - value:.3f})"


def _families_view(fams: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame({
        "Family": fams["family"], "Comparisons": fams["comparisons"].astype(str),
        "n (min)": [f"{a} / {b}" for a, b in zip(fams["n_min"], fams["n_baseline_min"],
                                                 strict=True)],
        "First Holm level": [_p(v) for v in fams["alpha_first_step"]],
        "Smallest exact p": [_p(v) for v in fams["smallest_p"]],
        f"A12 detectable ({POWER:.0%} power)": [
            _detectable(f, v, sp) for f, v, sp in zip(
                fams["family"], fams["detectable_a12"], fams["smallest_p"], strict=True)],
        **{v.capitalize(): fams[v].astype(str) for v in
           ("better", "worse", "equivalent", "inconclusive")}})


def _across_view(acr: pd.DataFrame, names: Names) -> pd.DataFrame:
    return pd.DataFrame({
        "Metric": acr["metric"], "Method": acr["algorithm"].map(names),
        "Problems": acr["problems"].astype(str),
        "Median difference": [f"{v:+.2f} %" for v in acr["median_rel_diff_pct"]],
        "Wilcoxon p": [_p(v) for v in acr["wilcoxon_p"]], "Test": acr["test"],
        "P(lower)": [f"{v:.3f}" for v in acr["p_lower"]],
        "P(rope)": [f"{v:.3f}" for v in acr["p_rope"]],
        "P(higher)": [f"{v:.3f}" for v in acr["p_higher"]],
        "Verdict": [across.verdict(r) for _, r in acr.iterrows()]})


def _ranks_lines(ranks: list[Ranks], names: Names) -> list[str]:
    p = ["## Rank comparison of all algorithms (problems as blocks)", "",
         "Friedman's test with one block per problem (a group: arena x budget x ...; the "
         "value is the median over the seeds of the runs that reached the goal), where every "
         "algorithm has a value, then the Nemenyi post-hoc test (scikit-posthocs); mean rank "
         f"1 is the best. CD: the Nemenyi critical difference at alpha = {ALPHA}. Pairwise p "
         "values in [ranks.csv](ranks.csv).", "",
         "![Critical-difference diagrams](fig_cd.png)", ""]
    for r in ranks:
        view = pd.DataFrame({
            "Method": [names(a) for a in r.mean_ranks.index],
            "Mean rank": [f"{v:.3f}" for v in r.mean_ranks],
            **{f"p vs {names(b)}": [_p(r.pairwise.loc[a, b]) if a != b else "—"
                                    for a in r.mean_ranks.index]
               for b in r.mean_ranks.index}})
        p += [f"### {r.metric}: {r.blocks} problems, Friedman chi2 = {_num(r.statistic)}, "
              f"p = {_p(r.p)}, CD = {r.cd:.3f}", "", md(view), ""]
    return p


def primary_view(stats: pd.DataFrame, keys: list[str], base: str,
                 names: Names) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The primary endpoints' verdicts: counts per method and endpoint over the groups, and
    one row per group and method with each endpoint's verdict text (as in Table III)."""
    higher = stats.attrs.get("higher_is_better", {})
    sub = stats[stats["metric"].isin(VERDICT_METRICS)]
    algorithms = list(dict.fromkeys(sub["algorithm"]))
    tally = sub.groupby(["algorithm", "metric", "verdict"], sort=False).size()
    counts = pd.DataFrame(
        [(names(a), ENDPOINTS[m], *(str(int(tally.get((a, m, v), 0))) for v in VERDICTS))
         for a in algorithms for m in VERDICT_METRICS],
        columns=["Method", "Endpoint", *(v.capitalize() for v in VERDICTS)])
    cells: dict[tuple[tuple[str, ...], str], dict[str, str]] = {}
    for row in sub.to_dict("records"):
        group = tuple(str(row[k]) for k in keys)
        cells.setdefault((group, row["algorithm"]), {})[row["metric"]] = verdict(
            row, higher.get(row["metric"], False))
    per_group = pd.DataFrame(
        [(*group, names(alg), *(got.get(m, "") for m in VERDICT_METRICS))
         for (group, alg), got in cells.items()],
        columns=[*keys, "Method", *(verdict_header(m, base) for m in VERDICT_METRICS)])
    return counts, per_group


def _primary_lines(stats: pd.DataFrame, keys: list[str], base: str,
                   names: Names) -> list[str]:
    counts, per_group = primary_view(stats, keys, base, names)
    if not len(per_group):
        return []
    return ["## Primary endpoints: the paper's totals and the physical ones", "",
            "The verdicts against the baseline on the paper's total energy and time and on "
            "the physical energy and time the robots spend. Counts over the groups, then per "
            "group: the verdict, the Hodges-Lehmann shift in % of the baseline median with its "
            "95 % interval, p_holm in its family ((C) the declared confirmatory family, (E) "
            "exploratory: Holm over every comparison of that metric).", "",
            md(counts), "", md(per_group), ""]


def stats_markdown(st: Statistics, keys: list[str], baseline: str, *,
                   names: Names = method_name) -> str:
    """stats.md of the report's Statistics."""
    base = names(baseline)
    p = ["# Statistics: every algorithm against the baseline", "",
         f"Baseline: {base} (`{baseline}`; `report.baseline`, or `python -m experiments report "
         "DIR --baseline NAME`). Group keys: " + ", ".join(f"`{k}`" for k in keys) + ".", "",
         *METHOD, "", "All values are in [stats.csv](stats.csv) (LaTeX: [stats.tex](stats.tex)).",
         ""]
    if st.note:
        p += [st.note, ""]
    stats = st.stats
    if stats is None or not len(stats):
        p += ["No comparison (no algorithm other than the baseline with runs).", ""]
        return "\n".join(p).rstrip("\n") + "\n"
    p += _primary_lines(stats, keys, base, names)
    p += ["## The confirmatory family", ""]
    if st.confirmatory is None:
        p += ["None declared (`report.confirmatory: null`): every comparison is exploratory.",
              ""]
    else:
        conf = stats[stats["family"] == CONFIRMATORY]
        p += [f"Declared: {st.confirmatory.describe()}; margin +-{100 * st.margin:g} % of "
              f"the baseline median.", ""]
        p += [md(comparison_view(conf, keys, base, names, with_keys=True)) if len(conf)
              else "No comparison of this sweep matches the declaration.", ""]
    p += ["## Families and what they can detect", "",
          md(_families_view(st.families)), ""]
    if st.across is not None and len(st.across):
        p += ["## Across problems", "",
              "One value per problem (a group) and algorithm: the median over the seeds; the "
              "tests use the relative difference (median - baseline median) / |baseline "
              "median|. Wilcoxon: the exact signed-rank test (zero differences dropped). "
              "Bayesian signed-rank test (Benavoli et al. 2014, as baycomp computes it: "
              f"prior 0.5, 50,000 samples, seed {across.SEED}) with a ROPE of "
              f"+-{100 * st.margin:g} %: P(lower), P(rope), P(higher) are the shares of "
              "posterior samples in which that region is the most probable; a verdict needs "
              "0.95. Not adjusted for multiplicity: exploratory.", "",
              md(_across_view(st.across, names)), ""]
    index: dict[tuple[str, ...], list[int]] = {}
    for i, row in enumerate(stats[keys].itertuples(index=False, name=None)):
        index.setdefault(tuple(str(v) for v in row), []).append(i)
    p += ["## Every comparison, per group", ""]
    for group, rows in index.items():
        title = ", ".join(f"{k} = {v}" for k, v in zip(keys, group, strict=True))
        p += [f"### {title}", "", md(comparison_view(stats.iloc[rows], keys, base, names)), ""]
    if st.ranks:
        p += _ranks_lines(st.ranks, names)
    if st.profiles is not None and len(st.profiles):
        prof = st.profiles
        view = pd.DataFrame({
            "Method": prof["algorithm"].map(names), "budget.evaluations": prof.iloc[:, 1],
            "Runs": prof["runs"].astype(str),
            "CPU s / step (median)": [_num(v, 3) for v in prof[
                "planning_cpu_s_per_step_median"]],
            **{f"{what} within {c.rsplit('_', 1)[1]}": [f"{100 * v:.0f} %" for v in prof[c]]
               for _, prefix, what in profiles.METRICS
               for c in profiles.within_columns(prefix)}})
        p += ["## Performance profiles", "",
              "The fraction of runs whose total energy, physical energy or physical time is "
              "within a factor tau of the least any run of the sweep reached on that problem "
              "(the group without its budget); a run that did not reach the goal is never "
              "within, so failures count. Per algorithm and budget (also in "
              "[profiles.csv](profiles.csv)):", "", md(view), "",
              "![Performance profiles](fig_profiles.png)", ""]
    if set(ALL_RUNS) & set(stats["metric"]):
        p += [f"Metrics ending in `_all_runs` include the runs that did not reach the goal "
              f"(ranked worst); `{SUCCESS}` tests the success rates.", ""]
    return "\n".join(p).rstrip("\n") + "\n"
