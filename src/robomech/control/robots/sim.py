"""Closed loops of any arm in NumPy: full gain matrices, any reference, any arm model.

The numba kernels (:mod:`robomech.control.sim.batch`) cover planar arms with on-line centres of mass,
per-joint (diagonal) gains and the Step/Quintic/Sine references. This simulator takes the rest: a
:class:`~robomech.control.robots.planar.ShapedPlanarArm` (2-D CoMs), a
:class:`~robomech.control.robots.arm.RobotArm` (URDF, MJCF, DH through Pinocchio), a
:class:`~robomech.control.plants.PlanarArm`; gain *matrices* (``Lambda``, ``K_D``, ``Gamma``, ``K_p``,
...); every reference of :mod:`robomech.control.references`. Same laws as
:mod:`robomech.control.controllers` (the docstring there), same state layout (``q, qd, I, I_m, q_m,
qd_m, theta_hat``), fixed-step RK4, projection after every step, divergence raised within one step,
and the same :class:`~robomech.control.sim.batch.SimResult`. A step check (the closed-loop Jacobian's
spectral radius at the initial state, by finite differences) refuses ``dt * rho > 2.5``.

The regressor convention is Sadegh's bilinear one: ``W(q, qd, v, a) theta = M(q) a + C(q, qd) v + g(q) +
f(qd)``, with each arm's own ``theta`` (``arm.theta()``, ``arm.theta_names()``).
"""

from __future__ import annotations

import numpy as np

from robomech.control.controllers import (DCAL, PID, ComputedTorque, HorowitzMRAC, PDGravity, Robustness,
                                          SadeghMRAC, SlotineLi, _outer_flag, gain_matrix)
from robomech.control.references import values as ref_values
from robomech.core.errors import ConfigError, SimulationDivergedError
from robomech.core.units import fixed_steps

#: the most scenarios and recorded samples of one run (the sizes a user controls)
MAX_SCENARIOS = 1000
MAX_RECORDED = 5_000_000


class ArmOps:
    """The operations the laws need, for any arm: ``M, bias, gravity, forward dynamics, W, theta``."""

    def __init__(self, arm):
        from robomech.control.plants import PlanarArm, theta_names

        self.arm = arm
        self.n = int(arm.n)
        if isinstance(arm, PlanarArm):
            if arm.payload.ndim != 0:
                raise ConfigError("arm.payload", list(arm.payload.shape), "", "one payload per scenario")
            self.W = lambda q, qd, v, a: arm.regressor(q, qd, a, v)
            self.names = theta_names(self.n)
        else:
            self.W = arm.regressor
            self.names = list(arm.theta_names())
        self.theta = np.asarray(arm.theta(), dtype=float).reshape(-1)

    def M(self, q):
        return np.asarray(self.arm.mass_matrix(q))

    def bias(self, q, qd):
        return np.asarray(self.arm.bias(q, qd))

    def gravity(self, q):
        return np.asarray(self.arm.gravity_vector(q))

    def qdd(self, q, qd, tau):
        return np.asarray(self.arm.forward_dynamics(q, qd, tau))


def _theta0(c, ops: ArmOps) -> np.ndarray:
    p = ops.theta.size
    if getattr(c, "theta0", None) is not None:
        th0 = np.asarray(c.theta0, dtype=float).reshape(-1)
        if th0.size != p:
            raise ConfigError("theta0", th0.size, "entries", f"must have {p} entries ({', '.join(ops.names[:6])}...)")
        return th0
    if getattr(c, "nominal", None) is not None:
        th0 = np.asarray(c.nominal.theta(), dtype=float).reshape(-1)
        if th0.size != p:
            raise ConfigError("nominal", th0.size, "parameters", f"the nominal arm must have the plant's {p} parameters")
        return th0
    return np.zeros(p)


