"""MOPSO's own noise handling (``reevaluate``): the "dynamic" MOPSO that averages its repository.

Off by default and then exactly the plain MOPSO; on, its re-evaluations count in the same
budget; on a noisy ZDT1 its reported front is closer to the truth; and the three schemes
(none, resampling the final front, dynamic) compared with each other over ten seeds.
"""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.core.evaluator import Evaluator
from pymoo.core.problem import Problem
from pymoo.indicators.igd_plus import IGDPlus
from pymoo.optimize import minimize
from pymoo.problems import get_problem

from boxpush.errors import ArgumentError
from boxpush.mopso import (
    MOPSO,
    DynamicMOPSO,
    max_evals_from_termination,
    reevaluation_choice,
    running_mean,
    swarm_generations,
)
from boxpush.resampling import resample_front
from experiments import cli
from experiments.report.stats import a12, mann_whitney
from test_noise import NoisyZDT1


class _Recorded(Problem):
    """A noisy constrained toy problem that records every sample it returns, per X."""

    def __init__(self, sigma: float, seed: int) -> None:
        super().__init__(n_var=3, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)
        self.rng = np.random.default_rng(seed)
        self.sigma = sigma
        self.samples: dict[bytes, list[np.ndarray]] = {}
        self.n_evals = 0

    def _evaluate(self, X, out, *args, **kwargs):
        self.n_evals += len(X)
        F = np.column_stack([X[:, 0], 1.0 - np.sqrt(X[:, 0]) + X[:, 1:].sum(axis=1)])
        F = F + self.sigma * self.rng.standard_normal(F.shape)
        G = (0.2 - X[:, 0] + 0.1 * self.rng.standard_normal(len(X)))[:, None]
        out["F"], out["G"] = F, G
        for x, f, g in zip(X, F, G, strict=True):
            self.samples.setdefault(x.tobytes(), []).append(np.concatenate([f, g]))


# ----------------------------------------------------------------------------- kernels


def test_running_mean_is_the_mean_of_all_samples():
    rng = np.random.default_rng(0)
    S = rng.standard_normal((7, 4, 2))  # 7 samples of 4 members, 2 values
    mean, count = S[0].copy(), np.ones(4)
    for s in S[1:]:
        mean = running_mean(mean, count, s)
        count += 1
    np.testing.assert_allclose(mean, S.mean(axis=0), rtol=1e-12, atol=1e-12)


def test_reevaluation_choice_takes_the_fewest_sampled_first():
    rng = np.random.default_rng(1)
    samples = np.array([3, 1, 2, 1, 5, 1])
    pick = reevaluation_choice(samples, 4, rng)
    assert len(set(pick.tolist())) == 4
    assert set(pick[:3].tolist()) == {1, 3, 5} and pick[3] == 2
    assert len(reevaluation_choice(samples, 10, rng)) == 6
    assert len(reevaluation_choice(samples, 0, rng)) == 0


def test_swarm_generations_and_budget_from_the_termination():
    # 1000 evaluations, 50 particles, 10 re-evaluations: 50 + 15 * 60 = 950, then one more
    # move (50) and nothing left
    assert swarm_generations(1000, 50, 10) == 17
    assert swarm_generations(1000, 50, 0) == 20
    from pymoo.termination import get_termination

    assert max_evals_from_termination(get_termination("n_eval", 777)) == 777
    assert max_evals_from_termination(get_termination("n_gen", 5)) is None


# ----------------------------------------------------------------------------- off / budget


@pytest.mark.parametrize("problem", ["zdt1", "recorded"])
def test_off_is_exactly_the_plain_mopso(problem):
    def run(**kw):
        p = get_problem("zdt1") if problem == "zdt1" else _Recorded(0.1, 0)
        return minimize(p, MOPSO(pop_size=30, **kw), ("n_eval", 1500), seed=4)

    plain, off = run(), run(reevaluate=0)
    assert np.array_equal(plain.F, off.F) and np.array_equal(plain.X, off.X)
    # reevaluate=0 builds the plain class: the dynamic state is never built
    assert type(off.algorithm) is type(plain.algorithm) is MOPSO
    assert not hasattr(off.algorithm, "rep_samples")
    on = run(reevaluate=5)
    assert isinstance(on.algorithm, DynamicMOPSO)  # what the configs' _target_ MOPSO builds
    assert not np.array_equal(plain.X, on.X)  # and the option does change the run


@pytest.mark.parametrize("budget, pop, k", [(1000, 50, 10), (1000, 50, 50), (1234, 40, 7),
                                            (600, 100, 30), (500, 20, 1)])
