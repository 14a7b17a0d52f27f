"""MOPSO's flight and leaders compiled with numba: the grid's leader roulette, Coello's
velocity with the "bound" repair, Coello's mutation, and the crowding-distance archive of
``density="crowding"`` (its distances, removal and binary tournament).

As in boxpush.mopso.compiled: every random draw is numpy's on the caller's generator (the
same calls, shapes and order as the numpy kernels of boxpush.mopso.kernels), made inside
the compiled call (boxpush.mopso.draws), and the arithmetic is numpy's order of operations.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..sweep_kernels import _Compiled, _mn, _mx
from .compiled import _group, _merge
from .draws import bits, integers, uniform


@njit
def _leaders(cell, u1, u2, x):
    """kernels.select_leaders for the draws u1, u2 (n,) -> (n,) repository rows."""
    _, counts, order, start = _group(cell)
    u = len(counts)
    cum = np.empty(u)
    total = 0.0
    for c in range(u):  # np.cumsum(x / counts): a running sum in order
        total = total + x / counts[c]
        cum[c] = total
    last = cum[u - 1]
    out = np.empty(len(u1), dtype=np.int64)
    for i in range(len(u1)):
        t = u1[i] * last
        lo, hi = 0, u  # searchsorted(cum, t, side="right")
        while lo < hi:
            mid = (lo + hi) // 2
            if cum[mid] <= t:
                lo = mid + 1
            else:
                hi = mid
        c = min(lo, u - 1)
        off = min(np.int64(u2[i] * counts[c]), counts[c] - 1)
        out[i] = order[start[c] + off]
    return out


@njit
def _coello_mutate(X, xl, xu, p, flip, dim, u):
    """kernels.coello_mutation for the draws flip (n,) bool, dim (n,) int, u (n,)."""
    out = X.copy()
    for i in range(X.shape[0]):
        if flip[i]:
            c = dim[i]
            x = X[i, c]
            r = (xu[c] - xl[c]) * p
            lo = _mx(x - r, xl[c])  # np.maximum, np.minimum: the same operand on ties
            hi = _mn(x + r, xu[c])
            out[i, c] = lo + u[i] * (hi - lo)
    return out


@njit
def _fly_bound(X, V, pbest_X, rep_X, lead, w, r1, r2, vmax, limit, xl, xu, factor):
    """Coello's flight with the "bound" repair: kernels.coello_velocity (then the |V| limit
    when ``limit``), X + V, kernels.repair_bounds(boundary="bound") -> (X, V) (n, d).

    Each element in numpy's order of operations; np.clip as np.minimum(np.maximum(x, lo),
    hi), which keep the bound on ties (signed zeros as numpy).
    """
    n, d = X.shape
    Xn = np.empty((n, d))
    Vn = np.empty((n, d))
    for i in range(n):
        li = lead[i]
        for j in range(d):
            x = X[i, j]
            v = w * V[i, j] + r1[i, j] * (pbest_X[i, j] - x) + r2[i, j] * (rep_X[li, j] - x)
            if limit:
                v = _mn(_mx(v, -vmax[j]), vmax[j])
            y = x + v
            if y < xl[j] or y > xu[j]:
                v = factor * v
            Xn[i, j] = _mn(_mx(y, xl[j]), xu[j])
            Vn[i, j] = v
    return Xn, Vn


@njit
def _move(cell, u1, u2, x, X, V, pbest_X, rep_X, w, r1, r2, vmax, limit, xl, xu, factor,
          p, flip, dim, u):
    """One flight in one call: the leaders (_leaders for u1, u2), Coello's velocity and the
    "bound" repair (_fly_bound for r1, r2), then Coello's mutation (_coello_mutate for
    flip, dim, u; flip all False: none) -> (X, V) (n, d)."""
    lead = _leaders(cell, u1, u2, x)
    Xn, Vn = _fly_bound(X, V, pbest_X, rep_X, lead, w, r1, r2, vmax, limit, xl, xu, factor)
    return _coello_mutate(Xn, xl, xu, p, flip, dim, u), Vn


@njit
def _leaders_drawn(address, cell, n, x):
    """_leaders for u1, u2 = random(n), random(n) from the bit generator at address."""
    u1 = uniform(address, n)
    return _leaders(cell, u1, uniform(address, n), x)


@njit
def _coello_mutation_drawn(address, X, xl, xu, p):
    """_coello_mutate for flip = random(n) < p, dim = integers(0, d, n), u = random(n)."""
    n, d = X.shape
    flip = uniform(address, n) < p
    dim = integers(address, d, n)
    return _coello_mutate(X, xl, xu, p, flip, dim, uniform(address, n))


@njit
def _fly(address, cell, x, X, V, pbest_X, rep_X, w, vmax, limit, xl, xu, factor, p, mutate):
    """_move with its draws from the bit generator at ``address`` (boxpush.mopso.draws), in
    the order of the numpy kernels' calls: the leaders' u1, u2 (n,) (_leaders_drawn), the
    velocity's r1, r2 (n, d), then, when ``mutate``, Coello's flip, dim and u
    (_coello_mutation_drawn) -> (X, V) (n, d)."""
    n, d = X.shape
    lead = _leaders_drawn(address, cell, n, x)
    r1 = uniform(address, n * d).reshape((n, d))
    r2 = uniform(address, n * d).reshape((n, d))
    Xn, Vn = _fly_bound(X, V, pbest_X, rep_X, lead, w, r1, r2, vmax, limit, xl, xu, factor)
    if mutate:
        Xn = _coello_mutation_drawn(address, Xn, xl, xu, p)
    return Xn, Vn


@njit
def _crowding(F):
    """NSGA-II's crowding distance of the rows of F (k, m) -> (k,): per objective, the
    rows sorted by it (stable), the two ends inf, the others the gap between their
    neighbours over the objective's range (no term when the range is 0), summed."""
    k, m = F.shape
    cd = np.zeros(k)
    if k <= 2:
        cd[:] = np.inf
        return cd
    for j in range(m):
        order = np.argsort(F[:, j], kind="mergesort")
        lo, hi = F[order[0], j], F[order[k - 1], j]
        cd[order[0]] = np.inf
        cd[order[k - 1]] = np.inf
        width = hi - lo
        if width > 0:
            for t in range(1, k - 1):
                cd[order[t]] += (F[order[t + 1], j] - F[order[t - 1], j]) / width
    return cd


