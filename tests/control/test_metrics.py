"""Metrics against closed-form responses."""

import numpy as np
import pytest

from robomech.control.metrics import (iae, itae, overshoot, payload_sensitivity, peak_torque, rms_error,
                                      settling_time)
from robomech.core.errors import ConfigError


def test_first_order_step_metrics():
    t = np.linspace(0.0, 20.0, 200001)
    tau = 2.0
    y = (1.0 - np.exp(-t / tau))[None, :, None]
    r = np.ones_like(y)
    # 2 % band: exp(-t/tau) = 0.02 -> t = tau ln 50
    assert settling_time(t, y, 1.0, band=0.02)[0, 0] == pytest.approx(tau * np.log(50), abs=2e-4)
    assert overshoot(y, 1.0)[0, 0] == 0.0
    assert iae(t, y, r)[0, 0] == pytest.approx(tau * (1 - np.exp(-10)), rel=1e-8)
    assert itae(t, y, r)[0, 0] == pytest.approx(tau ** 2 * (1 - 11 * np.exp(-10)), rel=1e-7)
    assert rms_error(t, y, r)[0, 0] == pytest.approx(np.sqrt(tau / 2 * (1 - np.exp(-20)) / 20), rel=1e-7)


def test_underdamped_overshoot_and_not_settled():
    t = np.linspace(0, 10, 10001)
    zeta, wn = 0.2, 2.0
    wd = wn * np.sqrt(1 - zeta ** 2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta ** 2) * np.sin(wd * t))
    ov = overshoot(y[None, :, None], 1.0)[0, 0]
    assert ov == pytest.approx(np.exp(-np.pi * zeta / np.sqrt(1 - zeta ** 2)), rel=1e-4)
    # ends outside a 0.1 % band: not settled within the record
    assert settling_time(t, y[None, :, None], 1.0, band=0.001)[0, 0] == np.inf


def test_peak_and_sensitivity_and_errors():
    tau = np.zeros((2, 5, 3))
    tau[1, 2, 1] = -7.0
    assert peak_torque(tau)[1, 1] == 7.0
    y = np.zeros((3, 4, 2))
    y[2, 1, 0] = 0.5
    assert payload_sensitivity(y)[0] == 0.5 and payload_sensitivity(y)[1] == 0.0
    with pytest.raises(ConfigError, match="shape"):
        settling_time(np.arange(3.0), np.zeros((1, 4, 1)), 1.0)
    with pytest.raises(ConfigError, match="band"):
        settling_time(np.arange(3.0), np.zeros((1, 3, 1)), 1.0, band=1.5)
