"""The group keys of a sweep: the config keys whose values differ between its runs."""

from __future__ import annotations

import json
from typing import Any

from experiments.config.equal_cpu import EVALUATIONS, LEVEL
from experiments.rundir.reading import (
    flatten,  # one flattening for run files and the report
    )

from .naming import natural
from .sweep import (
    NOT_GROUPED,
    NOT_SET,
    Run,
    value_text,
)


def group_keys(runs: list[Run]) -> list[str]:
    """``arena`` and every config key (flattened, dotted) that varies between finished runs,
    apart from the seed, the algorithm's own keys and report.*; arena.* keys only where they
    vary within one arena name."""
    configs = [r.summary.get("config") for r in runs if r.finished and r.summary]
    configs = [c for c in configs if isinstance(c, dict)]
    keys: set[str] = set()
    if len(configs) < 2:
        return ["arena"]
    sections = sorted({k for c in configs for k in c} - set(NOT_GROUPED))
    for sec in sections:
        # most sections are equal in every run: compare them whole before flattening
        first = configs[0].get(sec, NOT_SET)
        if all(c.get(sec, NOT_SET) == first for c in configs):
            continue
        texts = _distinct_texts(c.get(sec, NOT_SET) for c in configs)
        uniq = [json.loads(t) for t in texts]
        flats = [flatten(sec, u) if isinstance(u, dict) else {sec: u} for u in uniq]
        leaves = {k for f in flats for k in f}
        if sec == "arena":
            by_arena: dict[str, list[Any]] = {}
            for c in configs:
                a = c.get("arena")
                name = a.get("name") if isinstance(a, dict) else a
                by_arena.setdefault(str(name), []).append(a)
            by_name = {n: _distinct_texts(v) for n, v in by_arena.items()}
            if not any(len(ts) > 1 for ts in by_name.values()):
                continue
            leaves = set()
            for ts in by_name.values():
                if len(ts) < 2:
                    continue
                fl = [flatten("arena", json.loads(t)) for t in ts]
                for k in {k for f in fl for k in f}:
                    if len({value_text(f.get(k, NOT_SET)) for f in fl}) > 1:
                        leaves.add(k)
            if any(k.startswith("arena.generator") for k in leaves):
                # a generated arena's geometry follows from its generator keys
                leaves -= {f"arena.{k}" for k in ("bounds", "start", "goal", "obstacles")}
            keys |= leaves - {"arena.name"}
            continue
        for k in leaves:
            if len({value_text(f.get(k, NOT_SET)) for f in flats}) > 1:
                keys.add(k)
    if all(_equal_cpu(c) for c in configs):
        # each algorithm's budget follows from budget.equal_cpu (the calibration table): the
        # optimisers of one level are compared with each other, not per evaluation count
        keys.discard(EVALUATIONS)
    return ["arena", *sorted(keys, key=natural)]


def _equal_cpu(config: dict[str, Any]) -> bool:
    """The run was planned at an equal-CPU level (budget.equal_cpu set)."""
    return _config_value(config, LEVEL) not in (NOT_SET, value_text(None))


def _distinct_texts(values: Any) -> set[str]:
    """The distinct JSON texts of the values; a value equal to the one before is not encoded
    again (runs come sorted by name, so equal sections mostly follow each other)."""
    out: set[str] = set()
    last: Any = object()
    for v in values:
        if v is last or v == last:
            continue
        last = v
        out.add(json.dumps(v, sort_keys=True))
    return out


def _config_value(config: Any, key: str) -> str:
    node = config
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return NOT_SET
        node = node[part]
    return value_text(node)
