import numpy as np
import pytest

from robomech.core.numdiff import check_derivative, close, numjac


def f(x):
    return np.stack([np.sin(x[..., 0]) * x[..., 1], x[..., 0] ** 2 + np.exp(x[..., 1])], axis=-1)


def df(x):
    J = np.zeros(x.shape[:-1] + (2, 2))
    J[..., 0, 0] = np.cos(x[..., 0]) * x[..., 1]
    J[..., 0, 1] = np.sin(x[..., 0])
    J[..., 1, 0] = 2 * x[..., 0]
    J[..., 1, 1] = np.exp(x[..., 1])
    return J


def test_numjac_batched_matches_analytic(rng):
    X = rng.normal(size=(500, 2))
    res = check_derivative(f, df, X, rtol=1e-8)
    assert res.passed and res.max_rel_error < 1e-8 and res.n_points == 500


def test_check_derivative_can_fail(rng):
    X = rng.normal(size=(50, 2))
    with pytest.raises(AssertionError, match="differs from central FD"):
        check_derivative(f, lambda x: df(x) * (1 + 1e-4), X)


def test_scalar_function_and_forward():
    g = lambda x: np.sum(x ** 2, axis=-1)
    x = np.array([1.0, -2.0, 0.5])
    assert np.allclose(numjac(g, x), 2 * x, atol=1e-8)
    assert np.allclose(numjac(g, x, method="forward"), 2 * x, atol=1e-4)
    with pytest.raises(ValueError):
        numjac(g, x, method="sideways")


def test_close_normwise():
    assert close([1.0, 1e-20], [1.0, 0.0], rtol=1e-12)
    assert not close([1.0, 0.0], [1.1, 0.0], rtol=1e-3)
