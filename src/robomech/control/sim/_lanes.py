"""Lane-batched RK4 for planar arms with 1-3 joints: scenarios side by side in SIMD lanes.

The scalar fast path (:mod:`robomech.control.sim._scalar`) runs one scenario per loop; a 3-DOF
RK4 step then costs about 130 ns, most of it in scalar ``sin``/``cos``/``tanh`` and dependent
multiply-add chains. Here the ``LN`` scenarios of a block advance together. Every per-scenario
quantity is a row of a block array (row ``r`` of lane ``l`` at ``A[r * LN + l]``; layout in
:mod:`robomech.control.sim._lanes_common`), and each RK4 stage is one loop over lanes whose body

* reads the stage input and the block's inputs (parameters, gains, reference),
* keeps every intermediate in local variables (registers),
* emits each state's derivative at once (accumulator, next stage input, or the update), the
  applied torque and the lane's flag, and stores nothing else,
* is straight-line arithmetic and selects (polynomial sincos/tanh from
  :mod:`robomech.core.fastmath`),

so LLVM vectorises it across lanes. PID, PD + gravity and computed torque are written here; the
adaptive laws' stages, with up to 24 estimate entries, are generated straight-line code
(:mod:`robomech.control.sim._lanes_mrac`, written by ``tools/gen_lane_mrac.py``, whose docstring
says what kept a hand-written loop scalar). Every stage takes the one block array and updates its
stage input in place (each row read before it is written): with six arrays LLVM kept a scalar
copy of the PID loop behind run-time overlap checks, and each call reference-counted every array
(issue 23, docs/control.md "Against the machine's floor").

Same laws, state, gain and reference layouts, RK4 stages and projection as the scalar kernels,
operation for operation except the polynomial trigonometry and ``tanh`` (within ~2 ulp of libm)
and the reference polynomials written as products; tested against the generic kernel to rtol 1e-12
(tests/control/test_lane_kernels.py).

Covered: ``n <= 3``; PID, PD + gravity, computed torque, Horowitz and Sadegh MRAC (so the hybrid);
gravity; viscous and Coulomb friction; step, quintic and sine references; no measurement noise.
A block is uniform in controller kind, robustness terms (adaptive laws: sigma-modification, dead
zone or projection present), gravity on/off and Coulomb friction on/off: each combination is its
own compiled variant (compile-time constants, no branch on them in the lane loop), compiled on
first use and cached.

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

from robomech.control.sim import _generic as K
from robomech.control.sim import _scalar as KF
from robomech.control.sim import _lanes_mrac as LM
from robomech.control.sim._lanes_common import (BI, BO, BS, BT, BX, LN, N_B, N_IN, N_OUT, O_ALIVE, O_STICKY, O_TAU, R_CEPS,
                                                R_G, R_GRAV, R_R, R_RD, R_RDD, R_RP, R_TH, R_XMAX, RERUN, _emit,
                                                _mass_bias, _mij, _plant, _put, _theta, _trig, _v3)
from robomech.core.fastmath import SINCOS_MAX_ARG, sincos_branchless, tanh_branchless

PID, PD_GRAVITY, COMPUTED_TORQUE, HOROWITZ, SADEGH = K.PID, K.PD_GRAVITY, K.COMPUTED_TORQUE, K.HOROWITZ, K.SADEGH

#: the laws and sizes the lane kernel handles are those of the scalar fast kernel (noise aside)
covers = KF.covers


@nb.njit(cache=True, inline="always", error_model="numpy")
def _lane_start(n, grav_on, fric_on, B, l):
    # the stage pose (stage input, region BT), its trigonometry and tanh(qd / eps) (Coulomb friction)
    q = _v3(B, BT, n, l)
    qd = _v3(B, BT + n, n, l)
    cp, sp, cph, big = _trig(n, grav_on, q)
    tq = (0.0, 0.0, 0.0)
    if fric_on:
        ceps = B[(BI + R_CEPS) * LN + l]
        tq = (tanh_branchless(qd[0] / ceps), tanh_branchless(qd[1] / ceps) if n >= 2 else 0.0,
              tanh_branchless(qd[2] / ceps) if n >= 3 else 0.0)
    return q, qd, _v3(B, BI + R_R, n, l), cp, sp, cph, tq, big


@nb.njit(cache=True, inline="always", error_model="numpy")
def _lane_limits(n, anti_windup, final, B, l, q, r, e, tau, st):
    """Actuator limits and the integrator (anti-windup by back-calculation, or the plain integral of
    ``r - q``): the applied torque (also into the outputs) and whether it, or with ``final`` an
    updated integrator, is out of bounds or not finite (the torque conservatively at every stage;
    the scalar kernel checks stage 0). The integrator rows have been read: the emits update them."""
    kaw = B[(BI + R_G + 7 * n + 2) * LN + l]
    xmax = B[(BI + R_XMAX) * LN + l]
    bad = False
    for i in range(n):
        tmax = B[(BI + R_G + 6 * n + i) * LN + l]
        t_cmd = tau[i]
        t_app = tmax if t_cmd > tmax else (-tmax if t_cmd < -tmax else t_cmd)
        tau = _put(tau, i, t_app)
        dI = e[i] + kaw * (t_app - t_cmd) if anti_windup else r[i] - q[i]
        bad = bad | _emit(n, final, B, l, 2 * n + i, dI, st) | (not (abs(t_app) <= xmax))
        B[(BO + O_TAU + i) * LN + l] = t_app
    return tau, bad


@nb.njit(cache=True, inline="always", error_model="numpy")
def _lane_plant(n, grav_on, fric_on, final, B, l, qd, tau, cp, sp, cph, tq, st):
    """The plant ``M qdd = tau - h`` at the true pose and the emits of q and qd (their stage-input
    rows have been read); whether an updated state is out of bounds or not finite (final only)."""
    acc = _plant(n, grav_on, fric_on, _theta(B, l), B[(BI + R_GRAV) * LN + l], cp, sp, cph, qd, tq, tau)
    bad = False
    for i in range(n):
        bad = bad | _emit(n, final, B, l, i, qd[i], st)
        bad = bad | _emit(n, final, B, l, n + i, acc[i], st)
    return bad


@nb.njit(cache=True, inline="always")
def _flag_lane(B, l, bad):
    # the lane's sticky flag: once set (an angle out of the reduction's range, a torque or a state out
    # of bounds or not finite) the lane leaves the lanes
    flag = B[(BO + O_STICKY) * LN + l]
    B[(BO + O_STICKY) * LN + l] = 1.0 if bad else flag


@nb.njit(cache=True, inline="always", error_model="numpy")
def _lane_finish(n, anti_windup, grav_on, fric_on, final, B, l, q, qd, r, e, tau, cp, sp, cph, tq, big, st):
    """:func:`_lane_limits`, :func:`_lane_plant` and the lane's flag, in one pass."""
    tau, bad = _lane_limits(n, anti_windup, final, B, l, q, r, e, tau, st)
    bad = bad | _lane_plant(n, grav_on, fric_on, final, B, l, qd, tau, cp, sp, cph, tq, st)
    _flag_lane(B, l, bad | big)


