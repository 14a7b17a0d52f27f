"""``python -m experiments fronts``: every optimiser at the same fixed states (a Hydra app).

One job = one arena x algorithm x budget x distance x seed: the optimiser runs once at
every state of ``experiments.fronts.states.arena_states`` (state i gets the seed
``boxpush.planner.step_seeds(seed, n_states)[i]``, as step i of ``run`` does) and the
job directory gets

- ``state_fronts.csv``: the feasible front (``f1_s``, ``f2_J``) at every checkpoint of
  every state (``checkpoint`` = evaluations of the anytime grid, ``n_eval`` = actual);
  byte-identical for the same config and seed;
- ``state_cpu.csv``: CPU seconds of the optimiser at each checkpoint (measured, so kept
  out of the byte-identical files);
- ``fronts_job.json`` (written last): the config, its hash and the states (each with the
  objectives of its null move, the fixed decision rule's divisors: boxpush.decision).

When the multirun ends, ``experiments.fronts.report.write_front_quality`` writes
``front_quality.csv`` / ``.md`` and figures into the sweep folder. Defaults:
``conf/fronts.yaml`` (map1, map2 x mopso, nsga2 at 10,000 evaluations per step).
"""

from __future__ import annotations

import json
import logging
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import hydra
import numpy as np
import pandas as pd
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback as HydraCallback
from omegaconf import DictConfig
from pymoo.core.callback import Callback
from pymoo.optimize import minimize

from boxpush import StepProblem
from boxpush.atomic import atomic_write
from boxpush.errors import InputError
from boxpush.planner import step_seeds
from experiments.config.schema import CONF_DIR
from experiments.config.validation import RunSettings, plain_config, validate
from experiments.launch.interrupts import interruptible_job
from experiments.launch.sweep import AppCommand
from experiments.rundir.checksums import config_hash
from experiments.rundir.progress import job_finished, job_in_flight

from .files import CPU_FILE, FRONTS_FILE, JOB_FILE, complete_jobs, dir_name, job_name, read_job
from .states import State, arena_states

log = logging.getLogger(__name__)

def checkpoint_grid(evaluations: int, pop_size: int, n: int) -> list[int]:
    """Evaluation counts of the anytime snapshots: the first generation, then n even steps."""
    grid = {min(pop_size, evaluations)}
    grid |= {max(1, round(evaluations * k / n)) for k in range(1, n + 1)}
    return sorted(grid)


class _Checkpoints(Callback):
    """After each generation: the feasible front of ``algorithm.opt`` at every grid point passed."""

    def __init__(self, grid: Sequence[int]) -> None:
        super().__init__()
        self.grid = list(grid)
        self.next = 0
        self.t0 = time.process_time()
        self.rows: list[tuple[int, int, np.ndarray]] = []  # (checkpoint, n_eval, F)
        self.cpu: list[tuple[int, int, float]] = []

    def notify(self, algorithm: Any) -> None:
        n_eval = int(algorithm.evaluator.n_eval)
        if self.next >= len(self.grid) or n_eval < self.grid[self.next]:
            return
        cpu = time.process_time() - self.t0
        opt = algorithm.opt
        if opt is None or len(opt) == 0:
            F = np.zeros((0, 2))
        else:
            F, feas = opt.get("F", "feas")
            F = np.asarray(F, dtype=float)[np.asarray(feas, dtype=bool).reshape(-1)]
        F = F[np.lexsort((F[:, 1], F[:, 0]))] if len(F) else F
        while self.next < len(self.grid) and n_eval >= self.grid[self.next]:
            self.rows.append((self.grid[self.next], n_eval, F))
            self.cpu.append((self.grid[self.next], n_eval, cpu))
            self.next += 1


