"""The report's markdown: table3.md, steps.md, stats.md and report.md."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pandas as pd

from experiments.rundir.reading import flatten

from .naming import Names, method_name, natural
from .stats import ALPHA, SUCCESS
from .sweep import NOT_SET, SWEEP_JOBS, Sweep
from .tables import VERDICT_METRICS

# Table III of Ghosh et al. 2012, as published: sums of the chosen objective values.
PAPER_TABLE3: tuple[tuple[str, str, float, float, int], ...] = (
    ("1", "NSGA-II", 38.115, 696.57, 11),
    ("1", "MOPSO", 33.302, 649.51, 10),
    ("2", "NSGA-II", 56.235, 857.94, 13),
    ("2", "MOPSO", 52.886, 810.36, 13),
)
MAX_LISTED = 200  # rows of the "runs that did not reach the goal" list; runs.csv has all


def md(df: pd.DataFrame) -> str:
    return df.to_markdown(index=False, disable_numparse=True)


def mean_sd(mean: float, std: float, nd: int) -> str:
    """"1.234 ± 0.056" ("1.234 ± –" without a spread, "" without a mean)."""
    if mean is None or math.isnan(mean):
        return ""
    if std is None or math.isnan(std):
        return f"{mean:.{nd}f} ± –"
    return f"{mean:.{nd}f} ± {std:.{nd}f}"


# Table III's verdict headers: what each primary endpoint is, the paper's totals first
ENDPOINTS: dict[str, str] = {
    "total_energy_J": "Total energy (paper: sum of f2)",
    "total_time_s": "Total time (paper: sum of f1)",
    "physical_energy_J": "Physical energy (E1 + E2)",
    "physical_time_s": "Physical time (t1 + t2)",
}
# the relative-difference table: (table3.csv column stem, header)
REL_COLUMNS: tuple[tuple[str, str], ...] = (
    ("energy_kJ", "Total energy"), ("time_s", "Total time"), ("steps", "Steps"),
    ("physical_energy_kJ", "Physical energy"), ("physical_time_s", "Physical time"))


def verdict_header(metric: str, base: str) -> str:
    """"Physical energy (E1 + E2) vs NSGA-II": the header of a verdict column."""
    what, _, how = ENDPOINTS[metric].partition(" (")
    return f"{what} vs {base} ({how}"


def _pct(v: float) -> str:
    return "" if math.isnan(v) else f"{v:+.2f} %"


def _group_columns(df: pd.DataFrame, keys: list[str]) -> dict[str, Any]:
    cols: dict[str, Any] = {"World map": df["arena"]}
    cols.update({k: df[k] for k in keys if k != "arena"})
    return cols


def _title(algorithms: list[str], *, names: Names = method_name) -> str:
    return " vs ".join(names(a) for a in algorithms) or "no runs"


def table3_markdown(t3: pd.DataFrame, keys: list[str], baseline: str, *,
                    names: Names = method_name) -> str:
    """Table III layout (plus n, success rate, physical totals, CPU s per step, verdicts) and
    the relative differences to the baseline."""
    base = names(baseline)
    algorithms = list(dict.fromkeys(t3["algorithm"]))
    view = pd.DataFrame({
        **_group_columns(t3, keys), "Method": t3["method"],
        "Total Energy (kJ)": [mean_sd(m, s, 3) for m, s in zip(t3["energy_kJ_mean"],
                                                               t3["energy_kJ_std"], strict=True)],
        "Total Time (s)": [mean_sd(m, s, 2) for m, s in zip(t3["time_s_mean"], t3["time_s_std"],
                                                            strict=True)],
        "Total No of steps": [mean_sd(m, s, 2) for m, s in zip(t3["steps_mean"], t3["steps_std"],
                                                               strict=True)],
        "n (reached / runs)": [f"{a} / {b}" for a, b in zip(t3["reached"], t3["runs"],
                                                            strict=True)],
        "Success rate": ["" if math.isnan(v) else f"{100 * v:.0f} %" for v in t3["success_rate"]],
        "Physical energy (kJ)": [mean_sd(m, s, 3) for m, s in zip(
            t3["physical_energy_kJ_mean"], t3["physical_energy_kJ_std"], strict=True)],
        "Physical time (s)": [mean_sd(m, s, 2) for m, s in zip(
            t3["physical_time_s_mean"], t3["physical_time_s_std"], strict=True)],
        "Incomplete": t3["incomplete"].astype(str), "Missing": t3["missing"].astype(str),
        "CPU s / step": [mean_sd(m, s, 3) for m, s in zip(
            t3["planning_cpu_s_per_step_mean"], t3["planning_cpu_s_per_step_std"],
            strict=True)],
        **{verdict_header(m, base): t3[f"verdict_{m}"] for m in VERDICT_METRICS},
    })
    rel = t3[t3["algorithm"] != baseline]
    rel_view = pd.DataFrame({
        **_group_columns(rel, keys), "Method": rel["method"],
        **{f"{what} vs {base}": [_pct(v) for v in rel[f"rel_{stem}_vs_{baseline}_pct"]]
           for stem, what in REL_COLUMNS},
    })
    groups = "per arena" + "".join(f", {k}" for k in keys if k != "arena")
    parts = [
        f"# Table III: {_title(algorithms, names=names)} (this sweep)", "",
        "Mean ± sample standard deviation (ddof = 1; – with a single run) over the runs that "
        "reached the goal; n counts them, runs counts the finished runs (reached, max_steps "
        "or stuck). Incomplete and missing runs are counted in their own columns and are not "
        "part of the success rate. Total energy and time are the paper's totals: sums over "
        "the steps of the chosen solutions' f2 and f1 (they include the predicted remaining "
        "cost t3/E3 and the penalty E4). Physical energy and time are the sums of E1 + E2 "
        "and t1 + t2: what the robots spend. Both pairs are primary endpoints: the paper's "
        "totals because its claim is made on them, the physical ones because they are the "
        "cost of the plan. Blank: no run reached the goal.", "",
        "CPU s / step: the planning CPU seconds (summary.json `planning_cpu_s`, measured, so "
        "they vary between equal runs) divided by the run's steps, over the finished runs; "
        "blank for runs made before it was measured. The verdicts against "
        f"{base} in the same group, on each primary endpoint (the paper's total energy and "
        "time, then physical energy and time): better, worse (exact two-sided Mann-Whitney U "
        "test, "
        f"p_holm < {ALPHA} within its family: (C) the declared confirmatory family, (E) an "
        "exploratory one), equivalent (TOST within the equivalence margin) or inconclusive, "
        "with the Hodges-Lehmann shift in % of the baseline's median and its 95 % interval; "
        "see [stats.md](stats.md). LaTeX: [table3.tex](table3.tex).", "",
        md(view), "",
        f"## Relative difference to {base}", "",
        f"(method - {base}) / {base} of the means above, {groups}, in %; negative means "
        f"less than {base}. Blank where either mean is missing.", "",
        md(rel_view) if len(rel_view) else f"(no method other than {base})", "",
    ]
    return "\n".join(parts)


def steps_markdown(st: pd.DataFrame, combos: list[tuple[tuple[str, ...], str]],
                   keys: list[str], *, names: Names = method_name) -> str:
    """Tables I and II: per group and method, the per-step averages with their counts."""
    parts = ["# Tables I and II: energy and time per step", "",
             "Mean ± sample standard deviation, per step, over the finished runs that have "
             "that step (n; runs that reached the goal and runs that did not). Energy is the "
             "chosen f2 (J), time the chosen f1 (s), as in the paper; physical energy is "
             "E1 + E2, physical time t1 + t2.", ""]
    index: dict[tuple[Any, ...], list[int]] = {}
    cols = [*keys, "algorithm"]
    for i, row in enumerate(st[cols].itertuples(index=False, name=None)):
        index.setdefault(tuple(str(v) for v in row), []).append(i)
    for group, alg in combos:
        where = ", ".join([group[0], *(f"{k}={v}" for k, v in zip(keys[1:], group[1:],
                                                                  strict=True))])
        parts += [f"## {names(alg)}, {where}", ""]
        sub = st.iloc[index.get((*group, alg), [])]
        if not len(sub):
            parts += ["(no step data: no finished run with a readable steps.csv)", ""]
            continue
        view = pd.DataFrame({
            "Step": sub["step"].astype(str), "n": sub["n"].astype(str),
            "Average Energy (J)": [mean_sd(m, s, 2) for m, s in zip(
                sub["energy_J_mean"], sub["energy_J_std"], strict=True)],
            "Average Time (s)": [mean_sd(m, s, 2) for m, s in zip(
                sub["time_s_mean"], sub["time_s_std"], strict=True)],
            "Physical energy (J)": [mean_sd(m, s, 2) for m, s in zip(
                sub["physical_energy_J_mean"], sub["physical_energy_J_std"], strict=True)],
            "Physical time (s)": [mean_sd(m, s, 2) for m, s in zip(
                sub["physical_time_s_mean"], sub["physical_time_s_std"], strict=True)],
        })
        parts += [md(view), ""]
    return "\n".join(parts)


def paper_table3_markdown() -> str:
    view = pd.DataFrame([(m, meth, f"{e:.3f}", f"{t:.2f}", str(n))
                         for m, meth, e, t, n in PAPER_TABLE3],
                        columns=["World map", "Method", "Total Energy (kJ)", "Total Time (s)",
                                 "Total No of steps"])
    return md(view)


# ---------------------------------------------------------------------------- report.md

def _values(summaries: list[dict[str, Any]], key: str) -> dict[str, list[str]]:
    """Flattened sub-dict ``key`` of the summaries -> sorted distinct JSON-encoded values."""
    # each section (config.model, config.seed, ...) is encoded once per distinct value:
    # linear in the runs, and cheap when most runs share a section
    dicts = [s.get(key) for s in summaries]
    present = [d for d in dicts if isinstance(d, dict)]
    if not present:
        return {}
    some_lack = len(present) < len(dicts)
    sections = sorted({k for d in present for k in d}, key=str)
    seen: dict[str, set[str]] = {}
    for sec in sections:
        texts: set[str] = set()
        last: Any = object()
        lacking = some_lack
        for d in present:
            if sec not in d:
                lacking = True
                continue
            v = d[sec]
            if v is last or v == last:
                continue
            last = v
            texts.add(json.dumps(v, sort_keys=True))
        flats = [flatten(str(sec), json.loads(t)) for t in sorted(texts)]
        if lacking:
            flats.append({})
        keys = {k for f in flats for k in f}
        for f in flats:
            for k, v in f.items():
                # strings as they are, anything else as JSON (numbers keep their repr)
                seen.setdefault(k, set()).add(v if isinstance(v, str)
                                              else json.dumps(v, sort_keys=True))
            for k in keys - f.keys():  # a key only some runs have varies
                seen.setdefault(k, set()).add(NOT_SET)
    return {k: sorted(seen[k], key=natural) for k in sorted(seen)}


def _settings_table(values: dict[str, list[str]], what: str) -> str:
    if not values:
        return f"(no {what} in the summaries)"
    rows = [(k, ", ".join(v) if len(v) <= 12 else ", ".join(v[:12]) + f", … ({len(v)} values)",
             "" if len(v) == 1 else "**differs between runs**") for k, v in values.items()]
    table = pd.DataFrame(rows, columns=["Key", "Value(s)", "Note"])
    if not table["Note"].any():  # an all-blank column is noise
        table = table.drop(columns="Note")
    return md(table)


def _ints(values: Iterable[int]) -> str:
    return ", ".join(str(v) for v in sorted(values)) or "none"


def _seeds(values: set[int]) -> str:
    s = sorted(values)
    if len(s) > 20 and s == list(range(s[0], s[-1] + 1)):
        return f"{s[0]}..{s[-1]} ({len(s)} seeds)"
    return _ints(s)


def expected_runs_lines(sweep: Sweep) -> list[str]:
    """What sweep.json says is still to do: counts and the command that finishes the sweep."""
    if sweep.jobs is None:
        return []
    complete = {r.name for r in sweep.runs if r.summary is not None and r.name
                and r.status != "duplicate"}
    names = [j["name"] for j in sweep.jobs]
    done = sum(n in complete for n in names)
    on_disk = {r.name for r in sweep.runs if r.name}
    never = sum(n not in on_disk for n in names)
    died = len(names) - done - never
    line = (f"Expected runs ({SWEEP_JOBS}): {len(names)}; complete: {done}; not complete: "
            f"{len(names) - done} (never started: {never}; started but without a complete "
            f"summary.json: {died}).")
    out = [line, ""]
    if done < len(names):
        cmd = sweep.command or "(sweep.json names no command)"
        out += [f"Finish the sweep (runs that are complete are skipped): `{cmd}`", ""]
    return out


def report_markdown(sweep: Sweep, baseline: str, t3_md: str, steps_md: str,
                    figures: dict[str, list[str]], *, partial: bool = False,
                    stats_note: str = "", names: Names = method_name) -> str:
    root, runs, warnings = sweep.root, sweep.runs, sweep.warnings
    summaries = [r.summary for r in runs if r.finished and r.summary is not None]
    finished = [r for r in runs if r.finished]
    arenas = sorted({r.arena for r in runs if r.arena is not None}, key=natural)
    algorithms = list(dict.fromkeys(a for _, a in _combos(sweep, baseline)))
    seeds = {r.seed for r in runs if r.seed is not None}
    count = {s: sum(r.status == s for r in runs) for s in ("incomplete", "missing", "duplicate")}
    top = []
    for k in ("budget_evaluations", "distance"):
        vals = sorted({str(s.get(k)) for s in summaries}, key=natural)
        top.append(f"{k}: {', '.join(vals) or 'none'}")
    config = _values(summaries, "config")
    try:  # relative to the working directory when inside it, so committed reports stay portable
        shown = root.resolve().relative_to(Path.cwd().resolve())
    except ValueError:
        shown = root
    p: list[str] = []
    if partial:
        p += ["**PARTIAL report: the sweep did not finish (interrupted); only the runs that "
              "were complete are counted below.**", ""]
    p += [
        f"# Sweep report: {root.name}", "",
        f"Sweep directory: `{shown}`", "",
        f"Run directories: {len([r for r in runs if r.name])}; finished runs: {len(finished)} "
        f"(reached the goal: {sum(r.reached for r in runs)}); incomplete: "
        f"{count['incomplete']}; missing: {count['missing']}; duplicate: {count['duplicate']}.",
        "",
        *expected_runs_lines(sweep),
        "Files: [table3.md](table3.md) / [table3.csv](table3.csv) / [table3.tex](table3.tex), "
        "[stats.md](stats.md) / [stats.csv](stats.csv) / [stats.tex](stats.tex) (with "
        "families.csv, across.csv, profiles.csv, ranks.csv), [steps.md](steps.md) / "
        "[steps.csv](steps.csv), "
        "[runs.csv](runs.csv) (one row per run, including missing and incomplete ones), and "
        "the figures below.", "",
        "## Configuration", "",
        f"- Arenas: {', '.join(arenas) or 'none'}",
        f"- Algorithms: {', '.join(f'{names(g)} (`{g}`)' for g in algorithms) or 'none'}",
        f"- Baseline of the statistics: {names(baseline)} (`{baseline}`)",
        f"- Group keys (config keys that vary apart from the seed): "
        f"{', '.join(f'`{k}`' for k in sweep.group_keys)}",
        f"- Seeds: {_seeds(seeds)}",
        *(f"- {t}" for t in top), "",
        "### Model constants (summary.json `model`)", "",
        _settings_table(_values(summaries, "model"), "model constants"), "",
        "### Resolved job configuration (summary.json `config`)", "",
        "Settings common to all finished runs, then the ones that vary (arena, algorithm, "
        "seed are expected to).", "",
        _settings_table({k: v for k, v in config.items() if len(v) == 1}, "common settings"), "",
        _settings_table({k: v for k, v in config.items() if len(v) > 1}, "varying settings"), "",
        "### Versions (summary.json `versions`)", "",
        _settings_table(_values(summaries, "versions"), "versions"), "",
        "## Runs that are missing, incomplete or did not reach the goal", "",
    ]
    bad = [r for r in runs if not r.reached]
    if bad:
        keys = sweep.extra_keys()
        p.append(md(pd.DataFrame(
            [(r.name or "—", r.arena or "?", *(r.group.get(k, "?") for k in keys),
              names(r.algorithm) if r.algorithm else "?",
              "?" if r.seed is None else str(r.seed), r.status,
              r.problem or (r.summary or {}).get("message", "")) for r in bad[:MAX_LISTED]],
            columns=["Run directory", "World map", *keys, "Method", "Seed", "Status",
                     "Detail"])))
        if len(bad) > MAX_LISTED:
            p += ["", f"… and {len(bad) - MAX_LISTED} more (all of them in runs.csv)."]
    else:
        p.append(f"None: all {len(runs)} runs reached the goal.")
    p += ["", "## Warnings", ""]
    p += [f"- {w}" for w in warnings] or ["None."]
    p += ["", t3_md.replace("# Table III", "## Table III", 1).replace("\n## Relative",
                                                                        "\n### Relative"), ""]
    if stats_note:
        p += [stats_note, ""]
    p += ["## Table III as published (Ghosh et al. 2012, for comparison)", "",
          "These are the paper's numbers, not this sweep's. World map 1 and 2 of the paper "
          "are lost figures; this project's arenas are its own designs, so only the order "
          "of magnitude and the ranking of the methods can be compared.", "",
          paper_table3_markdown(), "",
          "The paper's totals are sums over the steps of the objective values f2 and f1 of "
          "the chosen solutions (Table I's energies add up to its 33.302 kJ). Each f1 and f2 "
          "includes the predicted remaining cost (t3 = k sqrt(S), E3 = k1 S) and f2 the "
          "penalty E4, so they are not the energy spent or the time taken; the columns "
          "'Total Energy' and 'Total Time' above are computed the same way for comparison, "
          "while 'Physical energy' (sum of E1 + E2) and 'Physical time' (sum of t1 + t2) are "
          "what the robots really spend.", "",
          steps_md.replace("\n## ", "\n### ").replace("# Tables I", "## Tables I", 1), "",
          "## Figures", ""]
    from .naming import safe_name

    for arena in arenas:
        p += [f"### {arena}", ""]
        for kind, what in (("trajectories", "Trajectories"), ("fronts", "First-step fronts")):
            fname = f"fig_{kind}_{safe_name(arena)}.png"
            if fname in figures.get(arena, []):
                p += [f"![{what}, {arena}]({fname})", ""]
            else:
                p += [f"{what}: no figure (no finished run with readable data on {arena}).", ""]
        for fname in figures.get(arena, []):
            if fname.startswith("fig_budget_"):
                p += [f"![Success rate and total energy against the budget, {arena}]"
                      f"({fname})", ""]
    for fname in figures.get("", []):
        if fname == "fig_cd.png":
            p += ["### All arenas: rank comparison", "",
                  f"![Critical-difference diagrams (see stats.md)]({fname})", ""]
        else:
            p += ["### All arenas: performance profiles", "",
                  f"![Performance profiles (see stats.md)]({fname})", ""]
    return "\n".join(p).rstrip("\n") + "\n"


def _combos(sweep: Sweep, baseline: str) -> list[tuple[tuple[str, ...], str]]:
    from .tables import combos

    return combos(sweep, baseline)


__all__ = ["PAPER_TABLE3", "SUCCESS", "md", "paper_table3_markdown", "report_markdown",
           "steps_markdown", "table3_markdown"]
