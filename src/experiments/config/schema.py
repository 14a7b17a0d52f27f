"""Structured-config schema of an experiment run, registered in Hydra's ConfigStore.

The YAML files under ``conf/`` fill these dataclasses in; because the root config is typed,
a mistyped key (``model.mas_kg=1``) or a wrong type (``seed=abc``) fails at composition.

- ``base_config``: the root schema (``Config``), first entry of ``conf/config.yaml``'s defaults.
- ``generated_arena_schema``: a generated arena's (``GeneratedArenaConfig``), first entry of
  ``conf/arena/generated.yaml``'s defaults.
- ``mopso_schema``, ``nsga2_schema``, ``smsemoa_schema``: the per-algorithm schemas, first
  entries of ``conf/algorithm/<name>.yaml``'s defaults (``/<name>_schema@_here_``; stored
  outside any group so that they are not offered as choices). A new algorithm needs no
  schema (one YAML with ``_target_``, ``name``, ``label``, ``pop_size`` and its options); for
  typed keys add a subclass of ``AlgorithmConfig`` here and store it as ``<name>_schema``.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field, fields, make_dataclass
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from boxpush import ModelParams
from boxpush.arena_generator import GeneratorParams
from boxpush.mopso import MOPSO
from boxpush.noise import NoiseParams
from experiments.config.equivalence import DEFAULT_MARGIN
from experiments.rundir.runnames import register_resolver

from .equal_cpu import register_resolver as register_equal_cpu
from .generated import register_resolver as register_generated_resolver

# conf/ lives at the repository root (src/experiments/config/schema.py -> parents[3]).
# the algorithm every other one is compared with, unless report.baseline says otherwise
DEFAULT_BASELINE = "nsga2"
CONF_DIR: Path = Path(__file__).resolve().parents[3] / "conf"


@dataclass
class BudgetConfig:
    evaluations: int = 10_000  # problem evaluations per step, the same for every algorithm
    # a level of conf/equal_cpu.csv (e.g. nsga2@10000): with +experiment=equal_cpu, the
    # evaluations that give each algorithm that CPU per step; null: equal evaluations
    equal_cpu: str | None = None


# Mirror of boxpush.ModelParams (SI units), derived from it so the two cannot drift apart;
# ModelParams' __post_init__ checks the ranges. (ModelParams itself is frozen, which would
# make the config node read-only.)
ModelConfig = make_dataclass(
    "ModelConfig", [(f.name, float, field(default=f.default)) for f in fields(ModelParams)])
ModelConfig.__doc__ = "Mirror of boxpush.ModelParams: every model constant, SI units."


@dataclass
class PlannerConfig:
    max_steps: int = 30  # steps before a run ends with status max_steps
    distance: str = "euclidean"  # distance to goal S: euclidean (paper), geodesic or lattice
    geodesic_cell_m: float = 0.1  # grid cell of the geodesic distance [m]
    geodesic_max_cells: int = 4_000_000  # larger geodesic grids are refused (~0.8 GB)
    # the lattice distance (boxpush.distances.LatticeSettings; ignored by the other two)
    lattice_cell_m: float = 0.2  # position cell [m]
    lattice_headings: int = 32  # heading bins over a full turn
    lattice_turn_bins: int = 2  # turn primitives of 1..this many heading bins
    lattice_push_cells: int = 4  # primitives push at most this many cells
    lattice_margin_m: float = 0.05  # [m] the lattice's motions keep min_clearance_m + this
    lattice_dead_end_m: float = 20.0  # [m] added to S at poses with no way on
    lattice_max_nodes: int = 4_000_000  # memory bound on cells x cells x headings
    lattice_cache_dir: str | None = None  # None: $BOXPUSH_LATTICE_CACHE or ~/.cache/boxpush
    progress_tol_m: float = 0.001  # a step gaining less than this towards the goal stalls [m]
    stall_patience: int = 3  # this many stalled steps in a row end the run as stuck
    # the decision rule: front (the paper's: min-max over the front found) or fixed (divided
    # by decision_scale, or else by the step's null-move objectives; boxpush.decision)
    decision: str = "front"
    decision_scale: list[float] | None = None  # fixed's divisors [s, J]; None: the null move


# Mirror of boxpush.noise.NoiseParams (all zero: the paper's noise-free runs), plus the
# noise-handling budget; NoiseParams' __post_init__ checks the ranges.
NoiseConfig = make_dataclass(
    "NoiseConfig",
    [(f.name, {"int": int, "float": float}[str(f.type)], field(default=f.default))
     for f in fields(NoiseParams)]
    + [("resample_evaluations", int, field(default=0))])
NoiseConfig.__doc__ = "Mirror of boxpush.noise.NoiseParams, plus noise.resample_evaluations."


@dataclass
class OutputConfig:
    recording: bool = True  # write recording.rrd (rerun) next to the CSV files


def _paper_claim_where() -> dict[str, Any]:
    return {"arena": ["map1", "map2"], "budget": {"evaluations": [10_000]},
            "planner": {"distance": ["euclidean"]}}


@dataclass
class ConfirmatoryConfig:
    """The comparisons that test a claim, declared before the runs (experiments.report.families).

    The default is the paper's claim: the faithful MOPSO against NSGA-II (the baseline) on
    total energy and total time, on map1 and map2, at 10,000 evaluations per step with the
    paper's Euclidean distance.
    """

    algorithms: list[str] = field(default_factory=lambda: ["mopso"])
    metrics: list[str] = field(default_factory=lambda: ["total_energy_J", "total_time_s"])
    # config values a group must have, nested like the config (lists of allowed values)
    where: dict[str, Any] = field(default_factory=_paper_claim_where)




@dataclass
class ReportConfig:
    """How the sweep's report compares the algorithms (not part of the runs' config hash)."""

    baseline: str = DEFAULT_BASELINE  # algorithm.name every other algorithm is compared with
    # Holm runs within this family; null: every comparison exploratory
    confirmatory: ConfirmatoryConfig | None = field(default_factory=ConfirmatoryConfig)
    # equivalence (TOST) margin and the Bayesian test's ROPE, a fraction of the baseline median
    equivalence_margin: float = DEFAULT_MARGIN


@dataclass
class ArenaConfig:
    name: str = MISSING
    bounds: list[float] = MISSING  # xmin, ymin, xmax, ymax [m]
    start: list[float] = MISSING  # x [m], y [m], heading [rad]
    goal: list[float] = MISSING  # x [m], y [m]
    obstacles: list[Any] = field(default_factory=list)  # convex polygons: lists of [x, y]
    description: str = ""


# Mirror of boxpush.arena_generator.GeneratorParams, derived from it (its __post_init__
# checks the ranges)
GeneratorConfig = make_dataclass(
    "GeneratorConfig",
    [(f.name, {"int": int, "float": float}[str(f.type)], field(default=f.default))
     for f in fields(GeneratorParams)])
GeneratorConfig.__doc__ = "Mirror of boxpush.arena_generator.GeneratorParams."


@dataclass
class GeneratedArenaConfig(ArenaConfig):
    """A generated arena (conf/arena/generated.yaml): the generator's seed and parameters;
    the geometry keys are resolved from them (experiments.config.generated). Only runs of a
    generated arena have these keys, so every other run's config and hash stay."""

    generator_seed: int = 0
    generator: GeneratorConfig = field(default_factory=GeneratorConfig)


