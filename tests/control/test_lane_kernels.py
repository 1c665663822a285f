"""The lane-batched kernel (16 scenarios per SIMD block) equals the generic n-joint kernel (rtol 1e-12).

Each (n, law, robustness terms, gravity, Coulomb friction) combination is its own compiled kernel
(20-45 s cold, then cached), so the default suite covers the ones the performance target uses
(3-DOF PID, Horowitz MRAC, Sadegh hybrid, each adaptive law with and without robustness terms)
plus one with gravity and friction; the rest are slow-marked.
"""

import importlib.util
import re
from pathlib import Path

import numpy as np
import pytest

from robomech.control.sim import _lanes as KL
from robomech.control.controllers import PID, ComputedTorque, HorowitzMRAC, PDGravity, Robustness, SadeghMRAC, hybrid
from robomech.control.plants import PlanarArm, preset
from robomech.control.references import Quintic, Sine, Step
from robomech.control.sim.batch import LANES_MIN_GROUP, Scenario, kernels_for, simulate


def _close(a, b, what):
    assert a.shape == b.shape, f"{what}: shapes {a.shape} vs {b.shape}"
    if not a.size:
        return
    scale = max(1.0, float(np.abs(b).max()))
    err = float(np.abs(a - b).max())
    assert err <= 1e-12 * scale, f"{what}: lanes vs generic differ by {err:.3g} (scale {scale:.3g})"


def _compare(scen, t_end=1.0, **kw):
    lanes = simulate(scen, t_end=t_end, dt=1e-3, record_every=20, check_step=False, kernel="lanes", **kw)
    gen = simulate(scen, t_end=t_end, dt=1e-3, record_every=20, check_step=False, kernel="generic", **kw)
    for name in ("q", "qd", "tau", "q_model", "theta_hat"):
        for b in range(len(scen)):
            _close(getattr(lanes, name)[b], getattr(gen, name)[b],
                   f"scenario {b} ({scen[b].controller.name}, {scen[b].reference.name}) {name}")
    return lanes, gen


def _refs(rng, n, count):
    out = []
    for i in range(count):
        start = rng.uniform(-0.5, 0.5, n)
        out.append([Step(rng.uniform(-1, 1, n), start=start),
                    Quintic(rng.uniform(-1, 1, n), start=start, duration=0.6),
                    Sine(offset=rng.uniform(-0.5, 0.5, n), amplitude=rng.uniform(0, 0.5, n), omega=rng.uniform(0.5, 3))
                    ][i % 3])
    return out


def _arms(rng, base, count, payload_max=8.0):
    return [base.with_payload(float(m)) for m in rng.uniform(0, payload_max, count)]


