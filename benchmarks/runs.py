"""Benchmark: one full planning run per algorithm on map1, per-step CPU time and the ratios.

Every run uses the experiment's defaults (budget.evaluations = 10,000 per step, population
100, seed 0) and its algorithm's conf/algorithm/<name>.yaml, in this one process, so the
printed ratios X / NSGA-II are measured under the same machine load. Each step's CPU time is
split into the evaluations (the CPU time spent inside StepProblem._evaluate, the box model
on whole populations) and the optimiser's own overhead (the rest of the step). Before its
measured run each algorithm plans one unmeasured step of 1,000 evaluations (``--warmup``,
0 to skip), so that one-off costs per process (numba loading its compiled kernels from the
disk cache, first-call imports) are not counted as per-step time, and collects the garbage
(gc.collect()) before each measured run. Also times writing the report of an existing
sweep when given one.
Usage:
    python benchmarks/runs.py [--arena map1] [--seed 0] [--algorithms mopso,nsga2,smsemoa]
                              [--warmup 1000] [--report-dir results/reference]
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import time
from collections.abc import Iterator

from boxpush import PlanSettings, load_arena, plan
from boxpush.problem import StepProblem
from experiments.config.algorithms import algorithm_config, algorithm_factory, algorithm_label


@contextlib.contextmanager
def evaluation_clock() -> Iterator[list[float]]:
    """[CPU s spent in StepProblem._evaluate] while the block runs (subclasses included)."""
    spent = [0.0]
    inner = StepProblem._evaluate

    def timed(self, X, out, *args, **kwargs):  # pymoo's _evaluate signature
        t0 = time.process_time()
        try:
            return inner(self, X, out, *args, **kwargs)
        finally:
            spent[0] += time.process_time() - t0

    StepProblem._evaluate = timed
    try:
        yield spent
    finally:
        StepProblem._evaluate = inner


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arena", default="map1")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--evaluations", type=int, default=10_000)
    parser.add_argument("--algorithms", default="mopso,nsga2,smsemoa",
                        help="comma-separated conf/algorithm names (nsga2 is the baseline)")
    parser.add_argument("--warmup", type=int, default=1000,
                        help="evaluations of the unmeasured warm-up step (0: none)")
    parser.add_argument("--report-dir", default=None,
                        help="a sweep directory whose report to time (rewritten in place)")
    args = parser.parse_args()
    arena = load_arena(args.arena)
    configs = {}
    for name in args.algorithms.split(","):
        node = algorithm_config(name)
        configs[algorithm_label(node)] = node
    per_step = {}
    warm = f"after a {args.warmup}-evaluation warm-up step" if args.warmup else "no warm-up"
    print(f"| algorithm | status | steps | CPU s | CPU s per step | evaluation s per step | "
          f"overhead s per step | overhead / evaluation |  ({args.arena}, seed {args.seed}, "
          f"{args.evaluations} evaluations per step, {warm})")
    print("|---|---|---|---|---|---|---|---|")
    for label, cfg in configs.items():
        if args.warmup:
            plan(arena, algorithm_factory(cfg), args.seed,
                 PlanSettings(evaluations=args.warmup, max_steps=1))
        gc.collect()  # the garbage of imports and the warm-up is not the measured run's
        with evaluation_clock() as spent:
            t0 = time.process_time()
            traj = plan(arena, algorithm_factory(cfg), args.seed,
                        PlanSettings(evaluations=args.evaluations))
            sec = time.process_time() - t0
        steps = max(1, len(traj.steps))
        per_step[label] = sec / steps
        evaluation, overhead = spent[0] / steps, (sec - spent[0]) / steps
        print(f"| {label} | {traj.status} | {len(traj.steps)} | {sec:.2f} | "
              f"{per_step[label]:.3f} | {evaluation:.3f} | {overhead:.3f} | "
              f"{overhead / evaluation if evaluation > 0 else float('nan'):.2f} |")
    base = per_step.get("NSGA-II")
    for label, sec in per_step.items():
        if base and label != "NSGA-II":
            print(f"per-step time ratio {label} / NSGA-II: {sec / base:.3f}")
    if args.report_dir:
        from experiments.report import write_report
        t0 = time.perf_counter()
        result = write_report(args.report_dir)
        print(f"report of {args.report_dir}: {time.perf_counter() - t0:.2f} s wall, "
              f"{len(result.files)} files, {len(result.warnings)} warnings")


if __name__ == "__main__":
    main()
