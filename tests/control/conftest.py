"""Block diagrams shared by the engine tests (test_blocks_engine.py, test_blocks_adaptive.py)."""

import pytest

from robomech.control.blocks import ArmPlant, Reference, Sampled, UnitDelay, pid_controller
from robomech.control.blocks.diagram import DiagramBuilder
from robomech.control.plants import preset
from robomech.control.references import Quintic

REF = Quintic(target=[1.0, -0.5], start=0.0, duration=0.3)


def _sampled_loop():
    # a digital PID (held outputs) and a one-sample delay around the arm
    b = DiagramBuilder("digital")
    rf = b.add(Reference(REF, 2), "ref")
    c = b.add(Sampled(pid_controller(2, 40, 10, 8, tau_max=5.0), 0.004, substeps=2), "ctrl")
    dl = b.add(UnitDelay(2, 0.004), "dly")
    pl = b.add(ArmPlant(preset("thesis-2dof")), "plant")
    b.connect(rf.out.r, c.inp.r)
    b.connect(rf.out.rd, c.inp.rd)
    b.connect(pl.out.q, c.inp.q)
    b.connect(pl.out.qd, c.inp.qd)
    b.connect(c.out.tau, dl.inp.u)
    b.connect(dl.out.y, pl.inp.tau)
    return b.build()


def _nested_sampled():
    # the digital controller inside a child diagram whose discrete state starts after a sibling's
    cb = DiagramBuilder("dig")
    c = cb.add(Sampled(pid_controller(2, 40, 10, 8, tau_max=5.0), 0.004), "ctrl")
    dl = cb.add(UnitDelay(2, 0.002), "dly")
    cb.connect(c.out.tau, dl.inp.u)
    for x in ("r", "rd", "q", "qd"):
        cb.export_input(getattr(c.inp, x), x)
    cb.export_output(dl.out.y, "tau")
    b = DiagramBuilder("outer")
    pre = b.add(UnitDelay(2, 0.002), "pre")
    rf = b.add(Reference(REF, 2), "ref")
    dig = b.add(cb.build(), "dig")
    pl = b.add(ArmPlant(preset("thesis-2dof")), "plant")
    b.connect(pl.out.q, pre.inp.u)
    b.connect(pre.out.y, dig.inp.q)
    b.connect(pl.out.qd, dig.inp.qd)
    b.connect(rf.out.r, dig.inp.r)
    b.connect(rf.out.rd, dig.inp.rd)
    b.connect(dig.out.tau, pl.inp.tau)
    return b.build()


@pytest.fixture(scope="session")
def diagram_maker():
    """name -> a function that builds the diagram: ``sampled`` (a digital PID with held outputs and a
    one-sample delay around the 2-DOF arm), ``nested`` (that controller inside a child diagram whose
    discrete state starts after a sibling's; sample periods 2 and 4 ms)."""
    return {"sampled": _sampled_loop, "nested": _nested_sampled}
