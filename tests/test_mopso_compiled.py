"""MOPSO's compiled kernels and array loop (boxpush.mopso.compiled) against independent
computations: brute-force loops, hand-made examples, numpy's kernels with the same draws, and
digests of runs recorded from the per-generation Population code before the array loop."""

from __future__ import annotations

import hashlib
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymoo.core.algorithm import Algorithm
from pymoo.core.callback import Callback
from pymoo.core.evaluator import Evaluator
from pymoo.optimize import minimize
from pymoo.problems import get_problem

from boxpush import StepProblem, load_arena
from boxpush import mopso as M
from boxpush.errors import ArgumentError
from boxpush.mopso import MOPSO, compiled, compiled_swarm, kernels
from boxpush.noise import NoiseParams, NoisyStepProblem

TUNED = dict(velocity="smpso", w=0.1, mutation="polynomial", boundary_velocity=0.0)
POSE = np.array([5.2, 4.6, 0.69])


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


# ----------------------------------------------------------------------- brute force


def deb_dominates(Fa, cva, Fb, cvb) -> bool:
    """Deb's rules for one pair, written out."""
    if cva <= 0 and cvb <= 0:
        return all(a <= b for a, b in zip(Fa, Fb, strict=True)) and any(
            a < b for a, b in zip(Fa, Fb, strict=True))
    if cva <= 0:
        return True
    if cvb <= 0:
        return False
    return cva < cvb


def brute_nondominated(F, CV) -> np.ndarray:
    """Kept: dominated by nobody, and no earlier row with the same F and CV."""
    n = len(F)
    return np.array([not any(deb_dominates(F[j], CV[j], F[i], CV[i])
                             or (j < i and list(F[j]) == list(F[i]) and CV[j] == CV[i])
                             for j in range(n)) for i in range(n)], dtype=bool)


@st.composite
def merges(draw):
    """(F_rep, CV_rep, F_new, CV_new) with coarse values (ties, copies, infeasible rows)
    and a mutually non-dominated repository, 2 or 3 objectives."""
    m = draw(st.integers(2, 3))
    n_rep, n_new = draw(st.integers(0, 14)), draw(st.integers(1, 14))
    vals = st.integers(0, 4).map(float)
    F = np.array(draw(st.lists(st.lists(vals, min_size=m, max_size=m),
                               min_size=n_rep + n_new, max_size=n_rep + n_new)))
    CV = np.array(draw(st.lists(st.sampled_from([0.0, 0.0, 0.0, 1.0, 2.0]),
                                min_size=len(F), max_size=len(F))))
    rep = np.flatnonzero(brute_nondominated(F[:n_rep], CV[:n_rep]))
    return F[rep], CV[rep], F[n_rep:], CV[n_rep:]


@settings(max_examples=300, deadline=None)
@given(merges())
def test_merge_matches_brute_force_and_numpy(data):
    F_rep, CV_rep, F_new, CV_new = data
    keep_rep, keep_new = compiled._merge(F_rep, CV_rep, F_new, CV_new)
    union = brute_nondominated(np.concatenate([F_rep, F_new]), np.concatenate([CV_rep, CV_new]))
    np.testing.assert_array_equal(np.concatenate([keep_rep, keep_new]), union)
    ref_rep, ref_new = kernels.merge_nondominated(F_rep, CV_rep, F_new, CV_new)
    np.testing.assert_array_equal(keep_rep, ref_rep)
    np.testing.assert_array_equal(keep_new, ref_new)


