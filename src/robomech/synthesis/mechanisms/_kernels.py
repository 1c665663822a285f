"""numba kernels: the inverse condition number of a 6-UPS's J~ over many poses (GCI sums).

Per pose (``x, y, z, rx, ry, rz``, ``R = Rx Ry Rz``): the six legs' IK and limit checks, the rows
``[(r_i x s_i)/L_c, s_i]`` of ``J~``, ``M = J~^T J~ / trace`` (6x6), a Householder reduction of M
to tridiagonal form and the extreme eigenvalues by Laguerre's iteration on the tridiagonal
characteristic polynomial (three-term recurrence for p, p', p''), started outside the spectrum
at the Gershgorin bounds, where it converges monotonically (cubically for a simple root).
``1/cond = sqrt(lambda_min / lambda_max)``: the 2-norm condition number, the definition of the
3PU*S-PU's GCI (:mod:`robomech.synthesis.puspu._kernels`). Accuracy: the eigenvalues of M are
exact to about ``eps * lambda_max``, so ``1/cond`` carries an absolute error of about
``eps cond / 2`` (tests compare with ``np.linalg.cond``).

Two routes compute the same algorithm:

* **scalar** (``inverse_condition6``, ``ups_inverse_condition_reference``): one pose at a time, the
  test reference;
* **block** (``ups_gci_sums``, ``ups_inverse_condition``, ``inverse_condition6_block``): the hot
  path, written the way :mod:`robomech.synthesis.puspu._kernels` is. Poses go in sub-blocks of
  :data:`_SUB` as structure-of-arrays rows (one row per matrix entry, one column per pose); every
  per-pose step is an innermost loop over the block's poses whose body is arithmetic, sqrt or a
  select (no libm call, no branch), so LLVM vectorises it across poses. The design constants (base
  and platform points, strokes, cosines of the joint limits, ``1/L_c``) are hoisted into scalars
  before the pose loop. The Laguerre iteration runs in lock step over the block: a pose that has
  stopped keeps its value (a select) and the block stops when every pose has, so each pose follows
  the scalar route's iteration on its own (the step is rearranged: the same to rounding). The sums
  use fixed 4096-pose chunks and a serial reduction, so results do not depend on the thread count.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from robomech.core.fastmath import SINCOS_MAX_ARG, sincos_branchless


@nb.njit(cache=True, inline="always", error_model="numpy")
def _char(d, e2, x):
    p0, p1 = 1.0, d[0] - x
    q0, q1 = 0.0, -1.0
    r0, r1 = 0.0, 0.0
    for k in range(1, 6):
        a = d[k] - x
        p2 = a * p1 - e2[k - 1] * p0
        q2 = a * q1 - p1 - e2[k - 1] * q0
        r2 = a * r1 - 2.0 * q1 - e2[k - 1] * r0
        p0, p1, q0, q1, r0, r1 = p1, p2, q1, q2, r1, r2
    return p1, q1, r1


@nb.njit(cache=True, error_model="numpy")
def _laguerre(d, e2, x, down):
    n = 6.0
    for _ in range(100):
        p, dp, ddp = _char(d, e2, x)
        if p == 0.0:
            return x
        G = dp / p
        H = G * G - ddp / p
        s = math.sqrt(max((n - 1.0) * (n * H - G * G), 0.0))
        den = G + s if G >= 0 else G - s
        if den == 0.0:
            return x
        xn = x - n / den
        if (down and not xn < x) or (not down and not xn > x):
            return x
        if abs(xn - x) <= 4e-16 * max(abs(x), 1e-300):
            return xn
        x = xn
    return x


@nb.njit(cache=True, error_model="numpy")
def _tridiag6(A, d, e2, v, w):
    # Householder reduction of the symmetric 6x6 A (overwritten) to tridiagonal (d, e^2)
    for k in range(4):
        s = 0.0
        for i in range(k + 1, 6):
            s += A[i, k] * A[i, k]
        nx = math.sqrt(s)
        if nx == 0.0:
            d[k] = A[k, k]
            e2[k] = 0.0
            continue
        alpha = -nx if A[k + 1, k] >= 0 else nx
        for i in range(6):
            v[i] = 0.0
        for i in range(k + 1, 6):
            v[i] = A[i, k]
        v[k + 1] -= alpha
        vtv = s - A[k + 1, k] * A[k + 1, k] + v[k + 1] * v[k + 1]
        beta = 2.0 / vtv
        for i in range(k + 1, 6):
            acc = 0.0
            for j in range(k + 1, 6):
                acc += A[i, j] * v[j]
            w[i] = beta * acc
        K = 0.0
        for i in range(k + 1, 6):
            K += v[i] * w[i]
        K *= 0.5 * beta
        for i in range(k + 1, 6):
            w[i] -= K * v[i]
        for i in range(k + 1, 6):
            for j in range(k + 1, 6):
                A[i, j] -= v[i] * w[j] + w[i] * v[j]
        d[k] = A[k, k]
        e2[k] = alpha * alpha
    d[4] = A[4, 4]
    d[5] = A[5, 5]
    e2[4] = A[5, 4] * A[5, 4]


@nb.njit(cache=True, error_model="numpy")
def inverse_condition6(J, W):
    """``1/cond(J)`` of a 6x6 matrix (0 where singular); ``W`` a (10, 6) work array."""
    M = W[:6]
    tr = 0.0
    for i in range(6):
        for j in range(i, 6):
            acc = 0.0
            for k in range(6):
                acc += J[k, i] * J[k, j]
            M[i, j] = acc
            M[j, i] = acc
        tr += M[i, i]
    if not tr > 0.0 or not math.isfinite(tr):
        return 0.0
    for i in range(6):
        for j in range(6):
            M[i, j] /= tr
    d, e2 = W[6], W[7]
    _tridiag6(M, d, e2, W[8], W[9])
    hi, lo = -1e300, 1e300
    for i in range(6):
        r = 0.0
        if i > 0:
            r += math.sqrt(e2[i - 1])
        if i < 5:
            r += math.sqrt(e2[i])
        hi = max(hi, d[i] + r)
        lo = min(lo, d[i] - r)
    # M is positive semi-definite with trace 1: its spectrum lies in [max(lo, 0), min(hi, 1)]
    lmax = _laguerre(d, e2, min(hi, 1.0), True)
    lmin = _laguerre(d, e2, max(lo, 0.0), False)
    if not lmax > 0.0:
        return 0.0
    return math.sqrt(max(lmin, 0.0) / lmax)


@nb.njit(cache=True, error_model="numpy")
def _ups_pose(Q, s, B, Pp, stroke, cos_lim, Lc, J):
    x, y, z, a, b, c = Q[s, 0], Q[s, 1], Q[s, 2], Q[s, 3], Q[s, 4], Q[s, 5]
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    # R = Rx(a) Ry(b) Rz(c)
    r00, r01, r02 = cb * cc, -cb * sc, sb
    r10, r11, r12 = sa * sb * cc + ca * sc, -sa * sb * sc + ca * cc, -sa * cb
    r20, r21, r22 = -ca * sb * cc + sa * sc, ca * sb * sc + sa * cc, ca * cb
    for i in range(6):
        px, py, pz = Pp[i, 0], Pp[i, 1], Pp[i, 2]
        rx = r00 * px + r01 * py + r02 * pz
        ry = r10 * px + r11 * py + r12 * pz
        rz = r20 * px + r21 * py + r22 * pz
        lx, ly, lz = x + rx - B[i, 0], y + ry - B[i, 1], z + rz - B[i, 2]
        u = math.sqrt(lx * lx + ly * ly + lz * lz)
        if not (u >= stroke[i, 0] and u <= stroke[i, 1]) or u == 0.0:
            return False
        inv = 1.0 / u
        sx, sy, sz = lx * inv, ly * inv, lz * inv
        if sz < cos_lim[i, 0] or sx * r02 + sy * r12 + sz * r22 < cos_lim[i, 1]:
            return False
        J[i, 0] = (ry * sz - rz * sy) / Lc
        J[i, 1] = (rz * sx - rx * sz) / Lc
        J[i, 2] = (rx * sy - ry * sx) / Lc
        J[i, 3], J[i, 4], J[i, 5] = sx, sy, sz
    return True


@nb.njit(cache=True, error_model="numpy")
def _ups_chunk(Q, j0, j1, B, Pp, stroke, cos_lim, Lc, out):
    J = np.empty((6, 6))
    W = np.empty((10, 6))
    s1, s2, cnt = 0.0, 0.0, 0.0
    for s in range(j0, j1):
        if _ups_pose(Q, s, B, Pp, stroke, cos_lim, Lc, J):
            v = inverse_condition6(J, W)
            if out.shape[0]:
                out[s] = v
            s1 += v
            s2 += v * v
            cnt += 1.0
        elif out.shape[0]:
            out[s] = -1.0
    return s1, s2, cnt


@nb.njit(cache=True, error_model="numpy")
def ups_inverse_condition_reference(Q, B, Pp, stroke, cos_lim, Lc):
    """Per pose ``1/cond(J~)`` of a 6-UPS (-1 where unreachable), by the scalar route (tests)."""
    out = np.empty(Q.shape[0])
    _ups_chunk(Q, 0, Q.shape[0], B, Pp, stroke, cos_lim, Lc, out)
    return out


# ---------------------------------------------------------------------------------------------
# Block route: the same algorithm over sub-blocks of poses, structure-of-arrays, vectorised by LLVM
# across the poses of a block. No fastmath (no reassociation): a pose gives the same bits in any
# lane, block, chunk or thread. Reductions LLVM may vectorise are integer ones (the stop count);
# the floating-point sums run in pose order. The phase functions are inlined into the function
# that allocates the work array (constant shape): its row stride is then a compile-time constant,
# so LLVM proves the rows of one loop disjoint; through an argument array it cannot, needs a
# runtime check per pair of rows and, past its limit (a dozen), leaves the loop scalar (measured:
# the legs' loop, 23 rows, ran 10x slower).

_SUB = 64       # poses per sub-block: the work array (70 x 64 doubles, 36 kB) stays in L1; the lock-step
                # Laguerre loop runs as long as the block's slowest pose (64 and 128 measured alike, 32 slower)
# rows of the work array (one column per pose of the sub-block)
_X = 0          # 6: the pose coordinates x, y, z, rx, ry, rz
_T = 6          # 6: sin rx, cos rx, sin ry, cos ry, sin rz, cos rz
_M = 12         # 21: M = J~^T J~ / trace, lower triangle row by row (i >= j)
_REACH = 33     # 1.0 where every leg is within its limits
_GOOD = 34      # 1.0 where, in addition, the trace is positive and finite
_D = 35         # 6: the tridiagonal's diagonal
_E = 41         # 5: its squared off-diagonal
_V = 46         # 6: Householder vector entry k + 1 (the entries below are M's column k itself)
_W = 52         # 6: w = beta M v, then w - K v
_S = 58         # |x|^2 of the column being reduced, then K
_BETA = 59
_XHI = 60       # Laguerre: the lambda_max iterate and its stop flag, the lambda_min iterate and its flag
_SHI = 61
_XLO = 62
_SLO = 63
_VAL = 64       # 1/cond (0 where unreachable or singular)
_EA = 65        # 5: |off-diagonal| (for the Gershgorin bounds, without a square root)
_ROWS = 70
_MAXIT = 100    # Laguerre steps at most (as the scalar route)


@nb.njit(cache=True, inline="always")
def _ix(i, j):
    """Row of M[i, j] (either triangle) in the work array."""
    return _M + (i * (i + 1)) // 2 + j if i >= j else _M + (j * (j + 1)) // 2 + i


@nb.njit(cache=True)
def _trig_fixup6(W, n):
    # angles beyond the branch-free reduction's range go to libm; a separate function so that no
    # libm call sits in the vectorised loop
    for i in range(n):
        for c in range(3):
            a = W[_X + 3 + c, i]
            if not abs(a) <= SINCOS_MAX_ARG:
                W[_T + 2 * c, i] = math.sin(a)
                W[_T + 2 * c + 1, i] = math.cos(a)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _pose_rows(Q, j0, j1, W):
    """Rows x..rz and the sines and cosines of poses Q[j0:j1] (S, 6)."""
    n = j1 - j0
    big = 0
    for i in range(n):
        for c in range(6):
            W[_X + c, i] = Q[j0 + i, c]
        big += ((abs(Q[j0 + i, 3]) <= SINCOS_MAX_ARG) & (abs(Q[j0 + i, 4]) <= SINCOS_MAX_ARG)
                & (abs(Q[j0 + i, 5]) <= SINCOS_MAX_ARG)) == 0
    for i in range(n):
        sa, ca = sincos_branchless(W[_X + 3, i])
        sb, cb = sincos_branchless(W[_X + 4, i])
        sc, cc = sincos_branchless(W[_X + 5, i])
        W[_T, i] = sa
        W[_T + 1, i] = ca
        W[_T + 2, i] = sb
        W[_T + 3, i] = cb
        W[_T + 4, i] = sc
        W[_T + 5, i] = cc
    if big:
        _trig_fixup6(W, n)


@nb.njit(cache=True)
def _leg_consts(B, Pp, stroke, cos_lim, i):
    return (Pp[i, 0], Pp[i, 1], Pp[i, 2], B[i, 0], B[i, 1], B[i, 2], stroke[i, 0], stroke[i, 1],
            cos_lim[i, 0], cos_lim[i, 1])


@nb.njit(cache=True, inline="always", error_model="numpy")
def _ups_leg(g, x, y, z, R, iLc):
    """One UPS leg, branch-free: (within limits, row [(r x s)/L_c, s] of J~). Same checks as _ups_pose."""
    px, py, pz, bx, by, bz, umin, umax, clb, clp = g
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    rx = r00 * px + r01 * py + r02 * pz
    ry = r10 * px + r11 * py + r12 * pz
    rz = r20 * px + r21 * py + r22 * pz
    lx, ly, lz = x + rx - bx, y + ry - by, z + rz - bz
    u = math.sqrt(lx * lx + ly * ly + lz * lz)
    inv = 1.0 / u
    sx, sy, sz = lx * inv, ly * inv, lz * inv
    ok = (u >= umin) & (u <= umax) & (u != 0.0) & (sz >= clb) & (sx * r02 + sy * r12 + sz * r22 >= clp)
    return ok, (ry * sz - rz * sy) * iLc, (rz * sx - rx * sz) * iLc, (rx * sy - ry * sx) * iLc, sx, sy, sz


@nb.njit(cache=True, inline="always")
def _dot6(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _ups_rows(W, n, B, Pp, stroke, cos_lim, iLc):
    """Per pose of the sub-block: the legs' limits and M = J~^T J~ / trace into the work rows."""
    g0 = _leg_consts(B, Pp, stroke, cos_lim, 0)
    g1 = _leg_consts(B, Pp, stroke, cos_lim, 1)
    g2 = _leg_consts(B, Pp, stroke, cos_lim, 2)
    g3 = _leg_consts(B, Pp, stroke, cos_lim, 3)
    g4 = _leg_consts(B, Pp, stroke, cos_lim, 4)
    g5 = _leg_consts(B, Pp, stroke, cos_lim, 5)
    sixth = 1.0 / 6.0
    for i in range(n):
        x, y, z = W[_X, i], W[_X + 1, i], W[_X + 2, i]
        sa, ca, sb, cb, sc, cc = W[_T, i], W[_T + 1, i], W[_T + 2, i], W[_T + 3, i], W[_T + 4, i], W[_T + 5, i]
        # R = Rx(a) Ry(b) Rz(c)
        R = (cb * cc, -cb * sc, sb, sa * sb * cc + ca * sc, -sa * sb * sc + ca * cc, -sa * cb,
             -ca * sb * cc + sa * sc, ca * sb * sc + sa * cc, ca * cb)
        k0, a00, a01, a02, a03, a04, a05 = _ups_leg(g0, x, y, z, R, iLc)
        k1, a10, a11, a12, a13, a14, a15 = _ups_leg(g1, x, y, z, R, iLc)
        k2, a20, a21, a22, a23, a24, a25 = _ups_leg(g2, x, y, z, R, iLc)
        k3, a30, a31, a32, a33, a34, a35 = _ups_leg(g3, x, y, z, R, iLc)
        k4, a40, a41, a42, a43, a44, a45 = _ups_leg(g4, x, y, z, R, iLc)
        k5, a50, a51, a52, a53, a54, a55 = _ups_leg(g5, x, y, z, R, iLc)
        ok = k0 & k1 & k2 & k3 & k4 & k5
        # columns of J~ (legs in order) and M = J~^T J~ (sums over the legs in leg order)
        c0 = (a00, a10, a20, a30, a40, a50)
        c1 = (a01, a11, a21, a31, a41, a51)
        c2 = (a02, a12, a22, a32, a42, a52)
        c3 = (a03, a13, a23, a33, a43, a53)
        c4 = (a04, a14, a24, a34, a44, a54)
        c5 = (a05, a15, a25, a35, a45, a55)
        m00 = _dot6(c0, c0)
        m11 = _dot6(c1, c1)
        m22 = _dot6(c2, c2)
        m33 = _dot6(c3, c3)
        m44 = _dot6(c4, c4)
        m55 = _dot6(c5, c5)
        tr = m00 + m11 + m22 + m33 + m44 + m55
        good = ok & (tr > 0.0) & (tr < math.inf)
        # a lane without a usable M gets I/6 (harmless below) and starts stopped
        it = 1.0 / tr if good else 0.0
        dg = 0.0 if good else sixth
        W[_M + 0, i] = m00 * it + dg
        W[_M + 1, i] = _dot6(c1, c0) * it
        W[_M + 2, i] = m11 * it + dg
        W[_M + 3, i] = _dot6(c2, c0) * it
        W[_M + 4, i] = _dot6(c2, c1) * it
        W[_M + 5, i] = m22 * it + dg
        W[_M + 6, i] = _dot6(c3, c0) * it
        W[_M + 7, i] = _dot6(c3, c1) * it
        W[_M + 8, i] = _dot6(c3, c2) * it
        W[_M + 9, i] = m33 * it + dg
        W[_M + 10, i] = _dot6(c4, c0) * it
        W[_M + 11, i] = _dot6(c4, c1) * it
        W[_M + 12, i] = _dot6(c4, c2) * it
        W[_M + 13, i] = _dot6(c4, c3) * it
        W[_M + 14, i] = m44 * it + dg
        W[_M + 15, i] = _dot6(c5, c0) * it
        W[_M + 16, i] = _dot6(c5, c1) * it
        W[_M + 17, i] = _dot6(c5, c2) * it
        W[_M + 18, i] = _dot6(c5, c3) * it
        W[_M + 19, i] = _dot6(c5, c4) * it
        W[_M + 20, i] = m55 * it + dg
        W[_REACH, i] = 1.0 if ok else 0.0
        W[_GOOD, i] = 1.0 if good else 0.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def _tridiag_rows(W, n):
    """Householder reduction of every pose's M (rows _M) to tridiagonal (rows _D, _E): _tridiag6, per
    elementary step one loop over the poses; a zero column gives beta = 0 (no reflection)."""
    for k in range(4):
        a = _ix(k + 1, k)
        for i in range(n):
            W[_S, i] = W[a, i] * W[a, i]
        for r in range(k + 2, 6):
            a = _ix(r, k)
            for i in range(n):
                W[_S, i] += W[a, i] * W[a, i]
        a1, akk = _ix(k + 1, k), _ix(k, k)
        for i in range(n):
            s = W[_S, i]
            nx = math.sqrt(s)
            x1 = W[a1, i]
            alpha = -nx if x1 >= 0.0 else nx
            v1 = x1 - alpha
            vtv = s - x1 * x1 + v1 * v1
            zero = nx == 0.0
            W[_BETA, i] = 0.0 if zero else 2.0 / vtv
            W[_V + k + 1, i] = v1
            W[_D + k, i] = W[akk, i]
            W[_E + k, i] = 0.0 if zero else alpha * alpha
            W[_EA + k, i] = 0.0 if zero else nx
        # v_r: the Householder vector's rows (entry k + 1 in _V, the others M's column k)
        # w_r = beta sum_c M[r, c] v_c
        for r in range(k + 1, 6):
            wr = _W + r
            a = _ix(r, k + 1)
            vr = _V + k + 1
            for i in range(n):
                W[wr, i] = W[a, i] * W[vr, i]
            for c in range(k + 2, 6):
                a = _ix(r, c)
                vc = _ix(c, k)
                for i in range(n):
                    W[wr, i] += W[a, i] * W[vc, i]
            for i in range(n):
                W[wr, i] = W[_BETA, i] * W[wr, i]
        # K = beta / 2 sum_r v_r w_r
        for i in range(n):
            W[_S, i] = W[_V + k + 1, i] * W[_W + k + 1, i]
        for r in range(k + 2, 6):
            vr, wr = _ix(r, k), _W + r
            for i in range(n):
                W[_S, i] += W[vr, i] * W[wr, i]
        for i in range(n):
            W[_S, i] *= 0.5 * W[_BETA, i]
        for r in range(k + 1, 6):
            vr, wr = (_V + k + 1) if r == k + 1 else _ix(r, k), _W + r
            for i in range(n):
                W[wr, i] -= W[_S, i] * W[vr, i]
        # M <- M - v w^T - w v^T on the trailing block (lower triangle)
        for r in range(k + 1, 6):
            vr, wr = (_V + k + 1) if r == k + 1 else _ix(r, k), _W + r
            for c in range(k + 1, r + 1):
                vc, wc = (_V + k + 1) if c == k + 1 else _ix(c, k), _W + c
                a = _ix(r, c)
                for i in range(n):
                    W[a, i] -= W[vr, i] * W[wc, i] + W[wr, i] * W[vc, i]
    a44, a54, a55 = _ix(4, 4), _ix(5, 4), _ix(5, 5)
    for i in range(n):
        W[_D + 4, i] = W[a44, i]
        W[_D + 5, i] = W[a55, i]
        W[_E + 4, i] = W[a54, i] * W[a54, i]
        W[_EA + 4, i] = abs(W[a54, i])


