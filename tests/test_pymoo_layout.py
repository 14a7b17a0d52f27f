"""The guard of MOPSO's fast path (boxpush.mopso.pymoo_private) on pymoo's private layout.

When a pymoo release moves what the fast path relies on, the first test fails and its
message names what moved; the pin in pyproject.toml and the module's tested range agree.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
from pymoo.core.evaluator import Evaluator

from boxpush.mopso import MOPSO, pymoo_private

ROOT = Path(__file__).resolve().parents[1]


def test_pymoos_private_layout_is_where_the_fast_path_expects_it():
    problems = pymoo_private.layout_problems()
    assert not problems, (
        f"pymoo {pymoo_private.PYMOO_VERSION} moved what MOPSO's fast path relies on "
        "(boxpush/mopso/pymoo_private.py): " + "; ".join(problems))


def test_the_tested_range_is_the_pin_in_pyproject():
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    (pin,) = [d.replace(" ", "") for d in deps if d.startswith("pymoo")]
    low, below = (".".join(map(str, v)) for v in (pymoo_private.TESTED_FROM,
                                                   pymoo_private.TESTED_BELOW))
    assert pin == f"pymoo>={low},<{below}"
    assert pymoo_private.version_tested(pymoo_private.PYMOO_VERSION)  # what runs the tests


@pytest.mark.parametrize("version, tested", [
    ("0.6.2", True), ("0.6.2.post1", True), ("0.6.9", True), ("0.6.1.3", False),
    ("0.7.0", False), ("1.0", False), ("dev", False)])
def test_version_check(version, tested):
    assert pymoo_private.version_tested(version) is tested


def test_a_moved_attribute_is_named(monkeypatch):
    # as if pymoo's Individual had gained an attribute the fast path's template lacks
    monkeypatch.delattr(pymoo_private._TEMPLATE, "_dF")
    problems = pymoo_private.layout_problems()
    assert any("['_dF']" in p and "does not set" in p for p in problems), problems


def test_a_changed_evaluator_signature_is_named(monkeypatch):
    def eval(self, problem, pop, skip_already_evaluated=None, evaluate_values_of=None,
             count_evals=True, chunk=None, **kwargs):  # a new parameter
        raise AssertionError("not called")

    monkeypatch.setattr(Evaluator, "eval", eval)
    problems = pymoo_private.layout_problems()
    assert any("Evaluator.eval's parameters" in p and "'chunk'" in p for p in problems)


def test_outside_the_tested_range_mopso_uses_pymoos_public_evaluator(monkeypatch):
    assert type(MOPSO().evaluator) is pymoo_private.ArrayEvaluator
    monkeypatch.setattr(pymoo_private, "FAST", False)
    assert type(MOPSO().evaluator) is Evaluator
