"""Parameter records of the 6-DOF model and :class:`Conditions`, which groups them.

Every record is a frozen, keyword-only dataclass in SI units that validates
itself (one-line ``ValueError``). :class:`Conditions` holds one of each, the
records of :mod:`synth.excitation` (backlash, friction, transmission and
manufacturing errors) included, so that a run is ``(pair, spall, speed,
duration, fs, conditions)``; ``simulate(..., load=Load(...))`` and the other
keywords are the same as ``simulate(..., conditions=Conditions(load=...))``.

References
----------
.. [1] Cheng et al. (2022), Machines 10(2), 154: Table 2 and Section 4, the
   defaults of these records (the full reference: docs/physics.md §10).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

from synth.excitation import Backlash, Friction, ManufacturingErrors, TransmissionError
from synth.params import GearPair, check_number, check_spall_contact

__all__ = [
    "B_C",
    "RECORDS",
    "Conditions",
    "Integration",
    "Load",
    "MeshModel",
    "SpeedControl",
    "SpeedProfile",
    "Support",
]

B_C = 1e-6
"""Characteristic length of the dimensionless backlash b = b_h / b_c [m].

1 µm makes the paper's swept b = 17-75 a half backlash of 17-75 µm
(docs/physics.md §7.5)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Load:
    """Input torque of the pinion.

    Parameters
    ----------
    power : float, default 20e3
        Input power [W] (Table 2 of [1]_); the torque is power / mean pinion speed.
    torque : float or None, default None
        Input torque T_in [N m]; overrides ``power`` when given.
    gear_torque : float or None, default None
        Load torque T_b on the gear [N m]; the input torque is then
        :math:`T_b r_{bp}/r_{bg}` (the torque balance of the mean mesh force).
        Overrides ``power``; give it or ``torque``, not both.
    """

    power: float = 20e3
    torque: float | None = None
    gear_torque: float | None = None

    def __post_init__(self) -> None:
        check_number("power", self.power, nonneg=True)
        if self.torque is not None:
            check_number("torque", self.torque, nonneg=True)
        if self.gear_torque is not None:
            check_number("gear_torque", self.gear_torque, nonneg=True)
            if self.torque is not None:
                raise ValueError("give the load's torque or gear_torque, not both")

    def input_torque(self, pinion_speed: float, pair: GearPair | None = None) -> float:
        """Input torque [N m] at a mean pinion speed [rad/s].

        ``pair`` is needed only with ``gear_torque`` (for the base radii).
        """
        if self.gear_torque is not None:
            if pair is None:
                raise ValueError("a load given as gear_torque needs the gear pair")
            return self.gear_torque * (pair.pinion.base_radius / pair.gear.base_radius)
        return (
            float(self.torque) if self.torque is not None else self.power / pinion_speed
        )

    def overload(self, pair: GearPair, pinion_speed: float) -> str | None:
        """Why the teeth cannot carry this load at a pinion speed (None if they can).

        The mean mesh force :math:`T_{in}/r_{bp}` against
        :attr:`synth.params.GearPair.max_mesh_force` (Lewis).

        Parameters
        ----------
        pair : GearPair
            The gear pair.
        pinion_speed : float
            Lowest mean pinion speed of the run [rad/s] (a power gives its
            largest torque there).

        Returns
        -------
        str or None
            ``"an input torque of T N m (mean mesh force F N), beyond the C N the
            teeth carry"``, for the caller to prefix with what gave the load.
        """
        torque = self.input_torque(pinion_speed, pair)
        force, cap = torque / pair.pinion.base_radius, pair.max_mesh_force
        if force <= cap:
            return None
        return (
            f"an input torque of {torque:.3g} N m (mean mesh force {force:.3g} N), "
            f"beyond the {cap:.3g} N the teeth carry"
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class Support:
    """Radial support (shaft + bearing) stiffness and damping of both gears.

    Parameters
    ----------
    stiffness : float, default 1e8
        Stiffness of every axis [N/m] (docs/physics.md §7.4).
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
        check_number("support stiffness", self.stiffness, positive=True)
        for name in ("k_px", "k_py", "k_gx", "k_gy"):
            if getattr(self, name) is not None:
                check_number(name, getattr(self, name), positive=True)
        check_number("support damping_ratio", self.damping_ratio, nonneg=True)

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
    spall_contact : {"paper", "slices"}, default "paper"
        How a spall's loss of contact enters k(θ)
        (:func:`synth.stiffness.mesh_stiffness`): ``"paper"``, the shortened
        contact line in the Hertzian term only (Eqs. 11, 23; reproduces [1]_);
        ``"slices"``, the spalled pair keeps the loaded fraction L_e/L of its
        whole stiffness while its contact lies on the spall, L_e taken at the
        static mesh approach F/k_mean of the run (docs/physics.md §3.5). The
        spall enters the dynamics only through k(θ) in both.
    """

    constant_stiffness: bool = False
    damping_in_backlash: bool = True
    spall_contact: str = "paper"

    def __post_init__(self) -> None:
        check_spall_contact(self.spall_contact)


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
            check_number("end_rpm", self.end_rpm, positive=True)
        check_number("fluctuation", self.fluctuation, nonneg=True)
        if self.fluctuation > 0.5:
            raise ValueError(f"fluctuation must be <= 0.5, got {self.fluctuation!r}")
        check_number("fluctuation_hz", self.fluctuation_hz, positive=True)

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
        check_number("bandwidth_hz", self.bandwidth_hz, nonneg=True)
        check_number("damping_ratio", self.damping_ratio, nonneg=True)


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
        accuracy study in ``tests/test_kernels.py``).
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
            check_number("step", self.step, positive=True)
        check_number("omega_step", self.omega_step, positive=True)
        if self.omega_step > 2.5:
            raise ValueError(
                f"omega_step must be <= 2.5 (RK4 stability), got {self.omega_step}"
            )
        if not isinstance(self.steps_per_mesh, int) or self.steps_per_mesh < 4:
            raise ValueError(
                f"steps_per_mesh must be an integer >= 4, got {self.steps_per_mesh!r}"
            )
        check_number("settle_time", self.settle_time, nonneg=True)
        if not isinstance(self.samples_per_mesh, int) or self.samples_per_mesh < 8:
            raise ValueError(
                "samples_per_mesh must be an integer >= 8, "
                f"got {self.samples_per_mesh!r}"
            )
        check_number("max_displacement", self.max_displacement, positive=True)


