"""A fresh install reproduces results/reference: byte for byte on x86-64, statistically elsewhere.

What the installed numeric libraries compute is part of the result: a new numpy, scipy or
numba release could change a last bit. The CPU is not (boxpush.portable_math,
boxpush.operators; tests/test_dispatch.py checks every SIMD level of this machine). On
x86-64 this re-runs seed 0 of the committed reference sweep (both arenas, both methods)
and compares each run's steps.csv with the committed one byte for byte; on a difference it
names the library versions that differ from the reference runs'. On another architecture
the bits are not promised (a compiler may fuse a multiply-add in a library's C code), so
it re-runs all ten seeds and checks what a reader would check (tests/reference_check.py):
statuses and steps, Table III within 2 %, the same verdicts.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from reference_check import (
    bits_expected_to_match,
    byte_differences,
    statistical_differences,
)

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "results" / "reference"
RUNS = [f"{arena}_{alg}_seed0" for arena in ("map1", "map2") for alg in ("mopso", "nsga2")]
NOT_RESULTS = ("rerun-sdk", "machine", "numpy_simd")  # do not compute results (or should not)


def _sweep(out: Path, seeds: str) -> None:
    proc = subprocess.run([sys.executable, "-m", "experiments", "run", "-m", f"seed={seeds}",
                           "arena=map1,map2", "algorithm=mopso,nsga2", f"hydra.sweep.dir={out}"],
                          cwd=ROOT, capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stderr[-3000:]


@pytest.mark.slow
def test_the_reference_sweep_is_reproduced(tmp_path):
    out = tmp_path / "sweep"
    if not bits_expected_to_match():
        _sweep(out, "0..9")
        problems = statistical_differences(REFERENCE, out)
        assert not problems, "\n".join(problems)
        return
    _sweep(out, "0")
    differ = byte_differences(REFERENCE, out, RUNS)
    if differ:
        now = json.loads((out / RUNS[0] / "summary.json").read_text())["versions"]
        then = json.loads((REFERENCE / RUNS[0] / "summary.json").read_text())["versions"]
        changed = {k: (then.get(k), v) for k, v in now.items()
                   if then.get(k) != v and k not in NOT_RESULTS}
        pytest.fail(f"steps.csv differs from results/reference for {differ}; library versions "
                    f"(reference, now) that differ: {changed or 'none'} (constraints.txt holds "
                    f"the versions that reproduce it); CPU (reference, now): "
                    f"{then.get('numpy_simd')!r}, {now.get('numpy_simd')!r}")


def test_the_statistical_check_accepts_the_reference_and_sees_a_changed_result(tmp_path):
    # the check used off x86-64, tried here on copies of the committed files
    assert statistical_differences(REFERENCE, REFERENCE) == []
    import pandas as pd

    changed = tmp_path / "changed"
    shutil.copytree(REFERENCE, changed, ignore=shutil.ignore_patterns("*seed*"))
    runs = pd.read_csv(changed / "runs.csv")
    runs.loc[0, "steps"] += 1
    runs.to_csv(changed / "runs.csv", index=False)
    t3 = pd.read_csv(changed / "table3.csv")
    t3.loc[1, "energy_kJ_mean"] *= 1.03
    t3.to_csv(changed / "table3.csv", index=False)
    problems = statistical_differences(REFERENCE, changed)
    assert len(problems) == 2 and "steps" in problems[0] and "energy_kJ_mean" in problems[1]
    # a last-bit change is not a difference
    t3 = pd.read_csv(REFERENCE / "table3.csv")
    t3["energy_kJ_mean"] *= 1 + 1e-12
    same = tmp_path / "same"
    shutil.copytree(REFERENCE, same, ignore=shutil.ignore_patterns("*seed*"))
    t3.to_csv(same / "table3.csv", index=False)
    assert statistical_differences(REFERENCE, same) == []
