r"""The 6-DOF bending-torsional gear model of Cheng et al. (2022) [1]_ and ``simulate``.

Generalised coordinates (Eq. 24) q = [θ_p, θ_g, x_p, x_g, y_p, y_g]; axes as in
``docs/conventions.md``: x perpendicular to the line of centres (the paper's k_x is the
*vertical* support stiffness), y along it, and the line of action at φ_pg = α_w from
the x axis. The paper's k_y is the horizontal support stiffness, so **y_p is the
'horizontal' accelerometer of its Fig. 17**; its Fig. 10 plots x_p.

Modelling choices (each a documented, overridable parameter):

* **Mean speed held** [EC]. The rotations are written as vibrations about a
  prescribed mean rotation, :math:`\theta_p=\Theta_p(t)+u_p`,
  :math:`\theta_g=(z_p/z_g)\Theta_p(t)+u_g`, and the drive torque
  :math:`T_a = T_{in} + \Delta T_f + J\ddot\Theta_p - k_c u_p - c_c\dot u_p` tracks
  the prescribed pinion angle (PD on angle = PI on speed, bandwidth
  :class:`SpeedControl`), with a feed-forward of the inertia torque and of the mean
  friction loss :math:`\Delta T_f`. So friction losses cannot make the free
  rigid-body mode of Eq. 33 drift. The load torque is
  :math:`T_b = T_{in} r_{bg}/r_{bp}`. ``SpeedControl(bandwidth_hz=0)`` gives the
  paper's fixed torques.
* Stiffness, friction arms and static TE are looked up by the total pinion angle
  :math:`\Theta_p+u_p` (gear-locked errors by the gear angle); the fractal backlash
  by the contact positions on the flanks at the prescribed pinion angle
  (``Backlash.drive="contact"``; ``"mesh_angle"``: by :math:`z_p\Theta_p(t)`),
  tabulated at the RK4 half steps.
* **Friction signs.** With the axes above and η of Eq. 30 the friction force on the
  pinion is :math:`+F_f(-\sin\varphi, \cos\varphi)` (as in Eq. 33) and its moments
  are :math:`-\eta\mu W KN_1` on the pinion and :math:`+\eta\mu W KN_2` on the gear;
  Eq. 33 prints the moments with the opposite signs, which would make friction
  *supply* energy. The signs used here dissipate (tested).
* Mesh damping :math:`c_m\dot\delta` (Eq. 26 prints :math:`c_m\delta`), acting also
  inside the backlash by default (:class:`MeshModel`); back-flank contact reuses k(θ).

Layout (data flow: records → tables → model → kernel → response):

=====================  ==============================================================
module                 owns
=====================  ==============================================================
``config``             the parameter records (:class:`Load`, :class:`Support`, ...)
                       and :class:`Conditions`, which groups them with the records of
                       :mod:`synth.excitation`
``tables``             friction, transmission-error and backlash tables of one run
``linear``             linearised matrices, natural frequencies, Ω ↔ rpm
``model``              :class:`DynamicModel` (and its Python right-hand side),
                       :func:`run_model` (and its decimated / few-channel forms)
``build``              :func:`build_model`: parameters → :class:`DynamicModel`
``simulate``           :func:`simulate`: build, integrate, decimate → :class:`Response`;
                       :func:`simulate_channels`: a few channels, no Response
``response``           :class:`Response` and the recording CSV
=====================  ==============================================================

The compiled kernels are in :mod:`synth._kernels`; the equations and the
choices below are explained in ``docs/physics.md`` §7.

References
----------
.. [1] Cheng, Z., Huang, K., Xiong, Y. and Sang, M. (2022). Dynamic Analysis of a
   High-Contact-Ratio Spur Gear System with Localized Spalling and Experimental
   Validation. Machines, 10(2), 154. https://doi.org/10.3390/machines10020154
"""

from __future__ import annotations

from synth.dynamics.build import BALANCE_GAIN, build_model
from synth.dynamics.config import (
    B_C,
    RECORDS,
    Conditions,
    Integration,
    Load,
    MeshModel,
    SpeedControl,
    SpeedProfile,
    Support,
)
from synth.dynamics.linear import (
    linearised_matrices,
    natural_frequencies,
    omega_from_rpm,
    rpm_from_omega,
)
from synth.dynamics.model import (
    DynamicModel,
    IntegrationError,
    prescribed_rotation,
    run_model,
    run_model_channels,
    run_model_decimated,
)
from synth.dynamics.response import CSV_COLUMNS, Response
from synth.dynamics.simulate import (
    DECIMATION_MARGIN,
    DECIMATION_PASSBAND,
    DECIMATION_STOPBAND_DB,
    SIMULATED_CHANNELS,
    decimation_taps,
    simulate,
    simulate_channels,
)
from synth.excitation import Backlash, Friction, ManufacturingErrors, TransmissionError
from synth.stiffness import rectangular_stiffness

__all__ = [
    "BALANCE_GAIN",
    "B_C",
    "CSV_COLUMNS",
    "DECIMATION_MARGIN",
    "DECIMATION_PASSBAND",
    "DECIMATION_STOPBAND_DB",
    "RECORDS",
    "SIMULATED_CHANNELS",
    "Backlash",
    "Conditions",
    "DynamicModel",
    "Friction",
    "Integration",
    "IntegrationError",
    "Load",
    "ManufacturingErrors",
    "MeshModel",
    "Response",
    "SpeedControl",
    "SpeedProfile",
    "Support",
    "TransmissionError",
    "build_model",
    "decimation_taps",
    "linearised_matrices",
    "natural_frequencies",
    "omega_from_rpm",
    "prescribed_rotation",
    "rectangular_stiffness",
    "rpm_from_omega",
    "run_model",
    "run_model_channels",
    "run_model_decimated",
    "simulate",
    "simulate_channels",
]
