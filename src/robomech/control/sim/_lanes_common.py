"""Block layout of the lane-batched kernel and its per-lane helpers.

Shared by :mod:`robomech.control.sim._lanes` (the hand-written stages and the driver) and the
generated adaptive-law stages (:mod:`robomech.control.sim._lanes_mrac`). A block holds ``LN``
scenarios; row ``r`` of lane ``l`` is ``A[r * LN + l]``. The trigonometry, plant and solve
helpers take and return numbers only: the generated stages call them inside their lane loop,
where an array argument to an inlined helper left reference-count calls that kept it scalar.
"""

from __future__ import annotations

import numba as nb

from robomech.control.sim import _generic as K
from robomech.core.fastmath import SINCOS_MAX_ARG, sincos_branchless

#: scenarios per block (two AVX-512 vectors of doubles)
LN = 16

MX = 6 * 3 + K.est_size(3)    # rows of a state array (the most a law moves, n = 3)
# rows of IN (sized for n = 3; a smaller arm uses the first rows of each group)
R_TH = 0                      # true plant parameters
R_G = R_TH + K.n_theta(3)     # gains
R_RP = R_G + K.n_gains(3)     # reference parameters
R_GRAV = R_RP + K.n_ref(3)
R_CEPS = R_GRAV + 1
R_XMAX = R_CEPS + 1
R_R = R_XMAX + 1              # reference r, rd, rdd at the stage time
R_RD = R_R + 3
R_RDD = R_RD + 3
N_IN = R_RDD + 3
# rows of OUT
O_TAU = 0                     # applied torque
O_STICKY = O_TAU + 3          # 1: the lane was flagged (an angle outside the sincos reduction's range,
                              # a torque or state out of bounds or not finite) and leaves the lanes
O_ALIVE = O_STICKY + 1        # 1: the lane is a scenario still running in lanes
N_OUT = O_ALIVE + 1
RERUN = -2.0                  # fail[b, 0] of a lane left to the scalar kernel
# regions (in rows) of the block array B: the state X, the RK4 accumulator ACC, the stage input
# (updated in place to the next input by the generated MRAC stages), IN and OUT. One array, so that
# the generated MRAC stages (_lanes_mrac) address everything at constant distances; with separate
# arrays their loop needed more run-time overlap checks than LLVM's vectoriser allows.
BX = 0
BA = BX + MX
BT = BA + MX
BI = BT + MX
BO = BI + N_IN
# scratch rows a stage may use between its own lane loops (the PID stage's two passes: the
# trigonometry and tanh of the first, read by the plant in the second)
BS = BO + N_OUT
N_S = 12
N_B = BS + N_S


@nb.njit(cache=True, inline="always")
def _v3(A, row, n, l):
    # rows row .. row + n - 1 of lane l, zero-padded to three joints
    return (A[row * LN + l], A[(row + 1) * LN + l] if n >= 2 else 0.0, A[(row + 2) * LN + l] if n >= 3 else 0.0)


@nb.njit(cache=True, inline="always")
def _put(t, j, v):
    # t with entry j (a constant once the joint loops unroll) replaced by v
    if j == 0:
        return (v, t[1], t[2])
    if j == 1:
        return (t[0], v, t[2])
    return (t[0], t[1], v)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _emit(n, final, B, l, i, k, st):
    """Use the derivative ``k`` of state ``i`` at once, it is never stored: into the accumulator
    ``k1 + 2 k2 + 2 k3`` and the next stage input ``x + c k``, or with ``final`` (a constant) the
    update ``x + dt/6 (k1 + 2 k2 + 2 k3 + k4)``. Returns whether the updated value is out of
    bounds or not finite (final only). For the hand-written stages; like the generated MRAC stages
    they address the one block array ``B`` at constant distances and update the stage input (region
    ``BT``) in place, so every stage-input row of the lane must have been read before."""
    first, c, dt6 = st
    idx = i * LN + l
    x = B[BX * LN + idx]
    if final:
        v = x + dt6 * (B[BA * LN + idx] + k)
        B[BX * LN + idx] = v
        B[BT * LN + idx] = v
        return not (abs(v) <= B[(BI + R_XMAX) * LN + l])
    a = B[BA * LN + idx]
    B[BA * LN + idx] = k if first else a + 2.0 * k
    B[BT * LN + idx] = x + c * k
    return False


@nb.njit(cache=True, inline="always", error_model="numpy")
def _theta(B, l):
    # lane l's true plant parameters from the block array (the K.n_theta(3) = 15 rows of the largest
    # arm; a smaller arm reads its first ones)
    r = (BI + R_TH) * LN + l
    return (B[r], B[r + LN], B[r + 2 * LN], B[r + 3 * LN], B[r + 4 * LN], B[r + 5 * LN], B[r + 6 * LN],
            B[r + 7 * LN], B[r + 8 * LN], B[r + 9 * LN], B[r + 10 * LN], B[r + 11 * LN], B[r + 12 * LN],
            B[r + 13 * LN], B[r + 14 * LN])