def test_merge_by_hand():
    # rep: (1, 3), (3, 1); new: a copy of (1, 3), a point dominating (3, 1), a dominated one,
    # an infeasible one; feasible points drop every infeasible one
    F_rep = np.array([[1.0, 3.0], [3.0, 1.0]])
    F_new = np.array([[1.0, 3.0], [2.0, 1.0], [4.0, 4.0], [0.0, 0.0]])
    keep_rep, keep_new = compiled._merge(F_rep, np.zeros(2), F_new, np.array([0, 0, 0, 1.0]))
    np.testing.assert_array_equal(keep_rep, [True, False])
    np.testing.assert_array_equal(keep_new, [False, True, False, False])
    # nothing feasible: the least violation stays, first of its copies
    keep_rep, keep_new = compiled._merge(np.zeros((0, 2)), np.zeros(0), F_new,
                                         np.array([2.0, 1.0, 1.0, 3.0]))
    np.testing.assert_array_equal(keep_new, [False, True, True, False])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([0.0, -0.0, 0.5, 1.0, np.nan]),
                          st.sampled_from([0.0, -0.0, 0.5, 1.0, np.nan])), min_size=1,
                max_size=40))
def test_lexsort_2d_is_numpys(rows):
    F = np.array(rows)
    np.testing.assert_array_equal(compiled._lexsort_2d(F[:, 0], F[:, 1]),
                                  np.lexsort((F[:, 1], F[:, 0])))


