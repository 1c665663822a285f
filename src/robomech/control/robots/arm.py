"""Any serial arm as one Pinocchio model: URDF, MJCF, a DH/MDH table, with payload, friction and armature.

:class:`RobotArm` is the plant of the robot simulator (:mod:`robomech.control.robots.sim`) and of
``robomech control plant|simulate --urdf/--mjcf/--dh``. Its coordinates are one angle (or length) per
velocity DOF: a ``continuous`` joint, which Pinocchio stores as ``(cos, sin)`` (``nq != nv``), is an
angle here (:meth:`RobotArm.configuration` maps to Pinocchio's configuration).

Dynamics ``M(q) qdd + c(q, qd) + g(q) + f(qd) = tau``: ``M`` from CRBA including the armature
``I_a = rotor_inertia * gear_ratio^2 (+ armature)`` on its diagonal, ``c + g`` from RNEA, joint friction
``f = fv qd + fc tanh(qd / coulomb_eps)`` (URDF ``<dynamics damping>`` is ``fv``, ``friction`` is
``fc``; a config overrides either). The payload (mass, CoM offset, inertia about its CoM, in the payload
link's frame) is added to the body of the payload link's joint.

Regressor ``W(q, qd, v, a) theta = M a + C(q, qd) v + g + f(qd)`` (Sadegh's bilinear form; ``C``
Christoffel): Pinocchio's joint-torque regressor ``Y(q, z, a)`` (10 inertial parameters per body) by
polarisation ``Y(q, 0, a) + (Y(q, qd + v, 0) - Y(q, qd - v, 0)) / 4``, then one column per joint each
for the armature (``a_j``), viscous (``qd_j``) and Coulomb (``tanh(qd_j / eps)``) friction.
"""

from __future__ import annotations

import numpy as np

from robomech.core.errors import ModelValidationError

G_STANDARD = 9.80665
PARAM_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


def _per_joint(x, names, what, unit, default=None):
    """A per-joint vector from a scalar, a list (one per joint) or a dict by joint name."""
    n = len(names)
    if x is None:
        return None if default is None else np.array(default, dtype=float)
    if isinstance(x, dict):
        out = np.array(default if default is not None else np.zeros(n), dtype=float)
        for k, v in x.items():
            if k not in names:
                raise ModelValidationError(f"{what}.{k}", None, "", f"names no joint of the chain ({', '.join(names)})")
            out[names.index(k)] = float(v)
    else:
        a = np.asarray(x, dtype=float)
        out = np.full(n, float(a)) if a.ndim == 0 else a.reshape(-1).copy()
        if out.size != n:
            raise ModelValidationError(what, out.size, "entries", f"must be a scalar, {n} entries or a dict by joint")
    for i, v in enumerate(out):
        if not (np.isfinite(v) and v >= 0):
            raise ModelValidationError(f"{what}[{names[i]}]", float(v), unit, "must be finite and non-negative")
    return out


