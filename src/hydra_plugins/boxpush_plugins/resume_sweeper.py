"""A Hydra sweeper: the basic sweeper, minus the jobs whose run directory is already complete."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.types import Override

log = logging.getLogger(__name__)


def finished_overrides(sweep_dir: Path) -> set[tuple[str, ...]] | None:
    """The sorted task overrides (``.hydra/overrides.yaml``) of every run folder directly in
    ``sweep_dir`` that holds a summary.json; None when one of them has no readable list
    (then every job must be composed and checked)."""
    from experiments.runfiles import SUMMARY, read_overrides

    found: set[tuple[str, ...]] = set()
    for summary in sweep_dir.glob(f"*/{SUMMARY}"):
        items = read_overrides(summary.parent)
        if items is None:
            return None
        found.add(tuple(sorted(str(i) for i in items)))
    return found


class ResumeSweeper(BasicSweeper):
    """Hydra's basic sweeper (same keys, same job order) that sends only the missing runs.

    Re-running a sweep into its folder after preempted, failed or lost jobs: a job whose
    run directory already holds a complete run of the same resolved config (the test
    ``experiments.app.run`` makes before planning: same config_hash, every file) is not
    sent to the launcher at all, so a Slurm array or a Ray queue holds only the runs left.
    The check composes each job's config in the launching process (as the basic sweeper
    already does to validate it), only when the sweep folder already exists.
    """

    def split_arguments(self, overrides: list[Override],  # type: ignore[override]
                        max_batch_size: int | None) -> list[list[list[str]]]:
        jobs = BasicSweeper.split_arguments(overrides, None)[0]
        assert self.config is not None
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        if sweep_dir.is_dir():
            known = finished_overrides(sweep_dir)
            # composing a job costs about 0.25 s: only the jobs whose overrides match a
            # finished run folder can be complete (a 2,880-job sweep took 12 minutes else)
            todo = [job for job in jobs
                    if (known is not None and tuple(sorted(job)) not in known)
                    or not self._complete(job)]
            if len(todo) < len(jobs):
                log.info("resume: %d of %d runs are complete in %s; sending %d",
                         len(jobs) - len(todo), len(jobs), self.config.hydra.sweep.dir,
                         len(todo))
            jobs = todo
        if not jobs:
            return []
        n = len(jobs) if max_batch_size in (None, -1) else max_batch_size
        return [jobs[i:i + n] for i in range(0, len(jobs), n)]

    def _complete(self, job: list[str]) -> bool:
        from experiments.progress import report_finished
        from experiments.runfiles import complete_summary, config_hash
        from experiments.validation import plain_config

        assert self.hydra_context is not None and self.config is not None
        cfg: Any = self.hydra_context.config_loader.load_sweep_config(self.config, list(job))
        sweep_dir = Path(str(cfg.hydra.sweep.dir))
        out = sweep_dir / str(cfg.hydra.sweep.subdir)
        digest = config_hash(plain_config(cfg))
        done = complete_summary(out, digest, recording=bool(cfg.output.recording))
        if done is None:
            return False
        try:  # counted in the [k/N] progress as a job that ran and skipped would count itself
            line = report_finished(sweep_dir, out.name, done, skipped=True)
        except OSError as exc:
            log.warning("progress not counted in %s: %s", sweep_dir, exc)
            line = None
        if line is not None:
            print(line, flush=True)
        return True
