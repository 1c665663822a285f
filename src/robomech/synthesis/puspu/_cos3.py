"""The GCI kernel's eigenvalue step: 1/cond of a 3x3 J in closed form (:func:`_inv_cond9` and its
fast twin), with cos(acos(r) / 3), the largest root of the Chebyshev cubic, branch-free."""

from __future__ import annotations

import math

import numba as nb

_THIRD = 1.0 / 3.0
_SIXTH = 1.0 / 6.0

# c(t) = cos(acos(r) / 3) with t = sqrt((1 + r) / 2) in [0, 1] equals cos(2/3 acos t), which is
# analytic on [0, 1] (its nearest singularity is t = -1). _COS3: its degree-18 Chebyshev
# interpolant (computed with mpmath at 50 digits, interpolation error 2.7e-17), expanded in
# powers of x = 2 t - 1; the coefficients decay, so Horner is stable (max error 1.1e-16 against
# mpmath on [-1, 1]). Unlike acos(r) near r = -1, c is well conditioned in t (dc/dt -> 1/sqrt 3).
_COS3 = (0.766044443118978,
         0.2474090663228534,
         -0.015509188436485936,
         0.0024663528150656285,
         -0.0005041246911381233,
         0.00011642545331824931,
         -2.891993630551945e-05,
         7.541075563453027e-06,
         -2.0358696650818406e-06,
         5.641643328528482e-07,
         -1.5954336266674776e-07,
         4.5826322066904776e-08,
         -1.334861626366851e-08,
         3.982036064644077e-09,
         -1.1846250703174136e-09,
         3.093616173100703e-10,
         -9.309326514430476e-11,
         5.11466452650849e-11,
         -1.5686102744613355e-11)


@nb.njit(cache=True, inline="always")
def cos_third_acos(r):
    """cos(acos(r) / 3) for r in [-1, 1] (the Chebyshev cubic's largest root), branch-free."""
    x = 2.0 * math.sqrt(0.5 * (1.0 + r)) - 1.0
    # Horner, unrolled (a loop over the tuple would not vectorise)
    y = _COS3[18]
    y = y * x + _COS3[17]
    y = y * x + _COS3[16]
    y = y * x + _COS3[15]
    y = y * x + _COS3[14]
    y = y * x + _COS3[13]
    y = y * x + _COS3[12]
    y = y * x + _COS3[11]
    y = y * x + _COS3[10]
    y = y * x + _COS3[9]
    y = y * x + _COS3[8]
    y = y * x + _COS3[7]
    y = y * x + _COS3[6]
    y = y * x + _COS3[5]
    y = y * x + _COS3[4]
    y = y * x + _COS3[3]
    y = y * x + _COS3[2]
    y = y * x + _COS3[1]
    y = y * x + _COS3[0]
    return y


@nb.njit(cache=True, inline="always")
def cos_third_acos_estrin(r):
    """:func:`cos_third_acos` with the polynomial by Estrin's scheme: 6 dependent steps instead of
    Horner's 18, which bound the vectorised kernel by latency (same coefficients; a few 1e-17 apart)."""
    x = math.sqrt(2.0 + 2.0 * r) - 1.0     # = 2 sqrt((1 + r) / 2) - 1 bit for bit, one step shorter
    c = _COS3
    x2 = x * x
    x4 = x2 * x2
    x8 = x4 * x4
    q0 = (c[0] + c[1] * x) + (c[2] + c[3] * x) * x2
    q1 = (c[4] + c[5] * x) + (c[6] + c[7] * x) * x2
    q2 = (c[8] + c[9] * x) + (c[10] + c[11] * x) * x2
    q3 = (c[12] + c[13] * x) + (c[14] + c[15] * x) * x2
    q4 = (c[16] + c[17] * x) + c[18] * x2
    return (q0 + q1 * x4) + ((q2 + q3 * x4) + q4 * x8) * x8


@nb.njit(cache=True, inline="always", error_model="numpy")
def _gram9(j00, j01, j02, j10, j11, j12, j20, j21, j22, s):
    # of J~ = J diag(1, s, s): det, M = J~^T J~ (m00 m11 m22 m01 m02 m12) and c2 = the second invariant
    # of M = the squared Frobenius norm of cof(J~) (a sum of squares: no cancellation)
    j01, j02 = j01 * s, j02 * s
    j11, j12 = j11 * s, j12 * s
    j21, j22 = j21 * s, j22 * s
    det = (j00 * (j11 * j22 - j12 * j21) - j01 * (j10 * j22 - j12 * j20) + j02 * (j10 * j21 - j11 * j20))
    m00 = j00 * j00 + j10 * j10 + j20 * j20
    m11 = j01 * j01 + j11 * j11 + j21 * j21
    m22 = j02 * j02 + j12 * j12 + j22 * j22
    m01 = j00 * j01 + j10 * j11 + j20 * j21
    m02 = j00 * j02 + j10 * j12 + j20 * j22
    m12 = j01 * j02 + j11 * j12 + j21 * j22
    c00 = j11 * j22 - j12 * j21
    c01 = j10 * j22 - j12 * j20
    c02 = j10 * j21 - j11 * j20
    c10 = j01 * j22 - j02 * j21
    c11 = j00 * j22 - j02 * j20
    c12 = j00 * j21 - j01 * j20
    c20 = j01 * j12 - j02 * j11
    c21 = j00 * j12 - j02 * j10
    c22 = j00 * j11 - j01 * j10
    c2 = (c00 * c00 + c01 * c01 + c02 * c02 + c10 * c10 + c11 * c11 + c12 * c12
          + c20 * c20 + c21 * c21 + c22 * c22)
    return det, m00, m11, m22, m01, m02, m12, c2


