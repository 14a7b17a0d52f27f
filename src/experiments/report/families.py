"""The families of comparisons: the confirmatory one a config declares, and exploratory ones.

``report.confirmatory`` (conf/config.yaml, an experiment overlay, or the runs' own config)
names the comparisons that test a claim: algorithms (each against the baseline), metrics,
and ``where``, the config values (nested like the config, lists of allowed values) a
group must have. Holm adjusts within that family only. Every other comparison is
exploratory, in the family of its metric ("exploratory: total_time_s"), adjusted there.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

from boxpush.errors import InputError, Typed
from experiments.config.equal_cpu import EVALUATIONS, LEVEL, reference_budget

from .stats import CONFIRMATORY
from .sweep import Sweep, value_text

EXPLORATORY = "exploratory"


@dataclass(frozen=True)
class Confirmatory:
    """A declared family: comparisons of ``algorithms`` x ``metrics`` in matching groups."""

    algorithms: tuple[str, ...]
    metrics: tuple[str, ...]
    where: tuple[tuple[str, tuple[str, ...]], ...]  # dotted key, allowed values as text

    def describe(self) -> str:
        conds = "; ".join(f"{k} in {{{', '.join(v)}}}" for k, v in self.where)
        return (f"{', '.join(self.algorithms)} against the baseline, metrics "
                f"{', '.join(self.metrics)}" + (f", where {conds}" if conds else ""))


def parse(node: Any, known_metrics: Sequence[str]) -> Confirmatory | None:
    """A ``report.confirmatory`` mapping (None: no confirmatory family). InputError names the
    key and what is allowed."""
    if node is None:
        return None
    if not isinstance(node, Mapping):
        raise InputError("report.confirmatory", Typed(node),
                         "must be a mapping with algorithms, metrics and where, or null")
    unknown = set(node) - {"algorithms", "metrics", "where"}
    if unknown:
        raise InputError(f"report.confirmatory.{sorted(unknown)[0]}", Typed(node),
                         "is not a key of report.confirmatory (algorithms, metrics, where)")
    lists: dict[str, tuple[str, ...]] = {}
    for key in ("algorithms", "metrics"):
        value = node.get(key, [])
        if isinstance(value, str) or not isinstance(value, Sequence) or not all(
                isinstance(v, str) for v in value):
            raise InputError(f"report.confirmatory.{key}", Typed(value),
                             "must be a list of names")
        lists[key] = tuple(value)
    bad = [m for m in lists["metrics"] if m not in known_metrics]
    if bad:
        raise InputError("report.confirmatory.metrics", Typed(bad[0]),
                         f"must be among {', '.join(known_metrics)}")
    where = node.get("where") or {}
    if not isinstance(where, Mapping):
        raise InputError("report.confirmatory.where", Typed(where),
                         "must be a mapping of config keys to lists of values")
    conds = []
    for key, allowed in sorted(flatten_where(where).items()):
        values = allowed if isinstance(allowed, list | tuple) else [allowed]
        conds.append((key, tuple(value_text(v) for v in values)))
    return Confirmatory(lists["algorithms"], lists["metrics"], tuple(conds))


def flatten_where(where: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """{"budget": {"evaluations": [10000]}} -> {"budget.evaluations": [10000]}."""
    out: dict[str, Any] = {}
    for k, v in where.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten_where(v, f"{key}."))
        else:
            out[key] = v
    return out


def common_values(sweep: Sweep, keys: Sequence[str]) -> dict[str, str]:
    """For each dotted config key, its value (as text) where every finished run has the same
    one; "arena" is the arena's name. Keys that differ or are missing are left out."""
    out: dict[str, str] = {}
    configs = [(r.summary or {}).get("config") for r in sweep.runs if r.finished]
    configs = [c for c in configs if isinstance(c, dict)]
    for key in keys:
        parts = ["arena", "name"] if key == "arena" else key.split(".")
        seen: set[str] = set()
        for cfg in configs:
            node: Any = cfg
            for part in parts:
                node = node.get(part) if isinstance(node, dict) else None
            if node is None:
                seen.add("\0missing")
                break
            seen.add(value_text(node))
            if len(seen) > 1:
                break
        if len(seen) == 1 and "\0missing" not in seen:
            out[key] = seen.pop()
    return out


def family_function(spec: Confirmatory | None, group_keys: Sequence[str],
                    common: Mapping[str, str]):
    """``row -> family``: CONFIRMATORY for a row the spec matches, else "exploratory: metric".

    A ``where`` key is read from the row's group keys, else from the config every run shares;
    a key that is neither never matches.
    """
    keys = set(group_keys)

    def family_of(row: Mapping[str, Any]) -> str:
        if spec is not None and row["algorithm"] in spec.algorithms and \
                row["metric"] in spec.metrics:
            for key, allowed in spec.where:
                have = value_text(row[key]) if key in keys else common.get(key)
                if have is None and key == EVALUATIONS:
                    have = _level_budget(row, keys, common)
                if have not in allowed:
                    break
            else:
                return CONFIRMATORY
        return f"{EXPLORATORY}: {row['metric']}"

    return family_of


def _level_budget(row: Mapping[str, Any], keys: set[str],
                  common: Mapping[str, str]) -> str | None:
    """An equal-CPU group's budget as a ``where`` condition reads it: its level's reference
    evaluations (``nsga2@10000`` -> 10000), since each optimiser's own evaluations differ."""
    level = row[LEVEL] if LEVEL in keys else common.get(LEVEL)
    budget = reference_budget(level) if isinstance(level, str) else None
    return None if budget is None else value_text(budget)


def _declared_value(sweep: Sweep, key: str, default: Any) -> tuple[Any, str]:
    """``report.<key>`` of the finished runs (the default for runs made before it existed);
    a warning when runs disagree (then the default)."""
    seen: dict[str, Any] = {}
    for r in sweep.runs:
        cfg = (r.summary or {}).get("config") if r.finished else None
        report = cfg.get("report") if isinstance(cfg, dict) else None
        if isinstance(report, dict) and key in report:
            seen.setdefault(json.dumps(report[key], sort_keys=True), report[key])
    if len(seen) > 1:
        return default, f"report.{key} differs between runs; using the default"
    return (next(iter(seen.values())) if seen else default), ""


def declared(sweep: Sweep, known_metrics: Sequence[str]) -> tuple[Confirmatory | None, float]:
    """The confirmatory family and the equivalence margin the runs' config declares.

    Runs made before ``report.confirmatory`` existed get the schema's default (the paper's
    claim). Raises InputError for a malformed declaration or margin.
    """
    from experiments.config.equivalence import DEFAULT_MARGIN
    from experiments.config.schema import ConfirmatoryConfig
    from experiments.config.validation import check_margin

    spec, note = _declared_value(sweep, "confirmatory", asdict(ConfirmatoryConfig()))
    if note:
        sweep.warnings.append(note)
    margin, note = _declared_value(sweep, "equivalence_margin", DEFAULT_MARGIN)
    if note:
        sweep.warnings.append(note)
    check_margin(margin)
    return parse(spec, known_metrics), float(margin)
