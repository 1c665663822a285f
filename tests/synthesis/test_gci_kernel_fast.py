"""The vectorised (structure-of-arrays, branch-free) GCI kernel against the scalar reference route.

The reference is the original scalar kernel (libm sin/cos/acos, early returns), kept in
``_kernels`` as ``inverse_condition_samples_reference``; the oracle for the values is
``np.linalg.cond`` (LAPACK SVD) on the NumPy IK + Jacobian. The fast kernel contracts multiply-adds
(FMA); its uncontracted twin (``exact=True``) is the block route as it was before, the "same
numbers" reference.
"""

import math

import numba as nb
import numpy as np
import pytest

from robomech.synthesis.puspu import _kernels as K
from robomech.synthesis.puspu.design import sample_designs
from robomech.synthesis.puspu.jacobian import jacobian_from_state
from robomech.synthesis.puspu.kinematics import leg_state
from robomech.synthesis.puspu.workspace import DEFAULT_BOX, _CHUNK, condition_sums, inverse_condition_numpy


def _args(d, Q):
    return (float(d.platform_radius), float(d.base_radius), d.link_length, float(d.base_angle),
            float(d.platform_angle), d.stroke, d.branch, np.ascontiguousarray(np.cos(d.joint_limits)),
            float(d.platform_radius), Q)


def _kappa(d, Q, ok):
    # sigma_1^2 / (sigma_2 sigma_3) of the scaled J: the closed form's error grows with it
    # (det(J~) of a nearly rank-deficient J~ cancels), the SVD's with sigma_1 / sigma_3 <= it
    J = jacobian_from_state(d, leg_state(d, Q))
    J = J * np.array([1.0, 1.0 / float(d.platform_radius), 1.0 / float(d.platform_radius)])
    sv = np.linalg.svd(np.where(ok[:, None, None], J, np.eye(3)), compute_uv=False)
    return sv[:, 0] ** 2 / (sv[:, 1] * sv[:, 2])


def test_block_kernel_matches_reference_and_numpy_cond(rng, make_designs, make_poses):
    D = make_designs(rng, 12)
    # joint limits on most designs, so every reason code (and their order) is exercised
    limits = rng.uniform(math.radians(40), math.radians(85), (12, 2))
    limits[:3] = math.pi
    rb = D.base_radius
    stroke = np.stack([np.where(np.arange(12) % 3 == 0, 1.2 * rb, 0.0),
                       np.where(np.arange(12) % 3 == 1, 1.6 * rb, 2.0 * rb)], -1)     # short rails
    D = D.with_values(joint_limits=limits, stroke=stroke)
    worst = 0.0
    unreachable = reachable = 0
    seen = set()
    for i in range(12):
        d = D[i]
        Q = make_poses(rng, 6000)
        v, why = K.inverse_condition_samples(*_args(d, Q))
        v_ref, why_ref = K.inverse_condition_samples_reference(*_args(d, Q))
        ref, ok = inverse_condition_numpy(d, Q)
        # identical verdicts, and the same first failing leg and reason, pose by pose
        assert np.array_equal(why, why_ref)
        assert np.array_equal(ok, why == 0)
        assert np.all(v[~ok] == 0.0) and np.all(np.isfinite(v))
        unreachable += int((~ok).sum())
        seen.update(np.unique(why).tolist())
        kappa = _kappa(d, Q, ok)
        tol = 2e-12 + 1e-14 * kappa[ok]
        err = np.abs(v[ok] - ref[ok]) / ref[ok]
        err_ref = np.abs(v_ref[ok] - ref[ok]) / ref[ok]
        assert np.all(err <= tol), float(np.max(err / tol, initial=0.0))
        assert np.all(err_ref <= tol)          # the tolerance is the old route's accuracy too
        worst = max(worst, float(np.max(err / tol, initial=0.0)))
        reachable += int(ok.sum())
    assert 0.2 < unreachable / (reachable + unreachable) < 0.8    # both branches exercised
    assert seen == {0, 1, 2, 3, 4, 5}, seen
    assert worst > 0.0


@pytest.mark.parametrize("estrin", [False, True])
def test_cos_third_acos_matches_libm(estrin):
    @nb.njit
    def ev(r, estrin):
        out = np.empty_like(r)
        for i in range(r.shape[0]):
            out[i] = K.cos_third_acos_estrin(r[i]) if estrin else K.cos_third_acos(r[i])
        return out

    r = np.concatenate([np.linspace(-1.0, 1.0, 200_001), [-1.0, -1.0 + 1e-16, 1.0 - 1e-16, 1.0, 0.0]])
    got = ev(r, estrin)
    assert np.max(np.abs(got - np.cos(np.arccos(r) / 3.0))) <= 4.5e-16
    assert got[-5] == pytest.approx(0.5, abs=2e-16) and got[-2] == pytest.approx(1.0, abs=2e-16)


