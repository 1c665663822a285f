"""Fused numba kernels for the hot loops: compliance trace of a population, GCI sampling.

They recompute the closed-form IK (eq. 3.20) and the exact Jacobian row by row in scalar
code, so no (N, 3, 3) temporaries are built. The NumPy implementations in
:mod:`.kinematics`, :mod:`.jacobian` and :mod:`.stiffness` are the reference they are
tested against.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

# No fastmath: reassociation would let the parallel and serial drivers (and different
# populations) round differently; results must be bit-identical however they are run.

_OFF1 = 2.0 * math.pi / 3.0
_OFF2 = 4.0 * math.pi / 3.0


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
def _leg_row(ca, sa, px, py, rb, L, umin, umax, br, cos_lim_u, cos_lim_s, z, sx, cx, sy, cy):
    """One leg: (reason code, J row 0..2). ca, sa: cos/sin a_i; px, py: pP_i (platform frame)."""
    # P = R_e pP + z e_z (eq. 3.14)
    Px = -sy * px
    Py = -cx * cy * px + sx * py
    Pz = z + cy * sx * px + cx * py
    A = Px - rb * ca
    B = Py - rb * sa
    perp = A * sa - B * ca
    disc = L * L - Pz * Pz - perp * perp
    if disc < 0.0:
        return 1, 0.0, 0.0, 0.0
    k = br * math.sqrt(disc)
    u = -(A * ca + B * sa) + k
    if u < umin:
        return 2, 0.0, 0.0, 0.0
    if u > umax:
        return 3, 0.0, 0.0, 0.0
    lx = A + u * ca
    ly = B + u * sa
    lz = Pz
    if lz < cos_lim_u * L:
        return 4, 0.0, 0.0, 0.0
    # platform normal = third column of R_e
    if (lx * (-cy) + ly * (cx * sy) + lz * (-sx * sy)) < cos_lim_s * L:
        return 5, 0.0, 0.0, 0.0
    # dP/dtheta_x = dR_e/dtheta_x pP, dP/dtheta_y = dR_e/dtheta_y pP
    dxy = sx * cy * px + cx * py
    dxz = cy * cx * px - sx * py
    dyx = -cy * px
    dyy = cx * sy * px
    dyz = -sy * sx * px
    ik = -1.0 / k
    return 0, lz * ik, (ly * dxy + lz * dxz) * ik, (lx * dyx + ly * dyy + lz * dyz) * ik


@nb.njit(cache=True)
def _leg_constants(rp, a1, a2):
    g = np.empty((4, 3))
    for i in range(3):
        off = i * _OFF1
        g[0, i] = math.cos(a1 + off)
        g[1, i] = math.sin(a1 + off)
        g[2, i] = rp * math.cos(a2 + off)
        g[3, i] = rp * math.sin(a2 + off)
    return g


@nb.njit(cache=True, inline="always")
def _jacobian3(g, rb, L0, L1, L2, umin, umax, b0, b1, b2, clu, cls, z, tx, ty, J):
    return _jacobian3_trig(g, rb, L0, L1, L2, umin, umax, b0, b1, b2, clu, cls, z,
                           math.sin(tx), math.cos(tx), math.sin(ty), math.cos(ty), J)


@nb.njit(cache=True, inline="always")
def _jacobian3_trig(g, rb, L0, L1, L2, umin, umax, b0, b1, b2, clu, cls, z, sx, cx, sy, cy, J):
    r, J[0, 0], J[0, 1], J[0, 2] = _leg_row(g[0, 0], g[1, 0], g[2, 0], g[3, 0], rb, L0, umin, umax, b0, clu, cls,
                                            z, sx, cx, sy, cy)
    if r != 0:
        return r
    r, J[1, 0], J[1, 1], J[1, 2] = _leg_row(g[0, 1], g[1, 1], g[2, 1], g[3, 1], rb, L1, umin, umax, b1, clu, cls,
                                            z, sx, cx, sy, cy)
    if r != 0:
        return r
    r, J[2, 0], J[2, 1], J[2, 2] = _leg_row(g[0, 2], g[1, 2], g[2, 2], g[3, 2], rb, L2, umin, umax, b2, clu, cls,
                                            z, sx, cx, sy, cy)
    return r


@nb.njit(cache=True, inline="always")
def _inverse_condition(J, s):
    """sigma_min / sigma_max of J diag(1, s, s) (closed-form eigenvalues of M = J~^T J~)."""
    j00, j01, j02 = J[0, 0], J[0, 1] * s, J[0, 2] * s
    j10, j11, j12 = J[1, 0], J[1, 1] * s, J[1, 2] * s
    j20, j21, j22 = J[2, 0], J[2, 1] * s, J[2, 2] * s
    det = (j00 * (j11 * j22 - j12 * j21) - j01 * (j10 * j22 - j12 * j20) + j02 * (j10 * j21 - j11 * j20))
    m00 = j00 * j00 + j10 * j10 + j20 * j20
    m11 = j01 * j01 + j11 * j11 + j21 * j21
    m22 = j02 * j02 + j12 * j12 + j22 * j22
    m01 = j00 * j01 + j10 * j11 + j20 * j21
    m02 = j00 * j02 + j10 * j12 + j20 * j22
    m12 = j01 * j02 + j11 * j12 + j21 * j22
    tr = m00 + m11 + m22
    if tr <= 0.0:
        return 0.0
    # largest eigenvalue (trigonometric method, accurate for the dominant one)
    qq = tr / 3.0
    p1 = m01 * m01 + m02 * m02 + m12 * m12
    d0, d1, d2 = m00 - qq, m11 - qq, m22 - qq
    p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1
    if p2 <= 1e-300:
        return 1.0
    p = math.sqrt(p2 / 6.0)
    b00, b11, b22 = d0 / p, d1 / p, d2 / p
    b01, b02, b12 = m01 / p, m02 / p, m12 / p
    rr = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02))
    if rr <= -1.0:
        phi = math.pi / 3.0
    elif rr >= 1.0:
        phi = 0.0
    else:
        phi = math.acos(rr) / 3.0
    lmax = qq + 2.0 * p * sincos(phi)[1]
    # the two others from the trace and det(M) = det(J~)^2 (accurate even when tiny)
    ssum = tr - lmax
    prod = det * det / lmax
    disc = ssum * ssum - 4.0 * prod
    if disc < 0.0:
        disc = 0.0
    lmid = 0.5 * (ssum + math.sqrt(disc))
    if lmid <= 0.0:
        return 0.0
    lmin = prod / lmid
    if lmin <= 0.0:
        return 0.0
    return math.sqrt(lmin / lmax)


@nb.njit(cache=True, inline="always")
def _gci_task(task, rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, T, nchunks, s1, s2, cnt):
    # one (design, pose chunk) task: sums over its poses
    S = T.shape[0]
    per = (S + nchunks - 1) // nchunks
    n = task // nchunks
    c = task % nchunks
    J = np.empty((3, 3))
    acc1 = 0.0
    acc2 = 0.0
    m = 0
    inv_s = 1.0 / scale[n]
    g = _leg_constants(rp[n], a1[n], a2[n])
    for j in range(c * per, min(S, (c + 1) * per)):
        r = _jacobian3_trig(g, rb[n], L[n, 0], L[n, 1], L[n, 2], stroke[n, 0], stroke[n, 1],
                            branch[n, 0], branch[n, 1], branch[n, 2], cos_lim[n, 0], cos_lim[n, 1],
                            T[j, 0], T[j, 1], T[j, 2], T[j, 3], T[j, 4], J)
        if r == 0:
            x = _inverse_condition(J, inv_s)
            acc1 += x
            acc2 += x * x
            m += 1
    s1[n, c] = acc1
    s2[n, c] = acc2
    cnt[n, c] = m


@nb.njit(cache=True)
def _reduce_chunks(s1, s2, cnt):
    N, nchunks = s1.shape
    t1 = np.zeros(N)
    t2 = np.zeros(N)
    tc = np.zeros(N, dtype=np.int64)
    for n in range(N):          # serial, fixed order: results independent of the thread count
        for c in range(nchunks):
            t1[n] += s1[n, c]
            t2[n] += s2[n, c]
            tc[n] += cnt[n, c]
    return t1, t2, tc


@nb.njit(cache=True, parallel=True)
def gci_kernel(rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, T, nchunks):
    """Sums over poses per design: (sum 1/cond, sum 1/cond^2, n reachable).

    rp, rb, a1, a2, scale: (N,); L, branch: (N, 3); stroke, cos_lim: (N, 2);
    T: (S, 5) rows (z_e, sin theta_x, cos theta_x, sin theta_y, cos theta_y), computed once
    and shared by every design of the population. Tasks (design, chunk) run in parallel.
    """
    N = rp.shape[0]
    s1 = np.zeros((N, nchunks))
    s2 = np.zeros((N, nchunks))
    cnt = np.zeros((N, nchunks), dtype=np.int64)
    for task in nb.prange(N * nchunks):
        _gci_task(task, rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, T, nchunks, s1, s2, cnt)
    return _reduce_chunks(s1, s2, cnt)


@nb.njit(cache=True)
def gci_kernel_serial(rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, T, nchunks):
    """:func:`gci_kernel` on the calling thread only (bit-identical results).

    Used inside worker processes: a process forked from a parent that already ran an OpenMP
    parallel region must not start one itself (GNU OpenMP aborts), and pools parallelise
    across processes anyway.
    """
    N = rp.shape[0]
    s1 = np.zeros((N, nchunks))
    s2 = np.zeros((N, nchunks))
    cnt = np.zeros((N, nchunks), dtype=np.int64)
    for task in range(N * nchunks):
        _gci_task(task, rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, T, nchunks, s1, s2, cnt)
    return _reduce_chunks(s1, s2, cnt)


@nb.njit(cache=True)
def inverse_condition_samples(rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, Q):
    """Per pose of one design: (1/cond of the scaled J or 0, reason code). For tests."""
    S = Q.shape[0]
    out = np.zeros(S)
    why = np.zeros(S, dtype=np.int8)
    J = np.empty((3, 3))
    g = _leg_constants(rp, a1, a2)
    for j in range(S):
        r = _jacobian3(g, rb, L[0], L[1], L[2], stroke[0], stroke[1], branch[0], branch[1], branch[2],
                       cos_lim[0], cos_lim[1], Q[j, 0], Q[j, 1], Q[j, 2], J)
        why[j] = r
        if r == 0:
            out[j] = _inverse_condition(J, 1.0 / scale)
    return out, why


@nb.njit(cache=True)
def trace_kernel(rp, rb, L, a1, a2, stroke, branch, cos_lim, C, q, out):
    """trace(C_c) = trace(J^-1 C J^-T) per design at pose q (J_serial has orthonormal columns).

    out[n] = +inf where the pose is unreachable or J is singular. Returns the number of such designs.
    """
    N = rp.shape[0]
    J = np.empty((3, 3))
    inv = np.empty((3, 3))
    bad = 0
    for n in range(N):
        g = _leg_constants(rp[n], a1[n], a2[n])
        r = _jacobian3(g, rb[n], L[n, 0], L[n, 1], L[n, 2], stroke[n, 0], stroke[n, 1],
                       branch[n, 0], branch[n, 1], branch[n, 2], cos_lim[n, 0], cos_lim[n, 1], q[0], q[1], q[2], J)
        if r != 0:
            out[n] = np.inf
            bad += 1
            continue
        # adjugate inverse
        c00 = J[1, 1] * J[2, 2] - J[1, 2] * J[2, 1]
        c01 = J[0, 2] * J[2, 1] - J[0, 1] * J[2, 2]
        c02 = J[0, 1] * J[1, 2] - J[0, 2] * J[1, 1]
        c10 = J[1, 2] * J[2, 0] - J[1, 0] * J[2, 2]
        c11 = J[0, 0] * J[2, 2] - J[0, 2] * J[2, 0]
        c12 = J[0, 2] * J[1, 0] - J[0, 0] * J[1, 2]
        c20 = J[1, 0] * J[2, 1] - J[1, 1] * J[2, 0]
        c21 = J[0, 1] * J[2, 0] - J[0, 0] * J[2, 1]
        c22 = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
        det = J[0, 0] * c00 + J[0, 1] * c10 + J[0, 2] * c20
        if det == 0.0:
            out[n] = np.inf
            bad += 1
            continue
        inv[0, 0], inv[0, 1], inv[0, 2] = c00 / det, c01 / det, c02 / det
        inv[1, 0], inv[1, 1], inv[1, 2] = c10 / det, c11 / det, c12 / det
        inv[2, 0], inv[2, 1], inv[2, 2] = c20 / det, c21 / det, c22 / det
        t = 0.0
        for i in range(3):
            for a in range(3):
                for b in range(3):
                    t += inv[i, a] * C[n, a, b] * inv[i, b]
        out[n] = t
    return bad


@nb.njit(cache=True, inline="always")
def _trig_row(Q, T, j):
    T[j, 0] = Q[j, 0]
    if abs(Q[j, 1]) <= SINCOS_MAX_ARG and abs(Q[j, 2]) <= SINCOS_MAX_ARG:
        T[j, 1], T[j, 2] = sincos(Q[j, 1])
        T[j, 3], T[j, 4] = sincos(Q[j, 2])
    else:
        T[j, 1], T[j, 2] = math.sin(Q[j, 1]), math.cos(Q[j, 1])
        T[j, 3], T[j, 4] = math.sin(Q[j, 2]), math.cos(Q[j, 2])


@nb.njit(cache=True, parallel=True)
def pose_trig(Q):
    """(S, 5) rows (z_e, sin theta_x, cos theta_x, sin theta_y, cos theta_y) of poses Q (S, 3)."""
    T = np.empty((Q.shape[0], 5))
    for j in nb.prange(Q.shape[0]):
        _trig_row(Q, T, j)
    return T


@nb.njit(cache=True)
def pose_trig_serial(Q):
    """:func:`pose_trig` on the calling thread only (for worker processes)."""
    T = np.empty((Q.shape[0], 5))
    for j in range(Q.shape[0]):
        _trig_row(Q, T, j)
    return T
