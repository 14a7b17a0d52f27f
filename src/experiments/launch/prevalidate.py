"""Before anything runs: compose and validate every job a command would start.

A sweep's jobs are expanded as Hydra's basic sweeper expands them, composed (jobs that differ
only in values are copies of a first composition: ``Composer``) and checked by
``experiments.config.validation``; the first bad one is one ``UsageError`` line.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from boxpush.arena import arena_from_mapping, read_arena_file
from boxpush.errors import InputError, Typed
from experiments.config.arenafiles import arena_files, env_searchpath, find_arena_file
from experiments.config.generated import is_generated
from experiments.config.schema import CONF_DIR
from experiments.config.validation import plain_config, validate
from experiments.rundir.progress import duration_text
from experiments.rundir.runnames import run_name

from .messages import UsageError, error_line


def _check_additions(overrides: Sequence[str]) -> None:
    """The schema is fixed: ``+key=`` and ``~key`` may only add or delete Hydra settings."""
    for ov in overrides:
        bare = ov.lstrip("+~")
        if bare.startswith(("hydra.", "hydra/")) or bare.partition("=")[0] == "experiment":
            continue  # Hydra's own settings and the experiment overlays (conf/experiment/)
        if ov.startswith("~"):
            key = ov[1:].partition("=")[0]
            raise UsageError(f"{ov}: cannot delete keys from the config (allowed: setting a "
                             f"value, {key}=VALUE)")
        if ov.startswith("+"):
            key = bare.partition("=")[0]
            raise UsageError(f"{ov}: cannot add keys to the config (allowed: existing keys, "
                             f"e.g. {key}=VALUE if {key} exists; see run --cfg job)")


@dataclass
class Launch:
    """What a validated run command will do."""

    jobs: list[tuple[str, list[str]]]  # (run directory name, the job's overrides)
    output_dir: Path  # the sweep directory (-m) or the run directory, absolute
    searchpath: list[str]  # hydra.searchpath, including $BOXPUSH_ARENA_DIR's roots
    config: dict[str, Any] | None = None  # a single run's plain config (None for -m)


def _compose(overrides: list[str], config_name: str, typed: Sequence[str]) -> Any:
    from hydra import compose

    try:
        return compose(config_name, overrides=overrides, return_hydra_config=True)
    except Exception as exc:  # every composition error becomes one line
        raise UsageError(error_line(exc, typed)) from None


def _value_key(override: str) -> str | None:
    """The key of an override that only sets a value (``budget.evaluations=1000``, ``seed=3``);
    None for a config-group choice, an addition or deletion, or a Hydra setting."""
    key, sep, _ = override.partition("=")
    if (not sep or key.startswith(("+", "~", "hydra")) or "/" in key
            or ("." not in key and key != "seed")):
        return None
    return key


class Composer:
    """Composes the jobs of a sweep, the way Hydra does, faster.

    Jobs that choose the same config groups and set the same keys differ only in values.
    The first such job is composed by Hydra (about 0.3 s); the others are copies of it with
    their values set through OmegaConf, which checks them against the same structured schema
    (about 0.05 s). Anything else, and any value the shortcut cannot set, is composed by
    Hydra, so its error message is Hydra's. No shipped config interpolates a value outside
    ``hydra.`` but a generated arena's geometry, which reads only its own arena node
    (``${generated_arena:...}``), so a copy resolves as a composition would
    (tests/test_hardening.py compares the two on the extended grid). The resume sweeper uses
    it too.
    """

    def __init__(self, compose: Callable[[list[str]], Any]) -> None:
        self.compose = compose  # Hydra's composition of one job's overrides
        self.first: dict[tuple[Any, ...], Any] = {}

    def __call__(self, job: Sequence[str]) -> Any:
        import copy

        from hydra.core.override_parser.overrides_parser import OverridesParser
        from omegaconf import OmegaConf, read_write

        values = [ov for ov in job if _value_key(ov) is not None]
        groups = tuple(ov for ov in job if _value_key(ov) is None)
        kind = (groups, tuple(sorted(str(_value_key(ov)) for ov in values)))
        if kind in self.first:
            try:
                cfg = copy.deepcopy(self.first[kind])
                for o in OverridesParser.create().parse_overrides(values):
                    OmegaConf.update(cfg, o.key_or_group, o.value(), merge=False)
                with read_write(cfg.hydra):  # what the run directory's name is made of
                    cfg.hydra.overrides.task = [ov for ov in job
                                                if not ov.startswith(("hydra.", "hydra/"))]
                return cfg
            except Exception:  # Hydra's composition says it properly
                pass
        cfg = self.compose(list(job))
        self.first.setdefault(kind, cfg)
        return cfg


def _validated(cfg: Any, job: Sequence[str]) -> tuple[str, str]:
    """Validate one composed job; returns its (arena, algorithm) names."""
    try:
        config = plain_config(cfg)
        choices = dict(cfg.hydra.runtime.choices)
        path = find_arena_file(str(choices.get("arena")), list(cfg.hydra.searchpath or []))
        validate(config, choices, overrides=job, arena_file=str(path) if path else None)
    except InputError as exc:
        raise UsageError(exc.line()) from None
    except Exception as exc:  # an OmegaConf error (e.g. a missing value)
        raise UsageError(error_line(exc, job)) from None
    return str(config["arena"]["name"]), str(config["algorithm"]["name"])


def _precheck_arena_files(parsed: Sequence[Any], searchpath: Sequence[str]) -> None:
    """Read every arena file named on the command line with boxpush's own checks.

    Hydra would report a malformed file in its composition terms ("Missing mandatory
    value: name"); this names the file and the key or value instead. The arenas a sweep
    gets from its config (an overlay's sweeper params) are checked by prevalidate.
    """
    for o in parsed:
        if o.key_or_group != "arena" or o.is_delete():
            continue
        names = list(o.sweep_string_iterator()) if o.is_sweep_override() else [o.value()]
        for name in names:
            check_arena_name(str(name), searchpath)


def check_arena_name(name: str, searchpath: Sequence[str]) -> None:
    """Raise InputError if two arena files have the name ``name`` (Hydra would take the first,
    silently) or its file is malformed or names another arena."""

    found = arena_files(name, searchpath)
    if not found:
        return  # Hydra reports an unknown arena with the available ones
    if len(found) > 1:
        raise InputError("arena", Typed(name), "two arena files have this name: "
                         f"{found[0]} and {found[1]} (rename one; Hydra would use the first)")
    path = found[0]
    data = read_arena_file(path)
    if not (isinstance(data, Mapping) and is_generated(data)):  # a generated one: its schema
        arena_from_mapping(data, source=str(path), name=name, check_free=False)
    got = data.get("name")
    if got != name:
        raise InputError("arena.name", got, f"must equal the file's name {name!r}", str(path))


def _searchpath(parsed: Sequence[Any]) -> list[str]:
    """The user's hydra.searchpath entries, then $BOXPUSH_ARENA_DIR's roots."""

    user: list[str] = []
    for o in parsed:
        if o.key_or_group == "hydra.searchpath" and not o.is_sweep_override():
            value = o.value()
            user = [str(v) for v in value] if isinstance(value, list) else [str(value)]
    return user + [e for e in env_searchpath() if e not in user]


def sweep_jobs(overrides: Sequence[str], params: Mapping[str, Any]) -> list[list[str]]:
    """The override lists of a multirun's jobs, as Hydra's basic sweeper expands them."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from .hydra_api import split_sweep

    args = [f"{k}={v}" for k, v in params.items()] + list(overrides)
    return split_sweep(OverridesParser.create().parse_overrides(args))


def _seed_of(job: Sequence[str]) -> str | None:
    for ov in job:
        key, _, value = ov.partition("=")
        if key == "seed":
            if not re.fullmatch(r"\d+", value):
                raise UsageError(f"seed={value}: must be a non-negative integer")
            return value
    return None


VALIDATION_TALK_CONFIGS = 20  # a sweep with this many distinct configs says it validates
COMPOSE_S = 0.15  # [s] composing (Composer) and checking one config, 2-core machine
PROGRESS_EVERY_S = 10.0


def prevalidate(overrides: Sequence[str], multirun: bool, config_name: str = "config",
                typed: Sequence[str] | None = None,
                namer: Callable[[Any, str], str] | None = None) -> Launch:
    """Compose and validate every job a run command would start.

    Raises UsageError with a one-line message on the first bad job, or when two jobs would
    share a run directory. For a multirun, jobs that differ only in ``seed`` are composed
    once (each seed value is still checked). ``typed`` is ``overrides`` as the user typed
    them (before range rewriting), used in messages. ``namer(cfg, seed)`` names a job's
    directory from its composed config (default: experiments.rundir.runnames.run_name).
    """
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser

    overrides = list(overrides)
    typed = list(typed if typed is not None else overrides)
    as_typed = dict(zip(overrides, typed, strict=True))
    _check_additions(typed)
    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except Exception as exc:
        raise UsageError(error_line(exc, typed)) from None
    sweeps = [o for o in parsed if o.is_sweep_override()]
    for o in sweeps:
        if str(o.key_or_group).startswith("hydra"):
            line = as_typed.get(o.input_line, o.input_line)
            raise UsageError(f"{line}: Hydra's settings cannot be swept (quote a value that "
                             "has commas: hydra.sweep.dir='DIR')")
    if sweeps and not multirun:
        line = as_typed.get(sweeps[0].input_line, sweeps[0].input_line)
        raise UsageError(f"{line}: a sweep needs -m (python -m experiments run -m {line})")
    try:
        searchpath = _searchpath(parsed)
        _precheck_arena_files(parsed, searchpath)
    except InputError as exc:
        raise UsageError(exc.line()) from None
    extra = [f"hydra.searchpath=[{','.join(searchpath)}]"] if searchpath else []
    fixed = [o.input_line for o in parsed if not o.is_sweep_override()
             and o.key_or_group != "hydra.searchpath"] + extra
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            base = _compose(fixed, config_name, typed)
            output_dir = Path(str(base.hydra.sweep.dir if multirun else base.hydra.run.dir))
            if not multirun:
                arena, algorithm = _validated(base, typed)
                return Launch(jobs=[(run_name(arena, algorithm, base.seed), overrides)],
                              output_dir=_absolute(output_dir), searchpath=searchpath,
                              config=plain_config(base))
            try:
                jobs = sweep_jobs([o for o in overrides
                                   if not o.startswith("hydra.searchpath=")] + extra,
                                  dict(base.hydra.sweeper.params or {}))
            except Exception as exc:
                raise UsageError(error_line(exc, typed)) from None
            names: dict[tuple[str, ...], tuple[str, str]] = {}
            composed: dict[tuple[str, ...], Any] = {}
            distinct = len({tuple(ov for ov in job if ov.partition("=")[0] != "seed")
                            for job in jobs})
            # checking a config costs about 0.1-0.3 s: a big grid says what it is doing
            talk = distinct >= VALIDATION_TALK_CONFIGS
            if talk:
                print(f"sweep of {len(jobs)} jobs: validating its {distinct} distinct configs "
                      f"(about {duration_text(distinct * COMPOSE_S)})", flush=True)
            t0 = last = time.monotonic()
            compose_job = Composer(lambda job: _compose(job, config_name, typed))
            arenas_checked: set[str] = set()
            baselines: set[str] = set()
            launch: list[tuple[str, list[str]]] = []
            owner: dict[str, list[str]] = {}
            for job in jobs:
                seed = _seed_of(job)
                rest = tuple(ov for ov in job if ov.partition("=")[0] != "seed")
                if rest not in names:
                    cfg = compose_job(job)
                    arena_choice = str(cfg.hydra.runtime.choices.get("arena"))
                    if arena_choice not in arenas_checked:  # e.g. from an overlay's params
                        arenas_checked.add(arena_choice)
                        try:
                            check_arena_name(arena_choice, searchpath)
                        except InputError as exc:
                            raise UsageError(exc.line()) from None
                    names[rest] = _validated(cfg, [as_typed.get(o, o) for o in job])
                    composed[rest] = cfg
                    if talk and time.monotonic() - last >= PROGRESS_EVERY_S:
                        last = time.monotonic()
                        print(f"validated {len(names)} of {distinct} configs "
                              f"({duration_text(last - t0)})", flush=True)
                    baselines.add(str(cfg.report.baseline))
                    seed = seed if seed is not None else str(cfg.seed)
                arena, algorithm = names[rest]
                task = [ov for ov in job if not ov.startswith("hydra.")]
                seed_text = seed if seed is not None else "0"
                name = (run_name(arena, algorithm, seed_text, task) if namer is None
                        else namer(composed[rest], seed_text))
                if name in owner:
                    raise UsageError(
                        f"jobs [{' '.join(owner[name])}] and [{' '.join(task)}] would share the "
                        f"run directory {name}: give them different values")
                owner[name] = task
                launch.append((name, task))
            _check_baseline(overrides, {alg for _, alg in names.values()}, baselines)
            if talk:
                print(f"validated {distinct} configs in {duration_text(time.monotonic() - t0)}; "
                      "starting", flush=True)
    finally:
        GlobalHydra.instance().clear()
    return Launch(jobs=launch, output_dir=_absolute(output_dir), searchpath=searchpath)


def _absolute(path: Path) -> Path:
    """The output directory, absolute and resolved once here (workers may run elsewhere)."""
    return path if path.is_absolute() else Path.cwd() / path


def _check_baseline(overrides: Sequence[str], algorithms: set[str], baselines: set[str]) -> None:
    """A report.baseline the user set must be one of the sweep's algorithms (the default,
    nsga2, may be absent: the report then skips the statistics and says so)."""
    if not any(ov.lstrip("+~").partition("=")[0] == "report.baseline" for ov in overrides):
        return
    for b in sorted(baselines - algorithms):
        raise UsageError(InputError("report.baseline", Typed(b), "must be one of the sweep's "
                                    f"algorithms: {', '.join(sorted(algorithms))}").line())