class RobotArm:
    """A fixed-base serial arm (Pinocchio model) with payload, friction and armature.

    Build one with :func:`load_urdf`, :func:`load_mjcf` or :func:`robomech.control.robots.dh.from_dh`.

    Parameters
    ----------
    model : pinocchio.Model
        The chain (locked branches removed), without payload; copied.
    payload_frame : str
        Frame (link/body) carrying the payload.
    payload, payload_com, payload_inertia
        kg; m (3,) in that frame; kg m^2 about the payload's CoM (3 principal moments or 3 x 3).
    viscous, coulomb, rotor_inertia, gear_ratio, armature
        Per joint (scalar, list or dict by joint name); armature ``= rotor_inertia * gear_ratio^2 + armature``.
    gravity : float
        m/s^2 along the base's -z.
    """

    def __init__(self, model, *, payload_frame: str, payload: float = 0.0, payload_com=(0.0, 0.0, 0.0),
                 payload_inertia=None, viscous=None, coulomb=None, rotor_inertia=None, gear_ratio=None,
                 armature=None, gravity: float = G_STANDARD, coulomb_eps: float = 1e-2, name: str = "robot",
                 source: str = "", notes=()):
        import pinocchio as pin

        self._base = model
        self.name, self.source, self.notes = name, source, tuple(notes)
        self.joint_names = [model.names[j] for j in range(1, model.njoints)]
        for j in range(1, model.njoints):
            if model.joints[j].nv != 1 or model.joints[j].nq not in (1, 2):
                raise ModelValidationError(f"{source}: joint {model.names[j]!r}", model.joints[j].shortname(), "",
                                           "not supported: one angle or length per joint (a ball or free joint has "
                                           "more)")
        n = model.nv
        if n < 1:
            raise ModelValidationError(source, n, "joints", "no moving joint: not an arm")
        self.n = int(n)
        self._opts = dict(payload_frame=payload_frame, payload_com=payload_com, payload_inertia=payload_inertia,
                          viscous=viscous, coulomb=coulomb, rotor_inertia=rotor_inertia, gear_ratio=gear_ratio,
                          armature=armature, gravity=gravity, coulomb_eps=coulomb_eps, name=name, source=source,
                          notes=notes)
        for nm, v, unit in (("payload", payload, "kg"), ("gravity", gravity, "m/s^2"),
                            ("coulomb_eps", coulomb_eps, "rad/s")):
            if not (np.isfinite(v) and v >= 0) or (nm == "coulomb_eps" and not v > 0) or abs(v) > 1e6:
                raise ModelValidationError(nm, float(v), unit, "must be finite and non-negative (eps positive)")
        self.payload = float(payload)
        self.gravity = float(gravity)
        self.coulomb_eps = float(coulomb_eps)
        names = self.joint_names
        self.viscous = _per_joint(viscous, names, "viscous", "N m s/rad", np.zeros(n))
        self.coulomb = _per_joint(coulomb, names, "coulomb", "N m", np.zeros(n))
        ri = _per_joint(rotor_inertia, names, "rotor_inertia", "kg m^2", np.zeros(n))
        gr = _per_joint(gear_ratio, names, "gear_ratio", "", np.ones(n))
        ar = _per_joint(armature, names, "armature", "kg m^2", np.zeros(n))
        self.armature = ri * gr ** 2 + ar
        m = model.copy()
        m.armature[:] = self.armature
        if not model.existFrame(payload_frame, pin.FrameType.BODY):
            raise ModelValidationError("payload_link", repr(payload_frame), "", f"names no link/body of {source}")
        self.payload_frame = payload_frame
        fr = m.frames[m.getFrameId(payload_frame, pin.FrameType.BODY)]
        self.payload_joint = int(fr.parentJoint)
        if self.payload_joint == 0:
            raise ModelValidationError("payload_link", repr(payload_frame), "", "is fixed to the base: a payload there "
                                       "moves with no joint")
        com = np.asarray(payload_com, dtype=float).reshape(-1)
        if com.shape != (3,) or not np.isfinite(com).all():
            raise ModelValidationError("payload_com", str(payload_com), "m", "must be 3 finite numbers")
        I = np.zeros((3, 3)) if payload_inertia is None else np.asarray(payload_inertia, dtype=float)
        I = np.diag(I) if I.shape == (3,) else I
        if I.shape != (3, 3) or not np.isfinite(I).all() or np.abs(I - I.T).max() > 1e-12 or \
                np.linalg.eigvalsh(I).min() < -1e-15:
            raise ModelValidationError("payload_inertia", str(np.asarray(payload_inertia).tolist()), "kg m^2",
                                       "must be 3 principal moments or a symmetric PSD 3 x 3 matrix")
        self.payload_com, self.payload_inertia = com, I
        if self.payload > 0 or np.any(I):
            m.inertias[self.payload_joint] = m.inertias[self.payload_joint] + pin.Inertia(
                self.payload, com, I).se3Action(fr.placement)
        m.gravity.linear = np.array([0.0, 0.0, -self.gravity])
        self._model, self._data = m, m.createData()
        self._iq = [m.joints[j].idx_q for j in range(1, m.njoints)]
        self._cont = [m.joints[j].nq == 2 for j in range(1, m.njoints)]
        M0 = self.mass_matrix(np.zeros(n))
        ev = np.linalg.eigvalsh(M0) if np.all(np.isfinite(M0)) else np.array([np.nan])
        if not (np.all(np.isfinite(ev)) and ev.min() > 1e-12 * max(1.0, ev.max())):
            raise ModelValidationError(source, None, "", "mass matrix M(q0) is singular: a moving link has no (or a "
                                       "degenerate) inertia")

    # ------------------------------------------------------------------ structure
    def with_payload(self, payload) -> "RobotArm":
        return RobotArm(self._base, payload=float(payload), **self._opts)

    def with_gravity(self, gravity) -> "RobotArm":
        return RobotArm(self._base, payload=self.payload, **dict(self._opts, gravity=float(gravity)))

    def configuration(self, q) -> np.ndarray:
        """Pinocchio's configuration of the joint angles ``q`` (a continuous joint is ``(cos, sin)``)."""
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.size != self.n:
            raise ModelValidationError("q", q.size, "entries", f"must have {self.n} entries")
        out = np.empty(self._model.nq)
        for i, (iq, c) in enumerate(zip(self._iq, self._cont)):
            if c:
                out[iq], out[iq + 1] = np.cos(q[i]), np.sin(q[i])
            else:
                out[iq] = q[i]
        return out

    def _v(self, x, name):
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.size != self.n:
            raise ModelValidationError(name, x.size, "entries", f"must have {self.n} entries")
        return x

    def theta_names(self) -> list[str]:
        bodies = [f"{jn}.{p}" for jn in self.joint_names for p in PARAM_NAMES]
        return bodies + [f"{jn}.{k}" for k in ("armature", "fv", "fc") for jn in self.joint_names]

    def theta(self) -> np.ndarray:
        """10 inertial parameters per body (payload included), then armature, fv, fc per joint."""
        m = self._model
        return np.concatenate([m.inertias[i].toDynamicParameters() for i in range(1, m.njoints)]
                              + [self.armature, self.viscous, self.coulomb])

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q) -> np.ndarray:
        import pinocchio as pin

        M = pin.crba(self._model, self._data, self.configuration(q))
        return np.triu(M) + np.triu(M, 1).T

    def gravity_vector(self, q) -> np.ndarray:
        import pinocchio as pin

        return np.array(pin.computeGeneralizedGravity(self._model, self._data, self.configuration(q)))

    def coriolis_vector(self, q, qd) -> np.ndarray:
        import pinocchio as pin

        c = self.configuration(q)
        return (np.array(pin.nonLinearEffects(self._model, self._data, c, self._v(qd, "qd")))
                - np.array(pin.computeGeneralizedGravity(self._model, self._data, c)))

    def friction(self, qd) -> np.ndarray:
        qd = self._v(qd, "qd")
        return self.viscous * qd + self.coulomb * np.tanh(qd / self.coulomb_eps)

    def bias(self, q, qd) -> np.ndarray:
        import pinocchio as pin

        return np.array(pin.nonLinearEffects(self._model, self._data, self.configuration(q), self._v(qd, "qd"))) \
            + self.friction(qd)

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        import pinocchio as pin

        return np.array(pin.rnea(self._model, self._data, self.configuration(q), self._v(qd, "qd"),
                                 self._v(qdd, "qdd"))) + self.friction(qd)

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        import pinocchio as pin

        qd = self._v(qd, "qd")
        return np.array(pin.aba(self._model, self._data, self.configuration(q), qd,
                                self._v(tau, "tau") - self.friction(qd)))

    def _Y(self, c, z, a):
        import pinocchio as pin

        # (n, 10 n): eigenpy hands a one-row matrix back as a 1-D array (a 1-DOF arm)
        return np.array(pin.computeJointTorqueRegressor(self._model, self._data, c, z, a)).reshape(self.n, -1)

    def regressor(self, q, qd, v, a) -> np.ndarray:
        """``W(q, qd, v, a)`` with ``W theta = M a + C(q, qd) v + g + f(qd)``, shape ``(n, 10 n + 3 n)``."""
        c = self.configuration(q)
        qd, v, a = self._v(qd, "qd"), self._v(v, "v"), self._v(a, "a")
        z = np.zeros(self.n)
        Wb = self._Y(c, z, a) + 0.25 * (self._Y(c, qd + v, z) - self._Y(c, qd - v, z))
        return np.hstack([Wb, np.diag(a), np.diag(qd), np.diag(np.tanh(qd / self.coulomb_eps))])

    def energy(self, q, qd) -> float:
        import pinocchio as pin

        qd = self._v(qd, "qd")
        c = self.configuration(q)
        return float(0.5 * qd @ self.mass_matrix(q) @ qd + pin.computePotentialEnergy(self._model, self._data, c))

    def describe(self) -> dict:
        return {"kind": "robot", "name": self.name, "source": self.source, "n": self.n, "joints": self.joint_names,
                "continuous": [jn for jn, c in zip(self.joint_names, self._cont) if c],
                "payload_link": self.payload_frame, "payload_kg": self.payload, "payload_com_m": self.payload_com.tolist(),
                "gravity_m_s2": self.gravity, "viscous_N_m_s": self.viscous.tolist(), "coulomb_N_m": self.coulomb.tolist(),
                "armature_kg_m2": self.armature.tolist(), "notes": list(self.notes)}