# One RK4 stage of every lane, one function per law (numba inlines before it prunes the branches
# of a literal argument, so one function for all laws inlined every law into every variant and
# took minutes to compile). Each is a vectorised loop over the constant LN lanes (with a run-time
# trip count LLVM left it scalar, 4.8x slower): the closed-loop derivative at the stage input
# (region BT of the block array B), emitted state by state (_emit, in place), the applied torque
# and the lane's flag into the outputs. Like the generated MRAC stages they take the one block
# array only and address it at constant distances: with the stage input, next input, state,
# accumulator, inputs and outputs as six arrays the loop needed run-time overlap checks (and kept a
# scalar copy), and every call increfed and decrefed each array (13 calls per stage; issue 23).

@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _stage_pid(n, grav_on, fric_on, final, B, first, c, dt6):
    nb.literally(n)
    nb.literally(grav_on)
    nb.literally(fric_on)
    nb.literally(final)
    st = (first, c, dt6)
    # two passes over the lanes: the law (trigonometry, PID, limits, integrator) with the pose's
    # trigonometry and tanh into scratch rows, then the plant. In one pass about 30 values were
    # live at the solve: with AVX2's 16 vector registers a quarter of the instructions were spills
    for l in range(LN):
        q, qd, r, cp, sp, cph, tq, big = _lane_start(n, grav_on, fric_on, B, l)
        rd = _v3(B, BI + R_RD, n, l)
        xi = _v3(B, BT + 2 * n, n, l)
        e = (0.0, 0.0, 0.0)
        tau = (0.0, 0.0, 0.0)
        for i in range(n):
            ei = r[i] - q[i]
            e = _put(e, i, ei)
            tau = _put(tau, i, B[(BI + R_G + i) * LN + l] * ei + B[(BI + R_G + n + i) * LN + l] * xi[i]
                       + B[(BI + R_G + 2 * n + i) * LN + l] * (rd[i] - qd[i]))
        tau, bad = _lane_limits(n, True, final, B, l, q, r, e, tau, st)
        for j in range(3):
            B[(BS + j) * LN + l] = cp[j]
            B[(BS + 3 + j) * LN + l] = sp[j]
            if grav_on:
                B[(BS + 6 + j) * LN + l] = cph[j]
            if fric_on:
                B[(BS + 9 + j) * LN + l] = tq[j]
        _flag_lane(B, l, bad | big)
    for l in range(LN):
        qd = _v3(B, BT + n, n, l)
        tau = _v3(B, BO + O_TAU, n, l)
        cp, sp = _v3(B, BS, 3, l), _v3(B, BS + 3, 3, l)
        cph = _v3(B, BS + 6, 3, l) if grav_on else (0.0, 0.0, 0.0)
        tq = _v3(B, BS + 9, 3, l) if fric_on else (0.0, 0.0, 0.0)
        _flag_lane(B, l, _lane_plant(n, grav_on, fric_on, final, B, l, qd, tau, cp, sp, cph, tq, st))


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _stage_model_based(n, kind, grav_on, fric_on, final, B, first, c, dt6):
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
        q, qd, r, cp, sp, cph, tq, big = _lane_start(n, grav_on, fric_on, B, l)
        rd = _v3(B, BI + R_RD, n, l)
        rdd = _v3(B, BI + R_RDD, n, l)
        xi = _v3(B, BT + 2 * n, n, l)
        e = (0.0, 0.0, 0.0)
        a = (0.0, 0.0, 0.0)
        for i in range(n):
            ei = r[i] - q[i]
            e = _put(e, i, ei)
            a = _put(a, i, rdd[i] + B[(BI + R_G + i) * LN + l] * ei + B[(BI + R_G + n + i) * LN + l] * xi[i]
                     + B[(BI + R_G + 2 * n + i) * LN + l] * (rd[i] - qd[i]))
        # PD + gravity: the bias at zero velocity is gravity only (friction and Coriolis vanish)
        vc = qd if ct else zero
        Mc, hc = _mass_bias(n, grav_on, fric_on, _theta(B, l), B[(BI + R_GRAV) * LN + l], cp, sp, cph, vc, vc,
                            tq if ct else zero)
        tau = (0.0, 0.0, 0.0)
        for i in range(n):
            if ct:
                s = hc[i]
                for k in range(n):
                    s += _mij(Mc, i, k) * a[k]
            else:
                s = B[(BI + R_G + i) * LN + l] * e[i] + B[(BI + R_G + 2 * n + i) * LN + l] * (rd[i] - qd[i]) + hc[i]
            tau = _put(tau, i, s)
        _lane_finish(n, ct, grav_on, fric_on, final, B, l, q, qd, r, e, tau, cp, sp, cph, tq, big, st)


