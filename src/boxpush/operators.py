"""pymoo's SBX, polynomial mutation and survivals, made to give the same bits on every CPU.

pymoo 0.6's ``cross_sbx`` and ``mut_pm`` call ``np.power``, which numpy computes with Intel's
SVML on AVX-512 machines and with libm elsewhere: the spread factors then differ in the
last bit, and so do NSGA-II's and SMS-EMOA's offspring and fronts. These are the same
functions (pymoo 0.6.2, Apache-2.0, same random draws in the same order) with
``boxpush.portable_math.power`` in place of ``np.power``; everything else is pymoo's.
The classes are drop-in subclasses of pymoo's ``SBX`` and ``PM``, so every option stays.
The survivals below (NSGA-II's and SMS-EMOA's) break ties by a stable sort (see there).
"""

from __future__ import annotations

import numpy as np
from pymoo.algorithms.moo.sms import LeastHypervolumeContributionSurvival as PymooLHCSurvival
from pymoo.core.population import Population
from pymoo.core.variable import get
from pymoo.operators.crossover.binx import mut_binomial
from pymoo.operators.crossover.sbx import SBX as PymooSBX
from pymoo.operators.mutation.pm import PM as PymooPM
from pymoo.operators.repair.bounds_repair import repair_clamp
from pymoo.operators.repair.to_bound import set_to_bounds_if_outside
from pymoo.operators.survival.rank_and_crowding import RankAndCrowding as PymooRankAndCrowding
from pymoo.util import default_random_state

from .portable_math import power


def cross_sbx(X: np.ndarray, xl: np.ndarray, xu: np.ndarray, eta: np.ndarray,
              prob_var: np.ndarray, prob_bin: np.ndarray, random_state: np.random.Generator,
              eps: float = 1.0e-14) -> np.ndarray:
    """pymoo's cross_sbx: parents X (2, n_matings, n_var) -> offspring of the same shape."""
    n_parents, n_matings, n_var = X.shape
    cross = random_state.random((n_matings, n_var)) < prob_var
    too_close = np.abs(X[0] - X[1]) <= eps
    cross[too_close] = False
    cross[:, xl == xu] = False
    p1 = X[0][cross]
    p2 = X[1][cross]
    sm = p1 < p2
    y1 = np.where(sm, p1, p2)
    y2 = np.where(sm, p2, p1)
    _xl = np.repeat(xl[None, :], n_matings, axis=0)[cross]
    _xu = np.repeat(xu[None, :], n_matings, axis=0)[cross]
    eta = eta.repeat(n_var, axis=1)[cross]
    prob_bin = prob_bin.repeat(n_var, axis=1)[cross]
    rand = random_state.random(len(eta))

    def calc_betaq(beta: np.ndarray) -> np.ndarray:
        alpha = 2.0 - power(beta, -(eta + 1.0))
        mask, mask_not = (rand <= (1.0 / alpha)), (rand > (1.0 / alpha))
        betaq = np.zeros(mask.shape)
        betaq[mask] = power((rand * alpha), (1.0 / (eta + 1.0)))[mask]
        betaq[mask_not] = power((1.0 / (2.0 - rand * alpha)), (1.0 / (eta + 1.0)))[mask_not]
        return betaq

    delta = y2 - y1
    beta = 1.0 + (2.0 * (y1 - _xl) / delta)
    betaq = calc_betaq(beta)
    c1 = 0.5 * ((y1 + y2) - betaq * delta)
    beta = 1.0 + (2.0 * (_xu - y2) / delta)
    betaq = calc_betaq(beta)
    c2 = 0.5 * ((y1 + y2) + betaq * delta)
    child1 = np.where(sm, c1, c2)
    child2 = np.where(sm, c2, c1)
    b = np.bitwise_xor(random_state.random(len(prob_bin)) < prob_bin, X[0, cross] > X[1, cross])
    child1, child2 = np.where(b, (child2, child1), (child1, child2))
    Q = np.copy(X)
    Q[0, cross] = child1
    Q[1, cross] = child2
    Q[0] = repair_clamp(Q[0], xl, xu)
    Q[1] = repair_clamp(Q[1], xl, xu)
    return Q


def mut_pm(X: np.ndarray, xl: np.ndarray, xu: np.ndarray, eta: np.ndarray, prob: np.ndarray,
           at_least_once: bool, random_state: np.random.Generator) -> np.ndarray:
    """pymoo's mut_pm: a population X (n, n_var) -> the mutated population."""
    n, n_var = X.shape
    assert len(eta) == n
    assert len(prob) == n
    Xp = np.full(X.shape, np.inf)
    mut = mut_binomial(n, n_var, prob, at_least_once=at_least_once, random_state=random_state)
    mut[:, xl == xu] = False
    Xp[:, :] = X
    _xl = np.repeat(xl[None, :], X.shape[0], axis=0)[mut]
    _xu = np.repeat(xu[None, :], X.shape[0], axis=0)[mut]
    X = X[mut]
    eta = np.tile(eta[:, None], (1, n_var))[mut]
    delta1 = (X - _xl) / (_xu - _xl)
    delta2 = (_xu - X) / (_xu - _xl)
    mut_pow = 1.0 / (eta + 1.0)
    rand = random_state.random(X.shape)
    mask = rand <= 0.5
    mask_not = np.logical_not(mask)
    deltaq = np.zeros(X.shape)
    with np.errstate(invalid="ignore"):
        xy = 1.0 - delta1
        val = 2.0 * rand + (1.0 - 2.0 * rand) * (power(xy, (eta + 1.0)))
        d = power(val, mut_pow) - 1.0
        deltaq[mask] = d[mask]
        xy = 1.0 - delta2
        val = 2.0 * (1.0 - rand) + 2.0 * (rand - 0.5) * (power(xy, (eta + 1.0)))
        d = 1.0 - (power(val, mut_pow))
        deltaq[mask_not] = d[mask_not]
    _Y = X + deltaq * (_xu - _xl)
    _Y[_Y < _xl] = _xl[_Y < _xl]
    _Y[_Y > _xu] = _xu[_Y > _xu]
    Xp[mut] = _Y
    return set_to_bounds_if_outside(Xp, xl, xu)


