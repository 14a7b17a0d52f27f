"""boxpush.portable_math against numpy's and Python's libm, hand-worked values and C99's rules."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from boxpush import portable_math as pm


def ulps(ours: np.ndarray, ref: np.ndarray) -> float:
    """Largest distance in units of the reference's last place."""
    ours, ref = np.asarray(ours, dtype=float), np.asarray(ref, dtype=float)
    return float(np.max(np.abs(ours - ref) / np.spacing(np.abs(ref))))


RNG = np.random.default_rng(17)


@pytest.mark.parametrize(("ours", "ref", "lo", "hi"), [
    (pm.sin, np.sin, -30.0, 30.0), (pm.cos, np.cos, -30.0, 30.0),
    (pm.sin, np.sin, -1e-6, 1e-6), (pm.cos, np.cos, -1e-6, 1e-6),
    (pm.arccos, np.arccos, -1.0, 1.0), (pm.exp2, np.exp2, -80.0, 80.0),
    (pm.log, np.log, 1e-300, 1e300),
])
def test_within_one_ulp_of_numpy(ours, ref, lo, hi):
    x = RNG.uniform(lo, hi, 200_000)
    if ref is np.log:
        x = np.exp(RNG.uniform(-690, 690, 200_000))
    assert ulps(ours(x), ref(x)) <= 1.0


def test_atan2_within_one_ulp_over_quadrants_and_scales():
    y = RNG.normal(size=200_000) * np.exp(RNG.uniform(-20, 20, 200_000))
    x = RNG.normal(size=200_000) * np.exp(RNG.uniform(-20, 20, 200_000))
    assert ulps(pm.arctan2(y, x), np.arctan2(y, x)) <= 1.0


def test_power_is_accurate_for_the_operators_exponents():
    # SBX and PM raise values in (0, 2] to eta + 1, 1 / (eta + 1) and -(eta + 1)
    base = RNG.uniform(1e-6, 2.0, 200_000)
    for eta in (15.0, 20.0):
        for e in (eta + 1, 1 / (eta + 1), -(eta + 1)):
            got, want = pm.power(base, e), np.power(base, e)
            assert np.max(np.abs(got / want - 1)) < 1e-13, e


def test_hand_worked_values():
    assert pm.sin1(0.0) == 0.0 and pm.cos1(0.0) == 1.0
    assert abs(pm.sin1(math.pi / 6) - 0.5) <= 1e-16
    assert abs(pm.cos1(math.pi / 3) - 0.5) <= 2e-16
    assert abs(pm.sin1(math.pi / 2) - 1.0) <= 1e-16
    assert pm.exp2_1(-64.0) == 2.0 ** -64 and pm.exp2_1(10.0) == 1024.0
    assert abs(pm.exp2_1(0.5) - math.sqrt(2.0)) <= 2.3e-16  # within an ulp
    assert pm.acos1(1.0) == 0.0 and pm.acos1(-1.0) == math.pi and pm.acos1(0.0) == math.pi / 2
    assert pm.atan2_1(1.0, 1.0) == math.pi / 4 and pm.atan2_1(-1.0, -1.0) == -3 * math.pi / 4
    assert pm.pow1(2.0, 10.0) == 1024.0 and pm.pow1(9.0, 0.5) == 3.0
    assert pm.pow1(-2.0, 3.0) == -8.0 and math.isnan(pm.pow1(-2.0, 0.5))
    assert pm.log1(1.0) == 0.0 and abs(pm.log1(math.e) - 1.0) <= 2.3e-16


def test_c99_special_values():
    inf, nan = math.inf, math.nan
    for y, x in [(0.0, 0.0), (-0.0, 0.0), (0.0, -0.0), (-0.0, -0.0), (1.0, 0.0), (-1.0, -0.0),
                 (inf, 1.0), (-inf, -1.0), (inf, inf), (inf, -inf), (-inf, inf), (1.0, inf),
                 (1.0, -inf), (-1.0, -inf), (nan, 1.0), (1.0, nan), (1e300, 1e-300),
                 (1e-300, -1e300)]:
        ours, ref = pm.atan2_1(y, x), math.atan2(y, x) if not (y != y or x != x) else nan
        assert (math.isnan(ours) and math.isnan(ref)) or (
            ours == ref and math.copysign(1, ours) == math.copysign(1, ref)), (y, x, ours, ref)
    assert math.copysign(1, pm.sin1(-0.0)) < 0
    assert math.isnan(pm.sin1(inf)) and math.isnan(pm.cos1(nan)) and math.isnan(pm.acos1(1.5))
    assert pm.exp2_1(inf) == inf and pm.exp2_1(-inf) == 0.0 and pm.exp2_1(2000.0) == inf
    assert pm.exp2_1(-1074.0) == 5e-324 and pm.exp2_1(-1080.0) == 0.0
    assert pm.log1(0.0) == -inf and math.isnan(pm.log1(-1.0)) and pm.log1(inf) == inf
    assert pm.pow1(0.0, 2.0) == 0.0 and pm.pow1(0.0, -1.0) == inf and pm.pow1(nan, 0.0) == 1.0


def test_ufuncs_broadcast_and_match_the_scalar_kernels():
    x = RNG.uniform(-5, 5, (7, 3))
    assert pm.sin(x).shape == (7, 3)
    assert pm.sin(x)[2, 1] == pm.sin1(x[2, 1]) and pm.cos(x)[4, 0] == pm.cos1(x[4, 0])
    assert pm.arctan2(x, x[:1]).shape == (7, 3)
    assert pm.exp2(np.float64(3.0)) == 8.0


def test_large_arguments_fall_back_to_libm():
    # above 2^20 pi/2 the reduction is libm's (the model never gets there)
    assert pm.sin1(1e7) == math.sin(1e7) and pm.cos1(-3e9) == math.cos(-3e9)


def test_standard_normal_is_normal_and_seeded():
    a = pm.standard_normal(np.random.default_rng(3), 100_001)
    b = pm.standard_normal(np.random.default_rng(3), 100_001)
    assert a.shape == (100_001,) and np.array_equal(a, b)
    assert abs(a.mean()) < 0.02 and abs(a.std() - 1) < 0.02
    assert stats.kstest(a, "norm").pvalue > 1e-3  # seeded: not flaky
    assert pm.standard_normal(np.random.default_rng(3), 1).shape == (1,)
