"""Lane-batched RK4 for planar arms with 1-3 joints: scenarios side by side in SIMD lanes.

The scalar fast path (:mod:`robomech.control._kernels_fast`) runs one scenario per loop; a 3-DOF
RK4 step then costs about 130 ns, most of it in scalar ``sin``/``cos``/``tanh`` and dependent
multiply-add chains. Here the ``LN`` scenarios of a block advance together. Every per-scenario
quantity is a row of a block array (row ``r`` of lane ``l`` at ``A[r * LN + l]``), and each RK4
stage is one loop over lanes whose body

* reads only the stage state ``XT`` and the block's inputs ``IN`` (parameters, gains, reference),
* keeps every intermediate in local variables (registers),
* writes only the derivative, torque and flag rows of ``OUT``,
* is arithmetic, ``sqrt`` and selects (polynomial sincos/tanh from :mod:`robomech.core.fastmath`),

so LLVM vectorises it across lanes (a body that stored and re-read intermediates in one array
defeated its dependence analysis and ran scalar). The RK4 combinations are flat loops over
whole rows.

Same laws, state, gain and reference layouts, RK4 stages and projection as the scalar kernels,
operation for operation except the polynomial trigonometry and ``tanh`` (within ~2 ulp of libm)
and the reference polynomials written as products; tested against the generic kernel to rtol 1e-12
(tests/control/test_lane_kernels.py).

Covered: ``n <= 3``; PID, PD + gravity, computed torque, Horowitz and Sadegh MRAC (so the hybrid);
gravity; viscous and Coulomb friction; step, quintic and sine references; no measurement noise.
A block is uniform in controller kind, gravity on/off and Coulomb friction on/off: each
combination is its own compiled variant (compile-time constants, no branch on them in the lane
loop), compiled on first use and cached.

Anomalies are not handled in lanes: a lane whose torque or state leaves ``xmax`` (or is not
finite), or whose angle leaves the polynomial reduction's range, stops and its scenario is rerun
from the start by the scalar fast kernel, which then records exactly the failure the generic
kernel would (time, variable, joint). A healthy run never takes that path.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numba.core import types
from numba.extending import overload

from robomech.control import _kernels as K
from robomech.control import _kernels_fast as KF
from robomech.core.fastmath import SINCOS_MAX_ARG, sincos_branchless, tanh_branchless

PID, PD_GRAVITY, COMPUTED_TORQUE, HOROWITZ, SADEGH = K.PID, K.PD_GRAVITY, K.COMPUTED_TORQUE, K.HOROWITZ, K.SADEGH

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
O_K = 0                       # stage derivative
O_TAU = MX                    # applied torque
O_STICKY = O_TAU + 3          # 1: the lane was flagged (an angle outside the sincos reduction's range,
                              # a torque or state out of bounds or not finite) and leaves the lanes
O_ALIVE = O_STICKY + 1        # 1: the lane is a scenario still running in lanes
N_OUT = O_ALIVE + 1
# rows of SC (MRAC scratch between its phases)
S_E, S_Y, S_U, S_QD, S_AA, S_YT, S_PHID, S_VA, S_CP, S_SP, S_CPH, S_TQ = range(0, 36, 3)
S_FROZEN, S_BIG, S_BAD = range(36, 39)
N_SC = 40
# rows of TA (MRAC torque and Sadegh's absolute-coordinate sums, accumulated entry by entry)
T_TAU, T_ACC = 0, 3
N_TA = 8
RERUN = -2.0                  # fail[b, 0] of a lane left to the scalar kernel


#: the laws and sizes the lane kernel handles are those of the scalar fast kernel (noise aside)
covers = KF.covers


@nb.njit(cache=True, inline="always")
def _est_size(n):
    na = n * (n + 1) // 2
    return max(na + 3 * n, na + n * na)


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


@nb.njit(cache=True, inline="always")
def _cumsum(n, a):
    s0 = a[0]
    s1 = s0 + a[1] if n >= 2 else 0.0
    s2 = s1 + a[2] if n >= 3 else 0.0
    return (s0, s1, s2)


@nb.njit(cache=True, inline="always")
def _pair(n, c):
    # (j, k), j <= k, of the c-th upper-triangle entry in row-major order (n <= 3)
    j = (1 if c >= n else 0) + (1 if c >= 2 * n - 1 else 0)
    return j, c - (j * n - j * (j - 1) // 2) + j


@nb.njit(cache=True, inline="always")
def _mij(M, i, j):
    # entry (i, j) of the symmetric 3x3 stored as (M00, M01, M02, M11, M12, M22)
    a, b = (i, j) if i <= j else (j, i)
    return M[a * 3 - a * (a - 1) // 2 + b - a]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _trig(n, grav_on, q):
    """Pair cosines/sines ``cos/sin(phi_j - phi_k)`` for the pairs (0,1), (0,2), (1,2) and, with
    gravity, ``cos(phi_j)``, from the relative angles ``q`` (as ``_kernels_fast._trig``); plus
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
def _mass_bias(n, grav_on, fric_on, IN, l, cp, sp, cph, qd, v, tq):
    """``M(q)`` as (M00, M01, M02, M11, M12, M22) and ``h = C(q, qd) v + g(q) + f(qd)`` (relative
    joints), the operations of ``_kernels_fast._mass_bias``; ``tq = tanh(qd / eps)``."""
    na = n * (n + 1) // 2
    w0 = w1 = w2 = 0.0
    if grav_on:
        grav = IN[R_GRAV * LN + l]
        w0 = grav * IN[(R_TH + na) * LN + l] * cph[0]
        if n >= 2:
            w1 = grav * IN[(R_TH + na + 1) * LN + l] * cph[1]
        if n == 3:
            w2 = grav * IN[(R_TH + na + 2) * LN + l] * cph[2]
    M00 = M01 = M02 = M11 = M12 = M22 = 0.0
    if n == 1:
        M00 = IN[R_TH * LN + l]
    elif n == 2:
        A11, A12, A22 = IN[R_TH * LN + l], IN[(R_TH + 1) * LN + l], IN[(R_TH + 2) * LN + l]
        m12 = A12 * cp[0]
        s = A12 * sp[0]
        w0 += s * (qd[0] + qd[1]) * (v[0] + v[1])
        w1 -= s * qd[0] * v[0]
        M11 = A22
        M01 = A22 + m12
        M00 = A11 + 2.0 * m12 + A22
    else:
        A11, A12, A13 = IN[R_TH * LN + l], IN[(R_TH + 1) * LN + l], IN[(R_TH + 2) * LN + l]
        A22, A23, A33 = IN[(R_TH + 3) * LN + l], IN[(R_TH + 4) * LN + l], IN[(R_TH + 5) * LN + l]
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
        hj = h[j] + IN[(R_TH + na + n + j) * LN + l] * qd[j]
        if fric_on:
            fc = IN[(R_TH + na + 2 * n + j) * LN + l]
            # the scalar kernels skip a zero coefficient (adding +0: same value)
            hj = hj + fc * tq[j] if fc != 0.0 else hj
        h = _put(h, j, hj)
    return (M00, M01, M02, M11, M12, M22), h


