"""Control benchmarks: the batched RK4 simulator against per-step Python loops over Pinocchio and MuJoCo.

Work (full): 1,000 scenarios x 60 s at 1 kHz of the 3-DOF preset under PID (6e7 scenario-steps),
and the same batch under MRAC and the hybrid (their cost relative to PID). The peers step one
scenario at a time from Python (the way one drives them with a custom controller): a Pinocchio
``aba`` + RK4 loop and a MuJoCo ``mj_step`` (RK4) loop, each with the same PID in NumPy-free Python
floats. A full peer run would take minutes, so the peers are timed on a reduced number of steps
and scaled linearly to the full work (stated in the line). The full run (``quick=False``) times
robomech on the full work itself; the quick run times 100 x 6 s and also prints the full-size
projection on a line of its own, labelled as a projection. The batch runs the lane-batched kernel
(``kernel="auto"`` takes it for 64 or more scenarios); further lines compare it with the scalar
DOF-specialised kernel and that one with the generic n-joint kernel, on the same batch.
The PID lines, and the default MRAC and hybrid lines, carry the lane kernel's single-thread CPU
time per scenario-step of that law (the marginal cost: 512 scenarios x (6 s - 2 s), so packing
and result assembly cancel) as a multiple of the machine's floor for its operation count
(:data:`robomech.benchmarks.floor.PID_LANE_STEP`, ``MRAC_LANE_STEP``, ``HYBRID_LANE_STEP``),
floor and kernel measured in alternation in the same run.
"""

from __future__ import annotations

import time

import numpy as np

from robomech.core.bench import Comparison, median_time

TARGET_S = 2.0


def _batch(n_scen: int, family: str, robust: bool = False):
    from robomech.control.controllers import Robustness, estimate_size
    from robomech.control.plants import preset
    from robomech.control.references import Step
    from robomech.control.sim.batch import Scenario
    from robomech.control.tuning import FAMILIES, build

    nominal = preset("thesis-3dof")
    every = {"kp": 3.0, "ki": 1.0, "kd": 3.0, "gamma": 1.0, "F": 1.0}
    gains = {k: every[k] for k in FAMILIES[family]}
    robustness = None
    if robust:
        # sigma-modification and a projection box (wide: it costs its tests, it does not bind)
        p = estimate_size(build(family, gains, nominal, 30.0), nominal)
        robustness = Robustness(lower=np.full(p, -1e3), upper=np.full(p, 1e3), sigma=0.05)
    ctrl = build(family, gains, nominal, 30.0, robustness)
    pays = np.linspace(0.0, 15.0, n_scen)
    return [Scenario(nominal.with_payload(float(m)), ctrl, Step([1.0, 0.5, 0.25])) for m in pays]


def _robomech(n_scen, t_end, family, kernel="auto", robust=False):
    from robomech.control.sim.batch import simulate

    scen = _batch(n_scen, family, robust)

    def fn():
        simulate(scen, t_end=t_end, dt=1e-3, record_every=1000, check_step=False, kernel=kernel)

    return fn


def _lane_floor(quick: bool, family: str = "pid"):
    """The lane kernel's single-thread CPU time per scenario-step under ``family`` (a long batch minus
    a short one: packing and result assembly cancel) against its floor on this machine, the two
    measured in alternation (:func:`robomech.benchmarks.floor.paired_multiple`)."""
    import numba

    from robomech.benchmarks import floor as F

    count = {"pid": F.PID_LANE_STEP, "mrac": F.MRAC_LANE_STEP, "hybrid": F.HYBRID_LANE_STEP}[family]
    # the difference is 5e5 (quick) / 2e6 scenario-steps, 10-80 ms: 2.6e5 (256 x 1 s) was a few ms,
    # and its rounds once ranged from half to 1.3x the floor
    n, short, long_ = (256, 0.5, 2.5) if quick else (512, 2.0, 6.0)
    a, b = _robomech(n, short, family, "lanes"), _robomech(n, long_, family, "lanes")

    def cost_ns():
        return (F.cpu_min_seconds(b) - F.cpu_min_seconds(a)) / (n * (long_ - short) * 1000) * 1e9

    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        a()
        return F.paired_multiple(cost_ns, count, rounds=3 if quick else 5)
    finally:
        numba.set_num_threads(old)


