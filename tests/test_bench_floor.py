"""The machine floor of ``robomech bench``: the loops compute what they claim, the floor formula,
the floor multiple on a benchmark line, and the documented GCI operation count against the IR."""

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from robomech.benchmarks import floor as F
from robomech.core.bench import Comparison, FloorMultiple


def test_floor_loops_compute_their_recurrences():
    X = np.full((8, 16), 1.5)
    F._fma_loop(X, 0.5, 1.0, 2)          # 16 steps of x -> x / 2 + 1 from 1.5
    x = 1.5
    for _ in range(16):
        x = x * 0.5 + 1.0
    assert np.all(X == x)
    X[:] = 4.0
    F._div_loop(X, 2.0, 1)               # 8 steps of x -> 2 / x: back to 4 (even count)
    assert np.allclose(X, 4.0, rtol=1e-15)
    X[:] = 2.0 ** 256
    F._sqrt_loop(X, 1)                   # 8 square roots: 2^(256 / 256) = 2
    assert np.all(X == 2.0)


def test_floor_formula_takes_the_binding_unit():
    mf = F.MachineFloor(fma_per_ns=10.0, div_per_ns=2.0, sqrt_per_ns=1.0, cpu="test", vector_bits=256)
    arith = F.OpCount("u", flops=100, div=0, sqrt=0, logic=10)
    assert arith.floor_ns(mf) == pytest.approx(100 / 20 + 10 / 10)
    divs = F.OpCount("u", flops=10, div=8, sqrt=6, logic=0)
    assert divs.floor_ns(mf) == pytest.approx(8 / 2 + 6 / 1)        # the divider binds, not the FMAs


def test_measured_floor_is_plausible():
    mf = F.machine_floor()
    # at least one lane-op per ns even on an old SSE2 core; divider slower than the FMA pipes
    assert mf.fma_per_ns > 1 and 0 < mf.div_per_ns < 2 * mf.fma_per_ns and 0 < mf.sqrt_per_ns < 2 * mf.fma_per_ns
    assert mf.vector_bits in (128, 256, 512) and mf.cpu
    assert json.loads(json.dumps(mf.to_dict()))["flops_per_ns"] == pytest.approx(2 * mf.fma_per_ns)


def test_comparison_carries_the_floor_multiple():
    fm = FloorMultiple("pose", cost_ns=30.0, floor_ns=10.0, ops="x")
    c = Comparison("k", "work", 1.0, "peer", 2.0, floor=fm)
    d = c.to_dict()
    assert d["floor_multiple"] == pytest.approx(3.0) and d["floor"]["cost_ns"] == 30.0
    assert "3.00x floor" in c.line()
    assert Comparison("k", "work", 1.0, "peer", 2.0).to_dict()["floor_multiple"] is None


_COUNT = r'''
import collections, re, numpy as np
from robomech.synthesis.puspu import _kernels as K
def count(disp):
    # the vector loop bodies of disp's own function (not of callees linked into its module, such
    # as the rare-path fixups)
    ir = disp.inspect_llvm(disp.signatures[0])
    own = "%d%s" % (len(disp.py_func.__name__), disp.py_func.__name__)
    out = []
    fn = ""
    for b in re.split(r"\n(?=[\w.]+:)", ir):
        head = fn
        fn = ([fn] + re.findall(r"define [^\n]*?@(\S+)\(", b))[-1]
        if not b.split(":", 1)[0].strip().startswith("vector.body") or own not in head:
            continue
        step = int(re.search(r"add (?:nuw )?(?:nsw )?i64 %index[\w.]*, (\d+)", b).group(1))
        c = collections.Counter()
        for line in b.splitlines():
            m = re.search(r"= (?:tail )?(fadd|fsub|fmul|fdiv|fneg|fcmp|select|and|or|xor|icmp|call)\b[^<]*(<(\d+) x)?", line)
            if not m:
                continue
            op = m.group(1)
            if op == "call":
                mm = re.search(r"@llvm\.(\w+)\.", line)
                if not mm:
                    continue
                op = mm.group(1)
            c[op] += int(m.group(3)) if m.group(3) else 1
        out.append({k: v / step for k, v in c.items()})
    return out
Q = np.random.default_rng(0).random((600, 3))
T = K.pose_trig_soa_serial(Q)
x, code = np.empty(512), np.empty(512, dtype=np.int64)
K._block_values(K._leg_constants(0.1, 0.2, 0.3), 0.3, np.ones(3), 0.0, 1.0, np.ones(3), 0.1, 0.1, 1.0, T, 0, 512, x, code)
K._trig_block(Q, 0, 512, np.empty((5, 512)), 0)
print(__import__("json").dumps({"block": count(K._block_values), "trig": count(K._trig_block)}))
'''


