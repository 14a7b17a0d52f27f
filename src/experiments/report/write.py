"""write_report: read a sweep folder, compute the tables and statistics, write every file."""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from boxpush.atomic import atomic_write_text
from boxpush.errors import InputError, Typed
from experiments.config.schema import DEFAULT_BASELINE
from experiments.rundir.layout import SUMMARY
from experiments.rundir.runfiles import unwritable

from . import analysis, figures, latex, markdown, profiles, statspage, tables
from .naming import MethodNames, natural, safe_name
from .runs import read_sweep, runs_frame
from .stats import COLUMNS, Ranks
from .sweep import ReportError, Sweep


@dataclass
class ReportResult:
    """Files written (in writing order) and the warnings about damaged or odd runs."""

    files: list[Path] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def _write_text(path: Path, text: str) -> None:
    atomic_write_text(path, text)


def _write_csv(path: Path, df: pd.DataFrame) -> None:
    _write_text(path, df.to_csv(index=False, lineterminator="\n"))


def _labels(sweep: Sweep) -> dict[str, str]:
    """algorithm.label of the runs' configs (a YAML file's display name), if they have one."""
    out: dict[str, str] = {}
    for r in sweep.runs:
        alg = ((r.summary or {}).get("config") or {}).get("algorithm")
        if r.algorithm and isinstance(alg, dict) and isinstance(alg.get("label"), str):
            out.setdefault(r.algorithm, alg["label"])
    return out


def resolve_baseline(sweep: Sweep, baseline: str | None) -> tuple[str, str]:
    """The baseline and a note ("" when the statistics can be computed).

    An explicit ``baseline`` (or a ``report.baseline`` in the runs' config other than the
    default) that is not one of the sweep's algorithms raises InputError; the default that
    is not in the sweep only skips the statistics, with a note.
    """
    algorithms = sorted({r.algorithm for r in sweep.runs if r.algorithm}, key=natural)
    explicit = baseline is not None
    if baseline is None:
        configured = {((r.summary or {}).get("config") or {}).get("report", {}).get("baseline")
                      for r in sweep.runs if r.finished}
        configured = {c for c in configured if isinstance(c, str)}
        if len(configured) > 1:
            sweep.warnings.append("report.baseline differs between runs ("
                                  f"{', '.join(sorted(configured))}); using {DEFAULT_BASELINE}")
        baseline = configured.pop() if len(configured) == 1 else DEFAULT_BASELINE
        explicit = baseline != DEFAULT_BASELINE
    if baseline not in algorithms:
        rule = f"must be one of the sweep's algorithms: {', '.join(algorithms) or 'none'}"
        if explicit:
            raise InputError("report.baseline", Typed(baseline), rule)
        return baseline, (f"No statistics: the baseline `{baseline}` (the default "
                          f"report.baseline) has no runs in this sweep; choose one with "
                          f"`python -m experiments report DIR --baseline NAME` "
                          f"(NAME: {', '.join(algorithms) or 'none'}).")
    return baseline, ""


def _ranks_table(ranks: list[Ranks]) -> pd.DataFrame:
    rows = []
    for r in ranks:
        for a in r.mean_ranks.index:
            row = {"metric": r.metric, "algorithm": a, "mean_rank": float(r.mean_ranks[a]),
                   "problems": r.blocks, "friedman_chi2": r.statistic, "friedman_p": r.p,
                   "cd": r.cd}
            row.update({f"p_vs_{b}": float(r.pairwise.loc[a, b]) for b in r.mean_ranks.index})
            rows.append(row)
    return pd.DataFrame(rows)


def _check_writable(folder: Path) -> None:
    """Raise ReportError (one line) unless a file can be made in ``folder``, and it is not a
    run's own folder (the report's steps.csv would replace the run's)."""
    if (folder / SUMMARY).is_file():
        raise ReportError(f"{folder}: is a run's folder (it holds {SUMMARY}); the report would "
                          "replace its steps.csv: write it elsewhere with --out DIR")
    problem = unwritable(folder)
    if problem is not None:
        raise ReportError(f"{folder}: the report cannot be written there ({problem[1]}); "
                          "write it elsewhere with --out DIR")


