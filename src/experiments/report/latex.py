"""table3.tex and stats.tex: booktabs tables for papers, via pandas' Styler.

Each file is a ``tabular`` (stats.tex a ``longtable``) with \\toprule, \\midrule and
\\bottomrule; it needs ``\\usepackage{booktabs}`` (and ``longtable``). Cell text is escaped
for LaTeX here, so a method or arena name with an underscore prints as it reads.
"""

from __future__ import annotations

import pandas as pd

from .markdown import mean_sd, verdict_header
from .naming import Names, method_name
from .tables import VERDICT_METRICS

_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
            "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
            "^": r"\textasciicircum{}", "±": r"$\pm$", "–": "--", "—": "---"}


def escape(text: object) -> str:
    """Text with LaTeX's special characters escaped (and ± as $\\pm$)."""
    return "".join(_SPECIAL.get(c, c) for c in str(text))


def _tex(df: pd.DataFrame, caption: str, label: str, *, longtable: bool = False) -> str:
    view = df.map(escape)
    view.columns = [escape(c) for c in view.columns]
    styler = view.style.hide(axis="index")
    out = styler.to_latex(hrules=True, column_format="l" * len(view.columns),
                          environment="longtable" if longtable else None,
                          caption=escape(caption), label=label,
                          position=None if longtable else "htbp")
    return out.rstrip("\n") + "\n"


def table3_tex(t3: pd.DataFrame, keys: list[str], baseline: str, *,
               names: Names = method_name) -> str:
    """Table III: mean ± sd of the totals over the runs that reached the goal, per group, and
    the verdicts on the primary endpoints."""
    cols: dict[str, object] = {"World map": t3["arena"]}
    cols.update({k: t3[k] for k in keys if k != "arena"})
    cols.update({
        "Method": t3["method"],
        "Total energy (kJ)": [mean_sd(m, s, 3) for m, s in zip(t3["energy_kJ_mean"],
                                                             t3["energy_kJ_std"], strict=True)],
        "Total time (s)": [mean_sd(m, s, 2) for m, s in zip(t3["time_s_mean"], t3["time_s_std"],
                                                          strict=True)],
        "Steps": [mean_sd(m, s, 2) for m, s in zip(t3["steps_mean"], t3["steps_std"],
                                               strict=True)],
        "Reached": [f"{a}/{b}" for a, b in zip(t3["reached"], t3["runs"], strict=True)],
        "Physical energy (kJ)": [mean_sd(m, s, 3) for m, s in zip(
            t3["physical_energy_kJ_mean"], t3["physical_energy_kJ_std"], strict=True)],
        "Physical time (s)": [mean_sd(m, s, 2) for m, s in zip(
            t3["physical_time_s_mean"], t3["physical_time_s_std"], strict=True)],
        **{verdict_header(m, names(baseline)): t3[f"verdict_{m}"] for m in VERDICT_METRICS}})
    return _tex(pd.DataFrame(cols), "Totals per group (mean ± sample sd over the runs that "
                "reached the goal) and the verdicts against the baseline on the primary "
                "endpoints: the paper's total energy and time (sums of the chosen f2 and f1), "
                "then the physical energy and time the robots spend (E1 + E2, t1 + t2) "
                "(Hodges-Lehmann shift in % of the baseline median with its 95 % interval; "
                "p_holm within the family, C confirmatory, E exploratory)",
                "tab:boxpush-table3")


def stats_tex(stats: pd.DataFrame, keys: list[str], baseline: str, *,
              names: Names = method_name) -> str:
    """Every comparison: medians, the shift and A12 with intervals, test, p, family, verdict."""
    from .statspage import comparison_view

    view = comparison_view(stats, keys, names(baseline), names, with_keys=True)
    return _tex(view, f"Every algorithm against {names(baseline)} per group and metric",
                "tab:boxpush-stats", longtable=True)
