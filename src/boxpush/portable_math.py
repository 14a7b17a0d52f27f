"""Elementary functions (sin, cos, atan2, acos, exp2, log, pow) whose bits do not depend on the CPU.

numpy picks its float64 kernels for sin, cos and exp by the CPU's vector instructions
(AVX2, AVX-512) and, on AVX-512, also those of arctan2, arccos, exp2 and power (Intel's
SVML): each is accurate to about an ulp, but the last bits differ between machines, and a
last bit is enough to change a chosen move and so a whole trajectory. glibc's libm, which
numba's ``math.sin`` calls, chooses between an FMA and a plain build by the CPU too. These
are the model's own instead: the algorithms of FreeBSD's msun (Sun's fdlibm, as musl has
them), written with +, -, *, / and sqrt only, in a fixed order. numba compiles them
without fast-math, so LLVM neither reassociates nor fuses a multiply-add, and IEEE 754
rounds each of those operations the same way on every machine: the same input gives the
same bits on every x86-64 CPU and on arm64 (tests/test_portable_math.py checks accuracy
against numpy's, which is within an ulp or two).

Differences from msun, all deterministic: the argument reduction of sin and cos always
runs its second step (it is exact either way, and needs no exponent bits), and goes to
libm's for |x| > 2^20 pi/2 (never reached by the model, whose headings stay within a few
turns); acos splits sqrt((1 - x) / 2) by Veltkamp's method instead of clearing the low
word; pow is exp2(y log2 x) computed from a msun log, accurate to about |y log2 x| ulps
(1e-14 for the evolutionary operators' exponents), not msun's correctly rounded pow.

Scalar kernels (``sin1``, ``cos1``, ``atan2_1``, ``acos1``, ``exp2_1``, ``log1``, ``pow1``)
are for other compiled code; ``sin``, ``cos``, ``arctan2``, ``arccos``, ``exp2``, ``log``
and ``power`` are numpy ufuncs (broadcasting, scalars, ``out=``) built from them, and
``standard_normal`` draws normal variates with them (for the noise model).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, vectorize

_F8 = ["float64(float64)"]
_F8F8 = ["float64(float64, float64)"]

# --- sin and cos: msun k_sin.c, k_cos.c, e_rem_pio2.c ---------------------------------------
S1, S2, S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
S4, S5, S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
C1, C2, C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
C4, C5, C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
TOINT = 6755399441055744.0  # 1.5 * 2^52: adding and subtracting it rounds to an integer
INVPIO2 = 6.36619772367581382433e-01
PIO2_1, PIO2_1T = 1.57079632673412561417e+00, 6.07710050650619224932e-11
PIO2_2, PIO2_2T = 6.07710050630396597660e-11, 2.02226624879595063154e-21
PIO2_3, PIO2_3T = 2.02226624871116645580e-21, 8.47842766036889956997e-32
PIO4_HI = 0.785398185253143310546875  # msun's |x| <= pi/4 test on the high word (0x3fe921fb)
MEDIUM = 1647099.3291652855  # 2^20 pi/2: above it msun needs its multi-word reduction
_CACHE = True


@njit(inline="always", cache=_CACHE)
def _ksin(x, y, iy):
    """sin(x + y) for |x| <= pi/4, y the tail of x (iy = 0: y is 0)."""
    z = x * x
    w = z * z
    r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6)
    v = z * x
    if iy == 0:
        return x + v * (S1 + z * r)
    return x - ((z * (0.5 * y - v * r) - y) - v * S1)


@njit(inline="always", cache=_CACHE)
def _kcos(x, y):
    """cos(x + y) for |x| <= pi/4, y the tail of x."""
    z = x * x
    w = z * z
    r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


@njit(inline="always", cache=_CACHE)
def _rem_pio2(x):
    """x = n pi/2 + (y0 + y1) with |y0 + y1| <= pi/4 (about), for |x| <= 2^20 pi/2."""
    fn = (x * INVPIO2 + TOINT) - TOINT
    n = int(fn)
    r = x - fn * PIO2_1  # exact: fn has at most 21 bits, PIO2_1 33
    w = fn * PIO2_1T
    # msun's second step, taken always (it only adds bits of pi/2): good to 118 bits
    t = r
    w = fn * PIO2_2
    r = t - w
    w = fn * PIO2_2T - ((t - r) - w)
    y0 = r - w
    if abs(y0) < abs(x) * 1.7763568394002505e-15:  # 2^-49: a rare deep cancellation
        t = r
        w = fn * PIO2_3
        r = t - w
        w = fn * PIO2_3T - ((t - r) - w)
        y0 = r - w
    y1 = (r - y0) - w
    return n, y0, y1


@njit(cache=_CACHE)
def sin1(x):
    """sin(x) of one float64."""
    ax = abs(x)
    if ax <= PIO4_HI:
        if ax < 1.4901161193847656e-08:  # 2^-26: sin x = x to the last bit
            return x
        return _ksin(x, 0.0, 0)
    if not ax <= MEDIUM:  # NaN, inf or huge (never in the model): libm's
        return math.sin(x)
    n, y0, y1 = _rem_pio2(x)
    q = n & 3
    if q == 0:
        return _ksin(y0, y1, 1)
    if q == 1:
        return _kcos(y0, y1)
    if q == 2:
        return -_ksin(y0, y1, 1)
    return -_kcos(y0, y1)


@njit(cache=_CACHE)
def cos1(x):
    """cos(x) of one float64."""
    ax = abs(x)
    if ax <= PIO4_HI:
        if ax < 7.450580596923828e-09:  # 2^-27: cos x = 1 to the last bit
            return 1.0
        return _kcos(x, 0.0)
    if not ax <= MEDIUM:
        return math.cos(x)
    n, y0, y1 = _rem_pio2(x)
    q = n & 3
    if q == 0:
        return _kcos(y0, y1)
    if q == 1:
        return -_ksin(y0, y1, 1)
    if q == 2:
        return -_kcos(y0, y1)
    return _ksin(y0, y1, 1)


# --- atan and atan2: msun s_atan.c, e_atan2.c -------------------------------------------------
ATANHI = (4.63647609000806093515e-01, 7.85398163397448278999e-01,
          9.82793723247329054082e-01, 1.57079632679489655800e+00)
ATANLO = (2.26987774529616870924e-17, 3.06161699786838301793e-17,
          1.39033110312309984516e-17, 6.12323399573676603587e-17)
AT0, AT1, AT2 = 3.33333333333329318027e-01, -1.99999999998764832476e-01, 1.42857142725034663711e-01
AT3, AT4, AT5 = -1.11111104054623557880e-01, 9.09088713343650656196e-02, -7.69187620504482999495e-02
AT6, AT7, AT8 = 6.66107313738753120669e-02, -5.83357013379057348645e-02, 4.97687799461593236017e-02
AT9, AT10 = -3.65315727442169155270e-02, 1.62858201153657823623e-02
PI, PI_LO = 3.1415926535897931160e+00, 1.2246467991473531772e-16


@njit(inline="always", cache=_CACHE)
def _atan(x):
    """atan(x) of a finite or infinite float64 (msun's ranges are exact binary fractions)."""
    ax = abs(x)
    if ax >= 7.378697629483821e+19:  # 2^66: atan is pi/2 to the last bit
        z = ATANHI[3]
        return -z if x < 0 else z
    if ax < 0.4375:
        if ax < 7.450580596923828e-09:  # 2^-27
            return x
        idx = -1
        t = x
    elif ax < 1.1875:
        if ax < 0.6875:
            idx = 0
            t = (2.0 * ax - 1.0) / (2.0 + ax)
        else:
            idx = 1
            t = (ax - 1.0) / (ax + 1.0)
    elif ax < 2.4375:
        idx = 2
        t = (ax - 1.5) / (1.0 + 1.5 * ax)
    else:
        idx = 3
        t = -1.0 / ax
    z = t * t
    w = z * z
    s1 = z * (AT0 + w * (AT2 + w * (AT4 + w * (AT6 + w * (AT8 + w * AT10)))))
    s2 = w * (AT1 + w * (AT3 + w * (AT5 + w * (AT7 + w * AT9))))
    if idx < 0:
        return t - t * (s1 + s2)
    z = ATANHI[idx] - ((t * (s1 + s2) - ATANLO[idx]) - t)
    return -z if x < 0 else z


@njit(cache=_CACHE)
def atan2_1(y, x):
    """atan2(y, x) of two float64, with C99's signed zeros and infinities."""
    if x != x or y != y:
        return x + y
    neg_y = math.copysign(1.0, y) < 0
    neg_x = math.copysign(1.0, x) < 0
    if y == 0.0:
        if not neg_x:
            return y  # +-0
        return -PI if neg_y else PI
    if x == 0.0:
        return -ATANHI[3] if neg_y else ATANHI[3]
    if math.isinf(x):
        if math.isinf(y):
            z = 2.356194490192345 if neg_x else 0.7853981633974483  # 3 pi/4, pi/4
        else:
            z = PI if neg_x else 0.0
        return -z if neg_y else z
    if math.isinf(y) or abs(y) > abs(x) * 1.8446744073709552e+19:  # |y / x| > 2^64
        return -ATANHI[3] if neg_y else ATANHI[3]
    z = _atan(abs(y / x))  # y / x may underflow to 0: harmless
    if not neg_x:
        return -z if neg_y else z
    if not neg_y:
        return PI - (z - PI_LO)
    return (z - PI_LO) - PI


# --- acos: msun e_acos.c ----------------------------------------------------------------------
PIO2_HI, PIO2_LO = 1.57079632679489655800e+00, 6.12323399573676603587e-17
PS0, PS1, PS2 = 1.66666666666666657415e-01, -3.25565818622400915405e-01, 2.01212532134862925881e-01
PS3, PS4, PS5 = -4.00555345006794114027e-02, 7.91534994289814532176e-04, 3.47933107596021167570e-05
QS1, QS2 = -2.40339491173441421878e+00, 2.02094576023350569471e+00
QS3, QS4 = -6.88283971605453293030e-01, 7.70381505559019352791e-02


@njit(inline="always", cache=_CACHE)
def _acos_r(z):
    p = z * (PS0 + z * (PS1 + z * (PS2 + z * (PS3 + z * (PS4 + z * PS5)))))
    q = 1.0 + z * (QS1 + z * (QS2 + z * (QS3 + z * QS4)))
    return p / q


@njit(cache=_CACHE)
def acos1(x):
    """acos(x) of one float64 (NaN outside [-1, 1])."""
    ax = abs(x)
    if not ax < 1.0:
        if ax == 1.0:
            return 0.0 if x > 0 else 2.0 * PIO2_HI
        return math.nan
    if ax < 0.5:
        if ax < 1.3877787807814457e-17:  # 2^-56
            return PIO2_HI
        return PIO2_HI - (x - (PIO2_LO - x * _acos_r(x * x)))
    if x < 0:
        z = (1.0 + x) * 0.5
        s = math.sqrt(z)
        w = _acos_r(z) * s - PIO2_LO
        return 2.0 * (PIO2_HI - (s + w))
    z = (1.0 - x) * 0.5
    s = math.sqrt(z)
    c = s * 134217729.0  # Veltkamp: df keeps 26 bits of s, so df * df is exact
    df = c - (c - s)
    c = (z - df * df) / (s + df)
    w = _acos_r(z) * s + c
    return 2.0 * (df + w)


# --- exp2, log and pow: msun's exp kernel (e_exp.c) and log (e_log.c) ---------------------------
P1, P2, P3 = 1.66666666666666019037e-01, -2.77777777770155933842e-03, 6.61375632143793436117e-05
P4, P5 = -1.65339022054652515390e-06, 4.13813679705723846039e-08
LN2 = 0.6931471805599453
LN2_HI, LN2_LO = 6.93147180369123816490e-01, 1.90821492927058770002e-10
LOG2E = 1.4426950408889634
LG1, LG2, LG3 = 6.666666666666735130e-01, 3.999999999940941908e-01, 2.857142874366239149e-01
LG4, LG5, LG6 = 2.222219843214978396e-01, 1.818357216161805012e-01, 1.531383769920937332e-01
LG7 = 1.479819860511658591e-01
SQRT1_2 = 0.7071067811865476


@njit(cache=_CACHE)
def exp2_1(x):
    """2^x of one float64."""
    if x != x:
        return x
    if x >= 1024.0:
        return math.inf
    if x < -1075.0:
        return 0.0
    k = (x + TOINT) - TOINT  # nearest integer (|x| < 2^51): r = x - k is exact, |r| <= 1/2
    r = (x - k) * LN2  # |r| <= 0.347, msun's kernel range
    t = r * r
    c = r - t * (P1 + t * (P2 + t * (P3 + t * (P4 + t * P5))))
    y = 1.0 - ((-(r * c) / (2.0 - c)) - r)
    return math.ldexp(y, int(k))  # exact, but for a subnormal result (rounded once)


@njit(inline="always", cache=_CACHE)
def _log(x):
    """log(x) of a positive, finite float64."""
    m, e = math.frexp(x)  # x = m 2^e, 0.5 <= m < 1: exact
    if m < SQRT1_2:
        m = m * 2.0
        e -= 1
    f = m - 1.0  # exact (Sterbenz)
    s = f / (2.0 + f)
    dk = float(e)
    z = s * s
    w = z * z
    t1 = w * (LG2 + w * (LG4 + w * LG6))
    t2 = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7)))
    r = t2 + t1
    hfsq = 0.5 * f * f
    return s * (hfsq + r) + dk * LN2_LO - hfsq + f + dk * LN2_HI


