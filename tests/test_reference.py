"""A fresh install reproduces results/reference byte for byte (seed 0 of the paper's sweep).

What the installed numeric libraries compute is part of the result: a new numpy, scipy or
numba release could change a last bit. This test re-runs seed 0 of the committed reference
sweep (both arenas, both methods) and compares each run's steps.csv with the committed one;
on a difference it names the library versions that differ from the reference runs'.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "results" / "reference"
RUNS = [f"{arena}_{alg}_seed0" for arena in ("map1", "map2") for alg in ("mopso", "nsga2")]


@pytest.mark.slow
def test_seed_0_of_the_reference_sweep_is_reproduced_byte_for_byte(tmp_path):
    out = tmp_path / "sweep"
    proc = subprocess.run([sys.executable, "-m", "experiments", "run", "-m", "seed=0",
                           "arena=map1,map2", "algorithm=mopso,nsga2", f"hydra.sweep.dir={out}"],
                          cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    differ = [r for r in RUNS
              if (out / r / "steps.csv").read_bytes() != (REFERENCE / r / "steps.csv").read_bytes()]
    if differ:
        now = json.loads((out / RUNS[0] / "summary.json").read_text())["versions"]
        then = json.loads((REFERENCE / RUNS[0] / "summary.json").read_text())["versions"]
        changed = {k: (then.get(k), v) for k, v in now.items()
                   if then.get(k) != v and k != "rerun-sdk"}  # rerun does not compute results
        pytest.fail(f"steps.csv differs from results/reference for {differ}; library versions "
                    f"(reference, now) that differ: {changed or 'none'} (constraints.txt holds "
                    "the versions that reproduce it)")
