"""A Hydra launcher: submitit's local executor with at most ``max_parallel`` jobs at once."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from hydra.core.utils import JobReturn
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig

log = logging.getLogger(__name__)

_ATTEMPTS = 3  # submissions of a job whose local controller died before the task started


class CappedLocalLauncher(Launcher):
    """submitit_local, but a sliding window of ``max_parallel`` jobs instead of all at once.

    submitit's local executor starts every job it is given together (40 jobs on 2 cores
    gave a load average of 32). Here each job is a one-job submission of
    hydra-submitit-launcher's LocalLauncher (the same pickled job, the same run files) and
    ``max_parallel`` threads hand them out, so a finished job frees its slot at once.
    hydra-submitit-launcher is imported only when the launcher is used (plugin discovery
    imports this module in every install).
    """

    def __init__(self, max_parallel: int = 2, **params: Any) -> None:
        if isinstance(max_parallel, bool) or not isinstance(max_parallel, int) \
                or max_parallel < 1:
            from boxpush.errors import InputError

            raise InputError("hydra.launcher.max_parallel", max_parallel,
                             "must be a positive integer")
        self.max_parallel = max_parallel
        self.params = params
        self.inner: Any = None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction,
              config: DictConfig) -> None:
        try:
            from hydra_plugins.hydra_submitit_launcher.submitit_launcher import LocalLauncher
        except ImportError as exc:
            from boxpush.errors import InputError, Typed

            raise InputError("hydra/launcher", Typed("local_submitit"),
                             f"needs hydra-submitit-launcher ({exc.name} is not installed; "
                             "pip install -e '.[slurm]')") from None
        self.inner = LocalLauncher(**self.params)
        self.inner.setup(hydra_context=hydra_context, task_function=task_function,
                         config=config)

    def launch(self, job_overrides: Sequence[Sequence[str]],
               initial_job_idx: int) -> Sequence[JobReturn]:
        jobs = list(job_overrides)
        log.info("submitit local: %d jobs, at most %d at once", len(jobs), self.max_parallel)

        from submitit.core.utils import UncompletedJobError

        def one(i: int) -> JobReturn:
            # submitit's local controller can race its parent on a loaded machine: it opens
            # .submitit/<pid>/..._log.out before the parent has made that folder, and dies
            # before the task starts ("has not produced any output"). Nothing of the run
            # was written then, so the job is simply submitted again.
            for attempt in range(1, _ATTEMPTS + 1):
                try:
                    return self.inner.launch([jobs[i]], initial_job_idx + i)[0]
                except UncompletedJobError as exc:
                    if attempt == _ATTEMPTS or "has not produced any output" not in str(exc):
                        raise
                    log.warning("submitit local: job #%d did not start (attempt %d of %d); "
                                "submitting it again", initial_job_idx + i, attempt, _ATTEMPTS)
            raise AssertionError("unreachable")

        with ThreadPoolExecutor(max_workers=self.max_parallel) as pool:
            return list(pool.map(one, range(len(jobs))))