def run_job(cfg: DictConfig | Mapping[str, Any], output_dir: str | Path | None = None,
            choices: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Run one fronts job into ``output_dir`` (Hydra's by default); returns fronts_job.json."""
    config = plain_config(cfg)
    if output_dir is None and HydraConfig.initialized():
        hc = HydraConfig.get()
        output_dir, choices = hc.runtime.output_dir, dict(hc.runtime.choices)
    if output_dir is None:
        raise ValueError("run_job(): output_dir is required outside a Hydra app")
    out = Path(output_dir)
    settings = validate(config, choices)
    digest = config_hash(config)
    done = read_job(out)
    if done is not None and done.get("config_hash") == digest:
        log.info("%s: skipped, complete (%s)", job_name(config), out)
        job_finished(out, {}, skipped=True, what="skipped (complete)")
        return done
    with job_in_flight(out):
        return _run_states(config, settings, out, digest)


def _run_states(config: dict[str, Any], settings: RunSettings, out: Path,
                digest: str) -> dict[str, Any]:
    """Run the optimiser at every state and write the job directory ``out``."""
    t0 = time.perf_counter()
    opts = config.get("fronts") or {}
    evaluations = settings.plan.evaluations
    pop = int(config["algorithm"]["pop_size"])
    grid = checkpoint_grid(evaluations, pop, int(opts.get("checkpoints", 10)))
    dist = settings.distance()
    states = arena_states(settings.arena, settings.model)
    seeds = step_seeds(settings.seed, len(states))
    front_rows: list[dict[str, Any]] = []
    cpu_rows: list[dict[str, Any]] = []
    nulls: list[list[float]] = []
    for st in states:
        problem = StepProblem(settings.arena, np.array(st.pose), settings.model, distance=dist)
        nulls.append([float(v) for v in problem.null_move()])
        rec = _Checkpoints(grid)
        minimize(problem, settings.algorithm(), ("n_eval", evaluations),
                 seed=int(seeds[st.index]), callback=rec, verbose=False, copy_algorithm=False)
        for checkpoint, n_eval, F in rec.rows:
            for f1, f2 in F:
                front_rows.append({"state": st.index, "checkpoint": checkpoint,
                                   "n_eval": n_eval, "f1_s": float(f1), "f2_J": float(f2)})
        for checkpoint, n_eval, cpu in rec.cpu:
            cpu_rows.append({"state": st.index, "checkpoint": checkpoint, "n_eval": n_eval,
                             "cpu_s": cpu})
    out.mkdir(parents=True, exist_ok=True)
    fronts = pd.DataFrame(front_rows, columns=["state", "checkpoint", "n_eval", "f1_s", "f2_J"])
    cpu = pd.DataFrame(cpu_rows, columns=["state", "checkpoint", "n_eval", "cpu_s"])
    atomic_write(out / FRONTS_FILE, lambda p: fronts.to_csv(p, index=False))
    atomic_write(out / CPU_FILE, lambda p: cpu.to_csv(p, index=False))
    job = {"name": job_name(config), "arena": config["arena"]["name"],
           "algorithm": config["algorithm"]["name"],
           "label": config["algorithm"].get("label") or config["algorithm"]["name"],
           "seed": config["seed"], "budget.evaluations": evaluations,
           "planner.distance": settings.plan.distance, "checkpoints": grid,
           "states": [_state_dict(s, n) for s, n in zip(states, nulls, strict=True)],
           "config_hash": digest,
           "config": config}
    atomic_write(out / JOB_FILE,
                 lambda p: p.write_text(json.dumps(job, indent=2, sort_keys=True) + "\n"))
    wall = time.perf_counter() - t0
    log.info("%s: %d states at %d evaluations into %s", job["name"], len(states), evaluations,
             out)
    job_finished(out, {"wall_clock_s": wall}, skipped=False,
                 what=f"{len(states)} states, {wall:.1f} s")
    return job


def _state_dict(s: State, null_move: list[float]) -> dict[str, Any]:
    """A state as fronts_job.json keeps it; ``null_move``: the objectives (f1 s, f2 J) of
    standing still there (StepProblem.null_move), the fixed decision rule's divisors."""
    return {"index": s.index, "kind": s.kind, "pose": list(s.pose), "note": s.note,
            "null_move": null_move}


class FrontQualityCallback(HydraCallback):
    """``on_multirun_end``: write front_quality.csv / .md and figures into the sweep folder."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from .report import write_front_quality

        sweep_dir = Path(str(config.hydra.sweep.dir))
        baseline = str(config.report.baseline)  # one key for the run and fronts reports
        try:
            files = write_front_quality(sweep_dir, baseline=baseline)
        except Exception as exc:  # the jobs are complete; never fail the sweep
            log.exception("front quality of %s failed", sweep_dir)
            print(f"error: front quality of {sweep_dir}: {exc}", file=sys.stderr)
            return
        log.info("front quality of %s: %s", sweep_dir, ", ".join(f.name for f in files))


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="fronts")
def main(cfg: DictConfig) -> None:
    """The Hydra task: one fronts job. Bad input: one line on stderr, exit 2."""
    try:
        with interruptible_job():
            run_job(cfg)
    except InputError as exc:
        print(f"error: {exc.line()}", file=sys.stderr)
        sys.exit(2)


COMMAND = AppCommand(
    name="fronts", config_name="fronts", main=main, one="job", unit="jobs",
    complete=complete_jobs, report_file="front_quality.md", namer=dir_name,
    no_report="all {n} jobs complete in {out}; front quality was not written (see the error "
              "above)")
