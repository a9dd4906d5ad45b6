"""The drawn parameters of a dataset: one registry, :data:`PARAMETERS`.

Each :class:`Parameter` is one row of the table a plan file, a label column
and the simulator share: its plan-file key (with the file's unit), its SI
:class:`~synth.dataset.draw.RunSpec` field (the label column), the unit
conversion, the admissible range, the default used when a plan does not
mention it, and the record field it sets in the simulation (``sets``), which
is what lets :func:`synth.dataset.simulator.physics_response` bind a run to
the physics without naming the parameters again.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from synth.dataset.distributions import (
    Choice,
    Distribution,
    Fixed,
    LogUniform,
    Mixture,
    Uniform,
    did_you_mean,
    from_file,
    is_number,
    is_quantity,
    is_si,
    plan_error,
    show,
    unscale,
)
from synth.params import SPALL_CONTACT_MODELS

__all__ = [
    "DEG",
    "MM",
    "PARAMETERS",
    "SPALL_SIZE_FIELDS",
    "SPEED_PROFILES",
    "UM",
    "Parameter",
    "by_key",
]

SPEED_PROFILES = ("constant", "ramp_up", "ramp_down", "fluctuation")
"""Speed profiles a plan can draw (see :class:`~synth.dataset.draw.RunSpec`)."""

MM, UM, DEG = 1e-3, 1e-6, math.pi / 180.0
"""Scales of the plan file's millimetres, micrometres and degrees to SI."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Parameter:
    """One drawn parameter: its plan-file key, SI field, unit and admissible range.

    Parameters
    ----------
    field : str
        Name in :class:`RunSpec` and in the labels (SI value).
    key : str
        ``section.name`` in a plan file; the name carries the file's unit.
    unit : str
        SI unit of ``field`` ("-" for dimensionless).
    scale : float
        SI value = plan-file value x ``scale`` (1e-3 for mm, pi/180 for deg).
    default : float, int or str
        SI value used when a plan does not mention the parameter.
    low, high : float or None
        Admissible range of the SI value (inclusive; None = unbounded).
    choices : tuple of str or None
        The categories of a categorical parameter.
    integer : bool
        Whether values must be integers.
    doc : str
        What it is.
    sets : str or None
        The record field the value sets in the simulation, ``"record.field"``:
        a record of :class:`synth.dynamics.Conditions` (``load``,
        ``backlash``, ...), ``spall`` (:class:`synth.params.Spall`) or
        ``sensor`` (:class:`synth.sensor.SensorModel`). ``None`` for a
        parameter the simulator binds by hand (the speed profile, the pitch
        errors) or the plan derives (``spall_depth_ratio``).
    form : {"value", "both", "factor"}
        How: the value itself, the same value for pinion and gear (a
        ``(pinion, gear)`` field), or a factor on the record's default.
    """

    field: str
    key: str
    unit: str
    scale: float = 1.0
    default: float | int | str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    integer: bool = False
    doc: str
    sets: str | None = None
    form: str = "value"

    def to_si(self, v: Any) -> float | int:
        """Convert a plan-file number of this parameter to SI units."""
        if self.integer and not is_si(v):
            return v
        return from_file(v, self.scale)

    def parse(self, spec: Any) -> Distribution:
        """Read a distribution from its TOML form, converted to SI."""
        return _parse_distribution(self, spec)

    def check(self, dist: Any) -> None:
        """Raise a one-line ``ValueError`` unless ``dist`` fits this parameter."""
        _check_distribution(self, dist)

    def check_value(self, v: Any, *, where: str | None = None) -> None:
        """Raise a one-line ``ValueError`` unless ``v`` is an admissible SI value."""
        _check_value(self, v, where=where)