def _opts_notes(locked, payload_link, chosen, mimic=()):
    notes = []
    off = [j for j in locked if j not in mimic]
    if off:
        notes.append(f"locked at 0 (off the main chain): {', '.join(off[:12])}"
                     + (f" and {len(off) - 12} more" if len(off) > 12 else ""))
    on = [j for j in locked if j in mimic]
    if on:
        notes.append(f"locked at 0 (<mimic> joints: not coupled to the joint they mimic): {', '.join(on[:12])}"
                     + (f" and {len(on) - 12} more" if len(on) > 12 else ""))
    notes.append(f"payload link {payload_link!r}" + (" (chosen: deepest link of the longest actuated chain, finger/"
                                                      "gripper branches excluded)" if chosen else ""))
    return notes


def load_urdf(path, *, payload_link: str | None = None, **opts) -> RobotArm:
    """A :class:`RobotArm` from a URDF: structure checked (:func:`robomech.control.robots.urdf.read_urdf_tree`),
    the main chain kept and every other actuated joint locked at 0, fixed joints merged by Pinocchio,
    ``<dynamics>`` read (``opts`` override it). ``opts`` as :class:`RobotArm`."""
    import pinocchio as pin

    from robomech.control.robots.urdf import ACTUATED, main_chain, read_urdf_tree

    tree = read_urdf_tree(path)
    chain, link = main_chain(tree, payload_link)
    if not chain:
        raise ModelValidationError(str(path), None, "", "no actuated joint on the main chain" +
                                   (f" to {payload_link!r}" if payload_link else ""))
    import xml.etree.ElementTree as ET

    from robomech.control.robots.urdf import read_xml

    locked = [j.name for j in tree.joints.values() if j.type in ACTUATED and j.name not in chain]
    # a locked joint becomes a fixed one at its zero position (Pinocchio merges it): the reduced model
    root = read_xml(path, "robot", "URDF")
    for el in root.findall("joint"):
        if el.get("name") in locked:
            el.set("type", "fixed")
            for tag in ("mimic", "limit", "axis", "dynamics"):
                for sub in el.findall(tag):
                    el.remove(sub)
    try:
        model = pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    except (ValueError, RuntimeError) as e:
        raise ModelValidationError(str(path), None, "", f"cannot be read by Pinocchio: {e}") from None
    jn = [model.names[j] for j in range(1, model.njoints)]
    if jn != chain:
        raise ModelValidationError(str(path), None, "", f"Pinocchio's joints {jn} differ from the chain {chain}")
    if "viscous" not in opts or opts["viscous"] is None:
        opts["viscous"] = [tree.joints[j].damping for j in chain]
    if "coulomb" not in opts or opts["coulomb"] is None:
        opts["coulomb"] = [tree.joints[j].friction for j in chain]
    opts.setdefault("name", __import__("os").path.basename(str(path)))
    mimic = [j for j in locked if tree.joints[j].mimic]
    return RobotArm(model, payload_frame=link, source=str(path),
                    notes=_opts_notes(locked, link, payload_link is None, mimic), **opts)