def test_branchless_sincos_is_bit_identical_to_branchy(rng):
    @nb.njit
    def both(x):
        a = np.empty((4, x.shape[0]))
        for i in range(x.shape[0]):
            a[0, i], a[1, i] = K.sincos(x[i])
            a[2, i], a[3, i] = K.sincos_branchless(x[i])
        return a

    x = np.concatenate([rng.uniform(-50, 50, 100_000), np.arange(-8, 9) * (math.pi / 4)])
    a = both(x)
    assert np.array_equal(a[0], a[2]) and np.array_equal(a[1], a[3])


def _lane_sum(v, square=False):
    # the kernel's order: pose i of a chunk into lane i % 8, lanes combined pairwise; the squares
    # accumulate by fused multiply-add (one rounding of x * x + lane, computed exactly here)
    from fractions import Fraction

    lanes = [0.0] * 8
    for i, x in enumerate(v):
        if square:
            lanes[i % 8] = float(Fraction(float(x)) ** 2 + Fraction(lanes[i % 8]))
        else:
            lanes[i % 8] += x
    return ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3])) + ((lanes[4] + lanes[5]) + (lanes[6] + lanes[7]))


def test_sums_are_the_lane_ordered_sums_of_the_per_pose_values(rng):
    # the chunked, sub-blocked, threaded kernel adds exactly the per-pose values, in its lane order
    D = sample_designs(3, rng)
    Q = DEFAULT_BOX.sample(2 * _CHUNK + 777, 5)
    s1, s2, cnt = condition_sums(D, Q)
    nchunks = -(-Q.shape[0] // _CHUNK)
    per = -(-Q.shape[0] // nchunks)
    for i in range(3):
        v, why = K.inverse_condition_samples(*_args(D[i], Q))
        t1 = t2 = 0.0
        for c in range(nchunks):
            t1 += _lane_sum(v[c * per:(c + 1) * per])
            t2 += _lane_sum(v[c * per:(c + 1) * per], square=True)
        assert s1[i] == t1 and s2[i] == t2 and cnt[i] == int((why == 0).sum())
        # the lane order is not the plain order: the test would see a change of it
        assert abs(t1 - float(np.sum(v))) <= 1e-12 * t1


def test_fma_kernel_gives_todays_numbers(rng, make_designs, make_poses):
    # the contracted kernel against its exact twin: per pose within rounding (scaled by the
    # conditioning, as against the SVD), the GCI sums to 1e-12 relative, the same verdicts
    D = make_designs(rng, 6)
    for i in range(6):
        d = D[i]
        Q = make_poses(rng, 20_000)
        v, why = K.inverse_condition_samples(*_args(d, Q))
        ve, whye = K.inverse_condition_samples(*_args(d, Q), True)
        assert np.array_equal(why, whye)
        ok = why == 0
        kappa = _kappa(d, Q, ok)
        rel = np.abs(v[ok] - ve[ok]) / ve[ok]
        assert np.all(rel <= 1e-12 + 1e-14 * kappa[ok]) and np.median(rel) <= 1e-15
        assert not np.array_equal(v, ve)            # contraction does change bits: FMA is in use
        s1, s2, cnt = condition_sums(d, Q)
        assert cnt == int(ok.sum())
        assert abs(s1 - ve.sum()) <= 1e-12 * ve.sum() and abs(s2 - (ve ** 2).sum()) <= 1e-12 * (ve ** 2).sum()
    T, Te = K.pose_trig_soa_serial(Q), K.pose_trig_soa_serial(Q, True)
    assert np.max(np.abs(T - Te)) <= 2.3e-16


@nb.njit(error_model="numpy")       # IEEE division, as in the kernels
def _fast_and_wide(J, s):
    a = (J[0, 0], J[0, 1], J[0, 2], J[1, 0], J[1, 1], J[1, 2], J[2, 0], J[2, 1], J[2, 2])
    v, safe = K._inv_cond9_fast(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], s)
    return v, safe, K._inv_cond9(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], s, K.cos_third_acos_estrin)


