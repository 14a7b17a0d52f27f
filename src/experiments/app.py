"""One experiment run: validate the config, plan, write the run directory (the Hydra app)."""

from __future__ import annotations

import logging
import math
import re
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf, open_dict
from pymoo.core.algorithm import Algorithm

from boxpush import Arena, ArenaError, ModelParams, ParameterError, arena_from_mapping, plan
from boxpush.distance import DISTANCES
from boxpush.errors import InputError
from boxpush.lattice import lattice_settings, lattice_size_check
from boxpush.planner import check_start_clearance

from . import config as _config  # registers the structured schemas in the ConfigStore
from .algorithms import algorithm_factory
from .recording import write_recording
from .runfiles import RECORDING, complete_summary, config_hash, summary_dict, write_run

log = logging.getLogger(__name__)

CONF_DIR = _config.CONF_DIR


class ConfigError(ValueError):
    """A config value is outside what is allowed; the message is one line ``key=value: rule``."""


@dataclass(frozen=True)
class Checked:
    """The validated pieces of a run config."""

    arena: Arena
    model: ModelParams
    algorithm: Callable[[], Algorithm]  # a fresh optimiser per step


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


def _positive_int(value: Any, key: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(f"{key}={value!r}: must be a positive integer")


def _arena_message(msg: str) -> str:
    """'arena <source>: start=...' (boxpush) -> 'arena.start=...: ... (<source>)'."""
    m = re.match(r"^arena (\S+): ((?:bounds|start|goal|obstacles)\S*.*)$", msg)
    if not m:
        return msg
    rest = m.group(2)
    if rest.endswith((" is inside an obstacle", " is outside the walls")):
        rest += ", must be in free space inside the walls"
    return f"arena.{rest} ({m.group(1)})"


def validate(config: Mapping[str, Any], choices: Mapping[str, Any] | None = None) -> Checked:
    """Check every domain rule of a plain run config; raises ConfigError (one line).

    ``choices`` are Hydra's config-group choices (``hydra.runtime.choices``): when given, the
    arena and algorithm names must equal the files they come from, so that run directories
    (named from them) of different arenas or algorithms never collide.
    """
    seed = config["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"seed={seed!r}: must be a non-negative integer")
    evaluations = config["budget"]["evaluations"]
    _positive_int(evaluations, "budget.evaluations")
    alg = dict(config["algorithm"])
    _positive_int(alg.get("pop_size"), "algorithm.pop_size")
    if evaluations < alg["pop_size"]:
        raise ConfigError(f"budget.evaluations={evaluations!r}: must be >= algorithm.pop_size="
                          f"{alg['pop_size']} (at least one full population per step)")
    if evaluations % alg["pop_size"]:
        # both algorithms run whole generations, so any other budget would be overrun
        raise ConfigError(f"budget.evaluations={evaluations!r}: must be a multiple of "
                          f"algorithm.pop_size={alg['pop_size']} (each step runs whole "
                          "generations)")
    planner = config["planner"]
    _positive_int(planner["max_steps"], "planner.max_steps")
    _positive_int(planner["stall_patience"], "planner.stall_patience")
    if planner["distance"] not in DISTANCES:
        raise ConfigError(f"planner.distance={planner['distance']!r}: must be one of "
                          f"{', '.join(DISTANCES)}")
    for key, strict in (("geodesic_cell_m", True), ("progress_tol_m", False)):
        v = planner[key]
        if not (math.isfinite(v) and (v > 0 if strict else v >= 0)):
            raise ConfigError(f"planner.{key}={v!r}: must be {'>' if strict else '>='} 0")
    try:
        model = ModelParams.from_mapping(dict(config["model"]))
    except ParameterError as exc:
        raise ConfigError(str(exc)) from None
    arena_cfg = dict(config["arena"])
    name = arena_cfg.get("name")
    if choices is not None:
        for group, got in (("arena", name), ("algorithm", alg.get("name"))):
            chosen = choices.get(group)
            if chosen is not None and got != chosen:
                raise ConfigError(f"{group}.name={got!r}: must equal the config file's name "
                                  f"{chosen!r} (conf/{group}/{chosen}.yaml)")
    source = f"conf/arena/{name}.yaml"
    try:
        arena = arena_from_mapping(arena_cfg, source=source, name=name)
        check_start_clearance(arena, model)
    except ArenaError as exc:
        raise ConfigError(_arena_message(str(exc))) from None
    if planner["distance"] == "lattice":
        try:  # cheap: counts the nodes, allocates nothing
            lattice_size_check(arena, model, lattice_settings(planner))
        except InputError as exc:
            raise ConfigError(str(exc)) from None
    try:
        factory = algorithm_factory(alg)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    return Checked(arena=arena, model=model, algorithm=factory)


def run_id(config: Mapping[str, Any]) -> str:
    """``<arena>_<algorithm>_seed<seed>``: a run directory's name and the recording's id."""
    return f"{config['arena']['name']}_{config['algorithm']['name']}_seed{config['seed']}"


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
    checked = validate(config, choices)
    rid = run_id(config)
    digest = config_hash(config)
    writer = write_recording if config["output"]["recording"] else None
    done = complete_summary(out, digest, recording=writer is not None)
    if done is not None:
        log.info("%s: skipped, complete (%s)", rid, out)
        return done

    planner = config["planner"]
    evaluations = config["budget"]["evaluations"]
    log.info("%s: planning (%d evaluations per step, at most %d steps) into %s", rid,
             evaluations, planner["max_steps"], out)
    t0 = time.perf_counter()
    traj = plan(checked.arena, checked.algorithm, config["seed"], model=checked.model,
                evaluations=evaluations, max_steps=planner["max_steps"],
                distance=planner["distance"], geodesic_cell_m=planner["geodesic_cell_m"],
                lattice=lattice_settings(planner),
                progress_tol_m=planner["progress_tol_m"],
                stall_patience=planner["stall_patience"], keep_history=True)
    wall = time.perf_counter() - t0
    summary = summary_dict(
        traj, arena=config["arena"]["name"], algorithm=config["algorithm"]["name"],
        seed=config["seed"], distance=planner["distance"], budget_evaluations=evaluations,
        wall_clock_s=wall, model=checked.model.to_dict(),
        arena_geometry=checked.arena.geometry(), config=config)
    recording = None
    if writer is not None:
        def recording(path: Path) -> None:
            writer(path, checked.arena, traj, checked.model, recording_id=rid)
    old = complete_summary(out, digest, recording=False)
    if old is None and (out / "summary.json").is_file():
        log.warning("%s: replacing the incomplete or different-config run in %s", rid, out)
    write_run(out, traj, summary, recording)
    log.info("%s: %s after %d steps, energy %.1f J, time %.1f s, %.1f s wall%s", rid,
             traj.status, len(traj.steps), summary["total_energy_J"], summary["total_time_s"],
             wall, "" if writer else f" (no {RECORDING})")
    return summary


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
def main(cfg: DictConfig) -> None:
    """The Hydra task: one run per job. Bad input: one line on stderr, exit 2."""
    try:
        run(cfg)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
