"""Sweep reports: Table III per group, statistics against a baseline, Tables I/II, figures.

Modules: ``sweep`` (a sweep and its runs as read), ``runs`` (reading run folders),
``runtables`` (their steps.csv and fronts.csv), ``groups`` (the keys that vary), ``tables``,
``stats``, ``figures``, ``markdown``, ``write`` (``write_report``, the entry point),
``naming`` (display names and order), ``command`` (``python -m experiments report``).
"""

from __future__ import annotations

from .markdown import PAPER_TABLE3
from .naming import method_name
from .runs import load_sweep, read_sweep
from .stats import compare
from .sweep import ReportError, Run, Sweep
from .write import ReportResult, write_report

__all__ = ["PAPER_TABLE3", "ReportError", "ReportResult", "Run", "Sweep", "compare",
           "load_sweep", "method_name", "read_sweep", "write_report"]
