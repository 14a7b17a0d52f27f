"""Reading a run directory back: summary.json, Hydra's overrides, steps.csv and fronts.csv,
checked (RunFileError names what is wrong)."""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

from .layout import OVERRIDES, SUMMARY, SUMMARY_REQUIRED


def read_summary(run_dir: Path) -> dict[str, Any] | None:
    """The parsed summary.json, or None if it is missing, unreadable or not a JSON object."""
    try:
        data = json.loads((Path(run_dir) / SUMMARY).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def read_overrides(run_dir: Path) -> list[Any] | None:
    """The job's task overrides, Hydra's ``.hydra/overrides.yaml`` (``- arena=map1``), as
    written; None if the file is missing, unreadable or not a YAML list."""
    import yaml

    try:
        items = yaml.safe_load((Path(run_dir) / OVERRIDES).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None
    return items if isinstance(items, list) else None


def flatten(prefix: str, value: Any) -> dict[str, Any]:
    """Nested dicts as one dict of dotted keys under ``prefix`` ("" for none); a leaf as
    {prefix: value}."""
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k in value:
            out.update(flatten(f"{prefix}.{k}" if prefix else str(k), value[k]))
        return out
    return {prefix: value}


def csv_float_kw() -> dict[str, Any]:
    """pandas.read_csv keywords that parse floats exactly (the values written with repr)."""
    import pandas as pd

    # pandas >= 3.1 always parses floats exactly and deprecates the switch; older ones need it
    version = tuple(int(p) for p in re.findall(r"\d+", pd.__version__)[:2])
    return {} if version >= (3, 1) else {"float_precision": "round_trip"}


class RunFileError(ValueError):
    """A run file cannot be used; the message says why (without the path)."""


def first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_summary(data: Any) -> dict[str, Any]:
    """``data`` if it is a usable summary object (SUMMARY_REQUIRED, types), else RunFileError."""
    if not isinstance(data, dict):
        raise RunFileError(f"must be a JSON object, got {type(data).__name__}")
    absent = [k for k in SUMMARY_REQUIRED if k not in data]
    if absent:
        raise RunFileError(f"missing key(s) {', '.join(absent)}")
    for key in ("arena", "algorithm", "status"):
        if not isinstance(data[key], str) or not data[key]:
            raise RunFileError(f"{key}={data[key]!r}: must be a non-empty string")
    for key in ("seed", "steps"):
        if not isinstance(data[key], int) or isinstance(data[key], bool) or data[key] < 0:
            raise RunFileError(f"{key}={data[key]!r}: must be a non-negative integer")
    for key in ("total_energy_J", "total_time_s", "physical_energy_J", "physical_time_s"):
        if not _is_number(data[key]) or not math.isfinite(data[key]):
            raise RunFileError(f"{key}={data[key]!r}: must be a finite number")
    cpu = data.get("planning_cpu_s")
    if cpu is not None and (not _is_number(cpu) or not math.isfinite(cpu) or cpu < 0):
        raise RunFileError(f"planning_cpu_s={cpu!r}: must be a non-negative number or null")
    return data


def load_summary(path: Path) -> dict[str, Any]:
    """A checked summary.json (see check_summary); RunFileError says what is wrong."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise RunFileError(f"cannot be read ({first_line(exc)})") from None
    except json.JSONDecodeError as exc:
        raise RunFileError(f"not valid JSON ({first_line(exc)})") from None
    return check_summary(data)


def check_table(df: pd.DataFrame, required: Iterable[str]) -> pd.DataFrame:
    """``df`` if it has the ``required`` columns, numeric and without gaps, else RunFileError."""
    import pandas as pd

    absent = [c for c in required if c not in df.columns]
    if absent:
        raise RunFileError(f"missing column(s) {', '.join(absent)}")
    for c in required:
        if len(df) == 0:
            df[c] = df[c].astype(float)
        elif not pd.api.types.is_numeric_dtype(df[c]):
            raise RunFileError(f"column {c} is not numeric")
        elif df[c].isna().any():
            raise RunFileError(f"column {c} has empty values")
    return df


def load_table(path: Path, required: Iterable[str]) -> pd.DataFrame:
    """A steps.csv or fronts.csv as written (floats exact), checked by check_table."""
    import pandas as pd

    try:
        df = pd.read_csv(path, **csv_float_kw())
    except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError,
            ValueError) as exc:
        raise RunFileError(f"not a readable CSV ({first_line(exc)})") from None
    return check_table(df, required)