def _stage(n, kind, robust, grav_on, fric_on, final, B, first, c, dt6):
    """One RK4 stage of every lane under the law ``kind`` (jitted code only; see _stage_for)."""
    raise TypeError("_stage runs inside jitted code only: its implementation is chosen by _stage_for while typing")


@overload(_stage, prefer_literal=True, inline="always")
def _stage_for(n, kind, robust, grav_on, fric_on, final, B, first, c, dt6):
    # the law is chosen while typing, from the literal kind: the others are never compiled here
    # (numba types the untaken branches of an `if kind == ...` on a literal argument). Inlined into
    # the driver: a wrapper call per stage cost its own reference counting of the block array.
    if not isinstance(kind, types.IntegerLiteral):
        return None
    if kind.literal_value == PID:
        def impl(n, kind, robust, grav_on, fric_on, final, B, first, c, dt6):
            _stage_pid(n, grav_on, fric_on, final, B, first, c, dt6)
    elif kind.literal_value in (PD_GRAVITY, COMPUTED_TORQUE):
        def impl(n, kind, robust, grav_on, fric_on, final, B, first, c, dt6):
            _stage_model_based(n, kind, grav_on, fric_on, final, B, first, c, dt6)
    else:
        # Horowitz's or Sadegh's MRAC (either outer law: the hybrid too), generated per arm size
        if not isinstance(n, types.IntegerLiteral):
            return None
        law = "horowitz" if kind.literal_value == HOROWITZ else "sadegh"
        fn = getattr(LM, f"{law}_{n.literal_value}")

        def impl(n, kind, robust, grav_on, fric_on, final, B, first, c, dt6):
            fn(robust, grav_on, fric_on, final, B, first, c, dt6)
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


