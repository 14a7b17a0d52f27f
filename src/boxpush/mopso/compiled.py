"""MOPSO's repository update, leader roulette and pbest rule compiled with numba.

The same results as the numpy kernels of boxpush.mopso.kernels, bit for bit, for the same
random draws: the kernels take their draws as arrays, and the entry points that take the
caller's ``rng`` (``tell``, ``update_repository``, ``update_pbest``) make numpy's draws, the
same calls with the same shapes in the same order, inside the compiled call
(boxpush.mopso.draws). The decisions
are comparisons of the same floats; the only floating-point arithmetic (the grid's
``floor((F - lower) * (n_div / width))``, the roulette's ``x / count`` and its running sum,
``u * total``, ``u * count``) is done in the same order on the same operands. numpy's
kernels stay as the readable reference (tests/test_mopso_compiled.py holds the two equal).

Why: at a swarm of 100 these kernels are some 40 small numpy calls per generation, each
costing more in call overhead than in arithmetic (docs/performance.md).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..sweep_kernels import _Compiled, _mx
from .draws import bits, permutation, uniform

# numba passes an array argument with reference counting: a helper called once per pair
# of points costs more than the comparison, so the pair loops below are written out inline


@njit
def _beaten(Fd, CVd, cand, Ft, CVt, i, eq_before, with_cv):
    """Whether a row j = cand[b] of (Fd, CVd) dominates row i of (Ft, CVt) by Deb's rules,
    or equals it with b < eq_before (an earlier copy).

    Equal is numpy's ``le & ge`` on F, and then the same CV when ``with_cv``, else both
    feasible (the two-objective sort's rule; where numpy's matrix drops the CV test every
    point compared is feasible, so the two agree).
    """
    m = Ft.shape[1]
    cvi = CVt[i]
    fi = cvi <= 0.0
    for b in range(len(cand)):
        j = cand[b]
        cvj = CVd[j]
        fj = cvj <= 0.0
        if fj != fi:
            if fj:
                return True  # feasible beats infeasible; never equal
            continue
        if not fi and cvj < cvi:
            return True
        if fi or b < eq_before:
            le, lt = True, False
            for q in range(m):
                x, y = Fd[j, q], Ft[i, q]
                if not x <= y:
                    le = False
                    break
                if x < y:
                    lt = True
            if fi and le and lt:
                return True
            if b < eq_before and le and not lt and (cvj == cvi if with_cv else fi):
                return True
    return False


@njit
def _all_feasible(CV, rows):
    for i in rows:
        if not CV[i] <= 0.0:
            return False
    return True


@njit
def _merge(F_rep, CV_rep, F_new, CV_new):
    """kernels.merge_nondominated: (keep_rep (k,), keep_new (n,)) bool."""
    k, n = F_rep.shape[0], F_new.shape[0]
    keep_rep = np.ones(k, dtype=np.bool_)
    keep_new = np.zeros(n, dtype=np.bool_)
    rows_new, rows_rep = np.arange(n), np.arange(k)
    if F_new.shape[1] == 2:
        if _any_feasible(CV_rep) or _any_feasible(CV_new):
            return _merge_2d_union(F_rep, CV_rep, F_new, CV_new)
        # nothing feasible: numpy's matrix on the union [rep; new], which the merge below
        # reproduces (by transitivity); copies are the same F and CV
        with_cv = True
    else:
        with_cv = not _all_feasible(CV_new, rows_new)
    # the new points among themselves (numpy's nondominated_mask(F_new, CV_new))
    for a in range(n):
        keep_new[a] = not _beaten(F_new, CV_new, rows_new, F_new, CV_new, a, a, with_cv)
    s = np.flatnonzero(keep_new)
    if k == 0 or len(s) == 0:
        return keep_rep, keep_new
    if F_new.shape[1] != 2:  # numpy compares rep with the survivors: CV counts unless all feasible
        with_cv = not (_all_feasible(CV_rep, rows_rep) and _all_feasible(CV_new, s))
    # a survivor dominated by, or equal to, a member is not new (the member is earlier)
    for i in s:
        keep_new[i] = not _beaten(F_rep, CV_rep, rows_rep, F_new, CV_new, i, k, with_cv)
    s = np.flatnonzero(keep_new)
    # members dominated by a survivor leave
    for r in range(k):
        keep_rep[r] = not _beaten(F_new, CV_new, s, F_rep, CV_rep, r, 0, with_cv)
    return keep_rep, keep_new


@njit
def _lexsort_2d(f1, f2):
    """np.lexsort((f2, f1)): rows by f1, then f2, then row (NaN last, as numpy's)."""
    order = np.argsort(f1)  # quicksort: rows with equal f1 are put in order below
    n = len(order)
    i = 0
    while i < n:
        x = f1[order[i]]
        j = i + 1
        while j < n and (f1[order[j]] == x or (x != x and f1[order[j]] != f1[order[j]])):
            j += 1
        for a in range(i + 1, j):  # insertion sort of the tie by (f2, row)
            v = order[a]
            y = f2[v]
            b = a - 1
            while b >= i:
                z = f2[order[b]]
                if z > y or ((z == y or (z != z and y != y)) and order[b] > v) \
                        or (z != z and y == y):
                    order[b + 1] = order[b]
                    b -= 1
                else:
                    break
            order[b + 1] = v
        i = j
    return order


@njit
def _merge_2d_union(F_rep, CV_rep, F_new, CV_new):
    """kernels._nondominated_2d on the feasible rows of [rep; new], as numpy runs it: sorted
    by (f1, f2), stable, a row stays when its f2 is below every earlier row's (a NaN ends
    the running minimum, as in np.minimum.accumulate); infeasible rows leave."""
    k, n = F_rep.shape[0], F_new.shape[0]
    F = np.concatenate((F_rep, F_new))
    CV = np.concatenate((CV_rep, CV_new))
    idx = np.flatnonzero(CV <= 0.0)
    f1, f2 = F[idx, 0], F[idx, 1]
    keep = np.zeros(k + n, dtype=np.bool_)
    best = np.inf
    for o in _lexsort_2d(f1, f2):
        y = f2[o]
        if y < best:
            keep[idx[o]] = True
            best = y
        elif y != y:
            best = y
    return keep[:k].copy(), keep[k:].copy()


@njit
def _any_feasible(CV):
    for v in CV:
        if v <= 0.0:
            return True
    return False


@njit
def _grid(F, n_div):
    """kernels.grid_cells' flat cell ids (n,) int64 over the rows' own min and max."""
    n, m = F.shape
    lower = np.empty(m)
    scale = np.empty(m)
    for j in range(m):
        lo, hi = np.inf, -np.inf
        for i in range(n):
            v = F[i, j]
            if v < lo:
                lo = v
            if v > hi:
                hi = v
        lower[j] = lo
        width = hi - lo
        scale[j] = n_div / width if width > 0 else 0.0
    cell = np.zeros(n, dtype=np.int64)
    for i in range(n):
        c = 0
        for j in range(m):
            q = math.floor((F[i, j] - lower[j]) * scale[j])
            d = 0 if q < 0 else (n_div - 1 if q > n_div - 1 else int(q))
            c = c * n_div + d
        cell[i] = c
    return cell


@njit
def _group(cell):
    """kernels._group: (inverse (n,), counts (u,), order (n,) by cell then row, start (u,)).

    The occupied cells in increasing id (np.unique's order); counted in a dense table when
    the ids span at most 65,536 values (two objectives at 30 divisions: 900), else sorted.
    """
    n = len(cell)
    lo = cell.min() if n else 0
    hi = cell.max() if n else -1
    if hi - lo < 65536:
        slot = np.zeros(hi - lo + 1, dtype=np.int64)
        for i in range(n):
            slot[cell[i] - lo] += 1
        u = 0
        for v in range(len(slot)):  # slot: count -> then the cell's rank among the occupied
            if slot[v] > 0:
                u += 1
        counts = np.empty(u, dtype=np.int64)
        c = 0
        for v in range(len(slot)):
            if slot[v] > 0:
                counts[c] = slot[v]
                slot[v] = c
                c += 1
        inverse = np.empty(n, dtype=np.int64)
        for i in range(n):
            inverse[i] = slot[cell[i] - lo]
    else:
        uniq = np.unique(cell)
        u = len(uniq)
        inverse = np.searchsorted(uniq, cell)
        counts = np.zeros(u, dtype=np.int64)
        for i in range(n):
            counts[inverse[i]] += 1
    start = np.zeros(u, dtype=np.int64)
    for c in range(1, u):
        start[c] = start[c - 1] + counts[c - 1]
    fill = start.copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):  # a counting sort: stable, rows in their order inside a cell
        order[fill[inverse[i]]] = i
        fill[inverse[i]] += 1
    return inverse, counts, order, start


