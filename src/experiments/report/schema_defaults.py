"""Config keys that runs made before the key existed lack: the schema's default, filled in."""

from __future__ import annotations

import copy
from functools import lru_cache
from typing import Any

from .sweep import NOT_GROUPED, Run

# schema sections without one default for every run: the arena and the algorithm are chosen
# by config groups; report.* is read by experiments.report.families.declared, which already
# takes the schema's default for a run that lacks it
_NO_DEFAULTS = ("arena", *NOT_GROUPED)


@lru_cache(maxsize=1)
def schema_defaults() -> tuple[tuple[tuple[str, ...], Any], ...]:
    """(path, default) of every leaf of the run schema (experiments.config.schema.Config) that
    has a default, outside the arena, the algorithm and the report; path = ("planner",
    "decision"), ..."""
    from omegaconf import OmegaConf

    from experiments.config.schema import Config

    tree = OmegaConf.to_container(OmegaConf.structured(Config), throw_on_missing=False)
    assert isinstance(tree, dict)
    out: list[tuple[tuple[str, ...], Any]] = []

    def walk(path: tuple[str, ...], node: Any) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                walk((*path, str(k)), v)
        elif node != "???":  # MISSING
            out.append((path, node))

    for section, node in tree.items():
        if section not in _NO_DEFAULTS:
            walk((str(section),), node)
    return tuple(out)


def _has(config: dict[str, Any], path: tuple[str, ...]) -> bool:
    node: Any = config
    for part in path:
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return True


def fill_missing_defaults(runs: list[Run]) -> list[Run]:
    """Give a finished run whose config lacks a schema key that another finished run of the
    sweep has the schema's default for it (a run made before the key existed planned as the
    default does), so that a sweep folder mixing runs from before and after a new key forms
    one group per value. Returns the runs changed (their summary's config is a filled copy;
    the stored config_hash is the old one). A key that no run has is left out everywhere, so
    a folder of older runs reads as it always did."""
    configs = [(r, c) for r in runs if r.finished and r.summary
               and isinstance(c := r.summary.get("config"), dict)]
    changed: dict[int, Run] = {}
    for path, default in schema_defaults():
        have = [_has(c, path) for _, c in configs]
        if all(have) or not any(have):
            continue
        for (r, _), present in zip(configs, have, strict=True):
            if present:
                continue
            assert r.summary is not None
            if id(r) not in changed:  # a copy: the summary as read stays as it was
                r.summary = {**r.summary, "config": copy.deepcopy(r.summary["config"])}
                changed[id(r)] = r
            node = r.summary["config"]
            for part in path[:-1]:
                node = node.setdefault(part, {})
                if not isinstance(node, dict):  # a value where the schema has a section
                    break
            else:
                node[path[-1]] = copy.deepcopy(default)
    return list(changed.values())
