"""Hydra callback that writes the sweep's report when a multirun ends."""

from __future__ import annotations

import logging
import sys
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

log = logging.getLogger(__name__)


class ReportCallback(Callback):
    """``on_multirun_end``: experiments.report.write_report(hydra.sweep.dir).

    A failing report never fails the sweep (the runs are written and complete); it is logged
    and can be redone with ``python -m experiments report DIR``.
    """

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(str(config.hydra.sweep.dir))
        from experiments.report import ReportError, write_report

        try:
            result = write_report(sweep_dir)
        except Exception as exc:  # the runs are complete; never fail the sweep
            line = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            if not isinstance(exc, ReportError):
                log.exception("report of %s failed", sweep_dir)
            log.error("report of %s not written: %s", sweep_dir, line)
            print(f"error: report of {sweep_dir}: {line} (redo: python -m experiments report "
                  f"{sweep_dir})", file=sys.stderr)
            return
        for w in result.warnings:
            log.warning("report: %s", w)
        log.info("report of %s: %d files (%s)", sweep_dir, len(result.files),
                 ", ".join(Path(f).name for f in result.files))
