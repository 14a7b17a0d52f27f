"""Benchmark boxpush MOPSO against pymoo's NSGA2, MOPSO_CD and CMOPSO on ZDT1-3, ZDT6, DTLZ2
and DTLZ7 (three objectives).

Usage::

    python benchmarks/zdt.py                      # full run: 2 budgets x 5 seeds
    python benchmarks/zdt.py --budgets 10000 --seeds 2 --problems zdt1   # quick look
    python benchmarks/zdt.py --jobs 2             # spread runs over 2 processes

Prints a markdown table of median CPU seconds (``time.process_time`` inside the worker that
runs the optimisation), IGD and hypervolume per problem, budget and algorithm, then the
CPU-time ratios MOPSO / NSGA2 and MOPSO / fastest of pymoo's swarms and the IGD ratios
MOPSO-tuned / NSGA2, all from the same run.

Three objectives: "MOPSO-tuned" is the tuned variant with the crowding-distance archive
(``density="crowding"``, docs/mopso.md), "MOPSO-tuned-div7" the tuned variant with the grid
at 7 divisions (the three-objective setting before the crowding archive), "MOPSO-div7" the
faithful algorithm with 7 divisions and "MOPSO-crowding" the faithful algorithm with the
crowding-distance archive; these run on three-objective problems only. DTLZ7's reference
front is computed here (pymoo downloads its own): the non-dominated points of its optimal
surface f3 = 6 - sum(f_i (1 + sin(3 pi f_i))) on a 201 x 201 grid of (f1, f2).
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
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from boxpush.mopso import MOPSO

# Keywords of the opt-in tuned variant (see docs/mopso.md); on three and more objectives
# with the crowding-distance archive (density="crowding") instead of the grid.
TUNED = dict(velocity="smpso", w=0.1, mutation="polynomial", boundary_velocity=0.0)
SWARMS = ("MOPSO_CD", "CMOPSO")
THREE_OBJECTIVES_ONLY = ("MOPSO-div7", "MOPSO-tuned-div7", "MOPSO-crowding")
# hypervolume reference point per objective (DTLZ7's f3 lies in [2.6, 6])
REF_POINT = {"zdt1": 1.1, "zdt2": 1.1, "zdt3": 1.1, "zdt6": 1.1, "dtlz2": 1.1,
             "dtlz7": (1.1, 1.1, 6.6)}


def make_algorithm(name: str, n_obj: int):
    """A fresh algorithm instance; every algorithm uses a swarm / population of 100."""
    if name == "MOPSO":
        return MOPSO(pop_size=100)
    if name == "MOPSO-tuned":
        if n_obj == 2:
            return MOPSO(pop_size=100, **TUNED)
        return MOPSO(pop_size=100, **TUNED, density="crowding")
    if name == "MOPSO-tuned-div7":  # only run on 3 objectives
        return MOPSO(pop_size=100, **TUNED, n_div=7)
    if name == "MOPSO-div7":  # faithful except for the grid; only run on 3 objectives
        return MOPSO(pop_size=100, n_div=7)
    if name == "MOPSO-crowding":  # faithful except for the archive; only on 3 objectives
        return MOPSO(pop_size=100, density="crowding")
    if name == "NSGA2":
        return NSGA2(pop_size=100)
    if name == "MOPSO_CD":
        return MOPSO_CD(pop_size=100)
    if name == "CMOPSO":
        return CMOPSO(pop_size=100)
    raise ValueError(name)


def pareto_front(problem_name: str, problem) -> np.ndarray:
    """The problem's reference front: pymoo's, DTLZ7's (3 objectives) computed here."""
    if problem_name == "dtlz7" and problem.n_obj == 3:
        f1, f2 = (a.ravel() for a in np.meshgrid(np.linspace(0, 1, 201), np.linspace(0, 1, 201)))
        F12 = np.column_stack([f1, f2])
        F = np.column_stack([F12, 6.0 - np.sum(F12 * (1 + np.sin(3 * np.pi * F12)), axis=1)])
        return F[NonDominatedSorting().do(F, only_non_dominated_front=True)]
    return problem.pareto_front()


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
    pf = pareto_front(problem_name, problem)
    ref = np.broadcast_to(np.asarray(REF_POINT[problem_name], dtype=float), (problem.n_obj,))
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
    parser.add_argument("--problems", nargs="+",
                        default=["zdt1", "zdt2", "zdt3", "zdt6", "dtlz2", "dtlz7"])
    parser.add_argument("--budgets", nargs="+", type=int, default=[10_000, 25_000])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument(
        "--algorithms",
        nargs="+",
        default=["MOPSO", "MOPSO-tuned", "MOPSO-tuned-div7", "MOPSO-div7", "MOPSO-crowding",
                 "NSGA2", "MOPSO_CD", "CMOPSO"],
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
        if not (a in THREE_OBJECTIVES_ONLY and n_obj[p] < 3)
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
    print(f"\n{args.seeds} seeds per cell, medians; HV reference point 1.1 per objective "
          "(DTLZ7: 1.1, 1.1, 6.6).\n")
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

    igd = df.groupby(["problem", "budget", "algorithm"])["igd"].median()
    igd_rows = []
    for (p, b), sub in igd.groupby(level=[0, 1], sort=False):
        sub = sub.droplevel([0, 1])
        if "NSGA2" in sub and "MOPSO-tuned" in sub:
            igd_rows.append({"problem": p, "budget": b, "MOPSO-tuned IGD": sub["MOPSO-tuned"],
                             "NSGA2 IGD": sub["NSGA2"],
                             "MOPSO-tuned / NSGA2": sub["MOPSO-tuned"] / sub["NSGA2"]})
    if igd_rows:
        print(f"\nIGD, medians over {args.seeds} seeds (same run):\n")
        print(pd.DataFrame(igd_rows).to_markdown(index=False, floatfmt=".4g"))

    if args.repro:
        # same seed twice in one process: does res.F come back bit-identical?
        p, b = args.problems[0], min(args.budgets)
        n_obj = get_problem(p).n_obj
        repro = []
        for a in args.algorithms:
            if a in THREE_OBJECTIVES_ONLY and n_obj < 3:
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