@nb.njit(cache=True, inline="always", error_model="numpy")
def _solve(n, M, b):
    """``M x = b`` for the symmetric positive definite ``M`` (the adjugate of ``_kernels_fast._solve``)."""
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
def _outer(n, IN, l, r, rd, q, qd, xi):
    # both outer laws, chosen by a select (the flag is per lane)
    pid = IN[(R_G + 7 * n + 3) * LN + l] > 0.5
    u = (0.0, 0.0, 0.0)
    for i in range(n):
        kp = IN[(R_G + i) * LN + l]
        ki = IN[(R_G + n + i) * LN + l]
        kd = IN[(R_G + 2 * n + i) * LN + l]
        u_pid = kp * (r[i] - q[i]) + ki * xi[i] + kd * (rd[i] - qd[i])
        u_ipd = ki * xi[i] - kp * q[i] - kd * qd[i]
        u = _put(u, i, u_pid if pid else u_ipd)
    return u


@nb.njit(cache=True, inline="always", error_model="numpy")
def _emit(n, final, X, XN, ACC, IN, l, i, k, st):
    """Use the derivative ``k`` of state ``i`` (not an estimate) at once, it is never stored: into
    the accumulator ``k1 + 2 k2 + 2 k3`` and the next stage input ``x + c k``, or with ``final`` (a
    constant) the update ``x + dt/6 (k1 + 2 k2 + 2 k3 + k4)``. Returns whether the updated value is
    out of bounds or not finite (final only).

    The next input goes to XN, not to the stage input XT the laws read: a loop that read and wrote
    the rows of one array defeated LLVM's dependence analysis for the MRAC laws (scalar code).
    Estimates are updated by _estimates_update."""
    first, c, dt6 = st
    idx = i * LN + l
    if final:
        v = X[idx] + dt6 * (ACC[idx] + k)
        X[idx] = v
        XN[idx] = v
        return not (abs(v) <= IN[R_XMAX * LN + l])
    a = ACC[idx]
    ACC[idx] = k if first else a + 2.0 * k
    XN[idx] = X[idx] + c * k
    return False


