"""Benchmark: the report over synthetic sweeps of 5,000 and 20,000 run folders (linear?).

Each synthetic run is a copy of a real run of results/reference (map1/map2, mopso/nsga2)
with its per-step time and energy columns scaled by a seeded random factor, so that
summary.json and steps.csv agree; the sweep has 2 arenas x 3 algorithms (mopso, nsga2 and
"mopso_tuned", a relabelled mopso, for the rank comparison) x 4 budgets x as many seeds as
it takes, planning_cpu_s set, and a small fronts.csv (fronts are read only for the runs a
figure draws). Making the folders is not timed; write_report is, in this one process, and
the ratio of the two sizes' times is printed (linear: about 4 for 5,000 -> 20,000).
Usage:
    python benchmarks/report_scale.py [--sizes 5000 20000] [--dir /tmp/report_scale] [--keep]
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from experiments.report import write_report
from experiments.report.runs import read_sweep
from experiments.rundir import runfiles as rf

REFERENCE = Path(__file__).resolve().parents[1] / "results" / "reference"
ALGORITHMS = ("nsga2", "mopso", "mopso_tuned")
BUDGETS = (1000, 2000, 5000, 10000)
SCALED = ("t1", "t2", "t3", "f1", "e1", "e2", "e3", "e4", "f2")


def _template(arena: str, algorithm: str) -> tuple[dict, list[list[str]]]:
    src = REFERENCE / f"{arena}_{'mopso' if algorithm == 'mopso_tuned' else algorithm}_seed0"
    summary = json.loads((src / rf.SUMMARY).read_text())
    rows = list(csv.reader(io.StringIO((src / rf.STEPS).read_text())))
    return summary, rows


def make_sweep(root: Path, n: int) -> None:
    """n synthetic run folders in root (see the module docstring)."""
    root.mkdir(parents=True)
    rng = np.random.default_rng(0)
    combos = [(a, g, b) for a in ("map1", "map2") for g in ALGORITHMS for b in BUDGETS]
    templates = {(a, g): _template(a, g) for a in ("map1", "map2") for g in ALGORITHMS}
    header = None
    k = 0
    seed = 0
    while k < n:
        for arena, alg, budget in combos:
            if k >= n:
                break
            summary, rows = templates[(arena, alg)]
            header = rows[0]
            col = {c: i for i, c in enumerate(header)}
            factor = 1.0 + 0.02 * rng.standard_normal()
            body = []
            for r in rows[1:]:
                r = list(r)
                for c in SCALED:
                    r[col[c]] = repr(float(r[col[c]]) * factor)
                body.append(r)
            vals = {c: [float(r[col[c]]) for r in body] for c in SCALED}
            name = f"{arena}_{alg}_seed{seed}_evaluations={budget}"
            d = root / name
            (d / ".hydra").mkdir(parents=True)
            (d / ".hydra" / "overrides.yaml").write_text(
                f"- arena={arena}\n- algorithm={alg}\n- seed={seed}\n"
                f"- budget.evaluations={budget}\n")
            buf = io.StringIO()
            w = csv.writer(buf, lineterminator="\n")
            w.writerow(header)
            w.writerows(body)
            (d / rf.STEPS).write_text(buf.getvalue())
            (d / rf.FRONTS).write_text(
                "step,index,f1,f2,alpha,d1,f_rot,f_trans,d,chosen\n"
                + "".join(f"{i},0,{vals['f1'][i - 1]!r},{vals['f2'][i - 1]!r},0.0,0.25,5.0,"
                          f"5.0,1.0,1\n" for i in range(1, len(body) + 1)))
            s = json.loads(json.dumps(summary))
            s.update(seed=seed, algorithm=alg, budget_evaluations=budget,
                     total_energy_J=sum(vals["f2"]), total_time_s=sum(vals["f1"]),
                     physical_energy_J=sum(a + b for a, b in zip(vals["e1"], vals["e2"],
                                                                 strict=True)),
                     physical_time_s=sum(a + b for a, b in zip(vals["t1"], vals["t2"],
                                                               strict=True)),
                     planning_cpu_s=float(len(body) * (0.2 if "mopso" in alg else 0.7)
                                          * budget / 10000 * (1 + 0.1 * rng.random())))
            s["config"]["seed"] = seed
            s["config"]["budget"]["evaluations"] = budget
            s["config"]["algorithm"]["name"] = alg
            s["config_hash"] = rf.config_hash(s["config"])
            (d / rf.SUMMARY).write_text(rf.summary_json(s))
            k += 1
        seed += 1


def _warm(base: Path) -> Path:
    root = base / "warm"
    if root.exists():
        shutil.rmtree(root)
    make_sweep(root, 24)
    return root


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[5000, 20000])
    parser.add_argument("--dir", default=None, help="where to make the sweeps (default: a "
                        "temporary folder, removed at the end)")
    parser.add_argument("--keep", action="store_true", help="keep the synthetic sweeps")
    args = parser.parse_args()
    base = Path(args.dir) if args.dir else Path(tempfile.mkdtemp(prefix="report_scale_"))
    times: dict[int, float] = {}
    write_report(_warm(base))  # imports and the first figure are not part of the scaling
    cpu: dict[int, float] = {}
    print("| runs | make (s) | read_sweep wall (s) | write_report wall (s) | write_report CPU "
          "(s) | CPU per 1,000 runs (s) | warnings |")
    print("|---|---|---|---|---|---|---|")
    try:
        for n in args.sizes:
            root = base / f"sweep_{n}"
            if root.exists():
                shutil.rmtree(root)
            t0 = time.perf_counter()
            make_sweep(root, n)
            made = time.perf_counter() - t0
            t0 = time.perf_counter()
            read_sweep(root)
            read = time.perf_counter() - t0
            t0, c0 = time.perf_counter(), time.process_time()
            res = write_report(root)
            times[n], cpu[n] = time.perf_counter() - t0, time.process_time() - c0
            print(f"| {n} | {made:.1f} | {read:.2f} | {times[n]:.2f} | {cpu[n]:.2f} | "
                  f"{1000 * cpu[n] / n:.3f} | {len(res.warnings)} |", flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(base, ignore_errors=True)
    sizes = sorted(times)
    if len(sizes) >= 2:
        a, b = sizes[0], sizes[-1]
        print(f"\nwrite_report {b} / {a} runs: wall ratio {times[b] / times[a]:.2f}, CPU "
              f"ratio {cpu[b] / cpu[a]:.2f} (linear: {b / a:.2f}; the fixed cost of imports "
              "and figures keeps it below)")


if __name__ == "__main__":
    main()