@dataclass
class AlgorithmConfig:
    """What every algorithm node has; the other keys are the class's constructor options."""

    _target_: str = MISSING  # the pymoo Algorithm class (hydra.utils.instantiate)
    name: str = MISSING  # the config name (conf/algorithm/<name>.yaml), used in run names
    label: str = MISSING  # display name in tables and figures
    pop_size: int = 100  # population / swarm size, the same for every algorithm


# pymoo's own constructor arguments and the population size (AlgorithmConfig's) are not
# MOPSO options of a config
_NOT_MOPSO_OPTIONS = ("pop_size", "max_iter", "output", "evaluator")


def _constructor_options(cls: type) -> list[tuple[str, Any, Any]]:
    """(name, type, field) of every keyword argument of ``cls``, with its default."""
    params = inspect.signature(cls.__init__, eval_str=True).parameters.values()
    return [(p.name, p.annotation, field(default=p.default)) for p in params
            if p.name != "self" and p.name not in _NOT_MOPSO_OPTIONS
            and p.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD]


# Keyword arguments of boxpush.mopso.MOPSO, derived from its signature so that the two cannot
# drift apart (its docstring says what each one means)
MopsoConfig = make_dataclass(
    "MopsoConfig", [("_target_", str, field(default="boxpush.mopso.MOPSO")),
                    ("label", str, field(default="MOPSO")), *_constructor_options(MOPSO)],
    bases=(AlgorithmConfig,))