@pytest.mark.parametrize("fast", [True, False])
def test_reevaluations_count_in_the_budget_and_never_exceed_it(budget, pop, k, fast):
    p = _Recorded(0.1, 3)
    kw = {} if fast else {"evaluator": Evaluator()}
    res = minimize(p, MOPSO(pop_size=pop, reevaluate=k, **kw), ("n_eval", budget), seed=2)
    assert res.algorithm.evaluator.n_eval == p.n_evals == budget  # spent exactly, not more
    assert max(ind.data.get("samples", 1) for ind in res.opt) > 1


def test_without_an_evaluation_budget_each_generation_re_evaluates_up_to_the_cap():
    p = _Recorded(0.1, 5)
    res = minimize(p, MOPSO(pop_size=20, reevaluate=4), ("n_gen", 10), seed=1)
    assert res.algorithm.n_iter - 1 == 10
    assert 20 + 9 * 20 < p.n_evals <= 20 + 9 * 24


def test_fast_and_public_evaluators_give_the_same_dynamic_run():
    runs = [minimize(_Recorded(0.1, 2), MOPSO(pop_size=30, reevaluate=6, **kw),
                     ("n_eval", 1500), seed=8) for kw in ({}, {"evaluator": Evaluator()})]
    assert np.array_equal(runs[0].F, runs[1].F) and np.array_equal(runs[0].X, runs[1].X)