@nb.njit(cache=True, inline="always")
def _rec(a, f, p0, p1, q0, q1, r0, r1):
    return p1, a * p1 - f * p0, q1, a * q1 - p1 - f * q0, r1, a * r1 - 2.0 * q1 - f * r0


@nb.njit(cache=True, inline="always")
def _char6(d0, d1, d2, d3, d4, d5, f0, f1, f2, f3, f4, x):
    """_char unrolled: the tridiagonal's characteristic polynomial and its two derivatives at x."""
    p0, p1, q0, q1, r0, r1 = 1.0, d0 - x, 0.0, -1.0, 0.0, 0.0
    p0, p1, q0, q1, r0, r1 = _rec(d1 - x, f0, p0, p1, q0, q1, r0, r1)
    p0, p1, q0, q1, r0, r1 = _rec(d2 - x, f1, p0, p1, q0, q1, r0, r1)
    p0, p1, q0, q1, r0, r1 = _rec(d3 - x, f2, p0, p1, q0, q1, r0, r1)
    p0, p1, q0, q1, r0, r1 = _rec(d4 - x, f3, p0, p1, q0, q1, r0, r1)
    p0, p1, q0, q1, r0, r1 = _rec(d5 - x, f4, p0, p1, q0, q1, r0, r1)
    return p1, q1, r1


