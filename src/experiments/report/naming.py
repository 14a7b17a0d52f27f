"""Display names, the order of arenas, algorithms and group values, and file-safe names."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from experiments.config.schema import DEFAULT_BASELINE

# Display names of runs whose config has no algorithm.label (older runs, the reference);
# anything else is shown upper-cased.
METHOD_NAMES: dict[str, str] = {"nsga2": "NSGA-II", "mopso": "MOPSO"}
COLOURS: tuple[str, ...] = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple",
                            "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray")

def method_name(algorithm: str) -> str:
    """Display name of an algorithm without a config label: mopso -> MOPSO, nsga2 -> NSGA-II,
    else upper-cased."""
    return METHOD_NAMES.get(algorithm, algorithm.upper())


@dataclass(frozen=True)
class MethodNames:
    """Display names of a sweep's algorithms: the runs' ``algorithm.label``, else method_name.
    Called like method_name; one is built per report (write_report) and handed down."""

    labels: Mapping[str, str] = field(default_factory=dict)

    def __call__(self, algorithm: str) -> str:
        return self.labels.get(algorithm) or method_name(algorithm)


def natural(s: str) -> tuple[tuple[int, Any], ...]:
    # map2 before map10; ints and strings never compared with each other
    return tuple((0, int(p)) if p.isdigit() else (1, p) for p in re.split(r"(\d+)", s) if p)


def value_key(v: str) -> tuple[Any, ...]:
    """Group values in numeric order when they are numbers (0.05 before 0.1), else natural."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        return (1, natural(str(v)))
    return (0, f) if math.isfinite(f) else (1, natural(str(v)))


def method_key(algorithm: str, baseline: str = DEFAULT_BASELINE) -> tuple[Any, ...]:
    """The baseline first (the paper shows NSGA-II before MOPSO), then by name."""
    return (0 if algorithm == baseline else 1), natural(algorithm)


def safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=-]", "_", text)


def colours(algorithms: list[str]) -> dict[str, str]:
    return {g: COLOURS[i % len(COLOURS)] for i, g in enumerate(algorithms)}


Names = Callable[[str], str]  # algorithm -> display name (a MethodNames, or method_name)
