"""Blocks and diagrams: the framework, the chapter-5 blocks, assembled controllers, configs.

Modules: :mod:`.framework` (``Port``, ``State``, ``Block``: the implementer's contract),
:mod:`.diagram` (``DiagramBuilder``, ``Diagram``, ``to_control``; ``simulate`` re-exported),
:mod:`.engine` (the batched ``simulate``: a diagram flattened into one evaluation program),
:mod:`.adaptive` (``simulate(..., method="RK45")``: the batch's stacked state on one scipy solver),
:mod:`.basic` (sources, linear blocks, sampling), :mod:`.laws` (the control modules),
:mod:`.assemblies` (controllers and closed loops), :mod:`.arm_math` (the arm's numba kernels),
:mod:`.config` (controllers as config files). Every name below is importable from this package.

Signals are batched ``(B, n)`` (``n`` joints); SI units, radians. Each block's docstring lists its
ports. The laws are those of :mod:`robomech.control.controllers` (issue 8's direct implementation),
split into the modules of the thesis's Figs 5.1-5.5:

* :class:`Reference` (desired trajectory ``r, rd, rdd``), :class:`Constant`, :class:`Gain`,
  :class:`GainMatrix`, :class:`Sum`, :class:`Product`, :class:`Saturation`, :class:`SquareWave`,
  :class:`Integrator`, :class:`UnitDelay`, :class:`Sampled`;
* :class:`PID` (``form="pid"``: ``u = Kp (r - q) + Ki I + Kd (rd - qd)``; ``form="ipd"``, thesis
  eq. 5.13: ``u = Ki I - Kp q - Kd qd``; ``dI/dt = r - q + k_aw (u_applied - u)``);
* :class:`ReferenceModel` (``qdd_m = u_m``, isolated from the plant, 5.2.2);
* :class:`ModelFollowing` (``e = q - q_m``, ``y = -(ed + lambda e)``, ``tau_fb = -F_p e - F_v ed``);
* :class:`NonlinearCompensator` (``tau_ff = W(q, qd, v, a) Theta_hat``, Sadegh's bilinear form);
* :class:`AdaptationLaw` (``dTheta_hat/dt = Gamma W^T y - sigma (Theta_hat - Theta_0)``);
* :class:`ArmPlant` (the planar arm of :mod:`robomech.control.plants`, payload a per-scenario parameter).

:func:`pid_controller`, :func:`mrac_controller` and :func:`hybrid_controller` assemble the
controllers (each a :class:`~robomech.control.blocks.diagram.Diagram` with inputs ``r, rd, q, qd`` and output
``tau``); :func:`closed_loop` closes one around a plant.
"""


from robomech.core.lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    "Constant": "basic", "Reference": "basic", "Gain": "basic", "Sum": "basic", "Saturation": "basic",
    "Integrator": "basic", "UnitDelay": "basic", "Sampled": "basic", "Product": "basic", "GainMatrix": "basic",
    "SquareWave": "basic", "arm_acceleration": "arm_math",
    "regressor_times_theta": "arm_math", "regressor_transpose_times": "arm_math",
    "inverse_dynamics": "arm_math", "PID": "laws", "ReferenceModel": "laws", "ModelFollowing": "laws",
    "NonlinearCompensator": "laws", "ProjectionClamp": "laws", "projected": "laws", "AdaptationLaw": "laws",
    "ArmPlant": "laws", "pid_controller": "assemblies", "adaptive_controller": "assemblies",
    "hybrid_controller": "assemblies", "mrac_controller": "assemblies", "n_horowitz": "assemblies",
    "HorowitzCompensator": "assemblies", "HorowitzAdaptationLaw": "assemblies",
    "horowitz_controller": "assemblies", "InverseDynamics": "assemblies",
    "computed_torque_controller": "assemblies", "closed_loop": "assemblies", "from_issue8": "assemblies",
    "Block": "framework", "Port": "framework", "State": "framework", "DiagramBuilder": "diagram",
    "Diagram": "diagram",
})