@nb.njit(cache=True, inline="always", error_model="numpy")
def _lag_step(x, p, dp, ddp, sgn):
    """One step of _laguerre, branch-free: (next x, stopped). sgn = +1 going down, -1 going up.

    _laguerre's step ``x - n / (G +/- sqrt((n - 1)(n H - G^2)))`` (G = p'/p, H = G^2 - p''/p, the
    sign of G) multiplied through by p: ``x - n p / (p' +/- sqrt((n - 1)((n - 1) p'^2 - n p p'')))``
    with the sign of p'. One division instead of three (vector division and square root are the
    costliest operations here), and no overflow of p'/p where p is tiny; the same step to rounding.
    """
    t = 5.0 * (5.0 * dp * dp - 6.0 * p * ddp)
    s = math.sqrt(t if t > 0.0 else 0.0)
    den = dp + s if dp >= 0.0 else dp - s
    xn = x - 6.0 * p / den
    ax = abs(x)
    ok = (p != 0.0) & (den != 0.0) & ((x - xn) * sgn > 0.0)
    conv = abs(xn - x) <= 4e-16 * (ax if ax > 1e-300 else 1e-300)
    return (xn if ok else x), (conv | (not ok))


@nb.njit(cache=True, inline="always", error_model="numpy")
def _laguerre_rows(W, n, rx, rs, sgn):
    """_laguerre in lock step over the sub-block's poses (iterate row rx, stop flag row rs): a pose
    that has stopped keeps its value, so each follows the scalar route's iteration and stopping rule
    on its own (its bits do not depend on its neighbours); the loop ends when every pose has stopped. One root at a time (lambda_max takes fewer steps than lambda_min)."""
    for _ in range(_MAXIT):
        active = 0
        for i in range(n):
            x, stopped = W[rx, i], W[rs, i]
            p, q, r = _char6(W[_D, i], W[_D + 1, i], W[_D + 2, i], W[_D + 3, i], W[_D + 4, i], W[_D + 5, i],
                             W[_E, i], W[_E + 1, i], W[_E + 2, i], W[_E + 3, i], W[_E + 4, i], x)
            y, t = _lag_step(x, p, q, r, sgn)
            run = stopped == 0.0
            W[rx, i] = y if run else x
            go = run & (not t)
            W[rs, i] = 0.0 if go else 1.0
            active += go
        if active == 0:
            break


