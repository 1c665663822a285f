"""URDF arms at batch speed: the numba tree kernels against Pinocchio, the batched loops against the Python path."""

import glob
import os
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from robomech.control.controllers import (DCAL, PID, ComputedTorque, HorowitzMRAC, PDGravity,  # noqa: E402
                                          Robustness, SadeghMRAC, SlotineLi, hybrid)
from robomech.control.plants import UrdfArm  # noqa: E402
from robomech.control.references import Quintic, Sine, Step  # noqa: E402
from robomech.control.sim import tree as TR  # noqa: E402
from robomech.control.sim.urdf import UrdfScenario, bilinear_regressor, simulate_urdf  # noqa: E402
from robomech.control.sim.urdf_batch import evaluate, simulate_urdf_batch  # noqa: E402
from robomech.core.errors import ConfigError, ModelValidationError, SimulationDivergedError  # noqa: E402

ASSETS = Path(__file__).parent / "assets"
UR5 = ASSETS / "ur5_like.urdf"


def _erd(rel):
    """A URDF of example-robot-data when that package is installed (it ships its robots as package data)."""
    try:
        from importlib.metadata import distribution

        root = distribution("example-robot-data").locate_file("")
    except Exception:  # not installed
        return None
    hits = glob.glob(os.path.join(str(root), "cmeel.prefix", "share", "example-robot-data", "robots", rel))
    return hits[0] if hits else None


ARMS = [str(UR5), str(ASSETS / "spatial_3dof.urdf"), str(ASSETS / "continuous_3dof.urdf"),
        str(ASSETS / "prismatic_4dof.urdf"), str(ASSETS / "gripper_tree.urdf")]
ERD_ARMS = ["ur_description/urdf/ur5_robot.urdf", "ur_description/urdf/ur10_robot.urdf",
            "panda_description/urdf/panda.urdf", "kinova_description/robots/kinova.urdf"]


def _arm_params():
    out = [pytest.param(p, id=Path(p).stem) for p in ARMS]
    for rel in ERD_ARMS:
        p = _erd(rel)
        out.append(pytest.param(p, id="erd-" + Path(rel).stem,
                                marks=pytest.mark.skipif(p is None, reason="example-robot-data not installed")))
    return out


def _close(a, b, tol):
    a, b = np.asarray(a), np.asarray(b)
    assert np.abs(a - b).max() <= tol * max(1.0, np.abs(b).max()), np.abs(a - b).max()


