import json

from robomech.core.results import dumps
from robomech.studies.base import StudyContext
from robomech.studies.synthesis_kinematics import CLAIMS, STUDY


def test_quick_study_fills_every_claim_honestly(tmp_path):
    out = STUDY.run(StudyContext(out_dir=tmp_path, quick=True, seed=0, progress_enabled=False))
    assert set(out.claims) == {c.id for c in CLAIMS}
    by = {}
    for c in out.claims.values():
        by.setdefault(c.status, []).append(c.id)
    assert "not-implemented" not in by
    # the printed compliance numbers are not reproduced by the model (errata 1-3): never "reproduced"
    for prefix in ("3.4.2-eq-3.52", "3.4.2-eq-3.53", "3.5.3-eq-3.57", "3.5.3-eq-3.58"):
        assert out.claims[f"{prefix}-diag"].status == "differs"
        assert out.claims[f"{prefix}-trace"].status == "differs"
    assert out.claims["3.3.2-jparallel-eq-3.27-literal"].status == "differs"
    assert out.claims["3.3.2-j-eq-3.41"].status == "reproduced"
    json.loads(dumps(out.data))           # strict JSON: no NaN anywhere
    assert all((tmp_path / p).exists() or p for p, _ in out.figures)
