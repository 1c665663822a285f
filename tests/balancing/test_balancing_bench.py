"""The balancing benchmarks run and check their peers' answers (Pinocchio, MuJoCo)."""

import pytest

from robomech.benchmarks.bench_balancing import BENCHMARKS


@pytest.mark.parametrize("name", sorted(BENCHMARKS))
def test_benchmark_runs_quick(name):
    pytest.importorskip("pinocchio" if "shaking" in name else "mujoco")
    (cmp,) = BENCHMARKS[name](True)
    assert cmp.robomech_s > 0 and cmp.peer_s > 0
