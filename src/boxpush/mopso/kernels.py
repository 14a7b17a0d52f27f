"""MOPSO's kernels: pure functions of arrays, each random draw from the ``rng`` argument.

Shapes: n particles (or candidates), k repository members, d decision variables, m
objectives, p and q inequality and equality constraints. Constraint handling everywhere is
Deb's: a feasible point (total violation CV <= 0) beats an infeasible one, two infeasible
points compare by CV, two feasible ones by Pareto dominance (minimisation).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .. import portable_math as pm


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


def mutation_probability(it: float, max_it: float, exponent: float) -> float:
    """Coello's decaying rate (1 - it / max_it) ** exponent, clipped to [0, 1]. Scalars."""
    # min/max as np.clip on a float (NaN passes; a zero's sign does not change pow1's result)
    return pm.pow1(min(max(1.0 - it / max_it, 0.0), 1.0), float(exponent))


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


def coello_velocity(V: np.ndarray, X: np.ndarray, pbest_X: np.ndarray, leader_X: np.ndarray,
                    w: float, rng: np.random.Generator) -> np.ndarray:
    """Coello's velocity update. V, X, pbest_X, leader_X: (n, d) -> new V (n, d).

    V' = w V + R1 (pbest - X) + R2 (leader - X) with R1, R2 ~ U[0, 1] drawn per particle and
    per dimension, as in the paper.
    """
    n, d = X.shape
    r1, r2 = rng.random((n, d)), rng.random((n, d))
    return w * V + r1 * (pbest_X - X) + r2 * (leader_X - X)


def smpso_velocity(V: np.ndarray, X: np.ndarray, pbest_X: np.ndarray, leader_X: np.ndarray,
                   w: float, rng: np.random.Generator) -> np.ndarray:
    """SMPSO's velocity update (Nebro et al. 2009). (n, d) each -> new V (n, d).

    Per particle r1, r2 ~ U[0, 1] and c1, c2 ~ U[1.5, 2.5], and the constriction factor
    chi of phi = c1 + c2 (1 for phi <= 4): V' = chi (w V + c1 r1 (pbest - X) + c2 r2
    (leader - X)). The velocity limit is the caller's.
    """
    n = len(X)
    r1, r2 = rng.random((n, 1)), rng.random((n, 1))
    c1 = rng.uniform(1.5, 2.5, size=(n, 1))
    c2 = rng.uniform(1.5, 2.5, size=(n, 1))
    phi = c1 + c2
    chi = np.where(
        phi > 4.0, 2.0 / np.abs(2.0 - phi - np.sqrt(np.abs(phi**2 - 4.0 * phi))), 1.0
    )
    return chi * (w * V + c1 * r1 * (pbest_X - X) + c2 * r2 * (leader_X - X))


def repair_bounds(X: np.ndarray, V: np.ndarray, xl: np.ndarray, xu: np.ndarray,
                  boundary: str, factor: float,
                  rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Out-of-bounds variables back in [xl, xu]. X, V: (n, d), xl, xu: (d,) -> (X, V).

    ``boundary="bound"`` puts such a variable on its bound and multiplies that velocity
    component by ``factor`` (-1 reverses it, Coello 2004); ``"random"`` re-draws it
    uniformly in the bounds and zeroes that velocity component (it starts at rest, like at
    t = 0; draws only then).
    """
    low, high = X < xl, X > xu
    out = low | high
    if boundary == "bound":
        X = np.clip(X, xl, xu)
        V = np.where(out, factor * V, V)
    else:
        fresh = xl + rng.random(X.shape) * (xu - xl)
        X = np.where(out, fresh, X)
        V = np.where(out, 0.0, V)
    return X, V
