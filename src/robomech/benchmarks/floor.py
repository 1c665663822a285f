"""The machine's floor, measured in the same run as the kernels it bounds.

Three single-thread numba loops, each vectorised over a 1,024-element array that stays in L1
(``inspect_asm`` shows packed ``vfmadd``/``vdivpd``/``vsqrtpd`` on the host's widest vectors):

* ``fma``: 8 independent chains ``x = x * a + b``, 64 fused multiply-adds per element between a
  load and a store (enough independent work to fill both FMA pipes);
* ``div``: 8 chains ``x = c / x``; ``sqrt``: 8 chains ``x = sqrt(x)``.

Each gives a throughput in lane operations per nanosecond of process CPU time (descheduled time
on a loaded machine does not count). A kernel's floor per unit of work (a pose, a scenario-step)
is then its documented operation count (:data:`GCI_POSE`, :data:`PID_LANE_STEP`) at those rates::

    floor = max(flops / (2 R_fma) + logic / R_fma,  div / R_div + sqrt / R_sqrt)

every add or multiply counted as half an FMA (the best contraction could do), every compare,
select or logic op as one lane operation, and the divider, which runs beside the FMA pipes, as
a separate bound: a lower bound no real kernel reaches, so a floor multiple of 1.5-2 is good.

On a shared machine (a cloud VM whose core another tenant uses, a clock that moves) one process's
floor and kernel times drift by a third over minutes, so a kernel's multiple is measured in
alternation (:func:`paired_multiple`): floor, kernel, floor, kernel..., the multiple the median of
the rounds' own ratios, printed with their range.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache

import numba as nb
import numpy as np

_N = 1024          # elements: 8 kB per array, in L1
_CHAINS = 8
_ROUNDS = 8        # rounds of the 8 chains per element: 64 operations between a load and a store


@nb.njit(cache=True, inline="always", fastmath={"contract"})
def _fma8(x0, x1, x2, x3, x4, x5, x6, x7, a, b):
    return (x0 * a + b, x1 * a + b, x2 * a + b, x3 * a + b, x4 * a + b, x5 * a + b, x6 * a + b, x7 * a + b)


@nb.njit(cache=True, fastmath={"contract"})
def _fma_loop(X, a, b, reps):
    for _ in range(reps):
        for i in range(X.shape[1]):
            x0, x1, x2, x3, x4, x5, x6, x7 = X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i], X[7, i]
            for _r in range(_ROUNDS):      # constant trip count: fully unrolled inside the vector loop
                x0, x1, x2, x3, x4, x5, x6, x7 = _fma8(x0, x1, x2, x3, x4, x5, x6, x7, a, b)
            X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i], X[7, i] = x0, x1, x2, x3, x4, x5, x6, x7
    return X


@nb.njit(cache=True, error_model="numpy")
def _div_loop(X, c, reps):
    for _ in range(reps):
        for i in range(X.shape[1]):
            x0, x1, x2, x3, x4, x5, x6, x7 = X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i], X[7, i]
            for _r in range(_ROUNDS):
                x0, x1, x2, x3 = c / x0, c / x1, c / x2, c / x3
                x4, x5, x6, x7 = c / x4, c / x5, c / x6, c / x7
            X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i], X[7, i] = x0, x1, x2, x3, x4, x5, x6, x7
    return X


@nb.njit(cache=True, error_model="numpy")
def _sqrt_loop(X, reps):
    for _ in range(reps):
        for i in range(X.shape[1]):
            x0, x1, x2, x3, x4, x5, x6, x7 = X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i], X[7, i]
            for _r in range(_ROUNDS):
                x0, x1, x2, x3 = math.sqrt(x0), math.sqrt(x1), math.sqrt(x2), math.sqrt(x3)
                x4, x5, x6, x7 = math.sqrt(x4), math.sqrt(x5), math.sqrt(x6), math.sqrt(x7)
            X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i], X[7, i] = x0, x1, x2, x3, x4, x5, x6, x7
    return X


def cpu_min_seconds(fn, repeats: int = 3) -> float:
    """Least process CPU time of one call of ``fn`` over ``repeats`` (s): what the call costs when
    nothing interrupts it (an interruption only adds). Meant for single-threaded work."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def cpu_seconds(fn, repeats: int = 5, warmup: int = 1) -> float:
    """Median process CPU time of one call of ``fn`` (s): on a loaded machine time spent descheduled
    does not count, unlike wall time. Meant for single-threaded work."""
    for _ in range(warmup):
        fn()
    ts = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        ts.append(time.process_time() - t0)
    return float(np.median(ts))


