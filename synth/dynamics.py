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

References
----------
.. [1] Cheng, Z., Huang, K., Xiong, Y. and Sang, M. (2022). Dynamic Analysis of a
   High-Contact-Ratio Spur Gear System with Localized Spalling and Experimental
   Validation. Machines, 10(2), 154. https://doi.org/10.3390/machines10020154
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np
import scipy.linalg
import scipy.signal
from numpy.typing import NDArray

from synth import integrate as _k
from synth.excitation import (
    XU_COEFFICIENTS,
    Backlash,
    Friction,
    ManufacturingErrors,
    TransmissionError,
    contact_backlash,
    flank_profile_table,
    fractal_backlash,
    fractal_backlash_taylor,
    fractal_backlash_uniform,
    hertz_pressure,
    sliding_kinematics,
    xu_friction_coefficient,
)
from synth.params import GearPair, Spall

__all__ = [
    "B_C",
    "Backlash",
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
    "StiffnessTable",
    "Support",
    "TransmissionError",
    "build_model",
    "linearised_matrices",
    "natural_frequencies",
    "omega_from_rpm",
    "rectangular_stiffness",
    "rpm_from_omega",
    "run_model",
    "simulate",
]

B_C = 1e-6
"""Characteristic length of the dimensionless backlash b = b_h / b_c [m] (§6)."""

CSV_COLUMNS = (
    ("time [s]", "time"),
    ("x_p [m]", "x_p"),
    ("y_p [m]", "y_p"),
    ("x_g [m]", "x_g"),
    ("y_g [m]", "y_g"),
    ("ax_p [m/s^2]", "ax_p"),
    ("ay_p [m/s^2]", "ay_p"),
    ("ax_g [m/s^2]", "ax_g"),
    ("ay_g [m/s^2]", "ay_g"),
    ("mesh_force [N]", "mesh_force"),
)


class IntegrationError(ValueError):
    """The integration diverged or produced a non-finite state."""


class MeshStiffnessLike(Protocol):
    """What the dynamics needs of ``synth.stiffness.MeshStiffness``."""

    angle_step: float
    stiffness: NDArray[np.float64]
    pair_stiffness: NDArray[np.float64]
    roll_distance: NDArray[np.float64]
    mean: float


def _finite(
    name: str, value: Any, *, positive: bool = False, nonneg: bool = False
) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
    ):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if nonneg and value < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")