@nb.njit(cache=True, inline="always", error_model="numpy")
def _inv_cond9(j00, j01, j02, j10, j11, j12, j20, j21, j22, s, cos3=cos_third_acos):
    """sigma_min / sigma_max of J diag(1, s, s), closed-form eigenvalues of J~^T J~, branch-free.

    The closed form of :func:`_inverse_condition_reference` with selects for its early returns,
    :func:`cos_third_acos` for ``cos(acos(rr) / 3)``, ``lmid + lmin`` from the second invariant,
    and reciprocals shared where it had several divisions (vector division is the costliest
    operation left), so it agrees with it to rounding, not bit for bit.
    """
    det, m00, m11, m22, m01, m02, m12, c2 = _gram9(j00, j01, j02, j10, j11, j12, j20, j21, j22, s)
    tr = m00 + m11 + m22
    qq = tr * _THIRD
    p1 = m01 * m01 + m02 * m02 + m12 * m12
    d0, d1, d2 = m00 - qq, m11 - qq, m22 - qq
    p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1
    p = math.sqrt(p2 * _SIXTH)
    ip = 1.0 / p
    b00, b11, b22 = d0 * ip, d1 * ip, d2 * ip
    b01, b02, b12 = m01 * ip, m02 * ip, m12 * ip
    rr = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02))
    rr = -1.0 if rr < -1.0 else rr
    rr = 1.0 if rr > 1.0 else rr
    lmax = qq + 2.0 * p * cos3(rr)
    # lmid + lmin from c2, not as tr - lmax, which loses eps * lmax / lmid relative when sigma_max >> sigma_mid
    il = 1.0 / lmax
    prod = det * det * il
    ssum = (c2 - prod) * il
    disc = ssum * ssum - 4.0 * prod
    disc = 0.0 if disc < 0.0 else disc
    lmid = 0.5 * (ssum + math.sqrt(disc))
    # sqrt(lmin / lmax) with lmin = prod / lmid: one division (divisions dominate the cost)
    x = math.sqrt(prod / (lmid * lmax))
    x = 0.0 if (lmid <= 0.0 or prod <= 0.0) else x
    x = 1.0 if p2 <= 1e-300 else x
    return 0.0 if tr <= 0.0 else x


_FAST_TR = 1e40     # tr(M) range of _inv_cond9_fast: its products reach tr^6 (outside: _inv_cond9)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _inv_cond9_fast(j00, j01, j02, j10, j11, j12, j20, j21, j22, s):
    """:func:`_inv_cond9` with two divisions fewer on the dependent chain: (x, in range).

    ``rr = det(M - qq I) / (2 p^3) = 3 det(M - qq I) sqrt(6 p2) / p2^2`` (no ``1/p``), and with ``P = det^2``,
    ``E = c2 lmax - P`` (= ssum lmax^2), ``lmin / lmax = 2 P / (E + sqrt(E^2 - 4 P lmax^3))`` (no
    ``1/lmax``). Agrees with it to rounding where tr(M) is in [1/_FAST_TR, _FAST_TR] and x finite
    (the second value), which the callers check (:func:`_cond_fixup`). In two halves
    (:func:`_lmax_fast`, :func:`_ratio_fast`), which the block kernel runs as two passes.
    """
    lmax, P, c2, tr, p2 = _lmax_fast(j00, j01, j02, j10, j11, j12, j20, j21, j22, s)
    return _ratio_fast(lmax, P, c2, tr, p2)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _lmax_fast(j00, j01, j02, j10, j11, j12, j20, j21, j22, s):
    # the largest eigenvalue of M: (lmax, P = det(M), c2, tr, p2)
    det, m00, m11, m22, m01, m02, m12, c2 = _gram9(j00, j01, j02, j10, j11, j12, j20, j21, j22, s)
    tr = m00 + m11 + m22
    qq = tr * _THIRD
    d0, d1, d2 = m00 - qq, m11 - qq, m22 - qq
    p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (m01 * m01 + m02 * m02 + m12 * m12)
    # rr = 3 dd / (p p2) with p = sqrt(p2 / 6) = r6 / 6: the division runs beside the square root
    r6 = math.sqrt(6.0 * p2)
    dd = d0 * (d1 * d2 - m12 * m12) - m01 * (m01 * d2 - m12 * m02) + m02 * (m01 * m12 - d1 * m02)
    rr = (3.0 * dd / (p2 * p2)) * r6
    rr = -1.0 if rr < -1.0 else rr
    rr = 1.0 if rr > 1.0 else rr
    return qq + (r6 * _THIRD) * cos_third_acos_estrin(rr), det * det, c2, tr, p2


@nb.njit(cache=True, inline="always", error_model="numpy")
def _ratio_fast(lmax, P, c2, tr, p2):
    # sqrt(lmin / lmax) from lmax, P = det(M) and c2: (x, in range)
    E = c2 * lmax - P
    F = E * E - 4.0 * P * (lmax * lmax * lmax)
    F = 0.0 if F < 0.0 else F
    den = E + math.sqrt(F)
    x = math.sqrt(2.0 * P / den)
    x = 0.0 if (den <= 0.0 or P <= 0.0) else x
    x = 1.0 if p2 <= 1e-300 else x
    x = 0.0 if tr <= 0.0 else x
    return x, (tr <= _FAST_TR and tr >= 1.0 / _FAST_TR and x <= 2.0)
