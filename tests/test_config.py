"""Config composition: schema, defaults that mirror the model, and domain validation."""

from __future__ import annotations

import dataclasses
import inspect

import pytest
from omegaconf import OmegaConf

import boxpush
import boxpush.distances
from boxpush.errors import InputError
from boxpush.mopso import MOPSO
from experiments.config.algorithms import META_KEYS, build_algorithm
from experiments.config.schema import CONF_DIR, MopsoConfig, NSGA2Config
from experiments.run.app import plain_config, validate


@pytest.fixture()
def cfg_of(compose_cfg):
    """compose(overrides) -> the composed config (with its hydra node)."""
    return compose_cfg


def test_defaults_compose_to_the_paper_setup(cfg_of):
    cfg = cfg_of()
    assert cfg.seed == 0
    assert cfg.budget.evaluations == 10_000
    assert cfg.algorithm.name == "mopso" and cfg.algorithm.pop_size == 100
    assert cfg.arena.name == "map1"
    assert OmegaConf.get_type(cfg.algorithm) is MopsoConfig
    assert cfg.hydra.runtime.choices["hydra/launcher"] == "joblib"
    assert dict(cfg.hydra.sweeper.params) == {"arena": "map1,map2", "algorithm": "mopso,nsga2"}
    assert cfg.hydra.sweep.subdir == "map1_mopso_seed0"  # named from the run, not job number
    assert cfg_of("seed=4", "algorithm=nsga2").hydra.sweep.subdir == "map1_nsga2_seed4"
    assert cfg.hydra.job.chdir is False
    assert cfg.hydra.callbacks.report._target_ == "experiments.run.callbacks.ReportCallback"


def test_model_node_mirrors_every_model_param(cfg_of):
    model = OmegaConf.to_container(cfg_of().model)
    assert model == dataclasses.asdict(boxpush.ModelParams())


def test_planner_node_defaults_equal_plan_settings_defaults(cfg_of):
    cfg = cfg_of()
    planner = OmegaConf.to_container(cfg.planner)
    defaults = {f.name: f.default for f in dataclasses.fields(boxpush.PlanSettings)}
    # the lattice_* keys are the fields of the settings PlanSettings holds as ``lattice``
    lattice = {k: v for k, v in planner.items() if k.startswith("lattice_")}
    planner = {k: v for k, v in planner.items() if not k.startswith("lattice_")}
    assert planner == {k: defaults[k] for k in planner}
    assert defaults["lattice"] is None
    assert defaults["evaluations"] == cfg.budget.evaluations
    assert defaults["resample_evaluations"] == cfg.noise.resample_evaluations
    assert lattice == {f"lattice_{k}": v for k, v in
                       dataclasses.asdict(boxpush.distances.LatticeSettings()).items()}


def test_mopso_node_defaults_equal_the_constructor_defaults(cfg_of):
    alg = OmegaConf.to_container(cfg_of().algorithm)
    sig = inspect.signature(MOPSO.__init__).parameters
    for key, value in alg.items():
        if key not in (*META_KEYS, "_target_"):
            assert sig[key].default == value, key


def test_nsga2_node(cfg_of):
    cfg = cfg_of("algorithm=nsga2")
    assert OmegaConf.get_type(cfg.algorithm) is NSGA2Config
    assert cfg.algorithm.pop_size == 100
    alg = build_algorithm(OmegaConf.to_container(cfg.algorithm))
    assert type(alg).__name__ == "NSGA2" and alg.pop_size == 100


def test_mopso_is_built_from_its_node(cfg_of):
    cfg = cfg_of("algorithm.pop_size=30", "algorithm.w=0.5", "algorithm.n_div=7")
    alg = build_algorithm(OmegaConf.to_container(cfg.algorithm))
    assert isinstance(alg, MOPSO)
    assert (alg.pop_size, alg.w, alg.n_div, alg.archive_size) == (30, 0.5, 7, 100)