def _pid_torque(kp, ki, kd, r, q, qd, integ):
    return [kp[i] * (r[i] - q[i]) + ki[i] * integ[i] - kd[i] * qd[i] for i in range(3)]


def _pinocchio_loop(steps: int):
    import pinocchio as pin

    from robomech.control.plants import preset, to_pinocchio

    arm = preset("thesis-3dof", payload=5.0)
    model = to_pinocchio(arm)
    data = model.createData()
    m = np.diag(preset("thesis-3dof").mass_matrix(np.zeros(3)))
    kp, ki, kd = (m * 3.0).tolist(), (m * 1.0).tolist(), (m * 3.0).tolist()
    r = [1.0, 0.5, 0.25]
    dt = 1e-3

    def f(x):
        q, qd, integ = x[0:3], x[3:6], x[6:9]
        tau = _pid_torque(kp, ki, kd, r, q, qd, integ)
        tau = [min(30.0, max(-30.0, t)) for t in tau]
        qdd = pin.aba(model, data, np.array(q), np.array(qd), np.array(tau))
        return np.concatenate([qd, qdd, np.array(r) - q])

    def fn():
        x = np.zeros(9)
        for _ in range(steps):
            k1 = f(x)
            k2 = f(x + 0.5 * dt * k1)
            k3 = f(x + 0.5 * dt * k2)
            k4 = f(x + dt * k3)
            x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    return fn


def _mujoco_loop(steps: int):
    import mujoco

    from robomech.control.plants import preset, to_mjcf

    arm = preset("thesis-3dof", payload=5.0)
    model = mujoco.MjModel.from_xml_string(to_mjcf(arm, timestep=1e-3))
    data = mujoco.MjData(model)
    m = np.diag(preset("thesis-3dof").mass_matrix(np.zeros(3)))
    kp, ki, kd = (m * 3.0).tolist(), (m * 1.0).tolist(), (m * 3.0).tolist()
    r = [1.0, 0.5, 0.25]

    def fn():
        mujoco.mj_resetData(model, data)
        integ = [0.0, 0.0, 0.0]
        for _ in range(steps):
            q = data.qpos.tolist()
            qd = data.qvel.tolist()
            tau = _pid_torque(kp, ki, kd, r, q, qd, integ)
            data.ctrl[:] = [min(30.0, max(-30.0, t)) for t in tau]
            for i in range(3):
                integ[i] += 1e-3 * (r[i] - q[i])
            mujoco.mj_step(model, data)

    return fn