def test_reported_values_are_the_means_of_all_samples_of_objectives_and_constraints():
    p = _Recorded(0.2, 7)
    res = minimize(p, MOPSO(pop_size=30, reevaluate=10), ("n_eval", 3000), seed=3)
    averaged = 0
    for ind in res.opt:
        rows = np.array(p.samples[ind.X.tobytes()])
        assert len(rows) == ind.data.get("samples", 1)
        np.testing.assert_allclose(ind.F, rows[:, :2].mean(axis=0), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(ind.G, rows[:, 2:].mean(axis=0), rtol=1e-9, atol=1e-12)
        assert ind.CV[0] == pytest.approx(max(0.0, ind.G[0]))
        averaged += len(rows) > 1
    assert averaged >= len(res.opt) // 2
    # the repository is non-dominated (Deb's rules) on the means
    from boxpush.mopso import nondominated_mask

    assert nondominated_mask(res.F, res.CV[:, 0]).all()


@pytest.mark.parametrize("value, rule", [
    (-1, "must be an integer in [0, archive_size=100]"),
    (101, "must be an integer in [0, archive_size=100]"),
    (2.5, "must be an integer in [0, archive_size=100]"),
    (True, "must be an integer in [0, archive_size=100]"),
])
def test_bad_reevaluate_is_a_typed_error(value, rule):
    with pytest.raises(ArgumentError) as info:
        MOPSO(reevaluate=value)
    assert (info.value.name, info.value.value, info.value.rule) == ("reevaluate", value, rule)


def test_mopso_builds_the_dynamic_subclass_for_a_positive_reevaluate_only():
    import inspect

    assert type(MOPSO(30, 30, 10, 0.4, 0.5, "bound", -1.0, 100, 10.0, "coello", None,
                      "coello", None, 20.0, None, 0.15, 4)) is DynamicMOPSO  # positional too
    assert type(MOPSO(reevaluate=0)) is MOPSO
    # the class's signature is its constructor's (experiments.config.algorithms checks keys by it)
    assert inspect.signature(MOPSO) == inspect.signature(DynamicMOPSO)
    assert "reevaluate" in inspect.signature(MOPSO).parameters
    with pytest.raises(ArgumentError, match=r"reevaluate=0: must be an integer in \[1, "):
        DynamicMOPSO(reevaluate=0)


@pytest.mark.parametrize("value, line", [
    ("-1", "error: algorithm.reevaluate=-1: must be an integer in [0, archive_size=100]"),
    ("101", "error: algorithm.reevaluate=101: must be an integer in [0, archive_size=100]"),
    ("1.5", "error: algorithm.reevaluate=1.5: must be an integer"),
    ("many", "error: algorithm.reevaluate=many: must be an integer"),
])
def test_bad_reevaluate_on_the_command_line_is_one_line_exit_2(value, line, tmp_path, capsys):
    out = tmp_path / "out"
    code = cli.main(["run", "algorithm=mopso_dynamic", f"algorithm.reevaluate={value}",
                     f"hydra.run.dir={out}"])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith(line), err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


def test_the_config_composes_and_runs_inside_the_planner_within_the_budget():
    from experiments.config.algorithms import algorithm_config, algorithm_factory, algorithm_label

    node = algorithm_config("mopso_dynamic")
    assert node["reevaluate"] == 20 and algorithm_label(node) == "MOPSO (dynamic)"
    assert algorithm_config("mopso")["reevaluate"] == 0  # the paper's MOPSO stays plain
    node.update(pop_size=20)
    from boxpush import PlanSettings, load_arena, plan
    from boxpush.noise import NoiseParams

    traj = plan(load_arena("map1"), algorithm_factory(node), 0,
                PlanSettings(evaluations=400, max_steps=3),
                noise=NoiseParams(objective_rel=0.1, clearance_m=0.02))
    assert traj.steps and all(s.evaluations == 400 for s in traj.steps)


# ----------------------------------------------------------------------------- noisy ZDT1

BUDGET, POP, SIGMA, K, RESERVE = 6000, 50, 0.2, 10, 2000


def _scheme(scheme: str, seed: int) -> tuple[float, float, int, int]:
    """(perceived-vs-true gap, IGD+ of the true values, evaluations, front size) of a run."""
    problem, truth = NoisyZDT1.make(SIGMA, seed)
    run_budget = BUDGET - (RESERVE if scheme == "resample" else 0)
    alg = MOPSO(pop_size=POP, reevaluate=K if scheme == "dynamic" else 0)
    res = minimize(problem, alg, ("n_eval", run_budget), seed=seed)
    X, F = res.X, res.F
    if scheme == "resample":
        F = resample_front(problem, X, F, RESERVE).F
    T = truth.evaluate(X)
    return (float(np.mean(np.abs(F - T))), float(IGDPlus(truth.pareto_front(200))(T)),
            problem.n_evals, len(X))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_dynamic_mopso_reports_a_front_closer_to_its_true_values(seed):
    none, dyn = _scheme("none", seed), _scheme("dynamic", seed)
    assert none[2] == dyn[2] == BUDGET  # the same budget, spent in full
    assert dyn[0] < 0.5 * none[0], (dyn, none)


def test_noise_handling_schemes_compared_on_noisy_zdt1():
    """None vs resampling the final front vs dynamic MOPSO, ten seeds, the same budget.

    Asserted: both schemes shrink the perceived-vs-true gap against no handling (large
    effect, significant). The true quality (IGD+ of the true values of the reported front)
    is only printed: over ten seeds neither scheme differs significantly from none.
    """
    seeds = range(10)
    got = {s: [_scheme(s, seed) for seed in seeds] for s in ("none", "resample", "dynamic")}
    assert all(r[2] <= BUDGET for runs in got.values() for r in runs)
    gap = {s: [r[0] for r in runs] for s, runs in got.items()}
    igd = {s: [r[1] for r in runs] for s, runs in got.items()}
    for s in got:
        print(f"{s}: gap median {np.median(gap[s]):.4f}, IGD+ median {np.median(igd[s]):.4f}, "
              f"front size median {np.median([r[3] for r in got[s]])}")
    for a, b in (("dynamic", "none"), ("resample", "none"), ("dynamic", "resample")):
        for name, m in (("gap", gap), ("IGD+", igd)):
            print(f"{a} vs {b} {name}: A12 {a12(m[a], m[b]):.2f}, "
                  f"p {mann_whitney(m[a], m[b])[1]:.2g}")
    for s in ("dynamic", "resample"):
        assert a12(gap[s], gap["none"]) <= 0.1  # P(scheme's gap > none's gap)
        assert mann_whitney(gap[s], gap["none"])[1] < 0.01


def test_resampling_weights_values_that_are_already_means():
    class Constant(Problem):
        def __init__(self):
            super().__init__(n_var=1, n_obj=2, xl=0.0, xu=1.0)

        def _evaluate(self, X, out, *args, **kwargs):
            out["F"] = np.zeros((len(X), 2))

    F = np.array([[4.0, 8.0], [2.0, 2.0]])
    rs = resample_front(Constant(), np.zeros((2, 1)), F, reserve=2, samples=np.array([3, 1]))
    # member 0: 3 samples averaging (4, 8) plus one zero; member 1: one sample plus one zero
    np.testing.assert_allclose(rs.F, [[3.0, 6.0], [1.0, 1.0]])
    plain = resample_front(Constant(), np.zeros((2, 1)), F, reserve=2)
    np.testing.assert_allclose(plain.F, F / 2)


def test_dynamic_mopso_with_resampling_inside_the_planner_stays_in_the_budget():
    from boxpush import PlanSettings, load_arena, plan
    from boxpush.noise import NoiseParams

    traj = plan(load_arena("map1"), MOPSO(pop_size=20, reevaluate=5), 1,
                PlanSettings(evaluations=400, max_steps=3, resample_evaluations=100),
                noise=NoiseParams(objective_rel=0.1))
    assert traj.steps
    for s in traj.steps:
        assert s.evaluations <= 400 and s.noisy.resampled > 0
