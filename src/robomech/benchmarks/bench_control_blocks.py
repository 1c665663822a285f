"""Block-diagram engine: a batched closed loop (hybrid controller + 2-DOF arm) against python-control
running the exported system once per scenario, and against issue 8's monolithic numba kernel."""

from __future__ import annotations

import numpy as np

from robomech.core.bench import compare


def _setup(B):
    from robomech.control.blocks import ArmPlant, Reference, closed_loop, hybrid_controller
    from robomech.control.plants import preset
    from robomech.control.references import Quintic

    nom = preset("thesis-2dof")
    ref = Quintic(target=[1.0, -0.5], start=0.0, duration=1.0)
    ctrl = hybrid_controller(2, kp=9, ki=3, kd=6, fp=5, fv=3, lam=2, gamma=0.5, theta0=nom.theta())
    d = closed_loop(ctrl, ArmPlant(nom), Reference(ref, 2))
    pays = np.linspace(0.0, 10.0, B)
    return nom, ref, d, pays


def bench_diagram_vs_python_control(quick: bool):
    """The batched engine against python-control's ``input_output_response`` on the exported system,
    run once per payload. Like with like first: the engine's adaptive route (``method="RK45"``, the whole
    batch in one solver) against python-control's default integrator (solve_ivp RK45) at the same
    tolerances, at the bench's batch and at B = 1. Then the engine's fixed-step RK4 (1 ms: 4,000
    evaluations, about 30x python-control's at rtol 1e-3, so not the same computation): at the bench's
    batch, at B = 1, and with the export evaluating the diagram through the engine's flattened program
    (``to_control(flat=True)``) instead of the recursive ``Diagram.derivative`` (the same numbers; it
    isolates the integrators from the evaluation cost)."""
    import control as ct

    from robomech.control.blocks.diagram import simulate, to_control

    B = 4 if quick else 16
    t_end = 1.0
    nom, ref, d, pays = _setup(B)
    T = np.linspace(0, t_end, 101)
    reps = 1 if quick else 5   # a shared machine: single timings vary by up to 2x

    def ours(p):
        return lambda: simulate(d, t_end, 1e-3, {"plant": {"payload": p}}, record=["plant.q"], record_every=10)

    def peer(p, flat=False):
        def run():
            for m in p:
                sys, x0 = to_control(d, {"plant": {"payload": np.array([m])}}, flat=flat)
                ct.input_output_response(sys, T, 0, x0)
        return run

    def ours_adaptive(p, rtol, atol):
        # the same solver and tolerances as python-control's (RK45), the whole batch in one solver
        return lambda: simulate(d, t_end, 0.01, {"plant": {"payload": p}}, record=["plant.q"], method="RK45",
                                rtol=rtol, atol=atol)

    def peer_adaptive(p, rtol, atol):
        def run():
            for m in p:
                sys, x0 = to_control(d, {"plant": {"payload": np.array([m])}})
                ct.input_output_response(sys, T, 0, x0, solve_ivp_method="RK45",
                                         solve_ivp_kwargs={"rtol": rtol, "atol": atol})
        return run

    one = pays[-1:]
    what = f"hybrid + 2-DOF arm, {t_end:g} s (RK4 1 ms, batched)"
    like = []
    for rtol, atol in ((1e-3, 1e-6), (1e-6, 1e-9)):   # python-control's default tolerances, and tighter
        tag = "" if rtol == 1e-3 else "_tight"
        w = f"same, RK45 rtol {rtol:g} atol {atol:g} (one solver for the batch)"
        pw = f"python-control RK45 rtol {rtol:g}, per payload"
        like += [compare(f"diagram_vs_python_control_rk45{tag}", f"{w}, {B} payloads", ours_adaptive(pays, rtol, atol),
                         pw, peer_adaptive(pays, rtol, atol), repeats=reps, peer_repeats=reps),
                 compare(f"diagram_vs_python_control_rk45{tag}_b1", f"{w}, 1 payload", ours_adaptive(one, rtol, atol),
                         pw, peer_adaptive(one, rtol, atol), repeats=reps, peer_repeats=reps)]
    return like + [compare("diagram_vs_python_control", f"{what}, {B} payloads", ours(pays),
                    "python-control input_output_response per payload (exported system)", peer(pays),
                    repeats=reps, peer_repeats=reps),
            compare("diagram_vs_python_control_b1", f"{what}, 1 payload", ours(one),
                    "python-control input_output_response (exported system)", peer(one),
                    repeats=reps, peer_repeats=reps),
            compare("diagram_vs_python_control_flat", f"{what}, {B} payloads", ours(pays),
                    "python-control per payload, export on the flattened program", peer(pays, True),
                    repeats=reps, peer_repeats=reps)]


def bench_diagram_vs_kernel(quick: bool):
    from robomech.control.controllers import hybrid
    from robomech.control.blocks.diagram import simulate
    from robomech.control.sim.batch import simulate as simulate8

    B = 4 if quick else 16
    nom, ref, d, pays = _setup(B)
    c = hybrid(2, kp=9.0, ki=3.0, kd=6.0, fp=5.0, fv=3.0, lam=2.0, gamma=0.5, nominal=nom)
    arm = nom.with_payload(pays)
    simulate8(arm, c, ref, t_end=0.01, dt=1e-3)  # compile outside the timing
    return [compare("diagram_vs_numba_kernel", f"same closed loop, {B} payloads, 1 s",
                    lambda: simulate(d, 1.0, 1e-3, {"plant": {"payload": pays}}, record=["plant.q"], record_every=10),
                    "robomech.control.sim.batch (issue 8's fused numba kernel)",
                    lambda: simulate8(arm, c, ref, t_end=1.0, dt=1e-3), repeats=1 if quick else 3)]


BENCHMARKS = {"diagram_vs_python_control": bench_diagram_vs_python_control, "diagram_vs_kernel": bench_diagram_vs_kernel}
