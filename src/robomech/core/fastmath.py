"""Vectorisable numba math kernels shared by the hot loops (GCI sampling, the lane-batched simulator).

``sincos_branchless`` is the one to use inside a loop LLVM should vectorise: numba has no SVML on
the machines we target, so a libm ``sin``/``cos`` call in a loop body keeps the whole loop scalar.
Both routes give the same bits; accuracy is that of fdlibm (about 1 ulp) for
``|x| <= SINCOS_MAX_ARG``; callers send larger or non-finite arguments to libm.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

# fdlibm's split of pi/2 (Cody-Waite reduction) and its sin/cos kernel polynomials on [-pi/4, pi/4]
_PIO2_1 = 1.57079632673412561417e+00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_TWO_OVER_PI = 6.36619772367581382433e-01
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11

#: |angle| up to which sincos is accurate to about 1 ulp (the reduction keeps ~1e-21 of pi/2)
SINCOS_MAX_ARG = 1.0e5


@nb.njit(cache=True, inline="always")
def sincos(x):
    """(sin x, cos x) with one shared range reduction; libm accuracy for |x| <= SINCOS_MAX_ARG.

    One range reduction for both values: about 1.7x cheaper than two libm calls here (the pose
    trigonometry was the largest single cost of the GCI kernel).
    """
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    sn = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    cs = 1.0 - (0.5 * z - z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6))))))
    q = int(k) & 3
    if q == 0:
        return sn, cs
    if q == 1:
        return cs, -sn
    if q == 2:
        return -sn, -cs
    return -cs, sn


@nb.njit(cache=True, inline="always")
def sincos_branchless(x):
    """:func:`sincos` with the quadrant chosen by selects (same bits; vectorisable)."""
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    sn = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    cs = 1.0 - (0.5 * z - z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6))))))
    q = np.int64(k)
    swap = (q & 1) != 0
    s_ = cs if swap else sn
    c_ = sn if swap else cs
    s_ = -s_ if (q & 2) != 0 else s_
    c_ = -c_ if ((q + 1) & 2) != 0 else c_
    return s_, c_


# ln 2 split for the expm1 reduction (fdlibm): k * _LN2_HI is exact for the k used here
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.44269504088896338700e+00
# tanh(a) rounds to 1.0 for a >= 19.07; clamping there keeps 2^k in range
_TANH_ONE = 20.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def _expm1_reduced(r):
    # Taylor series of expm1 on |r| <= ln2 / 2 to r^14 / 14! (truncation < 2e-17 relative), Horner form
    p = 1.0 / 87178291200.0
    p = 1.0 / 6227020800.0 + r * p
    p = 1.0 / 479001600.0 + r * p
    p = 1.0 / 39916800.0 + r * p
    p = 1.0 / 3628800.0 + r * p
    p = 1.0 / 362880.0 + r * p
    p = 1.0 / 40320.0 + r * p
    p = 1.0 / 5040.0 + r * p
    p = 1.0 / 720.0 + r * p
    p = 1.0 / 120.0 + r * p
    p = 1.0 / 24.0 + r * p
    p = 1.0 / 6.0 + r * p
    p = 0.5 + r * p
    return r + r * (r * p)


@nb.njit(cache=True, inline="always", error_model="numpy")
def tanh_branchless(x):
    """``tanh x`` from arithmetic and selects only (vectorisable), within a few ulp of libm.

    ``tanh a = e / (e + 2)`` with ``e = expm1(2 a)``, ``a = |x|`` clamped at 20 (where tanh is 1.0 in
    double precision); ``expm1(y) = 2^k expm1(r) + (2^k - 1)`` after ``y = k ln 2 + r``, with ``2^k``
    built from exact power-of-two factors (no bit casts, no libm). NaN stays NaN.
    """
    a = abs(x)
    a = _TANH_ONE if a > _TANH_ONE else a
    y = 2.0 * a
    k = math.floor(y * _INV_LN2 + 0.5)
    r = (y - k * _LN2_HI) - k * _LN2_LO
    em = _expm1_reduced(r)
    q = np.int64(k)
    p2 = 1.0
    p2 = p2 * 2.0 if (q & 1) != 0 else p2
    p2 = p2 * 4.0 if (q & 2) != 0 else p2
    p2 = p2 * 16.0 if (q & 4) != 0 else p2
    p2 = p2 * 256.0 if (q & 8) != 0 else p2
    p2 = p2 * 65536.0 if (q & 16) != 0 else p2
    p2 = p2 * 4294967296.0 if (q & 32) != 0 else p2
    e = p2 * em + (p2 - 1.0)
    t = e / (e + 2.0)
    return -t if x < 0.0 else t
