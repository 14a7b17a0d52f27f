"""numpy Generator draws made inside compiled code, on the generator's own bit stream.

A compiled kernel that draws for itself saves numpy's per-call cost (an ``rng.integers``
of 100 values costs several times ``rng.random(100)``, and a MOPSO generation made ten
such calls). Each draw here is numpy's: the kernels call the bit generator's own
``next_double`` and ``next_uint32`` (C functions of numpy's ``bitgen_t`` struct, whose
address numpy publishes as ``bit_generator.ctypes.bit_generator``; numpy's documentation
shows the same interface used from numba), and the bounded integers and permutations run
numpy's algorithms on them, as numpy 2's ``numpy/random/src/distributions`` and
``_generator.pyx`` write them:

* ``rng.random(n)``: ``n`` calls of ``next_double``, in order (``random_standard_uniform_fill``);
* ``rng.integers(0, high, size=n)`` (int64): per value Lemire's method on ``next_uint32``
  (``buffered_bounded_lemire_uint32``, ``rng = high - 1``; ``rng = 0`` draws nothing);
* ``rng.permutation(n)``: ``arange(n)`` shuffled by Fisher-Yates from the end,
  ``j = random_interval(i)`` (a bit mask and rejection on ``next_uint32``).

So the values, and the generator's state after them (including PCG64's buffered half word
that ``next_uint32`` keeps), are numpy's; tests/test_mopso_draws.py holds each equal to
numpy's call, value and state, over many seeds, sizes and buffer states.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

# numpy's bitgen_t: {void *state; next_uint64; next_uint32; next_double; next_raw}, pointers
_STATE, _NEXT_UINT32, _NEXT_DOUBLE = 0, 2, 3


def bits(rng: np.random.Generator) -> int:
    """The address of the generator's ``bitgen_t`` (what the compiled draws take)."""
    return rng.bit_generator.ctypes.bit_generator.value


def _call(builder, address, field, result):
    """Call the bitgen_t's function pointer ``field`` on its state -> the LLVM value."""
    ptr = ir.IntType(8).as_pointer()
    table = builder.inttoptr(address, ptr.as_pointer())
    state = builder.load(builder.gep(table, [ir.Constant(ir.IntType(64), _STATE)]))
    fnty = ir.FunctionType(result, [ptr])
    fn = builder.load(builder.gep(table, [ir.Constant(ir.IntType(64), field)]))
    return builder.call(builder.bitcast(fn, fnty.as_pointer()), [state])


@intrinsic
def _next_double(typingctx, address):
    """The bit generator's next_double (bitgen_t at ``address``, an int64)."""
    def codegen(context, builder, signature, args):
        return _call(builder, args[0], _NEXT_DOUBLE, ir.DoubleType())
    return types.float64(types.int64), codegen


@intrinsic
def _next_uint32(typingctx, address):
    """The bit generator's next_uint32, widened to uint64."""
    def codegen(context, builder, signature, args):
        value = _call(builder, args[0], _NEXT_UINT32, ir.IntType(32))
        return builder.zext(value, ir.IntType(64))
    return types.uint64(types.int64), codegen


@njit
def uniform(address, n):
    """rng.random(n) -> (n,) float64."""
    out = np.empty(n)
    for i in range(n):
        out[i] = _next_double(address)
    return out


@njit
def _lemire32(address, rng):
    """numpy's buffered_bounded_lemire_uint32: uniform in [0, rng] for 0 < rng < 2**32 - 1."""
    excl = np.uint64(rng + 1)
    low32 = np.uint64(0xFFFFFFFF)
    m = _next_uint32(address) * excl
    leftover = m & low32
    if leftover < excl:
        threshold = (low32 - np.uint64(rng)) % excl  # (UINT32_MAX - rng) % rng_excl
        while leftover < threshold:
            m = _next_uint32(address) * excl
            leftover = m & low32
    return np.int64(m >> np.uint64(32))


@njit
def integers(address, high, n):
    """rng.integers(0, high, size=n) for 1 <= high < 2**32 -> (n,) int64."""
    out = np.zeros(n, dtype=np.int64)
    rng = high - 1
    if rng == 0:  # numpy draws nothing
        return out
    for i in range(n):
        out[i] = _lemire32(address, rng)
    return out


@njit
def _interval(address, top):
    """numpy's random_interval(top) for 0 <= top < 2**32: uniform in [0, top]."""
    if top == 0:
        return 0
    mask = np.uint64(top)
    for s in (1, 2, 4, 8, 16, 32):
        mask |= mask >> np.uint64(s)
    limit = np.uint64(top)
    value = _next_uint32(address) & mask
    while value > limit:
        value = _next_uint32(address) & mask
    return np.int64(value)


@njit
def permutation(address, n):
    """rng.permutation(n) for n < 2**32 -> (n,) int64."""
    out = np.arange(n)
    for i in range(n - 1, 0, -1):
        j = _interval(address, i)
        t = out[j]
        out[j] = out[i]
        out[i] = t
    return out
