"""Generated arenas in the config: the ``generated_arena`` resolver and its consistency check.

``conf/arena/generated.yaml`` sets ``arena.generator_seed`` and ``arena.generator.*`` (the
parameters of ``boxpush.arena_generator.GeneratorParams``) and takes its geometry keys from
``${generated_arena:<key>,${.generator_seed},${.generator}}``: the resolved config, its hash
and summary.json hold the generated walls, obstacles, start and goal like a hand-made
arena's. Only that file has the two generator keys, so no other run's config changes.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

from omegaconf import DictConfig, OmegaConf

from boxpush.arena_generator import GeneratorParams, generate_arena
from boxpush.errors import ArgumentError, InputError

GENERATOR_KEYS = ("generator_seed", "generator")
GEOMETRY_KEYS = ("bounds", "start", "goal", "obstacles")


@functools.lru_cache(maxsize=64)
def _geometry(seed: int, params: tuple[tuple[str, Any], ...]) -> dict[str, Any]:
    return generate_arena(seed, GeneratorParams(**dict(params))).geometry()


def generated_geometry(seed: Any, generator: Mapping[str, Any]) -> dict[str, Any]:
    """The geometry (bounds, start, goal, obstacles) of a generated arena's config keys.

    Raises InputError named ``arena.generator_seed`` or ``arena.generator.<field>``.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError("arena.generator_seed", seed, "must be a non-negative integer")
    values = dict(generator)
    try:
        params = GeneratorParams.from_mapping(values)
        return _geometry(seed, tuple(sorted(params.to_dict().items())))
    except ArgumentError as exc:
        raise exc.renamed(lambda field: f"arena.generator.{field}") from None


def _resolver(key: str, seed: Any, generator: Any) -> Any:
    if isinstance(generator, DictConfig):
        generator = OmegaConf.to_container(generator, resolve=True)
    return generated_geometry(seed, generator)[key]


def register_resolver() -> None:
    """``${generated_arena:key,seed,generator}`` (idempotent)."""
    if not OmegaConf.has_resolver("generated_arena"):
        OmegaConf.register_new_resolver("generated_arena", _resolver)


def is_generated(arena: Mapping[str, Any]) -> bool:
    """Whether an arena node (or arena file's mapping) is a generated arena's."""
    return "generator" in arena or "generator_seed" in arena


def hand_made_form(arena: Mapping[str, Any]) -> dict[str, Any]:
    """A generated arena's node without its generator keys (what ``arena_from_mapping``
    reads), after checking that its geometry is the generator's: a geometry key set on the
    command line is refused in one line. Any other node is returned as it is."""
    arena = dict(arena)
    if not is_generated(arena):
        return arena
    seed, generator = arena.pop("generator_seed", 0), arena.pop("generator", None) or {}
    expected = generated_geometry(seed, generator)
    for key in GEOMETRY_KEYS:
        if _plain(arena.get(key)) != expected[key]:
            raise InputError(f"arena.{key}", arena.get(key), "a generated arena's geometry "
                             "is the generator's: set arena.generator_seed or "
                             "arena.generator.* instead")
    return arena


def _plain(value: Any) -> Any:
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) \
        else value
