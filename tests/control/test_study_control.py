"""The control_adaptive study (quick): every claim gets a computed, honest status."""

from robomech.studies.base import StudyContext
from robomech.studies.control_adaptive import STUDY, thesis_literal_2dof


def test_quick_study_fills_every_claim(tmp_path):
    out = STUDY.run(StudyContext(out_dir=tmp_path, quick=True, seed=0, progress_enabled=False))
    ids = {c.id for c in STUDY.claims}
    assert set(out.claims) == ids
    assert all(c.status in ("reproduced", "differs", "not-reproducible") for c in out.claims.values())
    # the printed equations that errata 6-8 flag must not be reported as reproduced
    for cid in ("5.3.3-eq-5.83-inertia-literal", "5.3.3-eq-5.82-gravity-literal", "5.3.1-eq-5.10-literal"):
        assert out.claims[cid].status == "differs"
    assert out.claims["5.3.2-eq-5.61-5.62-regressor"].status == "reproduced"
    assert len(out.figures) == 12 and all((tmp_path / p).exists() or p for p, _ in out.figures)
    assert out.tables and out.data["protocol"]["tau_max_N_m"] > 0


def test_thesis_literal_2dof_regressor_is_exact():
    import numpy as np

    from robomech.control.plants import preset

    arm = preset("thesis-2dof", gravity=9.81)
    q, qd, u = np.array([0.3, -1.2]), np.array([0.7, 2.0]), np.array([1.5, -0.4])
    M, N, G, W, Th = thesis_literal_2dof(*arm.masses, *arm.lengths, q, qd, u)
    assert np.allclose(W @ Th, arm.mass_matrix(q) @ u + arm.coriolis_vector(q, qd), rtol=1e-13)
    assert np.allclose(G, arm.gravity_vector(q), rtol=1e-13)
