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


@pytest.mark.parametrize("lo, hi", [(-1e-9, 1e-9), (-0.4, 0.4), (0.33, 0.36), (-3.0, 3.0), (-25.0, 25.0)])
def test_tanh_is_within_a_few_ulp_of_libm(lo, hi, rng):
    x = rng.uniform(lo, hi, 200_000)
    got = np.empty_like(x)
    _tanh_all(x, got)
    ref = np.tanh(x)
    ulp = np.spacing(np.abs(ref))
    assert np.max(np.abs(got - ref) / ulp) <= 4.0


def test_tanh_special_values():
    x = np.array([0.0, 1e-300, -1e-300, 19.0, 20.0, 1e300, -1e300, np.inf, -np.inf, np.nan])
    got = np.empty_like(x)
    _tanh_all(x, got)
    np.testing.assert_array_equal(got[:-1], [math.tanh(v) for v in x[:-1]])
    assert np.isnan(got[-1])


@nb.njit(cache=True)
def _both(x):
    return sincos(x), sincos_branchless(x)


def test_the_two_sincos_routes_agree_bit_for_bit(rng):
    for x in rng.uniform(-50.0, 50.0, 500):
        a, b = _both(x)
        assert a == b
