"""The blocks of the chapter-5 controllers and the diagrams that assemble them.

Signals are batched ``(B, n)`` (``n`` joints); SI units, radians. Each block's docstring lists its
ports. The laws are those of :mod:`robomech.control.controllers` (issue 8's direct implementation),
split into the modules of the thesis's Figs 5.1-5.5:

* :class:`Reference` (desired trajectory ``r, rd, rdd``), :class:`Constant`, :class:`Gain`,
  :class:`Sum`, :class:`Saturation`, :class:`Integrator`, :class:`UnitDelay`, :class:`Sampled`;
* :class:`PID` (``form="pid"``: ``u = Kp (r - q) + Ki I + Kd (rd - qd)``; ``form="ipd"``, thesis
  eq. 5.13: ``u = Ki I - Kp q - Kd qd``; ``dI/dt = r - q + k_aw (u_applied - u)``);
* :class:`ReferenceModel` (``qdd_m = u_m``, isolated from the plant, 5.2.2);
* :class:`ModelFollowing` (``e = q - q_m``, ``y = -(ed + lambda e)``, ``tau_fb = -F_p e - F_v ed``);
* :class:`NonlinearCompensator` (``tau_ff = W(q, qd, v, a) Theta_hat``, Sadegh's bilinear form);
* :class:`AdaptationLaw` (``dTheta_hat/dt = Gamma W^T y - sigma (Theta_hat - Theta_0)``);
* :class:`ArmPlant` (the planar arm of :mod:`robomech.control.plants`, payload a per-scenario parameter).

:func:`pid_controller`, :func:`mrac_controller` and :func:`hybrid_controller` assemble the
controllers (each a :class:`~robomech.control.diagram.Diagram` with inputs ``r, rd, q, qd`` and output
``tau``); :func:`closed_loop` closes one around a plant.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from robomech.control import _kernels as K  # reference kinds only (REF_STEP, ...)
from robomech.control.blocks import Block, Port, State, as_batch
from robomech.control.diagram import DiagramBuilder
from robomech.control.plants import PlanarArm, n_params
from robomech.core.errors import ConfigError


def _vec(x, n, name, unit, *, nonneg=True, allow_inf=False):
    a = np.asarray(x, dtype=float)
    a = np.full(n, float(a)) if a.ndim == 0 else a.reshape(-1)
    if a.size != n:
        raise ConfigError(name, a.size, "entries", f"must be a scalar or have {n} entries")
    for i, v in enumerate(a):
        if np.isnan(v) or (np.isinf(v) and not allow_inf):
            raise ConfigError(f"{name}[{i}]", float(v), unit, "must be finite")
        if nonneg and v < 0:
            raise ConfigError(f"{name}[{i}]", float(v), unit, "must be non-negative")
    a.setflags(write=False)
    return a


def _B(s: State) -> int:
    return s.c.shape[0]


# Batched numba kernels of the planar arm written from the formulas of robomech.control.plants
# (absolute angles phi = cumsum(q); M = T^T [A_jk cos(phi_j - phi_k)] T, ...): an implementation
# independent of issue 8's simulator kernels, so that agreement between the two engines is a check.
@nb.njit(cache=True)
def _mass_bias(n, th, grav, ceps, q, qd, v, M, h):
    na = n * (n + 1) // 2
    phi = np.empty(n)
    phid = np.empty(n)
    va = np.empty(n)
    s0 = s1 = s2 = 0.0
    for i in range(n):
        s0 += q[i]
        s1 += qd[i]
        s2 += v[i]
        phi[i], phid[i], va[i] = s0, s1, s2
    habs = np.empty(n)
    for j in range(n):
        habs[j] = grav * th[na + j] * np.cos(phi[j])
    Mabs = np.empty((n, n))
    col = 0
    for j in range(n):
        for k in range(j, n):
            A = th[col]
            col += 1
            if j == k:
                Mabs[j, j] = A
            else:
                d = phi[j] - phi[k]
                Mabs[j, k] = Mabs[k, j] = A * np.cos(d)
                habs[j] += A * np.sin(d) * phid[k] * va[k]
                habs[k] -= A * np.sin(d) * phid[j] * va[j]
    for i in range(n):
        for l in range(n):
            acc = 0.0
            for j in range(i, n):
                for k in range(l, n):
                    acc += Mabs[j, k]
            M[i, l] = acc
    acc = 0.0
    for i in range(n - 1, -1, -1):
        acc += habs[i]
        h[i] = acc + th[na + n + i] * qd[i] + th[na + 2 * n + i] * np.tanh(qd[i] / ceps)


@nb.njit(cache=True)
def arm_acceleration(n, th, grav, ceps, armature, q, qd, tau):
    """``qdd = (M(q) + diag(armature))^-1 (tau - h(q, qd))`` for a batch, ``th`` of shape ``(B, p)``."""
    B = q.shape[0]
    out = np.empty((B, n))
    M = np.empty((n, n))
    h = np.empty(n)
    for b in range(B):
        _mass_bias(n, th[b], grav, ceps, q[b], qd[b], qd[b], M, h)
        for i in range(n):
            M[i, i] += armature[i]
        out[b] = np.linalg.solve(M, tau[b] - h)
    return out


@nb.njit(cache=True)
def _regressor(n, grav, ceps, q, qd, v, a, W):
    na = n * (n + 1) // 2
    phi = np.empty(n)
    phid = np.empty(n)
    va = np.empty(n)
    aa = np.empty(n)
    s0 = s1 = s2 = s3 = 0.0
    for i in range(n):
        s0 += q[i]
        s1 += qd[i]
        s2 += v[i]
        s3 += a[i]
        phi[i], phid[i], va[i], aa[i] = s0, s1, s2, s3
    W[:, :] = 0.0
    col = 0
    for j in range(n):
        for k in range(j, n):
            if j == k:
                W[j, col] = aa[j]
            else:
                d = phi[j] - phi[k]
                W[j, col] = np.cos(d) * aa[k] + np.sin(d) * phid[k] * va[k]
                W[k, col] = np.cos(d) * aa[j] - np.sin(d) * phid[j] * va[j]
            col += 1
    for j in range(n):
        W[j, na + j] = grav * np.cos(phi[j])
    for c in range(na + n):
        for j in range(n - 2, -1, -1):
            W[j, c] += W[j + 1, c]
    for j in range(n):
        W[j, na + n + j] = qd[j]
        W[j, na + 2 * n + j] = np.tanh(qd[j] / ceps)


@nb.njit(cache=True)
def regressor_times_theta(n, grav, ceps, q, qd, v, a, th):
    """``W(q, qd, v, a) Theta`` for a batch: ``(B, n)``."""
    B = q.shape[0]
    W = np.empty((n, n * (n + 1) // 2 + 3 * n))
    out = np.empty((B, n))
    for b in range(B):
        _regressor(n, grav, ceps, q[b], qd[b], v[b], a[b], W)
        out[b] = W @ th[b]
    return out


@nb.njit(cache=True)
def regressor_transpose_times(n, grav, ceps, q, qd, v, a, y):
    """``W(q, qd, v, a)^T y`` for a batch: ``(B, p)``."""
    B = q.shape[0]
    p = n * (n + 1) // 2 + 3 * n
    W = np.empty((n, p))
    out = np.empty((B, p))
    for b in range(B):
        _regressor(n, grav, ceps, q[b], qd[b], v[b], a[b], W)
        out[b] = W.T @ y[b]
    return out


@nb.njit(cache=True)
def inverse_dynamics(n, th, grav, ceps, q, qd, a):
    """``tau = M(q) a + c(q, qd) + g(q) + f(qd)`` for a batch, ``th`` of shape ``(B, p)``."""
    B = q.shape[0]
    out = np.empty((B, n))
    M = np.empty((n, n))
    h = np.empty(n)
    for b in range(B):
        _mass_bias(n, th[b], grav, ceps, q[b], qd[b], qd[b], M, h)
        out[b] = M @ a[b] + h
    return out


def _c(x):
    return np.ascontiguousarray(x, dtype=float)


# ============================================================ sources and linear blocks

class Constant(Block):
    """A constant signal. Ports: out ``y (n)``."""

    kind = "constant"

    def __init__(self, value):
        self.value = np.atleast_1d(np.asarray(value, dtype=float)).reshape(-1)
        self._declare(outputs=[Port("y", self.value.size)])

    def output(self, t, s, u, params):
        return {"y": np.broadcast_to(self.value, (_B(s), self.value.size))}


class Reference(Block):
    """Desired joint trajectory from a :mod:`robomech.control.references` record (Step, Quintic, Sine).

    Ports: out ``r, rd, rdd (n)`` (rad, rad/s, rad/s^2).
    """

    kind = "reference"

    def __init__(self, reference, n: int):
        self.reference = reference
        self.n = int(n)
        self._kind, R = reference.pack(self.n)
        self._R = R
        self.start = R[2:2 + n].copy()
        self._declare(outputs=[Port("r", n), Port("rd", n), Port("rdd", n)])

    def output(self, t, s, u, params):
        n, R = self.n, self._R
        T, om = R[0], R[1]
        q0, qf, amp = R[2:2 + n], R[2 + n:2 + 2 * n], R[2 + 2 * n:2 + 3 * n]
        z = np.zeros(n)
        if self._kind == K.REF_STEP or (self._kind == K.REF_QUINTIC and t >= T):
            r, rd, rdd = qf, z, z
        elif self._kind == K.REF_QUINTIC:
            x, d = t / T, qf - q0
            r = q0 + d * (10 * x ** 3 - 15 * x ** 4 + 6 * x ** 5)
            rd = d * (30 * x ** 2 - 60 * x ** 3 + 30 * x ** 4) / T
            rdd = d * (60 * x - 180 * x ** 2 + 120 * x ** 3) / (T * T)
        else:
            r, rd, rdd = qf + amp * np.sin(om * t), amp * om * np.cos(om * t), -amp * om * om * np.sin(om * t)
        B = _B(s)
        return {"r": np.broadcast_to(r, (B, n)), "rd": np.broadcast_to(rd, (B, n)), "rdd": np.broadcast_to(rdd, (B, n))}


class Gain(Block):
    """``y = K u`` with ``K`` a scalar, a vector (element-wise) or a matrix. Ports: in ``u``, out ``y``."""

    kind = "gain"

    def __init__(self, K, n: int | None = None):
        K = np.asarray(K, dtype=float)
        if K.ndim == 2:
            nin, nout = K.shape[1], K.shape[0]
        else:
            if n is None and K.ndim == 0:
                raise ConfigError("n", None, "", "a scalar gain needs the signal size n")
            nin = nout = int(n if n is not None else K.size)
            K = np.full(nin, float(K)) if K.ndim == 0 else K.reshape(-1)
            if K.size != nin:
                raise ConfigError("K", K.size, "entries", f"must have {nin} entries")
        if not np.isfinite(K).all():
            raise ConfigError("K", None, "", "must be finite")
        self.K = K
        self._declare(inputs=[Port("u", nin)], outputs=[Port("y", nout)])

    def output(self, t, s, u, params):
        x = u["u"]
        return {"y": x @ self.K.T if self.K.ndim == 2 else x * self.K}


class Sum(Block):
    """``y = sum_i sign_i u_i``; ``signs`` like ``"+-"``. Ports: in ``u0, u1, ...``, out ``y`` (all size n)."""

    kind = "sum"

    def __init__(self, signs: str, n: int):
        if not signs or set(signs) - {"+", "-"}:
            raise ConfigError("signs", repr(signs), "", "must be a non-empty string of '+' and '-'")
        self.signs = np.array([1.0 if c == "+" else -1.0 for c in signs])
        self._declare(inputs=[Port(f"u{i}", n) for i in range(len(signs))], outputs=[Port("y", n)])

    def output(self, t, s, u, params):
        y = self.signs[0] * u["u0"]
        for i in range(1, self.signs.size):
            y = y + self.signs[i] * u[f"u{i}"]
        return {"y": y}


class Saturation(Block):
    """``y = clip(u, -limit, limit)`` (limit per entry, may be inf). Ports: in ``u``, out ``y``."""

    kind = "saturation"

    def __init__(self, limit, n: int):
        self.limit = _vec(limit, n, "limit", "", allow_inf=True)
        if not (self.limit > 0).all():
            raise ConfigError("limit", float(self.limit.min()), "", "must be positive")
        self._declare(inputs=[Port("u", n)], outputs=[Port("y", n)])

    def output(self, t, s, u, params):
        return {"y": np.clip(u["u"], -self.limit, self.limit)}


class Integrator(Block):
    """``dx/dt = u``, ``y = x``; ``x0`` initial value. Ports: in ``u``, out ``y``; states n."""

    kind = "integrator"

    def __init__(self, n: int, x0=0.0):
        self.x0 = _vec(x0, n, "x0", "", nonneg=False)
        self._declare(inputs=[Port("u", n)], outputs=[Port("y", n)], nstates=n, feedthrough=())

    def initial_state(self, B, params):
        return State(np.tile(self.x0, (B, 1)), np.zeros((B, 0)))

    def output(self, t, s, u, params):
        return {"y": s.c}

    def derivative(self, t, s, u, params):
        return u["u"]


class UnitDelay(Block):
    """One-sample delay ``y_k = u_{k-1}`` at sample period ``period``. Ports: in ``u``, out ``y``."""

    kind = "delay"

    def __init__(self, n: int, period: float, initial=0.0):
        self.initial = _vec(initial, n, "initial", "", nonneg=False)
        self._declare(inputs=[Port("u", n)], outputs=[Port("y", n)], ndstates=n, period=period, feedthrough=())

    def initial_state(self, B, params):
        return State(np.zeros((B, 0)), np.tile(self.initial, (B, 1)))

    def output(self, t, s, u, params):
        return {"y": s.d}

    def update(self, t, s, u, params):
        return u["u"]


class Sampled(Block):
    """A continuous block run as a digital controller: inputs sampled every ``period``, its state
    advanced over the period with the inputs held (``substeps`` RK4 steps), outputs held (ZOH).

    Ports: those of the wrapped block. The wrapped block's continuous state becomes this block's
    discrete state.
    """

    kind = "sampled"

    def __init__(self, block: Block, period: float, substeps: int = 1):
        if block.ndstates or block.sample_periods():
            raise ConfigError("block", type(block).__name__, "", "Sampled wraps a purely continuous block")
        if not (isinstance(substeps, int) and substeps >= 1):
            raise ConfigError("substeps", substeps, "", "must be a positive integer")
        self.block = block
        self.substeps = substeps
        self.name = getattr(block, "name", type(block).__name__)
        self._declare(inputs=block.inputs, outputs=block.outputs, ndstates=block.nstates, period=period,
                      feedthrough=block.feedthrough)

    def _inner(self, s):
        return State(s.d, np.zeros((s.d.shape[0], 0)))

    def initial_state(self, B, params):
        s = self.block.initial_state(B, params)
        return State(np.zeros((B, 0)), s.c)

    def output(self, t, s, u, params):
        return self.block.output(t, self._inner(s), u, params)

    def update(self, t, s, u, params):
        x = s.d
        h = self.period / self.substeps
        z = np.zeros((x.shape[0], 0))
        f = self.block.derivative
        for i in range(self.substeps):
            ti = t + i * h
            k1 = f(ti, State(x, z), u, params)
            k2 = f(ti + h / 2, State(x + h / 2 * k1, z), u, params)
            k3 = f(ti + h / 2, State(x + h / 2 * k2, z), u, params)
            k4 = f(ti + h, State(x + h * k3, z), u, params)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    def step(self, t: float, x: np.ndarray, u: dict, params: dict | None = None):
        """One controller tick for a real-time loop: ``(outputs at t, state after the period)``."""
        params = params or {}
        s = State(np.zeros((x.shape[0], 0)), x)
        return self.output(t, s, u, params), self.update(t, s, u, params)


# ============================================================ chapter-5 control modules

class PID(Block):
    """PID (or I-PD) joint law with back-calculation anti-windup.

    Ports: in ``r, rd, q, qd (n)`` and, when ``kaw > 0``, ``u_applied (n)`` (the saturated command);
    out ``u (n)``; states ``n`` (the integral ``I`` of ``r - q``).

    ``form="pid"``: ``u = Kp (r - q) + Ki I + Kd (rd - qd)``; ``form="ipd"`` (thesis eq. 5.13, P and D on
    the output only): ``u = Ki I - Kp q - Kd qd``. ``dI/dt = (r - q) + k_aw (u_applied - u)``.
    """

    kind = "pid"

    def __init__(self, n: int, kp, ki, kd, form: str = "pid", kaw: float = 0.0):
        if form not in ("pid", "ipd"):
            raise ConfigError("form", repr(form), "", "must be 'pid' or 'ipd' (thesis eq. 5.13)")
        if not (np.isfinite(kaw) and kaw >= 0):
            raise ConfigError("kaw", float(kaw), "", "must be finite and non-negative")
        self.n, self.form, self.kaw = int(n), form, float(kaw)
        self.kp, self.ki, self.kd = _vec(kp, n, "kp", ""), _vec(ki, n, "ki", ""), _vec(kd, n, "kd", "")
        ins = [Port("r", n), Port("rd", n), Port("q", n), Port("qd", n)]
        if self.kaw > 0:
            ins.append(Port("u_applied", n))
        self._declare(inputs=ins, outputs=[Port("u", n)], nstates=n, feedthrough=("r", "rd", "q", "qd"))

    def _law(self, s, u):
        if self.form == "pid":
            return self.kp * (u["r"] - u["q"]) + self.ki * s.c + self.kd * (u["rd"] - u["qd"])
        return self.ki * s.c - self.kp * u["q"] - self.kd * u["qd"]

    def output(self, t, s, u, params):
        return {"u": self._law(s, u)}

    def derivative(self, t, s, u, params):
        d = u["r"] - u["q"]
        if self.kaw > 0:
            d = d + self.kaw * (u["u_applied"] - self._law(s, u))
        return d


class ReferenceModel(Block):
    """The ideal system ``qdd_m = u_m`` (double integrator), started at rest at ``q0``.

    Ports: in ``um (n)``; out ``qm, qdm (n)``; states ``2n``.
    """

    kind = "reference_model"

    def __init__(self, n: int, q0=0.0):
        self.n = int(n)
        self.q0 = _vec(q0, n, "q0", "rad", nonneg=False)
        self._declare(inputs=[Port("um", n)], outputs=[Port("qm", n), Port("qdm", n)], nstates=2 * n, feedthrough=())

    def initial_state(self, B, params):
        return State(np.tile(np.concatenate([self.q0, np.zeros(self.n)]), (B, 1)), np.zeros((B, 0)))

    def output(self, t, s, u, params):
        return {"qm": s.c[:, :self.n], "qdm": s.c[:, self.n:]}

    def derivative(self, t, s, u, params):
        return np.concatenate([s.c[:, self.n:], u["um"]], axis=1)


class ModelFollowing(Block):
    """Model-following error and its linear compensator.

    ``e = q - q_m``; ``y = -(ed + lambda e)`` drives the adaptation (errata 9); ``tau_fb = -F_p e - F_v ed``.
    Ports: in ``q, qd, qm, qdm (n)``; out ``y, tau_fb, e (n)``.
    """

    kind = "model_following"

    def __init__(self, n: int, lam, fp, fv):
        self.lam, self.fp, self.fv = _vec(lam, n, "lam", "1/s"), _vec(fp, n, "fp", "N m/rad"), _vec(fv, n, "fv", "N m s/rad")
        self._declare(inputs=[Port("q", n), Port("qd", n), Port("qm", n), Port("qdm", n)],
                      outputs=[Port("y", n), Port("tau_fb", n), Port("e", n)])

    def output(self, t, s, u, params):
        e = u["q"] - u["qm"]
        ed = u["qd"] - u["qdm"]
        return {"y": -(ed + self.lam * e), "tau_fb": -self.fp * e - self.fv * ed, "e": e}


class NonlinearCompensator(Block):
    """``tau_ff = W(q, qd, v, a) Theta_hat`` (Sadegh's bilinear Coriolis term, thesis eq. 5.61-5.65).

    Ports: in ``q, qd, v, a (n)``, ``theta (p)``; out ``tau (n)``. ``p = n(n+1)/2 + 3n``.
    """

    kind = "nonlinear_compensator"

    def __init__(self, n: int, gravity: float = 0.0, coulomb_eps: float = 1e-2):
        self.n, self.gravity, self.coulomb_eps = int(n), float(gravity), float(coulomb_eps)
        p = n_params(n)
        self._declare(inputs=[Port("q", n), Port("qd", n), Port("v", n), Port("a", n), Port("theta", p)],
                      outputs=[Port("tau", n)])

    def output(self, t, s, u, params):
        return {"tau": regressor_times_theta(self.n, self.gravity, self.coulomb_eps, _c(u["q"]), _c(u["qd"]),
                                             _c(u["v"]), _c(u["a"]), _c(u["theta"]))}


def _robust_options(blk, p: int, sigma, deadzone, lower, upper) -> list:
    """Validate and store issue 8's robust modifications on an adaptation-law block.

    ``sigma`` (1/s): leakage ``- sigma (theta - theta0)``. ``deadzone`` (rad): adaptation stops (the
    whole derivative, leakage included) while ``|e| < deadzone``, ``e = q - q_m`` the model-following
    error, read from the extra input ``e (n)``. ``lower``/``upper`` (length ``p``): projection onto the
    box; the derivative of an entry on (or beyond) a bound that points outward is set to zero. The
    entries tested are those of the extra input ``theta_proj (p)``, the projected estimate (wire the
    block's own ``theta`` to it for the continuous-time projection alone, or use :func:`projected`,
    which also clamps the estimate onto the box at every sample instant, as issue 8's engine does after
    every RK4 step). Returns the extra input ports.
    """
    if not (np.isfinite(sigma) and sigma >= 0):
        raise ConfigError("sigma", float(sigma), "1/s", "must be finite and non-negative")
    if not (np.isfinite(deadzone) and deadzone >= 0):
        raise ConfigError("deadzone", float(deadzone), "rad", "must be finite and non-negative")
    if (lower is None) != (upper is None):
        raise ConfigError("lower/upper", None, "", "projection needs both bounds")
    blk.sigma, blk.deadzone = float(sigma), float(deadzone)
    blk.lower = blk.upper = None
    extra = []
    if blk.deadzone > 0:
        extra.append(Port("e", blk.n))
    if lower is not None:
        lo = _vec(lower, p, "lower", "", nonneg=False, allow_inf=True)
        hi = _vec(upper, p, "upper", "", nonneg=False, allow_inf=True)
        bad = np.nonzero(~(lo <= hi))[0]
        if bad.size:
            raise ConfigError(f"lower[{bad[0]}]", float(lo[bad[0]]), "", f"exceeds upper {hi[bad[0]]:g}: swapped bounds?")
        out = np.nonzero((blk.theta0 < lo) | (blk.theta0 > hi))[0]
        if out.size:
            raise ConfigError(f"theta0[{out[0]}]", float(blk.theta0[out[0]]), "",
                              f"outside the projection box [{lo[out[0]]:g}, {hi[out[0]]:g}]")
        blk.lower, blk.upper = lo, hi
        extra.append(Port("theta_proj", p))
    return extra


def _robust_derivative(blk, d, s, u):
    # issue 8's order: leakage, then projection of the outward component, then the dead-zone freeze
    th = u["theta_proj"] if blk.lower is not None else s.c
    if blk.sigma:
        d = d - blk.sigma * (th - blk.theta0)
    if blk.lower is not None:
        d = np.where(((th >= blk.upper) & (d > 0)) | ((th <= blk.lower) & (d < 0)), 0.0, d)
    if blk.deadzone > 0:
        frozen = np.sqrt((u["e"] ** 2).sum(axis=1)) < blk.deadzone
        d = np.where(frozen[:, None], 0.0, d)
    return d


class ProjectionClamp(Block):
    """The discrete half of a projection: at each sample instant the estimate ``z + c`` is clamped
    onto ``[lower, upper]`` by the held correction ``c = clip(z + c_prev) - z``.

    Ports: in ``z (p)`` (the adaptation law's integrated state); out ``c (p)`` (held between instants).
    With ``period`` equal to the integration step this reproduces issue 8's clamp after every step.
    """

    kind = "projection_clamp"

    def __init__(self, lower, upper, period: float):
        self.lower = np.asarray(lower, dtype=float).reshape(-1)
        self.upper = np.asarray(upper, dtype=float).reshape(-1)
        p = self.lower.size
        self._declare(inputs=[Port("z", p)], outputs=[Port("c", p)], ndstates=p, period=period)

    def output(self, t, s, u, params):
        z = u["z"]
        return {"c": np.clip(z + s.d, self.lower, self.upper) - z}

    def update(self, t, s, u, params):
        return self.output(t, s, u, params)["c"]


def projected(law: Block, period: float, name: str = "adapt"):
    """An adaptation law with projection as a diagram: ``law`` (continuous projection of the outward
    derivative), :class:`ProjectionClamp` (the estimate clamped onto the box every ``period`` s) and
    ``theta = z + c``. Ports: those of ``law`` less ``theta_proj``; out ``theta``.
    """
    if getattr(law, "lower", None) is None:
        raise ConfigError("law", type(law).__name__, "", "has no projection box (give lower and upper)")
    p = law.output_port("theta").size
    b = DiagramBuilder(name)
    lw = b.add(law, "law")
    cl = b.add(ProjectionClamp(law.lower, law.upper, period), "clamp")
    add = b.add(Sum("++", p), "sum")
    b.connect(lw.out.theta, cl.inp.z)
    b.connect(lw.out.theta, add.inp.u0)
    b.connect(cl.out.c, add.inp.u1)
    b.connect(add.out.y, lw.inp.theta_proj)
    for port in law.inputs:
        if port.name != "theta_proj":
            b.export_input(getattr(lw.inp, port.name), port.name)
    b.export_output(add.out.y, "theta")
    return b.build()


class AdaptationLaw(Block):
    """``dTheta_hat/dt = Gamma W(q, qd, v, a)^T y - sigma (Theta_hat - Theta_0)``, ``Theta_hat(0) = Theta_0``.

    Ports: in ``q, qd, v, a, y (n)``; out ``theta (p)``; states ``p``. ``theta0`` may be overridden per
    scenario by ``params["theta0"]`` of shape ``(B, p)``. The robust options of issue 8's
    :class:`~robomech.control.controllers.Robustness` are those of :func:`_robust_options`
    (``deadzone`` adds the input ``e (n)``; ``lower``/``upper`` add ``theta_proj (p)``; see
    :func:`projected`).
    """

    kind = "adaptation_law"

    def __init__(self, n: int, gamma, theta0, gravity: float = 0.0, coulomb_eps: float = 1e-2, sigma: float = 0.0,
                 deadzone: float = 0.0, lower=None, upper=None):
        p = n_params(n)
        self.n, self.gravity, self.coulomb_eps = int(n), float(gravity), float(coulomb_eps)
        self.gamma = _vec(gamma, p, "gamma", "")
        self.theta0 = _vec(theta0, p, "theta0", "", nonneg=False)
        extra = _robust_options(self, p, sigma, deadzone, lower, upper)
        self._declare(inputs=[Port(x, n) for x in ("q", "qd", "v", "a", "y")] + extra, outputs=[Port("theta", p)],
                      nstates=p, feedthrough=())

    def initial_state(self, B, params):
        th0 = as_batch(params.get("theta0", self.theta0), B, self.theta0.size, "theta0")
        return State(th0, np.zeros((B, 0)))

    def output(self, t, s, u, params):
        return {"theta": s.c}

    def derivative(self, t, s, u, params):
        d = self.gamma * regressor_transpose_times(self.n, self.gravity, self.coulomb_eps, _c(u["q"]), _c(u["qd"]),
                                                   _c(u["v"]), _c(u["a"]), _c(u["y"]))
        if self.lower is None and not self.deadzone:
            if self.sigma:
                d = d - self.sigma * (s.c - self.theta0)
            return d
        return _robust_derivative(self, d, s, u)


class ArmPlant(Block):
    """A planar arm ``M(q) qdd + c + g + f = tau`` (:class:`~robomech.control.plants.PlanarArm`),
    optionally with reflected motor inertia ``armature`` added to the diagonal of ``M``.

    Ports: in ``tau (n)`` (N m); out ``q, qd (n)``; states ``2n``. ``params["payload"]`` (kg, ``(B,)``)
    overrides the arm's payload per scenario.
    """

    kind = "arm_plant"

    def __init__(self, arm: PlanarArm, q0=0.0, armature=0.0):
        if arm.payload.ndim != 0:
            raise ConfigError("arm.payload", list(arm.payload.shape), "", "give one arm; vary payload via params")
        self.arm = arm
        n = arm.n
        self.n = n
        self.q0 = _vec(q0, n, "q0", "rad", nonneg=False)
        self.armature = _vec(armature, n, "armature", "kg m^2")
        self._th0 = np.ascontiguousarray(arm.theta(), dtype=float)
        self._th_empty = arm.theta(0.0)
        self._dth = arm.theta(1.0) - self._th_empty
        self._declare(inputs=[Port("tau", n)], outputs=[Port("q", n), Port("qd", n)], nstates=2 * n, feedthrough=())

    def initial_state(self, B, params):
        return State(np.tile(np.concatenate([self.q0, np.zeros(self.n)]), (B, 1)), np.zeros((B, 0)))

    def theta(self, B, params) -> np.ndarray:
        """``Theta`` per scenario, ``(B, p)`` (linear in the payload: ``Theta_0 + m_p dTheta``)."""
        pay = params.get("payload")
        if pay is None:
            return np.ascontiguousarray(np.broadcast_to(self._th0, (B, self._th0.size)))
        pay = np.broadcast_to(np.asarray(pay, dtype=float), (B,))
        return self._th_empty[None, :] + pay[:, None] * self._dth[None, :]

    def output(self, t, s, u, params):
        return {"q": s.c[:, :self.n], "qd": s.c[:, self.n:]}

    def acceleration(self, q, qd, tau, theta):
        """``qdd = (M + diag(armature))^-1 (tau - c - g - f)`` batched."""
        return arm_acceleration(self.n, _c(theta), self.arm.gravity, self.arm.coulomb_eps, _c(self.armature),
                                _c(q), _c(qd), _c(tau))

    def derivative(self, t, s, u, params):
        q, qd = s.c[:, :self.n], s.c[:, self.n:]
        return np.concatenate([qd, self.acceleration(q, qd, u["tau"], self.theta(q.shape[0], params))], axis=1)


# ============================================================ assembled controllers

def pid_controller(n: int, kp, ki, kd, tau_max=np.inf, kaw: float | None = None, name: str = "pid"):
    """The PID controller of Fig. 5.1 as a diagram: inputs ``r, rd, q, qd``, output ``tau``.

    ``kaw`` defaults (as in :class:`robomech.control.controllers.PID`) to ``1/max(kp)`` when a torque
    limit is finite, else 0.
    """
    lim = _vec(tau_max, n, "tau_max", "N m", allow_inf=True)
    kpv = _vec(kp, n, "kp", "N m/rad")
    if kaw is None:
        kaw = 1.0 / max(kpv.max(), 1e-12) if np.isfinite(lim).any() else 0.0
    b = DiagramBuilder(name)
    pid = b.add(PID(n, kp, ki, kd, "pid", kaw), "pid")
    sat = b.add(Saturation(lim, n), "sat")
    b.connect(pid.out.u, sat.inp.u)
    if kaw > 0:
        b.connect(sat.out.y, pid.inp.u_applied)
    for x in ("r", "rd", "q", "qd"):
        b.export_input(getattr(pid.inp, x), x)
    b.export_output(sat.out.y, "tau")
    return b.build()


def adaptive_controller(n: int, *, kp, ki, kd, fp, fv, lam, gamma, theta0, q0=0.0, outer: str = "pid",
                        gravity: float = 0.0, coulomb_eps: float = 1e-2, tau_max=np.inf, sigma: float = 0.0,
                        name: str | None = None, deadzone: float = 0.0, lower=None, upper=None,
                        projection_period: float | None = None):
    """Sadegh's improved MRAC (``outer="ipd"``, Fig. 5.3) or the PID+MRAC hybrid (``outer="pid"``, Fig. 5.5).

    Blocks: ``outer`` (law on the plant), ``model_outer`` (the same law on the reference model's own
    states), ``model`` (reference model), ``follow`` (model-following compensator), ``ncomp`` (nonlinear
    compensator ``W Theta_hat``), ``adapt`` (adaptation law), ``sum``, ``sat``. Inputs ``r, rd, q, qd``;
    output ``tau``. ``theta0`` is the initial estimate (length ``n(n+1)/2 + 3n``). ``deadzone``,
    ``lower``/``upper`` and ``projection_period`` as in :func:`horowitz_controller`.
    """
    law = AdaptationLaw(n, gamma, theta0, gravity, coulomb_eps, sigma, deadzone, lower, upper)
    return _model_following_controller(
        n, name or ("hybrid" if outer == "pid" else "improved_mrac"), kp, ki, kd, fp, fv, lam, q0, outer, tau_max,
        NonlinearCompensator(n, gravity, coulomb_eps), law, lower, deadzone, projection_period)


def hybrid_controller(n: int, **kw):
    """The PID+MRAC hybrid of Fig. 5.5 (``adaptive_controller(outer="pid")``)."""
    return adaptive_controller(n, outer="pid", **kw)


def mrac_controller(n: int, **kw):
    """Sadegh's improved MRAC with the thesis's I-PD outer law (``adaptive_controller(outer="ipd")``)."""
    return adaptive_controller(n, outer="ipd", **kw)



# ============================================================ Horowitz MRAC (thesis eq. 5.13, 5.23, 5.57-5.60)

def n_horowitz(n: int) -> int:
    """Estimates of Horowitz's MRAC: ``n(n+1)/2`` entries of ``Mhat`` and ``n * n(n+1)/2`` of ``Nhat``."""
    na = n * (n + 1) // 2
    return na + n * na


def _pairs(n):
    return np.triu_indices(n)


class HorowitzCompensator(Block):
    """Horowitz's nonlinear compensator ``tau = Mhat u + Vhat``, ``Vhat_i = sum_{j<=k} nhat_ijk qd_j qd_k``.

    ``theta`` holds the upper triangle of the symmetric ``Mhat`` (row-major) followed by ``nhat_ijk``
    (``i`` outer, then ``j <= k``), as issue 8's :class:`~robomech.control.controllers.HorowitzMRAC`.
    Ports: in ``qd, a (n)`` (``a`` the outer acceleration law ``u``), ``theta (n_horowitz(n))``;
    out ``tau (n)``.
    """

    kind = "horowitz_compensator"

    def __init__(self, n: int):
        self.n = int(n)
        self._declare(inputs=[Port("qd", n), Port("a", n), Port("theta", n_horowitz(n))], outputs=[Port("tau", n)])

    def output(self, t, s, u, params):
        n = self.n
        na = n * (n + 1) // 2
        th, a = u["theta"], u["a"]
        j, k = _pairs(n)
        Mh = np.zeros((th.shape[0], n, n))
        Mh[:, j, k] = th[:, :na]
        Mh[:, k, j] = th[:, :na]
        qq = u["qd"][:, j] * u["qd"][:, k]
        N = th[:, na:].reshape(-1, n, na)
        return {"tau": np.einsum("bij,bj->bi", Mh, a) + np.einsum("bic,bc->bi", N, qq)}


class HorowitzAdaptationLaw(Block):
    """Horowitz's adaptation law (thesis eq. 5.57-5.60, each quadratic coefficient on its own):
    ``d mhat_jj = k_m y_j u_j``, ``d mhat_jk = k_m (y_j u_k + y_k u_j)``, ``d nhat_ijk = k_n y_i qd_j qd_k``,
    with the robust options of :func:`_robust_options`.

    Ports: in ``qd, a, y (n)`` (``a`` the outer law ``u``, ``y`` the model-following compensator output),
    plus ``e`` / ``theta_proj`` for the dead-zone / projection; out ``theta (n_horowitz(n))``; states
    as many. ``theta0`` is the initial estimate (see :class:`HorowitzCompensator` for the layout).
    """

    kind = "horowitz_adaptation_law"

    def __init__(self, n: int, km: float, kn: float, theta0, sigma: float = 0.0, deadzone: float = 0.0,
                 lower=None, upper=None):
        self.n = int(n)
        ph = n_horowitz(n)
        na = n * (n + 1) // 2
        for nm, v in (("km", km), ("kn", kn)):
            if not (np.isfinite(v) and v >= 0):
                raise ConfigError(nm, float(v), "", "must be finite and non-negative")
        g = np.empty(ph)
        g[:na], g[na:] = km, kn
        g.setflags(write=False)
        self.km, self.kn, self.gamma = float(km), float(kn), g
        self.theta0 = _vec(theta0, ph, "theta0", "", nonneg=False)
        extra = _robust_options(self, ph, sigma, deadzone, lower, upper)
        self._declare(inputs=[Port("qd", n), Port("a", n), Port("y", n)] + extra, outputs=[Port("theta", ph)],
                      nstates=ph, feedthrough=())

    def initial_state(self, B, params):
        th0 = as_batch(params.get("theta0", self.theta0), B, self.theta0.size, "theta0")
        return State(th0, np.zeros((B, 0)))

    def output(self, t, s, u, params):
        return {"theta": s.c}

    def derivative(self, t, s, u, params):
        n = self.n
        y, a, qd = u["y"], u["a"], u["qd"]
        j, k = _pairs(n)
        dm = y[:, j] * a[:, k] + np.where(j == k, 0.0, 1.0) * y[:, k] * a[:, j]
        qq = qd[:, j] * qd[:, k]
        dn = (y[:, :, None] * qq[:, None, :]).reshape(y.shape[0], -1)
        d = self.gamma * np.concatenate([dm, dn], axis=1)
        return _robust_derivative(self, d, s, u)


def horowitz_controller(n: int, *, kp, ki, kd, fp, fv, lam, km, kn, theta0, q0=0.0, outer: str = "ipd",
                        tau_max=np.inf, sigma: float = 0.0, deadzone: float = 0.0, lower=None, upper=None,
                        projection_period: float | None = None, name: str | None = None):
    """Horowitz's MRAC of thesis chapter 5 (``outer="ipd"``, eq. 5.13) or the 1-DOF PID+MRAC hybrid
    (``outer="pid"``) as a diagram; inputs ``r, rd, q, qd``, output ``tau``.

    Blocks: ``outer``, ``model_outer``, ``model``, ``follow`` (as :func:`adaptive_controller`),
    ``ncomp`` (:class:`HorowitzCompensator`), ``adapt`` (:class:`HorowitzAdaptationLaw`, or with
    ``lower``/``upper`` the :func:`projected` diagram of it, clamped every ``projection_period`` s;
    ``projection_period=None`` keeps only the continuous-time projection), ``sum``, ``sat``.
    """
    law = HorowitzAdaptationLaw(n, km, kn, theta0, sigma, deadzone, lower, upper)
    return _model_following_controller(
        n, name or ("hybrid" if outer == "pid" else "mrac"), kp, ki, kd, fp, fv, lam, q0, outer, tau_max,
        HorowitzCompensator(n), law, lower, deadzone, projection_period)


def _model_following_controller(n, name, kp, ki, kd, fp, fv, lam, q0, outer, tau_max, compensator, law,
                                lower, deadzone, projection_period):
    """The MRAC diagram shared by Horowitz's and Sadegh's laws (Figs 5.2-5.5).

    The compensator and adaptation law differ in which signals they read: the wiring follows their
    declared ports (``v``: the reference model's velocity, ``q``/``qd``: the plant's state).
    """
    b = DiagramBuilder(name)
    outer_b = b.add(PID(n, kp, ki, kd, outer), "outer")
    model_outer = b.add(PID(n, kp, ki, kd, outer), "model_outer")
    model = b.add(ReferenceModel(n, q0), "model")
    follow = b.add(ModelFollowing(n, lam, fp, fv), "follow")
    ncomp = b.add(compensator, "ncomp")
    self_wired = lower is not None and projection_period is None
    adapt = b.add(projected(law, projection_period) if lower is not None and not self_wired else law, "adapt")
    add = b.add(Sum("++", n), "sum")
    sat = b.add(Saturation(_vec(tau_max, n, "tau_max", "N m", allow_inf=True), n), "sat")
    b.connect(model.out.qm, model_outer.inp.q)
    b.connect(model.out.qdm, model_outer.inp.qd)
    b.connect(model_outer.out.u, model.inp.um)
    b.connect(model.out.qm, follow.inp.qm)
    b.connect(model.out.qdm, follow.inp.qdm)
    for blk in (ncomp, adapt):
        if "v" in blk.inp.__dict__:
            b.connect(model.out.qdm, blk.inp.v)
        b.connect(outer_b.out.u, blk.inp.a)
    b.connect(follow.out.y, adapt.inp.y)
    if deadzone > 0:
        b.connect(follow.out.e, adapt.inp.e)
    if self_wired:
        b.connect(adapt.out.theta, adapt.inp.theta_proj)
    b.connect(adapt.out.theta, ncomp.inp.theta)
    b.connect(ncomp.out.tau, add.inp.u0)
    b.connect(follow.out.tau_fb, add.inp.u1)
    b.connect(add.out.y, sat.inp.u)
    for x in ("r", "rd"):
        b.export_input(getattr(outer_b.inp, x), x)
        b.export_input(getattr(model_outer.inp, x), x)
    for blk in (outer_b, follow, ncomp, adapt):
        for x in ("q", "qd"):
            if x in blk.inp.__dict__:
                b.export_input(getattr(blk.inp, x), x)
    b.export_output(sat.out.y, "tau")
    return b.build()


# ============================================================ computed torque (the true-model baseline)

class InverseDynamics(Block):
    """The arm's inverse dynamics ``tau = M(q) a + c(q, qd) + g(q) + f(qd)`` (the computed-torque
    compensator, with the model of ``arm``; ``armature`` adds reflected motor inertia to ``M``).

    Ports: in ``q, qd, a (n)``; out ``tau (n)``. ``params["payload"]`` (kg, ``(B,)``) sets the model's
    payload per scenario, as :class:`ArmPlant`'s does.
    """

    kind = "inverse_dynamics"

    def __init__(self, arm: PlanarArm, armature=0.0):
        self._model = ArmPlant(arm, armature=armature)
        self.arm, self.n = arm, arm.n
        self.armature = self._model.armature
        self._declare(inputs=[Port("q", arm.n), Port("qd", arm.n), Port("a", arm.n)], outputs=[Port("tau", arm.n)])

    def output(self, t, s, u, params):
        q, a = _c(u["q"]), _c(u["a"])
        tau = inverse_dynamics(self.n, _c(self._model.theta(q.shape[0], params)), self.arm.gravity,
                               self.arm.coulomb_eps, q, _c(u["qd"]), a)
        return {"tau": tau + self.armature * a if self.armature.any() else tau}


def computed_torque_controller(arm: PlanarArm, kp, ki, kd, tau_max=np.inf, name: str = "computed_torque"):
    """Computed torque ``tau = M(q) (rdd + Kp e + Ki I + Kd ed) + N(q, qd)`` as a diagram (issue 8's
    :class:`~robomech.control.controllers.ComputedTorque`: gains in 1/s^2, 1/s^3, 1/s; no anti-windup).

    Blocks ``pid`` (:class:`PID`, ``form="pid"``), ``acc`` (``rdd + u``), ``ctm``
    (:class:`InverseDynamics` of ``arm``), ``sat``. Inputs ``r, rd, rdd, q, qd``; output ``tau``.
    """
    n = arm.n
    b = DiagramBuilder(name)
    pid = b.add(PID(n, kp, ki, kd, "pid"), "pid")
    acc = b.add(Sum("++", n), "acc")
    ctm = b.add(InverseDynamics(arm), "ctm")
    sat = b.add(Saturation(_vec(tau_max, n, "tau_max", "N m", allow_inf=True), n), "sat")
    b.connect(pid.out.u, acc.inp.u1)
    b.connect(acc.out.y, ctm.inp.a)
    b.connect(ctm.out.tau, sat.inp.u)
    for blk, x in ((pid, "r"), (pid, "rd"), (pid, "q"), (ctm, "q"), (pid, "qd"), (ctm, "qd")):
        b.export_input(getattr(blk.inp, x), x)
    b.export_input(acc.inp.u0, "rdd")
    b.export_output(sat.out.y, "tau")
    return b.build()


def closed_loop(controller: Block, plant: Block, reference: Block, name: str = "closed_loop"):
    """Reference -> controller -> plant, with the plant's ``q, qd`` fed back (a closed diagram); a
    controller with an input ``rdd`` (computed torque) also gets the reference acceleration."""
    b = DiagramBuilder(name)
    ref = b.add(reference, "ref")
    ctrl = b.add(controller, "ctrl")
    pl = b.add(plant, "plant")
    b.connect(ref.out.r, ctrl.inp.r)
    b.connect(ref.out.rd, ctrl.inp.rd)
    if any(p.name == "rdd" for p in controller.inputs):
        b.connect(ref.out.rdd, ctrl.inp.rdd)
    b.connect(pl.out.q, ctrl.inp.q)
    b.connect(pl.out.qd, ctrl.inp.qd)
    b.connect(ctrl.out.tau, pl.inp.tau)
    return b.build()


def _robust_kw(controller, projection_period):
    rob = controller.robustness
    if rob is None:
        return {}
    kw = {"sigma": rob.sigma, "deadzone": rob.deadzone}
    if rob.projection:
        if projection_period is None:
            raise ConfigError("projection_period", None, "s", "issue 8's engine clamps the estimate onto the "
                              "projection box after every RK4 step: give the integration step dt")
        kw.update(lower=rob.lower, upper=rob.upper, projection_period=projection_period)
    return kw


def from_issue8(controller, arm: PlanarArm, q0=0.0, projection_period: float | None = None):
    """The diagram of one of issue 8's controller records (``PID``, ``ComputedTorque`` (its model: ``arm``,
    payload included), ``HorowitzMRAC`` (the MRAC and the 1-DOF hybrid), ``SadeghMRAC`` (the improved
    MRAC and the n-DOF hybrid)), robust options included.

    A :class:`~robomech.control.controllers.Robustness` with projection needs ``projection_period``,
    the integration step of the run (issue 8's engine clamps after every step). Raises
    :class:`ConfigError` for the other laws (they are not assembled from blocks here).
    """
    from robomech.control import controllers as C

    n = arm.n
    if isinstance(controller, C.PID):
        return pid_controller(n, controller.kp, controller.ki, controller.kd, controller.tau_max, controller.kaw)
    if isinstance(controller, C.ComputedTorque):
        return computed_torque_controller(arm, controller.kp, controller.ki, controller.kd, controller.tau_max,
                                          name=controller.name.replace("-", "_"))
    if isinstance(controller, C.HorowitzMRAC):
        return horowitz_controller(n, kp=controller.kp, ki=controller.ki, kd=controller.kd, fp=controller.fp,
                                   fv=controller.fv, lam=controller.lam, km=controller.km, kn=controller.kn,
                                   theta0=controller.initial_estimate(arm), q0=q0, outer=controller.outer,
                                   tau_max=controller.tau_max, name=controller.name.replace("-", "_"),
                                   **_robust_kw(controller, projection_period))
    if isinstance(controller, C.SadeghMRAC):
        if controller.theta0 is not None:
            th0 = np.asarray(controller.theta0, float).reshape(-1)
        elif controller.nominal is not None:
            th0 = np.asarray(controller.nominal.theta(), float).reshape(-1)
        else:
            th0 = np.zeros(n_params(n))
        return adaptive_controller(n, kp=controller.kp, ki=controller.ki, kd=controller.kd, fp=controller.fp,
                                   fv=controller.fv, lam=controller.lam, gamma=controller.gamma, theta0=th0, q0=q0,
                                   outer=controller.outer, gravity=arm.gravity, coulomb_eps=arm.coulomb_eps,
                                   tau_max=controller.tau_max, name=controller.name.replace("-", "_"),
                                   **_robust_kw(controller, projection_period))
    raise ConfigError("controller", type(controller).__name__, "",
                      "only PID, ComputedTorque, HorowitzMRAC and SadeghMRAC/hybrid have block diagrams")
