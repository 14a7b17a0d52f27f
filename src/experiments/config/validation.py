"""Every domain rule of a run config, in one place: a plain config in, RunSettings out."""

from __future__ import annotations

import logging
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from omegaconf import DictConfig, OmegaConf, open_dict
from pymoo.core.algorithm import Algorithm

from boxpush import Arena, ModelParams, PlanSettings, arena_from_mapping
from boxpush.distances import Distance, LatticeSettings, make_distance
from boxpush.distances.lattice import lattice_size_check
from boxpush.errors import ArgumentError, CacheNotWritten, InputError
from boxpush.feasibility import check_goal_reachable, check_grid_size, check_start_clearance
from boxpush.noise import NoiseParams
from experiments.rundir.layout import STATS_METRICS

from .algorithms import algorithm_factory
from .equal_cpu import equal_cpu_budget
from .generated import hand_made_form

log = logging.getLogger(__name__)
# numpy's SeedSequence takes any integer; the report reads seeds into 64-bit columns
MAX_SEED = 2**63 - 1


class ConfigError(InputError):
    """A config value is outside what is allowed (fields: key, value, rule, source)."""


@dataclass(frozen=True)
class RunSettings:
    """A validated run config as the objects that plan it (validate builds it once)."""

    arena: Arena
    model: ModelParams
    algorithm: Callable[[], Algorithm]  # a fresh optimiser per step
    plan: PlanSettings  # budget, planner limits, the distance (by name), resampling
    noise: NoiseParams  # all zero: the paper's noise-free model
    seed: int

    def distance(self) -> Distance:
        """The distance to the goal that ``plan`` names, built (validate has refused a grid
        or lattice too large for memory). A lattice cache that cannot be written is one
        warning line in the run's log, not a Python warning."""
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", CacheNotWritten)
            distance = make_distance(self.plan.distance, self.arena, self.model,
                                     self.plan.geodesic_cell_m, self.plan.lattice)
        for w in caught:
            if isinstance(w.message, CacheNotWritten):  # said with the config's key
                log.warning("lattice cache not written in %s (%s): every run rebuilds the "
                            "lattice; planner.lattice_cache_dir (or $BOXPUSH_LATTICE_CACHE) "
                            "names a writable folder", w.message.folder, w.message.reason)
            else:  # anything else is shown as it would have been
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        return distance


def _renamed_errors(node: str, build: Callable[[dict[str, Any]], Any],
                    values: dict[str, Any]) -> Any:
    """``build(values)``; an ArgumentError of the core comes out named ``<node>.<field>``."""
    try:
        return build(values)
    except ArgumentError as exc:
        raise exc.renamed(lambda field: f"{node}.{field}", ConfigError) from None


# config key of each PlanSettings field (the rest are planner.<field>)
PLAN_KEYS = {"evaluations": "budget.evaluations",
             "resample_evaluations": "noise.resample_evaluations"}


def lattice_settings(planner: Mapping[str, Any]) -> LatticeSettings:
    """LatticeSettings from a planner config node: its ``lattice_<field>`` keys (missing
    keys take the defaults)."""
    keys = {f"lattice_{f}": f for f in LatticeSettings.__dataclass_fields__}
    return LatticeSettings(**{f: planner[k] for k, f in keys.items() if k in planner})


def plan_settings(config: Mapping[str, Any],
                  resample_evaluations: int | None = None) -> PlanSettings:
    """The PlanSettings of a plain run config; a bad value is named by its config key.
    ``resample_evaluations`` replaces the config's noise.resample_evaluations if given."""
    planner, noise = config["planner"], config.get("noise") or {}
    if resample_evaluations is None:
        resample_evaluations = noise.get("resample_evaluations", 0)
    try:
        return PlanSettings(
            evaluations=config["budget"]["evaluations"], max_steps=planner["max_steps"],
            distance=planner["distance"], geodesic_cell_m=planner["geodesic_cell_m"],
            geodesic_max_cells=planner["geodesic_max_cells"],
            lattice=lattice_settings(planner), progress_tol_m=planner["progress_tol_m"],
            stall_patience=planner["stall_patience"],
            resample_evaluations=resample_evaluations,
            # runs made before these keys existed planned with the paper's rule
            decision=planner.get("decision", "front"),
            decision_scale=_scale(planner.get("decision_scale")))
    except ArgumentError as exc:
        raise exc.renamed(lambda field: PLAN_KEYS.get(field, f"planner.{field}")) from None


