"""Benchmark: one full planning run per algorithm on map1, per-step CPU time and the ratio.

Both runs use the experiment's defaults (budget.evaluations = 10,000 per step, population
100, seed 0) in this one process, so the printed ratio MOPSO / NSGA-II is measured under
the same machine load. Also times writing the report of an existing sweep when given one.
Usage:
    python benchmarks/runs.py [--arena map1] [--seed 0] [--report-dir results/reference]
"""

from __future__ import annotations

import argparse
import time

from boxpush import load_arena, plan
from experiments.algorithms import build_algorithm


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arena", default="map1")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--evaluations", type=int, default=10_000)
    parser.add_argument("--report-dir", default=None,
                        help="a sweep directory whose report to time (rewritten in place)")
    args = parser.parse_args()
    arena = load_arena(args.arena)
    configs = {"MOPSO": {"name": "mopso", "pop_size": 100},
               "NSGA-II": {"name": "nsga2", "pop_size": 100}}
    per_step = {}
    print(f"| algorithm | status | steps | CPU s | CPU s per step |  ({args.arena}, seed "
          f"{args.seed}, {args.evaluations} evaluations per step)")
    print("|---|---|---|---|---|")
    for label, cfg in configs.items():
        t0 = time.process_time()
        traj = plan(arena, lambda cfg=cfg: build_algorithm(cfg), args.seed,
                    evaluations=args.evaluations)
        sec = time.process_time() - t0
        per_step[label] = sec / max(1, len(traj.steps))
        print(f"| {label} | {traj.status} | {len(traj.steps)} | {sec:.2f} | "
              f"{per_step[label]:.3f} |")
    print(f"\nper-step time ratio MOPSO / NSGA-II: {per_step['MOPSO'] / per_step['NSGA-II']:.3f}")
    if args.report_dir:
        from experiments.report import write_report
        t0 = time.perf_counter()
        result = write_report(args.report_dir)
        print(f"report of {args.report_dir}: {time.perf_counter() - t0:.2f} s wall, "
              f"{len(result.files)} files, {len(result.warnings)} warnings")


if __name__ == "__main__":
    main()
