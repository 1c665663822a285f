"""Finite differences: the oracle every analytic derivative of robomech is tested against.

``numjac(f, x)`` is a central-difference Jacobian that accepts a *batch* of points
(leading axes), so the derivative of a vectorised function over 10^4 poses costs
``2 n`` calls of ``f``, not ``2 n 10^4``. ``check_derivative`` compares an analytic
Jacobian with it using the norm-wise closeness of Pinocchio's ``isApprox``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


def default_step(x: np.ndarray, rel: float = 1e-6) -> np.ndarray:
    """Central-difference step ``rel * max(1, |x|)`` (eps^(1/3) ~ 6e-6 is optimal)."""
    return rel * np.maximum(1.0, np.abs(x))


def numjac(f: Callable[[np.ndarray], np.ndarray], x, h=None, method: str = "central") -> np.ndarray:
    """Numerical Jacobian of ``f`` at ``x``.

    Parameters
    ----------
    f : callable
        Maps an array of shape ``(..., n)`` to ``(..., m)`` (or ``(...,)`` for m = 1).
        It is called with perturbed copies of the whole batch.
    x : array_like, shape (..., n)
        Point(s) of evaluation.
    h : float or array_like, optional
        Step; default :func:`default_step`.
    method : {"central", "forward"}

    Returns
    -------
    J : ndarray, shape (..., m, n)
    """
    x = np.asarray(x, dtype=float)
    if x.ndim == 0:
        x = x[None]
    n = x.shape[-1]
    hh = default_step(x) if h is None else np.broadcast_to(np.asarray(h, dtype=float), x.shape)
    if method not in ("central", "forward"):
        raise ValueError(f"method: {method!r}: must be 'central' or 'forward'")
    f0 = np.asarray(f(x), dtype=float) if method == "forward" else None
    cols = []
    for i in range(n):
        e = np.zeros_like(x)
        e[..., i] = hh[..., i]
        if method == "central":
            num = np.asarray(f(x + e), float) - np.asarray(f(x - e), float)
            step = 2.0 * hh[..., i]
        else:
            num = np.asarray(f(x + e), float) - f0
            step = hh[..., i]
        # outputs with an m axis need the step broadcast over it
        cols.append(num / (step[..., None] if num.ndim == x.ndim else step))
    J = np.stack(cols, axis=-1)
    return J


def close(a, b, rtol: float = 1e-9, atol: float = 0.0) -> bool:
    """Norm-wise closeness ``||a-b||_F <= atol + rtol * min(||a||, ||b||)`` (Eigen's isApprox)."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    return bool(np.linalg.norm(a - b) <= atol + rtol * min(np.linalg.norm(a), np.linalg.norm(b)))


@dataclass(frozen=True)
class DerivativeCheck:
    """Outcome of :func:`check_derivative`: worst and median relative errors over the batch."""

    max_rel_error: float
    median_rel_error: float
    n_points: int
    passed: bool
    worst_index: int

    def __bool__(self) -> bool:
        return self.passed


def check_derivative(f, df, x, rtol: float = 1e-7, atol: float = 1e-10, h=None, raise_on_fail: bool = True) -> DerivativeCheck:
    """Compare the analytic Jacobian ``df(x)`` with central differences of ``f``.

    The comparison is per point (over the leading batch axes), norm-wise:
    ``||J - J_fd|| <= atol + rtol * max(||J_fd||, tiny)``.

    Raises ``AssertionError`` naming the worst point when it fails (unless ``raise_on_fail``
    is False), so it can be used directly in tests.
    """
    x = np.asarray(x, float)
    J = np.asarray(df(x), float)
    Jfd = numjac(f, x, h=h)
    J = J.reshape(Jfd.shape)
    batch = Jfd.shape[:-2]
    diff = np.linalg.norm((J - Jfd).reshape(*batch, -1), axis=-1)
    scale = np.linalg.norm(Jfd.reshape(*batch, -1), axis=-1)
    rel = diff / np.maximum(scale, 1e-300)
    ok = diff <= atol + rtol * scale
    flat_rel = np.atleast_1d(rel).ravel()
    worst = int(np.argmax(flat_rel))
    res = DerivativeCheck(float(flat_rel.max()), float(np.median(flat_rel)), flat_rel.size, bool(np.all(ok)), worst)
    if raise_on_fail and not res.passed:
        raise AssertionError(
            f"analytic derivative differs from central FD: max rel error {res.max_rel_error:.3e} "
            f"at point {worst} (rtol {rtol:g}, atol {atol:g}); median {res.median_rel_error:.3e}")
    return res
