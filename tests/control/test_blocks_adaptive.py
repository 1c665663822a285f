"""The engine's adaptive route (simulate(..., method="RK45")) against python-control, RK4 and itself."""

import numpy as np
import pytest

from robomech.control.blocks import (ArmPlant, Constant, Gain, Integrator, Reference, UnitDelay, closed_loop,
                                     hybrid_controller)
from robomech.control.blocks import adaptive as A
from robomech.control.blocks.diagram import DiagramBuilder, simulate, to_control
from robomech.control.blocks.framework import Block, Port, State
from robomech.control.plants import preset
from robomech.control.references import Quintic
from robomech.core.errors import BudgetExceededError, ConfigError, SimulationDivergedError

NOM = preset("thesis-2dof")
REF = Quintic(target=[1.0, -0.5], start=0.0, duration=0.3)


def _hybrid_loop():
    # the bench's closed loop: the Sadegh hybrid controller around the 2-DOF arm
    ctrl = hybrid_controller(2, kp=9, ki=3, kd=6, fp=5, fv=3, lam=2, gamma=0.5, theta0=NOM.theta())
    return closed_loop(ctrl, ArmPlant(NOM), Reference(Quintic(target=[1.0, -0.5], start=0.0, duration=0.5), 2))


def _decay(k=3.0):
    # dx/dt = -k x through an Integrator and a Gain
    b = DiagramBuilder("decay")
    i = b.add(Integrator(1), "x")
    g = b.add(Gain(-k, 1), "g")
    b.connect(i.out.y, g.inp.u)
    b.connect(g.out.y, i.inp.u)
    return b.build()


@pytest.mark.parametrize("method,rtol,atol", [("RK45", 1e-3, 1e-6), ("RK45", 1e-7, 1e-9), ("DOP853", 1e-6, 1e-9)])
def test_one_scenario_is_python_controls_computation(method, rtol, atol):
    # B = 1: the same scipy solver on the same derivative (python-control's export evaluates it through the
    # recursive Diagram.derivative, the engine through its flattened program: the same numbers), so the same
    # steps, the same evaluation count and the same states; only the recording times are computed differently
    # (arange * dt vs linspace, an ulp apart), hence not assert_array_equal
    ct = pytest.importorskip("control")
    d = _hybrid_loop()
    params = {"plant": {"payload": np.array([4.0])}}
    sys, x0 = to_control(d, params)
    T = np.linspace(0.0, 0.6, 61)
    resp = ct.input_output_response(sys, T, 0, x0, solve_ivp_method=method,
                                    solve_ivp_kwargs={"rtol": rtol, "atol": atol})
    mine = simulate(d, 0.6, 0.01, params, record=["plant.q"], method=method, rtol=rtol, atol=atol)
    assert mine.method == method and mine.x.shape == (1, 61, d.nstates)
    np.testing.assert_allclose(mine.x[0], resp.states.T, rtol=0, atol=1e-12)
    # the same number of derivative evaluations as solve_ivp made for python-control
    from scipy.integrate import solve_ivp
    ref = solve_ivp(lambda t, x: sys._rhs(t, x, np.zeros(0)), (0.0, 0.6), x0, method=method, t_eval=T, rtol=rtol,
                    atol=atol)
    assert mine.nfev == ref.nfev