class SBX(PymooSBX):
    """pymoo's SBX (simulated binary crossover) with the portable power."""

    def _do(self, problem, X, *args, random_state=None, **kwargs):
        _, n_matings, _ = X.shape
        eta, prob_var, prob_exch, prob_bin = get(
            self.eta, self.prob_var, self.prob_exch, self.prob_bin, size=(n_matings, 1))
        rand = random_state.random((len(prob_bin), 1))
        prob_bin[rand > prob_exch] = 0.0
        Q = cross_sbx(X.astype(float), problem.xl, problem.xu, eta, prob_var, prob_bin,
                      random_state=random_state)
        if self.n_offsprings == 1:
            rand = random_state.random(size=n_matings) < 0.5
            Q[0, rand] = Q[1, rand]
            Q = Q[[0]]
        return Q


class PM(PymooPM):
    """pymoo's PM (polynomial mutation) with the portable power."""

    def _do(self, problem, X, params=None, *args, random_state=None, **kwargs):
        X = X.astype(float)
        eta = get(self.eta, size=len(X))
        prob_var = self.get_prob_var(problem, size=len(X))
        return mut_pm(X, problem.xl, problem.xu, eta, prob_var,
                      at_least_once=self.at_least_once, random_state=random_state)


# --- survival: ties broken the same way on every CPU ------------------------------------------
# numpy's default argsort (quicksort) runs Intel's x86-simd-sort on AVX2 and AVX-512 machines
# and introsort elsewhere: equal keys come out in a different order on each. pymoo sorts
# the infeasible by constraint violation (Survival.do) and the last front by crowding
# distance (RankAndCrowding, after a random permutation) that way, and both have ties (equal
# violations; the infinite crowding of a front's extremes). These sort stably instead, after
# the same random draws, so a tie goes the same way everywhere.


def split_by_feasibility(pop) -> tuple[np.ndarray, np.ndarray]:
    """pymoo's split_by_feasibility (feasible indices, infeasible ones by violation), stable."""
    CV, b = pop.get("CV", "FEAS")
    feasible = np.where(b)[0]
    infeasible = np.where(~b)[0]
    return feasible, infeasible[np.argsort(CV[infeasible, 0], kind="stable")]


def randomized_argsort(A: np.ndarray, random_state: np.random.Generator,
                       order: str = "ascending") -> np.ndarray:
    """pymoo's randomized_argsort(method="numpy"): ties in random order, then sorted stably."""
    P = random_state.permutation(len(A))
    idx = P[np.argsort(A[P], kind="stable")]
    return idx if order == "ascending" else np.flip(idx, axis=0)


class StableSurvival:
    """Mixin for a pymoo Survival: its ``do`` (pymoo 0.6.2's) with a stable feasibility split."""

    @default_random_state
    def do(self, problem, pop, *args, n_survive=None, random_state=None, return_indices=False,
           **kwargs):
        if len(pop) == 0:
            return pop
        n_survive = min(len(pop) if n_survive is None else n_survive, len(pop))
        if self.filter_infeasible and problem.has_constraints():
            feas, infeas = split_by_feasibility(pop)
            if len(feas) == 0:
                survivors = Population()
            else:
                survivors = self._do(problem, pop[feas], *args,
                                     n_survive=min(len(feas), n_survive),
                                     random_state=random_state, **kwargs)
            n_remaining = n_survive - len(survivors)
            if n_remaining > 0:
                survivors = Population.merge(survivors, pop[infeas[:n_remaining]])
        else:
            survivors = self._do(problem, pop, *args, n_survive=n_survive,
                                 random_state=random_state, **kwargs)
        if return_indices:
            index = {ind: k for k, ind in enumerate(pop)}
            return [index[s] for s in survivors]
        return survivors


class RankAndCrowding(StableSurvival, PymooRankAndCrowding):
    """NSGA-II's survival (pymoo's RankAndCrowding) with ties sorted stably."""

    def _do(self, problem, pop, *args, random_state=None, n_survive=None, **kwargs):
        F = pop.get("F").astype(float, copy=False)
        survivors: list[int] = []
        fronts = self.nds.do(F, n_stop_if_ranked=n_survive)
        for k, front in enumerate(fronts):
            idx = np.arange(len(front))
            if len(survivors) + len(idx) > n_survive:
                n_remove = len(survivors) + len(front) - n_survive
                crowding_of_front = self.crowding_func.do(F[front, :], n_remove=n_remove)
                idx = randomized_argsort(crowding_of_front, random_state, order="descending")
                idx = idx[:-n_remove]
            else:
                crowding_of_front = self.crowding_func.do(F[front, :], n_remove=0)
            for j, i in enumerate(front):
                pop[i].set("rank", k)
                pop[i].set("crowding", crowding_of_front[j])
            survivors.extend(front[idx])
        return pop[survivors]


class LeastHypervolumeContributionSurvival(StableSurvival, PymooLHCSurvival):
    """SMS-EMOA's survival (pymoo's) with the stable feasibility split."""