PARAMETERS: Mapping[str, Parameter] = MappingProxyType(
    {
        p.field: p
        for p in (
            Parameter(
                field="speed_rpm",
                key="operating.speed_rpm",
                unit="rpm",
                default=600.0,
                low=1.0,
                high=30_000.0,
                doc="mean pinion speed (the unit of synth.simulate's speed_rpm)",
            ),
            Parameter(
                field="load_torque",
                sets="load.gear_torque",
                key="operating.load_torque_nm",
                unit="N m",
                default=100.0,
                low=0.0,
                high=1e5,
                doc="load (output) torque on the gear",
            ),
            Parameter(
                field="speed_profile",
                key="operating.speed_profile",
                unit="-",
                default="constant",
                choices=SPEED_PROFILES,
                doc="constant, linear run-up / coast-down, or slow sinusoidal "
                "fluctuation about the mean",
            ),
            Parameter(
                field="speed_variation",
                key="operating.speed_variation",
                unit="-",
                default=0.0,
                low=0.0,
                high=0.5,
                doc="relative speed change: ramps run from (1 -/+ v) to "
                "(1 +/- v) times the mean; fluctuation amplitude v",
            ),
            Parameter(
                field="speed_fluctuation_frequency",
                key="operating.fluctuation_hz",
                unit="Hz",
                default=1.0,
                low=1e-3,
                high=100.0,
                doc="frequency of the slow speed fluctuation",
            ),
            Parameter(
                field="spall_width",
                sets="spall.width",
                key="spall.width_mm",
                unit="m",
                scale=MM,
                default=4e-3,
                low=1e-6,
                high=0.1,
                doc="spall chord across the profile w_s (Eq. 4)",
            ),
            Parameter(
                field="spall_length",
                sets="spall.length",
                key="spall.length_mm",
                unit="m",
                scale=MM,
                default=16e-3,
                low=1e-6,
                high=0.1,
                doc="spall extent along the face width l_s (Eq. 5)",
            ),
            Parameter(
                field="spall_depth",
                sets="spall.depth",
                key="spall.depth_mm",
                unit="m",
                scale=MM,
                default=2e-3,
                low=1e-7,
                high=0.05,
                doc="spall depth h_s at the centre; h_s <= w_s/2",
            ),
            Parameter(
                field="spall_depth_ratio",
                key="spall.depth_ratio",
                unit="-",
                default=1.0,
                low=1e-3,
                high=1.0,
                doc="depth as a fraction of its largest value w_s/2 (give "
                "depth_mm or depth_ratio, not both)",
            ),
            Parameter(
                field="spall_angle",
                sets="spall.angle",
                key="spall.angle_deg",
                unit="rad",
                scale=DEG,
                default=math.radians(18.0),
                low=0.0,
                high=math.radians(89.0),
                doc="slope of the spall chord theta_s (Eq. 6)",
            ),
            Parameter(
                field="spall_x_start",
                sets="spall.x_start",
                key="spall.x_start_mm",
                unit="m",
                scale=MM,
                default=66e-3,
                low=1e-3,
                high=2.0,
                doc="centre-line coordinate x where the chord starts (not a "
                "radius, docs/conventions.md)",
            ),
            Parameter(
                field="spall_x_position",
                key="spall.x_position",
                unit="-",
                default=math.nan,
                low=0.0,
                high=1.0,
                doc="where the chord starts, as a fraction of the room the active "
                "flank leaves for it: x_start = x_SAP + u (x_tip - x_SAP - w_s cos "
                "theta_s), so every size fits (format 2; give x_start_mm or "
                "x_position, not both)",
            ),
            Parameter(
                field="spall_tooth",
                sets="spall.tooth",
                key="spall.tooth",
                unit="-",
                default=0,
                low=0,
                high=10_000,
                integer=True,
                doc="index of the spalled pinion tooth",
            ),
            Parameter(
                field="roughness",
                sets="backlash.roughness",
                form="both",
                key="surface.roughness_um",
                unit="m",
                scale=UM,
                default=0.8e-6,
                low=0.0,
                high=50e-6,
                doc="arithmetic mean roughness R_a of each flank (Eq. 28)",
            ),
            Parameter(
                field="fractal_dimension",
                sets="backlash.fractal_dimension",
                form="both",
                key="surface.fractal_dimension",
                unit="-",
                default=1.1,
                low=1.0001,
                high=1.9999,
                doc="Weierstrass-Mandelbrot fractal dimension D, 1 < D < 2",
            ),
            Parameter(
                field="backlash",
                sets="backlash.half_gap",
                key="mesh.backlash_um",
                unit="m",
                scale=UM,
                default=20e-6,
                low=0.0,
                high=1e-3,
                doc="nominal half backlash b_0 along the line of action",
            ),
            Parameter(
                field="te_amplitude",
                sets="transmission_error.amplitude",
                key="mesh.te_amplitude_um",
                unit="m",
                scale=UM,
                default=10e-6,
                low=0.0,
                high=1e-3,
                doc="amplitude of the mesh-periodic transmission error e_a",
            ),
            Parameter(
                field="spall_contact",
                sets="mesh.spall_contact",
                key="mesh.spall_contact",
                unit="-",
                default="paper",
                choices=SPALL_CONTACT_MODELS,
                doc="how the spall's lost contact enters the mesh stiffness: "
                "'paper' (Hertz term only, Eqs. 11, 23) or 'slices' (the spalled "
                "pair's stiffness times the loaded fraction of the face; "
                "docs/physics.md 3.5; format 2)",
            ),
            Parameter(
                field="support_stiffness_factor",
                sets="support.stiffness",
                form="factor",
                key="support.stiffness_factor",
                unit="-",
                default=1.0,
                low=1e-3,
                high=1e3,
                doc="factor on the simulator's support stiffness",
            ),
            Parameter(
                field="support_damping_factor",
                sets="support.damping_ratio",
                form="factor",
                key="support.damping_factor",
                unit="-",
                default=1.0,
                low=0.0,
                high=1e3,
                doc="factor on the simulator's support damping",
            ),
            Parameter(
                field="eccentricity_pinion",
                sets="errors.eccentricity_pinion",
                key="manufacturing.eccentricity_pinion_um",
                unit="m",
                scale=UM,
                default=0.0,
                low=0.0,
                high=1e-3,
                doc="pinion eccentricity / runout (once-per-rev transmission error)",
            ),
            Parameter(
                field="eccentricity_gear",
                sets="errors.eccentricity_gear",
                key="manufacturing.eccentricity_gear_um",
                unit="m",
                scale=UM,
                default=0.0,
                low=0.0,
                high=1e-3,
                doc="gear eccentricity / runout",
            ),
            Parameter(
                field="pitch_error",
                key="manufacturing.pitch_error_um",
                unit="m",
                scale=UM,
                default=0.0,
                low=0.0,
                high=1e-3,
                doc="RMS of the per-tooth pitch-error steps of both members (their "
                "cumulative deviations: a closed random walk drawn from pair_seed)",
            ),
            Parameter(
                field="snr_db",
                sets="sensor.snr_db",
                key="sensor.snr_db",
                unit="dB",
                default=math.inf,
                low=-40.0,
                high=math.inf,
                doc="signal-to-noise ratio of every accelerometer channel, "
                "relative to that channel's noise-free power (inf: no noise)",
            ),
            Parameter(
                field="resonance_frequency",
                sets="sensor.resonance_frequency",
                key="sensor.resonance_hz",
                unit="Hz",
                default=3_000.0,
                low=1.0,
                high=1e6,
                doc="natural frequency of the housing/mount transfer path",
            ),
            Parameter(
                field="resonance_damping",
                sets="sensor.resonance_damping",
                key="sensor.resonance_damping",
                unit="-",
                default=0.05,
                low=1e-4,
                high=0.99,
                doc="damping ratio of the transfer-path resonance",
            ),
        )
    }
)
"""The drawn parameters by :class:`RunSpec` field, in design-dimension order."""
"""The drawn parameters by :class:`RunSpec` field, in design-dimension order."""