def test_open_system_with_inputs_matches_python_control():
    ct = pytest.importorskip("control")
    b = DiagramBuilder("plant")
    p = b.add(ArmPlant(NOM), "arm")
    b.export_input(p.inp.tau, "tau")
    b.export_output(p.out.q, "q")
    plant = b.build()
    sys, x0 = to_control(plant)
    T = np.linspace(0.0, 1.0, 101)
    U = np.vstack([np.sin(3 * T), 0.5 * np.cos(2 * T)])
    resp = ct.input_output_response(sys, T, U, x0, solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-9})

    def inputs(t):   # python-control's input: linear between the points of T
        return {"tau": np.array([[np.interp(t, T, U[0]), np.interp(t, T, U[1])]])}

    mine = simulate(plant, 1.0, 0.01, inputs=inputs, method="RK45", rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(mine.signal("out.q")[0], resp.outputs.T, rtol=0, atol=1e-10)


@pytest.mark.parametrize("method", ["RK45", "DOP853"])
def test_tight_tolerance_agrees_with_fixed_step_rk4(method):
    # an independent integrator: RK4's error at 1 ms is ~1e-9 here and falls as dt^4; at rtol 1e-10 the
    # adaptive run is far closer to the exact solution than that
    d = _hybrid_loop()
    params = {"plant": {"payload": np.array([0.0, 5.0, 10.0])}}
    ad = simulate(d, 0.6, 0.01, params, record=["plant.q", "ctrl.sat.y"], method=method, rtol=1e-10, atol=1e-12)
    e = [np.abs(simulate(d, 0.6, h, params, record=["plant.q"], record_every=int(round(0.01 / h))).x - ad.x).max()
         for h in (2e-3, 1e-3)]
    assert e[1] <= 1e-7 and e[1] <= e[0] / 10, e
    rk = simulate(d, 0.6, 1e-3, params, record=["plant.q", "ctrl.sat.y"], record_every=10)
    for nm in ("plant.q", "ctrl.sat.y"):
        np.testing.assert_allclose(ad.signal(nm), rk.signal(nm), rtol=0, atol=1e-6, err_msg=nm)


@pytest.mark.parametrize("name", ["sampled", "nested"])
def test_sampled_blocks_integrate_between_sample_instants(name, diagram_maker):
    make = diagram_maker[name]
    # held outputs jump at the sample instants: the adaptive route restarts there, after the discrete update,
    # as RK4 processes the instants at the start of its steps; the final update at t_end included
    d = make()
    params = {"plant": {"payload": np.array([0.0, 3.0])}}
    rk = simulate(d, 0.2, 1e-3, params, record_every=2)
    ad = simulate(d, 0.2, 1e-3, params, record_every=2, method="RK45", rtol=1e-10, atol=1e-12)
    assert list(ad.signals) == list(rk.signals)
    np.testing.assert_allclose(ad.x, rk.x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(ad.d_final, rk.d_final, rtol=0, atol=1e-8)
    for nm in rk.signals:
        np.testing.assert_allclose(ad.signals[nm], rk.signals[nm], rtol=0, atol=1e-6, err_msg=nm)


def test_stateless_sampled_diagram():
    b = DiagramBuilder("dd")
    c = b.add(Constant([1.0]), "c")
    dl = b.add(UnitDelay(1, 0.1), "d")
    b.connect(c.out.y, dl.inp.u)
    d = b.build()
    rk = simulate(d, 0.5, 0.05, batch=2)
    ad = simulate(d, 0.5, 0.05, batch=2, method="RK45")
    np.testing.assert_array_equal(ad.signal("d.y"), rk.signal("d.y"))
    np.testing.assert_array_equal(ad.d_final, rk.d_final)
    assert ad.nfev == 0


def test_a_step_is_accepted_only_when_every_scenario_passes():
    # scenario 0 decays from 1, the others sit at 0 (zero error): with the error measured per scenario the
    # batch takes exactly scenario 0's steps alone; scipy's norm over the stacked vector would divide its
    # error by sqrt(B) and take longer, less accurate steps
    d = _decay()
    c0 = np.zeros((16, 1))
    c0[0] = 1.0
    kw = {"method": "RK45", "rtol": 1e-6, "atol": 1e-9, "first_step": 1e-3}
    alone = simulate(d, 2.0, 0.1, batch=1, state0=State(c0[:1], np.zeros((1, 0))), **kw)
    batch = simulate(d, 2.0, 0.1, batch=16, state0=State(c0, np.zeros((16, 0))), **kw)
    assert batch.nfev == alone.nfev    # the same steps (values equal to round-off: BLAS sums a longer vector)
    np.testing.assert_allclose(batch.x[:1], alone.x, rtol=1e-13, atol=0)
    assert not batch.x[1:].any()
    exact = np.exp(-3.0 * batch.t)
    assert np.abs(batch.x[0, :, 0] - exact).max() <= 1e-6


def test_batch_equals_single_runs_to_the_tolerance():
    d = _hybrid_loop()
    pays = np.array([0.0, 4.0, 10.0])
    rb = simulate(d, 0.6, 0.02, {"plant": {"payload": pays}}, record=["plant.q"], method="RK45", rtol=1e-9,
                  atol=1e-12)
    for i, m in enumerate(pays):
        r1 = simulate(d, 0.6, 0.02, {"plant": {"payload": np.array([m])}}, record=["plant.q"], method="RK45",
                      rtol=1e-9, atol=1e-12)
        # different (shared) steps, each run within its tolerance of the exact solution
        np.testing.assert_allclose(rb.signal("plant.q")[i], r1.signal("plant.q")[0], rtol=0, atol=1e-8)


@pytest.mark.parametrize("kw,field", [
    ({"method": "rk5"}, "method"), ({"method": 45}, "method"), ({"method": "rk45"}, "method"),
    ({"rtol": 1e-6}, "rtol"), ({"atol": 1e-6}, "atol"), ({"max_step": 0.1}, "max_step"),
    ({"first_step": 0.1}, "first_step"),
    ({"method": "RK45", "rtol": 0.0}, "rtol"), ({"method": "RK45", "rtol": float("nan")}, "rtol"),
    ({"method": "RK45", "rtol": 1.0}, "rtol"), ({"method": "RK45", "rtol": True}, "rtol"),
    ({"method": "RK45", "rtol": 1e-15}, "rtol"), ({"method": "RK45", "rtol": "1e-3"}, "rtol"),
    ({"method": "RK45", "atol": 0.0}, "atol"), ({"method": "RK45", "atol": -1e-6}, "atol"),
    ({"method": "RK45", "atol": float("inf")}, "atol"), ({"method": "RK45", "max_step": 0.0}, "max_step"),
    ({"method": "RK45", "max_step": float("nan")}, "max_step"), ({"method": "DOP853", "first_step": 0}, "first_step"),
    ({"method": "RK23", "first_step": float("inf")}, "first_step"),
])
def test_bad_arguments_are_refused(kw, field):
    with pytest.raises(ConfigError) as e:
        simulate(_decay(), 1.0, 0.1, **kw)
    assert e.value.path == field


class _Blowup(Block):
    """dx/dt = x^2 from x = 1 (x = 1 / (1 - t): infinite at t = 1); a NaN derivative after t_nan."""

    def __init__(self, t_nan=np.inf):
        self.t_nan = t_nan
        self._declare(outputs=[Port("y", 1)], nstates=1)

    def initial_state(self, B, params):
        return State(np.ones((B, 1)), np.zeros((B, 0)))

    def output(self, t, s, u, params):
        return {"y": s.c}

    def derivative(self, t, s, u, params):
        return s.c ** 2 if t < self.t_nan else np.full_like(s.c, np.nan)


def test_divergence_and_nan_are_errors_not_silent():
    with pytest.raises(SimulationDivergedError) as e:
        simulate(_Blowup(), 2.0, 0.1, method="RK45", xmax=1e6)
    assert 0.99 < e.value.t < 1.0 and abs(e.value.value) > 1e6
    with pytest.raises(SimulationDivergedError) as e:
        simulate(_Blowup(t_nan=0.3), 0.5, 0.1, method="DOP853")
    assert e.value.variable.startswith("derivative of") and np.isnan(e.value.value) and e.value.t >= 0.3


def test_evaluations_are_bounded(monkeypatch):
    monkeypatch.setattr(A, "MAX_EVALUATIONS", 50)
    with pytest.raises(BudgetExceededError):
        simulate(_hybrid_loop(), 0.6, 0.01, method="RK45", rtol=1e-10)


@pytest.mark.parametrize("name", ["hybrid", "sampled", "nested"])
def test_recording_plan_computes_the_same_signals(name, rng, diagram_maker):
    make = _hybrid_loop if name == "hybrid" else diagram_maker[name]
    # the adaptive route records through Program.plan_for (only the leaves a recorded signal needs)
    from robomech.control.blocks import engine as E

    d = make()
    params = {"plant": {"payload": np.array([0.0, 3.0])}}
    prog = E.program(d)
    P = prog.bind(params, 2)
    s0 = d.initial_state(2, params)
    c, dd = s0.c + 0.1 * rng.normal(size=s0.c.shape), s0.d + 0.1 * rng.normal(size=s0.d.shape)
    full = prog.signals(0.05, c, dd, {}, P)
    for nm, slot in prog.names.items():
        plan = prog.plan_for(P, [slot])
        part = prog.signals(0.05, c, dd, {}, P, plan=plan)
        np.testing.assert_array_equal(part[slot], full[slot], err_msg=nm)
        assert len(plan) <= len(P.plan)
    assert len(prog.plan_for(P, [prog.names["plant.q"]])) == 1   # the plant's output reads only its state
