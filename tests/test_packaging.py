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


@pytest.mark.parametrize("req", _requirements(), ids=lambda r: r.name)
def test_every_direct_dependency_is_pinned_inside_its_range(req):
    pins = _pins()
    name = canonicalize_name(req.name)
    assert name in pins, f"constraints.txt has no pin for {req.name}"
    assert req.specifier.contains(pins[name], prereleases=True), (
        f"constraints.txt pins {req.name}=={pins[name]}, outside pyproject's {req.specifier}")


def test_a_pin_outside_its_range_is_caught():
    # the check above must be able to fail: rerun 0.37 (no rerun.chunk) is outside the range
    req = next(r for r in _requirements() if r.name == "rerun-sdk")
    assert not req.specifier.contains(Version("0.37.2"))
    assert req.specifier.contains(_pins()["rerun-sdk"])