def _random_jacobians(rng, n):
    # J = U diag(sv) V^T with sigma ratios from 1 to 1e-5, plus plain Gaussian ones
    U = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
    V = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
    sv = 10.0 ** -rng.uniform(0.0, 5.0, (n, 3))
    sv[:, 0] = 1.0
    J = np.einsum("nij,nj,nkj->nik", U, sv, V)
    J[: n // 4] = rng.normal(size=(n // 4, 3, 3))
    return J


def test_fast_closed_form_matches_svd_and_flags_its_range(rng):
    # the two-division-fewer closed form against LAPACK over 4 decades of conditioning; where
    # tr(M) leaves [1e-40, 1e40] its products (up to tr^6) overflow or underflow, which it flags
    s = 0.7
    J = _random_jacobians(rng, 4000)
    sv = np.linalg.svd(J * np.array([1.0, s, s]), compute_uv=False)
    ref = sv[:, 2] / sv[:, 0]
    kappa = sv[:, 0] ** 2 / (sv[:, 1] * sv[:, 2])
    for c, in_range in ((1.0, True), (1e15, True), (1e-15, True), (1e30, False), (1e-30, False)):
        got = np.array([_fast_and_wide(c * j, s) for j in J])
        v, safe, wide = got[:, 0], got[:, 1], got[:, 2]
        tol = (2e-12 + 1e-14 * kappa) * ref
        assert np.all(np.abs(wide - ref) <= tol)                # the wide-ranged form everywhere
        if in_range:
            assert np.all(safe == 1.0) and np.all(np.abs(v - ref) <= tol), c
        else:
            assert np.all(safe == 0.0), c
            assert np.mean(np.abs(v - ref) <= tol) < 0.5, c     # wrong there: the flag is needed
    v, safe, _ = _fast_and_wide(np.zeros((3, 3)), s)
    assert v == 0.0 and not safe                               # a zero J (tr = 0): 0, via the fixup


def test_cond_fixup_recomputes_exactly_the_flagged_reachable_poses(rng):
    J = _random_jacobians(rng, 8)
    c = np.array([1.0, 1e30, 1e-30, 1e30, 1.0, 1e-35, 1e35, 1.0])
    code = np.array([0, 0, 0, 3, 0, 0, 0, 1])
    W = np.ascontiguousarray((J * c[:, None, None]).reshape(8, 9).T)
    x = np.full(8, -1.0)
    K._cond_fixup(W, code, 0.5, x)
    sv = np.linalg.svd(J * np.array([1.0, 0.5, 0.5]), compute_uv=False)
    ref = sv[:, 2] / sv[:, 0]
    flagged = (code == 0) & (c != 1.0)
    assert np.allclose(x[flagged], ref[flagged], rtol=1e-9, atol=0.0)
    assert np.all(x[~flagged] == -1.0)                         # in range or unreachable: left alone


def test_fused_and_shared_trigonometry_paths_agree_bitwise(rng):
    # one design computes the pose trigonometry inside the kernel, a population shares it
    D = sample_designs(4, rng)
    Q = DEFAULT_BOX.sample(9000, 6)
    whole = condition_sums(D, Q)
    for i in range(4):
        one = condition_sums(D[i], Q)
        assert one[0] == whole[0][i] and one[1] == whole[1][i] and one[2] == whole[2][i]


@pytest.mark.parametrize("n", [1 << 17, 3 * (1 << 16) + 5])
def test_box_sampler_matches_numpy_formula_and_leaves_the_generator_alike(n):
    # large samples are drawn in segments on several threads from advanced copies of the generator
    from robomech.core.rng import make_rng
    from robomech.synthesis.puspu.workspace import PoseBox

    box = PoseBox(0.013, 0.77, 0.3, 1.1)
    g, g_ref = make_rng(3), make_rng(3)
    g.integers(0, 2 ** 31, dtype=np.uint32)             # a buffered 32-bit half must survive
    g_ref.integers(0, 2 ** 31, dtype=np.uint32)
    Q = box.sample(n, g)
    U = g_ref.random((n, 3))
    ref = np.column_stack([box.z_min + (box.z_max - box.z_min) * U[:, 0],
                           math.pi / 2 - box.tilt_x_max * (2 * U[:, 1] - 1),
                           -math.pi / 2 - box.tilt_y_max * (2 * U[:, 2] - 1)])
    assert np.array_equal(Q, ref)
    assert g.bit_generator.state == g_ref.bit_generator.state
    assert np.array_equal(g.random(4), g_ref.random(4))


@pytest.mark.parametrize("shared", [True, False])
def test_threaded_and_serial_kernels_agree_bitwise(rng, shared, monkeypatch):
    # condition_sums claims task ranges on several threads; any split gives the serial bits
    from robomech.synthesis.puspu import workspace as W

    D = sample_designs(5, rng) if shared else sample_designs(1, rng)
    Q = DEFAULT_BOX.sample(9 * _CHUNK + 11, 9)
    T = K.pose_trig_soa_serial(Q) if shared else np.empty((5, 0))
    args = (D.platform_radius, D.base_radius, D.link_length, D.base_angle, D.platform_angle, D.stroke, D.branch,
            np.ascontiguousarray(np.cos(D.joint_limits)), np.ascontiguousarray(D.platform_radius), Q, T,
            -(-Q.shape[0] // _CHUNK))
    ref = K.gci_kernel_serial(*args)
    for threads in (2, 3):
        monkeypatch.setattr(W, "gci_threads", lambda: threads)
        got = condition_sums(D if shared else D[0], Q)
        assert all(np.array_equal(np.ravel(x), y) for x, y in zip(got, ref))
    assert np.all(ref[2] > 0)


def test_run_tasks_covers_every_task_once_and_reraises():
    from robomech.synthesis.puspu.workspace import run_tasks

    hits = np.zeros(1000, int)

    def fn(a, b):
        hits[a:b] += 1

    run_tasks(fn, 1000, threads=3, grain=7)
    assert np.all(hits == 1)

    def bad(a, b):
        raise ValueError("boom")

    with pytest.raises(ValueError, match="boom"):
        run_tasks(bad, 10, threads=2)
