"""Build a pymoo Algorithm from its ``algorithm`` config node (``_target_`` + instantiate).

Every ``conf/algorithm/<name>.yaml`` holds ``_target_`` (the Algorithm class), ``name`` (the
config name, used in run directory names), ``label`` (the display name in tables),
``pop_size`` and the class's own options; nested ``_target_`` nodes (operators) are
instantiated too. Adding a pymoo algorithm is one YAML file, for example::

    # conf/algorithm/spea2.yaml
    _target_: pymoo.algorithms.moo.spea2.SPEA2
    name: spea2
    label: SPEA2
    pop_size: 100

Then ``python -m experiments run algorithm=spea2`` works and ``algorithm=mopso,spea2``
sweeps. A typed schema (a subclass of ``experiments.config.schema.AlgorithmConfig`` stored as
``<name>_schema``, first in the YAML's defaults) is optional; it makes a mistyped key or
a wrong type fail at composition. The evaluation budget per step (``budget.evaluations``)
is imposed by the planner as a termination on evaluations, so an algorithm config must not
set its own termination.
"""

from __future__ import annotations

import copy
import functools
import inspect
from collections.abc import Callable, Mapping
from typing import Any

from pymoo.core.algorithm import Algorithm

from boxpush.errors import ArgumentError, InputError, Typed

# Keys of the algorithm node that are not constructor arguments.
META_KEYS = ("name", "label")


def _constructor_kwargs(cfg: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in cfg.items() if k not in META_KEYS}


def _check_options(target: Any, kwargs: Mapping[str, Any], name: str) -> None:
    """Reject a key the class does not take (one line) instead of a TypeError traceback."""
    try:
        params = inspect.signature(target).parameters
    except (TypeError, ValueError):  # a builtin or C class: let the call decide
        return
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        # pymoo passes **kwargs up to Algorithm, which ignores unknown ones: be strict here
        known = set(params)
        for cls in getattr(target, "__mro__", ())[1:]:
            init = cls.__dict__.get("__init__")
            if init is not None:
                known |= set(inspect.signature(init).parameters)
        known -= {"self", "kwargs", "args"}
    else:
        known = set(params) - {"self"}
    for key in kwargs:
        if key != "_target_" and key not in known:
            raise InputError(f"algorithm.{key}", kwargs[key],
                             f"not an option of {target.__module__}.{target.__qualname__} "
                             f"(algorithm={name})")


def algorithm_partial(cfg: Mapping[str, Any]) -> functools.partial:
    """``hydra.utils.instantiate(node, _partial_=True)``: the class with its options bound.

    Raises InputError (key ``algorithm.<key>``) for a missing ``_target_``, an unknown class
    or option, or an operator that cannot be built.
    """
    from hydra.errors import InstantiationException
    from hydra.utils import get_class, instantiate

    name = cfg.get("name")
    target = cfg.get("_target_")
    if not isinstance(target, str) or not target:
        raise InputError("algorithm._target_", target,
                         f"must name a pymoo Algorithm class (algorithm={name})")
    try:
        cls = get_class(target)
    except Exception:  # Hydra raises several kinds for an unimportable path
        raise InputError("algorithm._target_", Typed(target),
                         "no such class (give its full import path)") from None
    if not (isinstance(cls, type) and issubclass(cls, Algorithm)):
        raise InputError("algorithm._target_", Typed(target),
                         "must be a pymoo.core.algorithm.Algorithm subclass")
    pop = cfg.get("pop_size")
    if isinstance(pop, bool) or not isinstance(pop, int) or pop < 1:
        raise InputError("algorithm.pop_size", pop, "must be a positive integer")
    kwargs = _constructor_kwargs(cfg)
    _check_options(cls, kwargs, str(name))
    try:
        return instantiate(kwargs, _partial_=True)
    except InstantiationException as exc:
        cause = exc.__cause__
        if isinstance(cause, InputError):
            raise cause from None
        raise InputError("algorithm", Typed(str(name)),
                         f"an option could not be built ({type(cause or exc).__name__})") from None


def build_algorithm(cfg: Mapping[str, Any]) -> Algorithm:
    """A fresh Algorithm for the config node ``cfg`` (a plain mapping).

    Raises InputError (``algorithm.<key>=<value>: <rule>``) for a bad option.
    """
    return algorithm_factory(cfg)()


def algorithm_factory(cfg: Mapping[str, Any]) -> Callable[[], Algorithm]:
    """A zero-argument factory (what boxpush.plan takes), checked once by building one.

    Each call deep-copies the partial so that every step gets fresh operator objects too.
    """
    part = algorithm_partial(cfg)

    def factory() -> Algorithm:
        return copy.deepcopy(part)()

    try:
        factory()  # the constructor's own argument checks (e.g. MOPSO's) run now
    except ArgumentError as exc:  # it names its parameter: the config key is algorithm.<it>
        raise exc.renamed(lambda name: f"algorithm.{name}") from None
    return factory


def algorithm_label(cfg: Mapping[str, Any]) -> str:
    """The display name for tables: ``label``, else the upper-cased config name."""
    label = cfg.get("label")
    return str(label) if label else str(cfg.get("name", "?")).upper()


def algorithm_config(name: str, overrides: list[str] | None = None) -> dict[str, Any]:
    """The composed ``algorithm`` node of ``conf/algorithm/<name>.yaml`` as a plain dict."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    from .schema import CONF_DIR

    was = GlobalHydra.instance().is_initialized()
    if was:  # inside a running app: compose with its search path
        cfg = compose("config", overrides=[f"algorithm={name}", *(overrides or [])])
    else:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            cfg = compose("config", overrides=[f"algorithm={name}", *(overrides or [])])
    node = OmegaConf.to_container(cfg.algorithm, resolve=True)
    assert isinstance(node, dict)
    return node