@njit(cache=_CACHE)
def pow1(x, y):
    """x^y of two float64 as exp2(y log2 x), with C99's special values for x <= 0."""
    if y == 0.0 or x == 1.0:
        return 1.0
    if x != x or y != y:
        return x + y
    sign = 1.0
    if x < 0.0:
        if math.floor(y) != y:
            return math.nan
        if abs(y) < 9007199254740992.0 and abs(y) % 2.0 == 1.0:  # below 2^53
            sign = -1.0  # an odd integer power of a negative base
        x = -x
    if x == 0.0:
        return sign * (0.0 if y > 0 else math.inf)
    if math.isinf(x):
        return sign * (math.inf if y > 0 else 0.0)
    if math.isinf(y):
        if x < 1.0:
            return 0.0 if y > 0 else math.inf
        return math.inf if y > 0 else 0.0
    return sign * exp2_1(y * (_log(x) * LOG2E))


# --- the same as numpy ufuncs ------------------------------------------------------------------
@vectorize(_F8, cache=_CACHE)
def sin(x):
    """Elementwise sin (a numpy ufunc; the same bits on every CPU)."""
    return sin1(x)


@vectorize(_F8, cache=_CACHE)
def cos(x):
    """Elementwise cos (a numpy ufunc; the same bits on every CPU)."""
    return cos1(x)


