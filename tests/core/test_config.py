import json

import pytest

from robomech.core.config import (Angle, PositiveLength, Seed, StrictModel, config_hash, load_config,
                                  parse_text, validate)
from robomech.core.errors import ConfigError


class Link(StrictModel):
    length: PositiveLength
    mass: float = 1.0


class Demo(StrictModel):
    name: str = "demo"
    angle: Angle = 0.0
    links: list[Link] = []
    seed: Seed = 0


def test_units_and_defaults():
    d = validate({"angle": "30 deg", "links": [{"length": "300 mm"}]}, Demo)
    assert abs(d.angle - 0.5235987755982988) < 1e-15
    assert d.links[0].length == pytest.approx(0.3)


def test_unknown_key_did_you_mean():
    with pytest.raises(ConfigError, match=r"links\[0\]\.lenght: unknown key; did you mean 'length'\?"):
        validate({"links": [{"lenght": 1.0}]}, Demo)


def test_negative_length_names_field_value_unit_rule():
    with pytest.raises(ConfigError, match=r"links\[1\]\.length: -1\.5 m: must be positive"):
        validate({"links": [{"length": 1.0}, {"length": -1.5}]}, Demo)


def test_angle_that_looks_like_degrees_rejected():
    with pytest.raises(ConfigError, match="looks like degrees"):
        validate({"angle": 30}, Demo)


def test_wrong_unit_dimension():
    with pytest.raises(ConfigError, match="measures mass, expected length"):
        validate({"links": [{"length": "3 kg"}]}, Demo)


@pytest.mark.parametrize("seed", [-1, 1.5, "abc", True])
def test_bad_seed(seed):
    with pytest.raises(ConfigError, match="seed"):
        validate({"seed": seed}, Demo)


def test_duplicate_yaml_key():
    with pytest.raises(ConfigError, match="duplicate key"):
        parse_text("a: 1\nb: 2\na: 3\n", "c.yaml")


def test_python_tag_never_constructs(tmp_path):
    sentinel = tmp_path / "pwned"
    text = f"x: !!python/object/apply:os.system ['touch {sentinel}']\n"
    with pytest.raises(ConfigError, match="unsupported YAML tag"):
        parse_text(text, "c.yaml")
    assert not sentinel.exists()


@pytest.mark.parametrize("text", ["x: .nan\n", "x: .inf\n", "x: [1, -.inf]\n"])
def test_yaml_nan_inf_rejected(text):
    with pytest.raises(ConfigError, match="finite"):
        parse_text(text, "c.yaml")


def test_json_nan_rejected():
    with pytest.raises(ConfigError, match="NaN"):
        parse_text('{"x": NaN}', "c.json", "json")


def test_wrong_type():
    with pytest.raises(ConfigError, match="name"):
        validate({"name": {"a": 1}}, Demo)


def test_deep_nesting_and_size_caps():
    with pytest.raises(ConfigError, match="deeper"):
        parse_text("[" * 200 + "]" * 200, "c.yaml")
    with pytest.raises(ConfigError, match="larger than"):
        parse_text("a: " + "x" * 2_000_000, "c.yaml")


def test_billion_laughs_capped():
    text = "a: &a [x,x,x,x,x,x,x,x,x]\n" + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)}]\n"
        for i in range(8))
    import time

    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="after expanding aliases"):
        parse_text(text, "bomb.yaml")
    assert time.perf_counter() - t0 < 1.0


def test_load_config_file_json_and_yaml(tmp_path):
    p = tmp_path / "c.json"
    p.write_text(json.dumps({"angle": "10 deg"}))
    assert load_config(p, Demo).angle > 0
    p = tmp_path / "c.yaml"
    p.write_text("angle: 0.1\nlinks:\n  - length: 2\n")
    cfg = load_config(p, Demo)
    assert cfg.links[0].length == 2.0
    with pytest.raises(ConfigError, match="no such config file"):
        load_config(tmp_path / "missing.yaml", Demo)
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(b"a: \xff\xfe\n")
    with pytest.raises(ConfigError, match="UTF-8"):
        load_config(bad, Demo)


def test_config_hash_stable_and_sensitive():
    a = validate({"angle": 0.1}, Demo)
    b = validate({"angle": 0.1}, Demo)
    c = validate({"angle": 0.2}, Demo)
    assert config_hash(a) == config_hash(b) != config_hash(c)


def test_models_are_frozen():
    d = validate({}, Demo)
    with pytest.raises(Exception):
        d.angle = 1.0
