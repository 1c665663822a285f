"""The batched engine's flattened program against the recursive reference evaluation of a Diagram."""

import numpy as np
import pytest

from robomech.control.blocks import (ArmPlant, Gain, Integrator, Reference, adaptive_controller, arm_acceleration,
                                     closed_loop, pid_controller)
from robomech.control.blocks import engine as E
from robomech.control.blocks.arm_math import _solve_spd
from robomech.control.blocks.diagram import DiagramBuilder, simulate
from robomech.control.blocks.framework import Block, BlockRuntimeError, Port, State
from robomech.control.plants import n_params, preset
from robomech.control.references import Quintic
from robomech.core.errors import ConfigError, WiringError

REF = Quintic(target=[1.0, -0.5], start=0.0, duration=0.3)


def _projected_hybrid(dt=1e-3):
    # three levels: closed loop > controller > projected adaptation law (a sampled clamp inside)
    nom = preset("thesis-2dof")
    th0 = nom.theta()
    ctrl = adaptive_controller(2, kp=9, ki=3, kd=6, fp=5, fv=3, lam=2, gamma=0.5, theta0=th0, outer="pid",
                               lower=th0 - 0.05, upper=th0 + 0.05, projection_period=dt, sigma=0.1)
    return closed_loop(ctrl, ArmPlant(nom), Reference(REF, 2))


MAKERS = ["projected", "sampled", "nested"]   # _projected_hybrid, and conftest.diagram_maker's


@pytest.mark.parametrize("name", MAKERS)
def test_program_equals_the_recursive_evaluation(name, rng, diagram_maker):
    d = _projected_hybrid() if name == "projected" else diagram_maker[name]()
    B = 3
    params = {"plant": {"payload": np.array([0.0, 1.0, 4.0])}}
    prog = E.program(d)
    assert prog is not None
    P = prog.bind(params, B)
    s0 = d.initial_state(B, params)
    for t in (0.0, 0.0125, 0.2):
        c = s0.c + 0.1 * rng.normal(size=s0.c.shape)
        dd = s0.d + 0.1 * rng.normal(size=s0.d.shape)      # held outputs included
        ref = d.signals(t, State(c, dd), {}, params)
        sig = prog.signals(t, c, dd, {}, P)
        for nm, v in ref.items():
            np.testing.assert_array_equal(sig[prog.names[nm]], v, err_msg=nm)
        if d.nstates:
            np.testing.assert_array_equal(prog.derivative(t, c, dd, {}, P), d.derivative(t, State(c, dd), {}, params))


@pytest.mark.parametrize("name", MAKERS)
def test_simulate_fast_path_equals_the_reference_path(name, monkeypatch, diagram_maker):
    d = _projected_hybrid() if name == "projected" else diagram_maker[name]()
    params = {"plant": {"payload": np.array([0.0, 2.0])}}
    fast = simulate(d, 0.1, 1e-3, params, record_every=3)
    monkeypatch.setattr(E, "program", lambda diagram: None)   # every stage through Diagram.derivative
    slow = simulate(d, 0.1, 1e-3, params, record_every=3)
    assert list(fast.signals) == list(slow.signals)
    for nm in slow.signals:
        np.testing.assert_array_equal(fast.signals[nm], slow.signals[nm], err_msg=nm)
    np.testing.assert_array_equal(fast.x, slow.x)
    np.testing.assert_array_equal(fast.d_final, slow.d_final)


class _Drift(Block):
    """A user block, written to the documented contract: y = a * t + s, ds/dt = -s."""

    def __init__(self, a):
        self.a = a
        self._declare(inputs=[Port("u", 1)], outputs=[Port("y", 1)], nstates=1, feedthrough=("u",))

    def initial_state(self, B, params):
        return State(np.ones((B, 1)), np.zeros((B, 0)))

    def output(self, t, s, u, params):
        if t > params.get("fail_after", np.inf):
            raise ValueError("deliberate")
        return {"y": self.a * t + s.c + 0 * u["u"]}

    def derivative(self, t, s, u, params):
        return -s.c


def _user_diagram():
    cb = DiagramBuilder("child")
    dr = cb.add(_Drift(2.0), "drift")
    cb.export_input(dr.inp.u, "u")
    cb.export_output(dr.out.y, "y")
    pb = DiagramBuilder("parent")
    src = pb.add(Integrator(1), "src")
    ch = pb.add(cb.build(), "child")
    pb.connect(src.out.y, ch.inp.u)
    pb.export_input(src.inp.u, "w")
    return pb.build()


