"""Core benchmarks: the batched finite-difference Jacobian vs SciPy's per-point one."""

from __future__ import annotations

import numpy as np

from robomech.core.bench import compare
from robomech.core.numdiff import numjac


def _f(x):
    # a smooth vectorised map R^3 -> R^3 over a batch of points
    return np.stack([np.sin(x[..., 0]) * x[..., 1], np.exp(0.1 * x[..., 2]) + x[..., 0] ** 2,
                     np.cos(x[..., 1] * x[..., 2])], axis=-1)


def bench_numjac(quick: bool):
    from scipy.optimize import approx_fprime

    n = 2_000 if quick else 10_000
    X = np.random.default_rng(0).normal(size=(n, 3))

    def peer():
        # scipy has no batched Jacobian: one call per point
        return [approx_fprime(x, _f, 1e-6) for x in X]

    return [compare("numjac", f"central-FD Jacobian of R^3->R^3 at {n} points", lambda: numjac(_f, X),
                    "scipy.optimize.approx_fprime loop", peer, repeats=3 if quick else 5, peer_repeats=1)]


BENCHMARKS = {"numjac": bench_numjac}
