"""Coello, Pulido & Lechuga (2004) grid-based MOPSO as a vectorised, seeded pymoo algorithm."""

from __future__ import annotations

import functools
import math
import numbers

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.evaluator import Evaluator
from pymoo.core.individual import Individual, calc_cv
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.core.termination import Termination
from pymoo.termination.max_eval import MaximumFunctionCallTermination
from pymoo.termination.max_gen import MaximumGenerationTermination
from pymoo.util.display.multi import MultiObjectiveOutput

from . import portable_math as pm
from .errors import InputError, Typed

__all__ = [
    "MOPSO",
    "ArrayEvaluator",
    "coello_mutation",
    "constrained_dominates",
    "dominance_matrix",
    "grid_cells",
    "hypercube_fitness",
    "max_evals_from_termination",
    "max_iter_from_termination",
    "merge_nondominated",
    "mutation_probability",
    "nondominated_mask",
    "pbest_replace_mask",
    "polynomial_mutation",
    "reevaluation_choice",
    "running_mean",
    "select_leaders",
    "total_violation",
    "truncate_crowded",
    "swarm_generations",
    "update_repository",
]

# =========================================================================================
# Kernels: pure functions of arrays; every random draw comes from the `rng` argument.
# =========================================================================================


def constrained_dominates(
    Fa: np.ndarray, CVa: np.ndarray, Fb: np.ndarray, CVb: np.ndarray
) -> np.ndarray:
    """Deb's constrained dominance of a over b, broadcasting over leading axes.

    Fa: (..., m), CVa: (...), Fb: (..., m), CVb: (...) -> bool (...).
    Feasible (CV <= 0) beats infeasible; two infeasible compare by total violation only;
    two feasible compare by Pareto dominance (minimisation).
    """
    le = Fa[..., 0] <= Fb[..., 0]
    lt = Fa[..., 0] < Fb[..., 0]
    for k in range(1, Fa.shape[-1]):  # m is small: per-objective planes beat an m-axis reduce
        le = le & (Fa[..., k] <= Fb[..., k])
        lt = lt | (Fa[..., k] < Fb[..., k])
    pareto = le & lt
    fa, fb = CVa <= 0.0, CVb <= 0.0
    if np.all(fa) and np.all(fb):
        return pareto
    return (fa & ~fb) | (~fa & ~fb & (CVa < CVb)) | (fa & fb & pareto)


