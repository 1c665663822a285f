"""`robomech reproduce --quick`: writes index.html, results.json (strict JSON), claims.csv."""

import csv
import json
import re
import shutil
import subprocess
import sys

import pytest

from robomech.studies import STATUSES, load_studies


@pytest.fixture(scope="session")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    r = subprocess.run([sys.executable, "-m", "robomech", "reproduce", "--quick", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


def _reject(token):
    raise AssertionError(f"invalid JSON token {token}")


def test_files_written_and_strict_json(report_dir):
    for name in ("index.html", "results.json", "claims.csv"):
        assert (report_dir / name).is_file()
    doc = json.loads((report_dir / "results.json").read_text(), parse_constant=_reject)
    assert doc["provenance"]["robomech_version"]
    assert doc["summary"]["n_claims"] == sum(len(s.claims) for s in load_studies())


def test_every_claim_listed_with_valid_status(report_dir):
    rows = list(csv.DictReader((report_dir / "claims.csv").open()))
    ids = {c.id for s in load_studies() for c in s.claims}
    assert {r["id"] for r in rows} == ids
    for r in rows:
        assert r["status"] in STATUSES
        assert r["thesis"].strip() and r["place"].strip() and r["explanation"].strip()
        if r["status"] in ("reproduced", "differs"):
            assert r["robomech"].strip(), f"{r['id']}: status without a computed value"


def test_html_escapes_and_has_table_and_figure(report_dir):
    html = (report_dir / "index.html").read_text()
    assert "<table class='claims'>" in html
    assert re.search(r"<img [^>]*src=\"data:image/png;base64,", html)
    assert "<script" not in html.lower()


def test_claim_rules():
    from robomech.studies import ClaimResult

    with pytest.raises(ValueError, match="needs a computed value"):
        ClaimResult("x", "", "reproduced", "because")
    with pytest.raises(ValueError, match="must be one of"):
        ClaimResult("x", "1", "ok", "because")


def test_report_escapes_hostile_text(tmp_path):
    from robomech.report.reproduce import StudyRecord, write_report
    from robomech.studies import ClaimSpec, Study, StudyOutput

    st = Study("evil", "<script>alert(1)</script>", "synthesis", "x", (ClaimSpec("e1", "<b>", "\"&'"),))
    out = StudyOutput()
    out.claim("e1", "<img src=x onerror=alert(1)>", "differs", "=cmd()")
    rec = StudyRecord(st, out, 0.0)
    from robomech.report.reproduce import _fill_claims

    rec.claims = _fill_claims(st, out, None)
    write_report(tmp_path, [rec], quick=True, seed=0)
    html = (tmp_path / "index.html").read_text()
    assert "<script>alert" not in html and "<img src=x" not in html
    assert "&lt;script&gt;" in html


@pytest.mark.browser
def test_report_renders_in_headless_chromium(report_dir, tmp_path):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("headless Chromium not installed (Debian package 'chromium'); .ci/run installs it")
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=3000", "--dump-dom",
           (report_dir / "index.html").as_uri()]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    dom = r.stdout
    assert "claims" in dom and "<table" in dom, r.stderr[-2000:]
    assert "data:image/png;base64," in dom
    shot = tmp_path / "shot.png"
    subprocess.run([*cmd[:-2], f"--screenshot={shot}", "--window-size=1200,1600", cmd[-1]],
                   capture_output=True, timeout=120)
    assert shot.is_file() and shot.stat().st_size > 10_000