class _Loop:
    """Gains and law of one scenario (NumPy; the laws of :mod:`robomech.control.controllers`)."""

    def __init__(self, arm, c, reference):
        self.ops = ops = ArmOps(arm)
        n = self.n = ops.n
        self.c, self.reference = c, reference
        kinds = {PID: "pid", PDGravity: "pd-gravity", ComputedTorque: "ct", HorowitzMRAC: "horowitz",
                 SadeghMRAC: "sadegh", SlotineLi: "slotine-li", DCAL: "dcal"}
        self.kind = kinds.get(type(c))
        if self.kind is None:
            raise ConfigError("controller", type(c).__name__, "", f"not a law of the robot simulator; known: "
                              f"{', '.join(k.__name__ for k in kinds)}")
        g = {}
        units = {"kp": "", "ki": "", "kd": "", "fp": "N m/rad", "fv": "N m s/rad", "lam": "1/s"}
        for nm, unit in units.items():
            if hasattr(c, nm):
                definite = "pd" if (self.kind == "slotine-li" and nm in ("lam", "kd")) else "psd"
                g[nm] = gain_matrix(getattr(c, nm), n, nm, unit, definite=definite)
            else:
                g[nm] = np.zeros((n, n))
        tm = np.asarray(c.tau_max, dtype=float)
        self.tau_max = np.full(n, float(tm)) if tm.ndim == 0 else tm.reshape(-1)
        if self.tau_max.size != n or not (self.tau_max > 0).all():
            raise ConfigError("tau_max", tm.tolist(), "N m", f"must be positive, a scalar or {n} entries")
        self.g = g
        self.outer_pid = hasattr(c, "outer") and _outer_flag(c.outer) > 0.5
        self.kaw = 0.0
        if self.kind == "pid":
            kaw = c.kaw if c.kaw is not None else (1.0 / max(np.abs(np.diag(g["kp"])).max(), 1e-12)
                                                   if np.isfinite(self.tau_max).any() else 0.0)
            self.kaw = float(kaw)
        self.ka = float(getattr(c, "ka", 0.0))
        self.rob = getattr(c, "robustness", None) or Robustness()
        if self.kind == "horowitz":
            na = n * (n + 1) // 2
            self.p = na + n * na
            est = np.asarray(c.initial_estimate(arm), dtype=float)
            self.Gamma = np.diag(np.r_[np.full(na, float(c.km)), np.full(self.p - na, float(c.kn))])
        elif self.kind in ("sadegh", "slotine-li", "dcal"):
            self.p = ops.theta.size
            est = _theta0(c, ops)
            self.Gamma = gain_matrix(c.gamma, self.p, "gamma", "", definite="psd")
        else:
            self.p = 0
            est = np.zeros(0)
            self.Gamma = np.zeros((0, 0))
        self.est0 = est
        if self.rob.projection:
            self.lo = np.asarray(self.rob.lower, dtype=float).reshape(-1)
            self.hi = np.asarray(self.rob.upper, dtype=float).reshape(-1)
            if self.lo.size != self.p or self.hi.size != self.p:
                raise ConfigError("robustness.lower", self.lo.size, "entries", f"must have {self.p} entries")
            out = np.nonzero((est < self.lo) | (est > self.hi))[0]
            if out.size:
                raise ConfigError(f"initial estimate[{out[0]}]", float(est[out[0]]), "",
                                  f"outside the projection box [{self.lo[out[0]]:g}, {self.hi[out[0]]:g}]")
        start = np.asarray(getattr(reference, "start", 0.0), dtype=float)
        self.start = np.full(n, float(start)) if start.ndim == 0 else start.reshape(-1)
        if self.start.size != n:
            raise ConfigError("reference.start", self.start.size, "entries", f"must have {n} entries")

    @property
    def nx(self):
        return 6 * self.n + self.p

    def x0(self):
        n = self.n
        x = np.zeros(self.nx)
        x[:n] = self.start
        x[4 * n:5 * n] = self.start
        x[6 * n:] = self.est0
        return x

    def ref(self, t):
        r, rd, rdd = ref_values(self.reference, self.n, np.array([t]))
        return r[0], rd[0], rdd[0]

    def _outer(self, r, rd, q, qd, integ):
        g = self.g
        if self.outer_pid:
            return g["kp"] @ (r - q) + g["ki"] @ integ + g["kd"] @ (rd - qd)
        return g["ki"] @ integ - g["kp"] @ q - g["kd"] @ qd

    def rhs(self, t, x, ref=None):
        """``(dx, tau)`` of the closed loop at ``(t, x)``; ``ref = (r, rd, rdd)`` at ``t`` (evaluated if None)."""
        n, g, ops, kind = self.n, self.g, self.ops, self.kind
        q, qd = x[:n], x[n:2 * n]
        r, rd, rdd = self.ref(t) if ref is None else ref
        dx = np.zeros(self.nx)
        th = x[6 * n:]
        dth = np.zeros(self.p)
        e = r - q
        if kind == "pid":
            tau = g["kp"] @ e + g["ki"] @ x[2 * n:3 * n] + g["kd"] @ (rd - qd)
        elif kind == "pd-gravity":
            tau = g["kp"] @ e + g["kd"] @ (rd - qd) + ops.gravity(q)
        elif kind == "ct":
            acc = rdd + g["kp"] @ e + g["ki"] @ x[2 * n:3 * n] + g["kd"] @ (rd - qd)
            tau = ops.M(q) @ acc + ops.bias(q, qd)
        elif kind in ("horowitz", "sadegh"):
            qm, qdm = x[4 * n:5 * n], x[5 * n:6 * n]
            u = self._outer(r, rd, q, qd, x[2 * n:3 * n])
            um = self._outer(r, rd, qm, qdm, x[3 * n:4 * n])
            e = q - qm
            ed = qd - qdm
            y = -(ed + g["lam"] @ e)
            tau = -g["fp"] @ e - g["fv"] @ ed
            dx[4 * n:5 * n] = qdm
            dx[5 * n:6 * n] = um
            dx[3 * n:4 * n] = r - qm
            if kind == "horowitz":
                iu = np.triu_indices(n)
                Mh = np.zeros((n, n))
                Mh[iu] = th[:iu[0].size]
                Mh = Mh + np.triu(Mh, 1).T
                tau = tau + Mh @ u
                dM = np.outer(y, u) + np.outer(u, y)
                np.fill_diagonal(dM, np.diag(dM) / 2)
                na = iu[0].size
                dth[:na] = dM[iu]
                qq = np.outer(qd, qd)[iu]
                for i in range(n):
                    tau[i] += th[na + i * na:na + (i + 1) * na] @ qq
                    dth[na + i * na:na + (i + 1) * na] = y[i] * qq
            else:
                W = ops.W(q, qd, qdm, u)
                tau = tau + W @ th
                dth = W.T @ y
        elif kind == "slotine-li":
            v = rd + g["lam"] @ e
            a = rdd + g["lam"] @ (rd - qd)
            s = qd - v
            W = ops.W(q, qd, v, a)
            tau = W @ th - g["kd"] @ s
            dth = -(W.T @ s)
        else:  # DCAL
            ed = rd - qd
            s = ed + g["lam"] @ e
            W = ops.W(r, rd, rd, rdd)
            tau = W @ th + g["kp"] @ e + g["kd"] @ ed + self.ka * float(e @ e) * s
            dth = W.T @ s
        t_cmd = tau
        tau = np.clip(tau, -self.tau_max, self.tau_max)
        if kind in ("pid", "ct"):
            dx[2 * n:3 * n] = (r - q) + self.kaw * (tau - t_cmd)
        else:
            dx[2 * n:3 * n] = r - q
        if self.p:
            rob = self.rob
            if rob.deadzone > 0 and np.sqrt(float(e @ e)) < rob.deadzone:
                d = np.zeros(self.p)
            else:
                d = self.Gamma @ dth - rob.sigma * (th - self.est0)
                if rob.projection:
                    d[(th >= self.hi) & (d > 0)] = 0.0
                    d[(th <= self.lo) & (d < 0)] = 0.0
            dx[6 * n:] = d
        dx[:n] = qd
        dx[n:2 * n] = ops.qdd(q, qd, tau)
        return dx, tau


