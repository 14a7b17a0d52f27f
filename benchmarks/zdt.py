"""Benchmark boxpush MOPSO against pymoo's NSGA2, MOPSO_CD and CMOPSO on ZDT1-3 and DTLZ2.

Usage::

    python benchmarks/zdt.py                      # full run: 2 budgets x 5 seeds
    python benchmarks/zdt.py --budgets 10000 --seeds 2 --problems zdt1   # quick look
    python benchmarks/zdt.py --jobs 2             # spread runs over 2 processes

Prints a markdown table of median CPU seconds (``time.process_time`` inside the worker that
runs the optimisation), IGD and hypervolume per problem, budget and algorithm, then the
CPU-time ratios MOPSO / NSGA2 and MOPSO / fastest of pymoo's swarms, all from the same run.
"""

from __future__ import annotations

import argparse
import time
import warnings
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd
from pymoo.algorithms.moo.cmopso import CMOPSO
from pymoo.algorithms.moo.mopso_cd import MOPSO_CD
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.indicators.hv import HV
from pymoo.indicators.igd import IGD
from pymoo.optimize import minimize
from pymoo.problems import get_problem

from boxpush.mopso import MOPSO

# Keywords of the opt-in tuned variant (see docs/mopso.md); n_div=7 on 3 objectives.
# "MOPSO-div7" is the faithful algorithm with 7 grid divisions, run on 3 objectives only.
TUNED = dict(velocity="smpso", w=0.1, mutation="polynomial", boundary_velocity=0.0)
SWARMS = ("MOPSO_CD", "CMOPSO")
REF_POINT = {"zdt1": 1.1, "zdt2": 1.1, "zdt3": 1.1, "dtlz2": 1.1}


def make_algorithm(name: str, n_obj: int):
    """A fresh algorithm instance; every algorithm uses a swarm / population of 100."""
    if name == "MOPSO":
        return MOPSO(pop_size=100)
    if name == "MOPSO-tuned":
        return MOPSO(pop_size=100, **TUNED, n_div=30 if n_obj == 2 else 7)
    if name == "MOPSO-div7":  # faithful except for the grid; only run on 3 objectives
        return MOPSO(pop_size=100, n_div=7)
    if name == "NSGA2":
        return NSGA2(pop_size=100)
    if name == "MOPSO_CD":
        return MOPSO_CD(pop_size=100)
    if name == "CMOPSO":
        return CMOPSO(pop_size=100)
    raise ValueError(name)


def run_one(args: tuple[str, str, int, int]) -> dict:
    """One optimisation run -> dict(problem, budget, algorithm, seed, cpu, igd, hv)."""
    problem_name, algo_name, budget, seed = args
    problem = get_problem(problem_name)
    algorithm = make_algorithm(algo_name, problem.n_obj)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.process_time()
        res = minimize(problem, algorithm, ("n_eval", budget), seed=seed)
        cpu = time.process_time() - t0
    F = res.F
    pf = problem.pareto_front()
    ref = np.full(problem.n_obj, REF_POINT[problem_name])
    return dict(
        problem=problem_name,
        budget=budget,
        algorithm=algo_name,
        seed=seed,
        cpu=cpu,
        igd=float(IGD(pf)(F)),
        hv=float(HV(ref_point=ref)(F)),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", nargs="+", default=["zdt1", "zdt2", "zdt3", "dtlz2"])
    parser.add_argument("--budgets", nargs="+", type=int, default=[10_000, 25_000])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument(
        "--algorithms",
        nargs="+",
        default=["MOPSO", "MOPSO-tuned", "MOPSO-div7", "NSGA2", "MOPSO_CD", "CMOPSO"],
    )
    parser.add_argument("--jobs", type=int, default=1, help="worker processes")
    parser.add_argument(
        "--no-repro", dest="repro", action="store_false", help="skip the same-seed rerun check"
    )
    args = parser.parse_args()

    n_obj = {p: get_problem(p).n_obj for p in args.problems}
    tasks = [
        (p, a, b, s)
        for p in args.problems
        for b in args.budgets
        for a in args.algorithms
        for s in range(args.seeds)
        if not (a == "MOPSO-div7" and n_obj[p] < 3)  # identical to MOPSO's 30 divisions
    ]
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            rows = list(pool.map(run_one, tasks))
    else:
        rows = [run_one(t) for t in tasks]
    df = pd.DataFrame(rows)

    table = (
        df.groupby(["problem", "budget", "algorithm"], sort=False)[["cpu", "igd", "hv"]]
        .median()
        .rename(columns={"cpu": "CPU s (median)", "igd": "IGD (median)", "hv": "HV (median)"})
        .reset_index()
    )
    print(f"\n{args.seeds} seeds per cell, medians; HV reference point 1.1 per objective.\n")
    print(table.to_markdown(index=False, floatfmt=".4g"))

    cpu = df.groupby(["problem", "budget", "algorithm"])["cpu"].median()
    ratio_rows = []
    for (p, b), sub in cpu.groupby(level=[0, 1]):
        sub = sub.droplevel([0, 1])
        if "MOPSO" not in sub:
            continue
        row = {"problem": p, "budget": b}
        if "NSGA2" in sub:
            row["MOPSO / NSGA2"] = sub["MOPSO"] / sub["NSGA2"]
        swarms = [s for s in SWARMS if s in sub]
        if swarms:
            fastest = min(swarms, key=lambda s: sub[s])
            row["MOPSO / fastest swarm"] = sub["MOPSO"] / sub[fastest]
            row["fastest swarm"] = fastest
        if "MOPSO-tuned" in sub and "NSGA2" in sub:
            row["tuned / NSGA2"] = sub["MOPSO-tuned"] / sub["NSGA2"]
        ratio_rows.append(row)
    if ratio_rows:
        print("\nCPU-time ratios (medians, same run):\n")
        print(pd.DataFrame(ratio_rows).to_markdown(index=False, floatfmt=".3g"))

    if args.repro:
        # same seed twice in one process: does res.F come back bit-identical?
        p, b = args.problems[0], min(args.budgets)
        n_obj = get_problem(p).n_obj
        repro = []
        for a in args.algorithms:
            if a == "MOPSO-div7" and n_obj < 3:
                continue
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                F1, F2 = (
                    minimize(get_problem(p), make_algorithm(a, n_obj), ("n_eval", b), seed=0).F
                    for _ in range(2)
                )
            same = F1.shape == F2.shape and bool(np.array_equal(F1, F2))
            repro.append({"algorithm": a, f"same res.F twice ({p}, {b}, seed 0)": same})
        print("\nReproducibility:\n")
        print(pd.DataFrame(repro).to_markdown(index=False))


if __name__ == "__main__":
    main()