def test_grid_by_hand_and_against_numpy():
    F = np.array([[0.0, 10.0], [1.0, 5.0], [0.5, 0.0], [0.25, 10.0]])
    # per objective: divisions 0..3 of [0, 1] and [0, 10]; the maximum in the last division
    idx = np.array([[0, 3], [3, 2], [2, 0], [1, 3]])
    np.testing.assert_array_equal(compiled._grid(F, 4), idx @ [4, 1])
    r = rng(1)
    for m, n_div in ((2, 30), (3, 7), (3, 30), (4, 5)):
        F = r.random((60, m))
        F[:5, 0] = F[0, 0]  # ties
        np.testing.assert_array_equal(compiled._grid(F, n_div), kernels.grid_cells(F, n_div)[1])
    flat = np.c_[np.ones(5), np.arange(5.0)]  # a flat objective: everyone in division 0
    np.testing.assert_array_equal(compiled._grid(flat, 4) // 4, 0)


@pytest.mark.parametrize("spread", [10, 10**6])  # the dense table and the sorted path
def test_group_matches_numpy(spread):
    cell = rng(2).integers(0, spread, size=80)
    for a, b in zip(compiled._group(cell), kernels._group(cell), strict=True):
        np.testing.assert_array_equal(a, b)


def test_leaders_pbest_mutation_match_numpy_with_the_same_draws():
    r = rng(3)
    cell = r.integers(0, 20, size=50)
    np.testing.assert_array_equal(compiled_swarm.select_leaders(cell, 100, rng(4), 10.0),
                                  kernels.select_leaders(cell, 100, rng(4), 10.0))
    F_new, F_pb = r.integers(0, 3, (100, 2)).astype(float), r.integers(0, 3, (100, 2)) * 1.0
    CV_new, CV_pb = r.choice([0.0, 0.0, 1.0, 2.0], 100), r.choice([0.0, 0.0, 1.0, 2.0], 100)
    np.testing.assert_array_equal(
        compiled.pbest_replace_mask(F_new, CV_new, F_pb, CV_pb, rng(5)),
        kernels.pbest_replace_mask(F_new, CV_new, F_pb, CV_pb, rng(5)))
    X, xl, xu = r.random((100, 5)), np.zeros(5), np.ones(5)
    X[:10] = 0.0  # on the bound: lo = max(x - r, xl) ties
    for p in (0.0, 0.3, 1.0):
        a = compiled_swarm.coello_mutation(X, xl, xu, p, rng(6))
        b = kernels.coello_mutation(X, xl, xu, p, rng(6))
        assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize("limit", [False, True])
def test_flight_matches_numpy_bits(limit):
    r = rng(7)
    n, d = 60, 4
    xl, xu = np.array([-0.0, 0.0, -1.0, -1.0]), np.array([1.0, 0.0, 0.0, -0.0])
    X = np.clip(r.normal(size=(n, d)), xl, xu)
    X[:5] = -0.0
    V, pb, rep_X = r.normal(size=(n, d)), np.clip(r.normal(size=(n, d)), xl, xu), X[::2].copy()
    lead = r.integers(0, len(rep_X), n)
    r1, r2 = r.random((n, d)), r.random((n, d))
    vmax = 0.5 * (xu - xl) + 0.1
    Xc, Vc = compiled_swarm.fly_bound(X, V, pb, rep_X, lead, 0.4, r1, r2, vmax, limit, xl, xu, -1.0)

    class Draws:  # hands kernels.coello_velocity the same r1, r2
        def __init__(self):
            self.left = [r1, r2]

        def random(self, shape):
            return self.left.pop(0)

    Vn = kernels.coello_velocity(V, X, pb, rep_X[lead], 0.4, Draws())
    if limit:
        Vn = np.clip(Vn, -vmax, vmax)
    Xn, Vn = kernels.repair_bounds(X + Vn, Vn, xl, xu, "bound", -1.0, None)
    assert Xc.tobytes() == Xn.tobytes() and Vc.tobytes() == Vn.tobytes()


def test_total_violation_matches_numpy_bits():
    r = rng(8)
    for p, q in ((0, 0), (1, 0), (2, 0), (1, 2), (2, 1)):
        G, H = r.normal(size=(50, p)), r.normal(size=(50, q)) * 1e-3
        G[:5] = -0.0
        a = compiled.total_violation(G, H, 0.0, 1e-4)
        assert a.tobytes() == kernels.total_violation(G, H, 0.0, 1e-4).tobytes()


@settings(max_examples=100, deadline=None)
@given(merges(), st.integers(1, 12), st.integers(2, 30), st.integers(0, 2**16))
def test_update_repository_matches_numpy_with_the_same_draws(data, k, n_div, seed):
    F_rep, CV_rep, F_new, CV_new = data
    a = compiled.update_repository(F_rep, CV_rep, F_new, CV_new, k, n_div, rng(seed))
    b = kernels.update_repository(F_rep, CV_rep, F_new, CV_new, k, n_div, rng(seed))
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    # the fused tell gives the same repository and leaves the same pbest
    n, d = len(F_new), 3
    X, rep_X = rng(seed).random((n, d)), rng(seed + 1).random((len(F_rep), d))
    pbF, pbCV, pbX = F_new[::-1].copy(), CV_new[::-1].copy(), X[::-1].copy()
    r = rng(seed)
    out = compiled.tell(rep_X, F_rep, CV_rep, np.zeros(len(F_rep), dtype=np.int64),
                        np.arange(len(F_rep)), 7, X, F_new, CV_new, pbX, pbF, pbCV, k, n_div,
                        r)
    keep, cell = b
    np.testing.assert_array_equal(out[6], keep)
    np.testing.assert_array_equal(out[5], cell)
    np.testing.assert_array_equal(out[1], np.concatenate([F_rep, F_new])[keep])
    np.testing.assert_array_equal(out[0], np.concatenate([rep_X, X])[keep])
    r2 = rng(seed)
    kernels.update_repository(F_rep, CV_rep, F_new, CV_new, k, n_div, r2)
    replace = kernels.pbest_replace_mask(F_new, CV_new, F_new[::-1], CV_new[::-1], r2)
    np.testing.assert_array_equal(pbF, np.where(replace[:, None], F_new, F_new[::-1]))
    assert r.random() == r2.random()  # the same draws were taken


# ----------------------------------------------------------------------- crowding archive


def brute_crowding(F) -> np.ndarray:
    """NSGA-II's crowding distance, per objective with numpy's stable sort."""
    k, m = F.shape
    if k <= 2:
        return np.full(k, np.inf)
    cd = np.zeros(k)
    for j in range(m):
        order = np.argsort(F[:, j], kind="stable")
        cd[order[[0, -1]]] = np.inf
        width = F[order[-1], j] - F[order[0], j]
        if width > 0:
            for t in range(1, k - 1):
                cd[order[t]] += (F[order[t + 1], j] - F[order[t - 1], j]) / width
    return cd


def test_crowding_distance_by_hand_and_brute_force():
    F = np.array([[0.0, 4.0], [1.0, 3.0], [3.0, 1.0], [4.0, 0.0]])
    np.testing.assert_array_equal(compiled_swarm.crowding(F), [np.inf, 1.5, 1.5, np.inf])
    F = rng(9).integers(0, 5, (40, 3)).astype(float)
    np.testing.assert_array_equal(compiled_swarm.crowding(F), brute_crowding(F))


@settings(max_examples=60, deadline=None)
@given(merges(), st.integers(1, 10), st.integers(0, 2**16))
def test_crowding_archive_matches_brute_force(data, k, seed):
    F_rep, CV_rep, F_new, CV_new = data
    keep, cd = compiled_swarm.update_crowding_archive(F_rep, CV_rep, F_new, CV_new, k, rng(seed))
    F_all = np.concatenate([F_rep, F_new])
    tie = rng(seed).random(len(F_all))
    alive = list(np.flatnonzero(brute_nondominated(F_all, np.concatenate([CV_rep, CV_new]))))
    while len(alive) > k:  # drop the most crowded (smallest distance, then smallest tie)
        c = brute_crowding(F_all[alive])
        alive.pop(min(range(len(alive)), key=lambda t: (c[t], tie[alive[t]])))
    np.testing.assert_array_equal(keep, alive)
    np.testing.assert_array_equal(cd, brute_crowding(F_all[alive]))


def test_tournament_prefers_the_less_crowded():
    cd = np.array([np.inf, 0.5, 2.0, 0.5])
    a, b = np.array([0, 1, 1, 3, 2]), np.array([1, 2, 3, 1, 0])
    np.testing.assert_array_equal(compiled_swarm.tournament(cd, a, b), [0, 2, 1, 3, 0])


def test_crowding_density_is_opt_in_and_keyword_only():
    import inspect

    param = inspect.signature(MOPSO).parameters["density"]
    assert param.kind is inspect.Parameter.KEYWORD_ONLY and param.default == "grid"
    with pytest.raises(ArgumentError):
        MOPSO(density="epsilon")
    p = get_problem("dtlz2")
    res = minimize(p, MOPSO(pop_size=40, archive_size=30, density="crowding"), ("n_eval", 2000),
                   seed=1)
    assert len(res.F) == 30 and M.nondominated_mask(res.F, np.zeros(30)).all()
    alg = res.algorithm
    np.testing.assert_array_equal(alg.rep_crowding, compiled_swarm.crowding(alg.rep_F))
    again = minimize(p, MOPSO(pop_size=40, archive_size=30, density="crowding"),
                     ("n_eval", 2000), seed=1)
    np.testing.assert_array_equal(res.F, again.F)


# ----------------------------------------------------------------------- the array loop


class Digest(Callback):
    """sha256 of opt's X, F, CV and n_eval after every generation."""

    def __init__(self):
        super().__init__()
        self.h = hashlib.sha256()

    def notify(self, algorithm):
        for key in ("X", "F", "CV"):
            self.h.update(np.ascontiguousarray(algorithm.opt.get(key), dtype=float).tobytes())
        self.h.update(str(int(algorithm.evaluator.n_eval)).encode())


def digest(problem, algorithm, budget, seed) -> str:
    cb = Digest()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = minimize(problem, algorithm, ("n_eval", budget), seed=seed, callback=cb)
    cb.h.update(np.ascontiguousarray(res.X).tobytes())
    cb.h.update(np.ascontiguousarray(res.F).tobytes())
    return cb.h.hexdigest()[:16]


def noisy() -> NoisyStepProblem:
    return NoisyStepProblem(load_arena("map1"), POSE,
                            noise=NoiseParams(clearance_m=0.02, objective_rel=0.05),
                            rng=rng(9))


# Recorded on 2026-12-17 from the code before the array loop (commit fca3a38: a pymoo
# Population per generation, numpy kernels). The box model gives the same bits on every
# CPU (docs/reproducibility.md), and so do ZDT1 (sqrt) and BNH (polynomials); problems
# with sin / cos are compared with pymoo's public evaluator path below instead.
RECORDED = {
    "step_faithful": (lambda: StepProblem(load_arena("map1"), POSE),
                      lambda: MOPSO(pop_size=30), 1500, 4, "889c526fc32d06f7"),
    "step_tuned": (lambda: StepProblem(load_arena("map1"), POSE),
                   lambda: MOPSO(pop_size=30, **TUNED), 1500, 5, "25d2ae57fd311171"),
    "step_dynamic": (lambda: StepProblem(load_arena("map1"), POSE),
                     lambda: MOPSO(pop_size=30, reevaluate=5), 1500, 6, "d56aca6ec6cf7cad"),
    "noisy_dynamic": (noisy, lambda: MOPSO(pop_size=30, reevaluate=5), 1500, 6,
                      "e399797deddf4135"),
    "noisy_faithful": (noisy, lambda: MOPSO(pop_size=30), 1500, 6, "8b39956ab5471b02"),
    "zdt1_faithful": (lambda: get_problem("zdt1"), lambda: MOPSO(pop_size=40, archive_size=30),
                      2000, 1, "9d0839d13607b627"),
    "bnh_dynamic": (lambda: get_problem("bnh"),
                    lambda: MOPSO(pop_size=30, archive_size=20, reevaluate=4), 1500, 8,
                    "1a5758d9f11459e2"),
}


@pytest.mark.parametrize("name", sorted(RECORDED))
def test_fronts_after_every_generation_equal_the_recorded_ones(name):
    problem, algorithm, budget, seed, expected = RECORDED[name]
    assert digest(problem(), algorithm(), budget, seed) == expected


@pytest.mark.parametrize("name, kwargs", [
    ("zdt3", dict(boundary="random", velocity="smpso", w=0.1, mutation="polynomial")),
    ("dtlz2", dict(n_div=7)), ("dtlz2", dict(density="crowding", **TUNED)),
    ("tnk", dict()), ("bnh", dict(reevaluate=4)),
    ("dtlz2", dict(n_div=2**21))])  # 3 * 21 bits: the numpy grid numbers the occupied cells
def test_array_loop_equals_pymoos_population_loop(name, kwargs):
    p = get_problem(name)
    fast = digest(p, MOPSO(pop_size=30, archive_size=20, **kwargs), 1200, 3)
    public = digest(p, MOPSO(pop_size=30, archive_size=20, evaluator=Evaluator(), **kwargs),
                    1200, 3)
    assert fast == public


def test_result_and_lazy_populations_are_pymoos():
    p = StepProblem(load_arena("map1"), POSE)
    res = minimize(p, MOPSO(pop_size=30), ("n_eval", 900), seed=2)
    alg = res.algorithm
    ref = Algorithm.result(alg)  # pymoo's own, reading every Individual
    for key in ("X", "F", "CV", "G", "H"):
        a, b = getattr(res, key), getattr(ref, key)
        assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b), key
    assert alg.opt is alg.opt and list(alg.opt) == list(res.opt)  # built once, then cached
    F, feas = alg.opt.get("F", "feas")
    np.testing.assert_array_equal(alg.feasible_front(), F[feas.ravel()])
    # pop (the first swarm) and off (the last) hold the Individuals that entered opt
    members = {id(ind) for ind in alg.opt}
    assert len(alg.pop) == len(alg.off) == 30
    assert members & {id(ind) for ind in alg.off} or members & {id(ind) for ind in alg.pop}
    np.testing.assert_array_equal(alg.off.get("X"), alg.X)