@nb.njit(cache=True, inline="always", error_model="numpy")
def _condition_rows(W, n):
    """From the M rows of every pose: 1/cond (row _VAL), via _tridiag_rows and lock-step Laguerre."""
    _tridiag_rows(W, n)
    for i in range(n):
        # Gershgorin bounds of the tridiagonal; M is PSD with trace 1: spectrum in [max(lo, 0), min(hi, 1)]
        # |e_k| (= sqrt(e_k^2) of the scalar route, which rounds back to |e_k| exactly)
        r0, r1, r2, r3, r4 = W[_EA, i], W[_EA + 1, i], W[_EA + 2, i], W[_EA + 3, i], W[_EA + 4, i]
        b0, b1, b2, b3, b4, b5 = r0, r0 + r1, r1 + r2, r2 + r3, r3 + r4, r4
        d0, d1, d2, d3, d4, d5 = W[_D, i], W[_D + 1, i], W[_D + 2, i], W[_D + 3, i], W[_D + 4, i], W[_D + 5, i]
        hi = d0 + b0
        lo = d0 - b0
        v = d1 + b1
        hi = v if v > hi else hi
        v = d2 + b2
        hi = v if v > hi else hi
        v = d3 + b3
        hi = v if v > hi else hi
        v = d4 + b4
        hi = v if v > hi else hi
        v = d5 + b5
        hi = v if v > hi else hi
        v = d1 - b1
        lo = v if v < lo else lo
        v = d2 - b2
        lo = v if v < lo else lo
        v = d3 - b3
        lo = v if v < lo else lo
        v = d4 - b4
        lo = v if v < lo else lo
        v = d5 - b5
        lo = v if v < lo else lo
        W[_XHI, i] = 1.0 if 1.0 < hi else hi
        W[_XLO, i] = 0.0 if 0.0 > lo else lo
        stop = 0.0 if W[_GOOD, i] != 0.0 else 1.0
        W[_SHI, i] = stop
        W[_SLO, i] = stop
    _laguerre_rows(W, n, _XHI, _SHI, 1.0)
    _laguerre_rows(W, n, _XLO, _SLO, -1.0)
    for i in range(n):
        lmax, lmin = W[_XHI, i], W[_XLO, i]
        v = math.sqrt((lmin if lmin > 0.0 else 0.0) / lmax)
        W[_VAL, i] = v if (lmax > 0.0) & (W[_GOOD, i] != 0.0) else 0.0


