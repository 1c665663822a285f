"""CLI contract: --help everywhere, --json is one document, exit codes 0/2/1."""

import json
import subprocess
import sys

import pytest

from robomech.cli.main import GROUPS, main


def run(*args, **kw):
    return subprocess.run([sys.executable, "-m", "robomech", *args], capture_output=True, text=True, timeout=120, **kw)


@pytest.mark.parametrize("group", ["reproduce", "bench", *GROUPS])
def test_help_for_every_group(group, capsys):
    with pytest.raises(SystemExit) as e:
        main([group, "--help"])
    assert e.value.code == 0
    assert "usage: robomech" in capsys.readouterr().out


def test_bad_input_exit_2_one_line_no_traceback():
    r = run("reproduce", "--only", "no_such_study", "--list")
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0 and "unknown study" in r.stderr


def test_usage_errors_name_where_once():
    # the top level says "command line" (not "robomech: error: robomech: ..."); a sub-command names itself
    r = run("--bogus")
    assert r.returncode == 2 and r.stderr.startswith("robomech: error: command line: ") and r.stderr.count("robomech:") == 1
    r = run("reproduce", "--seed")
    assert r.returncode == 2 and r.stderr.startswith("robomech: error: robomech reproduce: argument --seed")


def test_bad_seed_exit_2():
    r = run("reproduce", "--seed", "-3", "--list")
    assert r.returncode == 2 and "seed" in r.stderr and "Traceback" not in r.stderr


def test_list_json_is_one_document():
    r = run("reproduce", "--list", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert len(doc["studies"]) >= 7


def test_internal_error_exit_1(monkeypatch, capsys):
    import importlib

    cli = importlib.import_module("robomech.cli.main")  # the package exports the function `main` under that name

    def boom(args):
        raise ZeroDivisionError("kaboom")

    monkeypatch.setattr(cli, "_cmd_reproduce", boom)
    monkeypatch.delenv("ROBOMECH_DEBUG", raising=False)
    assert cli.main(["reproduce", "--list"]) == 1
    err = capsys.readouterr().err
    assert "internal error" in err and "Traceback" not in err


def test_bench_quick_json():
    r = run("bench", "--quick", "--json", "--only", "numjac")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    b = doc["benchmarks"][0]
    assert b["robomech_s"] > 0 and b["peer_s"] > 0 and b["speedup_vs_peer"] > 0


HOSTILE = {
    "unknown_key": ("quick: true\nsede: 3\n", "unknown key; did you mean 'seed'"),
    "duplicate_key": ("seed: 1\nseed: 2\n", "duplicate key"),
    "python_tag": ("seed: !!python/object/apply:os.getcwd []\n", "unsupported YAML tag"),
    "wrong_type": ("quick: {a: 1}\n", "quick"),
    "nan": ("seed: .nan\n", "must be finite"),
    "negative_seed": ("seed: -4\n", "seed"),
    "not_yaml": ("seed: [1, 2\n", "invalid YAML"),
}


@pytest.mark.parametrize("case", sorted(HOSTILE))
def test_hostile_config_exit_2_one_line(case, tmp_path):
    text, expect = HOSTILE[case]
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    r = run("reproduce", "--config", str(cfg), "--list")
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and r.stderr.strip().count("\n") == 0
    assert expect in r.stderr and str(cfg) in r.stderr


def test_config_applies(tmp_path):
    cfg = tmp_path / "c.json"
    cfg.write_text('{"only": ["control_rig"], "seed": 3}')
    r = run("reproduce", "--config", str(cfg), "--list", "--json")
    assert r.returncode == 0, r.stderr
    assert [s["name"] for s in json.loads(r.stdout)["studies"]] == ["control_rig"]


# ------------------------------------------------------------------ one line, exit 2, nothing else on stdout

def _one_error_line(capfd, argv, expect=""):
    code = main(argv)
    out, err = capfd.readouterr()
    assert code == 2, (argv, out, err)
    assert out == "" and err.endswith("\n") and err.count("\n") == 1, (argv, err)
    assert "usage:" not in err and "Traceback" not in err and "\x1b" not in err
    assert expect in err, err
    return err


def test_usage_errors_are_one_line_without_the_usage_block(capfd):
    _one_error_line(capfd, ["puspu", "ik", "--ze", "nan"], "argument --ze")
    _one_error_line(capfd, ["puspu"], "COMMAND")
    _one_error_line(capfd, ["nope"], "invalid choice")
    _one_error_line(capfd, ["puspu", "ik", "--no-such-option"], "unrecognized arguments")


def test_echoed_values_lose_control_characters(capfd, tmp_path):
    err = _one_error_line(capfd, ["puspu", "ik", "--preset", "\x1b[31mred\x1b[0m\nsecond line\r\u202e"], "unknown preset")
    assert "red" in err and "second line" in err and "\u202e" not in err and "\r" not in err
    bad = tmp_path / "a\x1b[31m\nb\u202e.yaml"          # a file name is echoed as it is, not as a repr
    bad.write_text("seed: [1, 2\n")
    err = _one_error_line(capfd, ["reproduce", "--config", str(bad), "--list"], "invalid YAML")
    assert "\u202e" not in err


def test_warnings_are_dropped_on_the_error_path(monkeypatch, capfd):
    import warnings

    cli = sys.modules["robomech.cli.main"]
    from robomech.core.errors import ConfigError

    def noisy(args):
        warnings.warn("overflow encountered in multiply", RuntimeWarning)
        raise ConfigError("x", 1.0, "m", "bad")

    def shown(message, category, filename, lineno, file=None, line=None):   # as outside pytest: to stderr
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))

    monkeypatch.setattr(warnings, "showwarning", shown)
    monkeypatch.setattr(cli, "_cmd_reproduce", noisy)
    _one_error_line(capfd, ["reproduce", "--list"], "x: 1 m: bad")


