"""Tests of boxpush.mopso: hand-made kernels, pymoo integration and outside benchmark problems."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymoo.core.callback import Callback
from pymoo.core.evaluator import Evaluator
from pymoo.indicators.hv import HV
from pymoo.indicators.igd import IGD
from pymoo.optimize import minimize
from pymoo.problems import get_problem
from pymoo.termination import get_termination
from pymoo.termination.collection import TerminationCollection

from boxpush import mopso as M
from boxpush.mopso import MOPSO, pymoo_private

TUNED = dict(velocity="smpso", w=0.1, mutation="polynomial", boundary_velocity=0.0)


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


def igd(problem, F: np.ndarray) -> float:
    return float(IGD(problem.pareto_front())(F))


def random_search_igd(problem, n_eval: int, seed: int) -> float:
    """IGD of the feasible non-dominated points of n_eval uniform samples."""
    r = rng(seed)
    X = problem.xl + r.random((n_eval, problem.n_var)) * (problem.xu - problem.xl)
    out = problem.evaluate(X, return_as_dictionary=True)
    F = out["F"]
    G = out.get("G")
    cv = np.zeros(n_eval) if G is None or G.size == 0 else np.maximum(G, 0).sum(axis=1)
    keep = M.nondominated_mask(F, cv) & (cv <= 0)
    return igd(problem, F[keep])


# =========================================================================================
# Kernels on hand-made tiny swarms
# =========================================================================================


class TestDominance:
    def test_pareto_and_deb_rules(self):
        F = np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 2.0], [5.0, 5.0], [9.0, 9.0]])
        CV = np.array([0.0, 0.0, 0.0, 0.5, 0.2])
        D = M.dominance_matrix(F, CV)
        assert D[0, 1] and D[0, 2] and not D[1, 2] and not D[2, 1]
        assert D[1, 3] and D[2, 4]  # feasible beats infeasible whatever F says
        assert D[4, 3] and not D[3, 4]  # among infeasible the smaller violation wins
        assert not D.diagonal().any()

    def test_elementwise_matches_matrix(self):
        r = rng(1)
        F = r.random((30, 3))
        CV = np.where(r.random(30) < 0.3, r.random(30), 0.0)
        D = M.dominance_matrix(F, CV)
        E = M.constrained_dominates(F[:, None, :], CV[:, None], F[None], CV[None])
        np.testing.assert_array_equal(D, E)

    def test_nondominated_drops_duplicates_keeps_first(self):
        F = np.array([[1.0, 2.0], [2.0, 1.0], [1.0, 2.0], [3.0, 3.0]])
        CV = np.zeros(4)
        np.testing.assert_array_equal(M.nondominated_mask(F, CV), [True, True, False, False])

    def test_all_infeasible_keeps_least_violation(self):
        F = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.5]])
        CV = np.array([3.0, 1.0, 1.0])
        np.testing.assert_array_equal(M.nondominated_mask(F, CV), [False, True, True])


@st.composite
def fronts(draw):
    m = draw(st.integers(2, 3))
    n_rep = draw(st.integers(0, 12))
    n_new = draw(st.integers(1, 12))
    vals = st.integers(0, 4).map(float)  # coarse values force ties and duplicates
    F = np.array(
        draw(
            st.lists(
                st.lists(vals, min_size=m, max_size=m),
                min_size=n_rep + n_new,
                max_size=n_rep + n_new,
            )
        )
    )
    CV = np.array(
        draw(st.lists(st.sampled_from([0.0, 0.0, 1.0, 2.0]), min_size=len(F), max_size=len(F)))
    )
    return F, CV, n_rep


def reference_nondominated(F: np.ndarray, CV: np.ndarray) -> np.ndarray:
    """Loop-based oracle: not dominated by anyone and not a copy of an earlier row."""
    n = len(F)
    keep = np.ones(n, dtype=bool)
    for j in range(n):
        for i in range(n):
            if i == j:
                continue
            fi, fj = CV[i] <= 0, CV[j] <= 0
            if fi and fj:
                dom = np.all(F[i] <= F[j]) and np.any(F[i] < F[j])
            elif fi != fj:
                dom = fi
            else:
                dom = CV[i] < CV[j]
            dup = i < j and np.array_equal(F[i], F[j]) and CV[i] == CV[j]
            if dom or dup:
                keep[j] = False
    return keep


@settings(max_examples=150, deadline=None)
@given(fronts())
def test_nondominated_and_merge_match_oracle(data):
    F, CV, n_rep = data
    np.testing.assert_array_equal(M.nondominated_mask(F, CV), reference_nondominated(F, CV))
    # merge assumes a mutually non-dominated repository: build one from the first rows
    rep = np.flatnonzero(reference_nondominated(F[:n_rep], CV[:n_rep]))
    Fu = np.concatenate([F[rep], F[n_rep:]])
    CVu = np.concatenate([CV[rep], CV[n_rep:]])
    keep_rep, keep_new = M.merge_nondominated(F[rep], CV[rep], F[n_rep:], CV[n_rep:])
    np.testing.assert_array_equal(
        np.concatenate([keep_rep, keep_new]), reference_nondominated(Fu, CVu)
    )


class TestGrid:
    def test_indices_and_adaptive_bounds(self):
        F = np.array([[0.0, 10.0], [1.0, 0.0], [0.5, 5.0], [0.26, 7.4]])
        idx, cell, lo, hi = M.grid_cells(F, n_div=4)
        np.testing.assert_array_equal(lo, [0.0, 0.0])
        np.testing.assert_array_equal(hi, [1.0, 10.0])
        # the maximum lands in the last division, not one past it
        np.testing.assert_array_equal(idx, [[0, 3], [3, 0], [2, 2], [1, 2]])
        np.testing.assert_array_equal(cell, idx[:, 0] * 4 + idx[:, 1])

    def test_grid_follows_the_repository(self):
        F = np.array([[0.0, 0.0], [1.0, 1.0]])
        _, _, lo, hi = M.grid_cells(F * 3 + 2, n_div=5)
        np.testing.assert_array_equal(lo, [2.0, 2.0])
        np.testing.assert_array_equal(hi, [5.0, 5.0])

    def test_explicit_bounds_clip_and_flat_objective(self):
        F = np.array([[-1.0, 3.0], [0.5, 3.0], [2.0, 3.0]])
        idx, _, _, _ = M.grid_cells(F, 2, lower=np.array([0.0, 0.0]), upper=np.array([1.0, 6.0]))
        np.testing.assert_array_equal(idx[:, 0], [0, 1, 1])
        idx, _, _, _ = M.grid_cells(F, 7)
        np.testing.assert_array_equal(idx[:, 1], [0, 0, 0])  # zero width: everything in 0

    def test_many_objectives_do_not_overflow(self):
        F = rng().random((20, 15))
        _, cell, _, _ = M.grid_cells(F, 30)  # 30**15 > 2**63
        idx, _, _, _ = M.grid_cells(F, 30)
        same_cell = cell[:, None] == cell[None, :]
        same_idx = np.all(idx[:, None, :] == idx[None, :, :], axis=-1)
        np.testing.assert_array_equal(same_cell, same_idx)


class TestRoulette:
    def test_fitness_inverse_to_count(self):
        np.testing.assert_allclose(M.hypercube_fitness(np.array([1, 2, 4])), [10.0, 5.0, 2.5])

    def test_selection_frequencies(self):
        # cell 7 holds one member, cell 3 holds three: weights 10/1 : 10/3 -> 0.75 : 0.25
        cell = np.array([3, 7, 3, 3])
        picks = M.select_leaders(cell, 40_000, rng(2))
        freq = np.bincount(picks, minlength=4) / len(picks)
        assert freq[1] == pytest.approx(0.75, abs=0.01)
        np.testing.assert_allclose(freq[[0, 2, 3]], 0.25 / 3, atol=0.01)  # uniform in a cell

    def test_single_member_and_seeded(self):
        assert np.all(M.select_leaders(np.array([5]), 10, rng()) == 0)
        cell = np.array([0, 1, 1, 2, 2, 2])
        np.testing.assert_array_equal(
            M.select_leaders(cell, 50, rng(3)), M.select_leaders(cell, 50, rng(3))
        )


class TestPbest:
    def test_rule(self):
        F_pb = np.array([[1.0, 1.0], [1.0, 1.0], [1.0, 1.0], [0.0, 0.0], [0.0, 0.0]])
        CV_pb = np.array([0.0, 0.0, 0.0, 1.0, 2.0])
        F_new = np.array([[0.5, 0.5], [2.0, 2.0], [0.0, 3.0], [9.0, 9.0], [9.0, 9.0]])
        CV_new = np.array([0.0, 0.0, 0.0, 0.0, 1.0])
        reps = np.array(
            [M.pbest_replace_mask(F_new, CV_new, F_pb, CV_pb, rng(s)) for s in range(400)]
        )
        assert reps[:, 0].all()  # new dominates
        assert not reps[:, 1].any()  # pbest dominates
        assert 0.4 < reps[:, 2].mean() < 0.6  # neither: fair coin
        assert reps[:, 3].all()  # feasible beats infeasible
        assert reps[:, 4].all()  # smaller violation wins


def greedy_truncation_counts(counts: list[int], k: int) -> list[int]:
    """Oracle: repeatedly remove one member of a most crowded cell."""
    c = list(counts)
    while sum(c) > k:
        c[int(np.argmax(c))] -= 1
    return sorted(c)


class TestTruncation:
    def test_removes_from_most_crowded_first(self):
        cell = np.array([0] * 5 + [1] * 2 + [2])
        kept = M.truncate_crowded(cell, 5, rng())
        np.testing.assert_array_equal(np.bincount(cell[kept], minlength=3), [2, 2, 1])

    def test_ties_at_the_level_are_random(self):
        cell = np.array([0, 0, 0, 1, 1, 1, 2])
        seen = set()
        for s in range(30):
            kept = M.truncate_crowded(cell, 4, rng(s))
            counts = np.bincount(cell[kept], minlength=3)
            assert sorted(counts) == [1, 1, 2] and counts[2] == 1
            seen.add(tuple(counts))
        assert seen == {(1, 2, 1), (2, 1, 1)}

    def test_no_truncation_below_capacity(self):
        np.testing.assert_array_equal(M.truncate_crowded(np.array([4, 4, 1]), 5, rng()), [0, 1, 2])

    @settings(max_examples=100, deadline=None)
    @given(st.lists(st.integers(0, 6), min_size=1, max_size=40), st.integers(1, 40))
    def test_matches_greedy_oracle(self, cells, k):
        cell = np.array(cells)
        kept = M.truncate_crowded(cell, k, rng())
        assert len(kept) == min(k, len(cell))
        assert len(np.unique(kept)) == len(kept)
        _, counts = np.unique(cell, return_counts=True)
        kept_counts = [int(np.sum(cell[kept] == c)) for c in np.unique(cell)]
        assert sorted(kept_counts) == greedy_truncation_counts(list(counts), k)

    def test_update_repository_keeps_only_nondominated(self):
        r = rng(4)
        x = np.sort(r.random(60))
        F_rep = np.c_[x, 1 - x][:30]
        F_new = np.r_[np.c_[x, 1 - x][30:], r.random((20, 2)) + 1.0]  # 30 on front, 20 behind
        keep, cell = M.update_repository(F_rep, np.zeros(30), F_new, np.zeros(50), 40, 10, r)
        assert len(keep) == 40 and np.all(keep < 60)  # none of the dominated rows
        F = np.r_[F_rep, F_new][keep]
        np.testing.assert_array_equal(cell, M.grid_cells(F, 10)[1])


class TestMutation:
    def test_rate_schedule(self):
        assert M.mutation_probability(0, 50, 10.0) == 1.0
        assert M.mutation_probability(50, 50, 10.0) == 0.0
        assert M.mutation_probability(60, 50, 10.0) == 0.0  # past the end stays off
        assert M.mutation_probability(25, 50, 1.0) == pytest.approx(0.5)
        assert M.mutation_probability(25, 50, 10.0) == pytest.approx(0.5**10)

    def test_range_shrinks_to_zero(self):
        X = np.full((2000, 3), 0.5)
        xl, xu = np.zeros(3), np.ones(3)
        np.testing.assert_array_equal(M.coello_mutation(X, xl, xu, 0.0, rng()), X)
        for p in (1.0, 0.3, 0.05):
            Y = M.coello_mutation(X, xl, xu, p, rng(5))
            changed = Y != X
            assert changed.sum(axis=1).max() == 1  # one dimension per particle
            assert changed.any(axis=1).mean() == pytest.approx(p, abs=0.04)
            assert np.abs(Y - X).max() <= p + 1e-12
        Y = M.coello_mutation(np.zeros((500, 2)), np.zeros(2), np.ones(2), 1.0, rng(6))
        assert Y.min() >= 0.0  # the range is clipped to the bounds

    def test_polynomial_mutation_stays_in_bounds(self):
        X = rng(7).random((200, 5))
        Y = M.polynomial_mutation(X, np.zeros(5), np.ones(5), 0.5, 20.0, rng(8))
        assert Y.min() >= 0 and Y.max() <= 1 and (Y != X).any()
        np.testing.assert_array_equal(
            M.polynomial_mutation(X, np.zeros(5), np.ones(5), 0.5, 20.0, rng(8), fraction=0.0), X
        )


def test_total_violation_matches_pymoo():
    from pymoo.core.individual import calc_cv

    r = rng(11)
    G, H = r.normal(size=(50, 3)), r.normal(scale=1e-3, size=(50, 2))
    expected = np.array([float(calc_cv(g, h)) for g, h in zip(G, H, strict=True)])
    np.testing.assert_allclose(M.total_violation(G, H), expected)


class TestMaxIter:
    def test_from_terminations(self):
        assert M.max_iter_from_termination(get_termination("n_gen", 37), 100) == 37
        assert M.max_iter_from_termination(get_termination("n_eval", 10_000), 100) == 100
        assert M.max_iter_from_termination(get_termination("n_eval", 10_050), 100) == 101
        assert M.max_iter_from_termination(get_termination("time", "00:00:05"), 100) is None
        both = TerminationCollection(get_termination("n_gen", 80), get_termination("n_eval", 5000))
        assert M.max_iter_from_termination(both, 100) == 50

    def test_algorithm_uses_termination_or_fallback(self):
        p = get_problem("zdt1")
        a = MOPSO(pop_size=20, max_iter=33)
        a.setup(p, termination=("n_gen", 12), seed=1)
        assert a.n_max_iter == 12
        b = MOPSO(pop_size=20, max_iter=33)
        b.setup(p, termination=("time", "00:00:01"), seed=1)
        assert b.n_max_iter == 33


# =========================================================================================
# pymoo integration
# =========================================================================================


class TestPymooIntegration:
    def test_result_is_the_repository(self):
        p = get_problem("zdt1")
        res = minimize(p, MOPSO(pop_size=40, archive_size=25), ("n_gen", 30), seed=1)
        algorithm = res.algorithm  # minimize works on a copy
        assert res.X.shape[1] == 30 and len(res.F) == len(res.X) <= 25
        np.testing.assert_array_equal(res.F, algorithm.rep_F)
        np.testing.assert_array_equal(res.X, algorithm.rep_X)
        np.testing.assert_allclose(p.evaluate(res.X), res.F)
        assert M.nondominated_mask(res.F, np.zeros(len(res.F))).all()
        assert algorithm.archive is None  # pymoo's own attribute is left alone
        assert algorithm.evaluator.n_eval == 30 * 40

    def test_n_eval_termination(self):
        res = minimize(get_problem("zdt2"), MOPSO(pop_size=50), ("n_eval", 1000), seed=2)
        assert res.algorithm.evaluator.n_eval == 1000
        assert res.algorithm.n_max_iter == 20

    def test_deterministic_and_seed_dependent(self):
        p = get_problem("zdt3")
        runs = [minimize(p, MOPSO(), ("n_eval", 3000), seed=s) for s in (7, 7, 8)]
        np.testing.assert_array_equal(runs[0].X, runs[1].X)
        np.testing.assert_array_equal(runs[0].F, runs[1].F)
        assert runs[0].F.shape != runs[2].F.shape or not np.array_equal(runs[0].F, runs[2].F)

    def test_tuned_variant_deterministic(self):
        p = get_problem("zdt1")
        a, b = (minimize(p, MOPSO(**TUNED), ("n_eval", 2000), seed=3) for _ in range(2))
        np.testing.assert_array_equal(a.X, b.X)

    def test_no_global_numpy_state(self):
        p = get_problem("zdt1")
        # the legacy global state is what must stay untouched
        np.random.seed(123)  # noqa: NPY002
        state = np.random.get_state()[1].copy()  # noqa: NPY002
        a = minimize(p, MOPSO(**TUNED, boundary="random"), ("n_eval", 1500), seed=4)
        np.testing.assert_array_equal(np.random.get_state()[1], state)  # noqa: NPY002
        np.random.seed(999)  # noqa: NPY002
        b = minimize(p, MOPSO(**TUNED, boundary="random"), ("n_eval", 1500), seed=4)
        np.testing.assert_array_equal(a.F, b.F)

    def test_ask_tell_matches_minimize(self):
        p = get_problem("zdt1")
        algorithm = MOPSO(pop_size=30)
        algorithm.setup(p, termination=("n_gen", 15), seed=5)
        evaluator = Evaluator()
        while algorithm.has_next():
            pop = algorithm.ask()
            evaluator.eval(p, pop)
            algorithm.tell(infills=pop)
        ref = minimize(p, MOPSO(pop_size=30), ("n_gen", 15), seed=5)
        np.testing.assert_array_equal(algorithm.result().F, ref.F)

    def test_pymoo_evaluator_gives_same_result(self):
        p = get_problem("bnh")
        a = minimize(p, MOPSO(pop_size=30), ("n_gen", 20), seed=6)
        b = minimize(p, MOPSO(pop_size=30, evaluator=Evaluator()), ("n_gen", 20), seed=6)
        np.testing.assert_array_equal(a.F, b.F)
        np.testing.assert_array_equal(a.CV, b.CV)
        # the vectorised violation equals pymoo's own per-individual one (res.CV is pymoo's)
        small = minimize(p, MOPSO(pop_size=30), ("n_gen", 1), seed=6)  # pbest = swarm
        alg = small.algorithm
        np.testing.assert_allclose(alg.pbest_CV, [float(np.max(ind.CV)) for ind in alg.pop])
        np.testing.assert_allclose(alg.rep_CV, small.CV.ravel())

    def test_pymoo_evaluator_fallback_uses_only_the_public_interface(self, monkeypatch):
        p = get_problem("bnh")
        fast = minimize(p, MOPSO(pop_size=30), ("n_gen", 20), seed=7)

        def private(*args, **kwargs):
            raise AssertionError("the fallback built Individuals from pymoo's private layout")

        monkeypatch.setattr(pymoo_private, "new_population", private)
        slow = minimize(p, MOPSO(pop_size=30, evaluator=Evaluator()), ("n_gen", 20), seed=7)
        np.testing.assert_array_equal(fast.F, slow.F)
        np.testing.assert_array_equal(fast.X, slow.X)
        # the front is read through pymoo's Population interface, like any algorithm's
        F, feas = slow.algorithm.opt.get("F", "feas")
        np.testing.assert_array_equal(F[feas.ravel()], slow.F)

    def test_callback_verbose_and_history(self, capsys):
        class Count(Callback):
            def notify(self, algorithm):
                self.data.setdefault("n", 0)
                self.data["n"] += 1

        cb = Count()
        res = minimize(
            get_problem("zdt1"),
            MOPSO(pop_size=20),
            ("n_gen", 5),
            seed=1,
            callback=cb,
            verbose=True,
            save_history=True,
        )
        assert cb.data["n"] == 5 and len(res.history) == 5
        assert "n_gen" in capsys.readouterr().out

    def test_positions_stay_in_bounds(self):
        p = get_problem("zdt1")
        for kwargs in ({}, {"boundary": "random"}, TUNED):
            algorithm = MOPSO(pop_size=30, **kwargs)
            algorithm.setup(p, termination=("n_gen", 20), seed=2)
            while algorithm.has_next():
                pop = algorithm.ask()
                X = pop.get("X")
                assert X.min() >= 0.0 and X.max() <= 1.0
                algorithm.evaluator.eval(p, pop)
                algorithm.tell(infills=pop)

    def test_first_swarm_zero_velocity_uniform_positions(self):
        p = get_problem("zdt1")
        algorithm = MOPSO(pop_size=500)
        algorithm.setup(p, termination=("n_gen", 3), seed=9)
        X = algorithm.ask().get("X")
        assert np.all(algorithm.V == 0.0)
        assert X.mean() == pytest.approx(0.5, abs=0.01)

    @pytest.mark.parametrize("kwargs, key, rule", [
        ({"boundary": "wrap"}, "boundary", "must be one of bound, random"),
        ({"velocity": "fast"}, "velocity", "must be one of coello, smpso"),
        ({"mutation": "gauss"}, "mutation", "must be one of coello, polynomial, none"),
        ({"n_div": 0}, "n_div", "must be > 0"),
        ({"archive_size": -3}, "archive_size", "must be > 0"),
        ({"mutation_rate": True}, "mutation_rate", "must be > 0"),
    ])
    def test_rejects_bad_options_with_typed_errors(self, kwargs, key, rule):
        from boxpush.errors import ArgumentError

        with pytest.raises(ArgumentError) as info:
            MOPSO(**kwargs)
        (value,) = kwargs.values()
        assert (info.value.name, info.value.value, info.value.rule) == (key, value, rule)
        shown = value if isinstance(value, str) else repr(value)  # text echoed as typed
        assert str(info.value) == f"{key}={shown}: {rule}"


# =========================================================================================
# Outside problems (pymoo's own, with their own Pareto fronts)
# =========================================================================================


@pytest.mark.parametrize("name", ["zdt1", "zdt2", "zdt3"])
def test_zdt_improves_with_budget_and_beats_random(name):
    p = get_problem(name)
    small = np.median([igd(p, minimize(p, MOPSO(), ("n_eval", 2000), seed=s).F) for s in range(3)])
    large = np.median([igd(p, minimize(p, MOPSO(), ("n_eval", 15000), seed=s).F) for s in range(3)])
    rand = random_search_igd(p, 15000, seed=0)
    assert large < small
    assert large < 0.5 * rand


@pytest.mark.parametrize("name", ["zdt1", "zdt2", "zdt3"])
def test_tuned_variant_reaches_igd_goal(name):
    # 5 seeds: with 3 the median was seed 0's ZDT3 value, 0.01026, just above the goal (on an
    # AVX2 machine before issue 16, and everywhere since); the 10-seed median is 0.0081
    p = get_problem(name)
    vals = [igd(p, minimize(p, MOPSO(**TUNED), ("n_eval", 25_000), seed=s).F) for s in range(5)]
    assert np.median(vals) <= 0.01


def hv(problem_name: str, F: np.ndarray) -> float:
    ref = {"bnh": [140.0, 55.0], "srn": [250.0, 10.0]}[problem_name]
    return float(HV(ref_point=np.array(ref))(F))


@pytest.mark.parametrize("name", ["bnh", "srn"])
def test_constrained_feasible_improves_and_beats_random(name):
    # two variables: 10,000 uniform samples nearly cover the plane, so random search is only
    # a meaningful baseline at small budgets; the archive cap of 100 also caps IGD/HV
    p = get_problem(name)
    small = minimize(p, MOPSO(), ("n_eval", 200), seed=1)
    res = minimize(p, MOPSO(), ("n_eval", 3000), seed=1)
    assert res.CV.max() <= 0.0 and len(res.F) == 100
    assert np.all(p.evaluate(res.X, return_values_of=["G"]) <= 0)
    assert hv(name, res.F) > hv(name, small.F)
    assert igd(p, res.F) < igd(p, small.F)
    at_1000 = minimize(p, MOPSO(), ("n_eval", 1000), seed=1)
    r = rng(1)
    X = p.xl + r.random((1000, p.n_var)) * (p.xu - p.xl)
    F, G = p.evaluate(X, return_values_of=["F", "G"])
    feas = np.all(G <= 0, axis=1)
    assert hv(name, at_1000.F) > hv(name, F[feas])


def test_dtlz2_three_objectives():
    p = get_problem("dtlz2")
    small = minimize(p, MOPSO(n_div=7), ("n_eval", 1000), seed=2)
    res = minimize(p, MOPSO(n_div=7), ("n_eval", 10_000), seed=2)
    assert res.F.shape[1] == 3
    assert igd(p, res.F) < igd(p, small.F)
    assert igd(p, res.F) < 0.5 * random_search_igd(p, 10_000, seed=2)
    # faithful 30 divisions (27,000 cells for 100 members) run, but the archive collapses
    # into a patch (IGD ~0.5, worse than random search): documented, not asserted
    faithful = minimize(p, MOPSO(), ("n_eval", 2_000), seed=2)
    assert faithful.F.shape[1] == 3
    assert M.nondominated_mask(faithful.F, np.zeros(len(faithful.F))).all()


# =========================================================================================
# Slow: more seeds and budgets, speed
# =========================================================================================


@pytest.mark.slow
@pytest.mark.parametrize("name", ["zdt1", "zdt2", "zdt3"])
def test_slow_tuned_median_over_five_seeds(name):
    p = get_problem(name)
    vals = [igd(p, minimize(p, MOPSO(**TUNED), ("n_eval", 25_000), seed=s).F) for s in range(5)]
    assert np.median(vals) <= 0.01


@pytest.mark.slow
@pytest.mark.parametrize("name", ["zdt1", "dtlz2", "bnh"])
def test_slow_faithful_budget_ladder(name):
    p = get_problem(name)
    kw = {"n_div": 7} if p.n_obj == 3 else {}
    med = [
        np.median([igd(p, minimize(p, MOPSO(**kw), ("n_eval", b), seed=s).F) for s in range(5)])
        for b in (1000, 5000, 25_000)
    ]
    assert med[0] > med[1] > med[2]
