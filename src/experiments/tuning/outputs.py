"""What a tuning leaves: the tuned algorithm config, the tuning curves, the test table."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from boxpush.errors import Typed

from .protocol import TuningError, load_space
from .study import TRIALS, _read_trials, best_trial

SUFFIX = "_optuna"  # conf/algorithm/<algorithm>_optuna.yaml


def _yaml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v) if isinstance(v, float) else str(v)


def tuned_yaml(algorithm: str, label: str, protocol: dict[str, Any],
               rows: list[dict[str, Any]]) -> str:
    """The text of conf/algorithm/<algorithm>_optuna.yaml: the best trial's parameters over
    ``algorithm``'s own config, with a header saying how it was made."""
    best = best_trial(rows)
    train = protocol["train"]
    lines = [
        f"# {label} tuned by the one protocol of every optimiser (docs/tuning.md):",
        f"#   python -m experiments tune algorithm={algorithm}",
        f"# Optuna {_optuna_version()} TPESampler(seed={protocol['sampler_seed']}, "
        f"n_startup_trials={protocol['startup_trials']}), {len(rows)} trials, "
        f"{protocol['budget_evaluations']} evaluations per step,",
        f"# planner.distance={protocol['planner']['distance']}; training: generated arenas "
        f"{train['generator_seeds']} x run seeds {train['run_seeds']}.",
        f"# Best: trial {best['number']} of {len(rows)}, objective {best['value']:.4f} (mean "
        f"over instances of (E / E_ref + T / T_ref) / 2,",
        f"# reference: {protocol['reference_algorithm']} as committed; "
        f"{best['failed']} of its training runs failed). Trials: "
        f"results/tuning/{algorithm}/trials.csv.",
        "defaults:",
        f"  - {algorithm}",
        "  - _self_",
        "",
        f"name: {algorithm}{SUFFIX}",
        f"label: {label}-optuna",
    ]
    nested: dict[str, dict[str, Any]] = {}
    for key, value in best["params"].items():
        head, _, tail = key.partition(".")
        if tail:
            nested.setdefault(head, {})[tail] = value
        else:
            lines.append(f"{key}: {_yaml_value(value)}")
    for head, sub in nested.items():
        lines.append(f"{head}:")
        lines += [f"  {k}: {_yaml_value(v)}" for k, v in sub.items()]
    return "\n".join(lines) + "\n"


def _optuna_version() -> str:
    import optuna

    return optuna.__version__


def best_so_far(values: list[float]) -> list[float]:
    out, best = [], math.inf
    for v in values:
        best = min(best, v)
        out.append(best)
    return out


