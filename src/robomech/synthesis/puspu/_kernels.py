"""Fused numba kernels for the hot loops: compliance trace of a population, GCI sampling.

They recompute the closed-form IK (eq. 3.20) and the exact Jacobian row by row, so no
(N, 3, 3) temporaries are built. The NumPy implementations in :mod:`.kinematics`,
:mod:`.jacobian` and :mod:`.stiffness` are the reference they are tested against.

* Scalar route (``_leg_row``, ``_jacobian3``, ``_inverse_condition_reference``): branchy,
  libm trigonometry; used by the compliance trace and kept as the GCI reference
  (``inverse_condition_samples_reference``).
* Block route (``_block_values``, ``gci_tasks``, ``pose_trig_rows``): the GCI hot path. Poses
  in 512-pose sub-blocks of structure-of-arrays rows, every per-pose operation arithmetic,
  sqrt or a select, so LLVM vectorises the pose loop (about 4x faster per core than the
  scalar route).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from robomech.core.fastmath import SINCOS_MAX_ARG, sincos, sincos_branchless  # noqa: F401 (re-exported)
from robomech.synthesis.puspu._cos3 import (_FAST_TR, _gram9, _inv_cond9, _inv_cond9_fast,  # noqa: F401
                                            cos_third_acos, cos_third_acos_estrin)

# fastmath is limited to {"contract"} (FMA) on the GCI hot path: never reassociation, which would
# let drivers, threads and populations round differently. Every driver calls the same compiled
# block functions on the same fixed chunks, so results are bit-identical however they are run;
# the uncontracted twins (``_block_values_exact``, ``_trig_block_exact``) keep the exact route.

_OFF1 = 2.0 * math.pi / 3.0
_OFF2 = 4.0 * math.pi / 3.0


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
def _inverse_condition_reference(J, s):
    """sigma_min / sigma_max of J diag(1, s, s) via libm acos/cos (the original scalar kernel; tests)."""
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


# ---------------------------------------------------------------------------------------------
# Block (structure-of-arrays) GCI kernel. Every operation of the per-pose body is arithmetic,
# sqrt or a select, with no libm call and no branch, so LLVM vectorises the pose loop (AVX2 /
# AVX-512). It performs the same floating-point operations, in the same order, as the scalar
# route above (``_leg_row`` / ``_inverse_condition_reference``) except for the largest
# eigenvalue's ``cos(acos(r) / 3)``, which a Chebyshev series replaces (_cos3). error_model
# "numpy": IEEE division (a 0/0 in an unreachable lane is masked, not raised), which also
# removes the zero-division branch that blocks vectorisation. The exact twin keeps every
# rounding of the scalar route. The fast one contracts multiply-adds into FMAs
# (``fastmath={"contract"}``, no reassociation), evaluates the series by Estrin's scheme, runs
# two passes per block and has two divisions fewer on each pose's chain (``_inv_cond9_fast``).

@nb.njit(cache=True, inline="always")
def _inverse_condition(J, s):
    """sigma_min / sigma_max of J diag(1, s, s) (the block kernel's formula, on one 3x3 J)."""
    return _inv_cond9(J[0, 0], J[0, 1], J[0, 2], J[1, 0], J[1, 1], J[1, 2], J[2, 0], J[2, 1], J[2, 2], s)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _leg_soa(ca, sa, px, py, rbca, rbsa, LL, umin, umax, br, cluL, clsL, z, sx, cx, sy, cxcy, cysx, cxsy, sxsy, cy):
    """One leg, branch-free: (reason code, J row). Same operations as :func:`_leg_row`.

    Design constants come hoisted (rbca = rb cos a_i, LL = L^2, cluL = cos(limit_u) L, ...)
    and pose products (cxcy = cos x cos y, ...) are shared by the three legs; each is the
    product the scalar route forms, so the rounding is the same.
    """
    Px = -sy * px
    Py = -cxcy * px + sx * py
    Pz = z + cysx * px + cx * py
    A = Px - rbca
    B = Py - rbsa
    perp = A * sa - B * ca
    disc = LL - Pz * Pz - perp * perp
    k = br * math.sqrt(disc)
    u = -(A * ca + B * sa) + k
    lx = A + u * ca
    ly = B + u * sa
    lz = Pz
    normal = lx * (-cy) + ly * cxsy + lz * (-sxsy)
    dxy = cysx * px + cx * py
    dxz = cxcy * px - sx * py
    dyx = -cy * px
    dyy = cxsy * px
    dyz = -sxsy * px
    ik = -1.0 / k
    r = 5 if normal < clsL else 0
    r = 4 if lz < cluL else r
    r = 3 if u > umax else r
    r = 2 if u < umin else r
    # k = 0 (disc = 0: the two IK branches merge) is an inverse singularity: J is unbounded
    r = 1 if (disc < 0.0 or k == 0.0) else r
    return r, lz * ik, (ly * dxy + lz * dxz) * ik, (lx * dyx + ly * dyy + lz * dyz) * ik


@nb.njit(cache=True, inline="always", error_model="numpy")
def _legs9(kc, umin, umax, z, sx, cx, sy, cy):
    # one pose of one design: (reason code, J row by row); kc: _design_kc
    ca0, ca1, ca2, sa0, sa1, sa2, px0, px1, px2, py0, py1, py2 = kc[0]
    rc0, rc1, rc2, rs0, rs1, rs2, LL0, LL1, LL2, cu0, cu1, cu2, cs0, cs1, cs2, b0, b1, b2 = kc[1]
    cxcy = cx * cy
    cysx = cy * sx
    cxsy = cx * sy
    sxsy = sx * sy
    r0, a00, a01, a02 = _leg_soa(ca0, sa0, px0, py0, rc0, rs0, LL0, umin, umax, b0, cu0, cs0,
                                 z, sx, cx, sy, cxcy, cysx, cxsy, sxsy, cy)
    r1, a10, a11, a12 = _leg_soa(ca1, sa1, px1, py1, rc1, rs1, LL1, umin, umax, b1, cu1, cs1,
                                 z, sx, cx, sy, cxcy, cysx, cxsy, sxsy, cy)
    r2, a20, a21, a22 = _leg_soa(ca2, sa2, px2, py2, rc2, rs2, LL2, umin, umax, b2, cu2, cs2,
                                 z, sx, cx, sy, cxcy, cysx, cxsy, sxsy, cy)
    r = r2 if r1 == 0 else r1
    r = r if r0 == 0 else r0
    return r, a00, a01, a02, a10, a11, a12, a20, a21, a22


@nb.njit(cache=True, inline="always", error_model="numpy")
def _pose_value(kc, umin, umax, inv_s, z, sx, cx, sy, cy, cos3):
    # one pose of one design: (1/cond or 0, reason code)
    r, a00, a01, a02, a10, a11, a12, a20, a21, a22 = _legs9(kc, umin, umax, z, sx, cx, sy, cy)
    v = _inv_cond9(a00, a01, a02, a10, a11, a12, a20, a21, a22, inv_s, cos3)
    return (v if r == 0 else 0.0), r


@nb.njit(cache=True, inline="always")
def _design_kc(g, rb, L, br, clu, cls):
    # a design's constants, hoisted out of the pose loops
    L0, L1, L2 = L[0], L[1], L[2]
    return ((g[0, 0], g[0, 1], g[0, 2], g[1, 0], g[1, 1], g[1, 2], g[2, 0], g[2, 1], g[2, 2], g[3, 0], g[3, 1], g[3, 2]),
            (rb * g[0, 0], rb * g[0, 1], rb * g[0, 2], rb * g[1, 0], rb * g[1, 1], rb * g[1, 2], L0 * L0, L1 * L1, L2 * L2,
             clu * L0, clu * L1, clu * L2, cls * L0, cls * L1, cls * L2, br[0], br[1], br[2]))


@nb.njit(cache=True, inline="always", error_model="numpy")
def _block_body(g, rb, L, umin, umax, br, clu, cls, inv_s, T, j0, j1, x, code, cos3):
    # the exact twin's per-pose loop (no contraction). Two interleaved halves: the pose body is
    # one long dependent chain (7 sqrt, 6 div), so one pose per lane left the core waiting on
    # latency (2 instructions per cycle); two independent chains per iteration fill it.
    kc = _design_kc(g, rb, L, br, clu, cls)
    n = j1 - j0
    h = n // 2
    jm = j0 + h
    tz, tsx, tcx, tsy, tcy = T[0, j0:jm], T[1, j0:jm], T[2, j0:jm], T[3, j0:jm], T[4, j0:jm]
    uz, usx, ucx, usy, ucy = T[0, jm:j1], T[1, jm:j1], T[2, jm:j1], T[3, jm:j1], T[4, jm:j1]
    xa, ca, xb, cb = x[:h], code[:h], x[h:n], code[h:n]
    for i in range(h):      # bare counter on 1-D slices: see _trig_block
        v, r = _pose_value(kc, umin, umax, inv_s, tz[i], tsx[i], tcx[i], tsy[i], tcy[i], cos3)
        w, q = _pose_value(kc, umin, umax, inv_s, uz[i], usx[i], ucx[i], usy[i], ucy[i], cos3)
        xa[i] = v
        ca[i] = r
        xb[i] = w
        cb[i] = q
    if n > 2 * h:
        w, q = _pose_value(kc, umin, umax, inv_s, uz[h], usx[h], ucx[h], usy[h], ucy[h], cos3)
        xb[h] = w
        cb[h] = q


# not inlined: every driver shares one compiled copy (the vectorised body is large; inlining it
# everywhere tripled the cold compile time), so a pose's value never depends on the driver
@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _block_values(g, rb, L, umin, umax, br, clu, cls, inv_s, T, j0, j1, x, code):
    """Per pose j in [j0, j1) of one design: x[j - j0] = 1/cond (0 if unreachable), code = reason.

    g: :func:`_leg_constants`; L, br: (3,); T: (5, S) structure-of-arrays pose trigonometry.
    Two passes over the block: the legs (IK, J rows) into a (9, n) scratch, then
    :func:`_inv_cond9_fast`; one fused body had more live values than the vector registers and
    too many instructions for the core to overlap two poses' dependent chains. FMA contraction
    and the fast closed form: agrees with :func:`_block_values_exact` to rounding, not bit for bit.
    """
    kc = _design_kc(g, rb, L, br, clu, cls)
    n = j1 - j0
    W = np.empty((9, n))
    w0, w1, w2, w3, w4, w5, w6, w7, w8 = W[0], W[1], W[2], W[3], W[4], W[5], W[6], W[7], W[8]
    tz, tsx, tcx, tsy, tcy = T[0, j0:j1], T[1, j0:j1], T[2, j0:j1], T[3, j0:j1], T[4, j0:j1]
    xx, cc = x[:n], code[:n]
    for i in range(n):      # bare counter on 1-D slices: see _trig_block
        cc[i], w0[i], w1[i], w2[i], w3[i], w4[i], w5[i], w6[i], w7[i], w8[i] = _legs9(
            kc, umin, umax, tz[i], tsx[i], tcx[i], tsy[i], tcy[i])
    bad = 0
    for i in range(n):
        v, safe = _inv_cond9_fast(w0[i], w1[i], w2[i], w3[i], w4[i], w5[i], w6[i], w7[i], w8[i], inv_s)
        ok = cc[i] == 0
        xx[i] = v if ok else 0.0
        bad += 0 if (safe or not ok) else 1
    if bad:
        _cond_fixup(W, cc, inv_s, xx)


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _cond_fixup(W, code, inv_s, x):
    # reachable poses outside _inv_cond9_fast's range (tr(M) beyond 1e40 or below 1e-40, or not
    # finite): the wider-ranged _inv_cond9; a separate function keeps the scalar loop out of the vector one
    for i in range(code.shape[0]):
        j00, j01, j02, j10, j11, j12, j20, j21, j22 = W[0, i], W[1, i], W[2, i], W[3, i], W[4, i], W[5, i], W[6, i], \
            W[7, i], W[8, i]
        if code[i] == 0 and not _inv_cond9_fast(j00, j01, j02, j10, j11, j12, j20, j21, j22, inv_s)[1]:
            x[i] = _inv_cond9(j00, j01, j02, j10, j11, j12, j20, j21, j22, inv_s, cos_third_acos_estrin)


@nb.njit(cache=True, error_model="numpy")
def _block_values_exact(g, rb, L, umin, umax, br, clu, cls, inv_s, T, j0, j1, x, code):
    """:func:`_block_values` as it was, without contraction: every operation rounded as written
    (the exact reference of the fast kernel's tests; same operations as the scalar route)."""
    _block_body(g, rb, L, umin, umax, br, clu, cls, inv_s, T, j0, j1, x, code, cos_third_acos)


_SUB = 512     # poses per sub-block: buffers of ~64 kB with the block kernel's scratch stay in cache
               # and on the malloc heap (256 or 128 poses per pass were slower)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _gci_task(task, rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, Q, T, nchunks, s1, s2, cnt):
    # one (design, pose chunk) task. The sums run in 8 lanes (pose i of the chunk adds to lane
    # i % 8, in pose order; x = 0 adds nothing), then ((l0 + l1) + (l2 + l3)) + ((l4 + l5) + (l6 + l7)):
    # one serial chain of additions per chunk bound the loop by the add latency. Sub-blocks start
    # at multiples of 8 from the chunk start, so the lanes do not depend on the sub-blocking.
    S = Q.shape[0]
    per = (S + nchunks - 1) // nchunks
    n = task // nchunks
    c = task % nchunks
    j0 = c * per
    j1 = min(S, (c + 1) * per)
    x = np.empty(_SUB)
    code = np.empty(_SUB, dtype=np.int64)
    Tc = np.empty((5, _SUB))
    g = _leg_constants(rp[n], a1[n], a2[n])
    rbn, ln, brn, inv_s = rb[n], L[n], branch[n], 1.0 / scale[n]
    umin, umax, clu, cls = stroke[n, 0], stroke[n, 1], cos_lim[n, 0], cos_lim[n, 1]
    shared = T.shape[1] == S
    p1 = np.zeros(8)
    p2 = np.zeros(8)
    k = 0
    for b0 in range(j0, j1, _SUB):
        b1 = min(j1, b0 + _SUB)
        m = b1 - b0
        if shared:
            src, o0 = T, b0
        else:
            # no shared trigonometry (one design): this sub-block's, computed here
            _trig_block(Q, b0, b1, Tc, 0)
            src, o0 = Tc, 0
        _block_values(g, rbn, ln, umin, umax, brn, clu, cls, inv_s, src, o0, o0 + m, x, code)
        m8 = m - m % 8
        xr = x[:m8].reshape((m8 // 8, 8))
        # the lanes in registers within a sub-block (through p1/p2 they were a loop-carried store
        # and load per pose: 0.6 ns per pose against 0.25); same additions in the same order
        a0, a1, a2, a3, a4, a5, a6, a7 = p1[0], p1[1], p1[2], p1[3], p1[4], p1[5], p1[6], p1[7]
        q0, q1, q2, q3, q4, q5, q6, q7 = p2[0], p2[1], p2[2], p2[3], p2[4], p2[5], p2[6], p2[7]
        for r in range(m8 // 8):
            v0, v1, v2, v3, v4, v5, v6, v7 = xr[r, 0], xr[r, 1], xr[r, 2], xr[r, 3], xr[r, 4], xr[r, 5], xr[r, 6], xr[r, 7]
            a0, a1, a2, a3, a4, a5, a6, a7 = a0 + v0, a1 + v1, a2 + v2, a3 + v3, a4 + v4, a5 + v5, a6 + v6, a7 + v7
            q0, q1, q2, q3 = q0 + v0 * v0, q1 + v1 * v1, q2 + v2 * v2, q3 + v3 * v3
            q4, q5, q6, q7 = q4 + v4 * v4, q5 + v5 * v5, q6 + v6 * v6, q7 + v7 * v7
        p1[0], p1[1], p1[2], p1[3], p1[4], p1[5], p1[6], p1[7] = a0, a1, a2, a3, a4, a5, a6, a7
        p2[0], p2[1], p2[2], p2[3], p2[4], p2[5], p2[6], p2[7] = q0, q1, q2, q3, q4, q5, q6, q7
        for i in range(m8, m):
            v = x[i]
            p1[i - m8] += v
            p2[i - m8] += v * v
        for i in range(m):
            k += code[i] == 0
    s1[n, c] = ((p1[0] + p1[1]) + (p1[2] + p1[3])) + ((p1[4] + p1[5]) + (p1[6] + p1[7]))
    s2[n, c] = ((p2[0] + p2[1]) + (p2[2] + p2[3])) + ((p2[4] + p2[5]) + (p2[6] + p2[7]))
    cnt[n, c] = k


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


@nb.njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def gci_tasks(t0, t1, rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, Q, T, nchunks, s1, s2, cnt):
    """Tasks ``t0 <= task < t1`` (task = design * nchunks + chunk) into the (N, nchunks) sums.

    rp, rb, a1, a2, scale: (N,); L, branch: (N, 3); stroke, cos_lim: (N, 2); Q: (S, 3) poses;
    T: (5, S) rows z_e, sin theta_x, cos theta_x, sin theta_y, cos theta_y (:func:`pose_trig_rows`),
    computed once and shared by every design of a population, or (5, 0): each task then
    computes its chunk's rows itself (same bits). Releases the GIL: the driver
    (``workspace.condition_sums``) runs task ranges on several threads; a task's sums do not
    depend on which thread or range ran it.
    """
    for task in range(t0, t1):
        _gci_task(task, rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, Q, T, nchunks, s1, s2, cnt)


def gci_kernel_serial(rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, Q, T, nchunks):
    """Sums over poses per design on the calling thread: (sum 1/cond, sum 1/cond^2, n reachable)."""
    N = rp.shape[0]
    s1, s2 = np.zeros((N, nchunks)), np.zeros((N, nchunks))
    cnt = np.zeros((N, nchunks), dtype=np.int64)
    gci_tasks(0, N * nchunks, rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, Q, T, nchunks, s1, s2, cnt)
    return _reduce_chunks(s1, s2, cnt)


@nb.njit(cache=True, error_model="numpy")
def inverse_condition_samples(rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, Q, exact=False):
    """Per pose of one design: (1/cond of the scaled J or 0, reason code), by the block kernel
    (``exact``: its uncontracted twin :func:`_block_values_exact`, the tests' reference)."""
    T = pose_trig_soa_serial(Q, exact)
    S = Q.shape[0]
    out = np.empty(S)
    code = np.empty(S, dtype=np.int64)
    g = _leg_constants(rp, a1, a2)
    # in _SUB-pose blocks like the GCI driver, so a pose sits at the same place of a vector loop
    for b0 in range(0, S, _SUB):
        b1 = min(S, b0 + _SUB)
        if exact:
            _block_values_exact(g, rb, L, stroke[0], stroke[1], branch, cos_lim[0], cos_lim[1], 1.0 / scale, T,
                                b0, b1, out[b0:b1], code[b0:b1])
        else:
            _block_values(g, rb, L, stroke[0], stroke[1], branch, cos_lim[0], cos_lim[1], 1.0 / scale, T,
                          b0, b1, out[b0:b1], code[b0:b1])
    return out, code.astype(np.int8)


@nb.njit(cache=True)
def inverse_condition_samples_reference(rp, rb, L, a1, a2, stroke, branch, cos_lim, scale, Q):
    """The original branchy scalar route (libm trig, acos): the reference the block kernel is tested against."""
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
            out[j] = _inverse_condition_reference(J, 1.0 / scale)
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


_TRIG_BLOCK = 4096


@nb.njit(cache=True)
def _trig_fixup(x1, x2, s1, c1, s2, c2):
    # arguments beyond the reduction's range (or not finite) go to libm; a separate function:
    # libm calls in the same body keep LLVM from vectorising the main loop (5x slower)
    for i in range(x1.shape[0]):
        if not (abs(x1[i]) <= SINCOS_MAX_ARG and abs(x2[i]) <= SINCOS_MAX_ARG):
            s1[i], c1[i] = math.sin(x1[i]), math.cos(x1[i])
            s2[i], c2[i] = math.sin(x2[i]), math.cos(x2[i])


@nb.njit(cache=True, inline="always")
def _trig_body(Q, j0, j1, T, t0):
    # vector loops index 1-D contiguous slices by the bare loop counter: an offset index
    # (j0 + i) keeps numba's negative-index wraparound select, and LLVM then emits scatters
    n = j1 - j0
    z, s1, c1, s2, c2 = T[0, t0:t0 + n], T[1, t0:t0 + n], T[2, t0:t0 + n], T[3, t0:t0 + n], T[4, t0:t0 + n]
    x1 = np.empty(n)
    x2 = np.empty(n)
    big = 0
    # the (n, 3) rows as one flat array (no copy when Q is C-contiguous): 0.43 ns per pose against
    # 1.3 for Q[j0 + i, k] (whose offset index LLVM could not turn into interleaved loads)
    q = np.ascontiguousarray(Q[j0:j1]).reshape(-1)
    for i in range(n):
        z[i] = q[3 * i]
        a = q[3 * i + 1]
        b = q[3 * i + 2]
        x1[i] = a
        x2[i] = b
        big += not (abs(a) <= SINCOS_MAX_ARG and abs(b) <= SINCOS_MAX_ARG)
    for i in range(n):
        a, b = sincos_branchless(x1[i])
        c, d = sincos_branchless(x2[i])
        s1[i] = a
        c1[i] = b
        s2[i] = c
        c2[i] = d
    if big:
        _trig_fixup(x1, x2, s1, c1, s2, c2)


@nb.njit(cache=True, fastmath={"contract"})
def _trig_block(Q, j0, j1, T, t0):
    """Rows z, sin/cos theta_x, sin/cos theta_y of poses Q[j0:j1] into T[:, t0:t0 + j1 - j0]
    (fdlibm's polynomials with FMA contraction: within 1 ulp of libm, not bit-identical to it)."""
    _trig_body(Q, j0, j1, T, t0)


@nb.njit(cache=True)
def _trig_block_exact(Q, j0, j1, T, t0):
    """:func:`_trig_block` without contraction (the exact reference route)."""
    _trig_body(Q, j0, j1, T, t0)


@nb.njit(cache=True, nogil=True)
def pose_trig_rows(Q, j0, j1, T):
    """Rows of poses Q[j0:j1] into T[:, j0:j1] in blocks (GIL released: several threads fill one T)."""
    for b in range(j0, j1, _TRIG_BLOCK):
        _trig_block(Q, b, min(j1, b + _TRIG_BLOCK), T, b)


@nb.njit(cache=True)
def pose_trig_soa_serial(Q, exact=False):
    """(5, S) rows z_e, sin theta_x, cos theta_x, sin theta_y, cos theta_y of poses Q (S, 3)
    (``exact``: by :func:`_trig_block_exact`)."""
    S = Q.shape[0]
    T = np.empty((5, S))
    for j0 in range(0, S, _TRIG_BLOCK):
        if exact:
            _trig_block_exact(Q, j0, min(S, j0 + _TRIG_BLOCK), T, j0)
        else:
            _trig_block(Q, j0, min(S, j0 + _TRIG_BLOCK), T, j0)
    return T


def pose_trig_serial(Q):
    """(S, 5) rows (z_e, sin theta_x, cos theta_x, sin theta_y, cos theta_y) of poses Q (S, 3)."""
    return pose_trig_soa_serial(np.ascontiguousarray(Q, dtype=float)).T


@nb.njit(cache=True, nogil=True)
def box_poses_inplace(U, z_min, dz, tilt_x_max, tilt_y_max):
    """Uniform draws U (S, 3) in [0, 1) -> thesis poses in place, the operations of ``PoseBox.sample``.

    One pass instead of NumPy's strided column temporaries; same IEEE operations in the same
    order (no fastmath), so the same bits.
    """
    hx = math.pi / 2
    hy = -math.pi / 2
    for j in range(U.shape[0]):
        U[j, 0] = z_min + dz * U[j, 0]
        U[j, 1] = hx - tilt_x_max * (2.0 * U[j, 1] - 1.0)
        U[j, 2] = hy - tilt_y_max * (2.0 * U[j, 2] - 1.0)
    return U