def write_report(sweep_dir: str | os.PathLike[str], *, partial: bool = False,
                 baseline: str | None = None,
                 out: str | os.PathLike[str] | None = None) -> ReportResult:
    """Write table3, stats, steps, runs, the figures and report.md into the sweep directory
    (or into ``out``, for a sweep directory that cannot be written).

    ``partial`` marks report.md as the report of an interrupted sweep. ``baseline`` (an
    algorithm.name of the sweep; default: the runs' report.baseline, else nsga2) is what
    every other algorithm is compared with. Damaged run files are named in the returned
    warnings, never fatal. Raises ReportError if the directory does not exist or holds no
    run directories or the report cannot be written (a read-only folder, a full disk: one
    line), InputError for a baseline that is not in the sweep (nothing written).
    """
    sweep = read_sweep(Path(sweep_dir))
    root = Path(out) if out is not None else Path(sweep_dir)
    _check_writable(root)
    # every file is made in a staging folder first and moved in only when all are written:
    # a report that fails (a full disk) leaves the folder as it was, never half a report
    staging = None
    try:
        staging = Path(tempfile.mkdtemp(prefix=".report-", dir=root))
        result = _write_all(sweep, staging, partial, baseline)
        for f in result.files:
            os.replace(f, root / f.name)
        result.files = [root / f.name for f in result.files]
        return result
    except OSError as exc:
        shown = exc.filename if exc.filename and staging is None else root
        raise ReportError(f"{shown}: the report could not be written "
                          f"({exc.strerror or type(exc).__name__}); write it elsewhere with "
                          "--out DIR") from None
    finally:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)


def _write_all(sweep: Sweep, root: Path, partial: bool, baseline: str | None) -> ReportResult:
    names = MethodNames(_labels(sweep))
    baseline, note = resolve_baseline(sweep, baseline)
    if note:
        sweep.warnings.append(note)
    result = ReportResult(warnings=sweep.warnings)
    keys = sweep.group_keys
    frame = runs_frame(sweep)
    st = analysis.compute(sweep, frame, baseline, note)
    stats, ranks, note = st.stats, st.ranks, st.note
    t3 = tables.table3(sweep, baseline, stats, names=names)
    st_steps = tables.steps_table(sweep, baseline, names=names)
    combos = tables.combos(sweep, baseline)
    t3_md = markdown.table3_markdown(t3, keys, baseline, names=names)
    steps_md = markdown.steps_markdown(st_steps, combos, keys, names=names)
    stats_csv = stats if stats is not None else pd.DataFrame(columns=[*COLUMNS, *keys])
    outputs: list[tuple[str, pd.DataFrame | str]] = [
        ("table3.csv", t3), ("table3.md", t3_md),
        ("table3.tex", latex.table3_tex(t3, keys, baseline, names=names)),
        ("stats.csv", stats_csv),
        ("stats.md", statspage.stats_markdown(st, keys, baseline, names=names))]
    if stats is not None:
        outputs += [("stats.tex", latex.stats_tex(stats, keys, baseline, names=names)),
                    ("families.csv", st.families)]
    if st.across is not None and len(st.across):
        outputs.append(("across.csv", st.across))
    if st.profiles is not None and len(st.profiles):
        outputs.append(("profiles.csv", st.profiles))
    if ranks:
        outputs.append(("ranks.csv", _ranks_table(ranks)))
    outputs += [("steps.csv", st_steps), ("steps.md", steps_md),
                ("runs.csv", tables.runs_table(sweep, names=names))]
    for name, content in outputs:
        path = root / name
        if isinstance(content, pd.DataFrame):
            _write_csv(path, content)
        else:
            _write_text(path, content.rstrip("\n") + "\n")
        result.files.append(path)
    drawn: dict[str, list[str]] = {}  # figure files by arena ("": the sweep's)
    arenas = sorted({r.arena for r in sweep.runs if r.arena is not None}, key=natural)
    for arena in arenas:
        safe = safe_name(arena)
        for kind, plot in (("trajectories", figures.plot_trajectories),
                           ("fronts", figures.plot_fronts)):
            path = root / f"fig_{kind}_{safe}.png"
            if plot(sweep, arena, path, baseline, names=names):
                drawn.setdefault(arena, []).append(path.name)
                result.files.append(path)
        for kind, plot in (("budget", figures.plot_budget), ("noise", figures.plot_noise)):
            path = root / f"fig_{kind}_{safe}.png"
            if plot(frame, keys, arena, path, baseline, names=names):
                drawn.setdefault(arena, []).append(path.name)
                result.files.append(path)
    path = root / "fig_cd.png"
    if figures.plot_cd(ranks, path, baseline, names=names):
        drawn.setdefault("", []).append(path.name)
        result.files.append(path)
    path = root / "fig_profiles.png"
    if st.profiles is not None and profiles.plot_profiles(frame, keys, st.profiles, path,
                                                          baseline, names=names):
        drawn.setdefault("", []).append(path.name)
        result.files.append(path)
    report = root / "report.md"
    _write_text(report, markdown.report_markdown(sweep, baseline, t3_md, steps_md, drawn,
                                                 partial=partial, stats_note=note,
                                                 names=names))
    result.files.append(report)
    return result