@pytest.mark.slow
def test_documented_gci_count_matches_the_optimised_ir(tmp_path):
    # compiled afresh (inspection needs uncached code), counted per pose in the vector loop bodies
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", _COUNT], capture_output=True, text=True, timeout=600, env=env)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    flop_ops = ("fadd", "fsub", "fmul", "fneg")
    # the block kernel runs two vector loops per pose (the legs, then 1/cond): their counts add
    block = {k: sum(c.get(k, 0) for c in got["block"]) for k in set().union(*got["block"])}
    assert len(got["block"]) == 2, got["block"]
    trig = max(got["trig"], key=lambda c: c.get("fmul", 0))
    flops = sum(block.get(k, 0) + trig.get(k, 0) for k in flop_ops) + 3      # + the sums
    assert block.get("sqrt") == F.GCI_POSE.sqrt and block.get("fdiv") == F.GCI_POSE.div
    assert abs(flops - F.GCI_POSE.flops) <= 0.1 * F.GCI_POSE.flops, flops


def test_paired_multiple_alternates_floor_and_kernel_and_takes_the_median_of_the_rounds(monkeypatch):
    # each round measures the floor, then the kernel: a machine that slows down between rounds
    # slows both sides of a round's ratio, so the multiple stays put where cost / floor of
    # separately taken medians would not
    order = []
    speed = iter([1.0, 1.0, 2.0, 2.0, 1.25, 1.25])      # the machine's slowdown, one value per measurement

    def floor_now(quick=False):
        order.append("floor")
        return F.MachineFloor(fma_per_ns=10.0 / next(speed), div_per_ns=1.0, sqrt_per_ns=1.0, cpu="t", vector_bits=256)

    slow = iter([1.0, 2.0, 1.25])

    def cost():
        order.append("kernel")
        next(speed)
        return 30.0 * next(slow)                          # 3x the floor in every round

    monkeypatch.setattr(F, "measure_floor", floor_now)
    count = F.OpCount("u", flops=200, div=0, sqrt=0, logic=0)   # 10 ns at 10 FMA lane-ops per ns
    fm = F.paired_multiple(cost, count, rounds=3)
    assert order == ["floor", "kernel"] * 3
    assert fm.ratios == pytest.approx((3.0, 3.0, 3.0)) and fm.multiple == pytest.approx(3.0)
    assert fm.cost_ns == pytest.approx(37.5) and fm.floor_ns == pytest.approx(12.5)
    d = json.loads(json.dumps(fm.to_dict(), allow_nan=False))
    assert d["rounds"] == 3 and d["multiple_range"] == pytest.approx([3.0, 3.0])
    assert "3.00x floor" in fm.text() and "over 3 alternated rounds" in fm.text()
    with pytest.raises(ValueError):
        F.paired_multiple(cost, count, rounds=0)


def test_a_single_measurement_multiple_is_cost_over_floor():
    fm = FloorMultiple("pose", cost_ns=30.0, floor_ns=10.0)
    assert fm.multiple == 3.0 and fm.to_dict()["multiple_range"] is None and "rounds" not in fm.text()


def test_the_gci_line_measures_its_floor_multiple_in_alternated_rounds():
    import math

    import numba

    from robomech.benchmarks.bench_puspu import _gci_floor
    from robomech.synthesis.puspu.design import get_preset
    from robomech.synthesis.puspu.workspace import DEFAULT_BOX, condition_sums

    d, Q = get_preset("thesis-table-3.5-row1"), DEFAULT_BOX.sample(4000, 0)
    threads = numba.get_num_threads()
    fm = _gci_floor(lambda: condition_sums(d, Q), 4000, quick=True)
    assert numba.get_num_threads() == threads                    # one thread while measuring, then restored
    assert len(fm.ratios) == 3 and all(math.isfinite(r) and r > 0 for r in fm.ratios)
    assert min(fm.ratios) <= fm.multiple <= max(fm.ratios) and fm.ops == F.GCI_POSE.describe()