@nb.njit(cache=True, inline="always")
def _mij(M, i, j):
    # entry (i, j) of the symmetric 3x3 stored as (M00, M01, M02, M11, M12, M22)
    a, b = (i, j) if i <= j else (j, i)
    return M[a * 3 - a * (a - 1) // 2 + b - a]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _trig(n, grav_on, q):
    """Pair cosines/sines ``cos/sin(phi_j - phi_k)`` for the pairs (0,1), (0,2), (1,2) and, with
    gravity, ``cos(phi_j)``, from the relative angles ``q`` (as ``_scalar._trig``); plus
    whether an angle is outside the reduction's range (or not finite)."""
    big = False
    c2 = s2 = c3 = s3 = 0.0
    c01 = s01 = c02 = s02 = c12 = s12 = 0.0
    if n >= 2:
        s2, c2 = sincos_branchless(q[1])
        big = big | (not (abs(q[1]) <= SINCOS_MAX_ARG))
        c01 = c2
        s01 = -s2
        if n == 3:
            s3, c3 = sincos_branchless(q[2])
            big = big | (not (abs(q[2]) <= SINCOS_MAX_ARG))
            c12 = c3
            s12 = -s3
            c02 = c2 * c3 - s2 * s3
            s02 = -(s2 * c3 + c2 * s3)
    h0 = h1 = h2 = 0.0
    if grav_on:
        s1, c1 = sincos_branchless(q[0])
        big = big | (not (abs(q[0]) <= SINCOS_MAX_ARG))
        h0 = c1
        if n >= 2:
            h1 = c1 * c2 - s1 * s2
            if n == 3:
                h2 = h1 * c3 - (s1 * c2 + c1 * s2) * s3
    return (c01, c02, c12), (s01, s02, s12), (h0, h1, h2), big


@nb.njit(cache=True, inline="always", error_model="numpy")
def _mass_bias(n, grav_on, fric_on, th, grav, cp, sp, cph, qd, v, tq):
    """``M(q)`` as (M00, M01, M02, M11, M12, M22) and ``h = C(q, qd) v + g(q) + f(qd)`` (relative
    joints), the operations of ``_scalar._mass_bias``; ``th`` the plant parameters (:func:`_theta`),
    ``tq = tanh(qd / eps)``."""
    na = n * (n + 1) // 2
    w0 = w1 = w2 = 0.0
    if grav_on:
        w0 = grav * th[na] * cph[0]
        if n >= 2:
            w1 = grav * th[na + 1] * cph[1]
        if n == 3:
            w2 = grav * th[na + 2] * cph[2]
    M00 = M01 = M02 = M11 = M12 = M22 = 0.0
    if n == 1:
        M00 = th[0]
    elif n == 2:
        A11, A12, A22 = th[0], th[1], th[2]
        m12 = A12 * cp[0]
        s = A12 * sp[0]
        w0 += s * (qd[0] + qd[1]) * (v[0] + v[1])
        w1 -= s * qd[0] * v[0]
        M11 = A22
        M01 = A22 + m12
        M00 = A11 + 2.0 * m12 + A22
    else:
        A11, A12, A13 = th[0], th[1], th[2]
        A22, A23, A33 = th[3], th[4], th[5]
        phid1 = qd[0]
        phid2 = phid1 + qd[1]
        phid3 = phid2 + qd[2]
        va1 = v[0]
        va2 = va1 + v[1]
        va3 = va2 + v[2]
        m12 = A12 * cp[0]
        m13 = A13 * cp[1]
        m23 = A23 * cp[2]
        s12 = A12 * sp[0]
        s13 = A13 * sp[1]
        s23 = A23 * sp[2]
        w0 += s12 * phid2 * va2 + s13 * phid3 * va3
        w1 += s23 * phid3 * va3 - s12 * phid1 * va1
        w2 -= s13 * phid1 * va1 + s23 * phid2 * va2
        M22 = A33
        M12 = A33 + m23
        M11 = A33 + 2.0 * m23 + A22
        M02 = A33 + m23 + m13
        M01 = M11 + m12 + m13
        M00 = M11 + 2.0 * (m12 + m13) + A11
    # h = T^T h_abs (suffix sums), then friction
    w = (w0, w1, w2)
    h = (0.0, 0.0, 0.0)
    acc = 0.0
    for j in range(n - 1, -1, -1):
        acc += w[j]
        h = _put(h, j, acc)
    for j in range(n):
        hj = h[j] + th[na + n + j] * qd[j]
        if fric_on:
            fc = th[na + 2 * n + j]
            # the scalar kernels skip a zero coefficient (adding +0: same value)
            hj = hj + fc * tq[j] if fc != 0.0 else hj
        h = _put(h, j, hj)
    return (M00, M01, M02, M11, M12, M22), h


@nb.njit(cache=True, inline="always", error_model="numpy")
def _solve(n, M, b):
    """``M x = b`` for the symmetric positive definite ``M`` (the adjugate of ``_scalar._solve``)."""
    if n == 1:
        return (b[0] / M[0], 0.0, 0.0)
    if n == 2:
        a, c, d = M[0], M[1], M[3]
        inv = 1.0 / (a * d - c * c)
        return ((d * b[0] - c * b[1]) * inv, (a * b[1] - c * b[0]) * inv, 0.0)
    a, bb, c, d, e, f = M[0], M[1], M[2], M[3], M[4], M[5]
    C00 = d * f - e * e
    C01 = c * e - bb * f
    C02 = bb * e - c * d
    C11 = a * f - c * c
    C12 = bb * c - a * e
    C22 = a * d - bb * bb
    inv = 1.0 / (a * C00 + bb * C01 + c * C02)
    return ((C00 * b[0] + C01 * b[1] + C02 * b[2]) * inv, (C01 * b[0] + C11 * b[1] + C12 * b[2]) * inv,
            (C02 * b[0] + C12 * b[1] + C22 * b[2]) * inv)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _plant(n, grav_on, fric_on, th, grav, cp, sp, cph, qd, tq, tau):
    """The plant's acceleration ``M^-1 (tau - h)`` at the true pose."""
    M, h = _mass_bias(n, grav_on, fric_on, th, grav, cp, sp, cph, qd, qd, tq)
    return _solve(n, M, (tau[0] - h[0], tau[1] - h[1], tau[2] - h[2]))