SPALL_SIZE_FIELDS = ("spall_width", "spall_length", "spall_depth", "spall_depth_ratio")
"""The parameters a plan's spall levels (or progressions) replace."""

_BY_KEY = {p.key: p for p in PARAMETERS.values()}


def by_key(key: str) -> Parameter | None:
    """Return the parameter of a plan-file key ``section.name`` (None if unknown)."""
    return _BY_KEY.get(key)


_DIST_KEYS = ("fixed", "uniform", "log_uniform", "choice", "mixture")


def _parse_distribution(p: Parameter, spec: Any) -> Distribution:
    """Distribution from its TOML form, converted to SI."""
    shape = "{uniform = [low, high]}" if p.choices is None else f"one of {p.choices}"
    if isinstance(spec, str):
        if p.choices is not None:
            return Fixed(value=spec)
        raise plan_error(
            f"{p.key} must be a number or a distribution table like {shape}, "
            f"got the text {spec!r}"
        )
    if is_quantity(spec):
        return Fixed(value=p.to_si(spec))
    if isinstance(spec, list):
        raise plan_error(f"{p.key}: write a list of values as {{choice = {spec!r}}}")
    if not isinstance(spec, Mapping):
        raise plan_error(
            f"{p.key} must be a number or a distribution table, got {spec!r}"
        )
    kinds = [k for k in spec if k in _DIST_KEYS]
    extra = [k for k in spec if k not in (*_DIST_KEYS, "weights")]
    if extra:
        hint = did_you_mean(extra[0], _DIST_KEYS)
        raise plan_error(
            f"unknown key {p.key + '.' + extra[0]!r}{hint} "
            f"(a distribution is one of {', '.join(_DIST_KEYS)})"
        )
    if len(kinds) != 1:
        raise plan_error(
            f"{p.key} needs exactly one of {', '.join(_DIST_KEYS)}, got {spec!r}"
        )
    kind = kinds[0]
    arg = spec[kind]
    if "weights" in spec and kind not in ("choice", "mixture"):
        raise plan_error(f"{p.key}: weights only go with choice or mixture")
    if kind == "fixed":
        return _parse_distribution(p, arg)
    if kind == "mixture":
        return _parse_mixture(p, arg, spec.get("weights"))
    if kind == "choice":
        if not isinstance(arg, list) or not arg:
            raise plan_error(f"{p.key}.choice must be a non-empty array, got {arg!r}")
        if p.choices is None and not all(is_quantity(v) for v in arg):
            bad = next(v for v in arg if not is_quantity(v))
            raise plan_error(f"{p.key}.choice must hold numbers, got {bad!r}")
        values = tuple(v if isinstance(v, str) else p.to_si(v) for v in arg)
        weights = spec.get("weights")
        if weights is not None:
            if not isinstance(weights, list) or not all(is_number(w) for w in weights):
                raise plan_error(f"{p.key}.weights must be an array of numbers")
            weights = tuple(float(w) for w in weights)
        return Choice(values=values, weights=weights)
    if (
        not isinstance(arg, list)
        or len(arg) != 2
        or not all(is_quantity(v) for v in arg)
    ):
        raise plan_error(
            f"{p.key}.{kind} must be [low, high] (two numbers), got {arg!r}"
        )
    lo, hi = (p.to_si(v) for v in arg)
    return (
        Uniform(low=lo, high=hi) if kind == "uniform" else LogUniform(low=lo, high=hi)
    )


