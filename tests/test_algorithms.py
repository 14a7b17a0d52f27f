"""Algorithms from their config: one YAML per algorithm, typed errors, experiment overlays."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from omegaconf import OmegaConf

from boxpush import PlanSettings, load_arena, plan
from boxpush.errors import InputError
from conftest import compose_config
from experiments.config.algorithms import algorithm_factory, algorithm_label, build_algorithm
from experiments.config.schema import CONF_DIR
from experiments.launch import prevalidate as pv
from experiments.run.app import plain_config, validate


@pytest.fixture()
def conf_copy(tmp_path):
    """A copy of conf/ that a test may add files to."""
    dst = tmp_path / "conf"
    shutil.copytree(CONF_DIR, dst)
    return dst


def _compose(conf_dir, *overrides):
    return compose_config(*overrides, conf_dir=conf_dir)


def test_a_new_pymoo_algorithm_is_one_yaml_file(conf_copy):
    # no schema, no code: _target_, name, label, pop_size and an option of the class
    (conf_copy / "algorithm" / "spea2.yaml").write_text(
        "_target_: pymoo.algorithms.moo.spea2.SPEA2\nname: spea2\nlabel: SPEA2\n"
        "pop_size: 20\nn_offsprings: 10\n")
    cfg = _compose(conf_copy, "algorithm=spea2", "budget.evaluations=100",
                   "planner.max_steps=2")
    checked = validate(plain_config(cfg), dict(cfg.hydra.runtime.choices))
    alg = checked.algorithm()
    from pymoo.algorithms.moo.spea2 import SPEA2

    assert type(alg) is SPEA2 and alg.pop_size == 20 and alg.n_offsprings == 10
    assert checked.algorithm() is not alg  # a fresh one per step
    traj = plan(checked.arena, checked.algorithm, 0, PlanSettings(evaluations=100, max_steps=2),
                keep_history=True)
    assert len(traj.steps) == 2 and all(len(s.front_F) for s in traj.steps)
    assert all(s.evaluations >= 100 for s in traj.steps)
    assert traj.steps[0].history and traj.steps[0].history[-1][0] == traj.steps[0].evaluations
    assert algorithm_label(OmegaConf.to_container(cfg.algorithm)) == "SPEA2"


def test_an_unknown_option_of_a_schema_less_yaml_is_a_typed_error(conf_copy):
    (conf_copy / "algorithm" / "spea2.yaml").write_text(
        "_target_: pymoo.algorithms.moo.spea2.SPEA2\nname: spea2\nlabel: SPEA2\n"
        "pop_size: 20\nn_ofsprings: 10\n")
    node = OmegaConf.to_container(_compose(conf_copy, "algorithm=spea2").algorithm)
    with pytest.raises(InputError) as info:
        build_algorithm(node)
    assert (info.value.key, info.value.value) == ("algorithm.n_ofsprings", 10)
    assert "not an option of pymoo.algorithms.moo.spea2.SPEA2" in info.value.rule


@pytest.mark.parametrize("node, key", [
    ({"name": "x", "pop_size": 10}, "algorithm._target_"),
    ({"_target_": "pymoo.algorithms.moo.nope.NOPE", "name": "x", "pop_size": 10},
     "algorithm._target_"),
    ({"_target_": "numpy.ndarray", "name": "x", "pop_size": 10}, "algorithm._target_"),
    ({"_target_": "boxpush.mopso.MOPSO", "name": "x", "pop_size": 0}, "algorithm.pop_size"),
    ({"_target_": "boxpush.mopso.MOPSO", "name": "x", "pop_size": 10, "w": 0.4,
      "velocity": "warp"}, "algorithm.velocity"),
])
def test_bad_algorithm_nodes_raise_input_error(node, key):
    with pytest.raises(InputError) as info:
        algorithm_factory(node)
    assert info.value.key == key and "\n" not in str(info.value)


def test_mopsos_errors_are_given_under_the_config_keys():
    # MOPSO names its parameters (boxpush's terms); the pipeline says algorithm.<parameter>
    node = {"_target_": "boxpush.mopso.MOPSO", "name": "x", "pop_size": 10}
    with pytest.raises(InputError) as info:
        algorithm_factory({**node, "reevaluate": 11, "archive_size": 10})
    assert str(info.value) == "algorithm.reevaluate=11: must be an integer in [0, archive_size=10]"
    with pytest.raises(InputError) as info:
        algorithm_factory({**node, "foo": 1})  # the class by its public name, as configs give it
    assert str(info.value) == "algorithm.foo=1: not an option of boxpush.mopso.MOPSO (algorithm=x)"


def test_factory_builds_fresh_operators_every_call():
    node = OmegaConf.to_container(_compose(CONF_DIR, "algorithm=nsga2").algorithm)
    make = algorithm_factory(node)
    a, b = make(), make()
    assert a is not b and a.mating.crossover is not b.mating.crossover
    assert float(a.mating.crossover.eta.value) == 15.0 and a.mating.crossover.prob.value == 0.9
    assert float(a.mating.mutation.eta.value) == 20.0


def test_nsga2_config_builds_what_the_paper_runs_used():
    # NSGA2(pop_size, SBX(eta=15, prob=0.9), PM(eta=20)) with the operators and survival that
    # give the same bits on every CPU (boxpush.operators)
    from pymoo.algorithms.moo.nsga2 import NSGA2

    from boxpush.operators import PM, SBX, RankAndCrowding

    arena = load_arena("map1")
    node = OmegaConf.to_container(_compose(CONF_DIR, "algorithm=nsga2").algorithm)
    new = plan(arena, algorithm_factory(node), 3, PlanSettings(evaluations=500, max_steps=2),
               keep_history=False)
    old = plan(arena, lambda: NSGA2(pop_size=100, crossover=SBX(eta=15.0, prob=0.9),
                                    mutation=PM(eta=20.0), survival=RankAndCrowding()), 3,
               PlanSettings(evaluations=500, max_steps=2), keep_history=False)
    for s, t in zip(new.steps, old.steps, strict=True):
        np.testing.assert_array_equal(s.front_F, t.front_F)


def test_portable_operators_are_pymoos_up_to_the_last_bits():
    # boxpush.operators are pymoo's SBX, PM and survivals with a portable power and stable tie
    # breaking: the same random draws, so the offspring agree with pymoo's to ~1e-12
    from pymoo.core.problem import Problem
    from pymoo.operators.crossover.sbx import SBX as PymooSBX
    from pymoo.operators.mutation.pm import PM as PymooPM

    from boxpush.operators import PM, SBX

    problem = Problem(n_var=5, xl=np.zeros(5), xu=np.full(5, 3.0))
    X = np.random.default_rng(1).uniform(0, 3, (2, 50, 5))
    a = SBX(eta=15.0, prob=1.0)._do(problem, X, random_state=np.random.default_rng(7))
    b = PymooSBX(eta=15.0, prob=1.0)._do(problem, X, random_state=np.random.default_rng(7))
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    assert not np.array_equal(a, X)  # it did cross
    Y = X[0]
    a = PM(eta=20.0, prob=1.0)._do(problem, Y, random_state=np.random.default_rng(8))
    b = PymooPM(eta=20.0, prob=1.0)._do(problem, Y, random_state=np.random.default_rng(8))
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    assert not np.array_equal(a, Y)


def test_stable_survival_breaks_ties_the_same_way_as_a_stable_sort():
    from pymoo.core.population import Population
    from pymoo.core.problem import Problem

    from boxpush.operators import RankAndCrowding, randomized_argsort

    # many equal keys: a stable sort after the permutation, whatever numpy's quicksort does
    keys = np.array([1.0, 0.0, 1.0, 1.0, 0.0, np.inf, np.inf, 2.0] * 8)
    idx = randomized_argsort(keys, np.random.default_rng(5))
    perm = np.random.default_rng(5).permutation(len(keys))
    stable = perm[[int(i) for i in sorted(range(len(keys)), key=lambda i: keys[perm][i])]]
    np.testing.assert_array_equal(idx, stable)
    # the survival keeps n_survive members, infeasible ones by violation, ties stably
    problem = Problem(n_var=1, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)
    F = np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5], [0.2, 0.9], [0.3, 0.3], [0.4, 0.6]])
    G = np.array([[-1.0], [-1.0], [0.5], [0.5], [0.5], [-1.0]])
    pop = Population.new(X=np.zeros((6, 1)), F=F, G=G)
    pop.apply(lambda ind: ind.evaluated.update({"F", "G", "CV"}))
    from pymoo.core.individual import calc_cv
    pop.set("CV", calc_cv(G=G)[:, None])
    kept = RankAndCrowding().do(problem, pop, n_survive=4, random_state=np.random.default_rng(0))
    rows = {tuple(ind.F) for ind in kept}
    assert {(0.0, 1.0), (1.0, 0.0), (0.4, 0.6)} <= rows and (0.5, 0.5) in rows  # first tied


# ----------------------------------------------------------------------------- overlays


def test_paper_overlay_is_the_default_sweep():
    base, paper = _compose(CONF_DIR), _compose(CONF_DIR, "+experiment=paper")
    assert plain_config(base) == plain_config(paper)
    assert dict(paper.hydra.sweeper.params) == dict(base.hydra.sweeper.params) == {
        "arena": "map1,map2", "algorithm": "mopso,nsga2"}
    assert pv.sweep_jobs(["seed=range(0,10)"], dict(paper.hydra.sweeper.params)) == \
        pv.sweep_jobs(["seed=range(0,10)"], dict(base.hydra.sweeper.params))


def test_extended_overlay_sweeps_every_arena_algorithm_budget_and_distance():
    ext = _compose(CONF_DIR, "+experiment=extended")
    params = {k: v.split(",") for k, v in ext.hydra.sweeper.params.items()}
    assert params["arena"] == ["map1", "map2", "passage", "utrap", "slalom", "large"]
    assert params["algorithm"] == ["mopso", "mopso_tuned", "nsga2", "smsemoa"]
    assert len(params["budget.evaluations"]) >= 3
    assert params["planner.distance"] == ["euclidean", "geodesic", "lattice"]
    for name in params["algorithm"]:
        assert (CONF_DIR / "algorithm" / f"{name}.yaml").is_file()
    # the overlay only sweeps, and lets the large arena's runs (about 34 steps) finish
    ext_cfg, base_cfg = plain_config(ext), plain_config(_compose(CONF_DIR))
    assert ext_cfg["planner"].pop("max_steps") == 80
    base_cfg["planner"].pop("max_steps")
    assert ext_cfg == base_cfg


def test_decision_overlay_sweeps_both_rules_over_four_optimisers():
    launch = pv.prevalidate(["+experiment=decision", "seed=range(0,2)"], True)
    names = sorted(n for n, _ in launch.jobs)
    assert len(names) == 2 * 4 * 2 * 2
    assert "map1_mopso_tuned_seed1_decision=fixed" in names
    assert "map2_smsemoa_seed0_decision=front" in names
    cfg = _compose(CONF_DIR, "+experiment=decision")
    assert cfg.report.confirmatory is None  # no claim of the paper is about the fixed rule
    paper = plain_config(_compose(CONF_DIR))
    assert {k: v for k, v in plain_config(cfg).items() if k != "report"} == {
        k: v for k, v in paper.items() if k != "report"}


def test_paper_overlay_passes_the_cli_validation():
    launch = pv.prevalidate(["+experiment=paper", "seed=range(0,10)"], True)
    # the paper's overlay keeps the reference's run names
    assert sorted(n for n, _ in launch.jobs) == sorted(
        f"{a}_{g}_seed{s}" for a in ("map1", "map2") for g in ("mopso", "nsga2")
        for s in range(10))
