"""Benchmark: the lattice distance's build cost, its cache-hit cost and its share of a run.

For each arena: CPU seconds to build the cost-to-go (one core, no cache), to load it from
the cache, the node count, and the share of a whole run (one NSGA-II or MOPSO run at the
given budget, planner.distance=lattice) that the build would be if the run built it, and
that the cache hit is. A sweep builds once per arena and model (the first job; the others
hit the cache), so its share of a sweep of R runs per arena is about build / (R x run).
Usage:
    python benchmarks/lattice.py [--arenas map1,map2,passage,utrap,slalom,large]
                                 [--evaluations 10000] [--runs-per-arena 20]
"""

from __future__ import annotations

import argparse
import tempfile
import time

from pymoo.algorithms.moo.nsga2 import NSGA2

from boxpush import ModelParams, PlanSettings, load_arena, plan
from boxpush.distances.lattice import LatticeSettings, lattice_size_check, load_or_build
from boxpush.mopso import MOPSO


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arenas", default="map1,map2,passage,utrap,slalom,large")
    parser.add_argument("--evaluations", type=int, default=10_000)
    parser.add_argument("--runs-per-arena", type=int, default=20,
                        help="runs per arena in the sweep the share is reported for")
    parser.add_argument("--no-runs", action="store_true", help="build and load only")
    args = parser.parse_args()
    model = ModelParams()
    print("| arena | nodes | build CPU s | cache hit CPU s | NSGA-II run CPU s | "
          "MOPSO run CPU s | build share of a sweep |")
    print("|---|---|---|---|---|---|---|")
    for name in args.arenas.split(","):
        arena = load_arena(name)
        with tempfile.TemporaryDirectory() as tmp:
            settings = LatticeSettings(cache_dir=tmp)
            nodes = lattice_size_check(arena, model, settings)
            t0 = time.process_time()
            _, hit = load_or_build(arena, model, settings)
            build = time.process_time() - t0
            assert not hit
            t0 = time.process_time()
            _, hit = load_or_build(arena, model, settings)
            load = time.process_time() - t0
            assert hit
            runs = {}
            if not args.no_runs:
                for label, factory in (("nsga2", lambda: NSGA2(pop_size=100)),
                                       ("mopso", lambda: MOPSO(pop_size=100))):
                    t0 = time.process_time()
                    plan(arena, factory, 0, PlanSettings(evaluations=args.evaluations,
                                                         max_steps=80 if name == "large" else 30,
                                                         distance="lattice", lattice=settings),
                         keep_history=False)
                    runs[label] = time.process_time() - t0
        if runs:
            sweep = args.runs_per_arena * (runs["nsga2"] + runs["mopso"]) / 2
            share = f"{build / (build + sweep):.1%}"
            rn, rm = f"{runs['nsga2']:.1f}", f"{runs['mopso']:.1f}"
        else:
            share = rn = rm = "-"
        print(f"| {name} | {nodes:,} | {build:.2f} | {load:.4f} | {rn} | {rm} | {share} |")


if __name__ == "__main__":
    main()
