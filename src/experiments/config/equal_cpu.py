"""The equal-CPU budgets: conf/equal_cpu.csv, read by ``budget.equal_cpu`` at composition."""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path

from boxpush.errors import InputError

# conf/ at the repository root (src/experiments/config/equal_cpu.py -> parents[3])
TABLE: Path = Path(__file__).resolve().parents[3] / "conf" / "equal_cpu.csv"
COLUMNS = ("level", "algorithm", "evaluations", "target_cpu_s")
# the config keys as the report names them (flattened): the level, and the budget it sets
LEVEL = "budget.equal_cpu"
EVALUATIONS = "budget.evaluations"


class EqualCpuError(InputError):
    """budget.equal_cpu names no level of the table, or the table has no budget for the
    algorithm at that level (fields: key, value, rule, source)."""


@lru_cache(maxsize=4)
def _read(path: str) -> dict[str, dict[str, int]]:
    """{level: {algorithm: evaluations}} of the committed calibration table."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as exc:
        raise EqualCpuError("budget.equal_cpu", None, f"cannot read the equal-CPU table "
                            f"({exc.strerror})", source=path) from exc
    out: dict[str, dict[str, int]] = {}
    for row in rows:
        try:
            out.setdefault(row["level"], {})[row["algorithm"]] = int(row["evaluations"])
        except (KeyError, TypeError, ValueError) as exc:
            raise EqualCpuError("budget.equal_cpu", None, f"the equal-CPU table needs the "
                                f"columns {', '.join(COLUMNS)} with integer evaluations",
                                source=path) from exc
    return out


def levels(path: Path = TABLE) -> dict[str, dict[str, int]]:
    """Every level of the table: {level: {algorithm name: evaluations per step}}."""
    return _read(str(path))


def equal_cpu_budget(level: str, algorithm: str, path: Path = TABLE) -> int:
    """Evaluations per step that give ``algorithm`` the CPU per step of ``level`` (e.g.
    ``nsga2@10000``: NSGA-II at 10,000 evaluations) on the calibration machine."""
    table = levels(path)
    if level not in table:
        raise EqualCpuError("budget.equal_cpu", level,
                            f"must be one of {', '.join(sorted(table)) or '(none)'} "
                            f"(the levels of {path.name}; benchmarks/cpu_per_step.py makes it)")
    if algorithm not in table[level]:
        raise EqualCpuError("algorithm.name", algorithm,
                            f"has no equal-CPU budget at budget.equal_cpu={level} (the table "
                            f"has {', '.join(sorted(table[level]))}; "
                            "benchmarks/cpu_per_step.py --algorithms measures more)")
    return table[level][algorithm]


def reference_budget(level: str) -> int | None:
    """The reference optimiser's evaluations of a level (``nsga2@10000`` -> 10000): what an
    equal-CPU group's budget is compared at; None for a text without one."""
    _, at, tail = str(level).rpartition("@")
    return int(tail) if at and tail.isdigit() else None


def budget_at(evaluations: Sequence[int], cpu_s: Sequence[float], target_s: float,
              multiple: int = 100) -> int | None:
    """Evaluations at which CPU per step is ``target_s``, given the measured (evaluations,
    median CPU s) points of one optimiser: linear in log CPU against log evaluations between
    the two measured budgets around the target, rounded to the nearest multiple of
    ``multiple`` (whole generations); None when the target is outside the measured range."""
    pts = sorted(zip(evaluations, cpu_s, strict=True))
    t = math.log(target_s)
    for (e0, c0), (e1, c1) in zip(pts, pts[1:], strict=False):
        y0, y1 = math.log(c0), math.log(c1)
        if min(y0, y1) <= t <= max(y0, y1) and y1 != y0:
            x = math.log(e0) + (t - y0) * (math.log(e1) - math.log(e0)) / (y1 - y0)
            return max(multiple, round(math.exp(x) / multiple) * multiple)
    return None


def table_rows(curves: Mapping[str, Mapping[int, float]], reference: str,
               reference_budgets: Sequence[int], multiple: int = 100) -> list[dict[str, object]]:
    """The rows of the calibration table (COLUMNS): for each of the reference optimiser's
    budgets, the level ``<reference>@<budget>`` and every optimiser's equal-CPU budget there
    (``curves``: {algorithm: {evaluations: median CPU s per step}}); an optimiser whose
    measured range does not reach the level is left out of it."""
    rows: list[dict[str, object]] = []
    for level in reference_budgets:
        target = float(curves[reference][level])
        for alg in sorted(curves):
            pts = curves[alg]
            b = level if alg == reference else budget_at(list(pts), list(pts.values()),
                                                         target, multiple)
            if b is not None:
                rows.append({"level": f"{reference}@{level}", "algorithm": alg,
                             "evaluations": b, "target_cpu_s": round(target, 4)})
    return rows


def register_resolver() -> None:
    """``${equal_cpu_budget:level,algorithm}`` for conf/experiment/equal_cpu.yaml."""
    from omegaconf import OmegaConf

    if not OmegaConf.has_resolver("equal_cpu_budget"):
        OmegaConf.register_new_resolver(
            "equal_cpu_budget", lambda level, alg: equal_cpu_budget(str(level), str(alg)))