def load_mjcf(path, *, payload_link: str | None = None, **opts) -> RobotArm:
    """A :class:`RobotArm` from an MJCF file (read by Pinocchio): hinge and slide joints (ball and free joints
    refused), every ``<inertial>`` checked (:func:`robomech.control.robots.urdf.check_mjcf_inertials`); the
    main chain as for a URDF, from Pinocchio's joint tree and body names."""
    import pinocchio as pin

    from robomech.control.robots.urdf import FINGER_PATTERN, read_xml

    root = read_xml(path, "mujoco", "MJCF")
    seen = set()
    for el in root.iter("joint"):
        if el.get("type", "hinge") in ("ball", "free"):
            raise ModelValidationError(f"{path}: joint {el.get('name', '?')!r}.type", el.get("type"), "",
                                       "not supported: a fixed-base arm has hinge and slide joints")
        nm = el.get("name")
        if nm in seen:
            raise ModelValidationError(f"{path}: joint {nm!r}", None, "", "a joint is named twice")
        seen.add(nm)
    if root.find(".//freejoint") is not None:
        raise ModelValidationError(f"{path}: freejoint", None, "", "not supported: a fixed-base arm")
    from robomech.control.robots.urdf import check_mjcf_inertials

    check_mjcf_inertials(root, str(path))
    try:
        full = pin.buildModelFromMJCF(str(path))
    except (ValueError, RuntimeError) as e:
        raise ModelValidationError(str(path), None, "", f"cannot be read by Pinocchio: {e}") from None
    bodies = {}
    for f in full.frames:
        if f.type == pin.FrameType.BODY:
            bodies.setdefault(int(f.parentJoint), []).append(f.name)
    if payload_link is not None:
        if not full.existFrame(payload_link, pin.FrameType.BODY):
            raise ModelValidationError("payload_link", repr(payload_link), "", f"names no body of {path}")
        j = int(full.frames[full.getFrameId(payload_link, pin.FrameType.BODY)].parentJoint)
        keep = set()
        while j > 0:
            keep.add(j)
            j = full.parents[j]
        link = payload_link
    else:
        depth = {0: 0}
        bad = {0: False}
        best = 0
        for j in range(1, full.njoints):
            p = full.parents[j]
            names = [full.names[j]] + bodies.get(j, [])
            bad[j] = bad[p] or any(FINGER_PATTERN.search(x) for x in names)
            depth[j] = depth[p] + 1
            if not bad[j] and depth[j] > depth[best]:
                best = j
        keep, j = set(), best
        while j > 0:
            keep.add(j)
            j = full.parents[j]
        cand = [b for b in bodies.get(best, []) if not FINGER_PATTERN.search(b)] or bodies.get(best, [])
        link = cand[-1] if cand else full.names[best]
    locked = [full.names[j] for j in range(1, full.njoints) if j not in keep]
    ids = [j for j in range(1, full.njoints) if j not in keep]
    try:
        model = pin.buildReducedModel(full, ids, pin.neutral(full)) if ids else full
    except (ValueError, RuntimeError) as e:
        raise ModelValidationError(str(path), None, "", f"Pinocchio cannot lock the joints off the chain: {e}") from None
    opts.setdefault("name", __import__("os").path.basename(str(path)))
    return RobotArm(model, payload_frame=link, source=str(path), notes=_opts_notes(locked, link, payload_link is None),
                    **opts)
