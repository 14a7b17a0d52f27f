"""Registry of optimisers: build a pymoo Algorithm from its ``algorithm`` config node.

To add an algorithm ``foo``:

1. write a factory ``def _foo(cfg: Mapping[str, Any]) -> Algorithm`` that reads
   ``cfg["pop_size"]`` (and any keys of its own) and returns a fresh pymoo Algorithm;
2. add ``"foo": _foo`` to ``REGISTRY`` below;
3. add ``conf/algorithm/foo.yaml`` with ``name: foo`` and ``pop_size: 100``; if it has keys
   of its own, add a subclass of ``experiments.config.AlgorithmConfig`` with them, store it
   as ``foo_schema`` in ``experiments.config.register_configs`` and start the YAML with
   ``defaults: [/foo_schema@_here_, _self_]``.

Then ``python -m experiments run algorithm=foo`` works, and ``algorithm=mopso,foo`` sweeps.
The evaluation budget per step (``budget.evaluations``) is imposed by the planner as a
termination on evaluations, so a factory must not set its own termination.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from typing import Any

from pymoo.core.algorithm import Algorithm

AlgorithmFactory = Callable[[Mapping[str, Any]], Algorithm]

# Keys of the algorithm node that are not constructor arguments.
_META_KEYS = ("name",)


def _mopso(cfg: Mapping[str, Any]) -> Algorithm:
    from boxpush.mopso import MOPSO

    kwargs = {k: v for k, v in cfg.items() if k not in _META_KEYS}
    return MOPSO(**kwargs)


def _nsga2(cfg: Mapping[str, Any]) -> Algorithm:
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM

    return NSGA2(pop_size=int(cfg["pop_size"]),
                 crossover=SBX(eta=float(cfg.get("sbx_eta", 15.0)),
                               prob=float(cfg.get("sbx_prob", 0.9))),
                 mutation=PM(eta=float(cfg.get("pm_eta", 20.0))))


REGISTRY: dict[str, AlgorithmFactory] = {
    "mopso": _mopso,
    "mopso_tuned": _mopso,  # the same class with opt-in keys (conf/algorithm/mopso_tuned.yaml)
    "nsga2": _nsga2,
}


def available_algorithms() -> list[str]:
    return sorted(REGISTRY)


def build_algorithm(cfg: Mapping[str, Any]) -> Algorithm:
    """A fresh Algorithm for the config node ``cfg`` (a plain mapping with ``name``).

    Raises ValueError with a one-line ``algorithm.<key>=<value>: ...`` message.
    """
    name = cfg.get("name")
    if name not in REGISTRY:
        raise ValueError(f"algorithm.name={name!r}: unknown (available: "
                         f"{', '.join(available_algorithms())})")
    pop = cfg.get("pop_size")
    if isinstance(pop, bool) or not isinstance(pop, int) or pop < 1:
        raise ValueError(f"algorithm.pop_size={pop!r}: must be a positive integer")
    try:
        return REGISTRY[name](cfg)
    except (TypeError, ValueError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        m = re.match(r"^(\w+) must be (.*), got (.*)$", first)  # MOPSO's argument checks
        if m:
            raise ValueError(f"algorithm.{m.group(1)}={m.group(3)}: must be {m.group(2)}") from None
        raise ValueError(f"algorithm={name}: {first}") from None


def algorithm_factory(cfg: Mapping[str, Any]) -> Callable[[], Algorithm]:
    """A zero-argument factory (what boxpush.plan takes), checked once by building one."""
    build_algorithm(cfg)
    return lambda: build_algorithm(cfg)
