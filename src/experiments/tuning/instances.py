"""A tuning instance (an arena and a run seed) planned in-process, as ``run`` would plan it."""

from __future__ import annotations

import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from typing import Any

from boxpush import plan
from experiments.config.schema import CONF_DIR
from experiments.config.validation import plain_config, validate
from experiments.launch.prevalidate import Composer


@dataclass(frozen=True)
class Instance:
    """One run to plan: a generated arena (``generator_seed``) or a named one, and a seed."""

    arena: str  # "generated" or a conf/arena name
    generator_seed: int | None
    seed: int

    @property
    def label(self) -> str:
        arena = f"generated{self.generator_seed}" if self.arena == "generated" else self.arena
        return f"{arena}/seed{self.seed}"

    def overrides(self) -> list[str]:
        out = [f"arena={self.arena}", f"seed={self.seed}"]
        if self.generator_seed is not None:
            out.append(f"arena.generator_seed={self.generator_seed}")
        return out


def training_instances(protocol: dict[str, Any]) -> list[Instance]:
    train = protocol["train"]
    return [Instance("generated", g, s) for g in train["generator_seeds"]
            for s in train["run_seeds"]]


def test_instances(protocol: dict[str, Any]) -> list[Instance]:
    test = protocol["test"]
    gen = [Instance("generated", g, s) for g in test["generator_seeds"] for s in test["run_seeds"]]
    named = [Instance(a, None, s) for a in test["arenas"] for s in test["run_seeds"]]
    return gen + named


def run_overrides(protocol: dict[str, Any], algorithm: str, instance: Instance,
                  params: Sequence[str] = ()) -> list[str]:
    """The ``python -m experiments run`` overrides of one instance's run: the same config."""
    planner = [f"planner.{k}={v}" for k, v in protocol["planner"].items()]
    return [f"algorithm={algorithm}", *instance.overrides(),
            f"budget.evaluations={protocol['budget_evaluations']}", *planner,
            "output.recording=false", *params]


_COMPOSER: Composer | None = None


def _composer() -> Composer:
    """One Composer per process (Hydra initialised once, on the repository's conf/)."""
    global _COMPOSER
    if _COMPOSER is None:
        from hydra import compose, initialize_config_dir
        from hydra.core.global_hydra import GlobalHydra

        if not GlobalHydra.instance().is_initialized():
            initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3")
        _COMPOSER = Composer(lambda job: compose("config", overrides=job,
                                                 return_hydra_config=True))
    return _COMPOSER


def plan_run(overrides: list[str]) -> dict[str, Any]:
    """Compose, validate and plan one run; its status, totals and CPU seconds."""
    cfg = _composer()(overrides)
    settings = validate(plain_config(cfg), dict(cfg.hydra.runtime.choices), overrides=overrides)
    distance = settings.distance()
    cpu = time.process_time()
    traj = plan(settings.arena, settings.algorithm, settings.seed,
                replace(settings.plan, distance=distance), model=settings.model,
                noise=settings.noise, keep_history=False)
    totals = traj.totals()
    return {"status": traj.status, "steps": len(traj.steps),
            "total_energy_J": totals["total_energy_J"], "total_time_s": totals["total_time_s"],
            "cpu_s": time.process_time() - cpu}


class Runner:
    """Plans lists of runs, in order, in ``processes`` worker processes kept for its life (one:
    in this process). Results do not depend on it: each run is seeded by its own config."""

    def __init__(self, processes: int) -> None:
        self.pool = ProcessPoolExecutor(max_workers=processes) if processes > 1 else None

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)

    def __call__(self, jobs: list[list[str]]) -> list[dict[str, Any]]:
        if self.pool is None or len(jobs) <= 1:
            return [plan_run(j) for j in jobs]
        return list(self.pool.map(plan_run, jobs))