@dataclass(frozen=True, slots=True, kw_only=True)
class Conditions:
    """Every parameter record of a run (what is not the pair, spall or sampling).

    Parameters
    ----------
    load : Load
    support : Support
    mesh : MeshModel
    backlash : synth.excitation.Backlash
    friction : synth.excitation.Friction
    transmission_error : synth.excitation.TransmissionError
    errors : synth.excitation.ManufacturingErrors
    profile : SpeedProfile
    drive : SpeedControl
    integration : Integration
        Each defaults to its record's defaults, which reproduce the paper.

    Examples
    --------
    >>> c = Conditions.of(None, {"load": Load(torque=300.0)})
    >>> c.load.torque, c.backlash == Backlash()
    (300.0, True)
    """

    load: Load = Load()
    support: Support = Support()
    mesh: MeshModel = MeshModel()
    backlash: Backlash = Backlash()  # noqa: RUF009 (frozen: safe to share)
    friction: Friction = Friction()  # noqa: RUF009
    transmission_error: TransmissionError = TransmissionError()  # noqa: RUF009
    errors: ManufacturingErrors = ManufacturingErrors()  # noqa: RUF009
    profile: SpeedProfile = SpeedProfile()
    drive: SpeedControl = SpeedControl()
    integration: Integration = Integration()

    @classmethod
    def of(
        cls, conditions: Conditions | None, records: Mapping[str, Any]
    ) -> Conditions:
        """Return ``conditions`` (default: all defaults) with ``records`` replaced.

        Parameters
        ----------
        conditions : Conditions or None
            The starting point.
        records : mapping of str to record
            Record keywords (``load=``, ``backlash=``, ...; see :data:`RECORDS`)
            as ``simulate`` and ``build_model`` accept them.

        Raises
        ------
        TypeError
            For a name that is not a record of :class:`Conditions`.
        """
        base = cls() if conditions is None else conditions
        unknown = sorted(set(records) - set(RECORDS))
        if unknown:
            raise TypeError(
                f"unexpected keyword argument {unknown[0]!r} (the parameter records "
                f"are {', '.join(RECORDS)})"
            )
        return dataclasses.replace(base, **records) if records else base


RECORDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Conditions))
"""Names of the records of :class:`Conditions`, the keywords of ``simulate``."""