@nb.njit(cache=True, inline="always", error_model="numpy")
def _model_following(n, final, X, XT, XN, ACC, IN, SC, TA, l, r, q, qd, st):
    """Per-lane part of Horowitz's and Sadegh's MRAC: outer laws for plant and model, the
    compensator output y, the model-following torque; emits the model and model-integral
    derivatives. Leaves u, y, e, the rates and the dead-zone state in SC, the torque in TA."""
    rd = _v3(IN, R_RD, n, l)
    xi = _v3(XT, 2 * n, n, l)
    xim = _v3(XT, 3 * n, n, l)
    qm = _v3(XT, 4 * n, n, l)
    qdm = _v3(XT, 5 * n, n, l)
    u = _outer(n, IN, l, r, rd, q, qd, xi)
    um = _outer(n, IN, l, r, rd, qm, qdm, xim)
    enorm = 0.0
    bad = False
    s_u = s_y = s_qd = s_m = 0.0
    for i in range(n):
        ei = q[i] - qm[i]
        edi = qd[i] - qdm[i]
        yi = -(edi + IN[(R_G + 5 * n + i) * LN + l] * ei)
        SC[(S_E + i) * LN + l] = ei
        SC[(S_Y + i) * LN + l] = yi
        SC[(S_U + i) * LN + l] = u[i]
        SC[(S_QD + i) * LN + l] = qd[i]
        TA[(T_TAU + i) * LN + l] = -IN[(R_G + 3 * n + i) * LN + l] * ei - IN[(R_G + 4 * n + i) * LN + l] * edi
        # absolute rates and T y for Sadegh's regressor (cumulative sums over the chain)
        s_u += u[i]
        s_y += yi
        s_qd += qd[i]
        s_m += qdm[i]
        SC[(S_AA + i) * LN + l] = s_u
        SC[(S_YT + i) * LN + l] = s_y
        SC[(S_PHID + i) * LN + l] = s_qd
        SC[(S_VA + i) * LN + l] = s_m
        TA[(T_ACC + i) * LN + l] = 0.0
        bad = bad | _emit(n, final, X, XN, ACC, IN, l, 4 * n + i, qdm[i], st)
        bad = bad | _emit(n, final, X, XN, ACC, IN, l, 5 * n + i, um[i], st)
        bad = bad | _emit(n, final, X, XN, ACC, IN, l, 3 * n + i, r[i] - qm[i], st)
        enorm += ei * ei
    dz = IN[(R_G + 7 * n + 1) * LN + l]
    # dead zone |e| < dz, compared squared: a sqrt call kept the lane loop scalar (the two tests can
    # differ only when |e|^2 rounds to within an ulp of dz^2)
    SC[S_FROZEN * LN + l] = 1.0 if (dz > 0.0) & (enorm < dz * dz) else 0.0
    SC[S_BAD * LN + l] = 1.0 if bad else 0.0


@nb.njit(cache=True, inline="always")
def _row(r):
    # offset of row r as an unsigned index: numba then emits no negative-index wraparound select,
    # which for a run-time row made LLVM gather instead of loading vectors
    return np.uint64(r * LN)


@nb.njit(cache=True, error_model="numpy")
def _horowitz_rates(n, XT, SC, TA, DTH):
    """Mhat (symmetric) then quadratic Nhat: their torque into TA, W^T y-type rates into DTH.
    Each entry is an outer loop, the lanes the inner (vectorised) one; each inner loop writes one
    row of TA and one of DTH and reads only other arrays (no dependence LLVM cannot resolve)."""
    o = 6 * n
    na = n * (n + 1) // 2
    for col in range(na):
        j, k = _pair(n, col)
        x, d = _row(o + col), _row(col)
        uj, uk, yj, yk = _row(S_U + j), _row(S_U + k), _row(S_Y + j), _row(S_Y + k)
        tj, tk = _row(T_TAU + j), _row(T_TAU + k)
        if j == k:
            for l in range(LN):
                i = np.uint64(l)
                TA[tj + i] += XT[x + i] * SC[uj + i]
                DTH[d + i] = SC[yj + i] * SC[uj + i]
        else:
            for l in range(LN):
                i = np.uint64(l)
                TA[tj + i] += XT[x + i] * SC[uk + i]
                DTH[d + i] = SC[yj + i] * SC[uk + i] + SC[yk + i] * SC[uj + i]
            for l in range(LN):
                i = np.uint64(l)
                TA[tk + i] += XT[x + i] * SC[uj + i]
    for c2 in range(n * na):
        r = c2 // na
        j, k = _pair(n, c2 % na)
        x, d = _row(o + na + c2), _row(na + c2)
        qj, qk, yr, tr = _row(S_QD + j), _row(S_QD + k), _row(S_Y + r), _row(T_TAU + r)
        for l in range(LN):
            i = np.uint64(l)
            qq = SC[qj + i] * SC[qk + i]
            TA[tr + i] += XT[x + i] * qq
            DTH[d + i] = SC[yr + i] * qq


@nb.njit(cache=True, error_model="numpy")
def _sadegh_rates(n, XT, IN, SC, TA, DTH):
    """Inertia and gravity columns of Sadegh's W Theta (absolute coordinates, W = T^T W_abs) into
    TA's acceleration rows, their W^T y rates into DTH (the friction columns are per lane, in
    _stage_mrac). Loop structure as in _horowitz_rates."""
    o = 6 * n
    na = n * (n + 1) // 2
    for col in range(na):
        j, k = _pair(n, col)
        x, d = _row(o + col), _row(col)
        aj, yj, aaj = _row(T_ACC + j), _row(S_YT + j), _row(S_AA + j)
        if j == k:
            for l in range(LN):
                i = np.uint64(l)
                TA[aj + i] += SC[aaj + i] * XT[x + i]
                DTH[d + i] = SC[aaj + i] * SC[yj + i]
        else:
            ak, yk, aak = _row(T_ACC + k), _row(S_YT + k), _row(S_AA + k)
            cjk, sjk = _row(S_CP + j + k - 1), _row(S_SP + j + k - 1)
            pj, pk, vj, vk = _row(S_PHID + j), _row(S_PHID + k), _row(S_VA + j), _row(S_VA + k)
            for l in range(LN):
                i = np.uint64(l)
                wj = SC[cjk + i] * SC[aak + i] + SC[sjk + i] * SC[pk + i] * SC[vk + i]
                wk = SC[cjk + i] * SC[aaj + i] - SC[sjk + i] * SC[pj + i] * SC[vj + i]
                TA[aj + i] += wj * XT[x + i]
                DTH[d + i] = wj * SC[yj + i] + wk * SC[yk + i]
            for l in range(LN):
                i = np.uint64(l)
                wk = SC[cjk + i] * SC[aaj + i] - SC[sjk + i] * SC[pj + i] * SC[vj + i]
                TA[ak + i] += wk * XT[x + i]
    g = _row(R_GRAV)
    for j in range(n):
        x, d = _row(o + na + j), _row(na + j)
        aj, yj, cj = _row(T_ACC + j), _row(S_YT + j), _row(S_CPH + j)
        for l in range(LN):
            i = np.uint64(l)
            wg = IN[g + i] * SC[cj + i]
            TA[aj + i] += wg * XT[x + i]
            DTH[d + i] = wg * SC[yj + i]