@njit
def _crowding_archive(F_rep, CV_rep, F_new, CV_new, k, tie):
    """The merge, then while over k the most crowded member leaves (smallest crowding
    distance among those left, recomputed each time; ties: smallest `tie`, (rows,) of
    [rep; new]) -> (keep (<= k,) sorted rows of [rep; new], crowding distance of each)."""
    keep_rep, keep_new = _merge(F_rep, CV_rep, F_new, CV_new)
    keep = np.flatnonzero(np.concatenate((keep_rep, keep_new)))
    F = np.concatenate((F_rep, F_new))[keep]
    alive = np.ones(len(keep), dtype=np.bool_)
    left = len(keep)
    while left > k:
        idx = np.flatnonzero(alive)
        cd = _crowding(F[idx])
        worst = 0
        for t in range(1, len(idx)):
            a, b = cd[t], cd[worst]
            if a < b or (a == b and tie[keep[idx[t]]] < tie[keep[idx[worst]]]):
                worst = t
        alive[idx[worst]] = False
        left -= 1
    sub = np.flatnonzero(alive)
    return keep[sub], _crowding(F[sub])


@njit
def _tournament(cd, a, b):
    """SMPSO's binary tournament: of members a[i] and b[i], the less crowded (larger
    crowding distance; a tie: a[i])."""
    out = np.empty(len(a), dtype=np.int64)
    for i in range(len(a)):
        out[i] = a[i] if cd[a[i]] >= cd[b[i]] else b[i]
    return out


@njit
def _crowding_archive_drawn(address, F_rep, CV_rep, F_new, CV_new, k):
    """_crowding_archive for the ties random(len(F_rep) + len(F_new)), drawn first."""
    tie = uniform(address, len(F_rep) + len(F_new))
    return _crowding_archive(F_rep, CV_rep, F_new, CV_new, k, tie)


@njit
def _tournament_drawn(address, cd, n):
    """_tournament for (a, b) = integers(0, len(cd), size=(2, n)) (rows a, then b)."""
    ab = integers(address, len(cd), 2 * n)
    return _tournament(cd, ab[:n], ab[n:])


leaders = _Compiled(_leaders.py_func)
coello_mutate = _Compiled(_coello_mutate.py_func)
fly_bound = _Compiled(_fly_bound.py_func)
move = _Compiled(_move.py_func)
fly = _Compiled(_fly.py_func)
leaders_drawn = _Compiled(_leaders_drawn.py_func)
coello_mutation_drawn = _Compiled(_coello_mutation_drawn.py_func)
crowding_archive = _Compiled(_crowding_archive.py_func)
tournament = _Compiled(_tournament.py_func)
crowding = _Compiled(_crowding.py_func)
crowding_archive_drawn = _Compiled(_crowding_archive_drawn.py_func)
tournament_drawn = _Compiled(_tournament_drawn.py_func)


def select_leaders(cell, n, rng, x=10.0):
    """kernels.select_leaders, compiled with its draws."""
    return leaders_drawn(bits(rng), cell, n, float(x))


def coello_mutation(X, xl, xu, p, rng):
    """kernels.coello_mutation, compiled with its draws."""
    return coello_mutation_drawn(bits(rng), X, xl, xu, float(p))


def update_crowding_archive(F_rep, CV_rep, F_new, CV_new, k, rng):
    """The repository update of MOPSO(density="crowding"): (keep, crowding distances).

    Draws the tie-breakers first, one per row of [rep; new] (used only when the merge
    leaves more than k); tests/test_mopso_compiled.py holds a numpy reference."""
    return crowding_archive_drawn(bits(rng), F_rep, CV_rep, F_new, CV_new, k)


def crowding_tournament(cd, n, rng):
    """n leaders by binary tournament on the crowding distances cd (k,) -> (n,) rows."""
    if not len(cd):  # numpy's error for an empty range
        rng.integers(0, 0, size=(2, n))
    return tournament_drawn(bits(rng), cd, n)
