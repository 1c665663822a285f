"""Adaptive control of serial arms under payload change (thesis chapter 5).

Public API (SI units, radians):

* :mod:`robomech.control.plants`: :class:`PlanarArm` (1/2/3/n-link, payload batch, gravity on/off,
  friction, ``regressor`` W and ``theta``), :func:`preset` (``thesis-1dof`` ...), :class:`UrdfArm`.
* :mod:`robomech.control.controllers`: :class:`PID`, :class:`HorowitzMRAC`, :class:`SadeghMRAC`,
  :func:`hybrid`, :class:`ComputedTorque`, :class:`PDGravity`, :class:`SlotineLi`, :class:`DCAL`,
  :class:`Robustness` (projection, sigma-modification, dead-zone).
* :mod:`robomech.control.references`: :class:`Step`, :class:`Quintic`, :class:`Sine`.
* :mod:`robomech.control.simulate`: ``simulate`` (batched RK4, numba; import it from the submodule,
  ``from robomech.control.simulate import simulate``, since the submodule shares its name), :class:`Scenario`,
  :class:`SimResult`, :func:`simulate_reference` (SciPy), :func:`step_check`, :func:`evaluate`.
* :mod:`robomech.control.metrics`: settling time, overshoot, IAE/ITAE, RMS, peak torque, payload sensitivity.
* :mod:`robomech.control.tuning`: :func:`tune` (the fair-comparison protocol), :func:`build`.

Importing this package is cheap; the numba kernels compile (or load from cache) on first use.
"""

_WHERE = {
    "DCAL": "controllers", "PID": "controllers", "ComputedTorque": "controllers", "HorowitzMRAC": "controllers",
    "PDGravity": "controllers", "Robustness": "controllers", "SadeghMRAC": "controllers", "SlotineLi": "controllers",
    "hybrid": "controllers", "PRESETS": "plants", "PlanarArm": "plants", "UrdfArm": "plants", "preset": "plants",
    "Quintic": "references", "Sine": "references", "Step": "references", "Scenario": "simulate",
    "SimResult": "simulate", "simulate_reference": "simulate", "step_check": "simulate",
}

__all__ = sorted(_WHERE)


def __getattr__(name):
    # lazy: `import robomech.control.plants` must not pay for numba (the CLI answers a pose in < 1 s)
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(f"robomech.control.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'robomech.control' has no attribute {name!r}")
