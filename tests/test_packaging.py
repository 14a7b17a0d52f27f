"""The dependency ranges in pyproject.toml and the exact versions in constraints.txt agree."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]


def _pins() -> dict[str, Version]:
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            assert version, f"constraints.txt: {line!r} is not an exact pin (name==version)"
            pins[canonicalize_name(name)] = Version(version)
    return pins


def _requirements() -> list[Requirement]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    # the Ray extra lives in its own environment (README): it is not part of the lock
    dev = project["optional-dependencies"]["dev"]
    return [Requirement(r) for r in project["dependencies"] + dev]


def _problem(req: Requirement, pins: dict[str, Version]) -> str | None:
    """Why ``pins`` does not fit ``req``, or None."""
    name = canonicalize_name(req.name)
    if name not in pins:
        return f"constraints.txt has no pin for {req.name}"
    if not req.specifier.contains(pins[name], prereleases=True):
        return f"constraints.txt pins {req.name}=={pins[name]}, outside pyproject's {req.specifier}"
    return None


@pytest.mark.parametrize("req", _requirements(), ids=lambda r: r.name)
def test_every_direct_dependency_is_pinned_inside_its_range(req):
    assert _problem(req, _pins()) is None


def test_a_pin_outside_its_range_or_a_missing_pin_is_caught():
    req = next(r for r in _requirements() if r.name == "rerun-sdk")
    pins = _pins()
    # rerun 0.37 has no rerun.chunk: outside the range
    assert "outside pyproject's" in _problem(req, {**pins, "rerun-sdk": Version("0.37.2")})
    assert "no pin for rerun-sdk" in _problem(req, {k: v for k, v in pins.items()
                                                    if k != "rerun-sdk"})
