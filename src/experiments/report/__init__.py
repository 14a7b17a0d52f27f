"""Sweep reports: Table III per group, statistics against a baseline, Tables I/II, figures.

Modules: ``runs`` (reading run folders), ``tables``, ``stats``, ``figures``, ``markdown``,
``write`` (``write_report``, the entry point), ``naming`` (display names and order).
"""

from __future__ import annotations

from .markdown import PAPER_TABLE3
from .naming import method_name
from .runs import ReportError, Run, Sweep, load_sweep, read_sweep
from .stats import compare
from .write import ReportResult, write_report

__all__ = ["PAPER_TABLE3", "ReportError", "ReportResult", "Run", "Sweep", "compare",
           "load_sweep", "method_name", "read_sweep", "write_report"]
