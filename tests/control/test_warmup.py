"""Compile announcements (robomech.core.progress.CompileNotice), `robomech warmup` and the cold-start
benchmark. Small freshly defined numba functions stand in for the kernels, so nothing here compiles for
long; no assertion depends on timing (GRACE_S is set to 0 where an announcement is expected)."""

import importlib
import io
import json
import sys

import numba as nb
import pytest

from robomech.core import progress
from robomech.core.progress import compile_notice


def _fresh():
    """A numba function nobody has compiled yet (a new closure each call, no disk cache)."""
    @nb.njit(cache=False)
    def f(x):
        return x * 2.0
    return f


@pytest.fixture
def no_grace(monkeypatch):
    monkeypatch.setattr(progress, "GRACE_S", 0.0)


def test_a_compilation_is_announced_once_and_a_warm_call_is_silent(no_grace):
    f = _fresh()
    s = io.StringIO()
    with compile_notice("test kernels (one)", 12.0, stream=s, enabled=True) as note:
        assert f(1.0) == 2.0
    out = s.getvalue().splitlines()
    assert note.compiled and note.functions == ["_fresh.<locals>.f"]
    assert out[0] == "robomech: compiling test kernels (one), one-time, about 12 s"
    assert out[-1].startswith("robomech: compiled test kernels (one) in ") and len(out) == 2
    s2 = io.StringIO()
    with compile_notice("test kernels (one)", 12.0, stream=s2, enabled=True) as again:
        f(3.0)
    assert not again.compiled and s2.getvalue() == ""