@nb.njit(cache=True, error_model="numpy")
def _estimates_update(n, kind, final, X, XT, XN, ACC, IN, OUT, SC, DTH, first, c, dt6):
    """Every estimate: its rate from DTH with sigma-modification, projection and dead-zone (as
    _kernels_fast), emitted like _emit (next stage input, or the update with the discrete
    projection and the bound check into O_STICKY). Estimates outer, lanes inner (vectorised)."""
    nb.literally(final)
    P = _est_size(n)
    og = R_G + 7 * n + 6
    sig, pr, fz, xm, sk = _row(R_G + 7 * n), _row(R_G + 7 * n + 5), _row(S_FROZEN), _row(R_XMAX), _row(O_STICKY)
    for cc in range(K.moved_states(n, kind) - 6 * n):
        x, d = _row(6 * n + cc), _row(cc)
        gm, lo_, hi_, t0 = _row(og + cc), _row(og + P + cc), _row(og + 2 * P + cc), _row(og + 3 * P + cc)
        for l in range(LN):
            i = np.uint64(l)
            thc = XT[x + i]
            lo = IN[lo_ + i]
            hi = IN[hi_ + i]
            rate = IN[gm + i] * DTH[d + i] - IN[sig + i] * (thc - IN[t0 + i])
            proj = IN[pr + i] > 0.5
            stop = ((thc >= hi) & (rate > 0.0)) | ((thc <= lo) & (rate < 0.0))
            rate = 0.0 if proj & stop else rate
            rate = 0.0 if SC[fz + i] != 0.0 else rate
            if final:
                v = X[x + i] + dt6 * (ACC[x + i] + rate)
                vp = hi if v > hi else (lo if v < lo else v)
                v = vp if proj else v
                X[x + i] = v
                XN[x + i] = v
                flag = OUT[sk + i]
                OUT[sk + i] = flag if abs(v) <= IN[xm + i] else 1.0
            else:
                a = ACC[x + i]
                ACC[x + i] = rate if first else a + 2.0 * rate
                XN[x + i] = X[x + i] + c * rate


@nb.njit(cache=True, inline="always", error_model="numpy")
def _lane_start(n, grav_on, fric_on, sadegh, XT, IN, l):
    # the stage pose, its trigonometry and tanh(qd / eps) (Coulomb friction, Sadegh's regressor)
    q = _v3(XT, 0, n, l)
    qd = _v3(XT, n, n, l)
    cp, sp, cph, big = _trig(n, grav_on, q)
    tq = (0.0, 0.0, 0.0)
    if fric_on or sadegh:
        ceps = IN[R_CEPS * LN + l]
        tq = (tanh_branchless(qd[0] / ceps), tanh_branchless(qd[1] / ceps) if n >= 2 else 0.0,
              tanh_branchless(qd[2] / ceps) if n >= 3 else 0.0)
    return q, qd, _v3(IN, R_R, n, l), cp, sp, cph, tq, big


@nb.njit(cache=True, inline="always", error_model="numpy")
def _lane_finish(n, anti_windup, grav_on, fric_on, final, X, XN, ACC, IN, OUT, l, q, qd, r, e, tau, cp, sp, cph, tq,
                 big, bad, st):
    """Actuator limits, the integrator (anti-windup by back-calculation, or the plain integral of
    ``r - q``), the plant ``M qdd = tau - h`` at the true pose, and the lane's flag."""
    kaw = IN[(R_G + 7 * n + 2) * LN + l]
    for i in range(n):
        tmax = IN[(R_G + 6 * n + i) * LN + l]
        t_cmd = tau[i]
        t_app = tmax if t_cmd > tmax else (-tmax if t_cmd < -tmax else t_cmd)
        tau = _put(tau, i, t_app)
        dI = e[i] + kaw * (t_app - t_cmd) if anti_windup else r[i] - q[i]
        bad = bad | _emit(n, final, X, XN, ACC, IN, l, 2 * n + i, dI, st)
        OUT[(O_TAU + i) * LN + l] = t_app
    M, h = _mass_bias(n, grav_on, fric_on, IN, l, cp, sp, cph, qd, qd, tq)
    acc = _solve(n, M, (tau[0] - h[0], tau[1] - h[1], tau[2] - h[2]))
    for i in range(n):
        bad = bad | _emit(n, final, X, XN, ACC, IN, l, i, qd[i], st)
        bad = bad | _emit(n, final, X, XN, ACC, IN, l, n + i, acc[i], st)
    # an angle out of the reduction's range, a torque (conservatively at every stage; the scalar
    # kernel checks stage 0) or an updated state out of bounds or not finite
    xmax = IN[R_XMAX * LN + l]
    ok = (abs(tau[0]) <= xmax) & (abs(tau[1]) <= xmax) & (abs(tau[2]) <= xmax)
    flag = OUT[O_STICKY * LN + l]
    OUT[O_STICKY * LN + l] = flag if ok & (not big) & (not bad) else 1.0


