"""The control CLI: plant diagnostics, simulate, compare, tune, bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

from robomech.control.plants import preset


def _run(*args):
    p = subprocess.run([sys.executable, "-m", "robomech", "control", *args], capture_output=True, text=True,
                       timeout=300)
    return p.returncode, p.stdout, p.stderr


def test_plant_json_matches_api():
    rc, out, err = _run("plant", "--preset", "thesis-3dof", "--q=10deg,0.2,-0.3", "--qd=1,0,2", "--qdd=0.5,0.5,0",
                        "--payload", "5", "--gravity", "9.81", "--json")
    assert rc == 0, err
    d = json.loads(out)
    arm = preset("thesis-3dof", payload=5.0, gravity=9.81)
    q, qd, qdd = np.array([np.deg2rad(10), 0.2, -0.3]), np.array([1.0, 0, 2]), np.array([0.5, 0.5, 0])
    assert np.allclose(d["M"], arm.mass_matrix(q), rtol=1e-14)
    assert np.allclose(d["coriolis"], arm.coriolis_vector(q, qd), rtol=1e-14)
    assert np.allclose(d["gravity"], arm.gravity_vector(q), rtol=1e-14)
    W, Th = np.array(d["W"]), np.array(d["Theta"])
    assert np.allclose(W @ Th, arm.inverse_dynamics(q, qd, qdd), rtol=1e-12)
    assert len(d["theta_names"]) == Th.size


def test_plant_bad_input_exit_2():
    rc, out, err = _run("plant", "--preset", "thesis-2dof", "--q=1,2,3")
    assert rc == 2 and "must have 2 entries" in err and "Traceback" not in err
    rc, out, err = _run("plant", "--preset", "thesis-2dof", "--q=1,2", "--payload=-3")
    assert rc == 2 and "payload" in err


def test_simulate_compare_tune(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("plant: {preset: thesis-1dof, payloads: [0, 10]}\n"
                   "reference: {kind: step, target: 1.0}\n"
                   "controllers:\n  - {family: pid, gains: {kp: 3, ki: 1, kd: 3}}\n"
                   "  - {family: hybrid, gains: {kp: 3, ki: 1, kd: 3, gamma: 1, F: 1}}\n"
                   "t_end: 20\ntune: {maxiter: 1, popsize: 2, t_end: 5}\n")
    rc, out, err = _run("simulate", "--config", str(cfg), "--out", str(tmp_path / "s"), "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert len(d["scenarios"]) == 4 and (tmp_path / "s" / "results.json").is_file()
    assert (tmp_path / "s" / "traces.csv").is_file()
    rc, out, err = _run("compare", "--config", str(cfg), "--json")
    assert rc == 0, err
    table = json.loads(out)["table"]
    assert [r["payload_kg"] for r in table] == [0.0, 10.0]
    # the adaptive hybrid keeps its convergence time when the payload grows; PID slows down
    conv = table[1]["convergence_s"]
    assert conv["hybrid"] is not None and (conv["pid"] is None or conv["hybrid"] < conv["pid"])
    assert table[1]["fastest_first"][0] == "hybrid"
    rc, out, err = _run("tune", "--config", str(cfg), "--json")
    assert rc == 0, err
    assert {t["family"] for t in json.loads(out)["tuned"]} == {"pid", "hybrid"}


def test_config_errors_exit_2(tmp_path):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("plant: {preset: thesis-1dof}\ncontrollers:\n  - {family: pid, gains: {kp: -3}}\n")
    rc, out, err = _run("simulate", "--config", str(cfg))
    assert rc == 2 and "kp" in err
    cfg.write_text("plant: {preset: thesis-1dof}\ncontrolers: []\n")
    rc, out, err = _run("compare", "--config", str(cfg))
    assert rc == 2 and "controlers" in err
