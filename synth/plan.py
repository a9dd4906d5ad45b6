"""Sampling plans of the dataset generator and the runs they draw.

A :class:`Plan` says what varies between the simulation runs of a dataset and
how: a distribution per drawn parameter, a space-filling design, discrete
cells (a speed x load grid, a set of spall sizes) that an evaluation can hold
out whole, and *progressions* (one gear pair recorded repeatedly while its
spall grows). :func:`draw_runs` turns a plan and a master seed into one
:class:`RunSpec` per run: every drawn parameter in SI units, a frozen record
whose :func:`dataclasses.asdict` is the run's label row.

Plans are written as TOML (millimetres, degrees, micrometres and dB at this
edge, every key carrying its unit) and read by :meth:`Plan.from_toml`; the
same plan is a Python object whose values are SI. :data:`PARAMETERS` is the
single table of the drawn parameters: TOML key, unit, SI field and the value
used when a plan does not mention it. Everything wrong with a plan (an
unknown key, an empty range, a spall that cannot fit the flank, a number
given as text) is a one-line :class:`ValueError` raised while the plan is
built, before any work starts.

Determinism
-----------
Run ``i`` owns the ``i``-th child of ``numpy.random.SeedSequence(master)``
(``spawn`` by run index): its simulation seed, its manufacturing-error seed
and, for the ``random`` design, its parameter draws come from that child
alone, so the first runs of a larger dataset equal a smaller one with the same
seed. The ``lhs`` and ``sobol`` designs place all independent runs jointly
(their points depend on the number of runs) from a design stream of the
master seed. Nothing depends on how the runs are later spread over workers.
"""

from __future__ import annotations

import difflib
import itertools
import math
import tomllib
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from importlib import resources
from os import PathLike
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from synth.params import GearPair, Spall
from synth.sensor import UNITS

__all__ = [
    "DESIGNS",
    "PARAMETERS",
    "SPEED_PROFILES",
    "Choice",
    "Fixed",
    "LogUniform",
    "Parameter",
    "Plan",
    "Progressions",
    "RunSpec",
    "SpallSize",
    "Uniform",
    "active_flank",
    "draw_runs",
    "severity_class",
]

DESIGNS = ("random", "lhs", "sobol")
"""Designs: independent draws, Latin hypercube, scrambled Sobol' (scipy.stats.qmc)."""

SPEED_PROFILES = ("constant", "ramp_up", "ramp_down", "fluctuation")
"""Speed profiles a plan can draw (see :class:`RunSpec`)."""

FORMAT_VERSION = 1
"""Version of the plan file format (the ``format`` key, optional)."""

_PROGRESSION_STREAM = 0x7FFF_0001
_DESIGN_STREAM = 0x7FFF_0002
_REDRAW_STREAM = 0x7FFF_0003
_MAX_REDRAWS = 64


# --------------------------------------------------------------------------- #
# Distributions (values in SI units)
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, slots=True, kw_only=True)
class Fixed:
    """A parameter held at one value (SI units, or a category name)."""

    value: float | int | str

    def support(self) -> tuple[Any, Any]:
        """Smallest and largest value that can be drawn."""
        return self.value, self.value

    def to_toml(self, scale: float) -> Any:
        """Return the TOML form, in the plan file's unit (SI value / ``scale``)."""
        return _to_file(self.value, scale)