# One RK4 stage of every lane, one function per law (numba inlines before it prunes the branches
# of a literal argument, so one function for all laws inlined every law into every variant and
# took minutes to compile). Each is a vectorised loop over the constant LN lanes (with a run-time
# trip count LLVM left it scalar, 4.8x slower): the closed-loop derivative at the stage input XT,
# emitted state by state (_emit), the applied torque into OUT and the lane's flag into O_STICKY.

@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _stage_pid(n, grav_on, fric_on, final, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, first, c, dt6):
    nb.literally(n)
    nb.literally(grav_on)
    nb.literally(fric_on)
    nb.literally(final)
    st = (first, c, dt6)
    for l in range(LN):
        q, qd, r, cp, sp, cph, tq, big = _lane_start(n, grav_on, fric_on, False, XT, IN, l)
        rd = _v3(IN, R_RD, n, l)
        xi = _v3(XT, 2 * n, n, l)
        e = (0.0, 0.0, 0.0)
        tau = (0.0, 0.0, 0.0)
        for i in range(n):
            ei = r[i] - q[i]
            e = _put(e, i, ei)
            tau = _put(tau, i, IN[(R_G + i) * LN + l] * ei + IN[(R_G + n + i) * LN + l] * xi[i]
                       + IN[(R_G + 2 * n + i) * LN + l] * (rd[i] - qd[i]))
        _lane_finish(n, True, grav_on, fric_on, final, X, XN, ACC, IN, OUT, l, q, qd, r, e, tau, cp, sp, cph, tq,
                     big, False, st)


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _stage_model_based(n, kind, grav_on, fric_on, final, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, first, c, dt6):
    # PD + gravity compensation, or computed torque, with the true model
    nb.literally(n)
    nb.literally(kind)
    nb.literally(grav_on)
    nb.literally(fric_on)
    nb.literally(final)
    st = (first, c, dt6)
    zero = (0.0, 0.0, 0.0)
    ct = kind == COMPUTED_TORQUE
    for l in range(LN):
        q, qd, r, cp, sp, cph, tq, big = _lane_start(n, grav_on, fric_on, False, XT, IN, l)
        rd = _v3(IN, R_RD, n, l)
        rdd = _v3(IN, R_RDD, n, l)
        xi = _v3(XT, 2 * n, n, l)
        e = (0.0, 0.0, 0.0)
        a = (0.0, 0.0, 0.0)
        for i in range(n):
            ei = r[i] - q[i]
            e = _put(e, i, ei)
            a = _put(a, i, rdd[i] + IN[(R_G + i) * LN + l] * ei + IN[(R_G + n + i) * LN + l] * xi[i]
                     + IN[(R_G + 2 * n + i) * LN + l] * (rd[i] - qd[i]))
        # PD + gravity: the bias at zero velocity is gravity only (friction and Coriolis vanish)
        vc = qd if ct else zero
        Mc, hc = _mass_bias(n, grav_on, fric_on, IN, l, cp, sp, cph, vc, vc, tq if ct else zero)
        tau = (0.0, 0.0, 0.0)
        for i in range(n):
            if ct:
                s = hc[i]
                for k in range(n):
                    s += _mij(Mc, i, k) * a[k]
            else:
                s = IN[(R_G + i) * LN + l] * e[i] + IN[(R_G + 2 * n + i) * LN + l] * (rd[i] - qd[i]) + hc[i]
            tau = _put(tau, i, s)
        _lane_finish(n, ct, grav_on, fric_on, final, X, XN, ACC, IN, OUT, l, q, qd, r, e, tau, cp, sp, cph, tq,
                     big, False, st)


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _stage_mrac(n, kind, grav_on, fric_on, final, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, first, c, dt6):
    # Horowitz's or Sadegh's model-following MRAC (with either outer law: the hybrid too) in five
    # vectorised passes: per-lane trigonometry; model following; the estimate entries' torque and rates (entries
    # outer, lanes inner); per-lane friction columns, limits and plant; the estimate updates. One
    # fused lane loop left the entry loops rolled inside it, which kept it scalar.
    nb.literally(n)
    nb.literally(kind)
    nb.literally(grav_on)
    nb.literally(fric_on)
    nb.literally(final)
    st = (first, c, dt6)
    for l in range(LN):
        q, qd, r, cp, sp, cph, tq, big = _lane_start(n, grav_on, fric_on, kind == SADEGH, XT, IN, l)
        for i in range(3):
            SC[(S_CP + i) * LN + l] = cp[i]
            SC[(S_SP + i) * LN + l] = sp[i]
            SC[(S_CPH + i) * LN + l] = cph[i]
            SC[(S_TQ + i) * LN + l] = tq[i]
        SC[S_BIG * LN + l] = 1.0 if big else 0.0
    # (a separate loop: with the model following in the trigonometry's loop LLVM left both scalar)
    for l in range(LN):
        _model_following(n, final, X, XT, XN, ACC, IN, SC, TA, l, _v3(IN, R_R, n, l), _v3(XT, 0, n, l),
                         _v3(XT, n, n, l), st)
    if kind == HOROWITZ:
        _horowitz_rates(n, XT, SC, TA, DTH)
    else:
        _sadegh_rates(n, XT, IN, SC, TA, DTH)
    na = n * (n + 1) // 2
    o = 6 * n
    for l in range(LN):
        q = _v3(XT, 0, n, l)
        qd = _v3(XT, n, n, l)
        cp = (SC[S_CP * LN + l], SC[(S_CP + 1) * LN + l], SC[(S_CP + 2) * LN + l])
        sp = (SC[S_SP * LN + l], SC[(S_SP + 1) * LN + l], SC[(S_SP + 2) * LN + l])
        cph = (SC[S_CPH * LN + l], SC[(S_CPH + 1) * LN + l], SC[(S_CPH + 2) * LN + l])
        tq = (SC[S_TQ * LN + l], SC[(S_TQ + 1) * LN + l], SC[(S_TQ + 2) * LN + l])
        tau = _v3(TA, T_TAU, n, l)
        if kind == SADEGH:
            # T^T of the absolute-coordinate sums, the friction columns and their rates
            y = _v3(SC, S_Y, n, l)
            s = 0.0
            for j in range(n - 1, -1, -1):
                s += TA[(T_ACC + j) * LN + l]
                tau = _put(tau, j, tau[j] + (s + qd[j] * XT[(o + na + n + j) * LN + l]
                                             + tq[j] * XT[(o + na + 2 * n + j) * LN + l]))
                DTH[(na + n + j) * LN + l] = qd[j] * y[j]
                DTH[(na + 2 * n + j) * LN + l] = tq[j] * y[j]
        _lane_finish(n, False, grav_on, fric_on, final, X, XN, ACC, IN, OUT, l, q, qd, _v3(IN, R_R, n, l),
                     _v3(SC, S_E, n, l), tau, cp, sp, cph, tq, SC[S_BIG * LN + l] != 0.0,
                     SC[S_BAD * LN + l] != 0.0, st)
    _estimates_update(n, kind, final, X, XT, XN, ACC, IN, OUT, SC, DTH, first, c, dt6)