#: steps between the driver's checks for stopped lanes (besides every recorded step and the last):
#: a flagged lane's flag is sticky and its scenario is rerun from the start by the scalar kernel, so
#: a late check only computes a few more steps of a lane that is never recorded after its flag
CHECK_EVERY = 16


@nb.njit(cache=True, error_model="numpy")
def _record(B, Lb, idx, X0, m, n, nx, ri, rec_x, rec_tau):
    # the state and the stage-0 torque of every live lane at a recorded step
    width = rec_x.shape[2]
    for l in range(Lb):
        if B[(BO + O_ALIVE) * LN + l] != 0.0:
            b = idx[l]
            for c in range(width):
                i = K.record_state(n, nx, width, c)
                rec_x[b, ri, c] = B[(BX + i) * LN + l] if i < m else X0[b, i]
            for i in range(n):
                rec_tau[b, ri, i] = B[(BO + O_TAU + i) * LN + l]


@nb.njit(cache=True, error_model="numpy")
def _run_block(n, kind, robust, grav_on, fric_on, idx, th_true, grav, ceps, G, Rk, R, X0, dt, nsteps, rec_every, xmax,
               rec_x, rec_tau, fail):
    nb.literally(n)
    nb.literally(kind)
    nb.literally(robust)
    nb.literally(grav_on)
    nb.literally(fric_on)
    Lb = idx.size
    nx = X0.shape[1]
    m = K.moved_states(n, kind)
    # B (state, accumulator, in-place stage input, inputs, outputs: _lanes_common), starting on a
    # 64-byte boundary (a vector load never straddles lines); IN and OUT are views of B for the
    # reference and flag passes, the stages take B alone
    nB = N_B * LN
    buf = np.zeros(nB + 8)
    o = ((-buf.ctypes.data) % 64) // 8
    B = buf[o:o + nB]
    IN = B[BI * LN:(BI + N_IN) * LN]
    OUT = B[BO * LN:(BO + N_OUT) * LN]
    rk = Rk[idx[0]]
    for l in range(Lb):
        OUT[O_ALIVE * LN + l] = 1.0
    for l in range(LN):
        # idle lanes of a partial block compute a copy of the first scenario (finite, never recorded)
        b = idx[l] if l < Lb else idx[0]
        for i in range(m):
            B[(BX + i) * LN + l] = X0[b, i]
            B[(BT + i) * LN + l] = X0[b, i]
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
    moving = rk != K.REF_STEP
    # one step is four inlined stage calls with no bookkeeping between them; the checks for stopped
    # lanes and the recording happen after stage 0 of a recorded step, of every CHECK_EVERY-th step
    # and of the last (a stopped lane is never recorded after its flag: it is checked first)
    next_rec = 0
    for step in range(nsteps + 1):
        t = step * dt
        # last: the final sample only needs the torque at the final state (c = 0, no update follows)
        last = step == nsteps
        if moving:
            _references(n, rk, IN, OUT, t)
        _stage(n, kind, robust, grav_on, fric_on, False, B, True, 0.0 if last else hdt, dt6)
        rec = step == next_rec
        if rec or last or step % CHECK_EVERY == 0:
            if _count_bad(OUT) > 0 and _stop(OUT, Lb) == 0:
                break
            if rec:
                if step // rec_every < nrec:
                    _record(B, Lb, idx, X0, m, n, nx, step // rec_every, rec_x, rec_tau)
                next_rec += rec_every
        if last:
            break
        if moving:
            _references(n, rk, IN, OUT, t + hdt)
        _stage(n, kind, robust, grav_on, fric_on, False, B, False, hdt, dt6)
        _stage(n, kind, robust, grav_on, fric_on, False, B, False, dt, dt6)
        if moving:
            _references(n, rk, IN, OUT, t + dt)
        _stage(n, kind, robust, grav_on, fric_on, True, B, False, 0.0, dt6)
    # stopped lanes: marked for the rerun by the scalar kernel (simulate_batch), which then records
    # the exact failure
    for l in range(Lb):
        if OUT[O_ALIVE * LN + l] == 0.0:
            fail[idx[l], 0] = RERUN


@nb.njit(cache=True, parallel=True, error_model="numpy")
def _drive(n, kind, robust, grav_on, fric_on, blocks, order, th_true, grav, ceps, G, Rk, R, X0, dt, nsteps, rec_every,
           xmax, rec_x, rec_tau, fail):
    # n, kind, robust, grav_on, fric_on are compile-time constants: each combination is its own kernel
    nb.literally(n)
    nb.literally(kind)
    nb.literally(robust)
    nb.literally(grav_on)
    nb.literally(fric_on)
    for bi in nb.prange(blocks.shape[0]):
        idx = order[blocks[bi, 0]:blocks[bi, 1]]
        _run_block(n, kind, robust, grav_on, fric_on, idx, th_true, grav, ceps, G, Rk, R, X0, dt, nsteps, rec_every,
                   xmax, rec_x, rec_tau, fail)


def lane_eligible(n: int, kinds, R) -> np.ndarray:
    """Scenarios the lane kernel takes: a covered kind, ``n <= 3``, no measurement noise."""
    ok = np.array([covers(n, int(k)) for k in np.asarray(kinds)], dtype=bool)
    return ok & (np.abs(R[:, 2 + 3 * n:2 + 4 * n]).max(axis=1) == 0.0)


def group_keys(n, kinds, th_true, grav, G, Rk) -> np.ndarray:
    """``(B, 5)`` keys (kind, robust, gravity on, friction on, reference kind): scenarios with equal keys
    share a compiled variant and are cut into blocks together."""
    kinds = np.asarray(kinds, dtype=np.int64)
    na = n * (n + 1) // 2
    gon = np.asarray(grav) != 0.0
    fon = (np.asarray(th_true)[:, na + 2 * n:na + 3 * n] != 0.0).any(axis=1)
    G = np.asarray(G)
    adaptive = (kinds == HOROWITZ) | (kinds == SADEGH)
    rob = adaptive & ((G[:, 7 * n] != 0.0) | (G[:, 7 * n + 1] > 0.0) | (G[:, 7 * n + 5] > 0.5))
    return np.stack([kinds, rob, gon, fon, np.asarray(Rk, dtype=np.int64)], axis=1)


def simulate_batch(n, kinds, th_true, grav, ceps, G, Rk, R, X0, dt, nsteps, rec_every, xmax, rec_x, rec_tau, fail):
    """RK4 over a batch of lane-eligible scenarios (:func:`lane_eligible`); same arguments and outputs
    as :func:`robomech.control.sim._generic.simulate_batch`.

    Scenarios are grouped by (kind, robust, gravity on, Coulomb friction on, reference kind) and cut
    into blocks of ``LN``; each group runs its compiled variant, blocks in parallel (numba threads).
    ``robust``: an adaptive law with sigma-modification, a dead zone or projection on; without them
    the variant leaves those terms out (they are then exactly zero or inactive).
    """
    n = int(n)
    kinds = np.asarray(kinds, dtype=np.int64)
    Rk = np.asarray(Rk, dtype=np.int64)
    keys = group_keys(n, kinds, th_true, grav, G, Rk)
    for key in np.unique(keys, axis=0):
        sel = np.nonzero((keys == key).all(axis=1))[0].astype(np.int64)
        starts = np.arange(0, sel.size, LN)
        blocks = np.stack([starts, np.minimum(starts + LN, sel.size)], axis=1).astype(np.int64)
        variant = (n, int(key[0]), bool(key[1]), bool(key[2]), bool(key[3]))
        _variant(*variant)(*variant, blocks, sel, th_true, grav, ceps, G, Rk, R, X0, float(dt),
            int(nsteps), int(rec_every), float(xmax), rec_x, rec_tau, fail)
    redo = np.nonzero(fail[:, 0] == RERUN)[0]
    if redo.size:
        rx, rt, fl = np.zeros_like(rec_x[redo]), np.zeros_like(rec_tau[redo]), np.full((redo.size, fail.shape[1]), -1.0)
        KF.simulate_batch(n, kinds[redo], th_true[redo], grav[redo], ceps[redo], G[redo], Rk[redo], R[redo], X0[redo],
                          dt, nsteps, rec_every, xmax, rx, rt, fl)
        rec_x[redo], rec_tau[redo], fail[redo] = rx, rt, fl


_ENTRY = {}


def _variant(n: int, kind: int, robust: bool, grav_on: bool, fric_on: bool):
    """The compiled ``_drive`` for one (n, kind, robust, gravity, friction) combination, called
    directly: a call through the dispatcher re-resolves the literal arguments every time (about 11 ms)."""
    key = (n, kind, robust, grav_on, fric_on)
    if key not in _ENTRY:
        def through_dispatcher(*args):
            _drive(*args)
            for sig, cres in _drive.overloads.items():
                if tuple(getattr(t, "literal_value", None) for t in sig[:5]) == key:
                    _ENTRY[key] = cres.entry_point
                    break
        return through_dispatcher
    return _ENTRY[key]