def _rate(fn, ops_per_rep: int, target_s: float, repeats: int) -> float:
    """Lane operations per ns of CPU time for a loop whose one repeat does ``ops_per_rep`` ops."""
    t1 = cpu_seconds(lambda: fn(1), repeats=3)
    reps = max(1, int(target_s / max(t1, 1e-7)))
    return ops_per_rep * reps / (cpu_seconds(lambda: fn(reps), repeats=repeats) * 1e9)


@dataclass(frozen=True)
class MachineFloor:
    """Measured single-core throughputs (lane operations per ns of CPU time) and where."""

    fma_per_ns: float
    div_per_ns: float
    sqrt_per_ns: float
    cpu: str
    vector_bits: int

    def to_dict(self) -> dict:
        return {"fma_lane_ops_per_ns": self.fma_per_ns, "flops_per_ns": 2 * self.fma_per_ns,
                "div_lane_ops_per_ns": self.div_per_ns, "sqrt_lane_ops_per_ns": self.sqrt_per_ns,
                "cpu": self.cpu, "vector_bits": self.vector_bits}

    def line(self) -> str:
        return (f"{'machine floor':<28} {self.cpu}, {self.vector_bits}-bit vectors, one core: "
                f"{2 * self.fma_per_ns:.3g} flop/ns (FMA), {self.div_per_ns:.3g} div/ns, "
                f"{self.sqrt_per_ns:.3g} sqrt/ns (same run, process CPU time)")


def _host() -> tuple[str, int]:
    import llvmlite.binding as llvm

    # what numba compiles for: NUMBA_CPU_NAME / NUMBA_CPU_FEATURES override the host; an empty
    # feature string means the named CPU's own features (numba's portable setting)
    name = nb.config.CPU_NAME or llvm.get_host_cpu_name()
    feats = nb.config.CPU_FEATURES
    if feats is None:
        feats = llvm.get_host_cpu_features().flatten()
    if feats:
        bits = 512 if "+avx512f" in feats else 256 if "+avx" in feats else 128
    else:
        bits = (512 if name in ("x86-64-v4", "skylake-avx512", "icelake-server", "sapphirerapids", "znver4", "znver5")
                else 256 if name in ("x86-64-v3", "haswell", "broadwell", "skylake", "znver1", "znver2", "znver3")
                else 128)
    return name, bits


@lru_cache(maxsize=1)
def machine_floor(quick: bool = False) -> MachineFloor:
    """Measure the floor once per process (about 0.5 s; quick: 0.15 s)."""
    return measure_floor(quick)


def measure_floor(quick: bool = False) -> MachineFloor:
    """Measure the floor now (uncached; :func:`machine_floor` keeps the first one of a process)."""
    X = np.full((_CHAINS, _N), 1.5)
    per = _CHAINS * _ROUNDS * _N
    tgt, rep = (0.01, 3) if quick else (0.03, 5)
    fma = _rate(lambda r: _fma_loop(X, 0.999, 1e-3, r), per, tgt, rep)
    div = _rate(lambda r: _div_loop(X, 2.0, r), per, tgt, rep)
    X[:] = 1.5
    sq = _rate(lambda r: _sqrt_loop(X, r), per, tgt, rep)
    name, bits = _host()
    return MachineFloor(fma, div, sq, name, bits)


@dataclass(frozen=True)
class OpCount:
    """Floating-point work of one unit of a kernel, counted on its source (see the constants below)."""

    unit: str
    flops: int          # adds, subtracts, multiplies, negations
    div: int
    sqrt: int
    logic: int          # compares, selects, integer/logic ops on lanes

    def floor_ns(self, mf: MachineFloor) -> float:
        arith = self.flops / (2 * mf.fma_per_ns) + self.logic / mf.fma_per_ns
        dsq = self.div / mf.div_per_ns + self.sqrt / mf.sqrt_per_ns
        return max(arith, dsq)

    def describe(self) -> str:
        return f"{self.flops} flops, {self.div} div, {self.sqrt} sqrt, {self.logic} compare/select"


