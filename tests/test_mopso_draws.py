"""The compiled draws (boxpush.mopso.draws) against numpy's own Generator calls: the same
values and the same generator state after them, over seeds, sizes, ranges that reject often,
other bit generators, and a half word buffered by an earlier 32-bit draw."""

from __future__ import annotations

import numpy as np
import pytest

from boxpush.mopso import compiled, compiled_swarm, draws, kernels

# ranges: nothing drawn (1), small, Lemire rejecting about half the time (2**31 + 1), widest
HIGHS = [1, 2, 5, 7, 100, 2**31 + 1, 2**31 + 12345, 2**32 - 1]


def generators(seed: int):
    """A numpy Generator on each bit generator kind, twice (one for numpy, one for ours)."""
    for kind in (np.random.PCG64, np.random.PCG64DXSM, np.random.MT19937, np.random.Philox,
                 np.random.SFC64):
        yield np.random.Generator(kind(seed)), np.random.Generator(kind(seed))


def same_state(a: np.random.Generator, b: np.random.Generator) -> bool:
    return repr(a.bit_generator.state) == repr(b.bit_generator.state)


@pytest.mark.parametrize("seed", range(12))
def test_draws_are_numpys_values_and_state(seed):
    for ours, theirs in generators(seed):
        for step in range(len(HIGHS)):
            n = (7 * seed + 13 * step) % 41
            if (seed + step) % 3 == 0:  # an odd number of 32-bit draws: a buffered half word
                assert np.array_equal(draws.integers(draws.bits(ours), 9, 1),
                                      theirs.integers(0, 9, size=1))
            high = HIGHS[(seed + step) % len(HIGHS)]
            assert np.array_equal(draws.uniform(draws.bits(ours), n), theirs.random(n))
            got = draws.integers(draws.bits(ours), high, n)
            want = theirs.integers(0, high, size=n)
            assert got.dtype == want.dtype and np.array_equal(got, want)
            got = draws.permutation(draws.bits(ours), n)
            want = theirs.permutation(n)
            assert got.dtype == want.dtype and np.array_equal(got, want)
            assert np.array_equal(draws.uniform(draws.bits(ours), 3 * n).reshape(n, 3),
                                  theirs.random((n, 3)))  # random((n, 3)) draws in C order
            assert same_state(ours, theirs)
        assert ours.random() == theirs.random()


def test_bits_follows_a_copied_generator():
    import copy

    rng = np.random.default_rng(4)
    twin = copy.deepcopy(rng)
    assert draws.bits(twin) != draws.bits(rng)
    assert np.array_equal(draws.uniform(draws.bits(twin), 5), rng.random(5))


def test_kernels_with_their_draws_equal_numpys_draws_then_the_kernel():
    r = np.random.default_rng(11)
    cell = r.integers(0, 30, size=60)
    for seed in range(5):
        a, b = np.random.default_rng(seed), np.random.default_rng(seed)
        np.testing.assert_array_equal(compiled_swarm.select_leaders(cell, 50, a, 10.0),
                                      kernels.select_leaders(cell, 50, b, 10.0))
        X = r.random((40, 3))
        np.testing.assert_array_equal(compiled_swarm.coello_mutation(X, np.zeros(3),
                                                                     np.ones(3), 0.4, a),
                                      kernels.coello_mutation(X, np.zeros(3), np.ones(3), 0.4,
                                                              b))
        cd = r.random(25)
        ab = b.integers(0, len(cd), size=(2, 30))
        np.testing.assert_array_equal(compiled_swarm.crowding_tournament(cd, 30, a),
                                      compiled_swarm.tournament(cd, ab[0], ab[1]))
        assert same_state(a, b)


def test_the_flight_with_its_draws_equals_the_flight_for_numpys_draws():
    r = np.random.default_rng(12)
    n, d = 50, 4
    xl, xu = np.zeros(d), np.ones(d)
    X, V, pb = r.random((n, d)), r.normal(size=(n, d)), r.random((n, d))
    rep_X = r.random((20, d))
    cell = r.integers(0, 900, size=20)
    for mutate, p in ((True, 0.7), (True, 0.0), (False, 0.0)):
        a, b = np.random.default_rng(3), np.random.default_rng(3)
        got = compiled_swarm.fly(draws.bits(a), cell, 10.0, X, V, pb, rep_X, 0.4, xl, False,
                                 xl, xu, -1.0, p, mutate)
        u1, u2 = b.random(n), b.random(n)
        r1, r2 = b.random((n, d)), b.random((n, d))
        if mutate:
            flip, dim, u = b.random(n) < p, b.integers(0, d, size=n), b.random(n)
        else:
            flip, dim, u = np.zeros(n, dtype=bool), np.zeros(n, dtype=np.int64), u1
        want = compiled_swarm.move(cell, u1, u2, 10.0, X, V, pb, rep_X, 0.4, r1, r2, xl, False,
                                   xl, xu, -1.0, p, flip, dim, u)
        for x, y in zip(got, want, strict=True):
            assert x.tobytes() == y.tobytes()
        assert same_state(a, b)


def test_nondominated_grid_is_numpys_mask_and_grid():
    r = np.random.default_rng(13)
    for m in (2, 3):
        F = r.integers(0, 6, size=(60, m)).astype(float)
        CV = r.choice([0.0, 0.0, 0.0, 1.0, 2.0], 60)
        keep, cell = compiled.nondominated_grid(F, CV, 30)
        want = np.flatnonzero(kernels.nondominated_mask(F, CV))
        np.testing.assert_array_equal(keep, want)
        np.testing.assert_array_equal(cell, kernels.grid_cells(F[want], 30)[1])