@njit
def _merge_and_plan(F_rep, CV_rep, F_new, CV_new, k, n_div):
    """The merge, its grid and, over capacity k, the truncation's plan up to its draws:
    (keep (j,) rows of [rep; new], F (j, m), cell (j,), over, plan of _truncation_plan)."""
    keep_rep, keep_new = _merge(F_rep, CV_rep, F_new, CV_new)
    keep = np.flatnonzero(np.concatenate((keep_rep, keep_new)))
    F = np.concatenate((F_rep, F_new))[keep]
    cell = _grid(F, n_div)
    over = len(keep) > k
    if over:
        plan = _truncation_plan(cell, k)
    else:  # no truncation: an empty plan of the same types
        none = np.zeros(0, dtype=np.int64)
        plan = (none, none, none, none, none, 0)
    return keep, F, cell, over, plan


@njit
def _truncation_plan(cell, k):
    """kernels.truncate_crowded up to its draws: (inverse, target, order, start, at_level,
    extra)."""
    n = len(cell)
    r = n - k
    inverse, counts, order, start = _group(cell)
    top = counts.max()
    level = 0
    for L in range(top + 2):  # the last level at which levelling removes >= r members
        excess = 0
        for c in counts:
            excess += max(c - L, 0)
        if excess >= r:
            level = L
    excess_next = 0
    for c in counts:
        excess_next += max(c - (level + 1), 0)
    target = np.minimum(counts, level + 1)
    at_level = np.flatnonzero(counts >= level + 1)
    return inverse, target, order, start, at_level, r - excess_next