def _scenarios(arms, ctrls, refs):
    # every controller meets every reference kind (step, quintic, sine: i % 3)
    return [Scenario(a, ctrls[(i + i // 3) % len(ctrls)], r) for i, (a, r) in enumerate(zip(arms, refs))]


def _controllers(family, nominal, rng):
    n = nominal.n
    common = dict(kp=rng.uniform(4, 12), ki=rng.uniform(0.5, 3), kd=rng.uniform(3, 8), fp=rng.uniform(1, 6),
                  fv=rng.uniform(0.5, 3), lam=rng.uniform(1, 3), nominal=nominal)
    th0 = nominal.theta()
    box = Robustness(lower=th0 - 0.3 * np.abs(th0) - 0.05, upper=th0 + 0.3 * np.abs(th0) + 0.05)
    if family == "pid":
        return [PID(kp=rng.uniform(20, 80), ki=rng.uniform(1, 20), kd=rng.uniform(5, 15), tau_max=rng.uniform(15, 60)),
                PID(kp=30.0, ki=5.0, kd=8.0)]
    if family == "mrac":
        return [HorowitzMRAC(km=rng.uniform(0.5, 3), kn=rng.uniform(0, 1), tau_max=40.0, **common),
                HorowitzMRAC(km=2.0, kn=0.5, robustness=Robustness(sigma=0.3, deadzone=0.02), outer="pid", **common)]
    if family == "hybrid":
        # the 1-DOF hybrid is Horowitz-based (thesis Fig. 5.4), the others Sadegh-based (Fig. 5.5);
        # with and without robustness terms (separate compiled variants). The plain one has no torque
        # limit: with one (50 N m), one 3-DOF case with gravity and Coulomb friction saturated into
        # switching, where the generic kernel itself turns a 1e-15 payload change into 6e-4 rad
        # (no 1e-12 comparison is possible there)
        adapt = dict(km=rng.uniform(0.5, 3), kn=0.3) if n == 1 else dict(gamma=rng.uniform(0.2, 2))
        return [hybrid(n, robustness=Robustness(sigma=0.1), **adapt, **common),
                SadeghMRAC(gamma=rng.uniform(0.2, 2), robustness=box, tau_max=60.0, **common),
                hybrid(n, **adapt, **common)]
    return [ComputedTorque(kp=rng.uniform(10, 40), kd=rng.uniform(5, 12), ki=rng.uniform(0, 5), tau_max=80.0),
            PDGravity(kp=rng.uniform(20, 60), kd=rng.uniform(5, 15))]


# the adaptive-law variants cost 60-90 s of cold compile each: they run in the slow suite (with every law on
# 1-3 joints); the default suite keeps PID here, the generated stages' structure tests and gravity + friction
@pytest.mark.parametrize("family", ["pid", pytest.param("mrac", marks=pytest.mark.slow),
                                    pytest.param("hybrid", marks=pytest.mark.slow)])
def test_lanes_equal_generic_on_the_3dof_arm(family, rng):
    # 21 scenarios: one full block and a partial one (idle lanes), three reference kinds per block
    base = preset("thesis-3dof")
    ctrls = _controllers(family, base, rng)
    scen = _scenarios(_arms(rng, base, 21), ctrls, _refs(rng, 3, 21))
    assert all(KL.covers(3, s.controller.kind) for s in scen)
    lanes, gen = _compare(scen)
    if family != "pid":
        # the laws ran with and without their robustness terms (the variant without leaves them out)
        kind = ctrls[0].kind
        assert {(3, kind, True, False, False), (3, kind, False, False, False)} <= set(KL._ENTRY)
    assert np.abs(gen.q - gen.q[:, :1]).max() > 0.1  # the arms moved
    if family != "pid":
        assert np.abs(gen.theta_hat - gen.theta_hat[:, :1]).max() > 1e-6  # and the estimates adapted


def test_the_generated_mrac_stages_are_the_generators_output():
    # _lanes_mrac.py is written by tools/gen_lane_mrac.py; an edit to either alone fails here
    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("gen_lane_mrac", root / "tools" / "gen_lane_mrac.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert (root / "src" / "robomech" / "control" / "sim" / "_lanes_mrac.py").read_text() == gen.source(), \
        "src/robomech/control/sim/_lanes_mrac.py is stale: run python tools/gen_lane_mrac.py"


def test_the_generated_stages_read_each_stage_input_row_before_writing_it():
    # they update the stage input in place, which is the RK4 stage only if no row is read after the
    # lane has written its next value
    text = (Path(__file__).resolve().parents[2] / "src" / "robomech" / "control" / "sim" / "_lanes_mrac.py").read_text()
    row = re.compile(r"B\[\(BT \+ (\d+)\) \* LN \+ l\]")
    for fn in text.split("\ndef ")[1:]:
        written = set()
        for line in fn.splitlines():
            lhs, eq, rhs = line.strip().partition(" = ")
            if not eq:
                lhs, rhs = "", lhs
            assert not {int(r) for r in row.findall(rhs)} & written, f"{fn.split('(')[0]}: {line.strip()}"
            hit = row.fullmatch(lhs)
            if hit:
                written.add(int(hit.group(1)))
        assert written, fn.split("(")[0]  # it did write the next input


def test_lanes_with_gravity_and_coulomb_friction(rng):
    m = rng.uniform(0.5, 3.0, 2)
    ln = rng.uniform(0.2, 0.6, 2)
    base = PlanarArm(m, ln, 0.5 * ln, 0.1 * m * ln ** 2, gravity=9.81, viscous=rng.uniform(0, 0.5, 2),
                     coulomb=rng.uniform(0.05, 0.3, 2))
    ctrls = _controllers("pid", base, rng)
    scen = _scenarios(_arms(rng, base, 18), ctrls, _refs(rng, 2, 18))
    _compare(scen)


@pytest.mark.slow
@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize("family", ["pid", "mrac", "hybrid", "model-based"])
def test_lanes_equal_generic_every_law_and_size(n, family, rng):
    m = rng.uniform(0.5, 3.0, n)
    ln = rng.uniform(0.2, 0.6, n)
    for gravity, friction in ((False, False), (True, True)):
        base = PlanarArm(m, ln, 0.5 * ln, 0.1 * m * ln ** 2, gravity=9.81 if gravity else 0.0,
                         viscous=rng.uniform(0, 0.5, n) if friction else None,
                         coulomb=rng.uniform(0.05, 0.3, n) if friction else None)
        ctrls = _controllers(family, base.with_payload(0.0), rng)
        scen = _scenarios(_arms(rng, base, 20), ctrls, _refs(rng, n, 20))
        _compare(scen)


def test_a_diverging_lane_is_rerun_and_reported_like_the_generic_kernel(rng, monkeypatch):
    base = preset("thesis-3dof")
    good = [Scenario(a, PID(kp=30.0, ki=5.0, kd=8.0), Step([1.0, 0.5, 0.25])) for a in _arms(rng, base, 17)]
    bad = Scenario(base.with_payload(1.0), PID(kp=1e7, kd=1e5), Step([1.0, 0.5, 0.25]))
    scen = good[:5] + [bad] + good[5:]
    kw = dict(t_end=0.5, dt=1e-3, record_every=10, check_step=False, xmax=1e9, on_divergence="record")
    seen = _spy_on_reruns(monkeypatch)
    lanes = simulate(scen, kernel="lanes", **kw)
    assert seen == [1]
    gen = simulate(scen, kernel="generic", **kw)
    assert lanes.diverged.tolist() == gen.diverged.tolist() == [b == 5 for b in range(len(scen))]
    f, g = lanes.failures[0], gen.failures[0]
    assert {k: v for k, v in f.items() if k != "value"} == {k: v for k, v in g.items() if k != "value"}
    # the value is read on a trajectory that grows by orders of magnitude per step, which amplifies
    # the kernels' rounding differences; time, variable and joint above are exact
    assert f["value"] == pytest.approx(g["value"], rel=1e-6)
    for b in range(len(scen)):
        _close(lanes.q[b], gen.q[b], f"scenario {b} q")  # the healthy lanes of that block are untouched
    with pytest.raises(Exception, match="diverged|Diverged"):
        simulate(scen, kernel="lanes", **dict(kw, on_divergence="raise"))


def _spy_on_reruns(monkeypatch):
    from robomech.control.sim import _scalar as KF

    seen = []
    real = KF.simulate_batch

    def spy(n, kinds, *args):
        seen.append(len(kinds))
        return real(n, kinds, *args)

    monkeypatch.setattr(KF, "simulate_batch", spy)
    return seen


def test_an_angle_beyond_the_polynomial_range_goes_to_the_scalar_kernel(monkeypatch):
    # a sine reference with omega t up to 2e5 rad: past the sincos reduction's range (1e5)
    base = preset("thesis-1dof")
    scen = [Scenario(base, PID(kp=20.0, kd=5.0), Sine(offset=[0.2], amplitude=[1e-6], omega=om))
            for om in (1.0, 1e5, 2.0)]
    seen = _spy_on_reruns(monkeypatch)
    lanes, gen = _compare(scen, t_end=2.0)
    assert seen == [1]  # that one scenario, rerun by the scalar kernel
    assert not lanes.diverged.any()


def test_auto_takes_lanes_per_group_of_one_compiled_variant():
    """A group (law, robustness, gravity/friction, reference kind) smaller than one block stays scalar."""
    n, B = 1, LANES_MIN_GROUP + 3
    kinds = np.array([PID(kp=1.0).kind] * LANES_MIN_GROUP + [PDGravity(kp=1.0, kd=1.0).kind] * 3)
    R = np.zeros((B, 2 + 5 * n))
    keys = np.stack([kinds, np.zeros(B), np.zeros(B), np.zeros(B), np.zeros(B)], axis=1).astype(int)
    plan = kernels_for(n, kinds, R, "auto", keys=keys)
    assert plan["lanes"].tolist() == [True] * LANES_MIN_GROUP + [False] * 3
    assert plan["scalar"].tolist() == [False] * LANES_MIN_GROUP + [True] * 3
    keys[0, 4] = 1  # one scenario with another reference kind: its group (and the PID group, now 15) too small
    plan = kernels_for(n, kinds, R, "auto", keys=keys)
    assert not plan["lanes"].any()
    assert kernels_for(n, kinds, R, "lanes", keys=keys)["lanes"].all()


def test_auto_uses_lanes_only_for_large_batches(rng):
    base = preset("thesis-1dof")
    few = [Scenario(a, PID(kp=20.0, kd=5.0), Step([0.5])) for a in _arms(rng, base, 3)]
    KL._ENTRY.clear()
    simulate(few, t_end=0.05, dt=1e-3, check_step=False)
    assert not KL._ENTRY
    many = [Scenario(a, PID(kp=20.0, kd=5.0), Step([0.5])) for a in _arms(rng, base, LANES_MIN_GROUP)]
    auto = simulate(many, t_end=0.05, dt=1e-3, check_step=False)
    scalar = simulate(many, t_end=0.05, dt=1e-3, check_step=False, kernel="scalar")
    assert (1, PID(kp=1.0).kind, False, False, False) in KL._ENTRY
    _close(auto.q, scalar.q, "auto vs scalar q")


@pytest.mark.slow  # a fresh compile of the stage for its IR (about 20 s cold)
def test_the_pid_stage_compiles_to_one_vector_loop_without_a_scalar_copy_or_calls():
    # issue 23: with the stage input, next input, state, accumulator, inputs and outputs as six arrays
    # LLVM kept a scalar copy of the lane loop behind run-time overlap checks (as many scalar as
    # vector flops) and every call reference-counted each array; one block array at constant
    # distances leaves one vector loop. A fresh compile (numba does not inspect cached code).
    import numba as nb

    from robomech.control.sim._lanes_common import LN, N_B

    fresh = nb.njit(error_model="numpy", fastmath={"contract"})(KL._stage_pid.py_func)
    fresh(3, False, False, False, np.zeros(N_B * LN), True, 0.0, 1e-3)
    (ir,) = fresh.inspect_llvm().values()
    name = re.compile(r"@([\w.$]+)\(")
    fn = next(f for f in ir.split("\ndefine ")[1:] if name.search(f).group(1).startswith("_ZN8robomech"))
    fn = fn[:fn.index("\n}\n")]
    vec = len(re.findall(r"= (?:\w+ )*f(?:mul|add|sub) (?:\w+ )*<\d+ x double>", fn))
    vec += len(re.findall(r"@llvm\.fma\.v\d+f64\(", fn))
    scalar = len(re.findall(r"= (?:\w+ )*f(?:mul|add|sub) (?:\w+ )*double ", fn))
    scalar += len(re.findall(r"@llvm\.fma\.f64\(", fn))
    assert vec > 100, f"{vec} vector flops: the lane loop was not vectorised"
    assert scalar <= vec // 20, f"{scalar} scalar flops beside {vec} vector ones: a scalar copy of the loop"
    calls = {c for c in re.findall(r"call [^@]*@([\w.]+)", fn) if not c.startswith("llvm.")}
    assert not calls, f"calls in the stage: {sorted(calls)}"


def test_a_block_whose_every_lane_diverges_stops_and_each_is_reported_like_the_generic_kernel(rng):
    # the driver checks for stopped lanes at recorded steps, every CHECK_EVERY steps and at the end
    # (not after every stage): a whole block diverging at different steps between two checks, and
    # a record step that is no multiple of CHECK_EVERY, still give the generic kernel's failures
    base = preset("thesis-3dof")
    # gains past RK4's stability at dt = 1 ms: they diverge within 2-10 steps, the sooner the stiffer
    bad = [Scenario(base.with_payload(1.0), PID(kp=float(kp)), Step([1.0, 0.5, 0.25]))
           for kp in np.geomspace(1.1e5, 1e6, KL.LN)]
    good = [Scenario(a, PID(kp=30.0, ki=5.0, kd=8.0), Step([1.0, 0.5, 0.25])) for a in _arms(rng, base, 5)]
    scen = bad + good
    kw = dict(t_end=0.3, dt=1e-3, record_every=7, check_step=False, xmax=1e9, on_divergence="record")
    lanes = simulate(scen, kernel="lanes", **kw)
    gen = simulate(scen, kernel="generic", **kw)
    assert lanes.diverged.tolist() == gen.diverged.tolist() == [True] * KL.LN + [False] * len(good)
    assert len({f["t"] for f in gen.failures}) > 2  # they failed at different steps
    for f, g in zip(lanes.failures, gen.failures):
        assert {k: v for k, v in f.items() if k != "value"} == {k: v for k, v in g.items() if k != "value"}
    for b in range(KL.LN, len(scen)):
        _close(lanes.q[b], gen.q[b], f"scenario {b} q")


def test_the_generated_bound_check_by_bits_is_the_compare():
    # the generated final update flags a lane when max(bits(v) & ABS_BITS) > bits(xmax): exactly
    # `not (|v| <= xmax)` for some v, for every value a state can take (signed zeros, subnormals,
    # the bound itself, its neighbours, inf, NaN of either sign)
    import numba as nb

    from robomech.core.fastmath import ABS_BITS, f64_bits

    @nb.njit
    def by_bits(vs, xmax):
        vbig = 0
        for v in vs:
            vbig = max(vbig, f64_bits(v) & ABS_BITS)
        return vbig > f64_bits(xmax)

    rng = np.random.default_rng(3)
    for xmax in (1e9, 1.0, 5e-324, 1.7976931348623157e308, np.inf):
        special = np.array([0.0, -0.0, 5e-324, -5e-324, xmax, -xmax, np.nextafter(xmax, np.inf),
                            -np.nextafter(xmax, 0.0), np.inf, -np.inf, np.nan, -np.nan])
        for _ in range(300):
            vs = np.concatenate([rng.choice(special, 2), xmax * rng.uniform(-1.5, 1.5, 3)])
            want = bool(np.any(~(np.abs(vs) <= xmax)))
            assert by_bits(vs, xmax) == want, (vs, xmax)


_FLOPS = ("fadd", "fsub", "fmul", "fneg")


def _ir_op_counts(fn):
    """Lane operations per lane of one call of a compiled stage, from its optimised LLVM IR: the
    vector instructions of each vector loop body of its function weighted by their width, divided
    by the lanes an iteration of that loop advances (its index step, or for a loop that LLVM's
    strength reduction rewrote, the width of its double vectors: the stages are not interleaved);
    scalar instructions, the loops' own bookkeeping, are left out, and loads, stores, address
    arithmetic and bit casts are not operations."""
    import collections

    (ir,) = fn.inspect_llvm().values()
    name = re.compile(r"@([\w.$]+)\(")
    body = next(f for f in ir.split("\ndefine ")[1:] if name.search(f).group(1).startswith("_ZN8robomech"))
    body = body[:body.index("\n}\n")]
    c = collections.Counter()
    ops = ("fadd|fsub|fmul|fneg|fdiv|fcmp|select|and|or|xor|icmp|shl|lshr|ashr|add|sub|mul|fptosi|sitofp|"
           "zext|sext|trunc|call")
    loops = [b for b in re.split(r"\n(?=[\w.]+:)", body) if b.split(":", 1)[0].strip().startswith("vector.body")]
    assert loops, "no vector loop"
    for b in loops:
        m = re.search(r"%index\.next[\w.]* = add (?:nuw )?(?:nsw )?i64 %index[\w.]*, (\d+)", b)
        step = int(m.group(1)) if m else max(int(w) for w in re.findall(r"<(\d+) x double>", b))
        for line in b.splitlines():
            m = re.search(rf"= (?:tail )?({ops}) [^<]*<(\d+) x \w+>", line)
            if not m:
                continue
            op = m.group(1)
            if op == "call":
                op = re.search(r"@llvm\.(\w+)\.", line).group(1)   # an intrinsic (any other call fails here)
            c[op] += int(m.group(2)) / step
    return dict(c)


@pytest.mark.slow  # fresh compiles of two stages of each law for their IR (a few minutes cold)
@pytest.mark.parametrize("law, count", [("pid_3", "PID_LANE_STEP"), ("horowitz_3", "MRAC_LANE_STEP"),
                                        ("sadegh_3", "HYBRID_LANE_STEP")])
def test_the_documented_lane_counts_are_the_compiled_stages(law, count):
    # floor.PID_LANE_STEP / MRAC_LANE_STEP / HYBRID_LANE_STEP: three stages and the final update of
    # the bench's variant (no robustness terms, gravity or Coulomb friction in the plant), counted in
    # the optimised IR; a change to the stages that moves the count fails here until the constant follows
    import numba as nb

    from robomech.benchmarks import floor as F
    from robomech.control.sim import _lanes_mrac as LM
    from robomech.control.sim._lanes_common import LN, N_B

    got = {"flops": 0.0, "div": 0.0, "logic": 0.0}
    for final, times in ((False, 3), (True, 1)):
        if law == "pid_3":
            fresh = nb.njit(error_model="numpy", fastmath={"contract"})(KL._stage_pid.py_func)
            fresh(3, False, False, final, np.zeros(N_B * LN), True, 0.0, 1e-3)
        else:
            fresh = nb.njit(error_model="numpy", fastmath={"contract"})(getattr(LM, law).py_func)
            fresh(False, False, False, final, np.zeros(N_B * LN), True, 0.0, 1e-3)
        c = _ir_op_counts(fresh)
        assert "fma" not in c and "fmuladd" not in c     # contraction happens later, in instruction selection
        got["flops"] += times * sum(c.get(k, 0) for k in _FLOPS)
        got["div"] += times * c.get("fdiv", 0)
        got["logic"] += times * sum(v for k, v in c.items() if k not in _FLOPS + ("fdiv", "sqrt"))
    doc = getattr(F, count)
    assert got["div"] == doc.div
    assert abs(got["flops"] - doc.flops) <= 0.02 * doc.flops, got
    assert abs(got["logic"] - doc.logic) <= 0.05 * doc.logic, got