def write_curve(out: Path, algorithms: list[str], labels: dict[str, str]) -> Path:
    """results/tuning/curve.png: best-so-far objective against trial, one line per optimiser,
    each trial's value as a dot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    for algorithm in algorithms:
        rows = _read_trials(out / algorithm / TRIALS, load_space(algorithm))
        if not rows:
            continue
        x = [r["number"] + 1 for r in rows]
        values = [r["value"] for r in rows]
        line, = ax.step(x, best_so_far(values), where="post", label=labels[algorithm])
        ax.plot(x, values, ".", color=line.get_color(), alpha=0.4)
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.axhline(1.0, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("trial")
    ax.set_ylabel("objective (1 = the reference run)")
    ax.set_title("Tuning curves: best so far (line) and each trial (dots)")
    ax.legend()
    fig.tight_layout()
    path = out / "curve.png"
    fig.savefig(path, dpi=120, metadata={"Software": None})
    plt.close(fig)
    return path


TEST_COLUMNS = ("algorithm", "config", "instance", "status", "steps", "total_energy_J",
                "total_time_s", "score")


def write_test(out: Path, rows: list[dict[str, Any]]) -> tuple[Path, Path]:
    """test.csv (every test run) and test.md (mean score per algorithm and config, over the
    held-out generated arenas and over the hand-made ones)."""
    csv_path = out / "test.csv"
    with open(csv_path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(TEST_COLUMNS)
        for r in rows:
            w.writerow([r[c] if not isinstance(r[c], float) else f"{r[c]:.6g}"
                        for c in TEST_COLUMNS])
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in rows:
        kind = "generated" if r["instance"].startswith("generated") else "hand-made"
        groups.setdefault((r["algorithm"], r["config"], kind), []).append(r)
    lines = ["| algorithm | config | arenas | runs | reached | mean score | mean energy [J] | "
             "mean time [s] |", "|---|---|---|---|---|---|---|---|"]
    for (alg, cfg, kind), rs in sorted(groups.items()):
        scores = [r["score"] for r in rs if math.isfinite(r["score"])]
        mean = sum(scores) / len(scores) if scores else math.nan
        lines.append(f"| {alg} | {cfg} | {kind} | {len(rs)} | "
                     f"{sum(r['status'] == 'reached' for r in rs)} | {mean:.4f} | "
                     f"{sum(r['total_energy_J'] for r in rs) / len(rs):.1f} | "
                     f"{sum(r['total_time_s'] for r in rs) / len(rs):.1f} |")
    md_path = out / "test.md"
    md_path.write_text("\n".join(lines + paired_lines(rows)) + "\n")
    return csv_path, md_path


def read_test(out: Path) -> list[dict[str, Any]]:
    """The rows of ``out``/test.csv, as write_test wrote them (numbers as floats)."""
    path = out / "test.csv"
    if not path.is_file():
        raise TuningError("out", Typed(str(out)), "must hold a test.csv (run action=test)")
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for c in ("steps", "total_energy_J", "total_time_s", "score"):
            r[c] = float(r[c])
    return rows


# the tuned-against-tuned table: each optimiser against the reference, and MOPSO against
# SMS-EMOA, once with the default configs and once with the tuned ones
PAIRS = (("mopso", "nsga2"), ("smsemoa", "nsga2"), ("mopso", "smsemoa"))


def _verdict(sh, p_holm: float, margin_pct: float, alpha: float) -> str:
    if p_holm < alpha:
        return "A lower" if sh.estimate < 0 else "A higher"
    if -margin_pct < sh.low and sh.high < margin_pct:
        return "equivalent"
    return "inconclusive"


def paired_lines(rows: list[dict[str, Any]]) -> list[str]:
    """Markdown: optimiser A against B on the same test instances (the same arena and run
    seed), default against default and tuned against tuned, over the generated arenas, the
    hand-made ones and all: the score difference A - B (in % of the reference's score, which
    is 1), its Hodges-Lehmann estimate with the exact 95 % interval, the instances where A
    scores lower, and the exact Wilcoxon signed-rank p, Holm over the table's rows."""
    from experiments.report.exact import paired_shift, wilcoxon
    from experiments.report.stats import ALPHA, MARGIN, holm

    margin_pct = 100.0 * MARGIN  # the reports' default equivalence margin, in % of the score

    score = {(r["config"], r["instance"]): r["score"] for r in rows}
    instances = sorted({r["instance"] for r in rows})
    kinds = {"generated": [i for i in instances if i.startswith("generated")],
             "hand-made": [i for i in instances if not i.startswith("generated")]}
    kinds["all"] = instances
    table = []
    for tuned in (False, True):
        for a, b in PAIRS:
            ca, cb = (f"{a}{SUFFIX}", f"{b}{SUFFIX}") if tuned else (a, b)
            for kind, insts in kinds.items():
                pairs = [(score[(ca, i)], score[(cb, i)]) for i in insts
                         if (ca, i) in score and (cb, i) in score]
                d = [100.0 * (x - y) for x, y in pairs if math.isfinite(x - y)]
                if not d:
                    continue
                table.append((ca, cb, kind, d, paired_shift(d, ALPHA), wilcoxon(d)))
    if not table:
        return []
    adjusted = holm([t[5].p for t in table])
    lines = ["", "## Tuned against tuned, default against default",
             "",
             "Paired by test instance (the same arena and run seed). Difference = score A - "
             "score B in % of the reference's score (lower is better for A); shift = "
             "Hodges-Lehmann estimate of the paired differences with its exact 95 % "
             "interval; p = exact Wilcoxon signed-rank test (two-sided), p_holm = Holm over "
             "the table's rows (one exploratory family). Equivalent = not different and the "
             f"95 % interval inside +-{margin_pct:g} % (two one-sided tests at 2.5 % each, "
             "not adjusted).",
             "",
             "| A | B | arenas | pairs | A lower | shift [95 % CI] | p | p_holm | verdict |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (ca, cb, kind, d, sh, w), ph in zip(table, adjusted, strict=True):
        lines.append(f"| {ca} | {cb} | {kind} | {len(d)} | {sum(x < 0 for x in d)} | "
                     f"{sh.estimate:+.2f} % [{sh.low:+.2f}, {sh.high:+.2f}] | "
                     f"{w.p:.3g} | {ph:.3g} | {_verdict(sh, ph, margin_pct, ALPHA)} |")
    return lines
