"""Structured-config schema of an experiment run, registered in Hydra's ConfigStore.

The YAML files under ``conf/`` fill these dataclasses in; because the root config is typed,
a mistyped key (``model.mas_kg=1``) or a wrong type (``seed=abc``) fails at composition.

- ``base_config``: the root schema (``Config``), first entry of ``conf/config.yaml``'s defaults.
- ``mopso_schema``, ``nsga2_schema``: the per-algorithm schemas, first entries of
  ``conf/algorithm/<name>.yaml``'s defaults (``/<name>_schema@_here_``; stored outside any
  group so that they are not offered as choices). A new algorithm with its own keys adds a
  subclass of ``AlgorithmConfig`` here and stores it as ``<name>_schema``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, make_dataclass
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from boxpush import ModelParams

# conf/ lives at the repository root (src/experiments/config.py -> parents[2]).
CONF_DIR: Path = Path(__file__).resolve().parents[2] / "conf"


@dataclass
class BudgetConfig:
    evaluations: int = 10_000  # problem evaluations per step, the same for every algorithm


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
    # the lattice distance (boxpush.lattice.LatticeSettings; ignored by the other two)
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


@dataclass
class OutputConfig:
    recording: bool = True  # write recording.rrd (rerun) next to the CSV files


@dataclass
class ArenaConfig:
    name: str = MISSING
    bounds: list[float] = MISSING  # xmin, ymin, xmax, ymax [m]
    start: list[float] = MISSING  # x [m], y [m], heading [rad]
    goal: list[float] = MISSING  # x [m], y [m]
    obstacles: list[Any] = field(default_factory=list)  # convex polygons: lists of [x, y]
    description: str = ""


@dataclass
class AlgorithmConfig:
    name: str = MISSING  # key of experiments.algorithms.REGISTRY
    pop_size: int = 100  # population / swarm size, the same for every algorithm


@dataclass
class MopsoConfig(AlgorithmConfig):
    """Keyword arguments of boxpush.mopso.MOPSO (see its docstring for their meaning)."""

    archive_size: int = 100
    n_div: int = 30
    w: float = 0.4
    mutation_rate: float = 0.5
    boundary: str = "bound"
    boundary_velocity: float = -1.0
    grid_fitness_x: float = 10.0
    velocity: str = "coello"
    velocity_limit: float | None = None
    mutation: str = "coello"
    mutation_exponent: float | None = None
    pm_eta: float = 20.0
    pm_prob: float | None = None
    pm_fraction: float = 0.15


@dataclass
class NSGA2Config(AlgorithmConfig):
    """pymoo NSGA2 with its default operators; the SBX and PM parameters are exposed."""

    sbx_eta: float = 15.0
    sbx_prob: float = 0.9
    pm_eta: float = 20.0


@dataclass
class Config:
    seed: int = 0
    budget: BudgetConfig = field(default_factory=BudgetConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    arena: ArenaConfig = MISSING
    algorithm: AlgorithmConfig = MISSING


def register_configs() -> None:
    """Store the schemas in Hydra's ConfigStore (idempotent)."""
    cs = ConfigStore.instance()
    cs.store(name="base_config", node=Config)
    cs.store(name="mopso_schema", node=MopsoConfig)
    cs.store(name="nsga2_schema", node=NSGA2Config)


register_configs()