@njit
def _truncate_and_grid(keep, F, inverse, target, order, start, at_level, picked, u, n_div):
    """The rest of truncate_crowded (its plan: _truncation_plan's first five): `picked` the
    first `extra` of the permutation over at_level, u (j,) the random ranks; then the grid
    over the rows kept -> (keep, cell). (Separate arrays: numba types a tuple argument
    slowly on every call.)"""
    target = target.copy()
    for p in picked:
        target[at_level[p]] -= 1
    n = len(inverse)
    stay = np.zeros(n, dtype=np.bool_)
    for c in range(len(target)):
        a = start[c]
        b = start[c + 1] if c + 1 < len(start) else n
        for x in range(a, b):
            i = order[x]
            rank = 0  # members of the cell before i in np.lexsort((u, inverse)) order
            for y in range(a, b):
                j = order[y]
                if u[j] < u[i] or (u[j] == u[i] and j < i):
                    rank += 1
            stay[i] = rank < target[c]
    sub = np.flatnonzero(stay)
    F = F[sub]
    return keep[sub], _grid(F, n_div)


@njit
def _pbest_replace(F_new, CV_new, F_pb, CV_pb, coin):
    """kernels.pbest_replace_mask for the coin flips (n,) bool: the new position replaces
    its pbest when it dominates it (Deb), keeps it when the pbest dominates, else the coin."""
    n, m = F_new.shape
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        a, b = CV_new[i], CV_pb[i]
        fa, fb = a <= 0.0, b <= 0.0
        if fa and fb:
            a_le = b_le = True
            a_lt = b_lt = False
            for q in range(m):
                x, y = F_new[i, q], F_pb[i, q]
                a_le = a_le and x <= y
                b_le = b_le and y <= x
                a_lt = a_lt or x < y
                b_lt = b_lt or y < x
            new_wins, pb_wins = a_le and a_lt, b_le and b_lt
        elif fa or fb:
            new_wins, pb_wins = fa, fb
        else:
            new_wins, pb_wins = a < b, b < a
        out[i] = new_wins or ((not pb_wins) and coin[i])
    return out


