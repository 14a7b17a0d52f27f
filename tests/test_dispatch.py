"""The model's bits do not depend on the CPU's vector instructions (numpy's SIMD dispatch, libm's).

tests/dispatch_probe.py evaluates real steps, short planned runs of every shipped optimiser,
the lattice and the fronts benchmark's states, and prints digests of their bits. This test
runs it in subprocesses under every dispatch level numpy can fall back to on this machine
(NPY_DISABLE_CPU_FEATURES: X86_V2, X86_V3, X86_V4 where present on x86-64, the same idea
on arm64) and, on x86-64 Linux, with glibc's libm made to choose its non-FMA builds too
(GLIBC_TUNABLES, as on a CPU without FMA) and numba compiling for a generic x86-64
(NUMBA_CPU_NAME), and asserts that every digest is the same. On a
difference it names the checks and which of numpy's own functions differ there, so that
the cause can be found. Slow: one probe is about 30 s.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PROBE = ROOT / "tests" / "dispatch_probe.py"
# glibc's x86-64 libm picks FMA builds of sin, cos, exp, log, pow, atan... where the CPU has
# FMA; this makes it pick the plain ones, as a CPU without FMA (x86-64-v2) would
NO_FMA = "glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4,-AVX,-AVX512F"


def dispatch_variants() -> list[tuple[str, dict[str, str]]]:
    """(label, environment) for the machine as it is and each level numpy can fall back to."""
    simd = np.show_config(mode="dicts").get("SIMD Extensions", {})
    found = list(simd.get("found", []))
    baseline = " ".join(simd.get("baseline", [])) or "baseline"
    out: list[tuple[str, dict[str, str]]] = [("as is", {})]
    for i in range(len(found)):
        level = found[i - 1] if i else f"baseline {baseline}"
        out.append((f"numpy at {level}", {"NPY_DISABLE_CPU_FEATURES": " ".join(found[i:])}))
    if platform.machine() in ("x86_64", "AMD64") and sys.platform.startswith("linux"):
        # and numba compiling for a generic x86-64 (no AVX, no FMA) as on such a CPU
        env = {"NPY_DISABLE_CPU_FEATURES": " ".join(found), "GLIBC_TUNABLES": NO_FMA,
               "NUMBA_CPU_NAME": "generic"}
        out.append((f"numpy at baseline {baseline}, libm without FMA, numba generic", env))
    return out


def run_probe(extra_env: dict[str, str]) -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("NPY_DISABLE_CPU_FEATURES", "NPY_ENABLE_CPU_FEATURES", "GLIBC_TUNABLES",
                        "NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES")}
    env.update(extra_env)
    proc = subprocess.run([sys.executable, str(PROBE)], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout)


def test_variants_cover_the_baseline():
    labels = [label for label, _ in dispatch_variants()]
    assert labels[0] == "as is"
    simd = np.show_config(mode="dicts").get("SIMD Extensions", {})
    assert len(labels) >= 1 + len(simd.get("found", []))


@pytest.mark.slow
def test_model_bits_are_the_same_at_every_dispatch_level():
    results = {label: run_probe(env) for label, env in dispatch_variants()}
    first_label, first = next(iter(results.items()))
    assert len(first["model"]) > 40  # the probe did run its checks
    problems = []
    for label, res in results.items():
        if label == first_label:
            continue
        differ = sorted(k for k, v in first["model"].items() if res["model"].get(k) != v)
        if differ:
            numpy_differ = sorted(k for k, v in first["numpy"].items() if res["numpy"].get(k) != v)
            problems.append(f"{label} (numpy_simd {res['simd']!r}): {len(differ)} checks differ "
                            f"from {first_label!r} ({first['simd']!r}): {differ}; numpy's own "
                            f"functions that differ there: {numpy_differ or 'none'}")
    assert not problems, "\n".join(problems)
