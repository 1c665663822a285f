"""3PU*S-PU hybrid manipulator (thesis chapter 3): design, kinematics, Jacobians, compliance, workspace.

Modules: :mod:`.design` (Design, presets, poses), :mod:`.kinematics` (IK, FK, geometry),
:mod:`.jacobian`, :mod:`.stiffness`, :mod:`.workspace` (GCI), :mod:`.singularity`,
:mod:`.gfset` (type synthesis), :mod:`.paths` (paths and figures), :mod:`.cli`.
Heavy pieces (numba kernels, matplotlib) load lazily on first use.
"""

from robomech.synthesis.design import (HOME_POSE, PRESETS, THESIS_BOUNDS, Design, DesignConfig, get_preset,
                                       sample_designs, stack_designs, thesis_from_tilt, tilt_from_thesis)

__all__ = ["HOME_POSE", "PRESETS", "THESIS_BOUNDS", "Design", "DesignConfig", "get_preset", "sample_designs",
           "stack_designs", "thesis_from_tilt", "tilt_from_thesis"]
