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
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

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


@intrinsic
def f64_bits(typingctx, x):
    """The bits of a float64 as an int64 (an LLVM bitcast: no operation, vectorisable)."""
    if not isinstance(x, types.Float):
        return None

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@intrinsic
def f64_from_bits(typingctx, b):
    """The float64 whose bits are the int64 ``b`` (an LLVM bitcast)."""
    if not isinstance(b, types.Integer):
        return None

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


#: the bits of a float64 but its sign: ``f64_bits(v) & ABS_BITS`` orders |v| as an integer (NaN above inf)
ABS_BITS = 0x7FFFFFFFFFFFFFFF
# 1.5 * 2^52: adding it rounds |t| < 2^51 to the nearest integer k, which then is the low bits of the sum
_ROUND = 6755399441055744.0
_ROUND_BITS = 0x4338000000000000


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
    """:func:`sincos` with the quadrant chosen by selects (same bits; vectorisable).

    ``k`` stays a float (``np.floor``: numba's ``math.floor`` returns an int64, and AVX2 has no vector
    conversion between int64 and double, so each lane went through scalar ``cvttsd2si``/``cvtsi2sd``)
    and the quadrant is read off the low bits of ``k + 1.5 * 2^52`` (exactly ``k mod 4`` as 64-bit
    integer lanes for ``|k| < 2^51``; larger arguments are the callers' libm route anyway)."""
    k = np.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    sn = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    cs = 1.0 - (0.5 * z - z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6))))))
    q = f64_bits(k + _ROUND)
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
# tanh(a) rounds to 1.0 for a >= 19.07; clamping 2 a at 40 keeps 2^k in range
_TANH_TWO = 40.0
# expm1(r) = r + r^2 P(r) on |r| <= ln2 / 2: P of degree 10 fitted to (expm1(r) - r) / r^2 by Chebyshev
# interpolation in 40-digit arithmetic (mpmath.chebyfit on ln2 / 2 * [-1.0001, 1.0001]), coefficients
# rounded to double: relative error of expm1 below 1e-18 (0.008 ulp) in exact arithmetic, two terms
# fewer than the Taylor series to r^14 / 14! it replaced (the same accuracy)
_E0, _E1, _E2 = 0.5, 0.1666666666666667, 0.04166666666666667
_E3, _E4, _E5 = 0.008333333333326136, 0.0013888888888883748, 0.00019841269874820627
_E6, _E7, _E8 = 2.4801587325547743e-05, 2.7557255400206422e-06, 2.75572736431103e-07
_E9, _E10 = 2.5105217004720745e-08, 2.0914686968086876e-09


@nb.njit(cache=True, inline="always", error_model="numpy")
def _expm1_reduced(r):
    # expm1 on |r| <= ln2 / 2 (see _E0 .. _E10), Horner form
    p = _E9 + r * _E10
    p = _E8 + r * p
    p = _E7 + r * p
    p = _E6 + r * p
    p = _E5 + r * p
    p = _E4 + r * p
    p = _E3 + r * p
    p = _E2 + r * p
    p = _E1 + r * p
    p = _E0 + r * p
    return r + r * (r * p)


@nb.njit(cache=True, inline="always", error_model="numpy")
def tanh_of_half(y):
    """``tanh(y / 2)``: :func:`tanh_branchless` without its doubling, for a caller that has ``2 x``
    at no cost (a scale factor it can double once: ``qd * (2 / eps)`` is ``2 (qd * (1 / eps))`` exactly)."""
    a = abs(y)
    a = _TANH_TWO if a > _TANH_TWO else a
    t = a * _INV_LN2 + _ROUND
    k = t - _ROUND
    r = (a - k * _LN2_HI) - k * _LN2_LO
    em = _expm1_reduced(r)
    p2 = f64_from_bits((f64_bits(t) + (1023 - _ROUND_BITS)) << 52)
    e = p2 * em + (p2 - 1.0)
    return math.copysign(e / (e + 2.0), y)


@nb.njit(cache=True, inline="always", error_model="numpy")
def tanh_branchless(x):
    """``tanh x`` from arithmetic and selects only (vectorisable), within 3 ulp of libm (the tests).

    ``tanh a = e / (e + 2)`` with ``e = expm1(2 a)``, ``a = |x|`` clamped at 20 (where tanh is 1.0 in
    double precision); ``expm1(y) = 2^k expm1(r) + (2^k - 1)`` after ``y = k ln 2 + r``, ``0 <= k <= 58``
    the nearest integer to ``y / ln 2`` (rounded by adding 1.5 * 2^52, which leaves ``k`` in the low
    bits of the sum), ``2^k`` put together from its exponent bits, and the sign of ``x`` copied onto
    the result (``tanh(-0.0) = -0.0`` as libm). NaN stays NaN. One division, no libm call.
    """
    return tanh_of_half(2.0 * x)
