"""Table III under the paper's decision rule and under the fixed one, beside the fronts' order.

    python scripts/decision_rules.py [--front DIR] [--fixed DIR] [--fronts DIR]
                                     [--evaluations N]

Reads the runs.csv of two sweeps of the same configs that differ only in
``planner.decision``: ``--front`` (default results/extended/paper_arenas, the paper's rule,
its groups at ``--evaluations``, default 10000, with the Euclidean distance) and ``--fixed``
(default results/decision/fixed). ``--fronts`` (default results/fronts/reference) is the
same-state fronts benchmark, whose per-run medians give the order of front quality.
Prints, as markdown:

- per arena and endpoint, each optimiser's mean under each rule and its rank among the
  optimisers (1 = lowest), and the spread of the optimisers' means in % of NSGA-II's;
- per arena, the order of the optimisers by the fronts' IGD+ (median of the per-run means)
  and by ``regret_fixed``, and whether each rule's Table III order on each endpoint is that
  order (Kendall's tau between the two orders);
- what the rule changes per optimiser, paired by seed (the same seed gives the same random
  streams under both rules): the Hodges-Lehmann estimate of fixed - front (median of the
  Walsh averages) in % of the front rule's median, Tukey's exact 95 % interval and the
  exact two-sided Wilcoxon signed-rank p, Holm-adjusted over all rows of the table (one
  family).

Kendall's tau of four optimisers moves in steps of 1/3 and carries no uncertainty: it says
whether two orders agree, not whether the disagreement is more than noise (the verdicts in
each sweep's stats.md say that). Table III's order is by means, the fronts' by medians.

Only runs that reached the goal are used (every run of both committed sweeps does). Both
sweeps must hold the same seeds of every arena and optimiser, NSGA-II among them. Nothing
is written; a folder without runs.csv, or sweeps that do not match, is one line and exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import kendalltau

from experiments.report import exact, stats

ENDPOINTS = {"total_energy_J": ("total energy", "kJ", 1e-3),
             "total_time_s": ("total time", "s", 1.0),
             "physical_energy_J": ("physical energy", "kJ", 1e-3),
             "physical_time_s": ("physical time", "s", 1.0)}
ORDER = ["nsga2", "mopso", "mopso_tuned", "smsemoa"]
NAMES = {"nsga2": "NSGA-II", "mopso": "MOPSO", "mopso_tuned": "MOPSO-tuned",
         "smsemoa": "SMS-EMOA"}


def _fail(line: str) -> None:
    print(f"error: {line}", file=sys.stderr)
    sys.exit(2)


def _runs(folder: Path, evaluations: int) -> pd.DataFrame:
    """The runs of ``folder`` at ``evaluations`` per step with the Euclidean distance."""
    path = folder / "runs.csv"
    if not path.is_file():
        _fail(f"{folder}: holds no runs.csv (write it with python -m experiments report "
              f"{folder})")
    runs = pd.read_csv(path)
    return runs[(runs["budget_evaluations"] == evaluations) & (runs["distance"] == "euclidean")]


def _check_matching(both: pd.DataFrame) -> None:
    """Both rules hold the same seeds of every arena and optimiser, and NSGA-II is there."""
    seeds = both.groupby(["arena", "algorithm", "rule"])["seed"].apply(frozenset).unstack("rule")
    if "nsga2" not in set(both["algorithm"]):
        _fail("no NSGA-II runs (the baseline of the spread) in the folders given")
    for (arena, algo), row in seeds.iterrows():
        front, fixed = row.get("front"), row.get("fixed")
        if not isinstance(front, frozenset) or not isinstance(fixed, frozenset) or front != fixed:
            _fail(f"{arena} {algo}: the two sweeps hold other seeds (front rule: "
                  f"{sorted(front) if isinstance(front, frozenset) else 'none'}, fixed rule: "
                  f"{sorted(fixed) if isinstance(fixed, frozenset) else 'none'})")


def _front_order(fronts: Path) -> dict[str, dict[str, list[str]]]:
    """Per arena: the optimisers by the median of their per-run mean IGD+ and regret_fixed
    (ascending: best first)."""
    rows = pd.read_csv(fronts / "front_quality.csv")
    per_run = rows.groupby(["arena", "algorithm", "seed"])[["igd_plus", "regret_fixed"]].mean()
    med = per_run.groupby(["arena", "algorithm"]).median().reset_index()
    return {arena: {m: list(g.sort_values(m)["algorithm"]) for m in ("igd_plus", "regret_fixed")}
            for arena, g in med.groupby("arena")}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--front", type=Path, default=Path("results/extended/paper_arenas"))
    parser.add_argument("--fixed", type=Path, default=Path("results/decision/fixed"))
    parser.add_argument("--fronts", type=Path, default=Path("results/fronts/reference"))
    parser.add_argument("--evaluations", type=int, default=10000)
    args = parser.parse_args()

    front = _runs(args.front, args.evaluations).assign(rule="front")
    fixed = _runs(args.fixed, args.evaluations).assign(rule="fixed")
    both = pd.concat([front, fixed], ignore_index=True)
    both = both[both["status"] == "reached"]
    _check_matching(both)
    algos = [a for a in ORDER if a in set(both["algorithm"])]
    arenas = sorted(both["arena"].unique())
    counts = both.groupby(["rule", "arena", "algorithm"]).size()
    print("# Table III under the paper's decision rule and under the fixed one\n")
    print("Written by `python scripts/decision_rules.py` (see its docstring) from the "
          "committed runs.csv files.\n")
    print(f"Runs that reached the goal per rule, arena and optimiser: {counts.min()} to "
          f"{counts.max()} (front rule: {args.front}, {args.evaluations} evaluations; fixed "
          f"rule: {args.fixed}).\n")

    order = _front_order(args.fronts) if (args.fronts / "front_quality.csv").is_file() else {}
    print("## Means and ranks (1 = lowest) under each rule\n")
    print("| arena | endpoint | rule | " + " | ".join(NAMES[a] for a in algos)
          + " | spread (% of NSGA-II) |")
    print("|---|---|---|" + "---|" * len(algos) + "---|")
    taus: list[str] = []
    for arena in arenas:
        for metric, (label, unit, scale) in ENDPOINTS.items():
            for rule in ("front", "fixed"):
                sub = both[(both["arena"] == arena) & (both["rule"] == rule)]
                means = sub.groupby("algorithm")[metric].mean().reindex(algos)
                ranks = means.rank(method="min").astype(int)
                spread = (means.max() - means.min()) / means["nsga2"] * 100
                cells = [f"{means[a] * scale:.3f} ({ranks[a]})" if unit == "kJ"
                         else f"{means[a] * scale:.2f} ({ranks[a]})" for a in algos]
                print(f"| {arena} | {label} ({unit}) | {rule} | " + " | ".join(cells)
                      + f" | {spread:.2f} |")
                seqs: dict[tuple[str, ...], list[str]] = {}  # one row per distinct order
                for quality, seq in order.get(arena, {}).items():
                    seqs.setdefault(tuple(a for a in seq if a in algos), []).append(quality)
                for common, qualities in seqs.items():
                    tau = kendalltau(range(len(common)),
                                     [int(ranks[a]) for a in common]).statistic
                    taus.append(f"| {arena} | {label} | {rule} | {', '.join(qualities)} | "
                                f"{' < '.join(NAMES[a] for a in common)} | {tau:+.2f} |")
    if taus:
        print("\n## Does Table III's order follow the fronts' order?\n")
        print("Kendall's tau between an endpoint's ranks (lowest first) and the fronts "
              "benchmark's order (best first): +1 the same order, -1 the reverse.\n")
        print("| arena | endpoint | rule | fronts' order by | order (best first) | tau |")
        print("|---|---|---|---|---|---|")
        print("\n".join(taus))

    print("\n## What the fixed rule changes (fixed - front, paired by seed)\n")
    print("Hodges-Lehmann estimate of the paired differences in % of the front rule's median, "
          "Tukey's exact 95 % interval, exact two-sided Wilcoxon signed-rank p, Holm over the "
          "rows of this table.\n")
    rows = []
    for arena in arenas:
        for algo in algos:
            sel = both[(both["arena"] == arena) & (both["algorithm"] == algo)]
            pairs = sel.pivot_table(index="seed", columns="rule", values=list(ENDPOINTS))
            for metric, (label, _, _) in ENDPOINTS.items():
                d = (pairs[(metric, "fixed")] - pairs[(metric, "front")]).to_numpy(float)
                base = float(np.median(pairs[(metric, "front")]))
                s = exact.paired_shift(d)
                rows.append({"arena": arena, "algo": algo, "label": label,
                             "shift": s.estimate / base * 100, "low": s.low / base * 100,
                             "high": s.high / base * 100, "p": exact.wilcoxon(d).p,
                             "n": len(d)})
    p_holm = stats.holm([r["p"] for r in rows])
    print("| arena | optimiser | endpoint | shift % [95 % interval] | p_holm | pairs |")
    print("|---|---|---|---|---|---|")
    for r, p in zip(rows, p_holm, strict=True):
        print(f"| {r['arena']} | {NAMES[r['algo']]} | {r['label']} | {r['shift']:+.2f} "
              f"[{r['low']:+.2f}, {r['high']:+.2f}] | {p:.2g} | {r['n']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
