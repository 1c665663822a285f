"""The vectorisable tanh against libm: a few ulp everywhere, exact at the special values."""

import math

import numba as nb
import numpy as np
import pytest

from robomech.core.fastmath import SINCOS_MAX_ARG, sincos, sincos_branchless, tanh_branchless


@nb.njit(cache=True)
def _tanh_all(x, out):
    for i in range(x.size):
        out[i] = tanh_branchless(x[i])


# (the measured maximum over 200,000 draws: 3 ulp on (-0.4, 0.4) and (-3, 3), where tanh = e / (e + 2)
# rounds three times; 2 or less elsewhere)
@pytest.mark.parametrize("lo, hi, most", [(-1e-300, 1e-300, 0.0), (-1e-9, 1e-9, 1.0), (-1e-3, 1e-3, 2.0),
                                          (-0.4, 0.4, 3.0), (0.33, 0.36, 2.0), (-3.0, 3.0, 3.0),
                                          (-25.0, 25.0, 2.0), (-1e3, 1e3, 2.0)])
def test_tanh_is_within_a_few_ulp_of_libm(lo, hi, most, rng):
    x = rng.uniform(lo, hi, 200_000)
    got = np.empty_like(x)
    _tanh_all(x, got)
    ref = np.tanh(x)
    ulp = np.spacing(np.abs(ref))
    assert np.max(np.abs(got - ref) / ulp) <= most


def test_tanh_over_every_binade():
    # |x| from 2^-1074 (the smallest subnormal) to 2^1023, both signs: the exponent built from its bits
    # (k = 0 .. 58 after the clamp at 20) and the clamp itself
    e = np.arange(-1074, 1024, dtype=float)
    m = np.random.default_rng(7).uniform(1.0, 2.0, e.size)
    x = np.concatenate([np.ldexp(m, e.astype(int)), -np.ldexp(m, e.astype(int))])
    x = x[np.isfinite(x)]
    got = np.empty_like(x)
    _tanh_all(x, got)
    ref = np.tanh(x)
    ulp = np.spacing(np.abs(ref))
    assert np.max(np.abs(got - ref) / ulp) <= 3.0


def test_tanh_special_values():
    x = np.array([0.0, -0.0, 5e-324, 1e-300, -1e-300, 19.0, 20.0, 1e300, -1e300, np.inf, -np.inf, np.nan])
    got = np.empty_like(x)
    _tanh_all(x, got)
    np.testing.assert_array_equal(got[:-1], [math.tanh(v) for v in x[:-1]])
    np.testing.assert_array_equal(np.signbit(got[:-1]), np.signbit(x[:-1]))   # tanh(-0.0) = -0.0, as libm
    assert np.isnan(got[-1])


@nb.njit(cache=True)
def _both(x):
    return sincos(x), sincos_branchless(x)


@nb.njit
def _branchless_loop(X, S, C):
    # a loop LLVM vectorises: the select route as the kernels run it (not one scalar call)
    for i in range(X.size):
        S[i], C[i] = sincos_branchless(X[i])


def test_the_two_sincos_routes_agree_bit_for_bit(rng):
    # every quadrant of both signs, the quadrant edges (k from floor(x 2 / pi + 0.5) at its steps)
    # and the ends of the accurate range; the select route read k mod 4 off float bits, the branch
    # route off an integer conversion
    edges = np.pi / 4 * np.arange(-4001, 4002)
    X = np.concatenate([rng.uniform(-50.0, 50.0, 2000), rng.uniform(-SINCOS_MAX_ARG, SINCOS_MAX_ARG, 2000),
                        edges, np.nextafter(edges, np.inf), np.nextafter(edges, -np.inf),
                        [0.0, -0.0, SINCOS_MAX_ARG, -SINCOS_MAX_ARG, 5e-324, -5e-324]])
    S, C = np.empty_like(X), np.empty_like(X)
    _branchless_loop(X, S, C)
    ref = np.array([_both(x)[0] for x in X])
    assert np.array_equal(S.view(np.int64), ref[:, 0].view(np.int64))
    assert np.array_equal(C.view(np.int64), ref[:, 1].view(np.int64))
    for x in X[::97]:
        a, b = _both(x)
        assert a == b
    # and within an ulp of 1 of libm (absolute: near a zero of sin the reduction's 1e-21 of pi/2
    # is many ulps of the tiny result, as documented)
    assert np.max(np.abs(S - np.sin(X))) <= 2.3e-16 and np.max(np.abs(C - np.cos(X))) <= 2.3e-16