MopsoConfig.__doc__ = "Keyword arguments of boxpush.mopso.MOPSO (see its docstring)."


@dataclass
class SBXConfig:
    """pymoo's simulated binary crossover (its defaults; boxpush.operators: portable power)."""

    _target_: str = "boxpush.operators.SBX"
    eta: float = 15.0  # distribution index
    prob: float = 0.9  # probability that a pair of parents is crossed


@dataclass
class PMConfig:
    """pymoo's polynomial mutation (its defaults; boxpush.operators: portable power)."""

    _target_: str = "boxpush.operators.PM"
    eta: float = 20.0  # distribution index


@dataclass
class GeneticConfig(AlgorithmConfig):
    """A pymoo genetic algorithm with its default operators, SBX and PM as nested nodes."""

    crossover: SBXConfig = field(default_factory=SBXConfig)
    mutation: PMConfig = field(default_factory=PMConfig)


@dataclass
class RankAndCrowdingConfig:
    """NSGA-II's survival: pymoo's RankAndCrowding, ties sorted stably (boxpush.operators)."""

    _target_: str = "boxpush.operators.RankAndCrowding"


@dataclass
class HypervolumeSurvivalConfig:
    """SMS-EMOA's survival: pymoo's, the feasibility split sorted stably (boxpush.operators)."""

    _target_: str = "boxpush.operators.LeastHypervolumeContributionSurvival"


@dataclass
class NSGA2Config(GeneticConfig):
    """pymoo NSGA2 with its default operators."""

    _target_: str = "pymoo.algorithms.moo.nsga2.NSGA2"
    label: str = "NSGA-II"
    survival: RankAndCrowdingConfig = field(default_factory=RankAndCrowdingConfig)


@dataclass
class SMSEMOAConfig(GeneticConfig):
    """pymoo SMSEMOA (Beume et al. 2007): hypervolume-contribution survival, Deb's rules."""

    _target_: str = "pymoo.algorithms.moo.sms.SMSEMOA"
    label: str = "SMS-EMOA"
    n_offsprings: int | None = None  # offspring per generation; None: pop_size (pymoo)
    normalize: bool = True  # normalise objectives before the hypervolume contributions
    eliminate_duplicates: bool = True
    survival: HypervolumeSurvivalConfig = field(default_factory=HypervolumeSurvivalConfig)


@dataclass
class Config:
    seed: int = 0
    budget: BudgetConfig = field(default_factory=BudgetConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    report: ReportConfig = field(default_factory=ReportConfig)
    arena: ArenaConfig = MISSING
    # Any, not AlgorithmConfig: a one-YAML algorithm may add keys without a schema; a YAML
    # that starts from its schema (/<name>_schema@_here_) stays typed
    algorithm: Any = MISSING


@dataclass
class FrontsOptions:
    checkpoints: int = 10  # anytime snapshots per state, evenly spaced in evaluations


@dataclass
class FrontsConfig(Config):
    """The fronts benchmark's jobs (python -m experiments fronts): a run config plus ``fronts``."""

    fronts: FrontsOptions = field(default_factory=FrontsOptions)


def register_configs() -> None:
    """Store the schemas in Hydra's ConfigStore (idempotent)."""
    cs = ConfigStore.instance()
    cs.store(name="base_config", node=Config)
    cs.store(name="fronts_base_config", node=FrontsConfig)
    cs.store(name="mopso_schema", node=MopsoConfig)
    cs.store(name="nsga2_schema", node=NSGA2Config)
    cs.store(name="smsemoa_schema", node=SMSEMOAConfig)
    cs.store(name="generated_arena_schema", node=GeneratedArenaConfig)
    register_resolver()
    register_equal_cpu()
    register_generated_resolver()


register_configs()