def _stage(n, kind, grav_on, fric_on, final, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, first, c, dt6):
    """One RK4 stage of every lane under the law ``kind`` (jitted code only; see _stage_for)."""
    raise TypeError("_stage runs inside jitted code only: its implementation is chosen by _stage_for while typing")


@overload(_stage, prefer_literal=True)
def _stage_for(n, kind, grav_on, fric_on, final, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, first, c, dt6):
    # the law is chosen while typing, from the literal kind: the others are never compiled here
    # (numba types the untaken branches of an `if kind == ...` on a literal argument)
    if not isinstance(kind, types.IntegerLiteral):
        return None
    if kind.literal_value == PID:
        def impl(n, kind, grav_on, fric_on, final, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, first, c, dt6):
            _stage_pid(n, grav_on, fric_on, final, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, first, c, dt6)
    elif kind.literal_value in (PD_GRAVITY, COMPUTED_TORQUE):
        def impl(n, kind, grav_on, fric_on, final, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, first, c, dt6):
            _stage_model_based(n, kind, grav_on, fric_on, final, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, first, c, dt6)
    else:
        def impl(n, kind, grav_on, fric_on, final, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, first, c, dt6):
            _stage_mrac(n, kind, grav_on, fric_on, final, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, first, c, dt6)
    return impl


@nb.njit(cache=True, error_model="numpy")
def _references(n, rk, IN, OUT, t):
    """Reference rows at ``t`` for every lane (quintic or sine; a step is constant and set once):
    ``K.ref_point``'s formulas with products for the powers and polynomial sincos (vectorised)."""
    if rk == K.REF_QUINTIC:
        for l in range(LN):
            T = IN[R_RP * LN + l]
            s = t / T
            s2 = s * s
            s3 = s2 * s
            s4 = s3 * s
            s5 = s4 * s
            done = t >= T
            for i in range(n):
                q0 = IN[(R_RP + 2 + i) * LN + l]
                qf = IN[(R_RP + 2 + n + i) * LN + l]
                d = qf - q0
                r = q0 + d * (10 * s3 - 15 * s4 + 6 * s5)
                rd = d * (30 * s2 - 60 * s3 + 30 * s4) / T
                rdd = d * (60 * s - 180 * s2 + 120 * s3) / (T * T)
                IN[(R_R + i) * LN + l] = qf if done else r
                IN[(R_RD + i) * LN + l] = 0.0 if done else rd
                IN[(R_RDD + i) * LN + l] = 0.0 if done else rdd
    else:
        for l in range(LN):
            om = IN[(R_RP + 1) * LN + l]
            arg = om * t
            sn, cs = sincos_branchless(arg)
            flag = OUT[O_STICKY * LN + l]
            OUT[O_STICKY * LN + l] = flag if abs(arg) <= SINCOS_MAX_ARG else 1.0
            for i in range(n):
                amp = IN[(R_RP + 2 + 2 * n + i) * LN + l]
                IN[(R_R + i) * LN + l] = IN[(R_RP + 2 + n + i) * LN + l] + amp * sn
                IN[(R_RD + i) * LN + l] = amp * om * cs
                IN[(R_RDD + i) * LN + l] = -amp * om * om * sn


