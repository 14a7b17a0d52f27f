"""The tuning protocol and an algorithm's search space, read from conf/tuning/ and checked."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from omegaconf import OmegaConf

from boxpush.errors import ArgumentError, InputError, Typed
from boxpush.settings import PlanSettings
from experiments.config.schema import CONF_DIR
from experiments.rundir.runfiles import unwritable

TUNING_DIR = CONF_DIR / "tuning"
ACTIONS = ("tune", "test", "summary", "curve")
PARAM_TYPES = ("float", "int", "categorical")


class TuningError(InputError):
    """A tuning key or search-space entry breaks a rule (fields: key, value, rule, source)."""


@dataclass(frozen=True)
class Param:
    """One dimension of a search space: an algorithm config key (dotted below ``algorithm``)."""

    key: str
    type: str
    low: float | int | None = None
    high: float | int | None = None
    log: bool = False
    choices: tuple[Any, ...] = ()


def load_protocol(overrides: Sequence[str] = ()) -> dict[str, Any]:
    """conf/tuning/protocol.yaml with ``key=value`` overrides, as plain data (checked)."""
    base = OmegaConf.load(TUNING_DIR / "protocol.yaml")
    OmegaConf.set_struct(base, True)
    for ov in overrides:
        key, sep, _ = ov.partition("=")
        if not sep:
            raise TuningError("", None, f"{ov}: not a key=value override (see python -m "
                              "experiments tune --help)")
        if OmegaConf.select(base, key, default="__missing__") == "__missing__":
            raise TuningError(key, Typed(ov.partition("=")[2]), "unknown key (allowed: "
                              f"{', '.join(_leaf_keys(base))})")
    try:
        cfg = OmegaConf.merge(base, OmegaConf.from_dotlist(list(overrides)))
    except Exception as exc:  # a value of the wrong type
        raise TuningError("", None, f"bad override ({str(exc).splitlines()[0]})") from None
    data = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(data, dict)
    check_protocol(data)
    return data


def _leaf_keys(node: Any, prefix: str = "") -> list[str]:
    out = []
    for k, v in node.items():
        out += _leaf_keys(v, f"{prefix}{k}.") if OmegaConf.is_dict(v) else [f"{prefix}{k}"]
    return out


def _integer(data: dict[str, Any], key: str, least: int, rule: str) -> None:
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise TuningError(key, value, rule)


def _names(name: Any, key: str, group: str) -> None:
    """``name`` is a config of conf/<group>/."""
    names = sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml"))
    if not isinstance(name, str) or name not in names:
        raise TuningError(key, Typed(str(name)), f"unknown {group} (available: "
                          f"{', '.join(names)})")


def _writable_folder(path: Any, key: str) -> None:
    folder = Path(str(path))
    if folder.exists() and not folder.is_dir():
        raise TuningError(key, Typed(str(path)), "is a file, not a folder")
    problem = unwritable(folder)  # made if missing, and a probe file written
    if problem is not None:
        raise TuningError(key, Typed(str(path)), f"cannot be {problem[0]} ({problem[1]})")


def check_protocol(data: dict[str, Any]) -> None:
    """Every rule of a protocol that does not need an algorithm's space."""
    if data["action"] not in ACTIONS:
        raise TuningError("action", Typed(str(data["action"])),
                          f"must be one of {', '.join(ACTIONS)}")
    for key in ("trials", "budget_evaluations", "jobs"):
        _integer(data, key, 1, "must be a positive integer")
    for key in ("startup_trials", "sampler_seed"):
        _integer(data, key, 0, "must be an integer >= 0")
    score = data["failure_score"]
    if isinstance(score, bool) or not isinstance(score, int | float) or not score > 0:
        raise TuningError("failure_score", score, "must be a number > 0")
    for part in ("train", "test"):
        for key in ("generator_seeds", "run_seeds"):
            seeds = data[part][key]
            if not isinstance(seeds, list) or not all(
                    isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds):
                raise TuningError(f"{part}.{key}", seeds, "must be a list of integers >= 0")
    if not data["train"]["generator_seeds"] or not data["train"]["run_seeds"]:
        raise TuningError("train", data["train"], "needs at least one generator seed and "
                          "one run seed")
    seen = set(data["train"]["generator_seeds"]) & set(data["test"]["generator_seeds"])
    if seen:
        raise TuningError("test.generator_seeds", sorted(seen), "must not be training "
                          "arenas (train.generator_seeds)")
    _names(data["reference_algorithm"], "reference_algorithm", "algorithm")
    arenas = data["test"]["arenas"]
    if not isinstance(arenas, list):
        raise TuningError("test.arenas", arenas, "must be a list of arena names")
    for name in arenas:
        _names(name, "test.arenas", "arena")
    planner = data["planner"]
    try:  # the planner's own rules (as for a run), under the protocol's keys
        PlanSettings(max_steps=planner["max_steps"], distance=planner["distance"])
    except ArgumentError as exc:
        value = Typed(exc.value) if isinstance(exc.value, str) else exc.value
        raise TuningError(f"planner.{exc.name}", value, exc.rule) from None
    # the folders an action writes into: made now, so a bad one fails before any run
    writes = {"tune": ("out", "config_dir"), "test": ("out",)}.get(data["action"], ())
    for key in writes:
        if data[key] is not None:
            _writable_folder(data[key], key)
    if data["action"] == "tune" and not data["algorithm"]:
        raise TuningError("algorithm", None, "missing: the optimiser to tune (e.g. "
                          "algorithm=nsga2; spaces: " + ", ".join(space_names()) + ")")


def space_names() -> list[str]:
    return sorted(p.stem for p in (TUNING_DIR / "space").glob("*.yaml"))


def space_file(algorithm: str) -> Path:
    return TUNING_DIR / "space" / f"{algorithm}.yaml"


def load_space(algorithm: str) -> list[Param]:
    """The search space of ``algorithm`` (conf/tuning/space/<algorithm>.yaml), checked."""
    path = space_file(algorithm)
    if not path.is_file():
        raise TuningError("algorithm", Typed(algorithm), "no search space (available: "
                          f"{', '.join(space_names())})")
    raw = yaml.safe_load(path.read_text()) or {}
    out = []
    for key, spec in raw.items():
        src = str(path)
        if not isinstance(spec, dict) or spec.get("type") not in PARAM_TYPES:
            raise TuningError(str(key), spec, f"needs type: one of {', '.join(PARAM_TYPES)}",
                              src)
        if spec["type"] == "categorical":
            choices = spec.get("choices")
            if not isinstance(choices, list) or not choices:
                raise TuningError(str(key), choices, "needs a non-empty list of choices", src)
            out.append(Param(str(key), "categorical", choices=tuple(choices)))
            continue
        low, high = spec.get("low"), spec.get("high")
        cast = float if spec["type"] == "float" else int
        try:
            low, high = cast(low), cast(high)
        except (TypeError, ValueError):
            raise TuningError(str(key), spec, "needs numbers low and high", src) from None
        log = bool(spec.get("log", False))
        if not low < high or (log and low <= 0):
            raise TuningError(str(key), spec, "needs low < high (and low > 0 with log)", src)
        out.append(Param(str(key), spec["type"], low, high, log))
    return out
