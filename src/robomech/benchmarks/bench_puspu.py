"""3PU*S-PU benchmarks: vectorised numba GCI and compliance-trace kernels vs straightforward NumPy.

* ``puspu_gci``: the condition-index sums over 10^6 poses (quick: 10^5) of one design, vs
  the per-pose NumPy route (batched IK + Jacobian, ``np.linalg.cond`` on (N, 3, 3)).
* ``puspu_gci_sampled``: the same end to end, drawing the poses (``global_condition_index``);
  the peer draws the same poses.
* ``puspu_trace``: ``trace(C_c)`` of a 75-design population at eq. 3.51's pose vs the
  vectorised NumPy route (batched Jacobian, ``np.linalg.inv``, matrix products).
* ``puspu_gci_population``: the 75 x 10^4 GCI evaluation issue 4's NSGA-II needs per
  generation, vs the NumPy route.

The GCI lines carry the kernel's single-thread CPU time per (design, pose) as a multiple of the
machine's floor for :data:`robomech.benchmarks.floor.GCI_POSE`, floor and kernel measured in alternation.
"""

from __future__ import annotations

import numpy as np

from robomech.core.bench import compare


def _numpy_trace(D, q):
    from robomech.synthesis.puspu.stiffness import joint_compliance

    return np.trace(joint_compliance(D, q), axis1=-2, axis2=-1)


def _threads() -> int:
    from robomech.synthesis.puspu.workspace import gci_threads

    return gci_threads()


def _gci_floor(fn, units: int, quick: bool = False):
    """Single-thread CPU ns per (design, pose) of ``fn`` against the GCI floor, the two measured in
    alternation (:func:`robomech.benchmarks.floor.paired_multiple`)."""
    import numba

    from robomech.benchmarks.floor import GCI_POSE, cpu_min_seconds, paired_multiple

    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        fn()
        return paired_multiple(lambda: cpu_min_seconds(fn) / units * 1e9, GCI_POSE, rounds=3 if quick else 5)
    finally:
        numba.set_num_threads(old)


def bench_gci(quick: bool):
    from robomech.synthesis.puspu.design import get_preset
    from robomech.synthesis.puspu.workspace import DEFAULT_BOX, condition_sums, inverse_condition_numpy

    n = 100_000 if quick else 1_000_000
    d = get_preset("thesis-table-3.5-row1")
    Q = DEFAULT_BOX.sample(n, 0)
    condition_sums(d, Q[:1000])            # compile / load the cache outside the timing
    return [compare("puspu_gci", f"GCI sums over {n} poses, one design (vectorised numba, {_threads()} threads)",
                    lambda: condition_sums(d, Q), "NumPy IK+J, np.linalg.cond", lambda: inverse_condition_numpy(d, Q),
                    repeats=5 if quick else 15, peer_repeats=1 if quick else 3, target_s=0.05 * n / 1_000_000,
                    floor=_gci_floor(lambda: condition_sums(d, Q), n, quick))]


def bench_gci_sampled(quick: bool):
    from robomech.synthesis.puspu.design import get_preset
    from robomech.synthesis.puspu.workspace import DEFAULT_BOX, global_condition_index, inverse_condition_numpy

    n = 100_000 if quick else 1_000_000
    d = get_preset("thesis-table-3.5-row1")
    global_condition_index(d, 1000, seed=1)
    return [compare("puspu_gci_sampled", f"global_condition_index incl. drawing {n} poses ({_threads()} threads)",
                    lambda: global_condition_index(d, n, seed=1), "same poses drawn + NumPy IK+J, np.linalg.cond",
                    lambda: inverse_condition_numpy(d, DEFAULT_BOX.sample(n, 1)), repeats=5 if quick else 15,
                    peer_repeats=1 if quick else 3, target_s=0.05 * n / 1_000_000,
                    floor=_gci_floor(lambda: global_condition_index(d, n, seed=1), n, quick))]


def bench_gci_population(quick: bool):
    from robomech.synthesis.puspu.design import sample_designs
    from robomech.synthesis.puspu.workspace import DEFAULT_BOX, condition_sums, inverse_condition_numpy

    D = sample_designs(75, 0)
    S = 2_000 if quick else 10_000
    Q = DEFAULT_BOX.sample(S, 0)
    condition_sums(D, Q[:100])
    return [compare("puspu_gci_population", f"GCI sums, 75 designs x {S} poses (one NSGA-II generation)",
                    lambda: condition_sums(D, Q), "NumPy IK+J, np.linalg.cond",
                    lambda: inverse_condition_numpy(D.reshape(75, 1), Q), repeats=5 if quick else 15, peer_repeats=1,
                    target_s=0.05 * 75 * S / 1_000_000, floor=_gci_floor(lambda: condition_sums(D, Q), 75 * S, quick))]


def bench_trace(quick: bool):
    from robomech.synthesis.puspu.design import HOME_POSE, sample_designs
    from robomech.synthesis.puspu.stiffness import compliance_trace

    D = sample_designs(75, 0)
    compliance_trace(D, HOME_POSE)
    assert np.allclose(compliance_trace(D, HOME_POSE), _numpy_trace(D, HOME_POSE), rtol=1e-12)
    return [compare("puspu_trace", "trace(C_c) of 75 designs at eq. 3.51's pose (numba kernel)",
                    lambda: compliance_trace(D, HOME_POSE), "vectorised NumPy (batched J, inv, matmul)",
                    lambda: _numpy_trace(D, HOME_POSE), repeats=5, number=50 if quick else 200, target_s=200e-6)]


BENCHMARKS = {"puspu_gci": bench_gci, "puspu_gci_sampled": bench_gci_sampled, "puspu_gci_population": bench_gci_population,
              "puspu_trace": bench_trace}