@nb.njit(cache=True, error_model="numpy")
def _ups_task(Q, j0, j1, B, Pp, stroke, cos_lim, iLc, out):
    """Poses Q[j0:j1] sub-block by sub-block: sums in pose order (and per pose values into out)."""
    W = np.empty((_ROWS, _SUB))
    s1, s2, cnt = 0.0, 0.0, 0.0
    keep = out.shape[0] > 0
    for b0 in range(j0, j1, _SUB):
        b1 = min(j1, b0 + _SUB)
        n = b1 - b0
        _pose_rows(Q, b0, b1, W)
        _ups_rows(W, n, B, Pp, stroke, cos_lim, iLc)
        _condition_rows(W, n)
        for i in range(n):
            v = W[_VAL, i]
            reach = W[_REACH, i]
            s1 += v
            s2 += v * v
            cnt += reach
            if keep:
                out[b0 + i] = v if reach != 0.0 else -1.0
    return s1, s2, cnt


@nb.njit(cache=True, parallel=True, error_model="numpy")
def ups_gci_sums(Q, B, Pp, stroke, cos_lim, Lc, chunk):
    """Per fixed-size chunk sums (1/cond, 1/cond^2, reachable) of a 6-UPS over poses ``Q`` (S, 6)."""
    S = Q.shape[0]
    nch = (S + chunk - 1) // chunk
    part = np.zeros((nch, 3))
    empty = np.empty(0)
    iLc = 1.0 / Lc
    for c in nb.prange(nch):
        a, b, k = _ups_task(Q, c * chunk, min(S, (c + 1) * chunk), B, Pp, stroke, cos_lim, iLc, empty)
        part[c, 0], part[c, 1], part[c, 2] = a, b, k
    return part