def _parse_mixture(p: Parameter, arg: Any, weights: Any) -> Mixture:
    """``{mixture = [{uniform = [a, b]}, ...], weights = [...]}`` (format 2)."""
    shape = f"{p.key}.mixture must be an array of ranges ({{uniform = [lo, hi]}})"
    if p.choices is not None or p.integer:
        raise plan_error(f"{p.key} takes fixed or choice, not a mixture")
    if not isinstance(arg, list) or len(arg) < 2:
        raise plan_error(f"{shape} with at least two, got {arg!r}")
    parts = []
    for c in arg:
        d = _parse_distribution(p, c) if isinstance(c, Mapping) else None
        if not isinstance(d, Uniform | LogUniform):
            raise plan_error(f"{shape}, got {c!r}")
        parts.append(d)
    if weights is None:
        weights = [1.0] * len(parts)
    if not isinstance(weights, list) or not all(is_number(w) for w in weights):
        raise plan_error(f"{p.key}.weights must be an array of numbers")
    return Mixture(components=tuple(parts), weights=tuple(float(w) for w in weights))


def _check_value(p: Parameter, v: Any, *, where: str | None = None) -> None:
    where = where or p.key
    if p.choices is not None:
        if v not in p.choices:
            raise plan_error(
                f"{where} must be one of {', '.join(p.choices)}, got {v!r}"
            )
        return
    if isinstance(v, str):
        raise plan_error(f"{where} must be a number, got the text {v!r}")
    if not is_number(v) or math.isnan(v):
        raise plan_error(f"{where} must be a number, got {v!r}")
    if p.integer and (not isinstance(v, int)):
        raise plan_error(f"{where} must be an integer, got {v!r}")
    shown = show(unscale(v, p.scale))
    if p.low is not None and v < p.low:
        raise plan_error(
            f"{where} = {shown} is below its smallest admissible value "
            f"{show(unscale(p.low, p.scale))}"
        )
    if p.high is not None and v > p.high:
        raise plan_error(
            f"{where} = {shown} is above its largest admissible value "
            f"{show(unscale(p.high, p.scale))}"
        )


