"""The sweep directory under any launcher: made absolute before jobs leave, checked after."""

from __future__ import annotations

import json
import os
import re
import shlex
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from .runfiles import FRONTS, STEPS, SUMMARY_KEYS, read_summary

KEY = "hydra.sweep.dir"
SWEEP_JSON = "sweep.json"  # written by the lead's multirun start: the sweep's expected runs
# characters Hydra's override grammar takes unquoted in a value (others need quoting)
_PLAIN = re.compile(r"^[A-Za-z0-9_/\-+.%@:]+$")


class SweepError(RuntimeError):
    """Runs of a finished multirun are not in its sweep directory (one line in ``str``)."""

    def __init__(self, sweep_dir: Path, expected: int, missing: Sequence[str] | int,
                 command: str | None = None) -> None:
        self.sweep_dir = Path(sweep_dir)
        self.expected = expected
        self.missing = missing if isinstance(missing, int) else list(missing)
        self.command = command
        super().__init__(self.line())

    @property
    def n_missing(self) -> int:
        return self.missing if isinstance(self.missing, int) else len(self.missing)

    def line(self) -> str:
        d, n, k = self.sweep_dir, self.expected, self.n_missing
        redo = f"; re-run to redo them: {self.command}" if self.command else ""
        if k >= n:
            return (f"{KEY}={d}: none of the {n} runs is there (no complete <run>/summary.json:"
                    f" the jobs failed or wrote elsewhere; job logs under submitit: "
                    f"{d / '.submitit'}){redo}")
        names = "" if isinstance(self.missing, int) else " (" + ", ".join(
            self.missing[:3]) + (", ..." if k > 3 else "") + ")"
        return f"{KEY}={d}: {k} of {n} runs missing{names}{redo}"


def _override_key(arg: str) -> str | None:
    if "=" not in arg or arg.startswith("-"):
        return None
    return arg.partition("=")[0].lstrip("+")


def quote_value(path: str) -> str:
    """``path`` as a Hydra override value: as is if plain, else single-quoted and escaped."""
    if _PLAIN.match(path):
        return path
    # Hydra's quoted strings: backslashes are literal except before a quote or the end
    body = re.sub(r"(\\*)'", lambda m: m.group(1) * 2 + "\\'", path)
    body = re.sub(r"(\\+)$", lambda m: m.group(1) * 2, body)
    return "'" + body + "'"


# launcher plugins that are optional extras: target prefix -> (module, package, extra)
_EXTRAS = {
    "hydra_plugins.hydra_ray_launcher.": ("hydra_plugins.hydra_ray_launcher",
                                          "hydra-ray-launcher", "ray"),
    "hydra_plugins.hydra_submitit_launcher.": ("hydra_plugins.hydra_submitit_launcher",
                                               "hydra-submitit-launcher", "slurm"),
    "hydra_plugins.boxpush_plugins.capped_local.": ("hydra_plugins.hydra_submitit_launcher",
                                                    "hydra-submitit-launcher", "slurm"),
}


def check_launcher(target: str, choice: str) -> None:
    """Raise InputError (key ``hydra/launcher``) if the chosen launcher's plugin is missing."""
    import importlib.util

    from boxpush.errors import InputError, Typed

    for prefix, (module, package, extra) in _EXTRAS.items():
        if target.startswith(prefix):
            try:
                found = importlib.util.find_spec(module) is not None
            except ImportError:
                found = False
            if not found:
                raise InputError("hydra/launcher", Typed(choice),
                                 f"needs {package}, not installed (pip install -e \".[{extra}]\")")


def _resolve(overrides: Sequence[str], config_name: str) -> str:
    """``hydra.sweep.dir`` as Hydra composes it from the non-sweep overrides, resolved once.

    The chosen launcher is checked too (check_launcher), before anything is written.
    """
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from .config import CONF_DIR

    parsed = OverridesParser.create().parse_overrides(list(overrides))
    fixed = [o.input_line for o in parsed if not o.is_sweep_override()]
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            cfg = compose(config_name, overrides=fixed, return_hydra_config=True)
            check_launcher(str(cfg.hydra.launcher.get("_target_", "")),
                           str(cfg.hydra.runtime.choices.get("hydra/launcher")))
            return str(cfg.hydra.sweep.dir)  # ${now:...} is resolved here, in this process
    finally:
        GlobalHydra.instance().clear()