def _check_equal_cpu(config: Mapping[str, Any]) -> None:
    """budget.equal_cpu, when set, is the budget the table gives this algorithm (the overlay
    +experiment=equal_cpu reads it), so that no run is labelled equal-CPU at another budget."""
    level = (config.get("budget") or {}).get("equal_cpu")
    if level is None:
        return
    if not isinstance(level, str):
        raise ConfigError("budget.equal_cpu", level, "must be null or a level name such as "
                          "nsga2@10000 (conf/equal_cpu.csv)")
    alg = str(config["algorithm"].get("name"))
    want = equal_cpu_budget(level, alg)
    got = config["budget"]["evaluations"]
    if got != want:
        raise ConfigError("budget.evaluations", got,
                          f"must be {want}, {alg}'s budget at budget.equal_cpu={level} "
                          "(conf/equal_cpu.csv); run with +experiment=equal_cpu, which sets it")


def _scale(value: Any) -> Any:
    """planner.decision_scale as PlanSettings takes it: a tuple (a list from the config)."""
    return tuple(value) if isinstance(value, (list, tuple)) else value


def plain_config(cfg: DictConfig | Mapping[str, Any]) -> dict[str, Any]:
    """The resolved job config as plain JSON-able data, without any hydra node."""
    if isinstance(cfg, DictConfig):
        if "hydra" in cfg:
            cfg = cfg.copy()
            with open_dict(cfg):
                del cfg["hydra"]
        data = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
    else:
        data = dict(cfg)
    assert isinstance(data, dict)
    data.pop("hydra", None)
    return data


def check_finite_floats(node: Any, key: str) -> None:
    """Refuse a NaN or an infinity anywhere in a config node (one line naming its key): such a
    value would be planned with, then fail when the run's files are written."""
    if isinstance(node, float) and not math.isfinite(node):
        raise ConfigError(key, node, "must be a finite number")
    if isinstance(node, Mapping):
        for k, v in node.items():
            check_finite_floats(v, f"{key}.{k}")
    elif isinstance(node, (list, tuple)):
        for i, v in enumerate(node):
            check_finite_floats(v, f"{key}[{i}]")


