"""Benchmark: CPU seconds per planning step per optimiser and budget, and the equal-CPU table.

Every optimiser (conf/algorithm/<name>.yaml) solves the same fixed states (the ``fronts``
benchmark's states, experiments.fronts.states) of the paper's two arenas at each budget,
``--repeats`` times; the repeats are the outer loop and the order of the optimisers rotates
between them, so that a change of the machine's load falls on every optimiser alike. One
measurement is the process CPU time of one step: building the StepProblem, pymoo's
``minimize`` with that budget, and the paper's decision rule on the front (what a run's
``planning_cpu_s`` counts per step, without the run's files). The seed of each step is fixed
(the state's index), so every repeat does exactly the same work.

Printed and written (``--out``, CSV): per optimiser and budget the median CPU s per step
over states and repeats, the median of each repeat (their min and max are the spread), and
the load average before and after. ``--table`` writes the equal-CPU calibration table
(conf/equal_cpu.csv, read by ``budget.equal_cpu``): for each reference level (the
reference optimiser at each of its budgets), the evaluations per step at which every other
optimiser's median CPU per step is the same, by linear interpolation of log CPU against log
evaluations between the two measured budgets around it, rounded to a multiple of the
population size (100); a level outside an optimiser's measured range is left out.

Usage:
    python benchmarks/cpu_per_step.py [--repeats 3] [--states 0,4] [--out cpu.csv]
                                      [--table conf/equal_cpu.csv]
"""

from __future__ import annotations

import argparse
import gc
import os
import time

import numpy as np
import pandas as pd
from pymoo.optimize import minimize

from boxpush import load_arena
from boxpush.decision import choose
from boxpush.problem import StepProblem
from experiments.config.algorithms import algorithm_config, algorithm_factory
from experiments.config.equal_cpu import COLUMNS, table_rows
from experiments.fronts.states import arena_states

BUDGETS = {
    "nsga2": [500, 1000, 2000, 5000, 10000, 20000],
    "smsemoa": [500, 1000, 2000, 5000, 10000, 20000],
    "mopso": [1000, 2000, 5000, 10000, 20000, 50000, 100000, 200000, 400000],
    "mopso_tuned": [1000, 2000, 5000, 10000, 20000, 50000, 100000, 200000, 400000],
}
REFERENCE = "nsga2"
LEVELS = [1000, 2000, 5000, 10000]  # the reference optimiser's budgets that define a level
POP = 100


def step_cpu(problem: StepProblem, factory, evaluations: int, seed: int) -> float:
    """Process CPU seconds of one step: minimize with the budget, then the decision rule."""
    gc.collect()
    t0 = time.process_time()
    res = minimize(problem, factory(), ("n_eval", evaluations), seed=seed, verbose=False,
                   copy_algorithm=False)
    F = res.F
    if F is not None and len(np.atleast_2d(F)):
        choose(np.atleast_2d(F))
    return time.process_time() - t0


def measure(algorithms: list[str], arenas: list[str], states: list[int],
            repeats: int) -> pd.DataFrame:
    """One row per (repeat, algorithm, budget, arena, state): the step's CPU seconds."""
    factories = {a: algorithm_factory(algorithm_config(a)) for a in algorithms}
    problems = []
    for name in arenas:
        arena = load_arena(name)
        poses = arena_states(arena)
        for k in states:
            problems.append((name, k, StepProblem(arena, np.array(poses[k].pose))))
    for a in algorithms:  # warm-up: numba's cache, first-call imports
        step_cpu(problems[0][2], factories[a], 1000, 0)
    rows = []
    for r in range(repeats):
        order = algorithms[r % len(algorithms):] + algorithms[:r % len(algorithms)]
        for a in order:
            for b in BUDGETS[a]:
                for name, k, problem in problems:
                    cpu = step_cpu(problem, factories[a], b, k)
                    rows.append({"repeat": r, "algorithm": a, "evaluations": b,
                                 "arena": name, "state": k, "cpu_s": cpu})
            print(f"repeat {r}: {a} done, load {os.getloadavg()[0]:.2f}", flush=True)
    return pd.DataFrame(rows)


def summarise(raw: pd.DataFrame) -> pd.DataFrame:
    """Per algorithm and budget: median CPU s per step, and the min and max of the
    per-repeat medians."""
    per_repeat = raw.groupby(["algorithm", "evaluations", "repeat"])["cpu_s"].median()
    spread = per_repeat.groupby(["algorithm", "evaluations"]).agg(["min", "max"])
    med = raw.groupby(["algorithm", "evaluations"])["cpu_s"].median().rename("median_cpu_s")
    out = pd.concat([med, spread.rename(columns={"min": "repeat_min_cpu_s",
                                                 "max": "repeat_max_cpu_s"})], axis=1)
    out["spread_pct"] = 100 * (out["repeat_max_cpu_s"] - out["repeat_min_cpu_s"]) \
        / out["median_cpu_s"]
    return out.reset_index()


def equal_cpu_table(summary: pd.DataFrame) -> pd.DataFrame:
    """level, algorithm, evaluations, target_cpu_s: the equal-CPU budgets."""
    curves = {a: dict(zip(g["evaluations"].astype(int), g["median_cpu_s"], strict=True))
              for a, g in summary.groupby("algorithm", sort=True)}
    return pd.DataFrame(table_rows(curves, REFERENCE, LEVELS, POP), columns=list(COLUMNS))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algorithms", default=",".join(BUDGETS))
    parser.add_argument("--arenas", default="map1,map2")
    parser.add_argument("--states", default="0,4",
                        help="indices of the fronts states (0: the start, 4: by an obstacle)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=None, help="CSV of every measurement")
    parser.add_argument("--table", default=None, help="write the equal-CPU table here")
    args = parser.parse_args()
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    raw = measure(args.algorithms.split(","), args.arenas.split(","),
                  [int(s) for s in args.states.split(",")], args.repeats)
    wall = time.perf_counter() - t0
    load1 = os.getloadavg()
    if args.out:
        raw.to_csv(args.out, index=False)
    summary = summarise(raw)
    print(f"# CPU s per step, {args.arenas} states {args.states}, {args.repeats} repeats, "
          f"{wall:.0f} s wall; load average (1, 5, 15 min) before "
          f"{load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}, after "
          f"{load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    print(summary.to_markdown(index=False, floatfmt=".4f"))
    table = equal_cpu_table(summary)
    print(table.to_markdown(index=False))
    if args.table:
        table.to_csv(args.table, index=False)


if __name__ == "__main__":
    main()
