"""Adaptive-step integration of a block diagram over the whole batch (``simulate(..., method="RK45")``).

The continuous state of all ``B`` scenarios is stacked into one vector of ``B * nstates`` numbers and
integrated by ONE of SciPy's explicit Runge-Kutta solvers (``RK23``, ``RK45``, ``DOP853``: the
:class:`scipy.integrate.OdeSolver` classes that :func:`scipy.integrate.solve_ivp` drives), so every
solver evaluation evaluates the diagram once for the whole batch. The solver is stepped here the way
``solve_ivp`` steps it (``step()`` until finished; the recording times inside each accepted step from
its ``dense_output()``, as ``solve_ivp``'s ``t_eval``), which also gives the exact state at the end of
each interval between sample instants, a check of every accepted state, and a budget of evaluations.

Shared steps. All scenarios take the same steps. The error of a step is measured per scenario (the
RMS over that scenario's states, as ``solve_ivp`` measures one system) and the step is accepted only
when the worst scenario passes, so each scenario meets ``rtol``/``atol`` at every step as it would
alone (SciPy's own norm, an RMS over the whole stacked vector, would let one scenario's error be
up to ``sqrt(B)`` times the tolerance when the others are smooth). With ``B = 1`` this is exactly
SciPy's solver: the same steps and the same numbers as ``solve_ivp`` (and python-control's
``input_output_response``, which calls it) on the same system and tolerances. The first step is
chosen by SciPy's rule from the whole batch (or given as ``first_step``).

Sample instants. A diagram with sampled blocks (discrete states, held outputs) is integrated from
one sample instant to the next (a fresh solver per interval: the held signals jump there); at each
instant the discrete update runs first, as in the fixed-step RK4 route. The recording times are the
multiples of ``dt * record_every`` (``dt`` is only the time grid here: sample periods must be
multiples of it, as under RK4).
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from robomech.core.errors import BudgetExceededError, ConfigError, IntegrationError

METHODS = ("rk4", "RK23", "RK45", "DOP853")
MAX_EVALUATIONS = 10_000_000
"""At most this many evaluations of the diagram's derivative in one adaptive run (all intervals)."""
DEFAULT_RTOL, DEFAULT_ATOL = 1e-3, 1e-6   # solve_ivp's (and so python-control's) defaults
_EPS = np.finfo(float).eps


def check_options(method, rtol, atol, max_step, first_step) -> tuple:
    """Validate the integrator options of :func:`~robomech.control.blocks.engine.simulate`.

    Returns ``(method, rtol, atol, max_step, first_step)`` with the adaptive defaults filled in.
    Raises :class:`ConfigError` naming the option, its value and the rule.
    """
    if not isinstance(method, str) or method not in METHODS:
        raise ConfigError("method", method, "", f"must be one of {', '.join(METHODS)} ('rk4': fixed step dt; "
                          "the others: scipy's adaptive explicit Runge-Kutta solvers)")
    given = {"rtol": rtol, "atol": atol, "max_step": max_step, "first_step": first_step}
    if method == "rk4":
        for nm, v in given.items():
            if v is not None:
                raise ConfigError(nm, v, "", "applies to the adaptive methods (RK23, RK45, DOP853) only; "
                                  "method='rk4' integrates with the fixed step dt")
        return method, None, None, None, None

    def real(nm, v, unit, ok, rule):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or math.isnan(v) or not ok(float(v)):
            raise ConfigError(nm, v, unit, rule)
        return float(v)

    rtol = real("rtol", DEFAULT_RTOL if rtol is None else rtol, "", lambda v: 100 * _EPS <= v < 1,
                f"must be a number in [{100 * _EPS:.3g}, 1) (scipy's floor is 100 machine epsilons)")
    atol = real("atol", DEFAULT_ATOL if atol is None else atol, "", lambda v: 0 < v < math.inf,
                "must be positive and finite (one absolute tolerance for every state)")
    max_step = real("max_step", math.inf if max_step is None else max_step, "s", lambda v: v > 0,
                    "must be positive (inf: no limit)")
    if first_step is not None:
        first_step = real("first_step", first_step, "s", lambda v: 0 < v < math.inf, "must be positive and finite")
    return method, rtol, atol, max_step, first_step


