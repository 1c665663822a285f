import math

import pytest

from robomech.core import errors as E


def test_message_template_path_value_unit_rule():
    e = E.ModelValidationError("links[2].mass", -1.5, "kg", "must be positive")
    assert str(e) == "links[2].mass: -1.5 kg: must be positive"
    assert isinstance(e, ValueError) and isinstance(e, E.RobomechError)


def test_unreachable_pose_fields_and_message():
    e = E.UnreachablePoseError(leg=3, quantity="stroke", value=0.812, limit=(0.0, 0.6), margin=-0.212, unit="m")
    assert (e.leg, e.quantity, e.value, e.margin) == (3, "stroke", 0.812, -0.212)
    assert isinstance(e, ValueError)
    assert str(e).startswith("leg 3.stroke: 0.812 m: outside limit [0, 0.6] m")
    assert "margin -0.212 m" in str(e)
    d = e.to_dict()
    assert d["error_type"] == "UnreachablePoseError" and d["leg"] == 3


def test_diverged_error_is_runtime_error_with_fields():
    e = E.SimulationDivergedError(t=1.25, variable="q", index=2, value=math.nan, controller="mrac", scenario=7)
    assert isinstance(e, RuntimeError)
    assert "scenario 7: t=1.25 s: q[2]" in str(e) and "mrac" in str(e)
    assert e.to_dict()["value"] == "nan"  # JSON-safe


def test_singularity_error_is_arithmetic_error():
    e = E.SingularityError("direct", cond=1e13, sigma_min=1e-14)
    assert isinstance(e, ArithmeticError) and e.kind == "direct"


@pytest.mark.parametrize("cls", [E.ConfigError, E.UnreachablePoseError, E.SingularityError])
def test_user_errors_are_exit_2(cls):
    assert issubclass(cls, E.USER_ERRORS)
