"""Benchmark: StepProblem evaluation throughput on map1 and its share of an optimiser step.

Prints candidates per second in batches of 100 and 10,000 (from the start pose and from a
pose next to an obstacle, with the default euclidean distance and with the lattice); the
harmonic mean over the poses of a real map1 run (batches of 100, near obstacles included),
each pose also with the plain-numpy sweep kernel that boxpush/reference_sweep.py keeps,
interleaved in this run so that the ratio holds under load;
the same poses with this kernel against itself computing its angles and exponentials with
numpy's functions instead of boxpush.portable_math's (issue 16's measure: what the same bits
on every CPU cost), interleaved; and the fraction of one NSGA-II step (and one MOPSO step)
spent inside evaluation. All CPU time, on one core. Usage:
    python benchmarks/evaluate.py [--repeats N] [--only-portable]
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from types import SimpleNamespace

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.optimize import minimize

import boxpush.clearance
import boxpush.geometry
import boxpush.kinematics
import boxpush.problem
from boxpush import (
    ModelParams,
    PlanSettings,
    StepProblem,
    load_arena,
    make_distance,
    plan,
    reference_sweep,  # the kernel before the compiled kernels
)
from boxpush.distances import LatticeSettings
from boxpush.mopso import MOPSO


def throughput(problem: StepProblem, batch: int, total: int, rng: np.random.Generator) -> float:
    X = problem.xl + rng.random((batch, 5)) * (problem.xu - problem.xl)
    problem.evaluate(X)  # warm-up
    reps = max(3, total // batch)
    t0 = time.process_time()
    for _ in range(reps):
        problem.evaluate(X)
    return batch * reps / (time.process_time() - t0)


def reference_problem(arena, pose) -> StepProblem:
    """A StepProblem whose sweep is the frozen numpy kernel (same values, bit for bit)."""
    original = boxpush.problem.StepSweep
    boxpush.problem.StepSweep = reference_sweep.StepSweep
    try:
        return StepProblem(arena, pose)
    finally:
        boxpush.problem.StepSweep = original


def paired_rates(problems: list[StepProblem], X: np.ndarray, rounds: int = 7,
                 batches: int = 40) -> list[float]:
    """Candidates/s of each problem on the same batch X: the best of interleaved rounds."""
    best = [np.inf] * len(problems)
    for p in problems:
        p.evaluate(X)  # warm-up
    for _ in range(rounds):
        for i, p in enumerate(problems):
            t0 = time.process_time()
            for _ in range(batches):
                p.evaluate(X)
            best[i] = min(best[i], (time.process_time() - t0) / batches)
    return [len(X) / b for b in best]


# numpy's (and libm's) functions where the model now calls boxpush.portable_math's
NUMPY_MATH = SimpleNamespace(sin=np.sin, cos=np.cos, arctan2=np.arctan2, arccos=np.arccos,
                             exp2=np.exp2, sin1=math.sin, cos1=math.cos)
_MATH_USERS = (boxpush.clearance, boxpush.geometry, boxpush.kinematics, boxpush.problem)


class NumpyMathProblem(StepProblem):
    """StepProblem evaluated with numpy's sin, cos, arctan2, arccos and exp2 (not the same
    bits on every CPU): the model as it was before issue 16, for the speed comparison."""

    def _evaluate(self, X, out, *args, **kwargs):
        saved = [m.pm for m in _MATH_USERS]
        for m in _MATH_USERS:
            m.pm = NUMPY_MATH
        try:
            super()._evaluate(X, out, *args, **kwargs)
        finally:
            for m, old in zip(_MATH_USERS, saved, strict=True):
                m.pm = old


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


def paired_over_path(arena, path, rng: np.random.Generator, other):
    """Per pose of ``path``: (pose, problem, candidates/s of this model, of ``other(arena,
    pose)``), the two interleaved on the same batch of 100 (paired_rates)."""
    for pose in path:
        problem = StepProblem(arena, pose)
        X = problem.xl + rng.random((100, 5)) * (problem.xu - problem.xl)
        a, b = paired_rates([problem, other(arena, pose)], X)
        yield pose, problem, a, b


def harmonic(rates: list[float]) -> float:
    """Harmonic mean of rates: total candidates over total time at equal candidates each."""
    return len(rates) / sum(1 / r for r in rates)


def portable_ratio(arena, path, rng: np.random.Generator) -> None:
    """Issue 16's measure: the cost of boxpush.portable_math against numpy's functions."""
    print(f"Issue 16's measure: the same {len(path)} poses, batches of 100, this kernel with "
          "boxpush.portable_math and with numpy's functions, interleaved, best of 7 rounds:")
    print("| pose (x, y, heading) | portable candidates/s | numpy-math candidates/s | ratio |")
    print("|---|---|---|---|")
    pairs = list(paired_over_path(arena, path, rng, NumpyMathProblem))
    for pose, _, a, b in pairs:
        print(f"| ({pose[0]:.2f}, {pose[1]:.2f}, {pose[2]:.2f}) | {a:,.0f} | {b:,.0f} | "
              f"{a / b:.3f} |")
    hm_p, hm_n = harmonic([p[2] for p in pairs]), harmonic([p[3] for p in pairs])
    print(f"| harmonic mean | {hm_p:,.0f} | {hm_n:,.0f} | {hm_p / hm_n:.3f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="seeds per optimiser step")
    parser.add_argument("--evaluations", type=int, default=10_000, help="budget per step")
    parser.add_argument("--only-portable", action="store_true",
                        help="only issue 16's measure (portable math against numpy's)")
    args = parser.parse_args()
    arena = load_arena("map1")
    if args.only_portable:
        path = plan(arena, NSGA2(pop_size=40), 0, PlanSettings(evaluations=2000)).path()[:-1]
        portable_ratio(arena, path, np.random.default_rng(0))
        return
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
    path = plan(arena, NSGA2(pop_size=40), 0, PlanSettings(evaluations=2000)).path()[:-1]
    rates = {b: [] for b in (100, 10_000)}
    for pose in path:
        problem = StepProblem(arena, pose)
        for b in rates:
            rates[b].append(throughput(problem, b, 50_000, rng))
    mean = {b: len(v) / sum(1 / r for r in v) for b, v in rates.items()}
    print(f"| all {len(path)} poses of a map1 run (harmonic mean) | - | {mean[100]:,.0f} | "
          f"{mean[10_000]:,.0f} |")
    print()
    print(f"The {len(path)} poses of that run, batches of 100, this kernel "
          "and the numpy one (boxpush/reference_sweep.py) interleaved, best of 7 rounds:")
    print("| pose (x, y, heading) | obstacle edges in sweep | candidates/s | "
          "numpy-kernel candidates/s | speed-up |")
    print("|---|---|---|---|---|")
    new, old = [], []
    for pose, problem, a, b in paired_over_path(arena, path, rng, reference_problem):
        new.append(a)
        old.append(b)
        print(f"| ({pose[0]:.2f}, {pose[1]:.2f}, {pose[2]:.2f}) | "
              f"{problem.sweep.sweep_edges.size} | {a:,.0f} | {b:,.0f} | {a / b:.2f} |")
    hm_new, hm_old = harmonic(new), harmonic(old)
    print(f"| harmonic mean | - | {hm_new:,.0f} | {hm_old:,.0f} | {hm_new / hm_old:.2f} |")
    print(f"| slowest pose | - | {min(new):,.0f} | {min(old):,.0f} | - |")
    print()
    portable_ratio(arena, path, rng)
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