def _check_distribution(p: Parameter, dist: Any) -> None:
    if isinstance(dist, Fixed):
        _check_value(p, dist.value)
    elif isinstance(dist, Uniform | LogUniform):
        if p.choices is not None or p.integer:
            raise plan_error(f"{p.key} takes fixed or choice, not a range")
        _check_value(p, dist.low)
        _check_value(p, dist.high)
        if not dist.low < dist.high:
            raise plan_error(
                f"{p.key}: empty range [{show(unscale(dist.low, p.scale))}, "
                f"{show(unscale(dist.high, p.scale))}] (low must be < high; use "
                f"a number to hold it fixed)"
            )
        if not math.isfinite(dist.high):
            raise plan_error(f"{p.key}: a range needs finite bounds")
        if isinstance(dist, LogUniform) and dist.low <= 0:
            raise plan_error(
                f"{p.key}: log_uniform needs low > 0, got "
                f"{show(unscale(dist.low, p.scale))}"
            )
    elif isinstance(dist, Choice):
        if not dist.values:
            raise plan_error(f"{p.key}: choice needs at least one value")
        for v in dist.values:
            _check_value(p, v)
        if dist.weights is not None and (
            len(dist.weights) != len(dist.values)
            or any(not (is_number(w) and w >= 0) for w in dist.weights)
            or sum(dist.weights) <= 0
        ):
            raise plan_error(
                f"{p.key}: weights must be one number >= 0 per value, not all 0"
            )
    elif isinstance(dist, Mixture):
        if len(dist.components) < 2:
            raise plan_error(f"{p.key}: a mixture needs at least two ranges")
        for c in dist.components:
            if not isinstance(c, Uniform | LogUniform):
                raise plan_error(f"{p.key}: a mixture is made of ranges")
            _check_distribution(p, c)
        if (
            len(dist.weights) != len(dist.components)
            or any(not (is_number(w) and w >= 0) for w in dist.weights)
            or sum(dist.weights) <= 0
        ):
            raise plan_error(
                f"{p.key}: mixture weights must be one number >= 0 per range, not all 0"
            )
    else:
        raise plan_error(
            f"{p.key}: expected Fixed, Uniform, LogUniform, Choice or Mixture, got "
            f"{type(dist).__name__}"
        )