def bench_pid_batch(quick: bool) -> list[Comparison]:
    """1,000 x 60 s x 1 kHz 3-DOF PID (quick: 100 x 6 s) against scaled Pinocchio and MuJoCo loops."""
    n_scen, t_end = (100, 6.0) if quick else (1000, 60.0)
    total_steps = n_scen * int(round(t_end / 1e-3))
    fn = _robomech(n_scen, t_end, "pid")
    _robomech(2, 0.01, "pid", "lanes")()  # compile / load the cache outside the timing
    t_rob = median_time(fn, repeats=1 if not quick else 3, warmup=0)
    out = []
    peer_steps = 2000 if quick else 10000
    work = f"{n_scen} scenarios x {t_end:g} s at 1 kHz, 3-DOF, PID, RK4"
    target = TARGET_S * total_steps / 6e7
    floor = _lane_floor(quick)
    for name, make in (("Pinocchio aba + RK4, Python loop", _pinocchio_loop),
                       ("MuJoCo mj_step (RK4), Python loop", _mujoco_loop)):
        try:
            peer = make(peer_steps)
        except ImportError:
            continue
        t_peer = median_time(peer, repeats=1, warmup=0) * total_steps / peer_steps
        out.append(Comparison(f"control_pid_batch[{name.split()[0].lower()}]",
                              work + f"; peer timed on {peer_steps} steps, scaled x{total_steps / peer_steps:g}",
                              t_rob, name + " (scaled)", t_peer, target_s=target, floor=floor))
    if not out:
        out.append(Comparison("control_pid_batch", work, t_rob, "none (no peer installed)", float("nan"), target,
                              floor))
    if quick:
        # the full-size figure, clearly a projection: the quick time scaled by the work ratio
        scale = 6e7 / total_steps
        out.append(Comparison("control_pid_batch[projected-full]",
                              f"1000 x 60 s at 1 kHz, 3-DOF, PID: quick time x{scale:g} (projection, not measured)",
                              t_rob * scale, "issue target (1000 x 60 s)", TARGET_S, target_s=TARGET_S))
    # lane-batched against scalar DOF-specialised, and that against the generic n-joint kernel
    gsc = (100, 2.0) if quick else (200, 10.0)
    _robomech(2, 0.01, "pid", "scalar")()
    _robomech(2, 0.01, "pid", "generic")()
    work = f"{gsc[0]} x {gsc[1]:g} s, 3-DOF, PID, RK4"
    t_lanes = median_time(_robomech(gsc[0], gsc[1], "pid", "lanes"), repeats=1, warmup=0)
    t_fast = median_time(_robomech(gsc[0], gsc[1], "pid", "scalar"), repeats=1, warmup=0)
    t_gen = median_time(_robomech(gsc[0], gsc[1], "pid", "generic"), repeats=1, warmup=0)
    out.append(Comparison("control_pid_lanes_vs_scalar", work, t_lanes, "robomech scalar DOF-specialised kernel",
                          t_fast))
    out.append(Comparison("control_pid_fast_vs_generic", work, t_fast, "robomech generic n-joint kernel", t_gen))
    return out


def bench_adaptive_cost(quick: bool) -> list[Comparison]:
    """MRAC and hybrid on the same batch, relative to PID (issue target: at most 2x PID's time).

    The laws as configured by default (no robustness terms) carry the target; the same laws with
    sigma-modification and projection on (a separate compiled variant) are printed beside them."""
    n_scen, t_end = (100, 6.0) if quick else (1000, 10.0)
    pid = _robomech(n_scen, t_end, "pid")
    cases = (("mrac", False), ("hybrid", False), ("mrac", True), ("hybrid", True))
    _robomech(2, 0.01, "pid", "lanes")()  # compile / load the cache outside the timing
    for fam, robust in cases:
        _robomech(2, 0.01, fam, "lanes", robust)()
    # median of three each: one run of the 0.3 s PID batch varied by 25% on this machine
    t_pid = median_time(pid, repeats=3, warmup=0)
    out = []
    for fam, robust in cases:
        t = median_time(_robomech(n_scen, t_end, fam, robust=robust), repeats=3, warmup=0)
        label = f"{fam}+sigma+projection" if robust else fam
        # the default laws' lines carry their lane kernel's floor multiple (issue 23's 1.5x target)
        out.append(Comparison(f"control_{label.replace('+', '_')}_vs_pid",
                              f"{n_scen} x {t_end:g} s, 3-DOF, {label} (peer: robomech PID)", t,
                              "robomech PID, same batch", t_pid, target_s=None if robust else 2.0 * t_pid,
                              floor=None if robust else _lane_floor(quick, fam)))
    return out


BENCHMARKS = {"control_pid_batch": bench_pid_batch, "control_adaptive_cost": bench_adaptive_cost}


if __name__ == "__main__":
    t0 = time.perf_counter()
    for name, fn in BENCHMARKS.items():
        for c in fn(True):
            print(c.line())
    print(f"({time.perf_counter() - t0:.1f} s)")