def test_user_block_in_a_nested_diagram_runs_and_fails_by_name():
    d = _user_diagram()
    one = lambda t: {"w": np.ones((2, 1))}  # noqa: E731
    res = simulate(d, 0.5, 1e-3, batch=2, inputs=one, record=["child.y", "src.y"])
    t = res.t
    np.testing.assert_allclose(res.signal("child.y")[0, :, 0], 2.0 * t + np.exp(-t), rtol=1e-12)
    np.testing.assert_allclose(res.signal("src.y")[1, :, 0], t, rtol=1e-12, atol=1e-15)
    # a failure inside the hot loop names the block (its diagram and name), the operation and t
    with pytest.raises(BlockRuntimeError, match=r"child\.drift: output at t=0\.25"):
        simulate(d, 0.5, 1e-3, {"child": {"drift": {"fail_after": 0.2495}}}, batch=2, inputs=one)
    # inputs(t) missing one of the block's inputs after t = 0: a typed error naming it
    with pytest.raises(ConfigError, match="inputs.*w"):
        simulate(d, 0.01, 1e-3, batch=2, inputs=lambda t: one(t) if t == 0 else {})


def test_nested_algebraic_loop_is_still_refused():
    cb = DiagramBuilder("child")
    g = cb.add(Gain(2.0, 1), "g")
    cb.export_input(g.inp.u, "u")
    cb.export_output(g.out.y, "y")
    pb = DiagramBuilder("parent")
    c = pb.add(cb.build(), "c")
    k = pb.add(Gain(-0.5, 1), "k")
    pb.connect(c.out.y, k.inp.u)
    pb.connect(k.out.y, c.inp.u)
    with pytest.raises(WiringError, match="algebraic loop"):
        pb.build()


def test_cholesky_solve_and_arm_acceleration_against_numpy(rng):
    for n in (1, 2, 4):
        A = rng.normal(size=(n, n))
        M = A @ A.T + n * np.eye(n)
        r = rng.normal(size=n)
        out = np.empty(n)
        _solve_spd(n, M.copy(), r, out)
        np.testing.assert_allclose(out, np.linalg.solve(M, r), rtol=1e-12, atol=1e-14)
    with pytest.raises(ValueError, match="positive definite"):
        _solve_spd(2, np.array([[1.0, 2.0], [2.0, 1.0]]), np.ones(2), np.empty(2))
    # the batched kernel against the plant model's own forward dynamics (another implementation)
    for name in ("thesis-2dof", "thesis-3dof"):
        arm = preset(name, gravity=9.81)
        n, B = arm.n, 6
        pay = np.linspace(0.0, 3.0, B)
        q, qd, tau = rng.normal(size=(3, B, n))
        th = np.ascontiguousarray(np.stack([arm.theta(m) for m in pay]))
        assert th.shape == (B, n_params(n))
        got = arm_acceleration(n, th, arm.gravity, arm.coulomb_eps, np.zeros(n), q, qd, tau)
        want = np.stack([arm.with_payload(m).forward_dynamics(q[b], qd[b], tau[b]) for b, m in enumerate(pay)])
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10)
        # the plant block's one-call state derivative, with a payload per scenario and without
        plant = ArmPlant(arm)
        s = State(np.concatenate([q, qd], axis=1), np.zeros((B, 0)))
        dx = plant.derivative(0.0, s, {"tau": tau}, {"payload": pay})
        np.testing.assert_array_equal(dx[:, :n], qd)
        np.testing.assert_allclose(dx[:, n:], want, rtol=1e-10, atol=1e-10)
        dx0 = plant.derivative(0.0, s, {"tau": tau}, {})
        np.testing.assert_allclose(dx0[:, n:], np.stack([arm.forward_dynamics(q[b], qd[b], tau[b]) for b in range(B)]),
                                   rtol=1e-10, atol=1e-10)


def test_flat_export_equals_the_recursive_export(rng):
    pytest.importorskip("control")
    from robomech.control.blocks.diagram import to_control

    d = closed_loop(pid_controller(2, 40, 10, 8, tau_max=5.0), ArmPlant(preset("thesis-2dof")), Reference(REF, 2))
    params = {"plant": {"payload": np.array([2.0])}}
    ref_sys, x0 = to_control(d, params)
    flat_sys, x0f = to_control(d, params, flat=True)
    np.testing.assert_array_equal(x0, x0f)
    for t in (0.0, 0.1, 0.5):
        x = x0 + 0.1 * rng.normal(size=x0.shape)
        np.testing.assert_array_equal(flat_sys.updfcn(t, x, np.zeros(0), {}), ref_sys.updfcn(t, x, np.zeros(0), {}))