# --------------------------------------------------------------------------------------
# Parameter records
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class Load:
    """Input torque of the pinion.

    Parameters
    ----------
    power : float, default 20e3
        Input power [W] (Table 2 of [1]_); the torque is power / mean pinion speed.
    torque : float or None, default None
        Input torque T_in [N m]; overrides ``power`` when given.
    """

    power: float = 20e3
    torque: float | None = None

    def __post_init__(self) -> None:
        _finite("power", self.power, nonneg=True)
        if self.torque is not None:
            _finite("torque", self.torque, nonneg=True)

    def input_torque(self, pinion_speed: float) -> float:
        """Input torque [N m] at a mean pinion speed [rad/s]."""
        return (
            float(self.torque) if self.torque is not None else self.power / pinion_speed
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class Support:
    """Radial support (shaft + bearing) stiffness and damping of both gears.

    Parameters
    ----------
    stiffness : float, default 1e8
        Stiffness of every axis [N/m] (physics.md §6).
    k_px, k_py, k_gx, k_gy : float or None
        Per-axis overrides [N/m].
    damping_ratio : float, default 0.02
        ζ_s of every axis; c = 2 ζ_s sqrt(k m) [-].
    """

    stiffness: float = 1e8
    k_px: float | None = None
    k_py: float | None = None
    k_gx: float | None = None
    k_gy: float | None = None
    damping_ratio: float = 0.02

    def __post_init__(self) -> None:
        _finite("support stiffness", self.stiffness, positive=True)
        for name in ("k_px", "k_py", "k_gx", "k_gy"):
            if getattr(self, name) is not None:
                _finite(name, getattr(self, name), positive=True)
        _finite("support damping_ratio", self.damping_ratio, nonneg=True)

    def axes(self) -> tuple[float, float, float, float]:
        """(k_px, k_py, k_gx, k_gy) [N/m]."""
        s = self.stiffness
        return tuple(  # type: ignore[return-value]
            s if v is None else float(v)
            for v in (self.k_px, self.k_py, self.k_gx, self.k_gy)
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class MeshModel:
    """Mesh stiffness and damping options (Eq. 26 in [1]_).

    Parameters
    ----------
    constant_stiffness : bool, default False
        Replace k(θ) by the table's mean (the linear time-invariant limit).
    damping_in_backlash : bool, default True
        Whether c_m δ̇ acts while the teeth are separated (|δ| ≤ b); Eq. 26 as printed
        applies it always.
    """

    constant_stiffness: bool = False
    damping_in_backlash: bool = True


@dataclass(frozen=True, slots=True, kw_only=True)
class SpeedProfile:
    """Prescribed mean pinion speed over the recording.

    Parameters
    ----------
    kind : {"constant", "ramp", "fluctuation"}, default "constant"
        constant at ``speed_rpm``; linear ramp from ``speed_rpm`` at t = 0 to
        ``end_rpm`` at the end of the recording (run-up / coast-down); or slow
        fluctuation ``speed_rpm * (1 + fluctuation sin(2π fluctuation_hz t))``.
        The settling time before t = 0 runs at ``speed_rpm``.
    end_rpm : float or None
        Final speed of a ramp [rpm] (> 0).
    fluctuation : float, default 0.0
        Relative amplitude of the fluctuation [-], in [0, 0.5].
    fluctuation_hz : float, default 1.0
        Fluctuation frequency [Hz].
    """

    kind: Literal["constant", "ramp", "fluctuation"] = "constant"
    end_rpm: float | None = None
    fluctuation: float = 0.0
    fluctuation_hz: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in ("constant", "ramp", "fluctuation"):
            raise ValueError(
                "speed profile kind must be constant|ramp|fluctuation, "
                f"got {self.kind!r}"
            )
        if self.kind == "ramp":
            if self.end_rpm is None:
                raise ValueError("a ramp speed profile needs end_rpm")
            _finite("end_rpm", self.end_rpm, positive=True)
        _finite("fluctuation", self.fluctuation, nonneg=True)
        if self.fluctuation > 0.5:
            raise ValueError(f"fluctuation must be <= 0.5, got {self.fluctuation!r}")
        _finite("fluctuation_hz", self.fluctuation_hz, positive=True)

    def max_rpm(self, speed_rpm: float) -> float:
        """Highest speed reached [rpm]."""
        if self.kind == "ramp":
            return max(speed_rpm, float(self.end_rpm))  # type: ignore[arg-type]
        if self.kind == "fluctuation":
            return speed_rpm * (1 + self.fluctuation)
        return speed_rpm


@dataclass(frozen=True, slots=True, kw_only=True)
class SpeedControl:
    """Drive that holds the prescribed pinion rotation.

    Parameters
    ----------
    bandwidth_hz : float, default 2.0
        Natural frequency of the controlled rigid-body mode [Hz]; 0 gives fixed
        torques (the paper's Eq. 33, whose free rigid-body rotation then drifts).
    damping_ratio : float, default 0.7
        Damping ratio of that mode [-].
    """

    bandwidth_hz: float = 2.0
    damping_ratio: float = 0.7

    def __post_init__(self) -> None:
        _finite("bandwidth_hz", self.bandwidth_hz, nonneg=True)
        _finite("damping_ratio", self.damping_ratio, nonneg=True)


@dataclass(frozen=True, slots=True, kw_only=True)
class Integration:
    r"""Fixed-step RK4 settings.

    Parameters
    ----------
    step : float or None, default None
        Integrator step h [s]. None chooses
        :math:`h=\min(c/\omega_{max},\ T_{mesh,min}/n_{mesh})`, rounded down so that
        1/(h fs) is an integer, with ω_max the highest natural frequency of the
        linearised system at the table's largest stiffness.
    omega_step : float, default 0.35
        c: the largest ω_max h allowed [rad] (RK4 is stable below 2.8; see the
        accuracy study in ``tests/test_integrate.py``).
    steps_per_mesh : int, default 40
        n_mesh: fewest steps per mesh period at the highest speed.
    settle_time : float, default 0.1
        Time simulated from the static equilibrium before t = 0 and discarded [s].
    samples_per_mesh : int, default 100
        Resolution of the stiffness table when ``simulate`` builds it.
    max_displacement : float, default 1e-2
        |x|, |y| beyond this [m] counts as divergence.
    balance_drive : bool, default True
        Measure the drive's mean torque in a pre-pass over the settling span (whole
        mesh periods) and use it as the feed-forward, so the held rotation starts
        balanced (no slow controller transient); False: the model-based
        feed-forward only (mean friction loss at the self-consistent mean force).
    """

    step: float | None = None
    omega_step: float = 0.35
    steps_per_mesh: int = 40
    settle_time: float = 0.1
    samples_per_mesh: int = 100
    max_displacement: float = 1e-2
    balance_drive: bool = True

    def __post_init__(self) -> None:
        if self.step is not None:
            _finite("step", self.step, positive=True)
        _finite("omega_step", self.omega_step, positive=True)
        if self.omega_step > 2.5:
            raise ValueError(
                f"omega_step must be <= 2.5 (RK4 stability), got {self.omega_step}"
            )
        if not isinstance(self.steps_per_mesh, int) or self.steps_per_mesh < 4:
            raise ValueError(
                f"steps_per_mesh must be an integer >= 4, got {self.steps_per_mesh!r}"
            )
        _finite("settle_time", self.settle_time, nonneg=True)
        if not isinstance(self.samples_per_mesh, int) or self.samples_per_mesh < 8:
            raise ValueError(
                "samples_per_mesh must be an integer >= 8, "
                f"got {self.samples_per_mesh!r}"
            )
        _finite("max_displacement", self.max_displacement, positive=True)


# --------------------------------------------------------------------------------------
# Stiffness tables
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class StiffnessTable:
    """A mesh-stiffness table with the fields of ``synth.stiffness.MeshStiffness``.

    Attributes
    ----------
    angle : ndarray, shape (n,)
        Pinion angles over one revolution [rad], uniform from 0.
    angle_step : float
        Spacing [rad].
    stiffness : ndarray, shape (n,)
        Mesh stiffness [N/m].
    pair_stiffness, roll_distance : ndarray, shape (max_pairs, n)
        Per contact slot (row 0 = newest tooth) [N/m] and [m] (NaN out of contact).
    pinion_tooth : ndarray of int, shape (max_pairs, n)
        Pinion tooth in each slot (-1 out of contact).
    pairs_in_contact : ndarray of int, shape (n,)
    mean : float
        Mean stiffness [N/m].
    """

    angle: NDArray[np.float64]
    angle_step: float
    stiffness: NDArray[np.float64]
    pair_stiffness: NDArray[np.float64]
    roll_distance: NDArray[np.float64]
    pinion_tooth: NDArray[np.int64]
    pairs_in_contact: NDArray[np.int64]
    mean: float

    def lookup(self, angle: NDArray[np.float64]) -> NDArray[np.float64]:
        """Stiffness at any pinion angles [N/m] (periodic linear interpolation)."""
        return np.interp(
            np.mod(angle, 2 * np.pi), self.angle, self.stiffness, period=2 * np.pi
        )


def _contact_slots(
    pair: GearPair, samples_per_mesh: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Angles, roll distances per slot (NaN out) and pinion teeth per slot."""
    z = pair.z_pinion
    n = z * samples_per_mesh
    angle = np.arange(n) * (2 * np.pi / n)
    pitch = 2 * np.pi / z
    newest = np.floor(angle / pitch + 1e-9).astype(np.int64)
    slots = pair.max_pairs_in_contact
    s = np.full((slots, n), np.nan)
    tooth = np.full((slots, n), -1, dtype=np.int64)
    r_bp = pair.pinion.base_radius
    for j in range(slots):
        entered = (newest - j) * pitch
        sj = pair.contact_start + r_bp * (angle - entered)
        inside = sj <= pair.contact_end + 1e-12
        s[j, inside] = sj[inside]
        tooth[j, inside] = np.mod(newest[inside] - j, z)
    return angle, s, tooth


def rectangular_stiffness(
    pair: GearPair,
    *,
    pair_stiffness: float = 1.4e8,
    samples_per_mesh: int = 100,
    spall_tooth: int | None = None,
    spall_factor: float = 1.0,
) -> StiffnessTable:
    """Idealised mesh stiffness: every pair in contact has the same stiffness.

    The 2/3-pair rectangular wave of a contact ratio 2 < ε < 3, on the pinion-angle
    convention of ``docs/conventions.md``; for analytic tests and as a fallback.

    Parameters
    ----------
    pair : GearPair
    pair_stiffness : float, default 1.4e8
        Stiffness of one pair in contact [N/m] (2.135 × 1.4e8 ≈ 3.0e8 mean).
    samples_per_mesh : int, default 100
        Table points per mesh period.
    spall_tooth : int or None
        Pinion tooth whose pair stiffness is multiplied by ``spall_factor`` [-].
    spall_factor : float, default 1.0
        Stiffness factor of that tooth (0 < factor ≤ 1).

    Returns
    -------
    table : StiffnessTable
    """
    _finite("pair_stiffness", pair_stiffness, positive=True)
    angle, s, tooth = _contact_slots(pair, samples_per_mesh)
    ks = np.where(np.isnan(s), 0.0, pair_stiffness)
    if spall_tooth is not None:
        ks = np.where(tooth == spall_tooth, ks * spall_factor, ks)
    k = ks.sum(axis=0)
    return StiffnessTable(
        angle=angle,
        angle_step=float(angle[1] - angle[0]),
        stiffness=k,
        pair_stiffness=ks,
        roll_distance=s,
        pinion_tooth=tooth,
        pairs_in_contact=(~np.isnan(s)).sum(axis=0),
        mean=float(k.mean()),
    )


@functools.lru_cache(maxsize=32)
def _mesh_stiffness_cached(
    pair: GearPair, spall: Spall | None, samples_per_mesh: int
) -> Any:
    from synth.stiffness import mesh_stiffness  # the lead's module (issue 2)

    return mesh_stiffness(pair, spall, samples_per_mesh=samples_per_mesh)


# --------------------------------------------------------------------------------------
# Linearised system and dimensionless views
# --------------------------------------------------------------------------------------


def linearised_matrices(
    pair: GearPair,
    *,
    mesh_stiffness: float,
    mesh_damping: float = 0.0,
    support: Support | None = None,
    drive_stiffness: float = 0.0,
    drive_damping: float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    r"""Mass, damping and stiffness matrices of Eq. 33, linearised.

    No gap, friction or transmission error; constant mesh stiffness.

    Parameters
    ----------
    pair : GearPair
    mesh_stiffness : float
        Constant mesh stiffness k [N/m].
    mesh_damping : float, default 0.0
        c_m [N s/m].
    support : Support, optional
        Support stiffness and damping (default ``Support()``).
    drive_stiffness, drive_damping : float, default 0.0
        Speed-controller gains on θ_p [N m/rad], [N m s/rad].

    Returns
    -------
    m, c, k : ndarray, shape (6, 6)
        In q = [θ_p, θ_g, x_p, x_g, y_p, y_g] (SI; rows of θ in N m).

    Notes
    -----
    :math:`K = k\,vv^T + \mathrm{diag}(k_c, 0, k_{px}, k_{gx}, k_{py}, k_{gy})` with
    :math:`v = [r_{bp}, -r_{bg}, \cos\varphi, -\cos\varphi, \sin\varphi, -\sin\varphi]`
    from Eq. 25; without the drive it has one rigid-body (zero) mode.
    """
    sup = support or Support()
    kpx, kpy, kgx, kgy = sup.axes()
    mp, mg = pair.masses
    ip, ig = pair.inertias
    phi = pair.working_pressure_angle
    v = np.array(
        [
            pair.pinion.base_radius,
            -pair.gear.base_radius,
            math.cos(phi),
            -math.cos(phi),
            math.sin(phi),
            -math.sin(phi),
        ]
    )
    m = np.diag([ip, ig, mp, mg, mp, mg])
    zeta = sup.damping_ratio
    k = mesh_stiffness * np.outer(v, v) + np.diag(
        [drive_stiffness, 0, kpx, kgx, kpy, kgy]
    )
    c = mesh_damping * np.outer(v, v) + np.diag(
        [
            drive_damping,
            0,
            2 * zeta * math.sqrt(kpx * mp),
            2 * zeta * math.sqrt(kgx * mg),
            2 * zeta * math.sqrt(kpy * mp),
            2 * zeta * math.sqrt(kgy * mg),
        ]
    )
    return m, c, k


def natural_frequencies(
    m: NDArray[np.float64], k: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Undamped natural frequencies sqrt(eig(K, M)) [rad/s], ascending (rigid: 0)."""
    lam = scipy.linalg.eigh(k, m, eigvals_only=True)
    return np.sqrt(np.clip(lam, 0.0, None))


def omega_from_rpm(pair: GearPair, speed_rpm: float, k_mean: float) -> float:
    r"""Dimensionless excitation frequency :math:`\Omega = z_p\omega_p/\omega_n`.

    Parameters
    ----------
    pair : GearPair
    speed_rpm : float
        Pinion speed [rpm].
    k_mean : float
        Mean mesh stiffness of the healthy pair [N/m]; :math:`\omega_n=\sqrt{k/m_e}`.

    Returns
    -------
    omega : float
        Ω [-].
    """
    wn = math.sqrt(k_mean / pair.equivalent_mass)
    return pair.z_pinion * speed_rpm * 2 * math.pi / 60.0 / wn


def rpm_from_omega(pair: GearPair, omega: float, k_mean: float) -> float:
    """Pinion speed [rpm] for a dimensionless excitation frequency Ω.

    The inverse of :func:`omega_from_rpm`.
    """
    wn = math.sqrt(k_mean / pair.equivalent_mass)
    return omega * wn / pair.z_pinion * 60.0 / (2 * math.pi)


# --------------------------------------------------------------------------------------
# The assembled model
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class DynamicModel:
    r"""Everything the integrator needs for one run (built by :func:`build_model`).

    Attributes
    ----------
    pair, spall : GearPair, Spall or None
    speed_rpm : float
        Nominal (start / mean) pinion speed [rpm].
    par : ndarray, shape (N_PARAMS,)
        Parameter vector of ``synth.integrate``.
    ptab, gtab : ndarray
        Pinion- and gear-angle tables (see ``synth.integrate``).
    btab : ndarray
        Backlash at the half-step nodes [m].
    step : float
        Integrator step h [s].
    decimation : int
        Integrator samples per output sample.
    t0 : float
        Time of the first node [s] (negative: settling).
    n_steps : int
        Number of RK4 steps.
    y0 : ndarray, shape (12,)
        Initial state.
    k_mean : float
        Mean mesh stiffness of the healthy pair [N/m].
    omega_n : float
        :math:`\\sqrt{k_{mean}/m_e}` [rad/s].
    natural_frequencies : ndarray, shape (6,)
        Of the linearised system at the largest table stiffness [rad/s].
    wm_terms : int
        Number of W-M terms used in the backlash.
    backlash : Backlash
        Backlash parameters (for the Python right-hand side).
    input_torque : float
        T_in [N m].
    """

    pair: GearPair
    spall: Spall | None
    speed_rpm: float
    par: NDArray[np.float64]
    ptab: NDArray[np.float64]
    gtab: NDArray[np.float64]
    btab: NDArray[np.float64]
    step: float
    decimation: int
    t0: float
    n_steps: int
    y0: NDArray[np.float64]
    k_mean: float
    omega_n: float
    natural_frequencies: NDArray[np.float64]
    wm_terms: int
    backlash: Backlash
    input_torque: float
    info: Mapping[str, Any] = field(default_factory=dict)

    def prescribed(self, t: NDArray[np.float64] | float) -> tuple[Any, Any, Any]:
        """Prescribed pinion angle [rad], speed [rad/s], acceleration [rad/s^2]."""
        t = np.asarray(t, dtype=np.float64)
        p = self.par
        w0 = p[_k.P_W0]
        if p[_k.P_PROF] == 0:
            return w0 * t, np.full_like(t, w0), np.zeros_like(t)
        if p[_k.P_PROF] == 1:
            a = np.where(t > 0, p[_k.P_PA], 0.0)
            tp = np.maximum(t, 0.0)
            return w0 * t + 0.5 * a * tp**2, w0 + a * tp, a
        amp, wf = p[_k.P_PA], p[_k.P_PF]
        return (
            w0 * t + w0 * amp * (1 - np.cos(wf * t)) / wf,
            w0 * (1 + amp * np.sin(wf * t)),
            w0 * amp * wf * np.cos(wf * t),
        )

    def backlash_at(self, t: float) -> float:
        """Backlash b at time t from the W-M series directly [m] (Python path)."""
        if self.btab.shape[0] == 1:
            return float(self.btab[0])
        th = self.prescribed(t)[0]
        if self.backlash.drive == "contact":
            return float(
                contact_backlash(
                    np.array([th]),
                    self.backlash,
                    self.info["contact_share"],
                    self.pair.z_pinion,
                    n_terms=self.wm_terms,
                )[0]
            )
        return float(
            fractal_backlash(
                self.pair.z_pinion * th, self.backlash, n_terms=self.wm_terms
            )
        )

    def rhs(self, t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """Evaluate the equations of ``synth.integrate.rhs`` in plain Python/NumPy.

        For ``scipy.integrate.solve_ivp`` (tests and the benchmark): the tables are
        interpolated with ``numpy.interp`` and the backlash series is summed directly.

        Parameters
        ----------
        t : float
            Time [s].
        y : ndarray, shape (12,)
            State.

        Returns
        -------
        dy : ndarray, shape (12,)
        """
        p = self.par
        th0, w, alpha = (float(v) for v in self.prescribed(t))
        ratio = p[_k.P_RATIO]
        theta_p = th0 + y[0]
        theta_g = ratio * th0 + y[1]
        wp, wg = w + y[6], ratio * w + y[7]
        n_p = int(p[_k.P_NP])
        xp = np.arange(n_p + 1) / p[_k.P_INVDP]
        tp = theta_p % (2 * np.pi)
        k, ffr, fmp, fmg, ep, dep = (
            np.interp(tp, xp, self.ptab[:, c]) for c in range(6)
        )
        if int(p[_k.P_NG]) > 1:
            xg = np.arange(int(p[_k.P_NG]) + 1) / p[_k.P_INVDG]
            tg = theta_g % (2 * np.pi)
            eg, deg = (np.interp(tg, xg, self.gtab[:, c]) for c in range(2))
        else:
            eg = deg = 0.0
        rbp, rbg, cphi, sphi = p[_k.P_RBP], p[_k.P_RBG], p[_k.P_CPHI], p[_k.P_SPHI]
        delta = (
            rbp * y[0]
            - rbg * y[1]
            + (y[2] - y[3]) * cphi
            + (y[4] - y[5]) * sphi
            - ep
            - eg
        )
        ddelta = (
            rbp * y[6]
            - rbg * y[7]
            + (y[8] - y[9]) * cphi
            + (y[10] - y[11]) * sphi
            - dep * wp
            - deg * wg
        )
        b = self.backlash_at(t)
        contact = True
        if p[_k.P_GAP]:
            if delta > b:
                f = delta - b
            elif delta < -b:
                f = delta + b
            else:
                f, contact = 0.0, False
        else:
            f = delta
        fd = k * f + p[_k.P_CM] * ddelta if (contact or p[_k.P_DAMPGAP]) else 0.0
        normal = abs(fd) if contact else 0.0
        spf = (w / p[_k.P_W0]) ** p[_k.P_SPEXP] if p[_k.P_PROF] else 1.0
        ff, mp, mg = normal * ffr * spf, normal * fmp * spf, normal * fmg * spf
        td = p[_k.P_TIN] + p[_k.P_IGFF] * alpha - p[_k.P_KC] * y[0] - p[_k.P_CC] * y[6]
        fx = fd * cphi + ff * sphi
        fy = fd * sphi - ff * cphi
        return np.array(
            [
                y[6],
                y[7],
                y[8],
                y[9],
                y[10],
                y[11],
                (td - p[_k.P_IP] * alpha - fd * rbp - mp) / p[_k.P_IP],
                (-p[_k.P_TB] - p[_k.P_IGR] * alpha + fd * rbg + mg) / p[_k.P_IG],
                (-fx - p[_k.P_CPX] * y[8] - p[_k.P_KPX] * y[2]) / p[_k.P_MP],
                (fx - p[_k.P_CGX] * y[9] - p[_k.P_KGX] * y[3]) / p[_k.P_MG],
                (-fy - p[_k.P_CPY] * y[10] - p[_k.P_KPY] * y[4]) / p[_k.P_MP],
                (fy - p[_k.P_CGY] * y[11] - p[_k.P_KGY] * y[5]) / p[_k.P_MG],
            ]
        )


def _periodic_gradient(values: NDArray[np.float64], step: float) -> NDArray[np.float64]:
    return (np.roll(values, -1) - np.roll(values, 1)) / (2 * step)


def _smooth_periodic(values: NDArray[np.float64], width: int) -> NDArray[np.float64]:
    if width <= 1:
        return values
    kernel = np.ones(width) / width
    padded = np.concatenate([values[-width:], values, values[:width]])
    return np.convolve(padded, kernel, mode="same")[width:-width]


def _check_table(stiffness: MeshStiffnessLike, pair: GearPair) -> None:
    k = np.asarray(stiffness.stiffness)
    if k.ndim != 1 or k.size < 8 or not np.all(np.isfinite(k)) or np.any(k < 0):
        raise ValueError(
            "mesh stiffness table must be a finite, non-negative 1-D array"
        )
    if not math.isclose(k.size * stiffness.angle_step, 2 * math.pi, rel_tol=1e-6):
        raise ValueError("mesh stiffness table must cover one pinion revolution")
    if k.size % pair.z_pinion:
        raise ValueError("mesh stiffness table length must be a multiple of z_pinion")


def build_model(
    pair: GearPair,
    spall: Spall | None = None,
    *,
    speed_rpm: float,
    duration: float,
    fs: float,
    load: Load = Load(),
    support: Support = Support(),
    mesh: MeshModel = MeshModel(),
    backlash: Backlash = Backlash(),  # noqa: B008
    friction: Friction = Friction(),  # noqa: B008
    transmission_error: TransmissionError = TransmissionError(),  # noqa: B008
    errors: ManufacturingErrors = ManufacturingErrors(),  # noqa: B008
    profile: SpeedProfile = SpeedProfile(),
    drive: SpeedControl = SpeedControl(),
    integration: Integration = Integration(),
    stiffness: MeshStiffnessLike | None = None,
    margin: float = 0.0,
) -> DynamicModel:
    """Assemble the tables, parameters and initial state of one run.

    Parameters are those of :func:`simulate`; ``margin`` [s] extends the integrated
    span past ``duration`` (for the anti-aliasing filter's edges).

    Returns
    -------
    model : DynamicModel
    """
    _finite("speed_rpm", speed_rpm, positive=True)
    _finite("duration", duration, positive=True)
    _finite("fs", fs, positive=True)
    _finite("margin", margin, nonneg=True)
    if speed_rpm > 1e5:
        raise ValueError(f"speed_rpm must be <= 1e5, got {speed_rpm!r}")
    spm = integration.samples_per_mesh
    if stiffness is None:
        stiffness = _mesh_stiffness_cached(pair, spall, spm)
        healthy = (
            _mesh_stiffness_cached(pair, None, spm) if spall is not None else stiffness
        )
    else:
        healthy = (
            stiffness if spall is None else _mesh_stiffness_cached(pair, None, spm)
        )
    _check_table(stiffness, pair)
    k_tab = np.asarray(stiffness.stiffness, dtype=np.float64)
    n_p = k_tab.size
    dth = 2 * math.pi / n_p
    k_mean = float(healthy.mean)
    m_e = pair.equivalent_mass
    omega_n = math.sqrt(k_mean / m_e)
    r_bp, r_bg = pair.pinion.base_radius, pair.gear.base_radius
    length = pair.line_of_action_length
    phi = pair.working_pressure_angle
    ratio = pair.z_pinion / pair.z_gear
    ip, ig = pair.inertias
    mp, mg = pair.masses
    w0 = speed_rpm * 2 * math.pi / 60.0

    # ---- loads
    t_in = load.input_torque(w0)
    f0 = t_in / r_bp

    # ---- pinion-angle tables
    ks = np.asarray(stiffness.pair_stiffness, dtype=np.float64)
    s = np.asarray(stiffness.roll_distance, dtype=np.float64)
    in_contact = ~np.isnan(s) & (ks > 0)
    ksum = ks.sum(axis=0)
    share = np.divide(ks, ksum, out=np.zeros_like(ks), where=ksum > 0)
    ffr = np.zeros(n_p)
    fmp = np.zeros(n_p)
    fmg = np.zeros(n_p)
    if friction.enabled:
        s_safe = np.where(in_contact, s, 0.5 * length)
        sr, ve, rad = sliding_kinematics(pair, s_safe, w0)
        if friction.coefficient is None:
            ph = hertz_pressure(
                f0 * share / pair.face_width,
                rad,
                youngs_modulus=pair.youngs_modulus,
                poisson_ratio=pair.poisson_ratio,
            )
            mu = xu_friction_coefficient(
                sr,
                np.where(in_contact, ph, 0.0),
                ve,
                rad,
                viscosity=friction.viscosity,
                roughness_rms=friction.roughness_rms,
            )
        else:
            mu = np.full_like(s_safe, friction.coefficient)
        eta_mu_w = np.where(in_contact, np.sign(sr) * mu * share, 0.0)
        ffr = eta_mu_w.sum(axis=0)
        fmp = (eta_mu_w * s_safe).sum(axis=0)
        fmg = (eta_mu_w * (length - s_safe)).sum(axis=0)
    angle = np.arange(n_p) * dth
    z_p, z_g = pair.z_pinion, pair.z_gear
    ea, eph = transmission_error.amplitude, transmission_error.phase
    ep = ea * np.sin(z_p * angle + eph) + errors.eccentricity_pinion * np.sin(
        angle + errors.phase_pinion
    )
    dep = ea * z_p * np.cos(z_p * angle + eph) + errors.eccentricity_pinion * np.cos(
        angle + errors.phase_pinion
    )
    smooth = max(1, (n_p // z_p) // 10)
    if any(errors.pitch_errors_pinion):
        fp = np.asarray(errors.pitch_errors_pinion, dtype=np.float64)
        if fp.size != z_p:
            raise ValueError(f"pitch_errors_pinion needs {z_p} values, got {fp.size}")
        _, _, tooth = _contact_slots(pair, n_p // z_p)
        pitch_p = _smooth_periodic(
            (share * np.where(tooth >= 0, fp[tooth], 0.0)).sum(0), smooth
        )
        ep = ep + pitch_p
        dep = dep + _periodic_gradient(pitch_p, dth)
    k_col = np.full(n_p, float(stiffness.mean)) if mesh.constant_stiffness else k_tab
    ptab = np.column_stack([k_col, ffr, fmp, fmg, ep, dep])
    ptab = np.ascontiguousarray(np.vstack([ptab, ptab[:1]]))

    # ---- gear-angle table
    has_gear = errors.eccentricity_gear > 0 or any(errors.pitch_errors_gear)
    if has_gear:
        spm_g = n_p // z_p
        n_g = z_g * spm_g
        dthg = 2 * math.pi / n_g
        ag = np.arange(n_g) * dthg
        eg = errors.eccentricity_gear * np.sin(ag + errors.phase_gear)
        deg = errors.eccentricity_gear * np.cos(ag + errors.phase_gear)
        if any(errors.pitch_errors_gear):
            fg = np.asarray(errors.pitch_errors_gear, dtype=np.float64)
            if fg.size != z_g:
                raise ValueError(f"pitch_errors_gear needs {z_g} values, got {fg.size}")
            # typical share per slot over one mesh cycle (median over the cycles)
            shape = np.median(share.reshape(share.shape[0], z_p, spm_g), axis=1)
            cycle = np.arange(n_g) // spm_g
            pos = np.arange(n_g) % spm_g
            pitch_g = np.zeros(n_g)
            for j in range(shape.shape[0]):
                pitch_g += shape[j, pos] * fg[np.mod(cycle - j, z_g)]
            pitch_g = _smooth_periodic(pitch_g, smooth)
            eg = eg + pitch_g
            deg = deg + _periodic_gradient(pitch_g, dthg)
        gtab = np.ascontiguousarray(
            np.vstack([np.column_stack([eg, deg]), [[eg[0], deg[0]]]])
        )
    else:
        n_g, dthg = 1, 1.0
        gtab = np.zeros((2, 2))

    # ---- drive, damping
    j_rigid = ip + ig * ratio**2
    wc = 2 * math.pi * drive.bandwidth_hz
    kc = j_rigid * wc**2
    cc = 2 * drive.damping_ratio * j_rigid * wc
    kpx, kpy, kgx, kgy = support.axes()
    zs = support.damping_ratio
    c_m = 2 * pair.mesh_damping_ratio * math.sqrt(k_mean * m_e)
    # self-consistent mean mesh force: the gear's mean moment balance
    # F (r_bg + <fmg>) = T_b (friction moments ∝ |F_d|), then the pinion's drive
    # torque that balances F (r_bp + <fmp>) is T_in + loss (feed-forward)
    t_b = t_in * r_bg / r_bp
    f_mean = t_b / (r_bg + float(np.mean(fmg)))
    loss = f_mean * (r_bp + float(np.mean(fmp))) - t_in

    # ---- step from the linearised system and the mesh period
    m6, _, k6 = linearised_matrices(
        pair, mesh_stiffness=float(k_col.max()), support=support, drive_stiffness=kc
    )
    wnat = natural_frequencies(m6, k6)
    w_max = max(profile.max_rpm(speed_rpm), speed_rpm) * 2 * math.pi / 60.0
    t_mesh_min = 2 * math.pi / (z_p * w_max)
    if integration.step is None:
        h_target = min(
            integration.omega_step / wnat[-1], t_mesh_min / integration.steps_per_mesh
        )
    else:
        h_target = integration.step
    q = max(1, math.ceil(1.0 / (fs * h_target) - 1e-9))
    h = 1.0 / (fs * q)
    if wnat[-1] * h > 2.5:
        raise ValueError(
            f"integrator step {h:.3g} s is unstable for the highest natural frequency "
            f"{wnat[-1] / (2 * math.pi):.4g} Hz (need omega*h <= 2.5)"
        )
    n_settle = round(integration.settle_time / h)
    n_margin = round(margin * fs) * q
    t0 = -(n_settle + n_margin) * h
    n_steps = n_settle + 2 * n_margin + round(duration * fs) * q

    # ---- profile
    prof = {"constant": 0.0, "ramp": 1.0, "fluctuation": 2.0}[profile.kind]
    pa = pf = 0.0
    if profile.kind == "ramp":
        pa = (float(profile.end_rpm) - speed_rpm) * 2 * math.pi / 60.0 / duration  # type: ignore[arg-type]
    elif profile.kind == "fluctuation":
        pa, pf = profile.fluctuation, 2 * math.pi * profile.fluctuation_hz
        if pa == 0:
            prof = 0.0

    par = np.zeros(_k.N_PARAMS)
    par[_k.P_RBP], par[_k.P_RBG] = r_bp, r_bg
    par[_k.P_CPHI], par[_k.P_SPHI] = math.cos(phi), math.sin(phi)
    par[_k.P_IP], par[_k.P_IG], par[_k.P_MP], par[_k.P_MG] = ip, ig, mp, mg
    par[_k.P_KPX], par[_k.P_KPY], par[_k.P_KGX], par[_k.P_KGY] = kpx, kpy, kgx, kgy
    par[_k.P_CPX] = 2 * zs * math.sqrt(kpx * mp)
    par[_k.P_CPY] = 2 * zs * math.sqrt(kpy * mp)
    par[_k.P_CGX] = 2 * zs * math.sqrt(kgx * mg)
    par[_k.P_CGY] = 2 * zs * math.sqrt(kgy * mg)
    par[_k.P_CM] = c_m
    par[_k.P_TIN] = t_in + loss
    par[_k.P_TB] = t_b
    par[_k.P_KC], par[_k.P_CC] = kc, cc
    par[_k.P_RATIO] = ratio
    par[_k.P_IGFF] = j_rigid
    par[_k.P_IGR] = ig * ratio
    par[_k.P_W0], par[_k.P_PROF], par[_k.P_PA], par[_k.P_PF] = w0, prof, pa, pf
    par[_k.P_INVDP], par[_k.P_NP] = 1.0 / dth, n_p
    par[_k.P_INVDG], par[_k.P_NG] = 1.0 / dthg, n_g
    par[_k.P_GAP] = 1.0 if backlash.enabled else 0.0
    par[_k.P_DAMPGAP] = 1.0 if mesh.damping_in_backlash else 0.0
    par[_k.P_SPEXP] = (
        XU_COEFFICIENTS[5]
        if (friction.enabled and friction.coefficient is None)
        else 0.0
    )
    par[_k.P_LIMIT] = integration.max_displacement

    # ---- backlash at the half-step nodes
    f_mesh_max = z_p * w_max / (2 * math.pi)
    wm_terms = backlash.n_terms
    cap = 1.0 / (10.0 * h * f_mesh_max)
    if cap > 1:
        wm_terms = max(
            1,
            min(
                backlash.n_terms,
                math.floor(math.log(cap) / math.log(backlash.scale)) + 1,
            ),
        )
    else:
        wm_terms = 1
    model_kw = {"pair": pair, "spall": spall, "speed_rpm": float(speed_rpm), "par": par}
    tmp = DynamicModel(
        **model_kw,
        ptab=ptab,
        gtab=gtab,
        btab=np.zeros(1),
        step=h,
        decimation=q,
        t0=t0,
        n_steps=n_steps,
        y0=np.zeros(12),
        k_mean=k_mean,
        omega_n=omega_n,
        natural_frequencies=wnat,
        wm_terms=wm_terms,
        backlash=backlash,
        input_torque=t_in,
    )
    contact_share = share
    if backlash.enabled and any(backlash.roughness) and backlash.drive == "contact":
        # the flank profile of every tooth at each pair's contact position, weighted
        # by the load shares (a function of the prescribed pinion angle)
        flank = flank_profile_table(backlash, share.shape[0], n_terms=wm_terms)
        share_w = np.ascontiguousarray(np.hstack([share, share[:, :1]]))
        th_half = _k.prescribed_uniform(par, t0, 0.5 * h, 2 * n_steps + 1)[0]
        btab = _k.contact_backlash_nodes(
            float(backlash.half_gap), th_half, share_w, float(z_p), flank
        )
    elif backlash.enabled and any(backlash.roughness):
        if prof == 0.0:  # uniform mesh angle z_p w0 (t0 + j h/2)
            btab = fractal_backlash_uniform(
                z_p * w0 * t0,
                z_p * w0 * 0.5 * h,
                2 * n_steps + 1,
                backlash,
                n_terms=wm_terms,
            )
        else:  # the mesh angle at t0 + j h/2, then the series by Taylor tables
            psi = _k.prescribed_uniform(par, t0, 0.5 * h, 2 * n_steps + 1)[0]
            psi *= z_p
            btab = fractal_backlash_taylor(psi, backlash, n_terms=wm_terms)
    else:
        btab = np.array([backlash.half_gap if backlash.enabled else 0.0])

    # ---- static equilibrium at t0
    th_start = tmp.prescribed(t0)[0]
    k0 = float(np.interp(th_start % (2 * np.pi), np.arange(n_p + 1) * dth, ptab[:, 0]))
    if k0 <= 0:
        k0 = float(stiffness.mean)
    # supports deflected by the mean mesh force and the friction force at t0
    ff0 = f_mean * float(
        np.interp(th_start % (2 * np.pi), np.arange(n_p + 1) * dth, ptab[:, 1])
    )
    if par[_k.P_PROF]:
        ff0 *= (float(tmp.prescribed(t0)[1]) / w0) ** par[_k.P_SPEXP]
    fx0 = f_mean * math.cos(phi) + ff0 * math.sin(phi)
    fy0 = f_mean * math.sin(phi) - ff0 * math.cos(phi)
    y0 = np.zeros(12)
    y0[2] = -fx0 / kpx
    y0[3] = fx0 / kgx
    y0[4] = -fy0 / kpy
    y0[5] = fy0 / kgy
    e0 = float(np.interp(th_start % (2 * np.pi), np.arange(n_p + 1) * dth, ptab[:, 4]))
    if n_g > 1:
        e0 += float(
            np.interp(
                (ratio * th_start) % (2 * np.pi), np.arange(n_g + 1) * dthg, gtab[:, 0]
            )
        )
    target = f_mean / k0 + (float(btab[0]) if backlash.enabled else 0.0)
    trans = (y0[2] - y0[3]) * math.cos(phi) + (y0[4] - y0[5]) * math.sin(phi)
    y0[1] = (trans - e0 - target) / r_bg
    # quasi-static speeds: δ̇ = 0 (the TE's rate taken up by the rotations) with no
    # rigid-body momentum, i_p u̇_p + (z_p/z_g) i_g u̇_g = 0
    w_start = float(tmp.prescribed(t0)[1])
    de0 = w_start * float(
        np.interp(th_start % (2 * np.pi), np.arange(n_p + 1) * dth, ptab[:, 5])
    )
    if n_g > 1:
        de0 += (
            ratio
            * w_start
            * float(
                np.interp(
                    (ratio * th_start) % (2 * np.pi),
                    np.arange(n_g + 1) * dthg,
                    gtab[:, 1],
                )
            )
        )
    # r_bp u̇_p - r_bg u̇_g = de0,  ip u̇_p + ratio ig u̇_g = 0
    den = r_bp * ratio * ig + r_bg * ip
    y0[6] = de0 * ratio * ig / den
    y0[7] = -de0 * ip / den
    info = {
        "mesh_damping": c_m,
        "drive_stiffness": kc,
        "drive_damping": cc,
        "friction_loss_torque": loss,
        "mean_friction_per_load": float(np.mean(ffr)),
        "contact_share": contact_share,
    }
    model = DynamicModel(
        **model_kw,
        ptab=ptab,
        gtab=gtab,
        btab=np.ascontiguousarray(btab),
        step=h,
        decimation=q,
        t0=t0,
        n_steps=n_steps,
        y0=y0,
        k_mean=k_mean,
        omega_n=omega_n,
        natural_frequencies=wnat,
        wm_terms=wm_terms,
        backlash=backlash,
        input_torque=t_in,
        info=info,
    )
    if integration.balance_drive and kc > 0:
        model = _balance_feed_forward(model, n_settle, 1.0 / f_mesh_max, j_rigid)
    return model


BALANCE_GAIN = 10.0
"""Bandwidth factor of the drive during the balanced settling (see
:func:`_balance_feed_forward`)."""


def _balance_feed_forward(
    model: DynamicModel, n_settle: int, t_mesh: float, j_rigid: float
) -> DynamicModel:
    r"""Settle with a stiff drive, measure the mean torque, continue balanced.

    The settling span (whole mesh periods of it) is integrated with the drive's
    bandwidth × :data:`BALANCE_GAIN` (its slow mode, τ = 1/(ζ_c ω_c) = 0.11 s at
    the defaults, then settles in 1/10 of the time). Over the last half of that
    span the rigid-body momentum :math:`L = I_p\dot u_p + (z_p/z_g) I_g\dot u_g`
    obeys :math:`\dot L = T_a - J\ddot\Theta_p - T_{need}(t)` exactly (the mesh
    force cancels), so the mean torque the rotation needs is
    :math:`\overline{T_a - J\ddot\Theta_p} - \Delta L / T_w`. That becomes the
    feed-forward (the model-based one, the mean friction loss at the
    self-consistent mean force, misses the correlation of the mesh-force
    fluctuation with the friction arms), the state at the end of the span, less
    the stiff drive's small static offset, is the initial state and the run
    continues from there with the nominal drive: no controller offset and no
    slow transient. The integrated steps are the same as without it.
    """
    p = model.par
    per = t_mesh / model.step
    n_w = round(math.floor(0.5 * n_settle / per) * per)
    if n_w < 16:
        return model
    fast = p.copy()
    fast[_k.P_KC] *= BALANCE_GAIN**2
    fast[_k.P_CC] *= BALANCE_GAIN
    out = _run_kernel(dataclasses.replace(model, n_steps=n_w, par=fast), n_w)
    y_w = out[-1, :12].copy()
    # first estimate: the stiff drive's steady torque = its mean (rigid mode settled)
    need = fast[_k.P_TIN]
    # then the nominal drive from that state for the same number of steps: its mean
    # torque by the momentum balance (exact whatever its transient)
    nom = p.copy()
    btab_w = model.btab if model.btab.shape[0] == 1 else model.btab[2 * n_w :]
    seg = _run_kernel(
        dataclasses.replace(
            model,
            par=nom,
            y0=y_w,
            t0=model.t0 + n_w * model.step,
            n_steps=n_w,
            btab=np.ascontiguousarray(btab_w),
        ),
        0,
    )
    up, dup, dug = seg[:, 0], seg[:, 6], seg[:, 7]
    mom = p[_k.P_IP] * dup + p[_k.P_RATIO] * p[_k.P_IG] * dug
    td = nom[_k.P_TIN] - nom[_k.P_KC] * up - nom[_k.P_CC] * dup
    td_mean = float((td[:-1].sum() + td[1:].sum()) * 0.5 / n_w)
    need = td_mean - float(mom[-1] - mom[0]) / (n_w * model.step)
    n_w_used = n_w
    # the stiff drive's static offset (FF - need) / k_c': remove it (a rigid
    # rotation of both gears, δ unchanged)
    offset = (fast[_k.P_TIN] - need) / fast[_k.P_KC]
    y = y_w.copy()
    n_w = n_w_used
    y[0] -= offset
    y[1] -= p[_k.P_RATIO] * offset
    par = p.copy()
    par[_k.P_TIN] = need
    info = dict(model.info)
    info["friction_loss_torque"] = need - model.input_torque
    btab = model.btab if model.btab.shape[0] == 1 else model.btab[2 * n_w :]
    return dataclasses.replace(
        model,
        par=par,
        info=info,
        y0=y,
        t0=model.t0 + n_w * model.step,
        n_steps=model.n_steps - n_w,
        btab=np.ascontiguousarray(btab),
    )


# --------------------------------------------------------------------------------------
# Response
# --------------------------------------------------------------------------------------

_FRAME_COLUMNS = (
    ("time", "s"),
    ("theta_p", "rad"),
    ("theta_g", "rad"),
    ("omega_p", "rad/s"),
    ("omega_g", "rad/s"),
    ("x_p", "m"),
    ("x_g", "m"),
    ("y_p", "m"),
    ("y_g", "m"),
    ("vx_p", "m/s"),
    ("vx_g", "m/s"),
    ("vy_p", "m/s"),
    ("vy_g", "m/s"),
    ("ax_p", "m/s^2"),
    ("ax_g", "m/s^2"),
    ("ay_p", "m/s^2"),
    ("ay_g", "m/s^2"),
    ("alpha_p", "rad/s^2"),
    ("alpha_g", "rad/s^2"),
    ("mesh_force", "N"),
    ("friction_force", "N"),
    ("delta", "m"),
    ("dte", "m"),
    ("stiffness", "N/m"),
    ("backlash", "m"),
    ("drive_torque", "N m"),
)


@dataclass(frozen=True, slots=True, kw_only=True)
class Response:
    """Simulated response of the gear pair (SI units, one value per sample).

    Attributes
    ----------
    time : ndarray, shape (n,)
        Sample times [s], from 0.
    fs : float
        Sample rate [Hz].
    theta_p, theta_g : ndarray
        Total rotation angles [rad]; the tach fires at theta_p ≡ 0 (mod 2π).
    omega_p, omega_g : ndarray
        Angular speeds [rad/s].
    x_p, x_g, y_p, y_g : ndarray
        Centre displacements [m] (x ⟂ line of centres, y along it).
    vx_p, vx_g, vy_p, vy_g : ndarray
        Velocities [m/s].
    ax_p, ax_g, ay_p, ay_g : ndarray
        Accelerations [m/s^2] (ay_p: the paper's horizontal channel).
    alpha_p, alpha_g : ndarray
        Angular accelerations [rad/s^2].
    mesh_force, friction_force : ndarray
        Dynamic mesh force F_d (Eq. 26) and total friction force F_f [N].
    delta : ndarray
        Relative displacement along the line of action δ (Eq. 25) [m].
    dte : ndarray
        Dynamic transmission error r_bp θ_p − r_bg θ_g [m].
    stiffness, backlash : ndarray
        Mesh stiffness k [N/m] and backlash b [m] in force.
    drive_torque : ndarray
        Torque of the speed-controlled drive [N m].
    speed_rpm : float
        Nominal pinion speed [rpm].
    pair, spall : GearPair, Spall or None
    k_mean : float
        Healthy mean mesh stiffness [N/m].
    omega_n : float
        sqrt(k_mean / m_e) [rad/s].
    omega : float
        Dimensionless excitation frequency Ω at the nominal speed [-].
    step : float
        Integrator step [s].
    decimation : int
        Integrator steps per output sample (1: at the integrator's rate).
    input_torque : float
        T_in [N m].
    metadata : dict
        Extra ``key: value`` lines for :meth:`to_csv`.
    """

    time: NDArray[np.float64]
    fs: float
    theta_p: NDArray[np.float64]
    theta_g: NDArray[np.float64]
    omega_p: NDArray[np.float64]
    omega_g: NDArray[np.float64]
    x_p: NDArray[np.float64]
    x_g: NDArray[np.float64]
    y_p: NDArray[np.float64]
    y_g: NDArray[np.float64]
    vx_p: NDArray[np.float64]
    vx_g: NDArray[np.float64]
    vy_p: NDArray[np.float64]
    vy_g: NDArray[np.float64]
    ax_p: NDArray[np.float64]
    ax_g: NDArray[np.float64]
    ay_p: NDArray[np.float64]
    ay_g: NDArray[np.float64]
    alpha_p: NDArray[np.float64]
    alpha_g: NDArray[np.float64]
    mesh_force: NDArray[np.float64]
    friction_force: NDArray[np.float64]
    delta: NDArray[np.float64]
    dte: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    backlash: NDArray[np.float64]
    drive_torque: NDArray[np.float64]
    speed_rpm: float
    pair: GearPair
    spall: Spall | None
    k_mean: float
    omega_n: float
    omega: float
    step: float
    decimation: int
    input_torque: float
    metadata: Mapping[str, str] = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.time.size)

    def to_frame(self) -> Any:
        """All channels as a pandas DataFrame with columns ``name [unit]``."""
        import pandas as pd

        return pd.DataFrame(
            {f"{name} [{unit}]": getattr(self, name) for name, unit in _FRAME_COLUMNS}
        )

    def csv_metadata(self) -> dict[str, str]:
        """Return the ``# key: value`` lines of :meth:`to_csv`.

        ``source``, ``sample_rate_hz``, ``speed_rpm``, ``z_pinion``, ``z_gear`` (the
        golden format), then the entries of ``metadata``.
        """
        meta = {
            "source": "gearspall.synth.simulate",
            "sample_rate_hz": f"{self.fs:.17g}",
            "speed_rpm": f"{self.speed_rpm:.17g}",
            "z_pinion": str(self.pair.z_pinion),
            "z_gear": str(self.pair.z_gear),
        }
        for key, value in self.metadata.items():
            if not key.replace("_", "").isalnum() or key.lower() != key:
                raise ValueError(
                    f"metadata keys must be lower_case_with_underscores: {key!r}"
                )
            meta[key] = str(value).replace("\n", " ")
        return meta

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write the recording in the format of ``docs/conventions.md``.

        Metadata lines ``# key: value``, one header row
        ``time [s],x_p [m],y_p [m],x_g [m],y_g [m],ax_p [m/s^2],ay_p [m/s^2],
        ax_g [m/s^2],ay_g [m/s^2],mesh_force [N]``, then one row per sample in
        ``%.17g``; a ``.gz`` suffix writes gzip.

        Parameters
        ----------
        path : str or path-like
            Output file.
        """
        import gzip

        path = os.fspath(path)
        data = np.column_stack([getattr(self, attr) for _, attr in CSV_COLUMNS])
        lines = [f"# {k}: {v}" for k, v in self.csv_metadata().items()]
        lines.append(",".join(name for name, _ in CSV_COLUMNS))
        opener = gzip.open if path.endswith(".gz") else open
        with opener(path, "wt", encoding="utf-8", newline="\n") as fh:  # type: ignore[operator]
            fh.write("\n".join(lines) + "\n")
            np.savetxt(fh, data, fmt="%.17g", delimiter=",")


def run_model(model: DynamicModel, *, record_from: int = 0) -> NDArray[np.float64]:
    """Integrate a :class:`DynamicModel` with the compiled RK4 kernel.

    Parameters
    ----------
    model : DynamicModel
        From :func:`build_model` (change ``y0`` with ``dataclasses.replace``).
    record_from : int, default 0
        First step node kept.

    Returns
    -------
    out : ndarray, shape (n_steps + 1 - record_from, len(synth.integrate.CHANNELS))
        Node n at time ``model.t0 + (record_from + n) * model.step``.

    Raises
    ------
    IntegrationError
        On divergence or a non-finite state.
    """
    return _run_kernel(model, record_from)


def _run_kernel(model: DynamicModel, record_from: int) -> NDArray[np.float64]:
    n_rec = model.n_steps + 1 - record_from
    out = np.empty((n_rec, len(_k.CHANNELS)))
    status, step, _ = _k.rk4_run(
        model.y0,
        model.t0,
        model.step,
        model.n_steps,
        model.par,
        model.ptab,
        model.gtab,
        model.btab,
        out,
        record_from,
    )
    # one sum instead of an isfinite mask: NaN and inf propagate into it (the
    # kernel bounds the state, so a finite record cannot overflow the sum)
    if status != _k.STATUS_OK or not math.isfinite(float(out.sum())):
        t_fail = model.t0 + step * model.step
        raise IntegrationError(
            f"integration diverged at t = {t_fail:.6g} s (|x|, |y| > "
            f"{model.par[_k.P_LIMIT]:g} m or non-finite state); check the "
            "parameters or "
            "reduce the step"
        )
    return out


DECIMATION_PASSBAND = 0.4
"""Usable band of a resampled Response: flat (ripple < 1e-3 dB) to this fraction of
``fs``; the anti-aliasing FIR attenuates ≥ ``DECIMATION_STOPBAND_DB`` from fs/2 up."""

DECIMATION_STOPBAND_DB = 90.0
"""Kaiser design attenuation of the anti-aliasing FIR [dB] (≥ 80 dB at fs/2)."""


@functools.lru_cache(maxsize=16)
def _decimation_taps(q: int) -> NDArray[np.float64]:
    """Return the anti-aliasing FIR for decimation by q (zero phase, odd length).

    Kaiser window design (``scipy.signal.kaiserord``) with the transition band from
    ``DECIMATION_PASSBAND`` fs to fs/2 (fs the output rate) and
    ``DECIMATION_STOPBAND_DB`` attenuation, cutoff in the middle: everything at or
    above fs/2 (which would fold into the band) is ≥ 80 dB down, the band below
    0.4 fs passes flat. Unit DC gain.
    """
    width = 2.0 * (0.5 - DECIMATION_PASSBAND) / q  # of the integrator's Nyquist
    numtaps, beta = scipy.signal.kaiserord(DECIMATION_STOPBAND_DB, width)
    numtaps |= 1
    cutoff = (0.5 + DECIMATION_PASSBAND) / q
    taps = scipy.signal.firwin(numtaps, cutoff, window=("kaiser", beta))
    return taps / taps.sum()


DECIMATION_MARGIN = 32
"""Output samples simulated at each end for the FIR's window (its half length is
28.6 q + 1 integrator steps, < 30 output samples)."""


def simulate(
    pair: GearPair,
    spall: Spall | None = None,
    *,
    speed_rpm: float,
    duration: float,
    fs: float,
    load: Load = Load(),
    support: Support = Support(),
    mesh: MeshModel = MeshModel(),
    backlash: Backlash = Backlash(),  # noqa: B008
    friction: Friction = Friction(),  # noqa: B008
    transmission_error: TransmissionError = TransmissionError(),  # noqa: B008
    errors: ManufacturingErrors = ManufacturingErrors(),  # noqa: B008
    profile: SpeedProfile = SpeedProfile(),
    drive: SpeedControl = SpeedControl(),
    integration: Integration = Integration(),
    stiffness: MeshStiffnessLike | None = None,
    resample: bool = True,
    max_frequency: float | None = None,
) -> Response:
    """Simulate the 6-DOF gear pair (Eqs. 24-34 of [1]_) with fixed-step RK4.

    Parameters
    ----------
    pair : GearPair
        Gear pair (``GearPair.paper()`` = Table 2).
    spall : Spall or None
        Pinion spall (``Spall.paper()`` = Table 1); None for a healthy pair.
    speed_rpm : float
        Nominal pinion speed [rpm] (> 0), see :class:`SpeedProfile`.
    duration : float
        Recorded duration [s] (> 0), after ``integration.settle_time``.
    fs : float
        Output sample rate [Hz].
    load, support, mesh, backlash, friction, transmission_error, errors
        Parameter records (see each class; the defaults reproduce the paper).
    profile, drive, integration
        Parameter records (see each class; the defaults reproduce the paper).
    stiffness : MeshStiffness-like, optional
        Mesh-stiffness table over one pinion revolution (default:
        ``synth.stiffness.mesh_stiffness(pair, spall)``, cached per pair).
    resample : bool, default True
        True: anti-alias (Kaiser-designed FIR, zero phase, ≥ 80 dB from fs/2 up,
        flat to 0.4 fs: the usable band) and decimate to ``fs``; False: return
        every integrator step (rate ``fs * decimation``).
    max_frequency : float, optional
        Highest frequency of interest [Hz]; ``fs`` must be at least twice it.

    Returns
    -------
    response : Response

    Raises
    ------
    ValueError
        Bad input (non-positive speed, duration or fs, NaN parameters, fs below
        2 × max_frequency).
    IntegrationError
        The integration diverged or became non-finite.

    Examples
    --------
    >>> from synth.dynamics import rectangular_stiffness
    >>> pair = GearPair.paper()
    >>> r = simulate(pair, speed_rpm=600, duration=0.05, fs=10_000,
    ...              stiffness=rectangular_stiffness(pair))
    >>> r.time.size, round(r.fs)
    (500, 10000)
    """
    _finite("fs", fs, positive=True)
    if max_frequency is not None:
        _finite("max_frequency", max_frequency, positive=True)
        if fs < 2 * max_frequency:
            raise ValueError(
                f"fs = {fs:g} Hz is below twice the highest requested frequency "
                f"{max_frequency:g} Hz"
            )
    _finite("duration", duration, positive=True)
    if duration * fs < 2:
        raise ValueError(
            f"duration {duration:g} s at fs {fs:g} Hz gives fewer than 2 samples"
        )
    # the FIR's half length is < 30 output samples for every q (kaiserord)
    margin = DECIMATION_MARGIN / fs if resample else 0.0
    model = build_model(
        pair,
        spall,
        speed_rpm=speed_rpm,
        duration=duration,
        fs=fs,
        load=load,
        support=support,
        mesh=mesh,
        backlash=backlash,
        friction=friction,
        transmission_error=transmission_error,
        errors=errors,
        profile=profile,
        drive=drive,
        integration=integration,
        stiffness=stiffness,
        margin=margin,
    )
    q = model.decimation
    n_margin = round(margin * fs) * q
    n_settle = round(-model.t0 / model.step) - n_margin
    out = _run_kernel(model, record_from=n_settle)
    n_out = round(duration * fs)
    if resample and q > 1:
        # = scipy.signal.resample_poly(out, 1, q, axis=0)[m : m + n_out] (its Kaiser
        # FIR), computing only the kept rows, whose windows lie inside the margin
        taps = _decimation_taps(q).copy()
        m = n_margin // q
        half = (taps.size - 1) // 2
        if m * q >= half and (m + n_out - 1) * q + half < out.shape[0]:
            out = _k.fir_decimate(out, taps, q, m, n_out)
        else:
            dec = scipy.signal.resample_poly(
                np.ascontiguousarray(out.T), 1, q, axis=1, window=taps
            )
            out = dec[:, m : m + n_out].T
        rate = fs
    elif resample:
        out = out[n_margin : n_margin + n_out]
        rate = fs
    else:
        out = out[: n_out * q]
        rate = fs * q
    t = np.arange(out.shape[0]) / rate
    # θ, ω, α of both gears and the DTE in one compiled pass
    rot = _k.rotations(out, model.par, 1.0 / rate)
    ch = {name: out[:, i] for i, name in enumerate(_k.CHANNELS)}
    return Response(
        time=t,
        fs=float(rate),
        theta_p=rot[0],
        theta_g=rot[1],
        omega_p=rot[2],
        omega_g=rot[3],
        x_p=ch["x_p"],
        x_g=ch["x_g"],
        y_p=ch["y_p"],
        y_g=ch["y_g"],
        vx_p=ch["vx_p"],
        vx_g=ch["vx_g"],
        vy_p=ch["vy_p"],
        vy_g=ch["vy_g"],
        ax_p=ch["ax_p"],
        ax_g=ch["ax_g"],
        ay_p=ch["ay_p"],
        ay_g=ch["ay_g"],
        alpha_p=rot[4],
        alpha_g=rot[5],
        mesh_force=ch["mesh_force"],
        friction_force=ch["friction_force"],
        delta=ch["delta"],
        dte=rot[6],
        stiffness=ch["stiffness"],
        backlash=ch["backlash"],
        drive_torque=ch["drive_torque"],
        speed_rpm=float(speed_rpm),
        pair=pair,
        spall=spall,
        k_mean=model.k_mean,
        omega_n=model.omega_n,
        omega=omega_from_rpm(pair, speed_rpm, model.k_mean),
        step=model.step,
        decimation=q if resample else 1,
        input_torque=model.input_torque,
    )