def solver_class(method: str, B: int):
    """SciPy's solver class for ``method``; for ``B > 1`` a subclass whose step error is the worst
    scenario's (see the module docstring)."""
    from scipy.integrate import DOP853, RK23, RK45

    base = {"RK23": RK23, "RK45": RK45, "DOP853": DOP853}[method]
    if B == 1:
        return base
    if method == "DOP853":
        def error_norm(self, K, h, scale):
            # scipy's DOP853 norm (fifth- and third-order estimates combined), per scenario
            e5 = np.sum((np.dot(K.T, self.E5) / scale).reshape(B, -1) ** 2, axis=1)
            e3 = np.sum((np.dot(K.T, self.E3) / scale).reshape(B, -1) ** 2, axis=1)
            den = e5 + 0.01 * e3
            ok = den > 0
            r = np.zeros(B)
            r[ok] = np.abs(h) * e5[ok] / np.sqrt(den[ok] * (scale.size // B))
            return float(r.max())
    else:
        def error_norm(self, K, h, scale):
            e = (self._estimate_error(K, h) / scale).reshape(B, -1)
            return float(np.sqrt(np.mean(e * e, axis=1)).max())
    if not callable(getattr(base, "_estimate_error_norm", None)):   # pragma: no cover - scipy internals moved
        raise IntegrationError(0.0, method, 0.0, 0.0, "this scipy has no RungeKutta._estimate_error_norm to "
                               "measure the error per scenario")
    return type(f"Batched{method}", (base,), {"_estimate_error_norm": error_norm})


def integrate(fun, c0, t0: float, t1: float, t_rec: np.ndarray, opts: tuple, budget: list, check_state):
    """Integrate ``dc/dt = fun(t, c)`` (``c`` of shape ``(B, n)``) from ``t0`` to ``t1`` with one solver.

    Returns ``(c(t1), c at t_rec (len(t_rec), B, n))``; ``t_rec`` sorted, inside ``[t0, t1]``.
    ``budget`` is ``[evaluations left]`` (decremented); ``check_state(t, c)`` raises on a diverged
    accepted state. Raises :class:`IntegrationError` when the solver fails (step size too small) and
    :class:`BudgetExceededError` past :data:`MAX_EVALUATIONS`.
    """
    method, rtol, atol, max_step, first_step = opts
    B, n = c0.shape
    kw = {"rtol": rtol, "atol": atol, "max_step": max_step}
    if first_step is not None:
        kw["first_step"] = min(first_step, t1 - t0)

    def rhs(t, y):
        if budget[0] <= 0:
            raise BudgetExceededError("simulate: derivative evaluations", MAX_EVALUATIONS + 1, MAX_EVALUATIONS)
        budget[0] -= 1
        return fun(t, y.reshape(B, n)).reshape(-1)

    solver = solver_class(method, B)(rhs, t0, c0.reshape(-1).copy(), t1, **kw)
    out = np.empty((len(t_rec), B, n))
    j = 0
    while True:
        msg = solver.step()
        if solver.status == "failed":
            raise IntegrationError(float(solver.t), method, rtol, atol, msg or "step failed")
        check_state(float(solver.t), solver.y.reshape(B, n))
        if j < len(t_rec) and t_rec[j] <= solver.t:
            jn = int(np.searchsorted(t_rec, solver.t, side="right"))
            out[j:jn] = solver.dense_output()(t_rec[j:jn]).T.reshape(jn - j, B, n)
            j = jn
        if solver.status == "finished":
            break
    return solver.y.reshape(B, n).copy(), out


def run(ctx, c, d, t_end: float, dt: float, nsteps: int, record_every: int, periods, opts):
    """The adaptive route of :func:`~robomech.control.blocks.engine.simulate`: returns ``(c, d)`` at
    ``t_end``, ``ctx.record(i, t, c, d)`` having been called at every recording time.

    ``ctx`` provides ``derivative(t, c, d)``, ``update(t, c, d) -> d``, ``record(i, t, c, d)``,
    ``check_state(t, c)`` (accepted states) and ``check_derivative(t, c, dc)`` (non-finite values).
    """
    from robomech.control.blocks.framework import is_hit

    ms = sorted({int(round(p / dt)) for p in periods})   # sample periods in grid steps (checked to divide)
    n = c.shape[1]
    budget = [MAX_EVALUATIONS]
    k = 0
    while True:
        t = k * dt
        if periods and any(is_hit(t, p) for p in periods):
            d = ctx.update(t, c, d)
        if k == nsteps:   # the end: updated first and recorded after, as under RK4
            if k % record_every == 0:
                ctx.record(k // record_every, t, c, d)
            return c, d
        kn = min([nsteps] + [(k // m + 1) * m for m in ms])      # the next sample instant, or the end
        i0, i1 = -(-k // record_every), -(-kn // record_every)   # records at k <= i * record_every < kn
        t_rec = np.arange(i0, i1) * dt * record_every            # as DiagramResult.t
        dk = d

        def fun(tt, cc, dk=dk):
            dc = ctx.derivative(tt, cc, dk)
            ctx.check_derivative(tt, cc, dc)
            return dc

        if n:
            c1, cs = integrate(fun, c, t, kn * dt, t_rec, opts, budget, ctx.check_state)
        else:
            c1, cs = c, np.broadcast_to(c, (len(t_rec),) + c.shape)
        for i, tr, ci in zip(range(i0, i1), t_rec, cs):
            ctx.record(i, float(tr), ci, d)
        c = c1
        k = kn