def test_a_signature_loaded_from_the_disk_cache_is_not_announced(tmp_path, monkeypatch, no_grace):
    (tmp_path / "cached_mod_for_notice.py").write_text(
        "import numba as nb\n\n@nb.njit(cache=True)\ndef g(x):\n    return x + 1.0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    mod = importlib.import_module("cached_mod_for_notice")
    with compile_notice("cached", stream=io.StringIO(), enabled=True) as first:
        mod.g(1.0)
    assert first.compiled
    del sys.modules["cached_mod_for_notice"]
    mod = importlib.import_module("cached_mod_for_notice")  # new dispatcher: nothing compiled in-process
    assert not mod.g.signatures
    s = io.StringIO()
    with compile_notice("cached", stream=s, enabled=True) as second:
        assert mod.g(1.0) == 2.0
    assert not second.compiled and s.getvalue() == ""
    assert mod.g.stats.cache_hits  # it came from the disk cache


def test_nested_notices_record_and_only_the_outermost_announces(no_grace):
    f = _fresh()
    outer_s, inner_s = io.StringIO(), io.StringIO()
    with compile_notice("outer", stream=outer_s, enabled=True) as outer:
        with compile_notice("inner", stream=inner_s, enabled=True) as inner:
            f(1.0)
    assert outer.compiled and inner.compiled
    assert "compiling outer" in outer_s.getvalue() and inner_s.getvalue() == ""


def test_notices_can_be_switched_off(no_grace, monkeypatch):
    monkeypatch.setenv("ROBOMECH_COMPILE_NOTICE", "0")
    s = io.StringIO()
    with compile_notice("off", stream=s) as note:
        _fresh()(1.0)
    assert note.compiled and s.getvalue() == ""


def test_simulate_names_the_laws_and_joints_it_compiles_for(monkeypatch):
    from robomech.control.controllers import PID, HorowitzMRAC
    from robomech.control.plants import preset
    from robomech.control.references import Step
    from robomech.control.sim import batch

    seen = []
    real = progress.compile_notice

    def spy(what, estimate_s=None, **kw):
        seen.append((what, estimate_s))
        return real(what, estimate_s, **kw)

    monkeypatch.setattr(progress, "compile_notice", spy)
    arm = preset("thesis-1dof")
    batch.simulate(arm, [PID(kp=4.0, kd=2.0), HorowitzMRAC(nominal=arm)], Step(1.0), t_end=0.01)
    assert seen[-1][0] == "control kernels (PID, MRAC; 1 joint)"
    # compiled in this process now: no estimate the next time (nothing left to compile)
    batch.simulate(arm, [PID(kp=4.0, kd=2.0)], Step(1.0), t_end=0.01)
    assert seen[-1] == ("control kernels (PID; 1 joint)", None)


def _tiny_cases(monkeypatch):
    from robomech.cli import warmup
    from robomech.control.sim.warm import WarmCase

    f = _fresh()
    case = WarmCase("test.tiny", "tiny test kernel", 1.0, lambda: f(2.0))
    monkeypatch.setattr(warmup, "cases", lambda groups: [case])


def test_warmup_json_says_what_it_compiled_and_stdout_stays_json(monkeypatch, capsys, no_grace):
    from robomech.cli.main import main

    _tiny_cases(monkeypatch)
    monkeypatch.setattr(progress, "_NOTICES_ENABLED", None)
    assert main(["warmup", "control", "--json"]) == 0
    cap = capsys.readouterr()
    doc = json.loads(cap.out)
    assert doc["compiled"] == ["test.tiny"] and doc["cases"][0]["compiled"] is True
    assert doc["cases"][0]["functions"] == ["_fresh.<locals>.f"]
    assert "robomech: compiling tiny test kernel, one-time" in cap.err
    assert main(["warmup", "control", "--json"]) == 0  # second time: loaded, silent
    cap = capsys.readouterr()
    assert json.loads(cap.out)["compiled"] == [] and cap.err == ""


def test_warmup_groups():
    from robomech.cli.warmup import GROUP_HELP, cases
    from robomech.core.errors import ConfigError

    every = [c.name for c in cases(["all"])]
    assert len(every) == len(set(every))
    assert {n.split(".")[0] for n in every} == {"control", "puspu"}
    assert [c.name for c in cases(["puspu", "puspu"])] == ["puspu.gci", "puspu.trace", "puspu.dynamics"]
    assert set(every) == {c.name for g in GROUP_HELP for c in cases([g])}
    with pytest.raises(ConfigError, match="unknown warm-up group"):
        cases(["nope"])


def test_warmup_unknown_group_exits_2_one_line(capsys):
    from robomech.cli.main import main

    assert main(["warmup", "nope"]) == 2
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0 and "unknown warm-up group" in err


def test_a_warmup_case_runs_the_real_scalar_kernel():
    from robomech.control.sim.warm import cases

    res = cases()["control"][0].run()  # the 1-joint scalar kernel, two steps, every law it covers
    assert res.q.shape[0] == 10 and not res.diverged.any()


def test_coldstart_runs_only_when_named(monkeypatch):
    import robomech.benchmarks as B

    ran = []
    monkeypatch.setattr(B, "_collect", lambda: {"fast": lambda q: ran.append("fast") or [],
                                                "coldstart": lambda q: ran.append("coldstart") or []})
    B.run_benchmarks()
    assert ran == ["fast"]
    B.run_benchmarks(only=["coldstart"])
    assert ran == ["fast", "coldstart"]
    assert "coldstart" in B._on_request()


def test_coldstart_times_a_cold_and_a_warm_child(monkeypatch):
    from robomech.benchmarks import bench_coldstart as C

    # a command without numba kernels keeps this fast; the mechanism is the same
    monkeypatch.setattr(C, "COMMANDS", {"control compare": ("control", "plant", "--preset", "thesis-1dof",
                                                            "--q", "0", "--json")})
    (comp,) = C.bench_coldstart(quick=True)
    assert comp.name == "coldstart control compare" and comp.peer == "warm second run"
    assert comp.robomech_s > 0 and comp.peer_s > 0 and "NOT announced" in comp.work


def test_warmup_for_a_robot_runs_its_default_commands_and_refuses_a_bad_file(tmp_path, capsys):
    """``warmup --urdf FILE``: the robot alone (no group named), both default robot configs' laws; a
    missing or malformed robot is refused before any compile, exit 2 with one line."""
    pytest.importorskip("pinocchio")
    from pathlib import Path

    from robomech.cli.main import main

    urdf = Path(__file__).resolve().parents[2] / "examples" / "robots" / "two_link_continuous.urdf"
    assert main(["warmup", "--list", "--json", "--urdf", str(urdf)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [c["name"] for c in doc["cases"]] == ["robot.simulate", "robot.compare"]
    assert "slotine-li" in doc["cases"][1]["what"]
    assert main(["warmup", "--json", "--urdf", str(urdf)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["groups"] == [] and doc["robot"] is True and len(doc["cases"]) == 2
    assert main(["warmup", "puspu", "--list", "--json", "--urdf", str(urdf)]) == 0  # a group and the robot
    assert [c["name"] for c in json.loads(capsys.readouterr().out)["cases"]][-2:] == ["robot.simulate", "robot.compare"]
    bad = tmp_path / "bad.urdf"
    bad.write_text(urdf.read_text().replace('type="continuous"', 'type="hinge"', 1))
    for f in (bad, tmp_path / "missing.urdf"):
        assert main(["warmup", "--urdf", str(f)]) == 2
        err = capsys.readouterr().err
        assert err.strip().count("\n") == 0 and "Traceback" not in err
