"""How long a MOPSO run is: pymoo terminations read as generation and evaluation limits.

The mutation schedule needs the number of generations up front, and the dynamic MOPSO
the evaluation budget it shares between the swarm and its re-evaluations.
"""

from __future__ import annotations

import math

from pymoo.core.termination import Termination
from pymoo.termination.max_eval import MaximumFunctionCallTermination
from pymoo.termination.max_gen import MaximumGenerationTermination


def _limits(termination: Termination | None) -> list[Termination]:
    """Every generation or evaluation limit inside a termination (collections, wrappers)."""
    found: list[Termination] = []

    def walk(t: object, depth: int = 0) -> None:
        if t is None or depth > 5:
            return
        if isinstance(t, (MaximumGenerationTermination, MaximumFunctionCallTermination)):
            found.append(t)
        for name in ("terminations", "criteria"):
            for sub in getattr(t, name, ()) or ():
                walk(sub, depth + 1)
        walk(getattr(t, "termination", None), depth + 1)  # RobustTermination and friends

    walk(termination)
    return found


def max_iter_from_termination(termination: Termination | None, pop_size: int) -> int | None:
    """Total generations a termination allows (the initial swarm counts as generation 1).

    ("n_gen", N) -> N; ("n_eval", N) -> ceil((N - pop_size) / pop_size) + 1; collections and
    pymoo's default terminations -> the smallest of their limits; otherwise None.
    """
    found: list[float] = []
    for t in _limits(termination):
        if isinstance(t, MaximumGenerationTermination) and t.n_max_gen is not None:
            found.append(float(t.n_max_gen))
        elif isinstance(t, MaximumFunctionCallTermination) and t.n_max_evals is not None:
            found.append(math.ceil((t.n_max_evals - pop_size) / pop_size) + 1)
    finite = [f for f in found if math.isfinite(f)]
    return max(int(min(finite)), 1) if finite else None


def max_evals_from_termination(termination: Termination | None) -> int | None:
    """The evaluation budget a termination imposes: the smallest ("n_eval", N), else None."""
    found = [float(t.n_max_evals) for t in _limits(termination)
             if isinstance(t, MaximumFunctionCallTermination) and t.n_max_evals is not None]
    finite = [f for f in found if math.isfinite(f)]
    return int(min(finite)) if finite else None


def swarm_generations(budget: int, pop_size: int, reevaluate: int) -> int:
    """Generations in which the swarm moves (the initial swarm counts) under the dynamic scheme.

    Each generation evaluates pop_size new positions plus up to ``reevaluate`` repository
    members, within ``budget`` evaluations; once fewer than pop_size are left, the rest go to
    re-evaluations only. Assumes the repository holds ``reevaluate`` members (at most as
    many generations otherwise); used for the mutation schedule.
    """
    left, moves = budget - pop_size, 1
    while left >= pop_size:
        left -= pop_size + min(reevaluate, left - pop_size)
        moves += 1
    return moves