@nb.njit(cache=True, error_model="numpy")
def _count_bad(OUT):
    """Number of live lanes that are flagged: a vectorised pass; the scalar work is in _stop, when
    there is any."""
    nbad = 0
    for l in range(LN):
        nbad += 1 if (OUT[O_STICKY * LN + l] != 0.0) & (OUT[O_ALIVE * LN + l] != 0.0) else 0
    return nbad


@nb.njit(cache=True, error_model="numpy")
def _stop(OUT, Lb):
    # the flagged lanes are no longer alive (they are rerun by the scalar kernel); returns how many
    # of the block's Lb scenarios still run
    alive = 0
    for l in range(LN):
        if OUT[O_STICKY * LN + l] != 0.0:
            OUT[O_ALIVE * LN + l] = 0.0
        alive += l < Lb and OUT[O_ALIVE * LN + l] != 0.0
    return alive


@nb.njit(cache=True, error_model="numpy")
def _run_block(n, kind, grav_on, fric_on, idx, th_true, grav, ceps, G, Rk, R, X0, dt, nsteps, rec_every, xmax,
               rec_x, rec_tau, fail):
    nb.literally(n)
    nb.literally(kind)
    nb.literally(grav_on)
    nb.literally(fric_on)
    Lb = idx.size
    nx = X0.shape[1]
    m = K.moved_states(n, kind)
    # one buffer, each array starting on a 64-byte boundary (a vector load never straddles lines)
    sizes = (MX * LN, MX * LN, MX * LN, MX * LN, N_IN * LN, N_OUT * LN, N_SC * LN, N_TA * LN, MX * LN)
    buf = np.zeros(sum(sizes) + 8)
    o = ((-buf.ctypes.data) % 64) // 8
    X = buf[o:o + sizes[0]]
    o += sizes[0]
    XT = buf[o:o + sizes[1]]
    o += sizes[1]
    XN = buf[o:o + sizes[2]]
    o += sizes[2]
    ACC = buf[o:o + sizes[3]]
    o += sizes[3]
    IN = buf[o:o + sizes[4]]
    o += sizes[4]
    OUT = buf[o:o + sizes[5]]
    o += sizes[5]
    SC = buf[o:o + sizes[6]]
    o += sizes[6]
    TA = buf[o:o + sizes[7]]
    o += sizes[7]
    DTH = buf[o:o + sizes[8]]
    rk = Rk[idx[0]]
    for l in range(Lb):
        OUT[O_ALIVE * LN + l] = 1.0
    for l in range(LN):
        # idle lanes of a partial block compute a copy of the first scenario (finite, never recorded)
        b = idx[l] if l < Lb else idx[0]
        for i in range(m):
            X[i * LN + l] = X0[b, i]
            XT[i * LN + l] = X0[b, i]
        for j in range(th_true.shape[1]):
            IN[(R_TH + j) * LN + l] = th_true[b, j]
        for j in range(G.shape[1]):
            IN[(R_G + j) * LN + l] = G[b, j]
        for j in range(R.shape[1]):
            IN[(R_RP + j) * LN + l] = R[b, j]
        IN[R_GRAV * LN + l] = grav[b]
        IN[R_CEPS * LN + l] = ceps[b]
        IN[R_XMAX * LN + l] = xmax
        for i in range(n):
            # a step reference is constant: r = q_f, rd = rdd = 0
            IN[(R_R + i) * LN + l] = R[b, 2 + n + i]
    nrec = rec_x.shape[1]
    hdt = 0.5 * dt
    dt6 = dt / 6.0
    for step in range(nsteps + 1):
        t = step * dt
        # last: the final sample (torque at the final state, no update), or no lane left
        last = step == nsteps
        for stage in range(4):
            if rk != K.REF_STEP and stage != 2:
                _references(n, rk, IN, OUT, t if stage == 0 else (t + dt if stage == 3 else t + hdt))
            if stage == 3:
                _stage(n, kind, grav_on, fric_on, True, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, False, 0.0, dt6)
            else:
                # (the last sample only needs the torque at the final state: c = 0, no update follows)
                c = 0.0 if last else (dt if stage == 2 else hdt)
                _stage(n, kind, grav_on, fric_on, False, X, XT, XN, ACC, IN, OUT, SC, TA, DTH, stage == 0, c, dt6)
            XT, XN = XN, XT
            if stage == 0:
                if _count_bad(OUT) > 0 and _stop(OUT, Lb) == 0:
                    last = True
                    break
                if step % rec_every == 0 and step // rec_every < nrec:
                    ri = step // rec_every
                    for l in range(Lb):
                        if OUT[O_ALIVE * LN + l] != 0.0:
                            b = idx[l]
                            for i in range(m):
                                rec_x[b, ri, i] = X[i * LN + l]
                            for i in range(m, nx):
                                rec_x[b, ri, i] = X0[b, i]
                            for i in range(n):
                                rec_tau[b, ri, i] = OUT[(O_TAU + i) * LN + l]
                if last:
                    break
        if last:
            break
        if _count_bad(OUT) > 0 and _stop(OUT, Lb) == 0:
            break
    # stopped lanes: marked for the rerun by the scalar kernel (simulate_batch), which then records
    # the exact failure
    for l in range(Lb):
        if OUT[O_ALIVE * LN + l] == 0.0:
            fail[idx[l], 0] = RERUN


