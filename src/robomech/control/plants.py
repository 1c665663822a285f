"""Planar serial arms (1, 2, 3 or more revolute links) and URDF arms for the control laboratory.

Conventions (SI, radians)
-------------------------
* ``q`` are **relative** joint angles (joint i turns link i against link i-1); the absolute angle of
  link i against the base x axis is ``phi_i = q_1 + ... + q_i`` (``phi = T q``, ``T`` lower-triangular
  ones). The thesis uses relative angles for the 2-DOF arm (eq. 5.29) and absolute ones for the
  3-DOF arm (eq. 5.66); :func:`relative_to_absolute` converts, and the plant equations are derived
  in absolute coordinates and mapped by ``M = T^T M_abs T``, ``n = T^T n_abs``.
* Gravity ``g`` acts along -y (the arm moves in the vertical x-y plane), so a horizontal link has
  the largest gravity torque (the thesis's ``cos theta`` terms). ``g = 0`` gives the thesis's
  simulated plants (errata item 6).
* Link i: mass ``m_i``, length ``l_i``, centre of mass at distance ``lc_i`` from joint i along the
  link, inertia ``I_i`` about its centre of mass (z axis). A point payload ``m_p`` sits at the end of
  the last link. Joint friction ``fv_i qd_i + fc_i tanh(qd_i / eps)`` (smoothed Coulomb, so the
  fixed-step integrator sees a smooth right-hand side; ``eps`` is ``coulomb_eps``).

Dynamics: ``M(q) qdd + c(q, qd) + g(q) + f(qd) = tau`` with, in absolute coordinates,
``M_abs[j, k] = A_jk cos(phi_j - phi_k)``, ``c_abs[j] = sum_k A_jk sin(phi_j - phi_k) phid_k^2``,
``g_abs[j] = g b_j cos(phi_j)``, where ``A_jk = sum_i m_i a_ij a_ik + delta_jk I_j`` and
``b_j = sum_i m_i a_ij`` over the bodies i (links and payload), ``a_ij`` being the lever of body i
on link j (``l_j`` for j before i, ``lc_i`` for j = i, 0 after; ``l_j`` for the payload).

Parameter vector ``Theta`` (linear parametrisation, Craig / Sadegh re-parametrisation): the
``A_jk`` for ``j <= k`` in row-major order, then ``b_j``, ``fv_j``, ``fc_j``; its length is
``n(n+1)/2 + 3n``. The regressor ``W(q, qd, v, a)`` gives ``W Theta = M(q) a + C(q, qd) v + g(q) +
f(qd)`` with the Christoffel-consistent ``C`` (``M' - 2C`` skew); for ``v = qd`` this is
``M a + N``. The payload enters ``Theta`` linearly (``A_jk += m_p l_j l_k``, ``b_j += m_p l_j``),
so a payload sweep is one object with a leading batch axis.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from robomech.core.errors import ModelValidationError

G_STANDARD = 9.80665


def _as_array(x, name: str, unit: str, *, positive: bool = False, nonneg: bool = False) -> np.ndarray:
    a = np.atleast_1d(np.asarray(x, dtype=float))
    for i, v in enumerate(a.ravel()):
        if not np.isfinite(v):
            raise ModelValidationError(f"{name}[{i}]", float(v), unit, "must be finite")
        if positive and not v > 0:
            raise ModelValidationError(f"{name}[{i}]", float(v), unit, "must be positive")
        if nonneg and v < 0:
            raise ModelValidationError(f"{name}[{i}]", float(v), unit, "must be non-negative")
    return a


def n_params(n: int) -> int:
    """Length of ``Theta`` for an ``n``-link planar arm: ``n(n+1)/2 + 3n``."""
    return n * (n + 1) // 2 + 3 * n


def theta_names(n: int) -> list[str]:
    """Names of the entries of ``Theta`` (``A11, A12, ..., b1, ..., fv1, ..., fc1, ...``)."""
    names = [f"A{j + 1}{k + 1}" for j in range(n) for k in range(j, n)]
    names += [f"b{j + 1}" for j in range(n)] + [f"fv{j + 1}" for j in range(n)] + [f"fc{j + 1}" for j in range(n)]
    return names


def relative_to_absolute(q: np.ndarray) -> np.ndarray:
    """Absolute link angles ``phi_i = q_1 + ... + q_i`` (rad), shape ``(..., n)``."""
    return np.cumsum(q, axis=-1)


def absolute_to_relative(phi: np.ndarray) -> np.ndarray:
    """Relative joint angles from absolute link angles (inverse of :func:`relative_to_absolute`)."""
    phi = np.asarray(phi, dtype=float)
    return np.diff(phi, axis=-1, prepend=0.0)


@dataclass(frozen=True)
class PlanarArm:
    """A planar serial arm of ``n`` revolute links with an end-effector point payload.

    Parameters
    ----------
    masses, lengths, com, inertia : array_like, shape (n,)
        Link masses (kg), lengths (m), CoM distances from the joint (m), inertias about the CoM (kg m^2).
    payload : float or array_like, shape (B,)
        Point payload at the tip (kg); an array makes this object a batch of ``B`` plants.
    gravity : float
        Gravity magnitude (m/s^2) along -y; 0 for the thesis's simulated plants.
    viscous, coulomb : array_like, shape (n,)
        Joint friction coefficients (N m s/rad, N m).
    coulomb_eps : float
        Velocity scale (rad/s) of the tanh-smoothed Coulomb friction.
    name : str
        Label used in messages and results.
    """

    masses: np.ndarray
    lengths: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    payload: np.ndarray = field(default_factory=lambda: np.zeros(()))
    gravity: float = 0.0
    viscous: np.ndarray | None = None
    coulomb: np.ndarray | None = None
    coulomb_eps: float = 1e-2
    name: str = "planar-arm"

    def __post_init__(self):
        m = _as_array(self.masses, "masses", "kg", positive=True)
        n = m.size
        ln = _as_array(self.lengths, "lengths", "m", positive=True)
        lc = _as_array(self.com, "com", "m", nonneg=True)
        inertia = _as_array(self.inertia, "inertia", "kg m^2", nonneg=True)
        for nm, arr in (("lengths", ln), ("com", lc), ("inertia", inertia)):
            if arr.size != n:
                raise ModelValidationError(nm, arr.size, "entries", f"must have {n} entries (one per link)")
        pay = np.asarray(self.payload, dtype=float)
        for i, v in enumerate(np.atleast_1d(pay).ravel()):
            if not (np.isfinite(v) and v >= 0):
                raise ModelValidationError(f"payload[{i}]", float(v), "kg", "must be finite and non-negative")
        fv = np.zeros(n) if self.viscous is None else _as_array(self.viscous, "viscous", "N m s/rad", nonneg=True)
        fc = np.zeros(n) if self.coulomb is None else _as_array(self.coulomb, "coulomb", "N m", nonneg=True)
        for nm, arr in (("viscous", fv), ("coulomb", fc)):
            if arr.size != n:
                raise ModelValidationError(nm, arr.size, "entries", f"must have {n} entries (one per link)")
        if not (np.isfinite(self.gravity) and self.gravity >= 0):
            raise ModelValidationError("gravity", float(self.gravity), "m/s^2", "must be finite and non-negative")
        if not (np.isfinite(self.coulomb_eps) and self.coulomb_eps > 0):
            raise ModelValidationError("coulomb_eps", float(self.coulomb_eps), "rad/s", "must be positive")
        for nm, arr in (("masses", m), ("lengths", ln), ("com", lc), ("inertia", inertia), ("payload", pay),
                        ("viscous", fv), ("coulomb", fc)):
            arr.setflags(write=False)
            object.__setattr__(self, nm, arr)
        object.__setattr__(self, "gravity", float(self.gravity))

    # ------------------------------------------------------------------ structure
    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.masses.size)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Shape of the payload batch (``()`` for one plant)."""
        return self.payload.shape

    def with_payload(self, payload) -> "PlanarArm":
        """The same arm carrying another payload (kg, scalar or shape ``(B,)``)."""
        return replace(self, payload=np.asarray(payload, dtype=float))

    def with_gravity(self, gravity: float) -> "PlanarArm":
        """The same arm under another gravity magnitude (m/s^2)."""
        return replace(self, gravity=gravity)

    def lever_matrix(self) -> np.ndarray:
        """Levers ``a_ij`` of body i (links, then the payload) on link j, shape ``(n + 1, n)`` (m)."""
        n = self.n
        a = np.zeros((n + 1, n))
        for i in range(n):
            a[i, :i] = self.lengths[:i]
            a[i, i] = self.com[i]
        a[n, :] = self.lengths
        return a

    def theta(self, payload=None) -> np.ndarray:
        """The parameter vector ``Theta`` (see module docstring), shape ``batch + (p,)``.

        Parameters
        ----------
        payload : float or array_like, optional
            Payload mass(es) (kg); defaults to the arm's own ``payload``.
        """
        pay = self.payload if payload is None else np.asarray(payload, dtype=float)
        n = self.n
        lev = self.lever_matrix()
        A0 = (self.masses[:, None, None] * lev[:n, :, None] * lev[:n, None, :]).sum(0) + np.diag(self.inertia)
        b0 = (self.masses[:, None] * lev[:n]).sum(0)
        Ap = np.outer(self.lengths, self.lengths)
        iu = _triu(n)
        A = A0[iu] + pay[..., None] * Ap[iu]
        b = b0 + pay[..., None] * self.lengths
        fv = np.broadcast_to(self.viscous, pay.shape + (n,))
        fc = np.broadcast_to(self.coulomb, pay.shape + (n,))
        return np.concatenate([A, b, fv, fc], axis=-1)

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia ``M(q)`` (kg m^2), shape ``(..., n, n)``."""
        return mass_matrix_from_theta(self.n, self.theta(), q)

    def coriolis_matrix(self, q, qd) -> np.ndarray:
        """Christoffel-consistent ``C(q, qd)`` with ``C qd`` the Coriolis/centrifugal vector."""
        return coriolis_matrix_from_theta(self.n, self.theta(), q, qd)

    def coriolis_vector(self, q, qd) -> np.ndarray:
        """Coriolis and centrifugal torques ``c(q, qd) = C(q, qd) qd`` (N m)."""
        C = self.coriolis_matrix(q, qd)
        return np.einsum("...ij,...j->...i", C, np.asarray(qd, dtype=float))

    def gravity_vector(self, q) -> np.ndarray:
        """Gravity torques ``g(q)`` (N m), shape ``(..., n)``."""
        return gravity_from_theta(self.n, self.theta(), self.gravity, q)

    def friction(self, qd) -> np.ndarray:
        """Joint friction torques ``fv qd + fc tanh(qd / eps)`` (N m)."""
        qd = np.asarray(qd, dtype=float)
        return self.viscous * qd + self.coulomb * np.tanh(qd / self.coulomb_eps)

    def bias(self, q, qd) -> np.ndarray:
        """``N = c(q, qd) + g(q) + f(qd)`` (N m)."""
        return self.coriolis_vector(q, qd) + self.gravity_vector(q) + self.friction(qd)

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """``tau = M qdd + N`` (N m)."""
        M = self.mass_matrix(q)
        return np.einsum("...ij,...j->...i", M, np.asarray(qdd, dtype=float)) + self.bias(q, qd)

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """``qdd = M^-1 (tau - N)`` (rad/s^2)."""
        M = self.mass_matrix(q)
        rhs = np.asarray(tau, dtype=float) - self.bias(q, qd)
        return np.linalg.solve(M, rhs[..., None])[..., 0]

    def regressor(self, q, qd, qdd, qd_ref=None) -> np.ndarray:
        """Regressor ``W`` with ``W Theta = M qdd + C(q, qd) qd_ref + g + f(qd)``, shape ``(..., n, p)``.

        ``qd_ref`` defaults to ``qd`` (then ``W Theta = M qdd + N``); a different ``qd_ref`` gives the
        bilinear form of Slotine-Li / Sadegh.
        """
        return regressor(self.n, self.gravity, self.coulomb_eps, q, qd, qdd, qd if qd_ref is None else qd_ref)

    def energy(self, q, qd) -> np.ndarray:
        """Total mechanical energy ``1/2 qd^T M qd + V(q)`` (J), V = 0 with all links horizontal."""
        qd = np.asarray(qd, dtype=float)
        M = self.mass_matrix(q)
        kin = 0.5 * np.einsum("...i,...ij,...j->...", qd, M, qd)
        th = self.theta()
        n = self.n
        b = th[..., n * (n + 1) // 2: n * (n + 1) // 2 + n]
        pot = self.gravity * (b * np.sin(relative_to_absolute(np.asarray(q, dtype=float)))).sum(-1)
        return kin + pot

    def tip_position(self, q) -> np.ndarray:
        """End-effector (payload) position ``(x, y)`` (m), shape ``(..., 2)``."""
        phi = relative_to_absolute(np.asarray(q, dtype=float))
        return np.stack([(self.lengths * np.cos(phi)).sum(-1), (self.lengths * np.sin(phi)).sum(-1)], -1)

    def describe(self) -> dict:
        """Parameters as a JSON-able dict."""
        return {"name": self.name, "n": self.n, "masses_kg": self.masses.tolist(), "lengths_m": self.lengths.tolist(),
                "com_m": self.com.tolist(), "inertia_kg_m2": self.inertia.tolist(),
                "payload_kg": np.asarray(self.payload).tolist(), "gravity_m_s2": self.gravity,
                "viscous_N_m_s": self.viscous.tolist(), "coulomb_N_m": self.coulomb.tolist(),
                "coulomb_eps_rad_s": self.coulomb_eps}


# ---------------------------------------------------------------------- functions of Theta

@lru_cache(maxsize=None)
def _triu(n: int):
    # upper-triangle indices, row-major (the order of Theta's inertia block); read-only, shared
    iu = np.triu_indices(n)
    for a in iu:
        a.flags.writeable = False
    return iu


def _split_theta(n: int, theta: np.ndarray):
    na = n * (n + 1) // 2
    theta = np.asarray(theta, dtype=float)
    A = np.zeros(theta.shape[:-1] + (n, n))
    iu = _triu(n)
    A[..., iu[0], iu[1]] = theta[..., :na]
    A[..., iu[1], iu[0]] = theta[..., :na]
    return A, theta[..., na:na + n], theta[..., na + n:na + 2 * n], theta[..., na + 2 * n:na + 3 * n]


def _tmat(n: int) -> np.ndarray:
    return np.tril(np.ones((n, n)))


def mass_matrix_from_theta(n: int, theta, q) -> np.ndarray:
    """``M(q) = T^T [A_jk cos(phi_j - phi_k)] T`` for the parameters ``theta`` (see module docstring)."""
    A, _, _, _ = _split_theta(n, theta)
    phi = relative_to_absolute(np.asarray(q, dtype=float))
    Mabs = A * np.cos(phi[..., :, None] - phi[..., None, :])
    T = _tmat(n)
    return np.einsum("ji,...jk,kl->...il", T, Mabs, T)


def coriolis_matrix_from_theta(n: int, theta, q, qd) -> np.ndarray:
    """``C(q, qd) = T^T [A_jk sin(phi_j - phi_k) phid_k] T`` (Christoffel-consistent, ``M' - 2C`` skew)."""
    A, _, _, _ = _split_theta(n, theta)
    phi = relative_to_absolute(np.asarray(q, dtype=float))
    phid = relative_to_absolute(np.asarray(qd, dtype=float))
    Cabs = A * np.sin(phi[..., :, None] - phi[..., None, :]) * phid[..., None, :]
    T = _tmat(n)
    return np.einsum("ji,...jk,kl->...il", T, Cabs, T)


def gravity_from_theta(n: int, theta, gravity: float, q) -> np.ndarray:
    """``g(q) = T^T [g b_j cos(phi_j)]``."""
    _, b, _, _ = _split_theta(n, theta)
    phi = relative_to_absolute(np.asarray(q, dtype=float))
    gabs = gravity * b * np.cos(phi)
    return np.einsum("ji,...j->...i", _tmat(n), gabs)


def regressor(n: int, gravity: float, coulomb_eps: float, q, qd, a, v) -> np.ndarray:
    """Regressor ``W(q, qd, v, a)`` with ``W Theta = M a + C(q, qd) v + g + f(qd)``, shape ``(..., n, p)``."""
    q, qd, a, v = (np.asarray(x, dtype=float) for x in (q, qd, a, v))
    shape = np.broadcast_shapes(q.shape, qd.shape, a.shape, v.shape)
    q, qd, a, v = (np.broadcast_to(x, shape) for x in (q, qd, a, v))
    phi, phid = relative_to_absolute(q), relative_to_absolute(qd)
    aa, va = relative_to_absolute(a), relative_to_absolute(v)
    na = n * (n + 1) // 2
    Wabs = np.zeros(shape[:-1] + (n, n_params(n)))
    col = 0
    for j in range(n):
        for k in range(j, n):
            if j == k:
                Wabs[..., j, col] = aa[..., j]
            else:
                d = phi[..., j] - phi[..., k]
                Wabs[..., j, col] = np.cos(d) * aa[..., k] + np.sin(d) * phid[..., k] * va[..., k]
                Wabs[..., k, col] = np.cos(d) * aa[..., j] - np.sin(d) * phid[..., j] * va[..., j]
            col += 1
    for j in range(n):
        Wabs[..., j, na + j] = gravity * np.cos(phi[..., j])
    W = np.einsum("ji,...jp->...ip", _tmat(n), Wabs)
    for j in range(n):
        W[..., j, na + n + j] = qd[..., j]
        W[..., j, na + 2 * n + j] = np.tanh(qd[..., j] / coulomb_eps)
    return W


# ---------------------------------------------------------------------- presets

#: payloads (kg) studied in thesis 5.4
THESIS_PAYLOADS = (0.0, 5.0, 10.0, 15.0)


def preset(name: str, payload=0.0, gravity: float = 0.0) -> PlanarArm:
    """A preset arm. The thesis gives no parameters; these are assumed (docs/control.md).

    * ``thesis-1dof``: one link, 2 kg point mass at 0.5 m (thesis 5.3.1 models the link as a point
      mass at its end: M = m_1 l_1^2).
    * ``thesis-2dof``: two links of 0.5 m and 0.4 m, point masses 2 kg and 1.5 kg at the link ends
      (the model of eq. 5.27-5.35).
    * ``thesis-3dof``: three uniform rods, 0.5/0.4/0.3 m, 2/1.5/1 kg, CoM at mid-length and
      I = m l^2 / 12 (eq. 5.66 with a = l_1/2, b = l_2/2, c = l_3/2).

    Parameters
    ----------
    name : str
        ``thesis-1dof``, ``thesis-2dof`` or ``thesis-3dof``.
    payload : float or array_like
        Tip payload (kg), scalar or batch.
    gravity : float
        m/s^2 along -y (0, the default, as in the thesis's simulations).
    """
    if name == "thesis-1dof":
        m, ln = [2.0], [0.5]
        lc, inertia = ln, [0.0]
    elif name == "thesis-2dof":
        m, ln = [2.0, 1.5], [0.5, 0.4]
        lc, inertia = ln, [0.0, 0.0]
    elif name == "thesis-3dof":
        m, ln = np.array([2.0, 1.5, 1.0]), np.array([0.5, 0.4, 0.3])
        lc, inertia = ln / 2, m * ln ** 2 / 12
    else:
        raise ModelValidationError("preset", name, "", f"unknown preset; known: {', '.join(PRESETS)}")
    return PlanarArm(np.asarray(m, float), np.asarray(ln, float), np.asarray(lc, float), np.asarray(inertia, float),
                     payload=np.asarray(payload, dtype=float), gravity=gravity, name=name)


PRESETS = ("thesis-1dof", "thesis-2dof", "thesis-3dof")


# ---------------------------------------------------------------------- URDF arms (Pinocchio)

@dataclass(frozen=True)
class UrdfArm:
    """Any serial arm from a URDF through Pinocchio, with a point payload on the last link.

    The payload (kg) is added to the last link's inertia at ``payload_offset`` (m, in that link's
    frame). Dynamics come from Pinocchio's CRBA / RNEA, the regressor from
    ``computeJointTorqueRegressor`` with ``Theta`` the 10 standard inertial parameters of each
    link (``pinocchio.Inertia.toDynamicParameters``).

    Parameters
    ----------
    path : str
        URDF file.
    payload : float
        Payload mass (kg).
    payload_offset : array_like, shape (3,)
        Payload position in the last joint's frame (m).
    gravity : float
        Gravity magnitude (m/s^2) along -z of the URDF world (Pinocchio's convention).
    """

    path: str
    payload: float = 0.0
    payload_offset: tuple = (0.0, 0.0, 0.0)
    gravity: float = G_STANDARD

    def __post_init__(self):
        if not (np.isfinite(self.payload) and self.payload >= 0):
            raise ModelValidationError("payload", float(self.payload), "kg", "must be finite and non-negative")
        if not np.isfinite(self.gravity) or abs(self.gravity) > 1e3:
            raise ModelValidationError("gravity", float(self.gravity), "m/s^2", "must be finite, |g| <= 1000 m/s^2")
        off = np.asarray(self.payload_offset, dtype=float)
        if off.shape != (3,) or not np.all(np.isfinite(off)):
            raise ModelValidationError("payload_offset", str(self.payload_offset), "m", "must be 3 finite numbers")
        massless = validate_urdf(self.path)
        import pinocchio as pin

        try:
            model = pin.buildModelFromUrdf(str(self.path))
        except (ValueError, RuntimeError) as e:
            raise ModelValidationError("urdf", str(self.path), "", f"cannot be read by Pinocchio: {e}") from None
        if model.nv < 1:
            raise ModelValidationError(str(self.path), model.nv, "joints", "no moving joint: not an arm")
        M0 = pin.crba(model, model.createData(), pin.neutral(model))
        M0 = np.triu(M0) + np.triu(M0, 1).T
        ev = np.linalg.eigvalsh(M0) if np.all(np.isfinite(M0)) else np.array([np.nan])
        if not (np.all(np.isfinite(ev)) and ev.min() > 1e-12 * max(1.0, ev.max())):
            raise ModelValidationError(str(self.path), None, "", "mass matrix M(q0) is singular: a moving link has no "
                                       "(or a degenerate) <inertial>" + (f" (links without one: {', '.join(massless)})"
                                                                        if massless else ""))
        if self.payload > 0:
            jid = model.njoints - 1
            model.inertias[jid] = model.inertias[jid] + pin.Inertia.FromSphere(float(self.payload), 0.0).se3Action(
                pin.SE3(np.eye(3), np.asarray(self.payload_offset, dtype=float)))
        model.gravity.linear = np.array([0.0, 0.0, -float(self.gravity)])
        object.__setattr__(self, "_model", model)
        object.__setattr__(self, "_data", model.createData())

    @property
    def n(self) -> int:
        """Number of velocity DOF."""
        return int(self._model.nv)

    def _check(self, x, name):
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.size != self.n:
            raise ModelValidationError(name, x.size, "entries", f"must have {self.n} entries")
        return x

    def mass_matrix(self, q) -> np.ndarray:
        """CRBA mass matrix (symmetrised), shape ``(n, n)``."""
        import pinocchio as pin

        M = pin.crba(self._model, self._data, self._check(q, "q"))
        return np.triu(M) + np.triu(M, 1).T

    def gravity_vector(self, q) -> np.ndarray:
        """Generalised gravity ``g(q)`` (RNEA with zero velocity and acceleration)."""
        import pinocchio as pin

        return np.array(pin.computeGeneralizedGravity(self._model, self._data, self._check(q, "q")))

    def coriolis_vector(self, q, qd) -> np.ndarray:
        """``c(q, qd) = nle - g``."""
        import pinocchio as pin

        q = self._check(q, "q")
        return np.array(pin.nonLinearEffects(self._model, self._data, q, self._check(qd, "qd"))) - self.gravity_vector(q)

    def theta(self) -> np.ndarray:
        """Stacked 10 inertial parameters per moving body (payload included)."""
        return np.concatenate([self._model.inertias[i].toDynamicParameters() for i in range(1, self._model.njoints)])

    def regressor(self, q, qd, qdd) -> np.ndarray:
        """Joint torque regressor ``W`` (``W Theta = M qdd + c + g``), shape ``(n, 10 n_bodies)``."""
        import pinocchio as pin

        # reshaped: eigenpy hands a one-row matrix back as a 1-D array (a 1-DOF arm)
        W = pin.computeJointTorqueRegressor(self._model, self._data, self._check(q, "q"), self._check(qd, "qd"),
                                            self._check(qdd, "qdd"))
        return np.array(W).reshape(self.n, -1)

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """ABA forward dynamics (rad/s^2)."""
        import pinocchio as pin

        return np.array(pin.aba(self._model, self._data, self._check(q, "q"), self._check(qd, "qd"),
                                self._check(tau, "tau")))


#: the largest URDF file read (bytes)
MAX_URDF_BYTES = 10_000_000


def _urdf_numbers(el, attr: str, n: int, where: str, default: str | None = None) -> np.ndarray:
    text = el.get(attr, default)
    if text is None:
        raise ModelValidationError(where, None, "", f"missing attribute {attr!r}")
    try:
        vals = np.array([float(t) for t in text.split()], dtype=float)
    except ValueError:
        raise ModelValidationError(where, repr(text[:40]), "", f"{attr!r} must be {n} number(s)") from None
    if vals.size != n or not np.all(np.isfinite(vals)):
        raise ModelValidationError(where, repr(text[:40]), "", f"{attr!r} must be {n} finite number(s)")
    return vals


def validate_urdf(path) -> list[str]:
    """Check a URDF before Pinocchio reads it (Pinocchio silently makes a broken link massless).

    The file must be a regular file of at most :data:`MAX_URDF_BYTES` without a DTD; every
    ``<inertial>`` needs a finite ``mass > 0`` and an inertia (about the CoM) that is positive
    definite and satisfies the triangle inequality of its principal moments
    (``I1 + I2 >= I3``); every ``origin``/``axis`` must be finite (an axis non-zero). Errors
    name the file, the link (or joint) and the rule. Returns the names of the links without an
    ``<inertial>`` (massless; legal for fixed links).
    """
    import xml.etree.ElementTree as ET

    from robomech.core.config import read_user_file

    f = str(path)
    raw = read_user_file(f, MAX_URDF_BYTES, "URDF", ModelValidationError)
    if b"<!DOCTYPE" in raw or b"<!ENTITY" in raw:
        raise ModelValidationError(f, None, "", "DTDs and entities are not allowed in a URDF")
    try:
        root = ET.fromstring(raw)
    except ET.ParseError as e:
        raise ModelValidationError(f, None, "", f"not well-formed XML ({e})") from None
    if root.tag != "robot":
        raise ModelValidationError(f, repr(root.tag[:40]), "", "the root element must be <robot>")
    massless = []
    for link in root.iter("link"):
        name = link.get("name", "?")
        if link.find("inertial") is None:
            massless.append(repr(name))
        for inertial in link.findall("inertial"):
            where = f"{f}: link {name!r}.inertial"
            for o in inertial.findall("origin"):
                _urdf_numbers(o, "xyz", 3, f"{where}.origin", "0 0 0")
                _urdf_numbers(o, "rpy", 3, f"{where}.origin", "0 0 0")
            mass_el = inertial.find("mass")
            if mass_el is None:
                raise ModelValidationError(f"{where}.mass", None, "kg", "missing <mass value=...>")
            m = float(_urdf_numbers(mass_el, "value", 1, f"{where}.mass")[0])
            if not m >= 0:
                raise ModelValidationError(f"{where}.mass", m, "kg", "must be positive")
            inertia_el = inertial.find("inertia")
            if inertia_el is None:
                raise ModelValidationError(f"{where}.inertia", None, "kg*m^2", "missing <inertia ixx=... izz=...>")
            ixx, ixy, ixz, iyy, iyz, izz = (float(_urdf_numbers(inertia_el, k, 1, f"{where}.inertia")[0])
                                            for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
            if m == 0:
                # a massless frame (an end-effector or tool frame, as in the UR5's ee_link) is legal when it
                # carries no inertia either; M(q) positive definite is checked on the whole model below
                if any(v != 0 for v in (ixx, ixy, ixz, iyy, iyz, izz)):
                    raise ModelValidationError(f"{where}.mass", m, "kg",
                                               "must be positive (a massless frame must have zero inertia too)")
                massless.append(repr(name))
                continue
            eig = np.linalg.eigvalsh(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
            scale = max(abs(eig).max(), 1e-300)
            if not eig.min() > 1e-12 * scale:
                raise ModelValidationError(f"{where}.inertia", [float(e) for e in eig], "kg*m^2",
                                           "must be positive definite (principal moments > 0)")
            if eig[0] + eig[1] < eig[2] * (1 - 1e-9):
                raise ModelValidationError(f"{where}.inertia", [float(e) for e in eig], "kg*m^2",
                                           "principal moments violate the triangle inequality I1 + I2 >= I3")
    for joint in root.iter("joint"):
        where = f"{f}: joint {joint.get('name', '?')!r}"
        for o in joint.findall("origin"):
            _urdf_numbers(o, "xyz", 3, f"{where}.origin", "0 0 0")
            _urdf_numbers(o, "rpy", 3, f"{where}.origin", "0 0 0")
        for a in joint.findall("axis"):
            if not np.linalg.norm(_urdf_numbers(a, "xyz", 3, f"{where}.axis", "1 0 0")) > 0:
                raise ModelValidationError(f"{where}.axis", None, "", "must be a non-zero vector")
    return massless


def to_pinocchio(arm: PlanarArm):
    """A Pinocchio model of a single-payload planar arm (revolute z joints, gravity along -y).

    The payload is a point mass on the last link at its tip. Used as the independent oracle in the
    tests and as the peer in the benchmark.
    """
    import pinocchio as pin

    if arm.payload.ndim != 0:
        raise ModelValidationError("payload", arm.payload.shape, "", "one payload per Pinocchio model")
    model = pin.Model()
    parent = 0
    for i in range(arm.n):
        placement = pin.SE3(np.eye(3), np.array([arm.lengths[i - 1] if i else 0.0, 0.0, 0.0]))
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        model.appendBodyToJoint(jid, pin.Inertia(float(arm.masses[i]), np.array([arm.com[i], 0.0, 0.0]),
                                                 np.diag([0.0, 0.0, arm.inertia[i]])), pin.SE3.Identity())
        parent = jid
    model.appendBodyToJoint(parent, pin.Inertia(float(arm.payload), np.array([arm.lengths[-1], 0.0, 0.0]),
                                                np.zeros((3, 3))), pin.SE3.Identity())
    model.gravity.linear = np.array([0.0, -arm.gravity, 0.0])
    return model


def to_mjcf(arm: PlanarArm, timestep: float = 1e-3) -> str:
    """MJCF text of a single-payload planar arm for MuJoCo (hinges about z, gravity along -y, RK4).

    Each link has its mass at ``com`` with inertia ``I`` about z (and the same about x and y, which
    planar motion never excites, to satisfy MuJoCo's triangle inequality; a point-mass link gets
    1e-9 kg m^2); the payload is a massive site-body at the tip; one motor per joint
    (gear 1, unlimited).
    """
    if arm.payload.ndim != 0:
        raise ModelValidationError("payload", arm.payload.shape, "", "one payload per MuJoCo model")
    body = ""
    close = ""
    for i in range(arm.n):
        pos = float(arm.lengths[i - 1]) if i else 0.0
        izz = max(float(arm.inertia[i]), 1e-9)
        body += (f'<body name="link{i + 1}" pos="{pos!r} 0 0"><joint name="j{i + 1}" type="hinge" axis="0 0 1"/>'
                 f'<inertial pos="{float(arm.com[i])!r} 0 0" mass="{float(arm.masses[i])!r}" '
                 f'diaginertia="{izz!r} {izz!r} {izz!r}"/>')
        close += "</body>"
    if float(arm.payload) > 0:
        body += (f'<body name="payload" pos="{float(arm.lengths[-1])!r} 0 0"><inertial pos="0 0 0" '
                 f'mass="{float(arm.payload)!r}" diaginertia="1e-9 1e-9 1e-9"/></body>')
    act = "".join(f'<motor joint="j{i + 1}" gear="1"/>' for i in range(arm.n))
    return (f'<mujoco><option timestep="{timestep!r}" integrator="RK4" gravity="0 {-float(arm.gravity)!r} 0"/>'
            f'<worldbody>{body}{close}</worldbody><actuator>{act}</actuator></mujoco>')
