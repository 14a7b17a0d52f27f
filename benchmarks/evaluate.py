"""Benchmark: StepProblem evaluation throughput on map1 and its share of an optimiser step.

Prints candidates per second in batches of 100 and 10,000 (from the start pose and from a
pose next to an obstacle, with the default euclidean distance and with the lattice), and the
fraction of one NSGA-II step (and one MOPSO step)
spent inside evaluation, all measured in this run on one core. Usage:
    python benchmarks/evaluate.py [--repeats N]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.optimize import minimize

from boxpush import ModelParams, StepProblem, load_arena, make_distance, plan
from boxpush.lattice import LatticeSettings
from boxpush.mopso import MOPSO


def throughput(problem: StepProblem, batch: int, total: int, rng: np.random.Generator) -> float:
    X = problem.xl + rng.random((batch, 5)) * (problem.xu - problem.xl)
    problem.evaluate(X)  # warm-up
    reps = max(3, total // batch)
    t0 = time.process_time()
    for _ in range(reps):
        problem.evaluate(X)
    return batch * reps / (time.process_time() - t0)


class TimedProblem(StepProblem):
    """StepProblem that adds up the CPU time spent in _evaluate."""

    eval_time = 0.0

    def _evaluate(self, X, out, *args, **kwargs):
        t0 = time.process_time()
        super()._evaluate(X, out, *args, **kwargs)
        self.eval_time += time.process_time() - t0


def step_share(arena, pose, algorithm, evaluations: int, seeds: range) -> tuple[float, float]:
    """(mean CPU seconds per step, fraction of it inside _evaluate) over seeds."""
    total = inside = 0.0
    for seed in seeds:
        problem = TimedProblem(arena, pose)
        t0 = time.process_time()
        minimize(problem, algorithm(), ("n_eval", evaluations), seed=seed, verbose=False)
        total += time.process_time() - t0
        inside += problem.eval_time
    return total / len(seeds), inside / total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="seeds per optimiser step")
    parser.add_argument("--evaluations", type=int, default=10_000, help="budget per step")
    args = parser.parse_args()
    arena = load_arena("map1")
    rng = np.random.default_rng(0)
    poses = {"start pose (open space)": arena.start_pose,
             "next to obstacle 1": np.array([5.2, 4.6, 0.69])}
    print("| pose | obstacle edges in sweep | candidates/s, batch 100 | "
          "candidates/s, batch 10000 |")
    print("|---|---|---|---|")
    for label, pose in poses.items():
        problem = StepProblem(arena, pose)
        n_obs = problem.sweep.sweep_edges.size
        b100 = throughput(problem, 100, 200_000, rng)
        b10k = throughput(problem, 10_000, 200_000, rng)
        print(f"| {label} | {n_obs} | {b100:,.0f} | {b10k:,.0f} |")
    # the same poses with the lattice distance (its build, or cache hit, is not timed)
    with tempfile.TemporaryDirectory() as tmp:
        lattice = make_distance("lattice", arena, ModelParams(),
                                lattice=LatticeSettings(cache_dir=tmp))
    for label, pose in poses.items():
        problem = StepProblem(arena, pose, distance=lattice)
        b100 = throughput(problem, 100, 200_000, rng)
        b10k = throughput(problem, 10_000, 200_000, rng)
        print(f"| {label}, distance=lattice | {problem.sweep.sweep_edges.size} | {b100:,.0f} | "
              f"{b10k:,.0f} |")
    # the poses a real run visits: harmonic mean = total candidates / total time
    path = plan(arena, NSGA2(pop_size=40), seed=0, evaluations=2000).path()[:-1]
    rates = {b: [] for b in (100, 10_000)}
    for pose in path:
        problem = StepProblem(arena, pose)
        for b in rates:
            rates[b].append(throughput(problem, b, 50_000, rng))
    mean = {b: len(v) / sum(1 / r for r in v) for b, v in rates.items()}
    print(f"| all {len(path)} poses of a map1 run (harmonic mean) | - | {mean[100]:,.0f} | "
          f"{mean[10_000]:,.0f} |")
    print()
    print(f"Optimiser steps ({args.evaluations} evaluations, population 100, "
          f"{args.repeats} seeds, CPU time):")
    print("| pose | algorithm | s per step | share inside evaluation |")
    print("|---|---|---|---|")
    results = {}
    for label, pose in poses.items():
        for name, factory in (("NSGA-II", lambda: NSGA2(pop_size=100)),
                              ("MOPSO", lambda: MOPSO(pop_size=100))):
            sec, share = step_share(arena, pose, factory, args.evaluations,
                                    range(args.repeats))
            results[label, name] = sec
            print(f"| {label} | {name} | {sec:.3f} | {share:.0%} |")
    print()
    for label in poses:
        ratio = results[label, "MOPSO"] / results[label, "NSGA-II"]
        print(f"MOPSO / NSGA-II step time at {label}: {ratio:.2f}")


if __name__ == "__main__":
    main()
