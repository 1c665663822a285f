"""Faults a newcomer met with their own robot (outside-tester round): a 1-DOF URDF, joint limits, a stiff arm
under the built-in robot config, ``--dt``, and a ranking in which no controller settled."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
TWO_LINK = ROOT / "examples" / "robots" / "two_link_continuous.urdf"


def _cli(*args, cwd=None):
    p = subprocess.run([sys.executable, "-m", "robomech", "control", *args], capture_output=True, text=True,
                       timeout=600, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


def _pendulum(path: Path, izz: float = 0.001, axis: str = "0 1 0", mass: float = 1.0, com_z: float = -0.5,
              dynamics: str = '<dynamics damping="0.1" friction="0.05"/>') -> Path:
    """A 1-DOF URDF: one revolute joint about ``axis``, a rod of ``mass`` with its CoM at ``(0, 0, com_z)``."""
    path.write_text(f"""<?xml version="1.0"?>
<robot name="pendulum">
  <link name="base"/>
  <link name="rod"><inertial><origin xyz="0 0 {com_z}"/><mass value="{mass}"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="{izz}"/></inertial></link>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="rod"/><axis xyz="{axis}"/>
    <limit lower="-3" upper="3" effort="50" velocity="5"/>{dynamics}</joint>
</robot>
""")
    return path


# ------------------------------------------------------------------ a 1-DOF URDF arm


def test_one_dof_urdf_regressor_has_its_rows(tmp_path):
    """eigenpy returns Pinocchio's 1 x 10 regressor of a 1-DOF arm as a 1-D array: W must still be (1, 13)
    and satisfy W(q, qd, qd, a) theta = M a + c + g + f (Pinocchio's RNEA and the friction model)."""
    pytest.importorskip("pinocchio")
    from robomech.control.robots import load_urdf

    arm = load_urdf(_pendulum(tmp_path / "p.urdf"), payload=0.3, payload_com=(0.0, 0.0, -1.0))
    q, qd, a = np.array([0.3]), np.array([-0.7]), np.array([2.0])
    W = arm.regressor(q, qd, qd, a)
    assert W.shape == (1, 13)
    assert np.allclose(W @ arm.theta(), arm.inverse_dynamics(q, qd, a), rtol=1e-12, atol=1e-12)
    # v != qd: the Christoffel form C(q, qd) v is zero for one joint, so W theta = M a + g + f(qd)
    W2 = arm.regressor(q, qd, np.array([5.0]), a)
    assert np.allclose(W2 @ arm.theta(), arm.mass_matrix(q) @ a + arm.gravity_vector(q) + arm.friction(qd),
                       rtol=1e-12)


def test_one_dof_urdf_arm_of_the_python_path_has_regressor_rows(tmp_path):
    """The same for control.plants.UrdfArm (the Python URDF path): W (1, 10) with W Theta = M qdd + c + g."""
    pytest.importorskip("pinocchio")
    from robomech.control.plants import UrdfArm

    arm = UrdfArm(str(_pendulum(tmp_path / "p.urdf")))
    q, qd, a = np.array([0.3]), np.array([-0.7]), np.array([2.0])
    W = arm.regressor(q, qd, a)
    assert W.shape == (1, 10)
    want = arm.mass_matrix(q) @ a + arm.coriolis_vector(q, qd) + arm.gravity_vector(q)
    assert np.allclose(W @ arm.theta(), want, rtol=1e-12, atol=1e-12)


def test_one_dof_urdf_plant_command_exit_0(tmp_path):
    pytest.importorskip("pinocchio")
    rc, out, err = _cli("plant", "--urdf", str(_pendulum(tmp_path / "p.urdf")), "--q", "0.3", "--qd", "1",
                        "--qdd", "2", "--json")
    assert rc == 0, err
    d = json.loads(out)
    W, th = np.array(d["W"]), np.array(d["Theta"])
    assert W.shape == (1, 13)
    rhs = np.array(d["M"]) @ [2.0] + np.array(d["coriolis"]) + np.array(d["gravity"]) + np.array(d["friction"])
    assert np.allclose(W @ th, rhs, rtol=1e-12)


def test_one_dof_urdf_adaptive_law_in_the_numpy_loop(tmp_path):
    """Slotine-Li on a 1-DOF URDF in the NumPy/Pinocchio loop (which evaluates the regressor): it ran into the
    1-D regressor before; it now runs, and with the true parameters as its start it tracks like computed torque."""
    pytest.importorskip("pinocchio")
    from robomech.control.controllers import SlotineLi
    from robomech.control.references import Quintic
    from robomech.control.robots import load_urdf, simulate_arm

    arm = load_urdf(_pendulum(tmp_path / "p.urdf"))
    c = SlotineLi(lam=10.0, kd=5.0, gamma=np.zeros(13), theta0=arm.theta(), tau_max=100.0)
    res = simulate_arm(arm, [c], Quintic(target=[0.4], duration=0.5), t_end=0.6, dt=1e-3, engine="python")
    assert res.engine == "python" and not res.diverged.any()
    assert np.abs(res.q[0, :, 0] - res.r[0, :, 0]).max() < 1e-8


# ------------------------------------------------------------------ URDF joint limits


@pytest.mark.parametrize("limit, field, rule", [
    ('lower="1" upper="-1" effort="9" velocity="1"', "limit.lower", "1 rad: must not exceed upper = -1 rad"),
    ('lower="nan" upper="1" effort="9" velocity="1"', "limit", "'lower' must be 1 finite number(s)"),
    ('lower="-1" upper="inf" effort="9" velocity="1"', "limit", "'upper' must be 1 finite number(s)"),
    ('lower="-1" upper="1" effort="-5" velocity="1"', "limit.effort", "must be non-negative"),
    ('lower="-1" upper="1" effort="9" velocity="x"', "limit", "'velocity' must be 1 number(s)"),
    # Pinocchio's reader (urdfdom) failed here with "not a valid URDF model" and printed its own lines on stderr
    ('lower="-1" upper="1"', "limit", "missing attribute 'effort'"),
    ('lower="-1" upper="1" effort="9"', "limit", "missing attribute 'velocity'"),
])
def test_urdf_joint_limits_are_checked(tmp_path, limit, field, rule):
    pytest.importorskip("pinocchio")
    from robomech.control.robots import load_urdf
    from robomech.core.errors import ModelValidationError

    text = TWO_LINK.read_text().replace('<joint name="elbow" type="continuous">', '<joint name="elbow" '
                                        'type="revolute">').replace('<limit effort="100" velocity="10"/><dynamics '
                                                                    'damping="0.05"', f'<limit {limit}/><dynamics '
                                                                                      'damping="0.05"')
    f = tmp_path / "bad.urdf"
    f.write_text(text)
    with pytest.raises(ModelValidationError) as e:
        load_urdf(f)
    assert f"joint 'elbow'.{field}" in str(e.value) and rule in str(e.value)
    rc, out, err = _cli("simulate", "--urdf", str(f), "--json")
    assert rc == 2 and out == "" and err.strip().splitlines() == [f"robomech: error: {e.value}"]


def test_urdf_limit_of_a_locked_joint_and_equal_limits(tmp_path):
    """A reversed limit is refused on a joint that is locked too (the file is wrong); lower == upper is legal
    (example-robot-data's double pendulum writes 0, 0)."""
    pytest.importorskip("pinocchio")
    from robomech.control.robots import load_urdf
    from robomech.core.errors import ModelValidationError

    bad = tmp_path / "bad.urdf"
    bad.write_text(TWO_LINK.read_text().replace('<limit lower="0" upper="0.02"', '<limit lower="0.5" upper="-0.5"'))
    with pytest.raises(ModelValidationError, match="finger_slide'.limit.lower: 0.5 m: must not exceed upper"):
        load_urdf(bad)
    ok = tmp_path / "ok.urdf"
    ok.write_text(TWO_LINK.read_text().replace('<limit lower="0" upper="0.02"', '<limit lower="0" upper="0"'))
    assert load_urdf(ok).n == 2
    rc, out, err = _cli("simulate", "--urdf", str(bad), "--json")
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1 and "Traceback" not in err


# ------------------------------------------------------------------ the step of a stiff arm


def test_stable_dt_against_the_closed_form_rate(tmp_path):
    """PD on one joint about the gravity axis: the closed loop is ``[[0, 1], [-kp/I, -kd/I]]``, whose spectral
    radius is known in closed form; stable_dt's rate is that one, its step the largest of the 1-2-5 series with
    dt * rate <= 0.5, and dt_max where the loop is soft."""
    pytest.importorskip("pinocchio")
    from robomech.control.controllers import PDGravity
    from robomech.control.references import Quintic
    from robomech.control.robots import load_urdf
    from robomech.control.robots.sim import stable_dt

    izz = 0.004   # the CoM on the axis: I = izz; gravity along the axis: no gravity torque
    arm = load_urdf(_pendulum(tmp_path / "p.urdf", izz=izz, axis="0 0 1", com_z=0.0), viscous=0.0, coulomb=0.0)
    I = float(arm.mass_matrix([0.0])[0, 0])
    assert I == pytest.approx(izz, rel=1e-12)
    kp, kd = 100.0, 20.0
    rho = float(np.abs(np.linalg.eigvals(np.array([[0.0, 1.0], [-kp / I, -kd / I]]))).max())
    ref = Quintic(target=[0.5], duration=1.0)
    dt, rate = stable_dt(arm, [PDGravity(kp=kp, kd=kd, tau_max=1e3)], ref, payloads=[0.0], dt_max=1e-3)
    assert rate == pytest.approx(rho, rel=1e-5)
    series = sorted(float(f"{k}e{e}") for k in (1, 2, 5) for e in range(-9, -2))
    assert dt in series and dt * rho <= 0.5 and series[series.index(dt) + 1] * rho > 0.5
    soft, _ = stable_dt(arm, [PDGravity(kp=1.0, kd=0.1, tau_max=1e3)], ref, dt_max=1e-3)
    assert soft == 1e-3


def test_builtin_robot_config_fits_its_step_to_a_stiff_arm(tmp_path):
    """``control simulate --urdf`` with no config on an arm whose closed loop is too stiff for the built-in
    1 ms (most of example-robot-data's arms: light wrists, no armature) was refused with exit 2 and no way to
    pass a step; it now runs at a step that suits the arm, says so on stderr, and the JSON says which."""
    pytest.importorskip("pinocchio")
    # no friction (its Coulomb smoothing adds fc / eps / I to the rate); kd / I = 4000 1/s
    urdf = _pendulum(tmp_path / "stiff.urdf", izz=0.005, axis="0 0 1", com_z=0.0, dynamics="")
    rc, out, err = _cli("simulate", "--urdf", "stiff.urdf", "--json", cwd=tmp_path)
    assert rc == 0, err
    d = json.loads(out)
    assert d["dt_s"] == 1e-4   # 0.5 / 4000 = 1.25e-4, down the 1-2-5 series
    assert "robomech: note: dt = 0.0001 s instead of the built-in 0.001 s" in err and "--dt" in err
    assert not any(s["diverged"] for s in d["scenarios"]) and not d["failures"]
    ct = [s for s in d["scenarios"] if s["controller"] == "computed-torque"]
    assert ct and all(max(s["rms_error_rad"]) < 1e-9 for s in ct)
    # an explicit --dt is honoured: too large -> exit 2 naming the way out, one line
    rc, out, err = _cli("simulate", "--urdf", str(urdf), "--dt", "1ms", "--json")
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "too large for RK4" in err and "--dt on the command line, or the config's dt" in err
    rc, out, err = _cli("simulate", "--urdf", str(urdf), "--dt", "0.2ms", "--json")
    assert rc == 0, err
    assert json.loads(out)["dt_s"] == 2e-4 and "note: dt" not in err
    rc, out, err = _cli("simulate", "--urdf", str(urdf), "--dt", "0", "--json")
    assert rc == 2 and "--dt" in err and len(err.strip().splitlines()) == 1


def test_dt_flag_keeps_the_recording_interval(tmp_path):
    """--dt replaces the config's dt; record_every follows so the recorded traces keep their 10 ms spacing."""
    pytest.importorskip("pinocchio")
    out = tmp_path / "o"
    rc, stdout, err = _cli("simulate", "--urdf", str(TWO_LINK), "--dt", "0.5ms", "--out", str(out), "--json")
    assert rc == 0, err
    assert json.loads(stdout)["dt_s"] == 5e-4
    import csv

    rows = [r for r in csv.DictReader(open(out / "traces.csv")) if r["scenario"] == "0"]
    t = np.array([float(r["t_s"]) for r in rows])
    assert np.allclose(np.diff(t), 0.01) and t[-1] == pytest.approx(2.0)


# ------------------------------------------------------------------ a ranking where nothing settled


def test_compare_names_no_fastest_when_none_settled(tmp_path):
    """With no controller settled, ``compare`` printed the first controller as "fastest"; now it ranks only
    the settled ones (JSON ``fastest_first``, ``not_settled``) and says that none settled."""
    cfg = tmp_path / "c.yaml"
    cfg.write_text("plant: {preset: thesis-1dof, payloads: [0]}\n"
                   "reference: {kind: step, target: 1.0}\n"
                   "controllers:\n  - {family: pid, gains: {kp: 3, ki: 1, kd: 3}}\n"
                   "  - {family: hybrid, gains: {kp: 3, ki: 1, kd: 3, gamma: 1, F: 1}}\n"
                   "t_end: 0.2\n")
    rc, out, err = _cli("compare", "--config", str(cfg), "--json")
    assert rc == 0, err
    row, = json.loads(out)["table"]
    assert row["convergence_s"] == {"pid": None, "hybrid": None}
    assert row["fastest_first"] == [] and row["not_settled"] == ["pid", "hybrid"]
    rc, out, err = _cli("compare", "--config", str(cfg))
    assert rc == 0, err
    assert "fastest: none (no controller settled)" in out and "fastest: pid" not in out


def test_urdf_link_mass_and_inertia_are_bounded(tmp_path):
    """A link of 1e300 kg was read and diverged in the first 0.1 s (NaN state); it is refused up front."""
    pytest.importorskip("pinocchio")
    from robomech.control.robots import load_urdf
    from robomech.core.errors import ModelValidationError

    f = tmp_path / "heavy.urdf"
    f.write_text(TWO_LINK.read_text().replace('<mass value="1.5"/>', '<mass value="1e300"/>', 1))
    with pytest.raises(ModelValidationError, match=r"link 'fore'.inertial.mass: 1e\+300 kg: at most 1e\+06 kg"):
        load_urdf(f)
    f.write_text(TWO_LINK.read_text().replace('izz="0.021"', 'izz="1e200"', 1).replace('iyy="0.021"', 'iyy="1e200"', 1))
    with pytest.raises(ModelValidationError, match=r"link 'fore'.inertial.inertia: 1e\+200 kg\*m\^2: entries at most"):
        load_urdf(f)
    f.write_text(TWO_LINK.read_text().replace('<mass value="1.5"/>', '<mass value="1e6"/>', 1))
    assert load_urdf(f).n == 2   # the bound itself is legal


# ------------------------------------------------------------------ tuning: a box the step cannot integrate


def test_tune_arm_warns_of_a_box_its_step_cannot_integrate(tmp_path):
    """With the step check off (as the search must run), a candidate whose closed loop is too fast for dt
    diverges by RK4 instability and is scored 1e6 like an unstable controller: the box was cut silently.
    tune_arm now checks the box's upper corner first and warns, naming the step that would do."""
    import warnings

    pytest.importorskip("pinocchio")
    from robomech.control.references import Quintic
    from robomech.control.robots import load_urdf
    from robomech.control.robots.sim import simulate_arm
    from robomech.control.tuning import build, tune_arm

    arm = load_urdf(TWO_LINK)
    ref = Quintic(target=[0.3, 0.3], duration=0.3)
    kw = dict(t_end=0.4, dt=2e-3, tau_max=1e9, maxiter=1, popsize=2, seed=0)   # no torque limit to hold it
    wide = {"kp": (2.0, 4.0), "kd": (3.0, 4.0)}
    with pytest.warns(RuntimeWarning, match=r"tune.dt = 0.002 s is too large for the search box of pid on this arm: "
                                            r"at its upper corner \(kp=1e\+04, ki=100, kd=1e\+04\)") as rec:
        tune_arm("pid", arm, ref, bounds=wide, **kw)
    msg = str(rec[0].message)
    ok = float(msg.split("tune.dt <= ")[1].split(" s")[0])
    # the warning is right: the corner diverges at 2 ms and not at the step it names
    corner = build("pid", {"kp": 1e4, "ki": 100.0, "kd": 1e4}, arm, 1e9)
    run = dict(t_end=0.4, check_step=False, xmax=1e8, on_divergence="record")
    assert simulate_arm(arm, [corner], ref, dt=2e-3, **run).diverged.all()
    assert not simulate_arm(arm, [corner], ref, dt=ok, **run).diverged.any()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        assert tune_arm("pid", arm, ref, **kw).cost < 1e6     # the default box at this step: no warning
        kw["dt"] = ok
        tr = tune_arm("pid", arm, ref, bounds=wide, **kw)     # nor the wide box at the step named
    assert tr.cost < 1e6 and 1e3 <= tr.gains["kd"] <= 1e4


def test_a_mimic_joint_is_named_as_such_when_locked(tmp_path):
    """A <mimic> elbow was locked with the note "off the main chain", which it is not (the tool hangs off it)."""
    pytest.importorskip("pinocchio")
    from robomech.control.robots import load_urdf

    f = tmp_path / "mimic.urdf"
    f.write_text(TWO_LINK.read_text().replace('<limit effort="100" velocity="10"/><dynamics damping="0.05"',
                                              '<mimic joint="shoulder" multiplier="2"/><limit effort="100" '
                                              'velocity="10"/><dynamics damping="0.05"', 1))
    arm = load_urdf(f)
    assert arm.joint_names == ["shoulder"] and arm.payload_frame == "tool"
    assert "locked at 0 (off the main chain): finger_slide" in arm.notes
    assert "locked at 0 (<mimic> joints: not coupled to the joint they mimic): elbow" in arm.notes


def test_sweep_says_when_its_scenarios_failed(tmp_path):
    """A robot sweep whose every scenario was refused (dt too large for the arm) printed "done 1, failed 0":
    those count tasks. The failed scenarios are now counted beside them (text and JSON)."""
    pytest.importorskip("pinocchio")
    _pendulum(tmp_path / "stiff.urdf", izz=0.005, axis="0 0 1", com_z=0.0, dynamics="")
    (tmp_path / "s.yaml").write_text("kind: control.simulate\ngrid:\n  robot: [stiff.urdf]\n  kp: [100, 200]\n"
                                     "fixed: {controller: pd-gravity, kd: 20, t_end: 0.5 s, move_time: 0.4 s}\n")
    rc, out, err = _cli("sweep", "--config", "s.yaml", "--out", "runs/a", cwd=tmp_path)
    assert rc == 0, err
    assert "tasks done 1, failed 0" in out and "failed scenarios: 2 of 2" in out
    import csv

    rows = list(csv.DictReader(open(tmp_path / "runs" / "a" / "results.csv")))
    assert [r["status"] for r in rows] == ["failed", "failed"] and "too large for RK4" in rows[0]["reason"]
    rc, out, err = _cli("sweep", "--config", "s.yaml", "--out", "runs/b", "--json", cwd=tmp_path)
    assert rc == 0, err
    assert json.loads(out)["failed_scenarios"] == 2


# ------------------------------------------------------------------ MJCF inertials

MJCF = """<mujoco model="two">
  <worldbody>
    <body name="upper">
      <joint name="j1" type="hinge" axis="0 1 0"/>
      <inertial pos="0.25 0 0" mass="2" diaginertia="0.002 0.042 0.042"/>
      <body name="fore" pos="0.5 0 0">
        <joint name="j2" type="hinge" axis="0 1 0"/>
        <inertial pos="0.2 0 0" mass="1.5" {fore}/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.mark.parametrize("fore, match", [
    ('diaginertia="0.0015 0.021 0.021"', None),
    ('fullinertia="0.0015 0.021 0.021 0 0 0"', None),
    ('diaginertia="nan 0.021 0.021"', r"body 'fore'.inertial.diaginertia: 'nan 0.021 0.021': 'diaginertia' must be 3 "
                                      r"finite"),
    ('diaginertia="0.0015 -0.021 0.021"', r"body 'fore'.inertial.inertia: .*must be positive semi-definite"),
    ('fullinertia="0.0015 0.021 0.021 0 0 inf"', r"body 'fore'.inertial.fullinertia: .*must be 6 finite"),
    ('diaginertia="1e-4 1e-4 0.021"', r"triangle inequality"),
])
def test_mjcf_inertials_are_checked(tmp_path, fore, match):
    """Pinocchio's MJCF reader took a NaN inertia or a negative mass as it was, and the arm simulated."""
    pytest.importorskip("pinocchio")
    from robomech.control.robots import load_mjcf
    from robomech.core.errors import ModelValidationError

    f = tmp_path / "a.xml"
    f.write_text(MJCF.format(fore=fore))
    if match is None:
        assert load_mjcf(f).n == 2
        return
    with pytest.raises(ModelValidationError, match=match):
        load_mjcf(f)


def test_mjcf_negative_mass_exit_2(tmp_path):
    pytest.importorskip("pinocchio")
    f = tmp_path / "a.xml"
    f.write_text(MJCF.format(fore='diaginertia="0.0015 0.021 0.021"').replace('mass="1.5"', 'mass="-1.5"'))
    rc, out, err = _cli("simulate", "--mjcf", str(f), "--json")
    assert rc == 2 and out == ""
    assert err.strip().splitlines() == [f"robomech: error: {f}: body 'fore'.inertial.mass: -1.5 kg: must be positive "
                                        "(or 0: a massless body)"]