@dataclass(frozen=True, slots=True, kw_only=True)
class Uniform:
    """Uniform on [low, high) (SI units)."""

    low: float
    high: float

    def support(self) -> tuple[float, float]:
        """Smallest and largest value that can be drawn."""
        return self.low, self.high

    def quantile(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Inverse CDF at ``u`` in [0, 1)."""
        return self.low + u * (self.high - self.low)

    def to_toml(self, scale: float) -> dict[str, list[float]]:
        """Return the TOML form, in the plan file's unit."""
        return {"uniform": [_to_file(self.low, scale), _to_file(self.high, scale)]}


@dataclass(frozen=True, slots=True, kw_only=True)
class LogUniform:
    """Log-uniform on [low, high), 0 < low < high (SI units)."""

    low: float
    high: float

    def support(self) -> tuple[float, float]:
        """Smallest and largest value that can be drawn."""
        return self.low, self.high

    def quantile(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Inverse CDF at ``u`` in [0, 1)."""
        return self.low * (self.high / self.low) ** u

    def to_toml(self, scale: float) -> dict[str, list[float]]:
        """Return the TOML form, in the plan file's unit."""
        return {"log_uniform": [_to_file(self.low, scale), _to_file(self.high, scale)]}


@dataclass(frozen=True, slots=True, kw_only=True)
class Choice:
    """One of ``values`` (SI numbers or category names), optionally weighted."""

    values: tuple[Any, ...]
    weights: tuple[float, ...] | None = None

    def support(self) -> tuple[Any, Any]:
        """Smallest and largest value that can be drawn (numbers only)."""
        if all(isinstance(v, int | float) for v in self.values):
            return min(self.values), max(self.values)
        return self.values[0], self.values[-1]

    def index(self, u: NDArray[np.float64]) -> NDArray[np.intp]:
        """Index into ``values`` for ``u`` in [0, 1) (inverse CDF)."""
        w = (
            np.ones(len(self.values))
            if self.weights is None
            else np.asarray(self.weights)
        )
        cdf = np.cumsum(w) / np.sum(w)
        return np.minimum(np.searchsorted(cdf, u, side="right"), len(self.values) - 1)

    def to_toml(self, scale: float) -> dict[str, list[Any]]:
        """Return the TOML form, in the plan file's unit."""
        out: dict[str, list[Any]] = {
            "choice": [_to_file(v, scale) for v in self.values]
        }
        if self.weights is not None:
            out["weights"] = list(self.weights)
        return out


Distribution = Fixed | Uniform | LogUniform | Choice


def _unscale(value: Any, scale: float) -> Any:
    """SI value in the plan file's unit, rounded to 12 digits, for messages only."""
    if isinstance(value, str | int) or scale == 1.0:
        return value
    return float(f"{value / scale:.12g}")


_SI = "si"
"""Key of the exact form ``{si = value}`` of a number (SI units) in a plan file."""


def _to_file(value: Any, scale: float) -> Any:
    """SI value to the plan file's unit, exactly: ``_from_file`` gives it back.

    The shortest number ``y`` near ``value / scale`` with ``y * scale ==
    value`` (bit for bit); a few percent of floats have no such ``y`` (the
    product skips them), and those are written as ``{si = value}``.
    """
    if isinstance(value, str | int) or scale == 1.0 or not math.isfinite(value):
        return value
    y0 = value / scale
    candidates, up, down = [y0], y0, y0
    for _ in range(8):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        candidates += [up, down]
    exact = [y for y in candidates if y * scale == value]
    if not exact:
        return {_SI: value}
    return min(exact, key=lambda y: (len(repr(y)), abs(y - y0)))


def _is_si(value: Any) -> bool:
    return (
        isinstance(value, Mapping) and list(value) == [_SI] and _is_number(value[_SI])
    )


def _is_quantity(value: Any) -> bool:
    """Whether ``value`` is a number in the file's unit or the form ``{si = value}``."""
    return _is_number(value) or _is_si(value)


def _from_file(value: Any, scale: float) -> float:
    """Convert a plan-file number (or ``{si = value}``) to SI units."""
    if _is_si(value):
        return float(value[_SI])
    return float(value) * scale


# --------------------------------------------------------------------------- #
# The drawn parameters
# --------------------------------------------------------------------------- #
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


_MM, _UM, _DEG = 1e-3, 1e-6, math.pi / 180.0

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
                key="spall.width_mm",
                unit="m",
                scale=_MM,
                default=4e-3,
                low=1e-6,
                high=0.1,
                doc="spall chord across the profile w_s (Eq. 4)",
            ),
            Parameter(
                field="spall_length",
                key="spall.length_mm",
                unit="m",
                scale=_MM,
                default=16e-3,
                low=1e-6,
                high=0.1,
                doc="spall extent along the face width l_s (Eq. 5)",
            ),
            Parameter(
                field="spall_depth",
                key="spall.depth_mm",
                unit="m",
                scale=_MM,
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
                key="spall.angle_deg",
                unit="rad",
                scale=_DEG,
                default=math.radians(18.0),
                low=0.0,
                high=math.radians(89.0),
                doc="slope of the spall chord theta_s (Eq. 6)",
            ),
            Parameter(
                field="spall_x_start",
                key="spall.x_start_mm",
                unit="m",
                scale=_MM,
                default=66e-3,
                low=1e-3,
                high=2.0,
                doc="centre-line coordinate x where the chord starts (not a "
                "radius, docs/conventions.md)",
            ),
            Parameter(
                field="spall_tooth",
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
                key="surface.roughness_um",
                unit="m",
                scale=_UM,
                default=0.8e-6,
                low=0.0,
                high=50e-6,
                doc="arithmetic mean roughness R_a of each flank (Eq. 28)",
            ),
            Parameter(
                field="fractal_dimension",
                key="surface.fractal_dimension",
                unit="-",
                default=1.1,
                low=1.0001,
                high=1.9999,
                doc="Weierstrass-Mandelbrot fractal dimension D, 1 < D < 2",
            ),
            Parameter(
                field="backlash",
                key="mesh.backlash_um",
                unit="m",
                scale=_UM,
                default=20e-6,
                low=0.0,
                high=1e-3,
                doc="nominal half backlash b_0 along the line of action",
            ),
            Parameter(
                field="te_amplitude",
                key="mesh.te_amplitude_um",
                unit="m",
                scale=_UM,
                default=10e-6,
                low=0.0,
                high=1e-3,
                doc="amplitude of the mesh-periodic transmission error e_a",
            ),
            Parameter(
                field="support_stiffness_factor",
                key="support.stiffness_factor",
                unit="-",
                default=1.0,
                low=1e-3,
                high=1e3,
                doc="factor on the simulator's support stiffness",
            ),
            Parameter(
                field="support_damping_factor",
                key="support.damping_factor",
                unit="-",
                default=1.0,
                low=0.0,
                high=1e3,
                doc="factor on the simulator's support damping",
            ),
            Parameter(
                field="eccentricity_pinion",
                key="manufacturing.eccentricity_pinion_um",
                unit="m",
                scale=_UM,
                default=0.0,
                low=0.0,
                high=1e-3,
                doc="pinion eccentricity / runout (once-per-rev transmission error)",
            ),
            Parameter(
                field="eccentricity_gear",
                key="manufacturing.eccentricity_gear_um",
                unit="m",
                scale=_UM,
                default=0.0,
                low=0.0,
                high=1e-3,
                doc="gear eccentricity / runout",
            ),
            Parameter(
                field="pitch_error",
                key="manufacturing.pitch_error_um",
                unit="m",
                scale=_UM,
                default=0.0,
                low=0.0,
                high=1e-3,
                doc="RMS of the per-tooth pitch-error steps of both members (their "
                "cumulative deviations: a closed random walk drawn from pair_seed)",
            ),
            Parameter(
                field="snr_db",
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
                key="sensor.resonance_hz",
                unit="Hz",
                default=3_000.0,
                low=1.0,
                high=1e6,
                doc="natural frequency of the housing/mount transfer path",
            ),
            Parameter(
                field="resonance_damping",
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

_SPALL_FIELDS = ("spall_width", "spall_length", "spall_depth", "spall_depth_ratio")
_BY_KEY = {p.key: p for p in PARAMETERS.values()}
_TOP_KEYS = (
    "format",
    "n_runs",
    "seed",
    "duration_s",
    "fs_hz",
    "block_size",
    "design",
    "healthy_fraction",
    "pair",
)
_EXTRA_SECTION_KEYS = {"sensor": ("unit",)}
_TABLES = ("cells", "spall_levels", "progressions", "severity")
SENSOR_UNITS = UNITS  # defined once, in synth.sensor


def _err(msg: str) -> ValueError:
    return ValueError(f"plan: {msg}")


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return repr(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _suggest(key: str, known: Sequence[str]) -> str:
    close = difflib.get_close_matches(key, list(known), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _spall_refusal(pair: GearPair, spall: Spall | Mapping[str, Any]) -> str | None:
    """Why the physics refuses a spall on ``pair`` (None if it accepts it).

    ``spall`` is a :class:`~synth.params.Spall` or its keyword arguments.
    """
    from synth.stiffness import check_spall_fits

    try:
        if not isinstance(spall, Spall):
            spall = Spall(**spall)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            check_spall_fits(pair, spall)
    except ValueError as exc:
        return str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return None


# --------------------------------------------------------------------------- #
# Plan pieces
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, slots=True, kw_only=True)
class SpallSize:
    """One spall size: width, length along the face, depth (SI units) [m]."""

    width: float
    length: float
    depth: float

    def __post_init__(self) -> None:
        for name in ("width", "length", "depth"):
            v = getattr(self, name)
            if not (_is_number(v) and math.isfinite(v) and v > 0):
                raise _err(f"spall size {name} must be a number > 0, got {v!r}")
        if self.depth > 0.5 * self.width * (1 + 1e-12):
            raise _err(
                f"spall size {self.width / _MM:.6g} x {self.length / _MM:.6g} x "
                f"{self.depth / _MM:.6g} mm cannot be described: depth exceeds half "
                f"the width (h_s <= w_s/2)"
            )

    @property
    def removed_volume(self) -> float:
        """Size measure, :attr:`synth.params.Spall.removed_volume` [m^3]."""
        return Spall(
            width=self.width,
            length=self.length,
            depth=self.depth,
            angle=0.0,
            x_start=1.0,
        ).removed_volume


@dataclass(frozen=True, slots=True, kw_only=True)
class Progressions:
    """Gear pairs recorded repeatedly while their spall grows in steps.

    Every progression is one drawn pair and operating condition (all
    parameters drawn once, the spall position too); only the spall size and
    the noise realisation change between its records. The size grows
    linearly in width, length and depth from ``start`` to ``end`` over
    ``steps`` records (plus a healthy record first if ``include_healthy``).

    Parameters
    ----------
    count : int
        Number of progressions [-].
    steps : int
        Spalled records per progression, >= 2 [-].
    start, end : SpallSize
        Smallest and largest spall; ``end`` >= ``start`` in every dimension.
    include_healthy : bool, default True
        Record the pair once more before the spall appears (step 0).
    """

    count: int
    steps: int
    start: SpallSize
    end: SpallSize
    include_healthy: bool = True

    def __post_init__(self) -> None:
        for name, least in (("count", 1), ("steps", 2)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < least:
                raise _err(
                    f"progressions.{name} must be an integer >= {least}, got {v!r}"
                )
        if not isinstance(self.include_healthy, bool):
            raise _err(
                f"progressions.include_healthy must be true or false, got "
                f"{self.include_healthy!r}"
            )
        for name in ("width", "length", "depth"):
            if getattr(self.end, name) < getattr(self.start, name):
                raise _err(
                    f"progressions: end {name} is smaller than start {name}: a "
                    f"progression's spall grows"
                )

    @property
    def records(self) -> int:
        """Records per progression [-]."""
        return self.steps + int(self.include_healthy)

    def size(self, step: int) -> SpallSize | None:
        """Spall size at record ``step`` (None for the healthy record)."""
        k = step - int(self.include_healthy)
        if k < 0:
            return None
        f = k / (self.steps - 1)
        s, e = self.start, self.end
        return SpallSize(
            width=s.width + f * (e.width - s.width),
            length=s.length + f * (e.length - s.length),
            depth=s.depth + f * (e.depth - s.depth),
        )


def active_flank(pair: GearPair) -> tuple[float, float]:
    r"""Range of the pinion's active flank in the centre-line coordinate x [m].

    Parameters
    ----------
    pair : GearPair
        The gear pair; the spall sits on the pinion.

    Returns
    -------
    x_low, x_high : float
        x of the start of active profile (contact with the gear tip, roll
        distance ``pair.contact_start``) and of the pinion tip
        (``pair.contact_end``) [m].

    Notes
    -----
    On the involute (Eq. 1 in Cheng et al. 2022) a point of roll length
    :math:`s` has load angle :math:`\alpha_1 = s/r_b - \theta_b` and
    :math:`x = r_b[(s/r_b)\sin\alpha_1 + \cos\alpha_1]`.

    Examples
    --------
    >>> lo, hi = active_flank(GearPair.paper())
    >>> round(lo * 1e3, 2), round(hi * 1e3, 2)
    (63.94, 74.09)
    """
    p = pair.pinion
    rb, tb = p.base_radius, p.half_base_angle

    def x_of(s: float) -> float:
        a1 = s / rb - tb
        return rb * ((s / rb) * math.sin(a1) + math.cos(a1))

    return x_of(pair.contact_start), x_of(pair.contact_end)


# --------------------------------------------------------------------------- #
# The plan
# --------------------------------------------------------------------------- #
_DEFAULT_BINS = (4e-9, 9e-9)
_DEFAULT_NAMES = ("incipient", "moderate", "severe")


@dataclass(frozen=True, slots=True, kw_only=True)
class Plan:
    r"""What varies between the runs of a dataset, and how (SI units).

    Parameters
    ----------
    n_runs : int, default 32
        Independently drawn runs [-] (progressions add their own records).
    duration : float, default 1.0
        Length of every stored signal [s].
    fs : float, default 10000.0
        Sampling rate of the stored signals [Hz]; ``duration * fs`` must be
        an integer number of samples.
    block_size : int, default 8
        Runs per block: one Zarr chunk, one unit of work and of writing.
    design : {"random", "lhs", "sobol"}, default "lhs"
        How the drawn parameters fill their ranges: independent draws per
        run, a Latin hypercube, or a scrambled Sobol' sequence
        (:mod:`scipy.stats.qmc`).
    healthy_fraction : float, default 0.25
        Fraction of the independent runs without a spall [-]. It is one
        dimension of the design, so LHS/Sobol hit it within a run.
    parameters : mapping of str to distribution, default {}
        Distribution of each drawn parameter by :class:`RunSpec` field
        (:data:`PARAMETERS`); parameters not given are held at their
        default. Give ``spall_depth`` or ``spall_depth_ratio``, not both.
    speed_cells : tuple of float, default ()
        Speed levels [rpm] of a speed x load grid. With cells, the speed
        (and/or load) of a run is one cell of the grid, drawn as one design
        dimension, and ``speed_rpm`` (``load_torque``) must not be drawn.
    load_cells : tuple of float, default ()
        Load torque levels [N m] of the grid.
    spall_levels : tuple of SpallSize, default ()
        Discrete spall sizes; spalled runs take one of them (a design
        dimension) instead of drawing width, length and depth.
    progressions : Progressions or None, default None
        Growing-spall records, appended after the independent runs.
    severity_bins : tuple of float, default (4e-9, 9e-9)
        Increasing edges of the spalled severity classes in removed volume
        [m^3] (4 and 9 mm^3); see :func:`severity_class`.
    severity_names : tuple of str, default ("incipient", "moderate", "severe")
        Names of the spalled classes, one more than the edges.
    sensor_unit : {"m/s^2", "g"}, default "m/s^2"
        Unit of the stored accelerometer channels.
    pair : {"paper"}, default "paper"
        The gear pair: Table 2 of Cheng et al. (2022).
    seed : int or None, default None
        Master seed of the plan (``--seed`` overrides it; None means 0).

    Notes
    -----
    Severity classes: 0 is healthy; a spalled run of removed volume V is in
    class k (1-based) when ``severity_bins[k-2] <= V < severity_bins[k-1]``.
    The volume is the ellipsoid cap of the paper's spall
    (:attr:`synth.params.Spall.removed_volume`); Table 1's spall
    (4 x 16 x 2 mm) removes 67 mm^3.

    Every spall the plan can draw is checked to fit: depth <= width/2 at
    the deepest depth and narrowest width, length <= face width, and the
    chord [x_start, x_start + w cos(theta)] inside the active flank
    (:func:`active_flank`) at the extreme values.
    """

    n_runs: int = 32
    duration: float = 1.0
    fs: float = 10_000.0
    block_size: int = 8
    design: str = "lhs"
    healthy_fraction: float = 0.25
    parameters: Mapping[str, Distribution] = field(default_factory=dict)
    speed_cells: tuple[float, ...] = ()
    load_cells: tuple[float, ...] = ()
    spall_levels: tuple[SpallSize, ...] = ()
    progressions: Progressions | None = None
    severity_bins: tuple[float, ...] = _DEFAULT_BINS
    severity_names: tuple[str, ...] = _DEFAULT_NAMES
    sensor_unit: str = "m/s^2"
    pair: str = "paper"
    seed: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "parameters", MappingProxyType(dict(self.parameters)))
        for name in (
            "speed_cells",
            "load_cells",
            "spall_levels",
            "severity_bins",
            "severity_names",
        ):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        self._check_scalars()
        for name, dist in self.parameters.items():
            if name not in PARAMETERS:
                raise _err(
                    f"unknown parameter {name!r}{_suggest(name, list(PARAMETERS))}"
                )
            _check_distribution(PARAMETERS[name], dist)
        self._check_cells()
        self._check_severity()
        self._check_sensor()
        self._check_spall_fit()

    def __reduce__(self) -> tuple[Any, ...]:
        kwargs = {f.name: getattr(self, f.name) for f in fields(self)}
        kwargs["parameters"] = dict(self.parameters)
        return (_plan_from_kwargs, (kwargs,))

    # -- validation ---------------------------------------------------------
    def _check_scalars(self) -> None:
        for name, least in (("n_runs", 0), ("block_size", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < least:
                raise _err(f"{name} must be an integer >= {least}, got {v!r}")
        for name, key in (("duration", "duration_s"), ("fs", "fs_hz")):
            v = getattr(self, name)
            if not (_is_number(v) and math.isfinite(v) and v > 0):
                raise _err(f"{key} must be a number > 0, got {v!r}")
        n = self.duration * self.fs
        if abs(n - round(n)) > 1e-6 * max(1.0, n):
            raise _err(f"duration_s x fs_hz = {n:.6g} is not a whole number of samples")
        if self.design not in DESIGNS:
            raise _err(
                f"design must be one of {', '.join(DESIGNS)}, got {self.design!r}"
            )
        hf = self.healthy_fraction
        if not (_is_number(hf) and 0.0 <= hf <= 1.0):
            raise _err(f"healthy_fraction must be a number in [0, 1], got {hf!r}")
        if self.pair != "paper":
            raise _err(
                f"pair must be 'paper' (Table 2 of Cheng et al. 2022), got "
                f"{self.pair!r}"
            )
        if self.sensor_unit not in SENSOR_UNITS:
            raise _err(
                f"sensor.unit must be one of {', '.join(SENSOR_UNITS)}, got "
                f"{self.sensor_unit!r}"
            )
        if self.seed is not None and (
            isinstance(self.seed, bool)
            or not isinstance(self.seed, int)
            or self.seed < 0
        ):
            raise _err(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.n_records == 0:
            raise _err("the plan has no runs (n_runs = 0 and no progressions)")

    def _check_cells(self) -> None:
        for name, param, key in (
            ("speed_cells", "speed_rpm", "cells.speed_rpm"),
            ("load_cells", "load_torque", "cells.load_torque_nm"),
        ):
            cells = getattr(self, name)
            if not cells:
                continue
            if param in self.parameters:
                raise _err(f"give {PARAMETERS[param].key} or {key}, not both")
            p = PARAMETERS[param]
            for v in cells:
                _check_value(p, v, where=key)
            if len(set(cells)) != len(cells):
                raise _err(f"{key} has repeated values")
        if self.spall_levels:
            for f in _SPALL_FIELDS:
                if f in self.parameters:
                    raise _err(f"give spall_levels or {PARAMETERS[f].key}, not both")
        if "spall_depth" in self.parameters and "spall_depth_ratio" in self.parameters:
            raise _err("give spall.depth_mm or spall.depth_ratio, not both")

    def _check_severity(self) -> None:
        bins = self.severity_bins
        if not all(_is_number(b) and math.isfinite(b) and b > 0 for b in bins):
            raise _err(f"severity.bins_mm3 must be numbers > 0, got {bins!r}")
        if any(b >= c for b, c in itertools.pairwise(bins)):
            raise _err("severity.bins_mm3 must increase")
        if len(self.severity_names) != len(bins) + 1:
            raise _err(
                f"severity.names needs {len(bins) + 1} names for {len(bins)} bin "
                f"edges, got {len(self.severity_names)}"
            )
        if not all(isinstance(n, str) and n for n in self.severity_names):
            raise _err("severity.names must be non-empty strings")

    def _check_sensor(self) -> None:
        # The sensor filters at the simulator's rate (the physics: many times
        # fs_hz; the toy simulator: 4 x) and needs the resonance below 0.45 x
        # that rate; below fs_hz it is always so, and a resonance above the
        # sampling rate leaves nothing in the record but a flat skirt.
        _, f_hi = self._support("resonance_frequency")
        if f_hi >= self.fs:
            raise _err(
                f"sensor.resonance_hz up to {_fmt(f_hi)} is not below fs_hz = "
                f"{_fmt(self.fs)} Hz: the transfer-path resonance must lie below "
                f"the sampling rate; lower it or raise fs_hz"
            )

    def _support(self, name: str) -> tuple[Any, Any]:
        dist = self.parameters.get(name)
        if dist is None:
            default = PARAMETERS[name].default
            return default, default
        return dist.support()

    def _check_spall_fit(self) -> None:
        if self.n_spallable == 0:
            return
        pair = self.gear_pair()
        x_lo, x_hi = active_flank(pair)
        x0_lo, x0_hi = self._support("spall_x_start")
        a_lo, _ = self._support("spall_angle")
        _, t_hi = self._support("spall_tooth")
        if t_hi >= pair.z_pinion:
            raise _err(
                f"spall.tooth {t_hi} does not exist: the pinion has "
                f"{pair.z_pinion} teeth (0..{pair.z_pinion - 1})"
            )
        # the widest and longest spall of each kind the plan can draw
        sizes = [(lv.width, lv.length, "spall level") for lv in self.spall_levels]
        if self.progressions is not None:
            end = self.progressions.end
            sizes.append((end.width, end.length, "progressions.end"))
        if not self.spall_levels and self.n_runs > 0 and self.healthy_fraction < 1.0:
            w_lo, w_hi = self._support("spall_width")
            _, l_hi = self._support("spall_length")
            if "spall_depth_ratio" not in self.parameters:
                _, h_hi = self._support("spall_depth")
                if h_hi > 0.5 * w_lo * (1 + 1e-12):
                    raise _err(
                        f"spall.depth_mm up to {h_hi / _MM:.6g} exceeds half of the "
                        f"narrowest spall.width_mm {w_lo / _MM:.6g}: such a spall "
                        f"cannot be described (depth <= width/2); lower the depth, or "
                        f"give spall.depth_ratio instead"
                    )
            sizes.append((w_hi, l_hi, "spall"))
        for w_hi, l_hi, what in sizes:
            if l_hi > pair.face_width * (1 + 1e-12):
                raise _err(
                    f"{what} length {l_hi / _MM:.6g} mm exceeds the face width "
                    f"{pair.face_width / _MM:.6g} mm"
                )
            x_end = x0_hi + w_hi * math.cos(a_lo)
            if x0_lo < x_lo - 1e-12 or x_end > x_hi + 1e-12:
                raise _err(
                    f"{what} cannot fit the active flank: x_start {x0_lo / _MM:.6g}.."
                    f"{x0_hi / _MM:.6g} mm with width up to {w_hi / _MM:.6g} mm "
                    f"reaches x = {x_end / _MM:.6g} mm, but the active flank spans "
                    f"x = {x_lo / _MM:.5g}..{x_hi / _MM:.5g} mm"
                )
        self._check_spall_corners(pair)

    def _corner_sizes(self) -> list[tuple[float, float, float, str]]:
        """(width, length, depth, what) of the extreme spall sizes of the plan."""
        out = [
            (lv.width, lv.length, lv.depth, "spall level") for lv in self.spall_levels
        ]
        if self.progressions is not None:
            for s, what in (
                (self.progressions.start, "progressions.start"),
                (self.progressions.end, "progressions.end"),
            ):
                out.append((s.width, s.length, s.depth, what))
        if not self.spall_levels and self.n_runs > 0 and self.healthy_fraction < 1.0:
            _, l_hi = self._support("spall_length")  # longer only leaves less face
            for w in sorted(set(self._support("spall_width"))):
                if "spall_depth_ratio" in self.parameters:
                    depths = [r * 0.5 * w for r in self._support("spall_depth_ratio")]
                else:
                    depths = [min(h, 0.5 * w) for h in self._support("spall_depth")]
                out += [(w, l_hi, h, "spall") for h in sorted(set(depths))]
        return out

    def _check_spall_corners(self, pair: GearPair) -> None:
        """Refuse the plan unless the physics accepts its extreme spalls.

        :func:`synth.stiffness.check_spall_fits` (root fillet, the whole face
        width opened, ...) on every corner of the size x position ranges;
        draws inside the ranges are checked again one by one in
        :func:`draw_runs`.
        """
        xs = sorted(set(self._support("spall_x_start")))
        angles = sorted(set(self._support("spall_angle")))
        tooth = int(self._support("spall_tooth")[1])
        for w, length, h, what in self._corner_sizes():
            for x0, a in itertools.product(xs, angles):
                reason = _spall_refusal(
                    pair,
                    dict(
                        width=w,
                        length=length,
                        depth=h,
                        angle=a,
                        x_start=x0,
                        tooth=tooth,
                    ),
                )
                if reason is not None:
                    raise _err(
                        f"{what} {w / _MM:.6g} x {length / _MM:.6g} x {h / _MM:.6g} "
                        f"mm at spall.x_start_mm {x0 / _MM:.6g}, spall.angle_deg "
                        f"{math.degrees(a):.6g} (an extreme of the plan's ranges) "
                        f"cannot be simulated: {reason}; narrow the spall ranges"
                    )

    # -- derived ------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Samples per signal [-]."""
        return round(self.duration * self.fs)

    @property
    def n_records(self) -> int:
        """All runs: independent ones plus progression records [-]."""
        p = self.progressions
        return self.n_runs + (0 if p is None else p.count * p.records)

    @property
    def n_spallable(self) -> int:
        """Runs that can carry a spall (0 when every run is healthy)."""
        n = 0 if self.healthy_fraction >= 1.0 else self.n_runs
        return n + (0 if self.progressions is None else self.progressions.count)

    def gear_pair(self) -> GearPair:
        """Return the plan's :class:`~synth.params.GearPair`."""
        return GearPair.paper()

    def severity(self, volume: float) -> int:
        """Severity class of a removed volume [m^3] (0 for NaN: healthy)."""
        return severity_class(volume, self.severity_bins)

    # -- TOML ---------------------------------------------------------------
    @classmethod
    def from_toml(cls, path: str | PathLike[str]) -> Plan:
        """Read a plan file (TOML, the units in its keys).

        Parameters
        ----------
        path : path-like
            The ``.toml`` file.

        Returns
        -------
        Plan

        Raises
        ------
        ValueError
            One line naming the bad key or value (TOML syntax errors too).
        OSError
            If the file cannot be read.
        """
        with open(path, "rb") as f:
            try:
                data = tomllib.load(f)
            except tomllib.TOMLDecodeError as exc:
                raise _err(f"{path}: {exc}") from None
        return cls.from_dict(data)

    @classmethod
    def default(cls) -> Plan:
        """Read the bundled default plan, ``synth/plans/default.toml``."""
        text = (
            resources.files("synth").joinpath("plans/default.toml").read_text("utf-8")
        )
        return cls.from_dict(tomllib.loads(text))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Plan:
        """Build a plan from its TOML form (a dict as :mod:`tomllib` returns it)."""
        if not isinstance(data, Mapping):
            raise _err(f"expected a table, got {type(data).__name__}")
        sections = {p.key.split(".")[0] for p in PARAMETERS.values()}
        known = (*_TOP_KEYS, *sorted(sections), *_TABLES)
        kwargs: dict[str, Any] = {}
        parameters: dict[str, Distribution] = {}
        for key, value in data.items():
            if key not in known:
                raise _err(f"unknown key {key!r}{_suggest(key, known)}")
            if key in sections:
                if not isinstance(value, Mapping):
                    raise _err(f"[{key}] must be a table")
                for name, spec in value.items():
                    full = f"{key}.{name}"
                    if name in _EXTRA_SECTION_KEYS.get(key, ()):
                        kwargs["sensor_unit"] = spec
                        continue
                    if full not in _BY_KEY:
                        names = [k for k in _BY_KEY if k.startswith(key + ".")]
                        names += [
                            f"{key}.{e}" for e in _EXTRA_SECTION_KEYS.get(key, ())
                        ]
                        raise _err(f"unknown key {full!r}{_suggest(full, names)}")
                    p = _BY_KEY[full]
                    parameters[p.field] = _parse_distribution(p, spec)
            elif key in _TABLES:
                kwargs.update(_parse_table(key, value))
            elif key == "format":
                if value != FORMAT_VERSION:
                    raise _err(
                        f"format {value!r} is not supported (this reads format "
                        f"{FORMAT_VERSION})"
                    )
            else:
                name = {"duration_s": "duration", "fs_hz": "fs"}.get(key, key)
                kwargs[name] = value
        if isinstance(kwargs.get("fs"), int):
            kwargs["fs"] = float(kwargs["fs"])
        if isinstance(kwargs.get("duration"), int):
            kwargs["duration"] = float(kwargs["duration"])
        return cls(parameters=parameters, **kwargs)

    def to_dict(self) -> dict[str, Any]:
        """Return the TOML form of the plan (round-trips through :meth:`from_dict`)."""
        out: dict[str, Any] = {
            "format": FORMAT_VERSION,
            "n_runs": self.n_runs,
            "duration_s": self.duration,
            "fs_hz": self.fs,
            "block_size": self.block_size,
            "design": self.design,
            "healthy_fraction": self.healthy_fraction,
            "pair": self.pair,
        }
        if self.seed is not None:
            out["seed"] = self.seed
        for name, dist in self.parameters.items():
            p = PARAMETERS[name]
            section, key = p.key.split(".")
            out.setdefault(section, {})[key] = dist.to_toml(p.scale)
        if self.sensor_unit != "m/s^2":
            out.setdefault("sensor", {})["unit"] = self.sensor_unit
        cells: dict[str, list[float]] = {}
        if self.speed_cells:
            cells["speed_rpm"] = list(self.speed_cells)
        if self.load_cells:
            cells["load_torque_nm"] = list(self.load_cells)
        if cells:
            out["cells"] = cells
        if self.spall_levels:
            out["spall_levels"] = [_size_to_toml(s) for s in self.spall_levels]
        if self.progressions is not None:
            pr = self.progressions
            out["progressions"] = {
                "count": pr.count,
                "steps": pr.steps,
                "include_healthy": pr.include_healthy,
                "start": _size_to_toml(pr.start),
                "end": _size_to_toml(pr.end),
            }
        out["severity"] = {
            "bins_mm3": [_to_file(b, _MM**3) for b in self.severity_bins],
            "names": list(self.severity_names),
        }
        return out


def _plan_from_kwargs(kwargs: dict[str, Any]) -> Plan:
    """Rebuild a pickled :class:`Plan`."""
    return Plan(**kwargs)


def _size_to_toml(s: SpallSize) -> dict[str, float]:
    return {
        "width_mm": _to_file(s.width, _MM),
        "length_mm": _to_file(s.length, _MM),
        "depth_mm": _to_file(s.depth, _MM),
    }


def _parse_size(value: Any, where: str) -> SpallSize:
    if not isinstance(value, Mapping):
        raise _err(f"{where} must be a table {{width_mm, length_mm, depth_mm}}")
    keys = ("width_mm", "length_mm", "depth_mm")
    for k in value:
        if k not in keys:
            raise _err(f"unknown key {where}.{k}{_suggest(k, keys)}")
    for k in keys:
        if k not in value:
            raise _err(f"{where} needs {k}")
        if not _is_quantity(value[k]):
            raise _err(f"{where}.{k} must be a number, got {value[k]!r}")
    return SpallSize(
        width=_from_file(value["width_mm"], _MM),
        length=_from_file(value["length_mm"], _MM),
        depth=_from_file(value["depth_mm"], _MM),
    )


def _parse_table(key: str, value: Any) -> dict[str, Any]:
    if key == "spall_levels":
        if not isinstance(value, list) or not value:
            raise _err(
                "spall_levels must be a non-empty array of tables "
                "([[spall_levels]] width_mm = ..., length_mm = ..., depth_mm = ...)"
            )
        return {
            "spall_levels": tuple(
                _parse_size(v, f"spall_levels[{i}]") for i, v in enumerate(value)
            )
        }
    if not isinstance(value, Mapping):
        raise _err(f"[{key}] must be a table")
    if key == "cells":
        out: dict[str, Any] = {}
        for k, v in value.items():
            target = {"speed_rpm": "speed_cells", "load_torque_nm": "load_cells"}.get(k)
            if target is None:
                raise _err(
                    f"unknown key cells.{k}"
                    f"{_suggest(k, ['speed_rpm', 'load_torque_nm'])}"
                )
            if not isinstance(v, list) or not v or not all(_is_number(x) for x in v):
                raise _err(f"cells.{k} must be a non-empty array of numbers, got {v!r}")
            out[target] = tuple(float(x) for x in v)
        return out
    if key == "progressions":
        keys = ("count", "steps", "start", "end", "include_healthy")
        for k in value:
            if k not in keys:
                raise _err(f"unknown key progressions.{k}{_suggest(k, keys)}")
        for k in ("count", "steps", "start", "end"):
            if k not in value:
                raise _err(f"progressions needs {k}")
        return {
            "progressions": Progressions(
                count=value["count"],
                steps=value["steps"],
                start=_parse_size(value["start"], "progressions.start"),
                end=_parse_size(value["end"], "progressions.end"),
                include_healthy=value.get("include_healthy", True),
            )
        }
    # severity
    keys = ("bins_mm3", "names")
    for k in value:
        if k not in keys:
            raise _err(f"unknown key severity.{k}{_suggest(k, keys)}")
    out = {}
    if "bins_mm3" in value:
        bins = value["bins_mm3"]
        if not isinstance(bins, list) or not all(_is_quantity(b) for b in bins):
            raise _err(f"severity.bins_mm3 must be an array of numbers, got {bins!r}")
        out["severity_bins"] = tuple(_from_file(b, _MM**3) for b in bins)
    if "names" in value:
        if not isinstance(value["names"], list):
            raise _err("severity.names must be an array of strings")
        out["severity_names"] = tuple(value["names"])
    elif "bins_mm3" in value and len(value["bins_mm3"]) != 2:
        out["severity_names"] = tuple(
            f"class_{k + 1}" for k in range(len(value["bins_mm3"]) + 1)
        )
    return out


_DIST_KEYS = ("fixed", "uniform", "log_uniform", "choice")


def _parse_distribution(p: Parameter, spec: Any) -> Distribution:
    """Distribution from its TOML form, converted to SI."""
    shape = "{uniform = [low, high]}" if p.choices is None else f"one of {p.choices}"
    if isinstance(spec, str):
        if p.choices is not None:
            return Fixed(value=spec)
        raise _err(
            f"{p.key} must be a number or a distribution table like {shape}, "
            f"got the text {spec!r}"
        )
    if _is_quantity(spec):
        return Fixed(value=_scale(p, spec))
    if isinstance(spec, list):
        raise _err(f"{p.key}: write a list of values as {{choice = {spec!r}}}")
    if not isinstance(spec, Mapping):
        raise _err(f"{p.key} must be a number or a distribution table, got {spec!r}")
    kinds = [k for k in spec if k in _DIST_KEYS]
    extra = [k for k in spec if k not in (*_DIST_KEYS, "weights")]
    if extra:
        raise _err(
            f"unknown key {p.key + '.' + extra[0]!r}{_suggest(extra[0], _DIST_KEYS)} "
            f"(a distribution is one of {', '.join(_DIST_KEYS)})"
        )
    if len(kinds) != 1:
        raise _err(
            f"{p.key} needs exactly one of {', '.join(_DIST_KEYS)}, got {spec!r}"
        )
    kind = kinds[0]
    arg = spec[kind]
    if "weights" in spec and kind != "choice":
        raise _err(f"{p.key}: weights only go with choice")
    if kind == "fixed":
        return _parse_distribution(p, arg)
    if kind == "choice":
        if not isinstance(arg, list) or not arg:
            raise _err(f"{p.key}.choice must be a non-empty array, got {arg!r}")
        if p.choices is None and not all(_is_quantity(v) for v in arg):
            bad = next(v for v in arg if not _is_quantity(v))
            raise _err(f"{p.key}.choice must hold numbers, got {bad!r}")
        values = tuple(v if isinstance(v, str) else _scale(p, v) for v in arg)
        weights = spec.get("weights")
        if weights is not None:
            if not isinstance(weights, list) or not all(_is_number(w) for w in weights):
                raise _err(f"{p.key}.weights must be an array of numbers")
            weights = tuple(float(w) for w in weights)
        return Choice(values=values, weights=weights)
    if (
        not isinstance(arg, list)
        or len(arg) != 2
        or not all(_is_quantity(v) for v in arg)
    ):
        raise _err(f"{p.key}.{kind} must be [low, high] (two numbers), got {arg!r}")
    lo, hi = (_scale(p, v) for v in arg)
    return (
        Uniform(low=lo, high=hi) if kind == "uniform" else LogUniform(low=lo, high=hi)
    )


def _scale(p: Parameter, v: Any) -> float | int:
    if p.integer and not _is_si(v):
        return v
    return _from_file(v, p.scale)


def _check_value(p: Parameter, v: Any, *, where: str | None = None) -> None:
    where = where or p.key
    if p.choices is not None:
        if v not in p.choices:
            raise _err(f"{where} must be one of {', '.join(p.choices)}, got {v!r}")
        return
    if isinstance(v, str):
        raise _err(f"{where} must be a number, got the text {v!r}")
    if not _is_number(v) or math.isnan(v):
        raise _err(f"{where} must be a number, got {v!r}")
    if p.integer and (not isinstance(v, int)):
        raise _err(f"{where} must be an integer, got {v!r}")
    shown = _fmt(_unscale(v, p.scale))
    if p.low is not None and v < p.low:
        raise _err(
            f"{where} = {shown} is below its smallest admissible value "
            f"{_fmt(_unscale(p.low, p.scale))}"
        )
    if p.high is not None and v > p.high:
        raise _err(
            f"{where} = {shown} is above its largest admissible value "
            f"{_fmt(_unscale(p.high, p.scale))}"
        )


def _check_distribution(p: Parameter, dist: Any) -> None:
    if isinstance(dist, Fixed):
        _check_value(p, dist.value)
    elif isinstance(dist, Uniform | LogUniform):
        if p.choices is not None or p.integer:
            raise _err(f"{p.key} takes fixed or choice, not a range")
        _check_value(p, dist.low)
        _check_value(p, dist.high)
        if not dist.low < dist.high:
            raise _err(
                f"{p.key}: empty range [{_fmt(_unscale(dist.low, p.scale))}, "
                f"{_fmt(_unscale(dist.high, p.scale))}] (low must be < high; use "
                f"a number to hold it fixed)"
            )
        if not math.isfinite(dist.high):
            raise _err(f"{p.key}: a range needs finite bounds")
        if isinstance(dist, LogUniform) and dist.low <= 0:
            raise _err(
                f"{p.key}: log_uniform needs low > 0, got "
                f"{_fmt(_unscale(dist.low, p.scale))}"
            )
    elif isinstance(dist, Choice):
        if not dist.values:
            raise _err(f"{p.key}: choice needs at least one value")
        for v in dist.values:
            _check_value(p, v)
        if dist.weights is not None and (
            len(dist.weights) != len(dist.values)
            or any(not (_is_number(w) and w >= 0) for w in dist.weights)
            or sum(dist.weights) <= 0
        ):
            raise _err(f"{p.key}: weights must be one number >= 0 per value, not all 0")
    else:
        raise _err(
            f"{p.key}: expected Fixed, Uniform, LogUniform or Choice, got "
            f"{type(dist).__name__}"
        )


def severity_class(volume: float, bins: Sequence[float]) -> int:
    """Severity class of a spall from its removed volume.

    Parameters
    ----------
    volume : float
        Removed volume [m^3]; NaN (no spall) gives class 0.
    bins : sequence of float
        Increasing class edges [m^3].

    Returns
    -------
    int
        0 healthy; ``k`` >= 1 for the ``k``-th spalled class.

    Examples
    --------
    >>> severity_class(67e-9, (5e-9, 30e-9)), severity_class(float("nan"), (5e-9,))
    (3, 0)
    """
    if math.isnan(volume):
        return 0
    return 1 + int(np.searchsorted(np.asarray(bins), volume, side="right"))


# --------------------------------------------------------------------------- #
# Runs
# --------------------------------------------------------------------------- #
_NAN = math.nan


@dataclass(frozen=True, slots=True, kw_only=True)
class RunSpec:
    r"""Everything drawn for one simulation run (SI units); ``asdict`` is its label row.

    Parameters
    ----------
    run_id : int
        Index of the run in the dataset (its row in ``signals``) [-].
    seed : int
        Seed of the run's own randomness (sensor noise, anything stochastic
        in the simulation): ``numpy.random.default_rng(seed)`` [-].
    pair_seed : int
        Seed of the gear pair's manufacturing-error realisation (pitch
        error pattern, eccentricity phases); shared by the records of a
        progression [-].
    duration, fs : float
        Stored signal length [s] and sampling rate [Hz].
    spalled : bool
        Whether the pinion carries a spall.
    spall_width, spall_length, spall_depth, spall_x_start : float
        The spall (:class:`synth.params.Spall`) [m]; NaN when healthy.
    spall_angle : float
        Chord slope theta_s [rad]; NaN when healthy.
    spall_tooth : int
        Spalled pinion tooth; -1 when healthy.
    speed_rpm : float
        Mean pinion speed [rpm].
    speed_profile : str
        One of :data:`SPEED_PROFILES`.
    speed_variation : float
        Relative speed change of the profile [-].
    speed_fluctuation_frequency : float
        Frequency of the ``fluctuation`` profile [Hz].
    load_torque : float
        Load torque on the gear [N m].
    roughness, fractal_dimension : float
        Flank roughness R_a [m] and W-M fractal dimension D [-].
    backlash : float
        Nominal half backlash [m].
    te_amplitude : float
        Mesh-periodic transmission-error amplitude [m].
    support_stiffness_factor, support_damping_factor : float
        Factors on the simulator's support stiffness and damping [-].
    eccentricity_pinion, eccentricity_gear : float
        Eccentricity / runout of each member [m].
    pitch_error : float
        RMS of the per-tooth pitch-error steps of both members [m].
    snr_db : float
        Accelerometer signal-to-noise ratio [dB] (inf: no noise).
    resonance_frequency, resonance_damping : float
        Transfer-path resonance [Hz] and damping ratio [-].
    pair : str, default "paper"
        The gear pair (:attr:`Plan.pair`).
    sensor_unit : str, default "m/s^2"
        Unit of the stored accelerations (:attr:`Plan.sensor_unit`).
    speed_cell, load_cell, spall_level : int
        Index into the plan's speed cells, load cells and spall levels; -1
        when the run is not on a cell / level.
    progression, progression_step : int
        Progression index and record within it; -1 for independent runs.
    """

    run_id: int
    seed: int
    pair_seed: int
    duration: float
    fs: float
    spalled: bool
    spall_width: float = _NAN
    spall_length: float = _NAN
    spall_depth: float = _NAN
    spall_angle: float = _NAN
    spall_x_start: float = _NAN
    spall_tooth: int = -1
    speed_rpm: float
    speed_profile: str
    speed_variation: float
    speed_fluctuation_frequency: float
    load_torque: float
    roughness: float
    fractal_dimension: float
    backlash: float
    te_amplitude: float
    support_stiffness_factor: float
    support_damping_factor: float
    eccentricity_pinion: float
    eccentricity_gear: float
    pitch_error: float
    snr_db: float
    resonance_frequency: float
    resonance_damping: float
    pair: str = "paper"
    sensor_unit: str = "m/s^2"
    speed_cell: int = -1
    load_cell: int = -1
    spall_level: int = -1
    progression: int = -1
    progression_step: int = -1

    def __post_init__(self) -> None:
        if self.duration <= 0 or self.fs <= 0:
            raise ValueError(f"run {self.run_id}: duration and fs must be > 0")
        if self.speed_profile not in SPEED_PROFILES:
            raise ValueError(
                f"run {self.run_id}: unknown speed_profile {self.speed_profile!r}"
            )
        if self.spalled:
            self.spall()  # validates the geometry (depth <= width/2, ...)

    @property
    def n_samples(self) -> int:
        """Samples of the stored signal [-]."""
        return round(self.duration * self.fs)

    def spall(self) -> Spall | None:
        """Return the run's :class:`synth.params.Spall` (None when healthy)."""
        if not self.spalled:
            return None
        return Spall(
            width=self.spall_width,
            length=self.spall_length,
            depth=self.spall_depth,
            angle=self.spall_angle,
            x_start=self.spall_x_start,
            tooth=self.spall_tooth,
        )

    @classmethod
    def from_row(cls, row: Mapping[str, Any]) -> RunSpec:
        """Rebuild a run from its label row (extra columns are ignored)."""
        kwargs: dict[str, Any] = {}
        for f in fields(cls):
            v = row[f.name]
            if isinstance(v, np.generic):
                v = v.item()
            kwargs[f.name] = v
        return cls(**kwargs)


def _run_seeds(ss: np.random.SeedSequence) -> tuple[int, int, np.random.Generator]:
    """Split one run's child sequence into its seeds and parameter generator."""
    words = ss.generate_state(3, np.uint64)
    return (
        int(words[0] >> np.uint64(1)),
        int(words[1] >> np.uint64(1)),
        (np.random.default_rng(int(words[2]))),
    )


def _dimensions(plan: Plan) -> list[tuple[str, Any]]:
    """Design dimensions in a fixed order: (what, distribution-or-count)."""
    dims: list[tuple[str, Any]] = []
    if 0.0 < plan.healthy_fraction < 1.0:
        dims.append(("healthy", None))
    if plan.speed_cells or plan.load_cells:
        dims.append(
            ("cell", max(1, len(plan.speed_cells)) * max(1, len(plan.load_cells)))
        )
    if plan.spall_levels:
        dims.append(("level", len(plan.spall_levels)))
    for name, dist in plan.parameters.items():
        if not isinstance(dist, Fixed) and not (
            plan.spall_levels and name in _SPALL_FIELDS
        ):
            dims.append((name, dist))
    # keep registry order for reproducibility whatever the mapping order
    order = {n: i for i, n in enumerate(PARAMETERS)}
    head = [d for d in dims if d[0] not in order]
    tail = sorted((d for d in dims if d[0] in order), key=lambda d: order[d[0]])
    return head + tail


def _design(
    plan: Plan, master: int, n: int, rngs: Sequence[np.random.Generator], d: int
) -> NDArray[np.float64]:
    """Points in [0, 1)^d for the ``n`` independent runs."""
    if d == 0 or n == 0:
        return np.zeros((n, d))
    if plan.design == "random":
        return np.stack([rng.random(d) for rng in rngs])
    from scipy.stats import qmc  # imported here: scipy.stats is slow to import

    design_rng = np.random.default_rng(
        np.random.SeedSequence(master, spawn_key=(_DESIGN_STREAM,))
    )
    if plan.design == "lhs":
        return qmc.LatinHypercube(d, rng=design_rng).random(n)
    with warnings.catch_warnings():  # balance needs 2^m points; any n is usable
        warnings.simplefilter("ignore", UserWarning)
        return qmc.Sobol(d, rng=design_rng).random(n)


def _value(dist: Distribution, u: float) -> Any:
    if isinstance(dist, Fixed):
        return dist.value
    if isinstance(dist, Choice):
        return dist.values[int(dist.index(np.asarray([u]))[0])]
    return float(dist.quantile(np.asarray(u)))


def _assign(
    plan: Plan,
    values: dict[str, Any],
    dims: list[tuple[str, Any]],
    u: NDArray[np.float64],
) -> dict[str, Any]:
    """Draw every parameter for one point ``u`` of the design."""
    out: dict[str, Any] = {name: p.default for name, p in PARAMETERS.items()}
    for name, dist in plan.parameters.items():
        if isinstance(dist, Fixed):
            out[name] = dist.value
    for (what, dist), ui in zip(dims, u, strict=True):
        if what == "healthy":
            out["spalled"] = bool(ui >= plan.healthy_fraction)
        elif what == "cell":
            k = min(int(ui * dist), dist - 1)
            n_load = max(1, len(plan.load_cells))
            si, li = divmod(k, n_load)
            if plan.speed_cells:
                out["speed_rpm"], out["speed_cell"] = plan.speed_cells[si], si
            if plan.load_cells:
                out["load_torque"], out["load_cell"] = plan.load_cells[li], li
        elif what == "level":
            out["spall_level"] = min(int(ui * dist), dist - 1)
        else:
            out[what] = _value(dist, float(ui))
    out.update(values)
    return out


_SPEC_OWN = (
    "run_id",
    "seed",
    "pair_seed",
    "duration",
    "fs",
    "spalled",
    "pair",
    "sensor_unit",
)


def _spec(
    plan: Plan,
    run_id: int,
    seed: int,
    pair_seed: int,
    v: dict[str, Any],
    size: SpallSize | None,
) -> RunSpec:
    spalled = bool(v.get("spalled", plan.healthy_fraction < 1.0))
    kw = {
        f.name: v[f.name]
        for f in fields(RunSpec)
        if f.name in v and f.name not in _SPEC_OWN and not f.name.startswith("spall_")
    }
    if kw["speed_profile"] == "constant":
        kw["speed_variation"] = 0.0  # the label says what was simulated
    kw.update(
        run_id=run_id,
        seed=seed,
        pair_seed=pair_seed,
        duration=plan.duration,
        fs=plan.fs,
        pair=plan.pair,
        sensor_unit=plan.sensor_unit,
    )
    if not spalled:
        return RunSpec(spalled=False, **kw)
    level = v.get("spall_level", -1) if v.get("progression", -1) < 0 else -1
    if size is None:
        if plan.spall_levels:
            size = plan.spall_levels[level]
        else:
            w = v["spall_width"]
            h = (
                v["spall_depth_ratio"] * 0.5 * w
                if "spall_depth_ratio" in plan.parameters
                else v["spall_depth"]
            )
            size = SpallSize(width=w, length=v["spall_length"], depth=min(h, 0.5 * w))
    return RunSpec(
        spalled=True,
        spall_width=size.width,
        spall_length=size.length,
        spall_depth=size.depth,
        spall_angle=v["spall_angle"],
        spall_x_start=v["spall_x_start"],
        spall_tooth=int(v["spall_tooth"]),
        spall_level=level,
        **kw,
    )


def draw_runs(plan: Plan, seed: int | None = None) -> list[RunSpec]:
    """Draw every run of a plan.

    Parameters
    ----------
    plan : Plan
        What varies and how.
    seed : int, optional
        Master seed (default ``plan.seed``, or 0 if the plan has none).

    Returns
    -------
    list of RunSpec
        ``plan.n_runs`` independent runs, then the progression records
        (progression-major, step-minor); ``run_id`` is the list index.

    Notes
    -----
    Seeds: ``SeedSequence(seed).spawn(n)[i]`` belongs to run ``i``
    (see the module docstring).

    Examples
    --------
    >>> runs = draw_runs(Plan(n_runs=4, healthy_fraction=0.5), seed=1)
    >>> [r.run_id for r in runs], sum(r.spalled for r in runs)
    ([0, 1, 2, 3], 2)
    """
    master = plan.seed if seed is None else seed
    master = 0 if master is None else master
    if isinstance(master, bool) or not isinstance(master, int) or master < 0:
        raise ValueError(f"seed must be an integer >= 0, got {master!r}")
    children = np.random.SeedSequence(master).spawn(plan.n_records)
    seeds = [_run_seeds(c) for c in children]
    dims = _dimensions(plan)
    spall_dims = [k for k, (what, _) in enumerate(dims) if what in _SPALL_DIMS]
    pair = plan.gear_pair()
    n = plan.n_runs
    u = _design(plan, master, n, [s[2] for s in seeds[:n]], len(dims))
    runs = []
    for i in range(n):
        point = u[i]
        redraw = None
        for _ in range(_MAX_REDRAWS):
            spec = _spec(
                plan, i, seeds[i][0], seeds[i][1], _assign(plan, {}, dims, point), None
            )
            if not spec.spalled or _spall_refusal(pair, spec.spall()) is None:
                break
            if redraw is None:  # the run's own stream, apart from its noise
                redraw = np.random.default_rng([seeds[i][0], _REDRAW_STREAM])
            point = point.copy()
            point[spall_dims] = redraw.random(len(spall_dims))
        else:
            raise _too_many_refusals(pair, spec)
        runs.append(spec)
    pr = plan.progressions
    if pr is not None:
        prog_dims = [d for d in dims if d[0] not in ("healthy", "level")]
        i = n
        for k in range(pr.count):
            pss = np.random.SeedSequence(master, spawn_key=(_PROGRESSION_STREAM, k))
            _, pair_seed, prng = _run_seeds(pss)
            for _ in range(_MAX_REDRAWS):  # every record's spall must be accepted
                v = _assign(
                    plan, {"progression": k}, prog_dims, prng.random(len(prog_dims))
                )
                records = []
                for step in range(pr.records):
                    size = pr.size(step)
                    vals = {**v, "spalled": size is not None, "progression_step": step}
                    records.append(
                        _spec(plan, i + step, seeds[i + step][0], pair_seed, vals, size)
                    )
                bad = [
                    r
                    for r in records
                    if r.spalled and _spall_refusal(pair, r.spall()) is not None
                ]
                if not bad:
                    break
            else:
                raise _too_many_refusals(pair, bad[0])
            runs.extend(records)
            i += pr.records
    return runs


_SPALL_DIMS = ("level", *_SPALL_FIELDS, "spall_angle", "spall_x_start", "spall_tooth")


def _too_many_refusals(pair: GearPair, spec: RunSpec) -> ValueError:
    return _err(
        f"{_MAX_REDRAWS} spall draws in a row for run {spec.run_id} cannot be "
        f"simulated (last: {_spall_refusal(pair, spec.spall())}); most of the "
        f"plan's spall ranges are refused by the physics, narrow them"
    )


def label_fields() -> tuple[str, ...]:
    """Names of the :class:`RunSpec` fields, in label-column order."""
    return tuple(f.name for f in fields(RunSpec))


def spec_row(spec: RunSpec) -> dict[str, Any]:
    """Return the drawn part of a label row, :func:`dataclasses.asdict` of ``spec``."""
    return asdict(spec)
