"""Sending a sweep to a cluster launcher: its plugin is installed; a re-run sends missing runs."""

from __future__ import annotations

import importlib.util
from collections.abc import Sequence

from boxpush.errors import InputError, Typed

# launcher presets whose plugin is an optional extra: choice -> (module, package, extra)
EXTRAS: dict[str, tuple[str, str, str]] = {
    "ray": ("hydra_plugins.hydra_ray_launcher", "hydra-ray-launcher", "ray"),
    "slurm": ("hydra_plugins.hydra_submitit_launcher", "hydra-submitit-launcher", "slurm"),
    "local_submitit": ("hydra_plugins.hydra_submitit_launcher", "hydra-submitit-launcher",
                       "slurm"),
}
# the resume sweeper: the basic sweeper minus the jobs whose run directory is complete
RESUME = "hydra/sweeper=resume"


def _choice(overrides: Sequence[str], group: str) -> str | None:
    """The last ``group=name`` among the overrides (``+``/``++`` prefixes allowed)."""
    found = None
    for ov in overrides:
        key, sep, value = ov.lstrip("+").partition("=")
        if sep and key == group:
            found = value
    return found


def check_launcher(overrides: Sequence[str]) -> None:
    """Raise InputError (key ``hydra/launcher``) if the chosen preset's plugin is missing.

    Without it Hydra composes the preset (the YAML is in conf/) and then fails with a
    traceback when it instantiates the launcher, after the sweep folder was made.
    """
    choice = _choice(overrides, "hydra/launcher")
    if choice not in EXTRAS:
        return
    module, package, extra = EXTRAS[choice]
    try:
        found = importlib.util.find_spec(module) is not None
    except ImportError:
        found = False
    if not found:
        raise InputError("hydra/launcher", Typed(choice),
                         f'needs {package}, not installed (pip install -e ".[{extra}]")')


def with_resume_sweeper(overrides: Sequence[str]) -> list[str]:
    """Add ``hydra/sweeper=resume`` unless the overrides choose a sweeper themselves."""
    overrides = list(overrides)
    if _choice(overrides, "hydra/sweeper") is None:
        overrides.append(RESUME)
    return overrides


def quiet_worker_restarts() -> None:
    """Silence joblib's "A worker stopped while some jobs were given to the executor".

    With psutil installed, loky restarts a worker whose memory grew by 300 MB since its
    first job (its leak guard; our workers keep lattices and compiled kernels), starts a
    new one and warns. The jobs queued for the old worker run on the new one: nothing is
    lost, but the warning, often the sweep's last line, reads like an error. A worker that
    dies is a different path (experiments.launch.faults).
    """
    import warnings

    warnings.filterwarnings("ignore", category=UserWarning,
                            message="A worker stopped while some jobs were given to the "
                                    "executor")
