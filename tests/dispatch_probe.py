"""Digests of what decides the result files, for tests/test_dispatch.py to compare across CPUs.

Run as ``python tests/dispatch_probe.py`` (under a NPY_DISABLE_CPU_FEATURES or
GLIBC_TUNABLES setting); prints one JSON object:
- ``model``: sha256 per check of the bits of real steps: the objectives, constraint and
  every component of seeded random decisions at real poses of map1, map2 and utrap, with
  the Euclidean, geodesic and lattice distances, with and without noise; the lattice's
  cost-to-go; short planned runs of every shipped optimiser (their steps, fronts and
  hypervolumes); the fronts benchmark's states. These must not depend on the CPU.
- ``numpy``: the same for numpy's own float64 functions on fixed inputs, to say which of
  them do depend on it (they are not used for results).
- ``simd``: numpy's SIMD levels in use (boxpush's summary.json ``versions.numpy_simd``).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import tempfile

import numpy as np


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(np.asarray(a, dtype=float)).tobytes())
    return h.hexdigest()[:16]


def _numpy_ops() -> dict[str, str]:
    rng = np.random.default_rng(0)
    x = rng.uniform(-4.0, 4.0, 4099)  # not a multiple of any vector width
    u = rng.uniform(-1.0, 1.0, 4099)
    p = rng.uniform(0.0, 2.0, 4099)
    m = rng.uniform(-1.0, 1.0, (64, 2))
    return {
        "sin": _digest(np.sin(x)), "cos": _digest(np.cos(x)), "exp": _digest(np.exp(x)),
        "exp2": _digest(np.exp2(x)), "log": _digest(np.log(p)),
        "arctan2": _digest(np.arctan2(x, u)), "arccos": _digest(np.arccos(u)),
        "power": _digest(np.power(p, 1.0 / 16.0)), "tanh": _digest(np.tanh(x)),
        "hypot": _digest(np.hypot(x, u)), "sum": _digest(np.sum(x)),
        "min_reduce_zero_sign": _digest(np.signbit(np.array([0.0, -0.0] * 9).min())),
        "einsum": _digest(np.einsum("ai,bi->ab", m, m)), "dot (BLAS)": _digest(m @ m.T),
        "standard_normal": _digest(np.random.default_rng(1).standard_normal(200_000)),
    }


def _model() -> dict[str, str]:
    from boxpush import PlanSettings, StepProblem, load_arena, make_distance, plan
    from boxpush.distances import LatticeSettings
    from boxpush.noise import NoiseParams, NoisyStepProblem, noise_rng
    from boxpush.params import ModelParams
    from experiments.config.algorithms import algorithm_config, algorithm_factory
    from experiments.fronts.states import arena_states

    model = ModelParams()
    out: dict[str, str] = {}
    rng = np.random.default_rng(20261217)
    cache = tempfile.mkdtemp(prefix="dispatch-lattice-")
    lattice = LatticeSettings(cell_m=0.5, headings=16, cache_dir=cache)
    for arena_name, distance in (("map1", "euclidean"), ("map2", "geodesic"),
                                 ("utrap", "lattice")):
        arena = load_arena(arena_name)
        dist = make_distance(distance, arena, model, lattice=lattice)
        if distance == "lattice":
            out["lattice cost-to-go"] = _digest(dist.raw)
        xmin, ymin, xmax, ymax = arena.bounds
        poses = [np.asarray(arena.start_pose, dtype=float)]
        poses += [np.array([rng.uniform(xmin + 1, xmax - 1), rng.uniform(ymin + 1, ymax - 1),
                            rng.uniform(-math.pi, math.pi)]) for _ in range(4)]
        lo, hi = np.array(model.xl), np.array(model.xu)
        for k, pose in enumerate(poses):
            problem = StepProblem(arena, pose, model, distance=dist)
            for n in (1, 300):
                X = lo + (hi - lo) * rng.random((n, 5))
                c = problem.components(X)
                ev = problem.evaluate(X, return_as_dictionary=True)
                out[f"{arena_name} {distance} pose {k} n={n}"] = _digest(
                    ev["F"], ev["G"], *(c[key] for key in sorted(c)))
            noisy = NoisyStepProblem(arena, pose, model, distance=dist,
                                     noise=_high_noise(NoiseParams), rng=noise_rng(k))
            ev = noisy.evaluate(lo + (hi - lo) * rng.random((300, 5)), return_as_dictionary=True)
            out[f"{arena_name} {distance} pose {k} noisy"] = _digest(ev["F"], ev["G"])
    arena = load_arena("map1")
    for name in ("mopso", "mopso_tuned", "mopso_dynamic", "nsga2", "smsemoa"):
        factory = algorithm_factory(algorithm_config(name))
        traj = plan(arena, factory, seed=3, settings=PlanSettings(evaluations=1000, max_steps=3),
                    model=model)
        out[f"plan map1 {name}"] = _digest(*(a for s in traj.steps for a in (
            s.pose, s.next_pose, s.decision, s.front_F, s.front_X, [s.hypervolume],
            [s.components[key] for key in sorted(s.components)])))
    traj = plan(arena, algorithm_factory(algorithm_config("nsga2")), seed=5,
                settings=PlanSettings(evaluations=1000, max_steps=2), model=model,
                noise=_high_noise(NoiseParams))
    out["plan map1 nsga2 high noise"] = _digest(*(a for s in traj.steps for a in (
        s.pose, s.next_pose, s.decision, s.front_F)))
    for arena_name in ("map1", "utrap"):
        states = arena_states(load_arena(arena_name), model)
        out[f"front states {arena_name}"] = _digest([s.pose for s in states])
    return out


def _high_noise(cls):
    """The shipped noise=high preset (conf/noise/high.yaml), as NoiseParams."""
    import yaml

    from experiments.config.schema import CONF_DIR

    node = yaml.safe_load((CONF_DIR / "noise" / "high.yaml").read_text())
    node.pop("resample_evaluations", None)  # the planner's, not the noise model's
    return cls.from_mapping(node)


def main() -> None:
    from experiments.rundir.runfiles import numpy_simd

    result = {"simd": numpy_simd(), "env": {k: os.environ.get(k) for k in (
        "NPY_DISABLE_CPU_FEATURES", "GLIBC_TUNABLES")},
        "numpy": _numpy_ops(), "model": _model()}
    json.dump(result, sys.stdout, indent=1, sort_keys=True)


if __name__ == "__main__":
    main()
