"""How a re-run of a committed sweep is compared with it: byte for byte, or statistically.

Byte for byte where the bits are expected to match (x86-64, at every SIMD level:
tests/test_dispatch.py). Elsewhere (another architecture) the reproduction is checked as
a reader of the paper would: the same status and number of steps for every run, Table III's
mean total energy and time within ``REL_TOL``, and the same verdicts (significant after
Holm at ``ALPHA``, and in which direction) in ``stats.csv``.
"""

from __future__ import annotations

import platform
from pathlib import Path

import pandas as pd

REL_TOL = 0.02  # Table III means: a changed last bit moved one run by 1.7 %, a group by 0.2 %
ALPHA = 0.05
TABLE3_COLUMNS = ("energy_kJ_mean", "time_s_mean", "steps_mean")
STATS_KEYS = ("metric", "algorithm", "baseline", "arena")


def bits_expected_to_match() -> bool:
    """True where the committed bits are expected to be reproduced exactly (x86-64)."""
    return platform.machine().lower() in ("x86_64", "amd64")


def byte_differences(reference: Path, new: Path, runs: list[str],
                     name: str = "steps.csv") -> list[str]:
    """The runs whose ``name`` file differs from the committed one, byte for byte."""
    return [r for r in runs if (new / r / name).read_bytes() != (reference / r / name).read_bytes()]


def statistical_differences(reference: Path, new: Path) -> list[str]:
    """What a reader would call a different result: one line per difference (empty: none)."""
    problems: list[str] = []
    ref_runs = pd.read_csv(reference / "runs.csv").set_index("run_dir")
    new_runs = pd.read_csv(new / "runs.csv").set_index("run_dir")
    for run in ref_runs.index:
        if run not in new_runs.index:
            problems.append(f"{run}: missing from the re-run")
            continue
        for col in ("status", "steps"):
            a, b = ref_runs.at[run, col], new_runs.at[run, col]
            if a != b:
                problems.append(f"{run}: {col} {b!r}, reference {a!r}")
    key = ["arena", "algorithm"]
    ref3 = pd.read_csv(reference / "table3.csv").set_index(key)
    new3 = pd.read_csv(new / "table3.csv").set_index(key)
    for idx in ref3.index:
        if idx not in new3.index:
            problems.append(f"table3 {idx}: missing from the re-run")
            continue
        for col in TABLE3_COLUMNS:
            a, b = float(ref3.at[idx, col]), float(new3.at[idx, col])
            if abs(b - a) > REL_TOL * abs(a):
                problems.append(f"table3 {idx} {col}: {b:.6g}, reference {a:.6g} "
                                f"(more than {REL_TOL:.0%} apart)")
    if (reference / "stats.csv").exists():
        problems += _verdict_differences(pd.read_csv(reference / "stats.csv"),
                                         pd.read_csv(new / "stats.csv"))
    return problems


def _verdicts(stats: pd.DataFrame) -> dict[tuple, str]:
    keys = [k for k in stats.columns if k in STATS_KEYS or k.startswith("budget")]
    out = {}
    for _, row in stats.iterrows():
        significant = bool(row["p_holm"] < ALPHA)
        side = "higher" if row["a12"] > 0.5 else "lower"
        out[tuple(row[k] for k in keys)] = f"significantly {side}" if significant else "n.s."
    return out


def _verdict_differences(ref: pd.DataFrame, new: pd.DataFrame) -> list[str]:
    a, b = _verdicts(ref), _verdicts(new)
    return [f"stats {k}: {b.get(k, 'missing')}, reference {v}" for k, v in a.items()
            if b.get(k) != v]