def test_json_stdout_carries_only_the_document_even_from_native_code(monkeypatch, capfd):
    import ctypes
    import os

    cli = sys.modules["robomech.cli.main"]
    from robomech.cli.common import Output

    def chatty(args):
        os.write(1, b"raw fd 1 noise\n")                  # what LAPACK's xerbla or MuJoCo's printf do
        ctypes.CDLL(None).printf(b"C stdio noise\n")
        print("python noise")
        return Output({"answer": 42})

    monkeypatch.setattr(cli, "_cmd_reproduce", chatty)
    assert main(["reproduce", "--list", "--json"]) == 0
    out, err = capfd.readouterr()
    assert json.loads(out) == {"answer": 42}
    assert "raw fd 1 noise" in err and "C stdio noise" in err and "python noise" in err


def test_os_errors_of_user_paths_exit_2(monkeypatch, capfd):
    cli = sys.modules["robomech.cli.main"]

    def denied(args):
        raise PermissionError(13, "Permission denied", "/somewhere/results.json")

    monkeypatch.setattr(cli, "_cmd_reproduce", denied)
    _one_error_line(capfd, ["reproduce", "--list"], "/somewhere/results.json: Permission denied")


def test_corrupt_sweep_database_exit_2(tmp_path, capfd):
    cfg = tmp_path / "s.yaml"
    cfg.write_text("kind: builtin.pendulum\n")
    out = tmp_path / "run"
    assert main(["control", "sweep", "--config", str(cfg), "--out", str(out), "--json"]) == 0
    capfd.readouterr()
    (out / "sweep.sqlite").write_bytes(b"this is not sqlite" * 200)
    _one_error_line(capfd, ["control", "sweep", "--config", str(cfg), "--out", str(out), "--resume"], "sweep database")


def test_out_must_be_a_usable_folder(tmp_path, capfd, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _one_error_line(capfd, ["puspu", "path", "--out", "", "--n", "3"], "non-empty path")
    (tmp_path / "f").write_text("x")
    _one_error_line(capfd, ["puspu", "path", "--out", "f", "--n", "3"], "not a folder")
    _one_error_line(capfd, ["puspu", "path", "--out", "f/sub", "--n", "3"], "is not a folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]      # nothing written into the cwd


def test_file_arguments_must_be_regular_files(tmp_path, capfd):
    import os

    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for bad, rule in (("/dev/zero", "not a regular file"), (str(fifo), "not a regular file"),
                      (str(tmp_path), "is a folder"), (str(tmp_path / "missing.yaml"), "no such file")):
        _one_error_line(capfd, ["reproduce", "--config", bad, "--list"], rule)
        _one_error_line(capfd, ["puspu", "dynamics", "--trajectory", bad], rule)
        _one_error_line(capfd, ["balance", "fourbar", "--config", bad], rule)


def test_bounded_int_says_the_bound():
    import argparse

    from robomech.cli.common import bounded_int

    t = bounded_int(1, 100, "samples")
    assert t("7") == 7 and t("1e2") == 100 and t("1_0") == 10
    for bad in ("0", "101", "1" + "0" * 30, "9" * 5000, "2.5", "nan", "", "1e400"):
        with pytest.raises(argparse.ArgumentTypeError, match=r"\[1, 100\] samples"):
            t(bad)


def test_balance_fourbar_names_the_bad_field(tmp_path, capfd):
    import yaml

    from robomech.balancing.config import PRESETS

    cfg = {**PRESETS["fourbar"]["case-I"]}
    cfg["bodies"] = [dict(b) for b in cfg["bodies"]]
    cfg["bodies"][0]["com"] = 1e300
    p = tmp_path / "f.yaml"
    p.write_text(yaml.safe_dump(cfg))
    err = _one_error_line(capfd, ["balance", "fourbar", "--config", str(p)], "bodies[0].com: 1e+300 m: must lie in")
    assert "inf" not in err and "mass" not in err


def test_one_line_folds_and_caps():
    from robomech.cli.common import one_line

    assert one_line("a\x1b[1;31mb\x1b[0m\n\tc\x07") == "ab c"
    assert len(one_line("x" * 5000)) == 1000