@pytest.mark.parametrize("path", _arm_params())
def test_dynamics_equal_pinocchio(path, rng):
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    tree = TR.from_model(model, where=path)
    n = tree.n
    assert n == model.nv
    for _ in range(8):
        q, qd, qdd, v, tau = rng.uniform(-2.0, 2.0, (5, n))
        qp = tree.q_pinocchio(q)
        M = pin.crba(model, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        _close(TR.mass_matrix(tree, q), M, 1e-10)
        _close(TR.rnea(tree, q, qd, qdd), pin.rnea(model, data, qp, qd, qdd), 1e-10)
        g = pin.computeGeneralizedGravity(model, data, qp)
        _close(TR.gravity(tree, q), g, 1e-10)
        ref = pin.aba(model, data, qp, qd, tau)
        _close(TR.forward_dynamics(tree, q, qd, tau), ref, 1e-10)
        _close(TR.forward_dynamics(tree, q, qd, tau, method="aba"), ref, 1e-10)
        C = pin.computeCoriolisMatrix(model, data, qp, qd)
        _close(TR.bilinear(tree, q, qd, v, qdd), M @ qdd + C @ v + g, 1e-10)
        _close(TR.bilinear(tree, q, v, qd, qdd), M @ qdd + C @ v + g, 1e-10)  # C(q, x) y is symmetric


@pytest.mark.parametrize("path", _arm_params())
def test_regressor_equals_pinocchio(path, rng):
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    tree = TR.from_model(model, where=path)
    theta = np.concatenate([model.inertias[i].toDynamicParameters() for i in range(1, model.njoints)])
    n = tree.n
    for _ in range(6):
        q, qd, qdd, v, s = rng.uniform(-2.0, 2.0, (5, n))
        qp = tree.q_pinocchio(q)
        Yp = pin.computeJointTorqueRegressor(model, data, qp, qd, qdd)
        Y = TR.regressor(tree, q, qd, qd, qdd)
        _close(Y, Yp, 1e-12)
        _close(Y @ theta, Yp @ theta, 1e-12)
        _close(Y @ theta, pin.rnea(model, data, qp, qd, qdd), 1e-12)
        W = TR.regressor(tree, q, qd, v, qdd)
        _close(W @ theta, TR.bilinear(tree, q, qd, v, qdd), 1e-12)
        _close(TR.regressor_transpose(tree, q, qd, v, qdd, s), W.T @ s, 1e-12)


def test_bilinear_regressor_equals_the_python_paths_polarisation(rng):
    arm = UrdfArm(str(UR5), payload=1.5, payload_offset=(0.0, 0.08, 0.0))
    tree = TR.from_arm(arm)
    for _ in range(5):
        q, qd, v, a = rng.uniform(-2.0, 2.0, (4, 6))
        _close(TR.regressor(tree, q, qd, v, a), bilinear_regressor(arm, q, qd, v, a), 1e-10)


def test_tree_payload_link_and_fixed_joint_merge():
    # the payload on a named link equals UrdfArm's payload on the last joint; the fixed tool0 link is merged
    arm = UrdfArm(str(UR5), payload=2.0, payload_offset=(0.0, 0.05, 0.01))
    model = pin.buildModelFromUrdf(str(UR5))
    assert model.njoints - 1 == 6 and model.existFrame("tool0")
    t1 = TR.from_arm(arm)
    t2 = TR.from_model(model, payload=2.0, payload_offset=(0.0, 0.05, 0.01), payload_link="wrist_3_link")
    np.testing.assert_allclose(t2.inertia, t1.inertia, rtol=0, atol=1e-14)
    assert TR.from_model(model).inertia[5, 0] == pytest.approx(0.1879 + 0.05)
    with pytest.raises(ModelValidationError, match="payload_link"):
        TR.from_model(model, payload=1.0, payload_link="no_such_link")


def test_unsupported_joint_is_refused(tmp_path):
    p = tmp_path / "planar.urdf"
    p.write_text('<?xml version="1.0"?><robot name="p"><link name="base"/><link name="a"><inertial><mass value="1"/>'
                 '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>'
                 '<joint name="pj" type="planar"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>'
                 '</robot>')
    with pytest.raises(ModelValidationError, match="pj"):
        TR.from_model(pin.buildModelFromUrdf(str(p)), where=str(p))


def _ur5_cases():
    arm = UrdfArm(str(UR5), payload=2.0, payload_offset=(0.0, 0.08, 0.0))
    nom = UrdfArm(str(UR5))
    md = np.diag(nom.mass_matrix(np.zeros(6)))  # gains on the scale of each joint's inertia
    common = dict(kp=6.0, ki=2.0, kd=5.0, fp=40.0 * md, fv=20.0 * md, lam=2.0)
    box = Robustness(lower=nom.theta() - 5.0, upper=nom.theta() + 5.0, sigma=0.5, deadzone=1e-3)
    ctrls = [PID(kp=300 * md, ki=50 * md, kd=40 * md, tau_max=150.0), PDGravity(kp=200 * md, kd=30 * md),
             ComputedTorque(kp=25, kd=10, ki=2), HorowitzMRAC(km=0.5, kn=0.1, nominal=nom, **common),
             SadeghMRAC(gamma=0.5, nominal=nom, **common), hybrid(6, gamma=0.5, nominal=nom, **common),
             SlotineLi(lam=3.0, kd=30.0 * md, gamma=0.3, nominal=nom),
             DCAL(kp=200 * md, kd=30 * md, lam=2.0, gamma=0.3, ka=1.0, nominal=nom),
             SlotineLi(lam=3.0, kd=30.0 * md, gamma=0.3, nominal=nom, robustness=box, tau_max=60.0)]
    ref = Quintic(target=[1.0, -0.5, 0.4, 0.3, -0.2, 0.5], start=[0.2, -1.0, 1.0, 0.1, 0.2, 0.0], duration=1.0)
    scen = [UrdfScenario(arm, c, ref) for c in ctrls]
    scen += [UrdfScenario(arm, ctrls[1], ref, noise_amp=0.01, noise_omega=3.0),
             UrdfScenario(arm, ctrls[6], Sine(offset=0.3, amplitude=0.4, omega=2.0), noise_amp=0.01, noise_omega=3.0)]
    return scen


@pytest.mark.slow   # compiles every law (about 65 s cold); the default suite keeps lanes vs scalar and the dynamics
def test_closed_loops_equal_the_python_path():
    scen = _ur5_cases()
    rb = simulate_urdf_batch(scen, t_end=1.0, dt=1e-3, record_every=50)
    rp = simulate_urdf(scen, t_end=1.0, dt=1e-3, record_every=50)
    assert rb.q.shape == rp.q.shape and rb.theta_hat.shape == rp.theta_hat.shape
    for b, sc in enumerate(scen):
        name = sc.controller.name
        assert np.abs(rb.q[b] - rp.q[b]).max() <= 1e-9, name
        assert np.abs(rb.qd[b] - rp.qd[b]).max() <= 1e-9 * (1 + np.abs(rp.qd[b]).max()), name
        assert np.abs(rb.tau[b] - rp.tau[b]).max() <= 1e-9 * (1 + np.abs(rp.tau[b]).max()), name
        assert np.abs(rb.theta_hat[b] - rp.theta_hat[b]).max() <= 1e-9 * (1 + np.abs(rp.theta_hat[b]).max()), name
        assert np.abs(rb.q_model[b] - rp.q_model[b]).max() <= 1e-9, name
        assert np.abs(rp.q[b, -1] - rp.q[b, 0]).max() > 0.3, name  # the arm moved
    np.testing.assert_array_equal(rb.r, rp.r)
    np.testing.assert_array_equal(rb.n_est, rp.n_est)
    for b in (3, 4, 5, 6, 7, 8):  # every adaptive law adapted
        assert np.abs(rp.theta_hat[b, -1] - rp.theta_hat[b, 0]).max() > 1e-2, scen[b].controller.name
    assert np.abs(rp.tau[8]).max() <= 60.0 + 1e-12  # the torque limit binds ...
    assert np.abs(rp.tau[6]).max() > 60.0  # ... where the unlimited law exceeds it


@pytest.mark.slow   # the Python oracle steps 6 scenarios x 1 s from Python (about 50 s); the default suite compares
#                     the kernels with the robots' NumPy loop on three arms (test_robot_kernels.py)
def test_closed_loops_on_prismatic_and_tree_arms_equal_the_python_path():
    scen = []
    for name, target in (("prismatic_4dof", [0.2, 0.5, -0.1, 0.05]), ("gripper_tree", [0.5, -0.4, 0.6, 0.3, 0.02, 0.02])):
        arm = UrdfArm(str(ASSETS / f"{name}.urdf"), payload=0.5)
        nom = UrdfArm(str(ASSETS / f"{name}.urdf"))
        n = arm.n
        md = np.diag(nom.mass_matrix(np.zeros(n)))
        ref = Quintic(target=target, start=0.0, duration=0.8)
        for c in (PDGravity(kp=200 * md, kd=30 * md), ComputedTorque(kp=30, kd=11),
                  SlotineLi(lam=3.0, kd=20 * md, gamma=0.5, nominal=nom)):
            scen.append(UrdfScenario(arm, c, ref))
    for part in (scen[:3], scen[3:]):
        rb = simulate_urdf_batch(part, t_end=1.0, dt=1e-3, record_every=100)
        rp = simulate_urdf(part, t_end=1.0, dt=1e-3, record_every=100)
        np.testing.assert_allclose(rb.q, rp.q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(rb.theta_hat, rp.theta_hat, rtol=0, atol=1e-9 * (1 + np.abs(rp.theta_hat).max()))
        assert np.abs(rp.q[:, -1] - rp.q[:, 0]).max() > 0.1


def test_a_scenario_in_a_mixed_batch_equals_its_single_run():
    # two laws on the UR5 and a branching tree (PID and PD + gravity: the 6-DOF variants the default
    # suite compiles anyway; every law's variant is compiled by the slow tests)
    scen = _ur5_cases()[:2]
    other = UrdfArm(str(ASSETS / "gripper_tree.urdf"))
    mixed = [scen[0], UrdfScenario(other, PID(kp=20, kd=3), Step(0.3)), scen[1], scen[0]]
    rb = simulate_urdf_batch(mixed, t_end=0.2, dt=1e-3, record_every=20)
    for b, sc in enumerate(mixed):
        r1 = simulate_urdf_batch([sc], t_end=0.2, dt=1e-3, record_every=20)
        np.testing.assert_array_equal(rb.q[b], r1.q[0])
        np.testing.assert_array_equal(rb.tau[b], r1.tau[0])


def test_evaluate_equals_the_python_law(rng):
    from robomech.control.sim.urdf import _Loop

    for sc in _ur5_cases():
        lp = _Loop(sc)
        x = lp.x0() + rng.normal(0.0, 0.1, lp.nx)
        dx, tau = lp.rhs(0.3, x)
        tau2, dx2 = evaluate(sc, 0.3, x)
        _close(tau2, tau, 1e-12)
        _close(dx2, dx, 1e-12)


def test_divergence_is_reported_like_the_python_path():
    nom = UrdfArm(str(UR5))
    ref = Quintic(target=[1.0, -0.5, 0.4, 0.3, -0.2, 0.5], start=0.0, duration=1.0)
    stiff = UrdfScenario(nom, PDGravity(kp=25.0, kd=30.0), ref)  # one gain for every joint: wrist rate >> 1/dt
    md = np.diag(nom.mass_matrix(np.zeros(6)))
    ok = UrdfScenario(nom, PDGravity(kp=25.0 * md, kd=10.0 * md), ref)
    errs = []
    for f in (simulate_urdf, simulate_urdf_batch):
        with pytest.raises(SimulationDivergedError) as ei:
            f([ok, stiff], t_end=0.05, dt=1e-3)
        errs.append(ei.value)
    a, b = errs
    assert (a.t, a.variable, a.index, a.scenario) == (b.t, b.variable, b.index, b.scenario)
    assert a.value == pytest.approx(b.value, rel=1e-9)
    res = simulate_urdf_batch([ok, stiff], t_end=0.05, dt=1e-3, on_divergence="record")
    assert list(res.diverged) == [False, True]
    assert res.failures[0]["scenario"] == 1 and res.failures[0]["variable"] == b.variable
    assert np.isfinite(res.q[0]).all()
    with pytest.raises(ConfigError, match="dt"):
        simulate_urdf_batch([stiff], t_end=0.05, dt=1e-3, check_step=True)


def test_continuous_joints_conserve_energy():
    """The Python path cannot run continuous joints (Pinocchio's (cos, sin) configuration); the unforced,
    undamped arm's energy (Pinocchio's, at the converted configuration) is conserved by the batched RK4."""
    path = str(ASSETS / "continuous_3dof.urdf")
    arm = UrdfArm(path)
    tree = TR.from_arm(arm)
    res = simulate_urdf_batch([UrdfScenario(arm, PID(kp=0.0), Step(target=[0.3, -1.2, 2.0], start=[0.3, -1.2, 2.0]))],
                              t_end=2.0, dt=5e-4, record_every=100)
    m, d = arm._model, arm._data

    def energy(q, qd):
        qp = tree.q_pinocchio(q)
        return pin.computeKineticEnergy(m, d, qp, qd) + pin.computePotentialEnergy(m, d, qp)

    E = np.array([energy(q, qd) for q, qd in zip(res.q[0], res.qd[0])])
    assert np.abs(res.q[0, -1] - res.q[0, 0]).max() > 0.5  # it swung
    assert np.abs(E - E[0]).max() <= 1e-6 * (np.abs(E).max() + 1.0)


def test_bad_batches_are_refused():
    with pytest.raises(ConfigError, match="scenarios"):
        simulate_urdf_batch([], t_end=1.0)
    a6 = UrdfArm(str(UR5))
    a3 = UrdfArm(str(ASSETS / "spatial_3dof.urdf"))
    with pytest.raises(ConfigError, match="n = 6"):
        simulate_urdf_batch([UrdfScenario(a6, PID(), Step(0.1)), UrdfScenario(a3, PID(), Step(0.1))], t_end=0.01)
    with pytest.raises(ConfigError, match="dt"):
        simulate_urdf_batch([UrdfScenario(a6, PID(), Step(0.1))], t_end=0.01, dt=0.003)
    with pytest.raises(ConfigError, match="on_divergence"):
        simulate_urdf_batch([UrdfScenario(a6, PID(), Step(0.1))], t_end=0.01, on_divergence="ignore")


def test_lanes_equal_the_scalar_route(monkeypatch):
    """The lane kernel (covered laws, no noise) against the scalar route on a full and a partial block,
    chains and a branching tree, continuous joints, every reference kind and the robustness options; the
    scalar route is not called for covered scenarios (spy)."""
    ran = _lanes_vs_scalar(monkeypatch, ("continuous_3dof", "gripper_tree"), ur5_laws=2)
    assert {"run_pid_6", "run_pd_6", "run_ct_3", "tree"} <= set(ran)


@pytest.mark.slow   # the UR5's computed-torque and Slotine-Li variants, the prismatic chain (about 110 s cold)
def test_lanes_equal_the_scalar_route_every_law_on_the_ur5_and_a_prismatic_chain(monkeypatch):
    """As above with every law on the UR5 and the 4-DOF prismatic chain too."""
    ran = _lanes_vs_scalar(monkeypatch, ("prismatic_4dof", "continuous_3dof", "gripper_tree"))
    assert {"run_pid_6", "run_pd_6", "run_ct_6", "run_sl_6", "run_pd_4", "run_ct_4"} <= set(ran)
    # (Slotine-Li on the prismatic chain: a tilted axis, the tree kernel)


def _lanes_vs_scalar(monkeypatch, names, ur5_laws=None):
    # ur5_laws: how many of the UR5's laws (PID, PD + gravity, computed torque, Slotine-Li, Slotine-Li
    # with its robustness box) run; the default suite takes the first two (each 6-DOF variant is a
    # 20-55 s cold compile)
    from robomech.control.sim import urdf_batch as UB

    nom = UrdfArm(str(UR5))
    md = np.diag(nom.mass_matrix(np.zeros(6)))
    box = Robustness(lower=nom.theta() - 5.0, upper=nom.theta() + 5.0, sigma=0.5, deadzone=1e-3)
    ctrls = [PID(kp=300 * md, ki=50 * md, kd=40 * md, tau_max=150.0), PDGravity(kp=200 * md, kd=30 * md),
             ComputedTorque(kp=25, kd=10, ki=2), SlotineLi(lam=3.0, kd=30.0 * md, gamma=0.3, nominal=nom),
             SlotineLi(lam=3.0, kd=30.0 * md, gamma=0.3, nominal=nom, robustness=box, tau_max=60.0)]
    refs = [Quintic(target=[1.0, -0.5, 0.4, 0.3, -0.2, 0.5], start=[0.2, -1.0, 1.0, 0.1, 0.2, 0.0], duration=1.0),
            Sine(offset=0.3, amplitude=0.4, omega=2.0), Step(target=[0.5, -0.8, 0.6, 0.2, 0.1, -0.3])]
    ctrls = ctrls[:ur5_laws]
    scen = [UrdfScenario(UrdfArm(str(UR5), payload=m, payload_offset=(0.0, 0.08, 0.0)), c, r)
            for m in ((0.0, 2.0, 4.0) if len(ctrls) > 2 else np.linspace(0.0, 5.0, 17)) for c in ctrls for r in refs[:2]
            if not (len(ctrls) > 4 and c is ctrls[4] and r is refs[1])]  # (there the box's stops amplify
    #                                                                      rounding: 1e-8, any routes)
    scen += [UrdfScenario(UrdfArm(str(UR5), payload=1.0), ctrls[k], refs[2]) for k in (1, 3) if k < len(ctrls)]
    targets = {"prismatic_4dof": [0.2, 0.5, -0.1, 0.05], "continuous_3dof": [0.8, -0.5, 2.5],
               "gripper_tree": [0.5, -0.4, 0.6, 0.3, 0.02, 0.02]}
    for name in names:
        target = targets[name]
        arm = UrdfArm(str(ASSETS / f"{name}.urdf"), payload=0.5)
        an = UrdfArm(str(ASSETS / f"{name}.urdf"))
        m2 = np.diag(TR.mass_matrix(TR.from_arm(an), np.zeros(arm.n)))  # (continuous joints: Pinocchio's nq != nv)
        ref = Quintic(target=target, start=0.0, duration=0.8)
        scen += [UrdfScenario(arm, c, ref) for c in (PDGravity(kp=200 * m2, kd=30 * m2), ComputedTorque(kp=30, kd=11),
                                                     SlotineLi(lam=3.0, kd=20 * m2, gamma=0.5, nominal=an))]
    groups = {}
    for s in scen:
        groups.setdefault(s.arm.n, []).append(s)
    calls = []
    real = UB.simulate_batch

    def spy(n, kinds, *args):
        calls.append(len(kinds))
        return real(n, kinds, *args)

    spy.signatures = real.signatures
    ran = []  # which lane kernels ran: the generated serial-chain variants, the tree kernel (gripper)
    real_chain, real_tree = UB.TLR.run_chain, UB.TL._drive
    monkeypatch.setattr(UB.TLR, "run_chain", lambda run, *a: (ran.append(run.__name__), real_chain(run, *a))[1])

    class TreeSpy:
        signatures = real_tree.signatures

        def __call__(self, *a):
            ran.append("tree")
            return real_tree(*a)

    monkeypatch.setattr(UB.TL, "_drive", TreeSpy())
    for part in groups.values():
        rs = simulate_urdf_batch(part, t_end=0.4, dt=1e-3, record_every=20, kernel="scalar")
        monkeypatch.setattr(UB, "simulate_batch", spy)
        rl = simulate_urdf_batch(part, t_end=0.4, dt=1e-3, record_every=20, kernel="lanes")
        monkeypatch.setattr(UB, "simulate_batch", real)
        for a, b in ((rl.q, rs.q), (rl.qd, rs.qd), (rl.tau, rs.tau), (rl.theta_hat, rs.theta_hat)):
            assert np.abs(a - b).max() <= 1e-12 * (1.0 + np.abs(b).max())
        assert np.abs(rs.q[:, -1] - rs.q[:, 0]).max() > 0.1
    assert calls == []
    assert len(groups[6]) > 16  # with two laws: 17 scenarios of one law and reference, a full block and a partial one
    return ran