def closed_loop_rate(loop: _Loop, t: float = 0.0) -> float:
    """Spectral radius (1/s) of the closed-loop Jacobian at the initial state (central differences)."""
    from robomech.core.numdiff import numjac

    return float(np.abs(np.linalg.eigvals(numjac(lambda x: loop.rhs(t, x)[0], loop.x0()))).max())


def stable_dt(arm, controllers, references, *, payloads=None, dt_max: float = 1e-3, target: float = 0.5):
    """``(dt, rho)``: the largest step of the 1-2-5 series (``1e-3, 5e-4, 2e-4, 1e-4, ...``) at most
    ``dt_max`` with ``dt * rho <= target`` for every scenario of the grid payloads x controllers x
    references (``rho``: the largest :func:`closed_loop_rate`, 1/s, the quantity the step check of
    :func:`simulate_arm` judges: it refuses ``dt * rho > 2.5`` and warns above 0.5). A stiff closed loop
    (stiff gains on a light link, e.g. a wrist without its motor's armature) needs a small step; ``dt_max``
    when ``rho`` is 0 or not finite (the step check then judges).
    """
    ctrls = list(controllers) if isinstance(controllers, (list, tuple)) else [controllers]
    refs = list(references) if isinstance(references, (list, tuple)) else [references]
    arms = [arm] if payloads is None else [arm.with_payload(float(m)) for m in payloads]
    if not (np.isfinite(dt_max) and dt_max > 0) or not (np.isfinite(target) and target > 0):
        raise ConfigError("dt_max", float(dt_max), "s", "dt_max and target must be positive and finite")
    rho = max(closed_loop_rate(_Loop(a, c, r)) for a in arms for c in ctrls for r in refs)
    if not (np.isfinite(rho) and rho * dt_max > target):
        return float(dt_max), float(rho)
    want = target / rho
    k = np.floor(np.log10(want))
    dt = max(float(f"{m}e{int(k)}") for m in (1, 2, 5) if m * 10.0 ** k <= want * (1 + 1e-12))
    return dt, float(rho)


