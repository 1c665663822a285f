"""Compile (or load from numba's on-disk cache) the control kernels ahead of use (``robomech warmup``).

Each :class:`WarmCase` runs one kernel family on a two-step problem, so numba compiles exactly the
signatures the commands use (same argument types) and stores them in its cache; a later run loads
them instead of compiling. :func:`cases` lists them by group:

* ``control``: the scalar kernel for 1, 2 and 3 joints (``control simulate | compare | tune`` and
  the thesis configs), the generic n-joint kernel (Slotine-Li, DCAL, more joints) and the block
  diagrams' arm kernels (``control rig``);
* ``control-lanes``: the lane kernel's variants for a large batch of one-joint thesis scenarios
  (PID, Horowitz MRAC, the hybrid; ``kernel="auto"`` takes them for every group of at least
  ``batch.LANES_MIN_GROUP`` scenarios sharing a variant), each its own compilation.

A robot's URDF kernels are warmed by ``robomech warmup --urdf FILE`` (``robomech.cli.warmup``), which
runs that robot through the control commands' default configs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class WarmCase:
    """One compilation unit: ``name``, what it covers, an estimate of its cold cost (CPU s), a runner."""

    name: str
    what: str
    estimate_s: float
    run: Callable[[], object]


def _default_controllers(nominal):
    from robomech.control.tuning import build

    g = {"kp": 3.0, "ki": 1.0, "kd": 3.0, "gamma": 1.0, "F": 1.0}
    return [build(f, g, nominal, 30.0) for f in ("pid", "mrac", "hybrid", "improved-mrac", "computed-torque")]


def _scalar(n: int):
    def run():
        from robomech.control.plants import preset
        from robomech.control.references import Step
        from robomech.control.sim.batch import simulate

        nominal = preset(f"thesis-{n}dof", gravity=0.0)
        return simulate(nominal.with_payload([0.0, 5.0]), _default_controllers(nominal), Step([1.0] * n),
                        t_end=2e-3, dt=1e-3, record_every=1, on_divergence="record", kernel="scalar")
    return run


def _generic():
    from robomech.control.controllers import DCAL, SlotineLi
    from robomech.control.plants import preset
    from robomech.control.references import Step
    from robomech.control.sim.batch import simulate

    nominal = preset("thesis-1dof", gravity=0.0)
    ctrls = [SlotineLi(lam=1.0, kd=1.0, gamma=1.0, nominal=nominal), DCAL(kp=1.0, kd=1.0, lam=1.0, gamma=1.0,
                                                                        nominal=nominal)]
    return simulate(nominal, ctrls, Step([1.0]), t_end=2e-3, dt=1e-3, record_every=1, on_divergence="record",
                    kernel="generic")


def _blocks():
    from robomech.control.blocks import ArmPlant, Reference, closed_loop, from_issue8
    from robomech.control.blocks.diagram import simulate
    from robomech.control.controllers import HorowitzMRAC
    from robomech.control.plants import preset
    from robomech.control.references import Step

    nominal = preset("thesis-1dof", gravity=9.81)
    ctrl = HorowitzMRAC(kp=3.0, ki=1.0, kd=3.0, fp=1.0, fv=1.0, lam=1.0, km=1.0, kn=1.0, nominal=nominal)
    d = closed_loop(from_issue8(ctrl, nominal, q0=0.0), ArmPlant(nominal, q0=0.0), Reference(Step([1.0]), 1))
    return simulate(d, 2e-3, 1e-3, record=["plant.q"], record_every=1)


def _lanes():
    from robomech.control.plants import preset
    from robomech.control.references import Step
    from robomech.control.sim.batch import LANES_MIN_GROUP, simulate

    nominal = preset("thesis-1dof", gravity=0.0)
    ctrls = _default_controllers(nominal)[:3]
    pays = np.linspace(0.0, 15.0, LANES_MIN_GROUP)  # one full group per law
    return simulate(nominal.with_payload(list(pays)), ctrls, Step([1.0]), t_end=2e-3, dt=1e-3, record_every=1,
                    on_divergence="record", check_step=False, kernel="lanes")


def cases() -> dict[str, list[WarmCase]]:
    """The warm-up cases of each control group (see the module docstring)."""
    from robomech.control.sim.batch import COMPILE_S

    ctl = [WarmCase(f"control.scalar.{n}", f"control kernels (scalar, every law it covers; {n} joint{'s' * (n > 1)})",
                    COMPILE_S[("scalar", n)], _scalar(n)) for n in (1, 2, 3)]
    ctl.append(WarmCase("control.generic", "control kernels (generic: Slotine-Li, DCAL, any arm size)",
                        COMPILE_S[("generic", 0)], _generic))
    ctl.append(WarmCase("control.blocks", "control block-diagram kernels (control rig)", 6.0, _blocks))
    lanes = [WarmCase("control.lanes.1", "control lane kernels (PID, MRAC, hybrid; 1 joint)",
                      2 * COMPILE_S[("lanes", 0)], _lanes)]
    return {"control": ctl, "control-lanes": lanes}