def absolute_sweep_dir(args: Sequence[str], *, cwd: str | os.PathLike[str] | None = None,
                       config_name: str = "config") -> tuple[list[str], Path]:
    """Rewrite Hydra's argument list so that ``hydra.sweep.dir`` is one absolute literal path.

    Workers on other nodes (or a Ray worker started in another folder) resolve a relative
    path, and re-resolve ``${now:...}``, against their own directory and clock; a literal
    absolute path resolved here, in the launching process, is the same everywhere. The
    user's value (or the config's default ``results/sweeps/${now:...}`` when not given) is
    composed and resolved once, made absolute against ``cwd`` (default: the working
    directory) and put in place of every ``hydra.sweep.dir=`` argument. Returns the new
    argument list and the path. Raises InputError if the chosen launcher is not installed.
    """
    args = list(args)
    overrides = [a for a in args if _override_key(a) is not None]
    resolved = _resolve(overrides, config_name)
    path = Path(os.path.abspath(os.path.join(os.fspath(cwd or os.getcwd()), resolved)))
    new = f"{KEY}={quote_value(str(path))}"
    at = [i for i, a in enumerate(args) if _override_key(a) == KEY]
    if at:
        args[at[-1]] = new
        for i in reversed(at[:-1]):
            del args[i]
    else:
        args.append(new)
    return args, path


def with_resume_sweeper(args: Sequence[str]) -> list[str]:
    """Add ``hydra/sweeper=resume`` (send only the missing runs) unless a sweeper is chosen."""
    args = list(args)
    if not any((_override_key(a) or "").lstrip("~") == "hydra/sweeper" for a in args):
        args.append("hydra/sweeper=resume")
    return args


def resume_command(argv: Sequence[str], sweep_dir: Path) -> str:
    """The command line that re-runs this sweep into ``sweep_dir`` (finishing its runs)."""
    args = [a for a in argv if _override_key(a) != KEY]
    return shlex.join(["python", "-m", "experiments", "run", *args,
                       f"{KEY}={quote_value(str(sweep_dir))}"])


def is_complete_run(run_dir: Path) -> bool:
    """A run directory whose summary.json (written last) has every key, with its CSV files."""
    summary = read_summary(run_dir)
    return (summary is not None and all(k in summary for k in SUMMARY_KEYS)
            and (run_dir / STEPS).is_file() and (run_dir / FRONTS).is_file())


@dataclass(frozen=True)
class SweepCheck:
    """What a finished multirun left in its sweep directory."""

    sweep_dir: Path
    expected: int                     # runs the sweep should have
    found: int                        # complete runs among them (or in the folder)
    missing: tuple[str, ...] | None   # names of missing runs, when sweep.json names them
    command: str | None               # the command that finishes the sweep

    @property
    def ok(self) -> bool:
        return self.found >= self.expected

    def error(self) -> SweepError:
        missing = self.missing if self.missing is not None else self.expected - self.found
        return SweepError(self.sweep_dir, self.expected, missing, self.command)


def check_sweep(sweep_dir: str | os.PathLike[str], expected: int | None = None, *,
                command: str | None = None) -> SweepCheck:
    """Compare a sweep's expected runs with the complete run directories in ``sweep_dir``.

    With ``<sweep_dir>/sweep.json`` (``{"command", "jobs": [{"name", ...}]}``) the runs are
    checked by name; without it, the complete run directories directly under ``sweep_dir``
    are counted against ``expected``. Reads only; ``SweepCheck.ok`` is False when any
    expected run is missing.
    """
    sweep_dir = Path(sweep_dir)
    try:
        meta = json.loads((sweep_dir / SWEEP_JSON).read_text(encoding="utf-8"))
        names = [str(job["name"]) for job in meta["jobs"]]
        command = meta.get("command") or command
    except (OSError, ValueError, KeyError, TypeError):
        names = None
    if names is not None:
        missing = tuple(n for n in names if not is_complete_run(sweep_dir / n))
        return SweepCheck(sweep_dir, len(names), len(names) - len(missing), missing, command)
    if expected is None:
        raise ValueError(f"check_sweep({sweep_dir}): no {SWEEP_JSON}; give expected")
    runs = [p for p in sweep_dir.iterdir() if p.is_dir() and not p.name.startswith(".")] \
        if sweep_dir.is_dir() else []
    found = min(sum(is_complete_run(p) for p in runs), expected)
    return SweepCheck(sweep_dir, expected, found, None, command)
