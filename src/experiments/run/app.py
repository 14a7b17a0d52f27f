"""One experiment run: validate the config, plan, write the run directory (the Hydra app)."""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from boxpush import plan
from boxpush.errors import InputError
from experiments.config.arenafiles import find_arena_file
from experiments.config.schema import CONF_DIR  # importing it registers the schemas
from experiments.config.validation import ConfigError, RunSettings, plain_config, validate
from experiments.launch.faults import fault_of
from experiments.launch.interrupts import interruptible_job
from experiments.launch.sweep import AppCommand
from experiments.rundir.checksums import complete_summary, config_hash, damaged_files
from experiments.rundir.layout import RECORDING
from experiments.rundir.progress import complete_runs, hydra_sweep_dir, job_finished, job_in_flight
from experiments.rundir.runfiles import summary_dict, write_run
from experiments.rundir.runnames import run_name
from experiments.viz.recording import write_recording

log = logging.getLogger(__name__)

__all__ = ["ConfigError", "RunSettings", "main", "plain_config", "run", "run_id", "validate"]


def run_id(config: Mapping[str, Any], overrides: list[str] | None = None) -> str:
    """The run's name (its sweep directory and recording id): see experiments.rundir.runnames."""
    return run_name(config["arena"]["name"], config["algorithm"]["name"], config["seed"],
                    overrides or [])


def run(cfg: DictConfig | Mapping[str, Any], output_dir: str | Path | None = None,
        choices: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Plan one run and write its directory; returns the summary (summary.json's content).

    ``output_dir`` defaults to Hydra's ``hydra.runtime.output_dir``, ``choices`` to Hydra's
    config-group choices. A directory that already holds a complete run of the same config
    (same config_hash) is not run again: its summary is returned.
    """
    config = plain_config(cfg)
    if output_dir is None or choices is None:
        if HydraConfig.initialized():
            hc = HydraConfig.get()
            output_dir = output_dir if output_dir is not None else hc.runtime.output_dir
            choices = choices if choices is not None else dict(hc.runtime.choices)
        elif output_dir is None:
            raise ValueError("run(): output_dir is required outside a Hydra app")
    out = Path(output_dir)
    task, arena_file = [], None
    if HydraConfig.initialized():
        hc = HydraConfig.get()
        task = list(hc.overrides.task)
        path = find_arena_file(str(config["arena"]["name"]), list(hc.searchpath or []))
        arena_file = str(path) if path else None
    settings = validate(config, choices, overrides=task, arena_file=arena_file)
    rid = run_id(config, task)
    digest = config_hash(config)
    writer = write_recording if config["output"]["recording"] else None
    done = complete_summary(out, digest, recording=writer is not None)
    damaged = damaged_files(out, recording=writer is not None) if done is None else []
    if damaged:
        log.warning("%s: %s in %s differ(s) from the checksum in its summary.json; "
                    "running it again", rid, ", ".join(damaged), out)
    if done is not None:
        log.info("%s: skipped, complete (%s)", rid, out)
        job_finished(out, done, skipped=True)
        return done

    with job_in_flight(out):
        return _plan_and_write(config, settings, out, rid, digest, writer)


def _plan_and_write(config: dict[str, Any], settings: RunSettings, out: Path, rid: str,
                    digest: str, writer: Any) -> dict[str, Any]:
    """Plan the run of a validated config and write its folder ``out``; its summary."""
    s = settings
    log.info("%s: planning (%d evaluations per step, at most %d steps) into %s", rid,
             s.plan.evaluations, s.plan.max_steps, out)
    # built once: the planner uses it and the recording draws its cost map
    dist = s.distance()
    t0, cpu0 = time.perf_counter(), time.process_time()
    traj = plan(s.arena, s.algorithm, s.seed, replace(s.plan, distance=dist), model=s.model,
                keep_history=True, noise=s.noise)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    summary = summary_dict(
        traj, arena=config["arena"]["name"], algorithm=config["algorithm"]["name"],
        seed=s.seed, distance=config["planner"]["distance"],
        budget_evaluations=s.plan.evaluations, wall_clock_s=wall, model=s.model.to_dict(),
        arena_geometry=s.arena.geometry(), config=config, planning_cpu_s=cpu)
    recording = None
    if writer is not None:
        def recording(path: Path) -> None:
            cost_map = dist.cost_map() if hasattr(dist, "cost_map") else None
            writer(path, s.arena, traj, s.model, recording_id=rid,
                   summary=summary, cost_map=cost_map)
    old = complete_summary(out, digest, recording=False)
    if old is None and (out / "summary.json").is_file():
        log.warning("%s: replacing the incomplete or different-config run in %s", rid, out)
    write_run(out, traj, summary, recording)
    # as written: with the files' checksums (and read back, so the files are verified too)
    summary = complete_summary(out, digest, recording=writer is not None) or summary
    log.info("%s: %s after %d steps, energy %.1f J, time %.1f s, %.1f s wall%s", rid,
             traj.status, len(traj.steps), summary["total_energy_J"], summary["total_time_s"],
             wall, "" if writer else f" (no {RECORDING})")
    job_finished(out, summary, skipped=False)
    return summary


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
def main(cfg: DictConfig) -> None:
    """The Hydra task: one run per job. Bad input: one line on stderr, exit 2."""
    try:
        with interruptible_job():
            run(cfg)
    except InputError as exc:  # prevalidation catches these; a job started by hand may not
        print(f"error: {exc.line()}", file=sys.stderr)
        sys.exit(2)
    except OSError as exc:  # a full disk: in a sweep the sweeper ends it (launch.faults)
        fault = fault_of(exc)
        if fault is None or hydra_sweep_dir() is not None:
            raise
        out = HydraConfig.get().runtime.output_dir
        print(f"error: {fault.reason}: the run was not finished, nothing complete in {out}; "
              "run it again with the same command", file=sys.stderr)
        sys.exit(1)


def _partial_report(sweep_dir: Path) -> None:
    from experiments.report import write_report

    write_report(sweep_dir, partial=True)


def _set_replace(replace: bool) -> None:
    from hydra_plugins.boxpush_plugins.resume_sweeper import ResumeSweeper

    ResumeSweeper.replace = replace


COMMAND = AppCommand(
    name="run", config_name="config", main=main, one="run", unit="runs",
    complete=complete_runs, report_file="report.md", partial_report=_partial_report,
    set_replace=_set_replace,
    no_report="all {n} runs complete in {out}; no report was written (make it: python -m "
              "experiments report {out})")