#: GCI, one (design, pose): the vector loop bodies of the block kernel (``_kernels._block_values``:
#: its two passes, the legs and then 1/cond; not the rare-path ``_cond_fixup``), the pose
#: trigonometry of ``_trig_block`` (its row copy and sincos loops) and the sums of ``_gci_task``,
#: counted instruction by instruction in numba's optimised LLVM IR (per vector iteration, divided by
#: the poses it advances; tests/test_bench_floor.py recounts it) on an AVX-512 host (issue 23, after
#: the two-pass rewrite). Design constants hoisted out of the pose loop are not counted. Of the 404
#: flops, 147 are the legs, 176 the 1/cond pass, 78 the two sincos, 3 the sums; logic: every vector
#: compare, select, and/or/xor, fabs and floor (40 legs, 25 1/cond with its range check, 27 trig).
#: The previous fused kernel counted the same way: 409 flops, 6 div, 7 sqrt, 79 logic.
GCI_POSE = OpCount("pose", flops=404, div=5, sqrt=7, logic=92)

#: The lane kernel's 3-DOF laws, one scenario-step (4 RK4 stages: 3 stages and the final update,
#: ``control.sim._lanes`` and the generated ``_lanes_mrac``; the bench's variant: no gravity, no
#: Coulomb friction, no robustness terms), counted in numba's optimised LLVM IR of each stage (a fresh
#: compile, AVX-512 host, issue 23): every vector ``fadd``/``fsub``/``fmul``/``fneg`` a flop (contraction
#: into FMAs happens later, in instruction selection), ``fdiv`` a division, compares, selects,
#: integer and logic ops, ``floor``/``fabs`` as logic; loads and stores are not counted. One vector
#: instruction is one operation per lane. PID: issue 23 had counted about 920 flops, 4 divisions
#: and 300 selects/logic in the compiled loop; 971 / 4 / 290 in one lane loop, 979 / 4 / 274 in
#: the two passes (law, then plant) of the stage now. ``tests/control/test_lane_kernels.py``
#: recounts all three laws (slow suite).
PID_LANE_STEP = OpCount("scenario-step", flops=979, div=4, sqrt=0, logic=274)
#: Horowitz's MRAC (24 estimate entries, the model-following states). Issue 23 had 2300 / 4 / 374
#: before the generated stages' operation cuts (docs/control.md, "Against the machine's floor"), 2102 /
#: 4 / 304 before the float-quadrant sincos (an int64 conversion each way per sincos, two per stage).
MRAC_LANE_STEP = OpCount("scenario-step", flops=2110, div=4, sqrt=0, logic=288)
#: Sadegh's MRAC with the PID outer law (the hybrid; 15 entries, three tanh for the Coulomb columns,
#: always computed: the regressor has them; one division each and one for their arguments). Was
#: 2642 / 28 / 659, then 2351 / 20 / 358 before the float-quadrant sincos.
HYBRID_LANE_STEP = OpCount("scenario-step", flops=2359, div=20, sqrt=0, logic=342)


def paired_multiple(cost_ns, count: OpCount, rounds: int = 5):
    """``count``'s kernel against its floor, measured in alternation over ``rounds`` rounds.

    Each round measures the floor (:func:`measure_floor`, quick) and then calls ``cost_ns()``, which
    returns the kernel's single-thread CPU ns per unit of work; drift between rounds moves both
    sides of a round's ratio. Returns a :class:`robomech.core.bench.FloorMultiple` whose multiple is
    the median of the rounds' ratios (cost and floor: the medians of each), with their range.
    """
    from robomech.core.bench import FloorMultiple

    if rounds < 1:
        raise ValueError("rounds must be >= 1")
    costs, floors = [], []
    for _ in range(rounds):
        floors.append(count.floor_ns(measure_floor(quick=True)))
        costs.append(float(cost_ns()))
    ratios = tuple(c / f for c, f in zip(costs, floors))
    return FloorMultiple(count.unit, float(np.median(costs)), float(np.median(floors)), count.describe(), ratios)
