"""The vectorisable tanh against libm: a few ulp everywhere, exact at the special values."""

import math

import numba as nb
import numpy as np
import pytest

from robomech.core.fastmath import sincos, sincos_branchless, tanh_branchless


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


def test_the_two_sincos_routes_agree_bit_for_bit(rng):
    for x in rng.uniform(-50.0, 50.0, 500):
        a, b = _both(x)
        assert a == b