@nb.njit(cache=True, error_model="numpy")
def ups_gci_sums_serial(Q, B, Pp, stroke, cos_lim, Lc, chunk):
    """:func:`ups_gci_sums` on the calling thread (worker processes, small jobs); the same bits."""
    S = Q.shape[0]
    nch = (S + chunk - 1) // chunk
    part = np.zeros((nch, 3))
    empty = np.empty(0)
    iLc = 1.0 / Lc
    for c in range(nch):
        a, b, k = _ups_task(Q, c * chunk, min(S, (c + 1) * chunk), B, Pp, stroke, cos_lim, iLc, empty)
        part[c, 0], part[c, 1], part[c, 2] = a, b, k
    return part


@nb.njit(cache=True, error_model="numpy")
def ups_inverse_condition(Q, B, Pp, stroke, cos_lim, Lc):
    """Per pose ``1/cond(J~)`` of a 6-UPS (-1 where unreachable), by the block route."""
    out = np.empty(Q.shape[0])
    # start as an int64, not the literal 0: a literal argument compiles _ups_task a second time (~20 s cold)
    _ups_task(Q, np.int64(0), Q.shape[0], B, Pp, stroke, cos_lim, 1.0 / Lc, out)
    return out


@nb.njit(cache=True, error_model="numpy")
def inverse_condition6_block(J):
    """``1/cond`` of each 6x6 matrix ``J`` (N, 6, 6) by the block route's eigen-solver (tests)."""
    N = J.shape[0]
    out = np.empty(N)
    W = np.empty((_ROWS, _SUB))
    for b0 in range(0, N, _SUB):
        n = min(N, b0 + _SUB) - b0
        for i in range(n):
            tr = 0.0
            for a in range(6):
                for c in range(a + 1):
                    acc = 0.0
                    for k in range(6):
                        acc += J[b0 + i, k, a] * J[b0 + i, k, c]
                    W[_ix(a, c), i] = acc
                tr += W[_ix(a, a), i]
            good = (tr > 0.0) & (tr < math.inf)
            it = 1.0 / tr if good else 0.0
            for a in range(6):
                for c in range(a + 1):
                    W[_ix(a, c), i] = W[_ix(a, c), i] * it + (0.0 if good or a != c else 1.0 / 6.0)
            W[_GOOD, i] = 1.0 if good else 0.0
        _condition_rows(W, n)
        for i in range(n):
            out[b0 + i] = W[_VAL, i]
    return out
