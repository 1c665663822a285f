"""Gain tuning under one protocol for every controller (the fair comparison of thesis 5.4).

Protocol (:func:`tune`): each controller family has a small vector of gains searched in log10
space by SciPy's ``differential_evolution`` (same seed, population, iterations and bounds for
every family), minimising the same cost, the normalised ITAE ``sum_j int t |r_j - q_j| dt /
|step_j|`` of a step response at the **nominal** payload, under the same actuator torque limit.
Each generation is one batched simulation (``vectorized=True``). A diverged candidate costs
``1e6``. The tuned gains are then evaluated across all payloads by the caller.

:func:`tune` runs the numba kernels (planar arms with on-line CoMs, Step/Quintic/Sine);
:func:`tune_arm` runs the same protocol on any arm of :mod:`robomech.control.robots` (URDF, MJCF, DH,
:class:`~robomech.control.robots.planar.ShapedPlanarArm`) and any reference, the whole population of a
generation in one :func:`robomech.control.robots.sim.simulate_arm` call. Both share :func:`search`
(the DE driver) and bound the work: at most :data:`MAX_TUNE_STEPS` scenario-steps
(``max(5, popsize x gains) x (maxiter + 1) x t_end / dt``).

Families and their gains (``m_j`` = diagonal of the nominal ``M(0)``, so that PID torques and the
acceleration-level gains of the model-based laws are on one scale):

=================  =====================================================================
``pid``            ``kp, ki, kd``: ``tau = m (kp e + ki int e + kd ed)``
``mrac``           ``kp, ki, kd, gamma, F``: Horowitz MRAC, outer I-PD law, ``F_p = F m kp``,
                   ``F_v = F m kd``, compensator zero ``lambda = kp / kd``, ``k_m = k_n = gamma``
``hybrid``         as ``mrac`` with the PID outer law (Horowitz for 1 DOF, Sadegh for more)
``improved-mrac``  as ``mrac`` with Sadegh's structure (``Gamma = gamma``)
``slotine-li``     ``lam, kd, gamma``: ``K_D = m kd``
``dcal``           ``kp, kd, lam, gamma``: ``K_p = m kp``, ``K_d = m kd``
``computed-torque`` ``kp, ki, kd`` (true model, the reference ideal)
=================  =====================================================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robomech.control.controllers import (DCAL, PID, ComputedTorque, HorowitzMRAC, SadeghMRAC, SlotineLi,
                                          hybrid)
from robomech.control.sim.batch import Scenario, simulate
from robomech.core.errors import ConfigError

FAMILIES = {
    "pid": ("kp", "ki", "kd"),
    "mrac": ("kp", "ki", "kd", "gamma", "F"),
    "hybrid": ("kp", "ki", "kd", "gamma", "F"),
    "improved-mrac": ("kp", "ki", "kd", "gamma", "F"),
    "slotine-li": ("lam", "kd", "gamma"),
    "dcal": ("kp", "kd", "lam", "gamma"),
    "computed-torque": ("kp", "ki", "kd"),
}

#: default log10 search box per gain name
LOG_BOUNDS = {"kp": (-1.0, 2.0), "ki": (-2.0, 2.0), "kd": (-1.0, 1.5), "gamma": (-2.0, 2.0), "F": (-1.0, 1.0),
              "lam": (-1.0, 1.5)}


def build(family: str, gains: dict, nominal, tau_max=np.inf, robustness=None):
    """A controller of ``family`` from its (linear, not log) ``gains`` for the nominal arm ``nominal``."""
    if family not in FAMILIES:
        raise ConfigError("family", family, "", f"unknown; known: {', '.join(FAMILIES)}")
    missing = [k for k in FAMILIES[family] if k not in gains]
    if missing:
        raise ConfigError(f"gains.{missing[0]}", None, "", f"required by family {family}")
    n = nominal.n
    m = np.diag(nominal.mass_matrix(np.zeros(n)))
    g = gains
    if family == "pid":
        return PID(kp=m * g["kp"], ki=m * g["ki"], kd=m * g["kd"], tau_max=tau_max, name="PID")
    if family == "computed-torque":
        return ComputedTorque(kp=g["kp"], ki=g["ki"], kd=g["kd"], tau_max=tau_max)
    if family in ("mrac", "hybrid", "improved-mrac"):
        common = dict(kp=g["kp"], ki=g["ki"], kd=g["kd"], fp=g["F"] * m * g["kp"], fv=g["F"] * m * g["kd"],
                      lam=g["kp"] / g["kd"], nominal=nominal, robustness=robustness, tau_max=tau_max)
        if family == "mrac":
            return HorowitzMRAC(km=g["gamma"], kn=g["gamma"], name="MRAC", **common)
        if family == "improved-mrac":
            return SadeghMRAC(gamma=g["gamma"], name="improved-MRAC", **common)
        if n == 1:
            return hybrid(1, km=g["gamma"], kn=g["gamma"], **common)
        return hybrid(n, gamma=g["gamma"], **common)
    if family == "slotine-li":
        return SlotineLi(lam=g["lam"], kd=m * g["kd"], gamma=g["gamma"], nominal=nominal, robustness=robustness,
                         tau_max=tau_max)
    return DCAL(kp=m * g["kp"], kd=m * g["kd"], lam=g["lam"], gamma=g["gamma"], nominal=nominal,
                robustness=robustness, tau_max=tau_max)


def itae_cost(res) -> np.ndarray:
    """Normalised ITAE per scenario; 1e6 for diverged scenarios."""
    from robomech.control.metrics import itae

    step = np.maximum(np.abs(res.r[:, -1, :] - res.q[:, 0, :]), 1e-3)
    c = (itae(res.t, res.q, res.r) / step).sum(axis=1)
    c = np.where(res.diverged | ~np.isfinite(c), 1e6, c)
    return c


@dataclass(frozen=True)
class TuneResult:
    """Outcome of :func:`tune`: best gains (linear), their cost, evaluations and the protocol."""

    family: str
    gains: dict
    cost: float
    evaluations: int
    protocol: dict


#: the most scenario-steps one tuning may simulate: max(5, popsize x gains) x (maxiter + 1) x round(t_end / dt)
MAX_TUNE_STEPS = 50_000_000


def _check_budget(n_gains: int, *, t_end: float, dt: float, maxiter: int, popsize: int) -> int:
    """The scenario-steps of one tuning run (refused above :data:`MAX_TUNE_STEPS`)."""
    for nm, v, lo, hi in (("tune.popsize", popsize, 1, 100), ("tune.maxiter", maxiter, 1, 1000)):
        if not (isinstance(v, (int, np.integer)) and not isinstance(v, bool) and lo <= v <= hi):
            raise ConfigError(nm, v, "", f"must be an integer from {lo} to {hi}")
    for nm, v in (("tune.t_end", t_end), ("tune.dt", dt)):
        if not (np.isfinite(v) and v > 0):
            raise ConfigError(nm, float(v), "s", "must be positive and finite")
    steps = int(round(t_end / dt))
    work = max(5, int(popsize) * n_gains) * (int(maxiter) + 1) * steps  # SciPy's population: at least 5
    if work > MAX_TUNE_STEPS:
        raise ConfigError("tune", work, "scenario-steps", f"popsize {popsize} x {n_gains} gains x (maxiter {maxiter} "
                          f"+ 1) x {steps} steps is more than {MAX_TUNE_STEPS}: lower popsize, maxiter or t_end, or "
                          "raise dt")
    return work


def search(family: str, nominal, evaluate, *, t_end: float, dt: float, tau_max=np.inf, seed: int = 0,
           maxiter: int = 15, popsize: int = 8, bounds: dict | None = None, fixed: dict | None = None,
           progress=None, simulator: str = "", check=None) -> TuneResult:
    """The protocol's differential evolution over ``family``'s gains (log10 space).

    ``evaluate(controllers) -> cost array`` simulates one generation (a list of controllers built by
    :func:`build` on ``nominal``) in one batched call. ``progress(total, label)`` (optional) returns a
    :class:`robomech.core.progress.Progress`, advanced once per generation. ``check(corner)`` (optional)
    is called before the search with the box's upper corner (every searched gain at its upper bound, the
    fixed ones as given; linear values) and may refuse the run.
    """
    from contextlib import nullcontext

    from scipy.optimize import differential_evolution

    if family not in FAMILIES:
        raise ConfigError("family", family, "", f"unknown; known: {', '.join(FAMILIES)}")
    fixed = dict(fixed or {})
    names = [k for k in FAMILIES[family] if k not in fixed]
    if not names:
        raise ConfigError("fixed", sorted(fixed), "", f"leaves no gain of family {family} to tune")
    box = dict(LOG_BOUNDS, **(bounds or {}))
    for k in names:
        lo, hi = (float(v) for v in box[k])
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ConfigError(f"bounds.{k}", [lo, hi], "log10", "must be finite with lower < upper")
    lb = [box[k] for k in names]
    _check_budget(len(names), t_end=t_end, dt=dt, maxiter=maxiter, popsize=popsize)
    if check is not None:
        check(dict(fixed, **{k: float(10.0 ** float(box[k][1])) for k in names}))
    count = [0]
    bar_cm = progress(maxiter + 1, f"tune {family}") if progress is not None else nullcontext()

    with bar_cm as bar:
        def cost(X):
            X = np.atleast_2d(np.asarray(X).T)
            ctrls = [build(family, dict(fixed, **dict(zip(names, 10.0 ** x))), nominal, tau_max) for x in X]
            c = np.asarray(evaluate(ctrls), dtype=float)
            count[0] += len(ctrls)
            if bar is not None:
                bar.advance()
            return c

        out = differential_evolution(cost, lb, seed=seed, maxiter=maxiter, popsize=popsize, vectorized=True,
                                     updating="deferred", polish=False, tol=1e-6)
    gains = dict(fixed, **{k: float(10.0 ** v) for k, v in zip(names, out.x)})
    protocol = {"optimiser": "scipy.optimize.differential_evolution", "seed": seed, "maxiter": maxiter,
                "popsize": popsize, "cost": "normalised ITAE at the nominal payload", "t_end_s": t_end, "dt_s": dt,
                "tau_max_N_m": np.asarray(tau_max, dtype=float).tolist() if np.all(np.isfinite(tau_max)) else None,
                "log10_bounds": {k: list(box[k]) for k in names}, "fixed": fixed}
    if simulator:
        protocol["simulator"] = simulator
    return TuneResult(family, gains, float(out.fun), count[0], protocol)


def tune(family: str, nominal, reference, *, t_end: float, tau_max=np.inf, dt: float = 2e-3, seed: int = 0,
         maxiter: int = 15, popsize: int = 8, bounds: dict | None = None, fixed: dict | None = None,
         progress=None) -> TuneResult:
    """Tune ``family``'s gains on ``nominal`` (one payload) for ``reference`` by differential evolution.

    Parameters
    ----------
    family : str
        A key of :data:`FAMILIES`.
    nominal : PlanarArm
        The arm at the nominal payload (also the model the adaptive laws start from).
    reference : Step or Quintic or Sine
    t_end, dt : float
        Simulation horizon and RK4 step of the cost evaluation (s).
    tau_max : float or array_like
        The common actuator limit (N m).
    seed, maxiter, popsize : int
        Differential-evolution settings (same for every family in a fair comparison).
    bounds : dict, optional
        log10 bounds per gain name (defaults :data:`LOG_BOUNDS`).
    fixed : dict, optional
        Gains held fixed (linear values), removed from the search.
    progress : callable, optional
        ``progress(total, label) -> Progress`` (advanced once per generation).
    """
    def evaluate(ctrls):
        res = simulate([Scenario(nominal, c, reference) for c in ctrls], t_end=t_end, dt=dt, record_every=10,
                       check_step=False, xmax=1e8, on_divergence="record")
        return itae_cost(res)

    return search(family, nominal, evaluate, t_end=t_end, dt=dt, tau_max=tau_max, seed=seed, maxiter=maxiter,
                  popsize=popsize, bounds=bounds, fixed=fixed, progress=progress)


def tune_arm(family: str, nominal, reference, *, t_end: float, tau_max=np.inf, dt: float = 2e-3, seed: int = 0,
             maxiter: int = 15, popsize: int = 8, bounds: dict | None = None, fixed: dict | None = None,
             progress=None) -> TuneResult:
    """:func:`tune`'s protocol on any arm of :mod:`robomech.control.robots` and any reference.

    ``nominal``: a ``RobotArm`` (URDF, MJCF, DH) or ``ShapedPlanarArm`` at the nominal payload;
    ``reference``: any reference of :mod:`robomech.control.references`. Each generation is one
    :func:`robomech.control.robots.sim.simulate_arm` call on the list of the population's controllers
    (step check off, divergence recorded: a diverged candidate costs ``1e6``, as in :func:`tune`).
    Same cost (:func:`itae_cost`), seeds, population, iterations and gain bounds as :func:`tune`.

    The step is checked first at the box's upper corner (every searched gain at its upper bound): where
    ``dt`` times that closed loop's rate (linearised at the start, as the step check does) exceeds 2.5, the
    step check's refusal, candidates up there may diverge by RK4 instability rather than by their gains
    (scored ``1e6`` like an unstable controller: the box is cut unseen) or, held by the torque limit, be
    simulated inaccurately. The search runs as asked and a ``RuntimeWarning`` names the step that would do.
    """
    import warnings

    from robomech.control.robots.sim import simulate_arm, stable_dt

    def evaluate(ctrls):
        res = simulate_arm(nominal, ctrls, reference, t_end=t_end, dt=dt, record_every=10, check_step=False,
                           xmax=1e8, on_divergence="record")
        return itae_cost(res)

    def check(corner):
        # the largest step of the 1-2-5 series the corner can take (dt * rate <= 2.5)
        ok, rho = stable_dt(nominal, [build(family, corner, nominal, tau_max)], reference, dt_max=dt, target=2.5)
        if ok < dt:
            warnings.warn(f"tune.dt = {dt:g} s is too large for the search box of {family} on this arm: at its upper "
                          f"corner ({', '.join(f'{k}={v:.3g}' for k, v in corner.items())}) the closed-loop rate is "
                          f"{rho:.3g} 1/s, dt * rate = {rho * dt:.3g} > 2.5, so candidates there may diverge "
                          f"numerically (scored as unstable) or be simulated inaccurately; tune.dt <= {ok:.3g} s "
                          "or lower upper bounds avoid it", RuntimeWarning, stacklevel=4)

    return search(family, nominal, evaluate, t_end=t_end, dt=dt, tau_max=tau_max, seed=seed, maxiter=maxiter,
                  popsize=popsize, bounds=bounds, fixed=fixed, progress=progress, simulator="robots.sim.simulate_arm",
                  check=check)