def simulate_arm(arm, controllers, references, *, payloads=None, t_end: float, dt: float = 1e-3,
                 record_every: int = 10, xmax: float = 1e10, check_step: bool = True,
                 on_divergence: str = "raise", engine: str = "auto"):
    """RK4 closed loops of ``arm`` on the grid payloads x controllers x references.

    Parameters
    ----------
    arm
        A ``ShapedPlanarArm``, ``RobotArm`` or single-payload ``PlanarArm``.
    controllers, references : one or a list
        Controllers of :mod:`robomech.control.controllers` (gains may be matrices); references of
        :mod:`robomech.control.references`.
    payloads : list of float, optional
        Payload masses (kg) applied with ``arm.with_payload``; default the arm's own.
    t_end, dt, record_every, xmax, check_step, on_divergence
        As :func:`robomech.control.sim.batch.simulate`.
    engine : {"auto", "kernels", "python"}
        ``"auto"``: a ``RobotArm`` batch with diagonal gains and kernel references runs on the numba URDF
        kernels (:mod:`robomech.control.robots.fast`, same results), anything else in the NumPy loop here;
        ``"python"`` forces the NumPy loop (the oracle); ``"kernels"`` raises a ConfigError naming what the
        kernels cannot take. ``SimResult.engine`` / ``engine_note`` say which ran and why.

    Returns
    -------
    SimResult
    """
    from robomech.control.sim.batch import SimResult, judge_step

    ctrls = list(controllers) if isinstance(controllers, (list, tuple)) else [controllers]
    refs = list(references) if isinstance(references, (list, tuple)) else [references]
    pays = [None] if payloads is None else [float(m) for m in payloads]
    if not ctrls or not refs or not pays:
        raise ConfigError("scenarios", 0, "", "at least one controller, reference and payload are needed")
    if len(ctrls) * len(refs) * len(pays) > MAX_SCENARIOS:
        raise ConfigError("scenarios", len(ctrls) * len(refs) * len(pays), "", f"at most {MAX_SCENARIOS} per run")
    nsteps = fixed_steps(t_end, dt, record_every)
    if on_divergence not in ("raise", "record"):
        raise ConfigError("on_divergence", on_divergence, "", "must be 'raise' or 'record'")
    if engine not in ("auto", "kernels", "python"):
        raise ConfigError("engine", engine, "", "must be 'auto', 'kernels' or 'python'")
    arms = [arm if m is None else arm.with_payload(m) for m in pays]
    loops, labels = [], []
    for a, m in zip(arms, pays):
        for c in ctrls:
            for r in refs:
                loops.append(_Loop(a, c, r))
                labels.append((float(m) if m is not None else float(np.asarray(getattr(a, "payload", 0.0))),
                               c.name, getattr(r, "name", "reference")))
    n = loops[0].n
    B = len(loops)
    P = max(lp.p for lp in loops)
    nrec = nsteps // record_every + 1
    if B * nrec * (7 * n + P) > MAX_RECORDED:
        raise ConfigError("record_every", record_every, "steps", f"{B} scenarios x {nrec} samples record more than "
                          f"{MAX_RECORDED} numbers: record less often")
    gshape = (len(pays), len(ctrls), len(refs))
    note = "NumPy/Pinocchio loop (engine='python')"
    if engine != "python":
        from robomech.control.robots import fast

        why = fast.ineligible(arm, loops, nsteps)
        if not why:
            return fast.simulate(loops, labels, gshape, nsteps=nsteps, dt=float(dt), record_every=int(record_every),
                                 xmax=float(xmax), check_step=check_step, on_divergence=on_divergence)
        if engine == "kernels":
            raise ConfigError("engine", "kernels", "", "the kernels cannot take this batch: " + "; ".join(why[:3])
                              + (f" (and {len(why) - 3} more)" if len(why) > 3 else ""))
        note = "NumPy/Pinocchio loop: " + why[0] + (f" (and {len(why) - 1} more)" if len(why) > 1 else "")
    if check_step:
        worst, where = 0.0, 0
        for b, lp in enumerate(loops):
            rho = closed_loop_rate(lp) * dt
            if rho > worst:
                worst, where = rho, b
        judge_step(dt, worst, where, labels[where][1], stacklevel=2)
    rec = np.zeros((B, nrec, 6 * n + P))
    rec_tau = np.zeros((B, nrec, n))
    r_rec = np.zeros((B, nrec, n))
    names = ("q", "qd", "integral", "integral_model", "q_model", "qd_model")
    failures = []
    t_rec = np.arange(nrec) * dt * record_every
    stage_t = np.arange(2 * nsteps + 1) * (0.5 * dt)
    for b, lp in enumerate(loops):
        r_rec[b] = ref_values(lp.reference, n, t_rec)[0]
        # the reference at every RK4 stage time, in one vectorised call
        R = np.stack(ref_values(lp.reference, n, stage_t), axis=1)  # (2 nsteps + 1, 3, n)
        x = lp.x0()
        try:
            for step in range(nsteps + 1):
                t = step * dt
                k1, tau = lp.rhs(t, x, R[2 * step])
                bad = ~(np.abs(tau) <= xmax)
                if bad.any():
                    i = int(np.argmax(bad))
                    raise _Fail(t, "tau", i, tau[i])
                if step % record_every == 0:
                    ri = step // record_every
                    rec[b, ri, :x.size] = x
                    rec_tau[b, ri] = tau
                if step == nsteps:
                    break
                k2 = lp.rhs(t + 0.5 * dt, x + 0.5 * dt * k1, R[2 * step + 1])[0]
                k3 = lp.rhs(t + 0.5 * dt, x + 0.5 * dt * k2, R[2 * step + 1])[0]
                k4 = lp.rhs(t + dt, x + dt * k3, R[2 * step + 2])[0]
                x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                if lp.p and lp.rob.projection:
                    x[6 * n:] = np.clip(x[6 * n:], lp.lo, lp.hi)
                bad = ~(np.abs(x) <= xmax)
                if bad.any():
                    i = int(np.argmax(bad))
                    var = names[i // n] if i < 6 * n else "theta_hat"
                    raise _Fail((step + 1) * dt, var, i % n if i < 6 * n else i - 6 * n, x[i])
        except (_Fail, np.linalg.LinAlgError) as f:
            if isinstance(f, np.linalg.LinAlgError):
                f = _Fail(step * dt, "qdd", 0, float("nan"))
            v = float(f.value)
            fd = {"scenario": b, "t": f.t, "variable": f.var, "index": f.index, "value": v if np.isfinite(v) else repr(v),
                  "controller": labels[b][1], "payload_kg": labels[b][0]}
            if on_divergence == "raise":
                raise SimulationDivergedError(f.t, f.var, f.index, v, labels[b][1], b, limit=xmax) from None
            failures.append(fd)
    diverged = np.zeros(B, dtype=bool)
    for fd in failures:
        diverged[fd["scenario"]] = True
    return SimResult(t=t_rec, q=rec[:, :, :n], qd=rec[:, :, n:2 * n], tau=rec_tau, q_model=rec[:, :, 4 * n:5 * n],
                     r=r_rec, theta_hat=rec[:, :, 6 * n:], n_est=np.array([lp.p for lp in loops]),
                     payload=np.array([lb[0] for lb in labels]), controller=tuple(lb[1] for lb in labels),
                     reference=tuple(lb[2] for lb in labels), grid_shape=gshape, dt=float(dt), diverged=diverged,
                     failures=tuple(failures), engine="python", engine_note=note)


class _Fail(Exception):
    def __init__(self, t, var, index, value):
        super().__init__(var)
        self.t, self.var, self.index, self.value = float(t), var, int(index), float(value)