@vectorize(_F8F8, cache=_CACHE)
def arctan2(y, x):
    """Elementwise atan2(y, x) (a numpy ufunc; the same bits on every CPU)."""
    return atan2_1(y, x)


@vectorize(_F8, cache=_CACHE)
def arccos(x):
    """Elementwise acos (a numpy ufunc; the same bits on every CPU)."""
    return acos1(x)


@vectorize(_F8, cache=_CACHE)
def exp2(x):
    """Elementwise 2^x (a numpy ufunc; the same bits on every CPU)."""
    return exp2_1(x)


@njit(cache=_CACHE)
def log1(x):
    """log(x) of one float64 (NaN below 0, -inf at 0)."""
    if x != x or x < 0.0:
        return math.nan
    if x == 0.0:
        return -math.inf
    if math.isinf(x):
        return x
    return _log(x)


@vectorize(_F8, cache=_CACHE)
def log(x):
    """Elementwise natural logarithm (a numpy ufunc; the same bits on every CPU)."""
    return log1(x)


def standard_normal(rng: np.random.Generator, n: int) -> np.ndarray:
    """n standard normal draws (n,) from rng's uniforms by Box and Muller's transform.

    numpy's own ``standard_normal`` (a ziggurat) computes its rare tail draws with libm's
    log1p and exp, whose bits differ between CPUs with and without FMA. This uses two
    uniforms per pair of draws, ``rng.random`` (pure integer bits) and the functions
    above, so the draws are the same on every CPU.
    """
    m = (n + 1) // 2
    u = rng.random((2, m))
    r = np.sqrt(-2.0 * log(1.0 - u[0]))  # 1 - u in (0, 1]: log is finite
    t = (2.0 * PI) * u[1]
    return np.concatenate([r * cos(t), r * sin(t)])[:n]


@vectorize(_F8F8, cache=_CACHE)
def power(x, y):
    """Elementwise x^y (a numpy ufunc; the same bits on every CPU)."""
    return pow1(x, y)


def sincos(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sin x, cos x) of an array or scalar, each as ``sin`` and ``cos`` give it."""
    return sin(x), cos(x)


__all__ = ["acos1", "arccos", "arctan2", "atan2_1", "cos", "cos1", "exp2", "exp2_1", "log",
           "log1", "pow1", "power", "sin", "sin1", "sincos", "standard_normal"]