@njit
def _pbest_update(F, CV, X, pbest_F, pbest_CV, pbest_X, replace):
    """pbest_*[replace] = new[replace], in place."""
    for i in range(len(replace)):
        if replace[i]:
            pbest_F[i, :] = F[i, :]
            pbest_CV[i] = CV[i]
            pbest_X[i, :] = X[i, :]


@njit
def _gather(keep, rep_X, X, rep_F, F, rep_CV, CV, rep_src, rep_row, b):
    """The kept rows (sorted, of [rep; new]) of X, F, CV and of the members' sources and
    rows (a new row i comes from source b, row i) -> (X, F, CV, src, row)."""
    k, j = len(rep_CV), len(keep)
    oX = np.empty((j, X.shape[1]))
    oF = np.empty((j, F.shape[1]))
    oCV = np.empty(j)
    osrc = np.empty(j, dtype=np.int64)
    orow = np.empty(j, dtype=np.int64)
    for t in range(j):
        i = keep[t]
        if i < k:
            oX[t, :] = rep_X[i, :]
            oF[t, :] = rep_F[i, :]
            oCV[t] = rep_CV[i]
            osrc[t] = rep_src[i]
            orow[t] = rep_row[i]
        else:
            oX[t, :] = X[i - k, :]
            oF[t, :] = F[i - k, :]
            oCV[t] = CV[i - k]
            osrc[t] = b
            orow[t] = i - k
    return oX, oF, oCV, osrc, orow


@njit
def _total_violation(G, H, eps_ieq, eps_eq):
    """kernels.total_violation for at most two columns each in G (n, p) and H (n, q): each
    term max(., 0) as np.maximum (0.0 on ties, so never -0.0), so a two-term sum is the
    same in any order, as numpy's row sums are -> CV (n,)."""
    n = G.shape[0]
    out = np.empty(n)
    for i in range(n):
        g = 0.0
        for j in range(G.shape[1]):
            t = _mx(G[i, j] - eps_ieq, 0.0)
            g = t if j == 0 else g + t
        h = 0.0
        for j in range(H.shape[1]):
            t = _mx(abs(H[i, j]) - eps_eq, 0.0)
            h = t if j == 0 else h + t
        out[i] = g + h
    return out


@njit
def _pbest_step(F, CV, X, pbest_F, pbest_CV, pbest_X, coin):
    """_pbest_replace for the coin flips, then _pbest_update in place."""
    _pbest_update(F, CV, X, pbest_F, pbest_CV, pbest_X, _pbest_replace(F, CV, pbest_F, pbest_CV,
                                                                        coin))


@njit
def _finish_tell(keep, Fk, cell, over, inverse, target, order, start, at_level, picked, u,
                 n_div, rep_X, X, rep_F, F, rep_CV, CV, rep_src, rep_row, b, pbest_X,
                 pbest_F, pbest_CV, coin):
    """After _merge_and_plan and the draws: the truncation (when over), the kept rows
    (_gather) and the pbest rule for the coin flips (in place) -> (X, F, CV, src, row, cell,
    keep) of the new repository."""
    if over:
        keep, cell = _truncate_and_grid(keep, Fk, inverse, target, order, start, at_level,
                                        picked, u, n_div)
    oX, oF, oCV, osrc, orow = _gather(keep, rep_X, X, rep_F, F, rep_CV, CV, rep_src,
                                      rep_row, b)
    _pbest_step(F, CV, X, pbest_F, pbest_CV, pbest_X, coin)
    return oX, oF, oCV, osrc, orow, cell, keep


@njit
def _draw_truncation(address, over, n_keep, none, at_level, extra):
    """truncate_crowded's draws when ``over`` (its permutation[:extra], u), else (none, [])."""
    if over:
        return permutation(address, len(at_level))[:extra], uniform(address, n_keep)
    return none, np.zeros(0)