def _positive_int(value: Any, key: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(key, value, "must be a positive integer")


def check_report(report: Mapping[str, Any]) -> None:
    """report.confirmatory's metrics and report.equivalence_margin, before any run (the report
    reads them only when the sweep ends)."""
    family = report.get("confirmatory")
    if isinstance(family, Mapping):
        for metric in family.get("metrics") or []:
            if metric not in STATS_METRICS:
                raise ConfigError("report.confirmatory.metrics", metric,
                                  f"must be among {', '.join(STATS_METRICS)}")
    check_margin(report.get("equivalence_margin", 0.01))


def check_margin(margin: Any) -> None:
    """report.equivalence_margin: a number in (0, 1), a fraction of the baseline median."""
    if isinstance(margin, bool) or not isinstance(margin, int | float) or not 0 < margin < 1:
        raise ConfigError("report.equivalence_margin", margin,
                          "must be a number between 0 and 1 (a fraction of the baseline median)")


def arena_source(name: str, overrides: Sequence[str] = (), arena_file: str | None = None) -> str:
    """Where an arena's values come from, for messages: its file, or the command line too."""
    cli_keys = [ov.lstrip("+~").partition("=")[0] for ov in overrides]
    source = str(arena_file) if arena_file else f"arena {name}"
    if any(k.startswith("arena.") for k in cli_keys):
        source += ", with command-line overrides"
    return source


def validate(config: Mapping[str, Any], choices: Mapping[str, Any] | None = None,
             overrides: Sequence[str] = (), arena_file: str | None = None) -> RunSettings:
    """Check every domain rule of a plain run config; raises an InputError (one line).

    ``choices`` are Hydra's config-group choices (``hydra.runtime.choices``): when given, the
    arena and algorithm names must equal the files they come from, so that run directories
    (named from them) of different arenas or algorithms never collide. ``overrides`` (the
    job's command-line overrides) and ``arena_file`` (where the arena came from) only shape
    the messages.
    """
    seed = config["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError("seed", seed, "must be a non-negative integer")
    if seed > MAX_SEED:
        raise ConfigError("seed", seed, "must be below 2^63 (the report reads seeds as 64-bit "
                                        "integers)")
    evaluations = config["budget"]["evaluations"]
    _positive_int(evaluations, "budget.evaluations")
    _check_equal_cpu(config)
    check_report(config.get("report") or {})
    alg = dict(config["algorithm"])
    check_finite_floats(alg, "algorithm")  # every option, operators' included
    _positive_int(alg.get("pop_size"), "algorithm.pop_size")
    if evaluations < alg["pop_size"]:
        raise ConfigError("budget.evaluations", evaluations,
                          f"must be >= algorithm.pop_size={alg['pop_size']} (at least one full "
                          "population per step)")
    if evaluations % alg["pop_size"]:
        # both algorithms run whole generations, so any other budget would be overrun
        raise ConfigError("budget.evaluations", evaluations,
                          f"must be a multiple of algorithm.pop_size={alg['pop_size']} (each "
                          "step runs whole generations)")
    planner = config["planner"]
    # the planner's keys are PlanSettings' own checks (named by their config keys), in the
    # order of the config: planner.*, then model.*, noise.*, then noise.resample_evaluations
    plan_settings(config, resample_evaluations=0)
    noise_cfg = dict(config.get("noise") or {})
    resample = noise_cfg.pop("resample_evaluations", 0)  # the planner's (PlanSettings)
    # the core names its fields; the user typed model.<field> and noise.<field>
    model = _renamed_errors("model", ModelParams.from_mapping, dict(config["model"]))
    noise = _renamed_errors("noise", NoiseParams.from_mapping, noise_cfg)
    plan = plan_settings(config)
    if (evaluations - resample) % alg["pop_size"]:
        raise ConfigError("noise.resample_evaluations", resample,
                          f"budget.evaluations - this must be a multiple of algorithm.pop_size="
                          f"{alg['pop_size']} (the optimiser runs whole generations)")
    arena_cfg = hand_made_form(config["arena"])  # a generated arena: its generator's geometry
    name = arena_cfg.get("name")
    if choices is not None:
        for group, got in (("arena", name), ("algorithm", alg.get("name"))):
            chosen = choices.get(group)
            if chosen is not None and got != chosen:
                raise ConfigError(f"{group}.name", got,
                                  f"must equal the config file's name {chosen!r} "
                                  f"({group}/{chosen}.yaml)")
    source = arena_source(str(name), overrides, arena_file)
    arena = arena_from_mapping(arena_cfg, source=source, name=name)
    check_start_clearance(arena, model)
    if plan.distance == "geodesic":  # before anything that costs time on a huge arena
        check_grid_size(arena, plan.geodesic_cell_m, plan.geodesic_max_cells,
                        key="planner.geodesic_cell_m", limit_key="planner.geodesic_max_cells")
    if plan.distance == "lattice":  # cheap: counts the nodes, allocates nothing
        try:
            lattice_size_check(arena, model, plan.lattice)
        except ArgumentError as exc:  # it names the LatticeSettings field: planner.lattice_<it>
            exc = exc.renamed(lambda field: f"planner.lattice_{field}")
            raise _named_as_typed(exc, overrides, planner) from None
    check_goal_reachable(arena, model)
    factory = algorithm_factory(alg)
    return RunSettings(arena=arena, model=model, algorithm=factory, plan=plan, noise=noise,
                       seed=seed)


# the lattice's size follows from these keys; its error names the one the user set last
LATTICE_SIZE_KEYS = ("planner.lattice_cell_m", "planner.lattice_headings")


def _named_as_typed(exc: InputError, overrides: Sequence[str],
                    planner: Mapping[str, Any]) -> InputError:
    """A too-large lattice (boxpush names cell_m: planner.lattice_cell_m) named by the size key the
    command line set, if it set one: ``lattice_headings=100000`` is the culprit there."""
    if exc.key != LATTICE_SIZE_KEYS[0]:
        return exc
    typed = [ov.lstrip("+~").partition("=")[0] for ov in overrides]
    last = [k for k in typed if k in LATTICE_SIZE_KEYS]
    if not last or last[-1] == exc.key:
        return exc
    key = last[-1]
    return InputError(key, planner[key.partition(".")[2]], exc.rule, exc.source)
