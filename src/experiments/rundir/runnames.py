"""Run directory names: ``<arena>_<algorithm>_seed<seed>`` plus every other overridden key, and
the fronts benchmark's ``<arena>_<algorithm>_e<evaluations>_<distance>_seed<seed>``."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Sequence

from omegaconf import OmegaConf

# Keys that are already in the base name, or that choose overlays rather than values.
NAMED_KEYS = ("arena", "algorithm", "seed", "experiment")
MAX_NAME = 200  # bytes; file systems allow 255


def _key(override: str) -> tuple[str, str] | None:
    key, sep, value = override.lstrip("+~").partition("=")
    if not sep or key in NAMED_KEYS or key.startswith(("hydra.", "hydra/")) or key == "hydra":
        return None
    return key, value


def _safe(text: str) -> str:
    # a value becomes part of one path component
    return text.replace("/", "%2F").replace("\\", "%5C").replace("\0", "")


def suffix(overrides: Iterable[str]) -> str:
    """``_key=value`` for every override but the named ones, sorted by key.

    Keys are shortened to their last component (``planner.distance`` -> ``distance``) unless
    two of the job's keys share it; ``hydra.*`` overrides never appear.
    """
    pairs = sorted(p for p in (_key(str(o)) for o in overrides) if p is not None)
    shorts = [k.rsplit(".", 1)[-1] for k, _ in pairs]
    parts = [f"{s if shorts.count(s) == 1 else k}={_safe(v)}"
             for (k, v), s in zip(pairs, shorts, strict=True)]
    return "".join(f"_{p}" for p in parts)


def run_name(arena: str, algorithm: str, seed: int | str, overrides: Sequence[str] = ()) -> str:
    """The run directory's name (and the recording's id) of one job."""
    name = f"{arena}_{algorithm}_seed{seed}{suffix(overrides)}"
    if len(name.encode("utf-8")) > MAX_NAME:  # keep it a legal, still recognisable name
        digest = hashlib.sha256(name.encode("utf-8")).hexdigest()[:12]
        name = name.encode("utf-8")[:MAX_NAME - 13].decode("utf-8", "ignore") + "_" + digest
    return name


def fronts_job_name(arena: str, algorithm: str, evaluations: int | str, distance: str,
                    seed: int | str) -> str:
    """A fronts job directory's name (conf/fronts.yaml's hydra.sweep.subdir)."""
    return f"{arena}_{algorithm}_e{evaluations}_{distance}_seed{seed}"


def _resolver(arena: str, algorithm: str, seed: int, overrides: Sequence[str]) -> str:
    return run_name(arena, algorithm, seed, list(overrides))


def register_resolver() -> None:
    """``${run_name:arena,algorithm,seed,overrides}`` and ``${fronts_job_name:arena,algorithm,
    evaluations,distance,seed}`` for hydra.sweep.subdir (idempotent)."""
    if not OmegaConf.has_resolver("run_name"):
        OmegaConf.register_new_resolver("run_name", _resolver)
    if not OmegaConf.has_resolver("fronts_job_name"):
        OmegaConf.register_new_resolver("fronts_job_name", fronts_job_name)