@njit
def _update_repository_drawn(address, F_rep, CV_rep, F_new, CV_new, k, n_div):
    """update_repository with its draws (bit generator at ``address``) -> (keep, cell)."""
    keep, F, cell, over, plan = _merge_and_plan(F_rep, CV_rep, F_new, CV_new, k, n_div)
    if not over:
        return keep, cell
    inverse, target, order, start, at_level, extra = plan
    picked, u = _draw_truncation(address, over, len(keep), inverse, at_level, extra)
    return _truncate_and_grid(keep, F, inverse, target, order, start, at_level, picked, u,
                              n_div)


@njit
def _tell_drawn(address, rep_X, rep_F, rep_CV, rep_src, rep_row, b, X, F, CV, pbest_X,
                pbest_F, pbest_CV, k, n_div):
    """tell in one compiled call: _merge_and_plan, the truncation's draws and the pbest
    coins (random(n) < 0.5) from the bit generator at ``address``, then _finish_tell."""
    keep, Fk, cell, over, plan = _merge_and_plan(rep_F, rep_CV, F, CV, k, n_div)
    inverse, target, order, start, at_level, extra = plan
    picked, u = _draw_truncation(address, over, len(keep), inverse, at_level, extra)
    coin = uniform(address, len(F)) < 0.5
    return _finish_tell(keep, Fk, cell, over, inverse, target, order, start, at_level, picked,
                        u, n_div, rep_X, X, rep_F, F, rep_CV, CV, rep_src, rep_row, b,
                        pbest_X, pbest_F, pbest_CV, coin)


@njit
def _pbest_drawn(address, F, CV, X, pbest_F, pbest_CV, pbest_X):
    """_pbest_step for the coins random(n) < 0.5 drawn from the bit generator at address."""
    _pbest_step(F, CV, X, pbest_F, pbest_CV, pbest_X, uniform(address, len(F)) < 0.5)


@njit
def _nondominated_grid(F, CV, n_div):
    """kernels.nondominated_mask's rows (the merge into an empty repository) and the grid's
    cells over them -> (keep (j,), cell (j,))."""
    keep = np.flatnonzero(_merge(F[:0], CV[:0], F, CV)[1])
    return keep, _grid(F[keep], n_div)


nondominated_grid = _Compiled(_nondominated_grid.py_func)
update_repository_drawn = _Compiled(_update_repository_drawn.py_func)
tell_drawn = _Compiled(_tell_drawn.py_func)
pbest_drawn = _Compiled(_pbest_drawn.py_func)
pbest_replace = _Compiled(_pbest_replace.py_func)
gather = _Compiled(_gather.py_func)
total_violation = _Compiled(_total_violation.py_func)


def cells_fit(m: int, n_div: int) -> bool:
    """Whether the mixed-radix cell id of m objectives at n_div divisions fits in int64 (the
    compiled grid's case; kernels.grid_cells numbers the occupied cells otherwise)."""
    return m * math.log2(max(n_div, 2)) < 62


def update_repository(F_rep, CV_rep, F_new, CV_new, k, n_div, rng):
    """kernels.update_repository, compiled, with its draws: (keep, cell)."""
    return update_repository_drawn(bits(rng), F_rep, CV_rep, F_new, CV_new, k, n_div)


def tell(rep_X, rep_F, rep_CV, rep_src, rep_row, b, X, F, CV, pbest_X, pbest_F, pbest_CV,
         k, n_div, rng):
    """update_repository, then update_pbest, in one compiled call with their draws -> the
    new repository's (X, F, CV, src, row, cell) and ``keep`` (rows of [rep; new] kept)."""
    return tell_drawn(bits(rng), rep_X, rep_F, rep_CV, rep_src, rep_row, b, X, F, CV,
                      pbest_X, pbest_F, pbest_CV, k, n_div)


def pbest_replace_mask(F_new, CV_new, F_pb, CV_pb, rng):
    """kernels.pbest_replace_mask, compiled after the draw."""
    coin = rng.random(len(F_new)) < 0.5
    return pbest_replace(F_new, CV_new, F_pb, CV_pb, coin)


def update_pbest(X, F, CV, pbest_X, pbest_F, pbest_CV, rng):
    """pbest_replace_mask, then the replaced personal bests set in place, in one call."""
    pbest_drawn(bits(rng), F, CV, X, pbest_F, pbest_CV, pbest_X)