def _le_ge(Fa: np.ndarray, Fb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """LE[i, j] = Fa[i] <= Fb[j] and GE[i, j] = Fa[i] >= Fb[j] in every objective.

    Fa: (na, m), Fb: (nb, m) -> two bool (na, nb). One (na, nb) plane per objective: m is
    small and this is several times faster than reducing over an m axis or transposing.
    """
    le = Fa[:, None, 0] <= Fb[None, :, 0]
    ge = Fa[:, None, 0] >= Fb[None, :, 0]
    for k in range(1, Fa.shape[1]):
        le &= Fa[:, None, k] <= Fb[None, :, k]
        ge &= Fa[:, None, k] >= Fb[None, :, k]
    return le, ge


def _dominance(
    Fa: np.ndarray, CVa: np.ndarray, Fb: np.ndarray, CVb: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(D, EQ): D[i, j] = a_i dominates b_j (Deb's rules), EQ[i, j] = same F and CV. (na, nb)."""
    le, ge = _le_ge(Fa, Fb)
    D = le & ~ge
    eq = le & ge
    fa, fb = CVa <= 0.0, CVb <= 0.0
    if not (fa.all() and fb.all()):
        fi, fj = fa[:, None], fb[None, :]
        lt = CVa[:, None] < CVb[None, :]
        D = (fi & fj & D) | (fi & ~fj) | (~fi & ~fj & lt)
        eq &= CVa[:, None] == CVb[None, :]
    return D, eq


@functools.lru_cache(maxsize=8)
def _earlier(n: int) -> np.ndarray:
    """Read-only (n, n) mask, [i, j] = i < j; cached because np.triu costs more than the test."""
    m = np.triu(np.ones((n, n), dtype=bool), 1)
    m.flags.writeable = False
    return m


def dominance_matrix(F: np.ndarray, CV: np.ndarray) -> np.ndarray:
    """Pairwise constrained dominance. F: (n, m), CV: (n,) -> D: (n, n), D[i, j] = i dominates j."""
    return _dominance(F, CV, F, CV)[0]


def nondominated_mask(F: np.ndarray, CV: np.ndarray) -> np.ndarray:
    """Rows that no other row dominates, keeping only the first of exact duplicates.

    F: (n, m), CV: (n,) -> bool (n,). Duplicates (same F and CV) are dropped after their first
    occurrence so that a repeated point cannot fill the repository.
    """
    feas = CV <= 0.0
    if F.shape[1] == 2 and feas.any():
        # feasible points dominate every infeasible one; filter the feasible ones by sorting
        keep = np.zeros(len(F), dtype=bool)
        idx = np.flatnonzero(feas)
        keep[idx[_nondominated_2d(F[idx])]] = True
        return keep
    D, eq = _dominance(F, CV, F, CV)
    return ~np.any(D | (eq & _earlier(len(F))), axis=0)


def _nondominated_2d(F: np.ndarray) -> np.ndarray:
    """Non-dominated rows of a two-objective set, first of duplicates kept. F: (n, 2) -> (k,).

    After a stable sort on (f1, f2) every earlier row has f1 <= f1_i, so row i is dominated
    (or a later duplicate) exactly when some earlier row has f2 <= f2_i.
    """
    order = np.lexsort((F[:, 1], F[:, 0]))
    f2 = F[order, 1]
    prev_min = np.empty_like(f2)
    prev_min[0] = np.inf
    np.minimum.accumulate(f2[:-1], out=prev_min[1:])
    return np.sort(order[f2 < prev_min])


def merge_nondominated(
    F_rep: np.ndarray, CV_rep: np.ndarray, F_new: np.ndarray, CV_new: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """`nondominated_mask` of the union [rep; new] when rep is already mutually non-dominated.

    F_rep: (k, m), CV_rep: (k,), F_new: (n, m), CV_new: (n,) -> (keep_rep bool (k,),
    keep_new bool (n,)). Filters the new points among themselves first, then compares only the
    survivors with the repository: by transitivity the result equals the full filter.
    """
    if F_new.shape[1] == 2:  # sorting the union is cheaper than any pairwise comparison
        keep = nondominated_mask(np.concatenate([F_rep, F_new]), np.concatenate([CV_rep, CV_new]))
        return keep[: len(F_rep)], keep[len(F_rep) :]
    keep_new = nondominated_mask(F_new, CV_new)
    keep_rep = np.ones(len(F_rep), dtype=bool)
    s = np.flatnonzero(keep_new)
    if len(F_rep) and len(s):
        D_rs, eq_rs = _dominance(F_rep, CV_rep, F_new[s], CV_new[s])
        keep_new[s] = ~np.any(D_rs | eq_rs, axis=0)  # a copy of a member is not new
        s = np.flatnonzero(keep_new)
        if len(s):
            D_sr, _ = _dominance(F_new[s], CV_new[s], F_rep, CV_rep)
            keep_rep = ~np.any(D_sr, axis=0)
    return keep_rep, keep_new


def grid_cells(
    F: np.ndarray, n_div: int, lower: np.ndarray | None = None, upper: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Locate points in an adaptive hypercube grid.

    F: (n, m); the grid spans [lower, upper] per objective (default: the min and max of F, so
    it adapts to the repository) with `n_div` equal divisions. Returns
    (idx (n, m) int per-objective division, cell (n,) int64 flat hypercube id, lower (m,),
    upper (m,)). Points on or beyond `upper` go in the last division; a flat objective puts
    every point in division 0.
    """
    lower = F.min(axis=0) if lower is None else np.asarray(lower, dtype=float)
    upper = F.max(axis=0) if upper is None else np.asarray(upper, dtype=float)
    width = upper - lower
    scale = np.divide(n_div, width, out=np.zeros_like(width), where=width > 0)
    idx = np.clip(np.floor((F - lower) * scale).astype(np.int64), 0, n_div - 1)
    m = F.shape[1]
    if m * math.log2(max(n_div, 2)) < 62:
        cell = idx @ (n_div ** np.arange(m - 1, -1, -1, dtype=np.int64))
    else:  # mixed-radix id would overflow int64: number the occupied cells instead
        cell = np.unique(idx, axis=0, return_inverse=True)[1].reshape(-1).astype(np.int64)
    return idx, cell, lower, upper


def hypercube_fitness(counts: np.ndarray, x: float = 10.0) -> np.ndarray:
    """Coello's hypercube fitness x / count. counts: (k,) members per occupied cell -> (k,)."""
    return x / counts


def _group(cell: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Group rows by cell -> (inverse (n,), counts (k,), order (n,) sorted by cell, start (k,))."""
    _, inverse, counts = np.unique(cell, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    order = np.argsort(inverse, kind="stable")
    start = np.cumsum(counts) - counts
    return inverse, counts, order, start


def select_leaders(
    cell: np.ndarray, n: int, rng: np.random.Generator, x: float = 10.0
) -> np.ndarray:
    """Pick n leaders: roulette over occupied hypercubes (fitness x / count), then a member.

    cell: (k_rep,) hypercube ids of the repository members -> (n,) repository row indices.
    """
    _, counts, order, start = _group(cell)
    cum = np.cumsum(hypercube_fitness(counts, x))
    chosen = np.searchsorted(cum, rng.random(n) * cum[-1], side="right")
    chosen = np.minimum(chosen, len(counts) - 1)  # guards u * total rounding up to the total
    offset = np.minimum((rng.random(n) * counts[chosen]).astype(np.int64), counts[chosen] - 1)
    return order[start[chosen] + offset]


def truncate_crowded(cell: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """Keep k rows, removing members from the most crowded hypercubes first.

    cell: (n,) hypercube ids -> (min(n, k),) sorted row indices kept. Same outcome as removing
    one random member of a most crowded cell (ties broken at random) n - k times: every cell is
    levelled down to a common count, a random subset of the cells at that level lose one more,
    and the members removed within a cell are random.
    """
    n = len(cell)
    if n <= k:
        return np.arange(n)
    r = n - k
    inverse, counts, _, start = _group(cell)
    levels = np.arange(counts.max() + 2)
    excess = np.maximum(counts[None, :] - levels[:, None], 0).sum(axis=1)  # removed at level
    level = int(np.flatnonzero(excess >= r)[-1])  # excess[level] >= r > excess[level + 1]
    target = np.minimum(counts, level + 1)
    extra = r - int(excess[level + 1])
    at_level = np.flatnonzero(counts >= level + 1)
    target[at_level[rng.permutation(len(at_level))[:extra]]] -= 1
    # random rank of each row inside its cell; keep the lowest `target` ranks
    order = np.lexsort((rng.random(n), inverse))
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n) - start[inverse[order]]
    return np.flatnonzero(rank < target[inverse])


def update_repository(
    F_rep: np.ndarray,
    CV_rep: np.ndarray,
    F_new: np.ndarray,
    CV_new: np.ndarray,
    k: int,
    n_div: int,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Non-dominated merge plus crowded-cell truncation of repository + new particles.

    F_rep: (r, m), CV_rep: (r,) current members (mutually non-dominated), F_new: (n, m),
    CV_new: (n,) -> (keep (<=k,) row indices into the stacked [rep; new] rows,
    cell (len(keep),) hypercube ids of the kept rows in the grid adapted to them).
    """
    keep_rep, keep_new = merge_nondominated(F_rep, CV_rep, F_new, CV_new)
    keep = np.flatnonzero(np.concatenate([keep_rep, keep_new]))
    F = np.concatenate([F_rep, F_new])[keep]
    if len(keep) > k:
        _, cell, _, _ = grid_cells(F, n_div)
        sub = truncate_crowded(cell, k, rng)
        keep, F = keep[sub], F[sub]
    _, cell, _, _ = grid_cells(F, n_div)  # the grid adapts to the new repository
    return keep, cell


def pbest_replace_mask(
    F_new: np.ndarray,
    CV_new: np.ndarray,
    F_pb: np.ndarray,
    CV_pb: np.ndarray,
    rng: np.random.Generator,
) -> np.ndarray:
    """Which personal bests the new positions replace. (n, m), (n,), (n, m), (n,) -> bool (n,).

    Replace when the new position dominates, keep when the pbest dominates, else a fair coin.
    """
    coin = rng.random(len(F_new)) < 0.5
    new_wins = constrained_dominates(F_new, CV_new, F_pb, CV_pb)
    pb_wins = constrained_dominates(F_pb, CV_pb, F_new, CV_new)
    return new_wins | (~pb_wins & coin)


def reevaluation_choice(samples: np.ndarray, r: int, rng: np.random.Generator) -> np.ndarray:
    """Which repository members to re-evaluate: the r with the fewest samples, ties at random.

    samples: (k,) samples behind each member's running mean -> (min(r, k),) distinct row
    indices. A member that entered on one (likely lucky) evaluation is averaged first.
    """
    order = np.lexsort((rng.random(len(samples)), samples))
    return order[: max(0, min(int(r), len(samples)))]


def running_mean(mean: np.ndarray, samples: np.ndarray, new: np.ndarray) -> np.ndarray:
    """The mean after one more sample. mean: (k, p), samples: (k,) behind it, new: (k, p).

    Returns (k, p) = mean + (new - mean) / (samples + 1): the mean of all samples so far.
    """
    return mean + (new - mean) / (samples[:, None] + 1.0)


def swarm_generations(budget: int, pop_size: int, reevaluate: int) -> int:
    """Generations in which the swarm moves (the initial swarm counts) under the dynamic scheme.

    Each generation evaluates pop_size new positions plus up to ``reevaluate`` repository
    members, within ``budget`` evaluations; once fewer than pop_size are left, the rest go to
    re-evaluations only. Assumes the repository holds ``reevaluate`` members (at most as
    many generations otherwise); used for the mutation schedule.
    """
    left, moves = budget - pop_size, 1
    while left >= pop_size:
        left -= pop_size + min(reevaluate, left - pop_size)
        moves += 1
    return moves


def mutation_probability(it: float, max_it: float, exponent: float) -> float:
    """Coello's decaying rate (1 - it / max_it) ** exponent, clipped to [0, 1]."""
    return pm.pow1(float(np.clip(1.0 - it / max_it, 0.0, 1.0)), float(exponent))


def coello_mutation(
    X: np.ndarray, xl: np.ndarray, xu: np.ndarray, p: float, rng: np.random.Generator
) -> np.ndarray:
    """Coello's mutation. X: (n, d), xl, xu: (d,) -> new (n, d) array.

    Each particle flips a coin with probability p; a mutated particle gets one random
    dimension redrawn uniformly in [x - r, x + r] clipped to the bounds, r = (xu - xl) * p.
    """
    n, d = X.shape
    flip = rng.random(n) < p
    dim = rng.integers(0, d, size=n)
    u = rng.random(n)
    rows = np.flatnonzero(flip)
    cols = dim[rows]
    x = X[rows, cols]
    r = (xu[cols] - xl[cols]) * p
    lo = np.maximum(x - r, xl[cols])
    hi = np.minimum(x + r, xu[cols])
    out = X.copy()
    out[rows, cols] = lo + u[rows] * (hi - lo)
    return out


def polynomial_mutation(
    X: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    prob: float,
    eta: float,
    rng: np.random.Generator,
    fraction: float = 1.0,
) -> np.ndarray:
    """Deb's polynomial mutation (bounded form, as in NSGA-II/SMPSO). X: (n, d) -> (n, d).

    A particle is eligible with probability `fraction`; each of its variables then mutates
    with probability `prob`; `eta` is the distribution index. Only mutated entries are computed.
    """
    n, d = X.shape
    eligible = rng.random(n) < fraction
    rows, cols = np.nonzero((rng.random((n, d)) < prob) & eligible[:, None])
    u = rng.random(len(rows))
    lo, hi = xl[cols], xu[cols]
    width = np.where(hi > lo, hi - lo, 1.0)
    x = X[rows, cols]
    d1, d2 = (x - lo) / width, (hi - x) / width
    mp = 1.0 / (eta + 1.0)
    left = u <= 0.5
    val = np.where(
        left,
        2.0 * u + (1.0 - 2.0 * u) * pm.power(1.0 - d1, eta + 1.0),
        2.0 * (1.0 - u) + 2.0 * (u - 0.5) * pm.power(1.0 - d2, eta + 1.0),
    )
    vmp = pm.power(val, mp)  # portable_math: numpy's power differs on AVX-512
    dq = np.where(left, vmp - 1.0, 1.0 - vmp)
    out = X.copy()
    out[rows, cols] = np.clip(x + dq * width, lo, hi)
    return out


def total_violation(
    G: np.ndarray, H: np.ndarray, eps_ieq: float = 0.0, eps_eq: float = 1e-4
) -> np.ndarray:
    """pymoo's default total constraint violation. G: (n, p), H: (n, q) -> CV (n,).

    sum(max(0, G - eps_ieq)) + sum(max(0, |H| - eps_eq)), pymoo's defaults eps_ieq = 0 and
    eps_eq = 1e-4.
    """
    return np.maximum(G - eps_ieq, 0.0).sum(axis=1) + np.maximum(np.abs(H) - eps_eq, 0.0).sum(
        axis=1
    )


def _limits(termination: Termination | None) -> list[Termination]:
    """Every generation or evaluation limit inside a termination (collections, wrappers)."""
    found: list[Termination] = []

    def walk(t: object, depth: int = 0) -> None:
        if t is None or depth > 5:
            return
        if isinstance(t, (MaximumGenerationTermination, MaximumFunctionCallTermination)):
            found.append(t)
        for name in ("terminations", "criteria"):
            for sub in getattr(t, name, ()) or ():
                walk(sub, depth + 1)
        walk(getattr(t, "termination", None), depth + 1)  # RobustTermination and friends

    walk(termination)
    return found


def max_iter_from_termination(termination: Termination | None, pop_size: int) -> int | None:
    """Total generations a termination allows (the initial swarm counts as generation 1).

    ("n_gen", N) -> N; ("n_eval", N) -> ceil((N - pop_size) / pop_size) + 1; collections and
    pymoo's default terminations -> the smallest of their limits; otherwise None.
    """
    found: list[float] = []
    for t in _limits(termination):
        if isinstance(t, MaximumGenerationTermination) and t.n_max_gen is not None:
            found.append(float(t.n_max_gen))
        elif isinstance(t, MaximumFunctionCallTermination) and t.n_max_evals is not None:
            found.append(math.ceil((t.n_max_evals - pop_size) / pop_size) + 1)
    finite = [f for f in found if math.isfinite(f)]
    return max(int(min(finite)), 1) if finite else None


def max_evals_from_termination(termination: Termination | None) -> int | None:
    """The evaluation budget a termination imposes: the smallest ("n_eval", N), else None."""
    found = [float(t.n_max_evals) for t in _limits(termination)
             if isinstance(t, MaximumFunctionCallTermination) and t.n_max_evals is not None]
    finite = [f for f in found if math.isfinite(f)]
    return int(min(finite)) if finite else None


# =========================================================================================
# Algorithm
# =========================================================================================

# The fast path (ArrayEvaluator, the default) builds Individuals from a template's attribute
# dict: pymoo's private layout, tested on the pinned range pymoo>=0.6.2,<0.7. The fallback
# (evaluator=Evaluator()) uses only pymoo's public interface and gives identical results.
_TEMPLATE = Individual()
# attributes a fresh Individual holds as empty arrays (so an empty (n, 0) result needs no copy)
_EMPTY_BY_DEFAULT = {k for k in ("F", "G", "H") if np.size(getattr(_TEMPLATE, k, None)) == 0}
# pymoo's default CV config if it is the plain sum form that `total_violation` reproduces
_DEFAULT_CV = (
    _TEMPLATE.config
    if all(
        _TEMPLATE.config[k]["scale"] is None
        and _TEMPLATE.config[k]["pow"] is None
        and _TEMPLATE.config[k]["func"] is np.sum
        for k in ("cv_ieq", "cv_eq")
    )
    else None
)
# containers that must be fresh per Individual; the constraint config is shared read-only
_FRESH = tuple(
    (k, type(v))
    for k, v in vars(_TEMPLATE).items()
    if isinstance(v, dict | set | list) and k != "config"
)


class ArrayEvaluator(Evaluator):
    """pymoo's Evaluator with the per-individual bookkeeping trimmed (MOPSO's default).

    Same contract (skips evaluated individuals, counts n_eval, calls the problem once on the
    stacked X, stores F/G/H per individual, marks them evaluated, runs the callback), but
    assigns the rows directly instead of through Population.set/get, which dominate
    pymoo's per-generation cost at pop_size 100. Pass ``evaluator=Evaluator()`` to use pymoo's.
    """

    def eval(
        self,
        problem: Problem,
        pop,
        skip_already_evaluated: bool | None = None,
        evaluate_values_of: list | None = None,
        count_evals: bool = True,
        **kwargs,
    ):
        # pymoo's Evaluator.eval with a set-based "already evaluated" test
        values = self.evaluate_values_of if evaluate_values_of is None else evaluate_values_of
        skip = skip_already_evaluated
        if skip is None:
            skip = self.skip_already_evaluated
        single = isinstance(pop, Individual)
        if single:
            pop = Population.create(pop)
        if skip:
            I = [i for i, ind in enumerate(pop) if not ind.evaluated.issuperset(values)]
        else:
            I = list(range(len(pop)))
        if I:
            self._eval(problem, pop if len(I) == len(pop) else pop[I], values, **kwargs)
        if count_evals:
            self.n_eval += len(I)
        if self.callback:
            self.callback(pop)
        return pop[0] if single else pop

    def _eval(self, problem: Problem, pop: Population, evaluate_values_of: list, **kwargs):
        X = np.array([ind.X for ind in pop])
        out = problem.evaluate(
            X, return_values_of=evaluate_values_of, return_as_dictionary=True, **kwargs
        )
        keys = set(out)
        for key, val in out.items():
            if val is None:
                continue
            val = np.array(val)  # own the data: rows below are views into this small array
            if val.ndim == 2 and val.shape[1] == 0 and key in _EMPTY_BY_DEFAULT:
                continue  # e.g. G of an unconstrained problem: a fresh Individual has it already
            for ind, v in zip(pop, val, strict=True):
                setattr(ind, key, v)
        for ind in pop:
            ind.evaluated.update(keys)


def _new_population(X: np.ndarray) -> Population:
    """Same as Population.new("X", X) (fresh Individuals, own copy of each row), ~3x faster.

    Copies the attribute dict of a default Individual instead of running its constructor;
    containers (data, evaluated) are fresh per individual and the read-only constraint
    config is shared.
    """
    base = _TEMPLATE.__dict__
    inds = []
    for x in X:  # building pymoo's per-individual objects is inherently one per row
        ind = Individual.__new__(Individual)
        d = ind.__dict__
        d.update(base)
        for k, kind in _FRESH:
            d[k] = kind()
        d["_X"] = x.copy()
        inds.append(ind)
    return Population(inds)


class MOPSO(Algorithm):
    """Multi-objective PSO of Coello, Pulido & Lechuga (2004) with an adaptive hypercube grid.

    Faithful defaults follow the paper: ``w=0.4``, ``R1, R2 ~ U[0, 1]`` per dimension, leaders
    by roulette over occupied hypercubes (fitness ``grid_fitness_x / count``), Coello's
    mutation with rate ``(1 - it / max_it) ** (5 / mutation_rate)``, a repository of
    non-dominated particles truncated in the most crowded hypercubes, and Deb's constraint
    rules in every comparison. ``algorithm.opt`` (a pymoo Population, read like any pymoo
    algorithm's front) is the repository after every generation; ``res.X`` / ``res.F`` are
    the final one.

    Args:
        pop_size: Number of particles.
        archive_size: Maximum repository size.
        n_div: Grid divisions per objective.
        w: Inertia weight.
        mutation_rate: Coello's mutation rate; decay exponent is ``5 / mutation_rate``.
        boundary: "bound" puts an out-of-bounds variable on the bound and reverses that
            velocity component (Coello 2004); "random" re-draws it uniformly in the bounds
            and zeroes that velocity component.
        boundary_velocity: Factor on the velocity component of a variable put on its bound
            (``boundary="bound"``); -1 reverses it as in the paper, e.g. -0.001 nearly stops it.
        max_iter: Generations assumed for the mutation schedule when the termination gives
            neither ``n_gen`` nor ``n_eval`` (e.g. time-based).
        grid_fitness_x: Numerator x of the hypercube fitness x / count.
        velocity: "coello" (paper) or "smpso" (constriction of Nebro et al. 2009, with r1, r2
            ~ U[0, 1] and c1, c2 ~ U[1.5, 2.5] per particle and a velocity limit of
            ``velocity_limit`` * range).
        velocity_limit: Per-dimension |V| limit as a fraction of (xu - xl); None means no
            limit for "coello" and 0.5 for "smpso".
        mutation: "coello" (paper), "polynomial" (Deb's polynomial mutation, probability
            ``pm_prob`` per variable, default 1 / n_var, applied to a particle with the
            probability ``pm_fraction``) or "none".
        mutation_exponent: Overrides Coello's decay exponent ``5 / mutation_rate``.
        pm_eta: Distribution index of the polynomial mutation.
        pm_prob: Per-variable probability of the polynomial mutation (None -> 1 / n_var).
        pm_fraction: Fraction of particles the polynomial mutation is applied to.
        reevaluate: Noise handling, off (0) by default: the "dynamic" MOPSO. Each
            generation re-evaluates up to this many repository members (those with the
            fewest samples first, ties at random), keeps per member the running mean of all
            its samples of F, G and H (the violation is recomputed from the mean G and H),
            and re-applies non-dominance and the grid to the means. The re-evaluations are
            evaluated in the same batch as the swarm, through the evaluator, so they count
            in ``n_eval`` and a ("n_eval", N) termination is never exceeded: a generation
            re-evaluates fewer when the budget is short, and once less than a swarm is left
            the rest goes to re-evaluations only. ``opt`` holds the means (the member's
            ``data["samples"]`` tells how many). With 0 the algorithm is exactly the plain
            MOPSO.
    """

    def __init__(
        self,
        pop_size: int = 100,
        archive_size: int = 100,
        n_div: int = 30,
        w: float = 0.4,
        mutation_rate: float = 0.5,
        boundary: str = "bound",
        boundary_velocity: float = -1.0,
        max_iter: int = 100,
        grid_fitness_x: float = 10.0,
        velocity: str = "coello",
        velocity_limit: float | None = None,
        mutation: str = "coello",
        mutation_exponent: float | None = None,
        pm_eta: float = 20.0,
        pm_prob: float | None = None,
        pm_fraction: float = 0.15,
        reevaluate: int = 0,
        output=None,
        evaluator: Evaluator | None = None,
        **kwargs,
    ) -> None:
        super().__init__(
            output=MultiObjectiveOutput() if output is None else output,
            evaluator=ArrayEvaluator() if evaluator is None else evaluator,
            **kwargs,
        )
        # bad arguments raise InputError(key="algorithm.<arg>", ...): the experiment's config
        # node has the constructor's keys, so the key names what the user typed
        for name, value, allowed in (
            ("boundary", boundary, ("bound", "random")),
            ("velocity", velocity, ("coello", "smpso")),
            ("mutation", mutation, ("coello", "polynomial", "none")),
        ):
            if value not in allowed:
                shown = Typed(value) if isinstance(value, str) else value  # echo as typed
                raise InputError(f"algorithm.{name}", shown,
                                 f"must be one of {', '.join(allowed)}")
        for name, value in (
            ("pop_size", pop_size),
            ("archive_size", archive_size),
            ("n_div", n_div),
            ("mutation_rate", mutation_rate),
            ("max_iter", max_iter),
        ):
            if isinstance(value, bool) or not isinstance(value, numbers.Real) or not value > 0:
                raise InputError(f"algorithm.{name}", value, "must be > 0")
        if isinstance(reevaluate, bool) or not isinstance(reevaluate, numbers.Integral) \
                or not 0 <= reevaluate <= archive_size:
            raise InputError("algorithm.reevaluate", reevaluate,
                             f"must be an integer in [0, archive_size={int(archive_size)}]")
        self.pop_size = int(pop_size)
        self.archive_size = int(archive_size)
        self.n_div = int(n_div)
        self.w = float(w)
        self.mutation_rate = float(mutation_rate)
        self.boundary = boundary
        self.boundary_velocity = float(boundary_velocity)
        self.max_iter = int(max_iter)
        self.grid_fitness_x = float(grid_fitness_x)
        self.velocity = velocity
        self.velocity_limit = velocity_limit
        self.mutation = mutation
        self.mutation_exponent = mutation_exponent
        self.pm_eta = float(pm_eta)
        self.pm_prob = pm_prob
        self.pm_fraction = float(pm_fraction)
        self.reevaluate = int(reevaluate)
        # swarm state, all plain arrays (n = pop_size, d = n_var, m = n_obj)
        self.X: np.ndarray | None = None  # (n, d) positions
        self.V: np.ndarray | None = None  # (n, d) velocities
        self.pbest_X: np.ndarray | None = None  # (n, d)
        self.pbest_F: np.ndarray | None = None  # (n, m)
        self.pbest_CV: np.ndarray | None = None  # (n,)
        # the leader repository (not `self.archive`, which pymoo's base class owns)
        self.repository: Population | None = None
        self.rep_X: np.ndarray | None = None  # (k, d)
        self.rep_F: np.ndarray | None = None  # (k, m)
        self.rep_CV: np.ndarray | None = None  # (k,)
        self.rep_cell: np.ndarray | None = None  # (k,) hypercube ids
        # dynamic scheme (reevaluate > 0) only: running means of G, H and the sample counts
        self.rep_G: np.ndarray | None = None  # (k, p)
        self.rep_H: np.ndarray | None = None  # (k, q)
        self.rep_samples: np.ndarray | None = None  # (k,) int
        self._budget: int | None = None  # the termination's evaluation budget, if any
        self._batch: tuple[int, np.ndarray] | None = None  # (swarm rows, re-evaluated rows)
        self.n_max_iter: int = self.max_iter
        self._proposed: Population | None = None
        self._proposed_X: np.ndarray | None = None
        # ArrayEvaluator: the fast path (private Individual layout, pinned pymoo range);
        # any other evaluator: pymoo's public Population interface only
        self._fast = isinstance(self.evaluator, ArrayEvaluator)

    # ------------------------------------------------------------------ pymoo hooks

    def _setup(self, problem: Problem, **kwargs) -> None:
        if problem.xl is None or problem.xu is None:
            raise ValueError("MOPSO needs a problem with finite bounds xl, xu")
        self.xl = np.asarray(problem.xl, dtype=float) * np.ones(problem.n_var)
        self.xu = np.asarray(problem.xu, dtype=float) * np.ones(problem.n_var)
        self._constrained = problem.n_ieq_constr + problem.n_eq_constr > 0
        derived = max_iter_from_termination(self.termination, self.pop_size)
        if self.reevaluate:
            self._budget = max_evals_from_termination(self.termination)
            if self._budget is not None:
                moves = swarm_generations(self._budget, self.pop_size, self.reevaluate)
                derived = moves if derived is None else min(derived, moves)
        self.n_max_iter = self.max_iter if derived is None else derived
        self._exponent = (
            5.0 / self.mutation_rate if self.mutation_exponent is None else self.mutation_exponent
        )
        limit = self.velocity_limit
        if limit is None and self.velocity == "smpso":
            limit = 0.5
        self._vmax = None if limit is None else limit * (self.xu - self.xl)

    def _initialize_infill(self) -> Population:
        rng = self.random_state
        n, d = self.pop_size, self.problem.n_var
        X = self.xl + rng.random((n, d)) * (self.xu - self.xl)
        self.V = np.zeros((n, d))
        return self._propose(X)

    def _initialize_advance(self, infills: Population | None = None, **kwargs) -> None:
        X, F, CV = self._arrays(infills)
        self.X = X
        self.pbest_X, self.pbest_F, self.pbest_CV = X.copy(), F.copy(), CV.copy()
        self.repository = Population.empty()
        self.rep_X = np.empty((0, X.shape[1]))
        self.rep_F = np.empty((0, F.shape[1]))
        self.rep_CV = np.empty(0)
        if self.reevaluate:
            G, H = self._constraint_arrays(infills)
            self.rep_G, self.rep_H = G[:0], H[:0]
            self.rep_samples = np.zeros(0, dtype=np.int64)
            self._update_repository(infills, X, F, CV, G, H)
            return
        self._update_repository(infills, X, F, CV)

    def _infill(self) -> Population:
        if self.reevaluate:
            return self._dynamic_infill()
        return self._propose(self._move())

    def _move(self) -> np.ndarray:
        """The swarm's next positions (n, d); updates the velocities."""
        rng = self.random_state
        n, d = self.X.shape
        X, V = self.X, self.V
        leader = self.rep_X[select_leaders(self.rep_cell, n, rng, self.grid_fitness_x)]
        if self.velocity == "coello":
            r1, r2 = rng.random((n, d)), rng.random((n, d))  # per dimension, as in the paper
            V = self.w * V + r1 * (self.pbest_X - X) + r2 * (leader - X)
        else:  # SMPSO: per-particle r1, r2, c1, c2 ~ U[1.5, 2.5] and the constriction factor
            r1, r2 = rng.random((n, 1)), rng.random((n, 1))
            c1 = rng.uniform(1.5, 2.5, size=(n, 1))
            c2 = rng.uniform(1.5, 2.5, size=(n, 1))
            phi = c1 + c2
            chi = np.where(
                phi > 4.0, 2.0 / np.abs(2.0 - phi - np.sqrt(np.abs(phi**2 - 4.0 * phi))), 1.0
            )
            V = chi * (self.w * V + c1 * r1 * (self.pbest_X - X) + c2 * r2 * (leader - X))
        if self._vmax is not None:
            V = np.clip(V, -self._vmax, self._vmax)
        X = X + V
        X, V = self._repair(X, V, rng)
        X = self._mutate(X, rng)
        self.V = V
        return X

    def _advance(self, infills: Population | None = None, **kwargs) -> None:
        if self.reevaluate:
            self._dynamic_advance(infills)
            return
        X, F, CV = self._arrays(infills)
        self.X = X
        self._update_repository(infills, X, F, CV)
        self._update_pbest(X, F, CV)

    def _update_pbest(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        replace = pbest_replace_mask(F, CV, self.pbest_F, self.pbest_CV, self.random_state)
        self.pbest_X[replace] = X[replace]
        self.pbest_F[replace] = F[replace]
        self.pbest_CV[replace] = CV[replace]

    # ------------------------------------------------------------------ dynamic scheme

    def _dynamic_infill(self) -> Population:
        """One batch: the moved swarm (if a whole swarm fits the budget) + re-evaluations."""
        n = self.pop_size
        left = None if self._budget is None else self._budget - self.evaluator.n_eval
        move = left is None or left >= n
        room = self.reevaluate if left is None else left - (n if move else 0)
        idx = reevaluation_choice(self.rep_samples, min(self.reevaluate, room),
                                  self.random_state)
        if not move and len(idx) == 0:  # cannot happen with left > 0; move rather than stall
            move = True
        X = self._move() if move else np.empty((0, self.problem.n_var))
        self._batch = (len(X), idx)
        return self._propose(np.concatenate([X, self.rep_X[idx]]))

    def _dynamic_advance(self, infills: Population) -> None:
        X, F, CV = self._arrays(infills)
        G, H = self._constraint_arrays(infills)
        s, idx = self._batch
        if len(idx):
            self._average(idx, F[s:], G[s:], H[s:])
        if s:
            self.X = X[:s]
            self._update_repository(infills[:s], X[:s], F[:s], CV[:s], G[:s], H[:s])
            self._update_pbest(X[:s], F[:s], CV[:s])

    def _average(self, idx: np.ndarray, F: np.ndarray, G: np.ndarray, H: np.ndarray) -> None:
        """Fold new samples of members idx (r,) into their means; re-filter; rebuild the grid."""
        count = self.rep_samples[idx]
        self.rep_F[idx] = running_mean(self.rep_F[idx], count, F)
        self.rep_G[idx] = running_mean(self.rep_G[idx], count, G)
        self.rep_H[idx] = running_mean(self.rep_H[idx], count, H)
        self.rep_samples[idx] = count + 1
        self.rep_CV[idx] = self._violation(self.rep_G[idx], self.rep_H[idx])
        rep = np.asarray(self.repository, dtype=object)
        for i in idx:  # fresh Individuals: an evaluated one never changes (readers cache them)
            old = rep[i]
            ind = Individual(X=self.rep_X[i].copy(), F=self.rep_F[i].copy(),
                             G=self.rep_G[i].copy(), H=self.rep_H[i].copy())
            ind.CV = np.array([self.rep_CV[i]])
            ind.evaluated = set(old.evaluated) | {"CV"}
            ind.data = {**old.data, "samples": int(self.rep_samples[i])}
            rep[i] = ind
        keep = np.flatnonzero(nondominated_mask(self.rep_F, self.rep_CV))
        self.repository = rep[keep].view(Population)
        for name in ("rep_X", "rep_F", "rep_CV", "rep_G", "rep_H", "rep_samples"):
            setattr(self, name, getattr(self, name)[keep])
        _, self.rep_cell, _, _ = grid_cells(self.rep_F, self.n_div)

    def _violation(self, G: np.ndarray, H: np.ndarray) -> np.ndarray:
        """Total violation (k,) of mean constraint values G (k, p), H (k, q), as pymoo's."""
        if not self._constrained:
            return np.zeros(len(G))
        if _DEFAULT_CV:
            return total_violation(G, H, _DEFAULT_CV["cv_ieq"]["eps"], _DEFAULT_CV["cv_eq"]["eps"])
        return np.array([calc_cv(G=g, H=h, config=_TEMPLATE.config) for g, h in zip(G, H,
                                                                                    strict=True)])

    def _constraint_arrays(self, pop: Population) -> tuple[np.ndarray, np.ndarray]:
        """G (n, p) and H (n, q) of an evaluated population; (n, 0) when unconstrained."""
        n = len(pop)
        if not self._constrained:
            return np.zeros((n, 0)), np.zeros((n, 0))
        if self._fast:
            G = np.array([ind.G for ind in pop], dtype=float).reshape(n, -1)
            H = np.array([ind.H for ind in pop], dtype=float).reshape(n, -1)
        else:
            G = np.asarray(pop.get("G"), dtype=float).reshape(n, -1)
            H = np.asarray(pop.get("H"), dtype=float).reshape(n, -1)
        return G, H

    def _set_optimum(self) -> None:
        # the repository is the result; it is already non-dominated under Deb's rules
        self.opt = self.repository

    # ------------------------------------------------------------------ helpers

    def _arrays(self, pop: Population) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # X is reused when `pop` is the batch this swarm proposed
        own = pop is self._proposed
        if not self._fast:  # pymoo's public interface only
            X = self._proposed_X if own else pop.get("X").astype(float)
            F = pop.get("F").astype(float)
            CV = (pop.get("CV").astype(float).reshape(len(pop), -1)[:, 0] if self._constrained
                  else np.zeros(len(pop)))
            return X, F, CV
        # reading the properties directly is ~3x faster than Population.get
        X = self._proposed_X if own else np.array([ind.X for ind in pop], dtype=float)
        F = np.array([ind.F for ind in pop], dtype=float)
        if not self._constrained:  # skip pymoo's lazy per-individual CV: zero by definition
            CV = np.zeros(len(pop))
        elif own and _DEFAULT_CV and not any("CV" in ind.evaluated for ind in pop):
            # our own individuals share pymoo's default config and the problem gave no CV:
            # compute pymoo's total violation on the stacked G, H instead of once per
            # individual, and store it (CV setter) so that readers of `opt` need not
            G, H = self._constraint_arrays(pop)
            CV = total_violation(G, H, _DEFAULT_CV["cv_ieq"]["eps"], _DEFAULT_CV["cv_eq"]["eps"])
            for ind, cv in zip(pop, CV[:, None], strict=True):
                ind.CV = cv
        else:
            CV = np.array([ind.CV[0] for ind in pop], dtype=float)
        return X, F, CV

    def _propose(self, X: np.ndarray) -> Population:
        pop = _new_population(X) if self._fast else Population.new("X", X)
        self._proposed, self._proposed_X = pop, X
        return self._proposed

    def _update_repository(
        self, infills: Population, X: np.ndarray, F: np.ndarray, CV: np.ndarray,
        G: np.ndarray | None = None, H: np.ndarray | None = None,
    ) -> None:
        keep, cell = update_repository(
            self.rep_F, self.rep_CV, F, CV, self.archive_size, self.n_div, self.random_state
        )
        cand_F = np.concatenate([self.rep_F, F])
        cand_CV = np.concatenate([self.rep_CV, CV])
        inds = np.concatenate([np.asarray(self.repository, dtype=object), np.asarray(infills)])
        self.repository = inds[keep].view(Population)
        self.rep_X = np.concatenate([self.rep_X, X])[keep]
        self.rep_F = cand_F[keep]
        self.rep_CV = cand_CV[keep]
        self.rep_cell = cell
        if G is not None:  # dynamic scheme: a newcomer's mean is its one sample
            self.rep_G = np.concatenate([self.rep_G, G])[keep]
            self.rep_H = np.concatenate([self.rep_H, H])[keep]
            self.rep_samples = np.concatenate(
                [self.rep_samples, np.ones(len(F), dtype=np.int64)])[keep]

    def _repair(
        self, X: np.ndarray, V: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        low, high = X < self.xl, X > self.xu
        out = low | high
        if self.boundary == "bound":
            X = np.clip(X, self.xl, self.xu)
            V = np.where(out, self.boundary_velocity * V, V)
        else:
            fresh = self.xl + rng.random(X.shape) * (self.xu - self.xl)
            X = np.where(out, fresh, X)
            V = np.where(out, 0.0, V)  # a re-initialised variable starts at rest, like at t=0
        return X, V

    def _mutate(self, X: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if self.mutation == "coello":
            p = mutation_probability(self.n_iter, self.n_max_iter, self._exponent)
            return coello_mutation(X, self.xl, self.xu, p, rng)
        if self.mutation == "polynomial":
            prob = 1.0 / X.shape[1] if self.pm_prob is None else self.pm_prob
            return polynomial_mutation(
                X, self.xl, self.xu, prob, self.pm_eta, rng, fraction=self.pm_fraction
            )
        return X
