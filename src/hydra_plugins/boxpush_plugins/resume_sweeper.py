"""A Hydra sweeper: the basic sweeper, minus the jobs whose run directory is already complete."""

from __future__ import annotations

import contextlib
import io
import logging
import sys
from pathlib import Path
from typing import Any

from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override

from experiments.launch.hydra_api import BasicSweeper, split_sweep

log = logging.getLogger(__name__)


def finished_overrides(sweep_dir: Path) -> set[tuple[str, ...]] | None:
    """The sorted task overrides (``.hydra/overrides.yaml``) of every run folder directly in
    ``sweep_dir`` that holds a summary.json; None when one of them has no readable list
    (then every job must be composed and checked)."""
    from experiments.rundir.layout import SUMMARY
    from experiments.rundir.reading import read_overrides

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
    ``experiments.run.app.run`` makes before planning: same config_hash, every file) is not
    sent to the launcher at all, so a Slurm array or a Ray queue holds only the runs left.
    The check composes each job's config in the launching process (as the basic sweeper
    already does to validate it), only when the sweep folder already exists.
    """

    _composer: Any = None  # launch.prevalidate.Composer, made on the first completeness check
    # set by ``python -m experiments run -m --replace``: a run folder holding a complete run
    # of another config is run again (its old files replaced); refused otherwise
    replace: bool = False
    _conflicts: list[tuple[Path, list[str]]]

    def sweep(self, arguments: list[str]) -> Any:
        """The basic sweeper's loop; a killed worker or a full disk ends it as a SweepFault
        (a BaseException: the launching command ends it like Ctrl-C, in one line)."""
        from hydra.core.utils import JobStatus
        from omegaconf import OmegaConf

        from experiments.launch.faults import fault_of

        assert self.config is not None and self.launcher is not None
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        overrides = parser.parse_overrides([*self._parse_config(), *arguments])
        self.overrides = self.split_arguments(overrides, self.max_batch_size)
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        sweep_dir.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
        returns: list[Any] = []
        initial_job_idx = 0
        while not self.is_done():
            batch = self.get_job_batch()
            try:
                results = self.launcher.launch(batch, initial_job_idx=initial_job_idx)
            except Exception as exc:
                fault = fault_of(exc)
                if fault is None:
                    raise
                raise fault from exc
            for r in results:
                if r.status != JobStatus.FAILED:
                    continue
                said = io.StringIO()  # Hydra's "Error executing job" line: only for a bug
                try:
                    with contextlib.redirect_stderr(said):
                        _ = r.return_value  # raises the job's exception
                except Exception as exc:
                    fault = fault_of(exc)
                    if fault is None:
                        sys.stderr.write(said.getvalue())
                        raise
                    raise fault from exc
            initial_job_idx += len(batch)
            returns.append(results)
        return returns

    def validate_batch_is_legal(self, batch: Any) -> None:
        """Not again: ``python -m experiments`` composed and validated every distinct job
        before the sweep started (Hydra's check composes every job, 0.3 s each: 14 minutes
        before the first run of the 2,880-job extended grid)."""

    def split_arguments(self, overrides: list[Override],  # type: ignore[override]
                        max_batch_size: int | None) -> list[list[list[str]]]:
        jobs = split_sweep(overrides)
        assert self.config is not None
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        if sweep_dir.is_dir():
            known = finished_overrides(sweep_dir)
            # composing a job costs about 0.25 s: only the jobs whose overrides match a
            # finished run folder can be complete (a 2,880-job sweep took 12 minutes else)
            self._conflicts = []
            todo = [job for job in jobs
                    if (known is not None and tuple(sorted(job)) not in known)
                    or not self._complete(job)]
            if self._conflicts and not self.replace:
                from experiments.launch.faults import SweepRefused

                out, differ = self._conflicts[0]
                shown = ", ".join(differ[:6]) + (f" and {len(differ) - 6} more"
                                                 if len(differ) > 6 else "")
                raise SweepRefused(
                    f"hydra.sweep.dir={sweep_dir}: {len(self._conflicts)} run folder(s) hold a "
                    f"complete run of another config (first: {out.name}, differs in: "
                    f"{shown or 'its hash'}); choose another folder, delete those runs, or "
                    "pass --replace")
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
        from experiments.config.validation import plain_config
        from experiments.rundir.checksums import (
            complete_summary,
            config_hash,
            damaged_files,
            other_config_run,
        )
        from experiments.rundir.progress import report_finished

        assert self.hydra_context is not None and self.config is not None
        if self._composer is None:
            from experiments.launch.prevalidate import Composer

            context, master = self.hydra_context, self.config
            self._composer = Composer(
                lambda overrides: context.config_loader.load_sweep_config(master, overrides))
        cfg: Any = self._composer(list(job))
        sweep_dir = Path(str(cfg.hydra.sweep.dir))
        out = sweep_dir / str(cfg.hydra.sweep.subdir)
        digest = config_hash(plain_config(cfg))
        recording = bool(cfg.output.recording)
        done = complete_summary(out, digest, recording=recording)
        if done is None:
            differ = other_config_run(out, plain_config(cfg))
            if differ is not None:  # never replaced unless the user asked (--replace)
                self._conflicts.append((out, differ))
                return False
            damaged = damaged_files(out, recording=recording)
            if damaged:
                log.warning("resume: %s in %s differ(s) from the checksum in its summary.json;"
                            " running it again", ", ".join(damaged), out)
            return False
        try:  # counted in the [k/N] progress as a job that ran and skipped would count itself
            line = report_finished(sweep_dir, out.name, done, skipped=True)
        except OSError as exc:
            log.warning("progress not counted in %s: %s", sweep_dir, exc)
            line = None
        if line is not None:
            print(line, flush=True)
        return True