def test_every_algorithm_file_builds_its_target_class(cfg_of):
    from hydra.utils import get_class

    names = sorted(p.stem for p in (CONF_DIR / "algorithm").glob("*.yaml"))
    assert {"mopso", "mopso_tuned", "nsga2", "smsemoa"} <= set(names)
    for name in names:
        node = OmegaConf.to_container(cfg_of(f"algorithm={name}").algorithm)
        assert node["name"] == name and node["label"]
        # the tuned ones (docs/tuning.md) chose their own population
        assert node["pop_size"] == 100 or name.endswith("_optuna")
        alg = build_algorithm(node)
        # isinstance: MOPSO with reevaluate > 0 (mopso_dynamic) builds its subclass DynamicMOPSO
        assert isinstance(alg, get_class(node["_target_"]))
        assert alg.pop_size == node["pop_size"]


@pytest.mark.parametrize("override", ["seed=abc", "model.mass_kg=heavy", "model.mas_kg=1",
                                      "budget.evaluationz=5", "algorithm.pop_size=1.5"])
def test_composition_rejects_wrong_keys_and_types(cfg_of, override):
    with pytest.raises(Exception):  # noqa: B017 - Hydra wraps OmegaConf's errors
        cfg_of(override)


@pytest.mark.parametrize("overrides, key", [
    (["model.mass_kg=-1"], "model.mass_kg"),
    (["model.f_rot_max_n=-5"], "model.f_rot_"),
    (["model.d_min_m=3"], "model.d_min_m"),
    (["budget.evaluations=0"], "budget.evaluations"),
    (["budget.evaluations=-3"], "budget.evaluations"),
    (["algorithm.pop_size=0"], "algorithm.pop_size"),
    (["seed=-1"], "seed"),
    (["arena.start=[7.0,4.0,0.0]"], "arena.start"),
    (["arena.goal=[12.0,7.0]"], "arena.goal"),
    (["arena.start=[2.0,0.1,0.0]"], "arena.start"),  # box would overlap the wall
    (["arena.bounds=[5.0,0.0,1.0,12.0]"], "arena.bounds"),
    (["arena.name=other"], "arena.name"),
    (["planner.distance=manhattan"], "planner.distance"),
    (["planner.decision=best"], "planner.decision"),
    (["planner.decision=fixed", "planner.decision_scale=[1.0,0.0]"], "planner.decision_scale"),
    (["planner.decision_scale=[1.0,2.0,3.0]"], "planner.decision_scale"),
])
def test_validate_rejects_bad_values(cfg_of, overrides, key):
    cfg = cfg_of(*overrides)
    with pytest.raises(InputError) as info:
        validate(plain_config(cfg), dict(cfg.hydra.runtime.choices))
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(key) and info.value.key.startswith(key), msg


def test_the_decision_rule_reaches_the_plan_settings(cfg_of):
    from experiments.config.validation import plan_settings

    cfg = cfg_of()
    assert (cfg.planner.decision, cfg.planner.decision_scale) == ("front", None)
    cfg = cfg_of("planner.decision=fixed", "planner.decision_scale=[2,300]")
    plan = validate(plain_config(cfg), dict(cfg.hydra.runtime.choices)).plan
    assert (plan.decision, plan.decision_scale) == ("fixed", (2.0, 300.0))
    # a config made before the keys existed planned with the paper's rule
    old = plain_config(cfg_of())
    for key in ("decision", "decision_scale"):
        del old["planner"][key]
    assert (plan_settings(old).decision, plan_settings(old).decision_scale) == ("front", None)


def test_validate_accepts_the_defaults(cfg_of):
    for alg in ("mopso", "nsga2"):
        cfg = cfg_of(f"algorithm={alg}")
        checked = validate(plain_config(cfg), dict(cfg.hydra.runtime.choices))
        assert checked.arena.name == "map1" and checked.model == boxpush.ModelParams()
        assert checked.algorithm().pop_size == 100


def test_mopso_tuned_is_the_documented_opt_in_variant(cfg_of):
    cfg = cfg_of("algorithm=mopso_tuned")
    alg = build_algorithm(OmegaConf.to_container(cfg.algorithm))
    assert isinstance(alg, MOPSO)
    # the keys docs/mopso.md names for the tuned variant; the rest stay faithful
    assert (alg.w, alg.velocity, alg.mutation, alg.boundary_velocity) == (0.1, "smpso",
                                                                          "polynomial", 0.0)
    assert (alg.pop_size, alg.archive_size, alg.n_div) == (100, 100, 30)