@nb.njit(cache=True, parallel=True, error_model="numpy")
def _drive(n, kind, grav_on, fric_on, blocks, order, th_true, grav, ceps, G, Rk, R, X0, dt, nsteps, rec_every, xmax,
           rec_x, rec_tau, fail):
    # n, kind, grav_on, fric_on are compile-time constants: each combination is its own kernel
    nb.literally(n)
    nb.literally(kind)
    nb.literally(grav_on)
    nb.literally(fric_on)
    for bi in nb.prange(blocks.shape[0]):
        idx = order[blocks[bi, 0]:blocks[bi, 1]]
        _run_block(n, kind, grav_on, fric_on, idx, th_true, grav, ceps, G, Rk, R, X0, dt, nsteps, rec_every, xmax,
                   rec_x, rec_tau, fail)


def lane_eligible(n: int, kinds, R) -> np.ndarray:
    """Scenarios the lane kernel takes: a covered kind, ``n <= 3``, no measurement noise."""
    ok = np.array([covers(n, int(k)) for k in np.asarray(kinds)], dtype=bool)
    return ok & (np.abs(R[:, 2 + 3 * n:2 + 4 * n]).max(axis=1) == 0.0)


def simulate_batch(n, kinds, th_true, grav, ceps, G, Rk, R, X0, dt, nsteps, rec_every, xmax, rec_x, rec_tau, fail):
    """RK4 over a batch of lane-eligible scenarios (:func:`lane_eligible`); same arguments and outputs
    as :func:`robomech.control._kernels.simulate_batch`.

    Scenarios are grouped by (kind, gravity on, Coulomb friction on, reference kind) and cut into
    blocks of ``LN``; each group runs its compiled variant, blocks in parallel (numba threads).
    """
    n = int(n)
    kinds = np.asarray(kinds, dtype=np.int64)
    Rk = np.asarray(Rk, dtype=np.int64)
    na = n * (n + 1) // 2
    gon = np.asarray(grav) != 0.0
    fon = (np.asarray(th_true)[:, na + 2 * n:na + 3 * n] != 0.0).any(axis=1)
    keys = np.stack([kinds, gon, fon, Rk], axis=1)
    for key in np.unique(keys, axis=0):
        sel = np.nonzero((keys == key).all(axis=1))[0].astype(np.int64)
        starts = np.arange(0, sel.size, LN)
        blocks = np.stack([starts, np.minimum(starts + LN, sel.size)], axis=1).astype(np.int64)
        _variant(n, int(key[0]), bool(key[1]), bool(key[2]))(
            n, int(key[0]), bool(key[1]), bool(key[2]), blocks, sel, th_true, grav, ceps, G, Rk, R, X0, float(dt),
            int(nsteps), int(rec_every), float(xmax), rec_x, rec_tau, fail)
    redo = np.nonzero(fail[:, 0] == RERUN)[0]
    if redo.size:
        rx, rt, fl = np.zeros_like(rec_x[redo]), np.zeros_like(rec_tau[redo]), np.full((redo.size, fail.shape[1]), -1.0)
        KF.simulate_batch(n, kinds[redo], th_true[redo], grav[redo], ceps[redo], G[redo], Rk[redo], R[redo], X0[redo],
                          dt, nsteps, rec_every, xmax, rx, rt, fl)
        rec_x[redo], rec_tau[redo], fail[redo] = rx, rt, fl


_ENTRY = {}


def _variant(n: int, kind: int, grav_on: bool, fric_on: bool):
    """The compiled ``_drive`` for one (n, kind, gravity, friction) combination, called directly: a call
    through the dispatcher re-resolves the literal arguments every time (about 11 ms)."""
    key = (n, kind, grav_on, fric_on)
    if key not in _ENTRY:
        def through_dispatcher(*args):
            _drive(*args)
            for sig, cres in _drive.overloads.items():
                if tuple(getattr(t, "literal_value", None) for t in sig[:4]) == key:
                    _ENTRY[key] = cres.entry_point
                    break
        return through_dispatcher
    return _ENTRY[key]
