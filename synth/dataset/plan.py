"""Sampling plans of the dataset generator: what varies between runs, and how.

A :class:`Plan` says what varies between the simulation runs of a dataset:
a distribution per drawn parameter (:data:`~synth.dataset.parameters.PARAMETERS`),
a space-filling design, discrete cells (a speed x load grid, a set of spall
sizes, with continuous sizes between them) that an evaluation can hold out
whole, *progressions* (one gear pair recorded repeatedly while its spall
grows), *monitored machines* (one gear pair recorded healthy at many
conditions, then while its spall grows) and severity classes whose balance
is checked. :func:`~synth.dataset.draw.draw_runs` turns it into runs. The
format is described in ``docs/plan_format.md``; the bundled plans
(:data:`BUNDLED_PLANS`) are read by name with :meth:`Plan.bundled`.

Plans are written as TOML (millimetres, degrees, micrometres and dB at this
edge, every key carrying its unit) and read by :meth:`Plan.from_toml` /
:meth:`Plan.from_dict`, the one parser of the format (a dataset's manifest
keeps its plan in this form); the same plan is a Python object whose values
are SI. Everything wrong with a plan (an unknown key, an empty range, a spall
that cannot fit the flank, a load the teeth cannot carry, a number given as
text) is a one-line :class:`ValueError` raised while the plan is built,
before any work starts.
"""

from __future__ import annotations

import itertools
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from importlib import resources
from os import PathLike
from types import MappingProxyType
from typing import Any

import numpy as np

from synth.dataset.classes import check_class_balance
from synth.dataset.distributions import (
    Distribution,
    Mixture,
    did_you_mean,
    from_file,
    is_number,
    is_quantity,
    plan_error,
    to_file,
)
from synth.dataset.feasibility import check_feasible
from synth.dataset.machines import Machines
from synth.dataset.parameters import MM, PARAMETERS, SPALL_SIZE_FIELDS, by_key
from synth.dataset.sizes import Progressions, SpallSize
from synth.params import GearPair
from synth.sensor import UNITS

__all__ = [
    "BUNDLED_PLANS",
    "DEFAULT_PLAN",
    "DESIGNS",
    "FORMAT_VERSION",
    "Plan",
    "severity_class",
]

DESIGNS = ("random", "lhs", "sobol")
"""Designs: independent draws, Latin hypercube, scrambled Sobol' (scipy.stats.qmc)."""

FORMAT_VERSION = 2
"""Version of the plan file format (the ``format`` key, which a plan file must
state: a file without it, empty or only comments, is refused, since a plan
that says nothing would silently run the defaults). Format 2 adds monitored
machines, sizes between spall levels and level weights, ``spall.x_position``,
``mesh.spall_contact``, mixtures of ranges, progression growth laws and the
severity-balance check; every format-1 file reads unchanged, and a file
that declares ``format = 1`` may not use them."""

MAX_RECORDS = 10**9
"""Most records a plan may have: the driver holds ~4-7 kB per record, so a
billion is terabytes (``synth.budget`` refuses smaller requests by memory)."""

BUNDLED_PLANS = ("benchmark", "incipient")
"""Plans shipped in ``synth/plans/`` (``--plan NAME``); see docs/plan_format.md."""

DEFAULT_PLAN = "benchmark"
"""The bundled plan :meth:`Plan.default` reads (``gearspall dataset`` without
``--plan``, ``gearspall bench``)."""

SENSOR_UNITS = UNITS  # defined once, in synth.sensor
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
_TABLES = (
    "cells",
    "spall_levels",
    "spall_sizes",
    "progressions",
    "machines",
    "severity",
)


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
    spall_between : float, default 0.0
        Fraction of the spalled independent runs whose size is drawn between
        two adjacent levels instead of on one (``[spall_sizes] between``;
        the levels must then grow in removed volume); see
        :mod:`synth.dataset.assign`.
    spall_level_weights : tuple of float, default ()
        Relative frequency of each level among the on-level runs (empty:
        equal).
    progressions : Progressions or None, default None
        Growing-spall records, appended after the independent runs.
    machines : Machines or None, default None
        Monitored machines' records, appended after the progressions.
    severity_bins : tuple of float, default (4e-9, 9e-9)
        Increasing edges of the spalled severity classes in removed volume
        [m^3] (4 and 9 mm^3); see :func:`severity_class`.
    severity_names : tuple of str, default ("incipient", "moderate", "severe")
        Names of the spalled classes, one more than the edges.
    severity_min_runs : int, default 0
        Every class, healthy included, must expect at least this many runs
        (:func:`synth.dataset.classes.expected_class_counts`).
    severity_max_ratio : float or None, default None
        The most populous spalled class may expect at most this many times
        the runs of the least populous one.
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
    (:func:`synth.geometry.active_flank_x`) at the extreme values; and the
    largest load torque must be one the teeth carry
    (:meth:`synth.dynamics.Load.overload`).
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
    spall_between: float = 0.0
    spall_level_weights: tuple[float, ...] = ()
    progressions: Progressions | None = None
    machines: Machines | None = None
    severity_bins: tuple[float, ...] = _DEFAULT_BINS
    severity_names: tuple[str, ...] = _DEFAULT_NAMES
    severity_min_runs: int = 0
    severity_max_ratio: float | None = None
    sensor_unit: str = "m/s^2"
    pair: str = "paper"
    seed: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "parameters", MappingProxyType(dict(self.parameters)))
        for name in (
            "speed_cells",
            "load_cells",
            "spall_levels",
            "spall_level_weights",
            "severity_bins",
            "severity_names",
        ):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        self._check_scalars()
        for name, dist in self.parameters.items():
            if name not in PARAMETERS:
                raise plan_error(
                    f"unknown parameter {name!r}{did_you_mean(name, list(PARAMETERS))}"
                )
            PARAMETERS[name].check(dist)
        self._check_cells()
        self._check_sizes()
        self._check_severity()
        check_feasible(self)
        check_class_balance(self)

    def __reduce__(self) -> tuple[Any, ...]:
        kwargs = {f.name: getattr(self, f.name) for f in fields(self)}
        kwargs["parameters"] = dict(self.parameters)
        return (_plan_from_kwargs, (kwargs,))

    # -- validation ---------------------------------------------------------
    def _check_scalars(self) -> None:
        for name, least in (("n_runs", 0), ("block_size", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < least:
                raise plan_error(f"{name} must be an integer >= {least}, got {v!r}")
        for name, key in (("duration", "duration_s"), ("fs", "fs_hz")):
            v = getattr(self, name)
            if not (is_number(v) and math.isfinite(v) and v > 0):
                raise plan_error(f"{key} must be a number > 0, got {v!r}")
        n = self.duration * self.fs
        if abs(n - round(n)) > 1e-6 * max(1.0, n):
            raise plan_error(
                f"duration_s x fs_hz = {n:.6g} is not a whole number of samples"
            )
        if self.design not in DESIGNS:
            raise plan_error(
                f"design must be one of {', '.join(DESIGNS)}, got {self.design!r}"
            )
        hf = self.healthy_fraction
        if not (is_number(hf) and 0.0 <= hf <= 1.0):
            raise plan_error(f"healthy_fraction must be a number in [0, 1], got {hf!r}")
        if self.pair != "paper":
            raise plan_error(
                f"pair must be 'paper' (Table 2 of Cheng et al. 2022), got "
                f"{self.pair!r}"
            )
        if self.sensor_unit not in SENSOR_UNITS:
            raise plan_error(
                f"sensor.unit must be one of {', '.join(SENSOR_UNITS)}, got "
                f"{self.sensor_unit!r}"
            )
        if self.seed is not None and (
            isinstance(self.seed, bool)
            or not isinstance(self.seed, int)
            or self.seed < 0
        ):
            raise plan_error(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.n_records == 0:
            raise plan_error("the plan has no runs (n_runs = 0 and no progressions)")
        if self.n_records > MAX_RECORDS:
            from synth.budget import (
                BYTES_PER_RECORD,
                SECONDS_PER_RECORD,
                format_bytes,
                format_seconds,
            )

            n = float(self.n_records)
            raise plan_error(
                f"the plan has {n:.3g} records (runs, progression and machine "
                f"records); their label rows alone would need ~"
                f"{format_bytes(n * BYTES_PER_RECORD)} of the driver's memory and "
                f"~{format_seconds(n * SECONDS_PER_RECORD)} to draw; at most "
                f"{MAX_RECORDS:.0e} records fit in one dataset"
            )

    def _check_cells(self) -> None:
        for name, param, key in (
            ("speed_cells", "speed_rpm", "cells.speed_rpm"),
            ("load_cells", "load_torque", "cells.load_torque_nm"),
        ):
            cells = getattr(self, name)
            if not cells:
                continue
            if param in self.parameters:
                raise plan_error(f"give {PARAMETERS[param].key} or {key}, not both")
            p = PARAMETERS[param]
            for v in cells:
                p.check_value(v, where=key)
            if len(set(cells)) != len(cells):
                raise plan_error(f"{key} has repeated values")
        if self.spall_levels:
            for f in SPALL_SIZE_FIELDS:
                if f in self.parameters:
                    raise plan_error(
                        f"give spall_levels or {PARAMETERS[f].key}, not both"
                    )
        if "spall_depth" in self.parameters and "spall_depth_ratio" in self.parameters:
            raise plan_error("give spall.depth_mm or spall.depth_ratio, not both")
        if "spall_x_start" in self.parameters and "spall_x_position" in self.parameters:
            raise plan_error("give spall.x_start_mm or spall.x_position, not both")

    def _check_sizes(self) -> None:
        b, w = self.spall_between, self.spall_level_weights
        if not (is_number(b) and 0.0 <= b <= 1.0):
            raise plan_error(
                f"spall_sizes.between must be a number in [0, 1], got {b!r}"
            )
        if (b > 0 or w) and not self.spall_levels:
            raise plan_error("[spall_sizes] needs [[spall_levels]] to draw sizes from")
        if b > 0:
            if len(self.spall_levels) < 2:
                raise plan_error("spall_sizes.between needs at least two spall levels")
            vol = [lv.removed_volume for lv in self.spall_levels]
            if any(a >= c for a, c in itertools.pairwise(vol)):
                raise plan_error(
                    "spall_sizes.between draws sizes between adjacent levels: list "
                    "the [[spall_levels]] in increasing removed volume"
                )
        if w and (
            len(w) != len(self.spall_levels)
            or not all(is_number(x) and x >= 0 for x in w)
            or sum(w) <= 0
        ):
            raise plan_error(
                f"spall_sizes.weights needs one number >= 0 per spall level "
                f"({len(self.spall_levels)}), not all 0; got {list(w)!r}"
            )

    def _check_severity(self) -> None:
        bins = self.severity_bins
        if not all(is_number(b) and math.isfinite(b) and b > 0 for b in bins):
            raise plan_error(f"severity.bins_mm3 must be numbers > 0, got {bins!r}")
        if any(b >= c for b, c in itertools.pairwise(bins)):
            raise plan_error("severity.bins_mm3 must increase")
        if len(self.severity_names) != len(bins) + 1:
            raise plan_error(
                f"severity.names needs {len(bins) + 1} names for {len(bins)} bin "
                f"edges, got {len(self.severity_names)}"
            )
        if not all(isinstance(n, str) and n for n in self.severity_names):
            raise plan_error("severity.names must be non-empty strings")
        m = self.severity_min_runs
        if isinstance(m, bool) or not isinstance(m, int) or m < 0:
            raise plan_error(f"severity.min_runs must be an integer >= 0, got {m!r}")
        r = self.severity_max_ratio
        if r is not None and not (is_number(r) and math.isfinite(r) and r >= 1):
            raise plan_error(f"severity.max_ratio must be a number >= 1, got {r!r}")

    def support(self, name: str) -> tuple[Any, Any]:
        """Smallest and largest value the plan can draw of a parameter (SI)."""
        dist = self.parameters.get(name)
        if dist is None:
            default = PARAMETERS[name].default
            return default, default
        return dist.support()

    # -- derived ------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Samples per signal [-]."""
        return round(self.duration * self.fs)

    @property
    def n_records(self) -> int:
        """All runs: independent ones, progression and machine records [-]."""
        p, m = self.progressions, self.machines
        return (
            self.n_runs
            + (0 if p is None else p.count * p.records)
            + (0 if m is None else m.count * m.records)
        )

    @property
    def n_spallable(self) -> int:
        """Runs that can carry a spall (0 when every run is healthy)."""
        n = 0 if self.healthy_fraction >= 1.0 else self.n_runs
        n += 0 if self.progressions is None else self.progressions.count
        return n + (0 if self.machines is None else self.machines.count)

    @property
    def format_version(self) -> int:
        """The oldest plan format that can state this plan (1 or 2)."""
        new = (
            self.machines is not None,
            self.spall_between > 0,
            bool(self.spall_level_weights),
            self.severity_min_runs > 0,
            self.severity_max_ratio is not None,
            self.progressions is not None and self.progressions.growth != "linear",
            "spall_x_position" in self.parameters,
            "spall_contact" in self.parameters,
            any(isinstance(d, Mixture) for d in self.parameters.values()),
        )
        return 2 if any(new) else 1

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
                raise plan_error(f"{path}: {exc}") from None
            except UnicodeDecodeError as exc:
                raise plan_error(
                    f"{path} is not UTF-8 text (byte {exc.object[exc.start]:#04x} at "
                    f"offset {exc.start}); a plan file is TOML, UTF-8"
                ) from None
        if not data:
            raise plan_error(
                f"{path} is empty (no keys, or only comments): a plan file states "
                f"at least format = {FORMAT_VERSION} and what it changes from the "
                "defaults (docs/plan_format.md)"
            )
        if "format" not in data:
            raise plan_error(
                f"{path} has no format key: begin it with format = {FORMAT_VERSION} "
                "(docs/plan_format.md)"
            )
        try:
            return cls.from_dict(data)
        except ValueError as exc:
            msg = str(exc).removeprefix("plan: ")
            raise plan_error(f"{path}: {msg}") from None
        except OverflowError as exc:  # a number so large that arithmetic overflows
            raise plan_error(
                f"{path}: a number is too large to compute with ({exc}); give "
                "values in the plan file's units (mm, rpm, s, Hz ...)"
            ) from None

    @classmethod
    def default(cls) -> Plan:
        """Read the default plan, the bundled :data:`DEFAULT_PLAN` (``benchmark``)."""
        return cls.bundled(DEFAULT_PLAN)

    @classmethod
    def bundled(cls, name: str) -> Plan:
        """Read a bundled plan, ``synth/plans/NAME.toml`` (:data:`BUNDLED_PLANS`)."""
        if name not in BUNDLED_PLANS:
            raise plan_error(
                f"no bundled plan {name!r}{did_you_mean(name, BUNDLED_PLANS)} "
                f"(bundled: {', '.join(BUNDLED_PLANS)})"
            )
        text = (
            resources.files("synth").joinpath(f"plans/{name}.toml").read_text("utf-8")
        )
        return cls.from_dict(tomllib.loads(text))

    @classmethod
    def resolve(cls, plan: str | PathLike[str]) -> Plan:
        """Read a plan named on a command line: a bundled name or a TOML file.

        A bare name of :data:`BUNDLED_PLANS` (``benchmark``) is the bundled
        plan; anything else is a path (``./benchmark.toml`` is a file).
        """
        text = str(plan)
        if text in BUNDLED_PLANS:
            return cls.bundled(text)
        if not os.path.exists(text):
            raise plan_error(
                f"no plan {text!r}: not a bundled plan ({', '.join(BUNDLED_PLANS)})"
                f"{did_you_mean(text, BUNDLED_PLANS)} and no such file"
            )
        return cls.from_toml(plan)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Plan:
        """Build a plan from its TOML form (a dict as :mod:`tomllib` returns it)."""
        if not isinstance(data, Mapping):
            raise plan_error(f"expected a table, got {type(data).__name__}")
        sections = {p.key.split(".")[0] for p in PARAMETERS.values()}
        known = (*_TOP_KEYS, *sorted(sections), *_TABLES)
        kwargs: dict[str, Any] = {}
        parameters: dict[str, Distribution] = {}
        declared = data.get("format", FORMAT_VERSION)
        for key, value in data.items():
            if key not in known:
                raise plan_error(f"unknown key {key!r}{did_you_mean(key, known)}")
            if key in sections:
                if not isinstance(value, Mapping):
                    raise plan_error(f"[{key}] must be a table")
                for name, spec in value.items():
                    full = f"{key}.{name}"
                    if name in _EXTRA_SECTION_KEYS.get(key, ()):
                        kwargs["sensor_unit"] = spec
                        continue
                    p = by_key(full)
                    if p is None:
                        names = [
                            q.key for q in PARAMETERS.values() if q.key.startswith(key)
                        ]
                        names += [
                            f"{key}.{e}" for e in _EXTRA_SECTION_KEYS.get(key, ())
                        ]
                        raise plan_error(
                            f"unknown key {full!r}{did_you_mean(full, names)}"
                        )
                    parameters[p.field] = p.parse(spec)
            elif key in _TABLES:
                kwargs.update(_parse_table(key, value))
            elif key == "format":
                if isinstance(value, bool) or value not in (1, FORMAT_VERSION):
                    raise plan_error(
                        f"format {value!r} is not supported (this reads formats 1 "
                        f"to {FORMAT_VERSION})"
                    )
            else:
                name = {"duration_s": "duration", "fs_hz": "fs"}.get(key, key)
                kwargs[name] = value
        for name in ("fs", "duration"):  # an integer is a number; a boolean is not
            value = kwargs.get(name)
            if isinstance(value, int) and not isinstance(value, bool):
                kwargs[name] = float(value)
        plan = cls(parameters=parameters, **kwargs)
        if declared < plan.format_version:
            raise plan_error(
                "the file says format = 1 but uses format-2 keys (monitored "
                "machines, [spall_sizes], spall.x_position, mesh.spall_contact, "
                "mixtures, progressions.growth, severity.min_runs/max_ratio); "
                "write format = 2"
            )
        return plan

    def to_dict(self) -> dict[str, Any]:
        """Return the TOML form of the plan (round-trips through :meth:`from_dict`)."""
        out: dict[str, Any] = {
            "format": self.format_version,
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
            out["spall_levels"] = [s.to_toml() for s in self.spall_levels]
        sizes: dict[str, Any] = {}
        if self.spall_between > 0:
            sizes["between"] = self.spall_between
        if self.spall_level_weights:
            sizes["weights"] = list(self.spall_level_weights)
        if sizes:
            out["spall_sizes"] = sizes
        if self.progressions is not None:
            out["progressions"] = self.progressions.to_toml()
        if self.machines is not None:
            out["machines"] = self.machines.to_toml()
        out["severity"] = {
            "bins_mm3": [to_file(b, MM**3) for b in self.severity_bins],
            "names": list(self.severity_names),
        }
        if self.severity_min_runs:
            out["severity"]["min_runs"] = self.severity_min_runs
        if self.severity_max_ratio is not None:
            out["severity"]["max_ratio"] = self.severity_max_ratio
        return out


def _plan_from_kwargs(kwargs: dict[str, Any]) -> Plan:
    """Rebuild a pickled :class:`Plan`."""
    return Plan(**kwargs)


def _parse_table(key: str, value: Any) -> dict[str, Any]:
    if key == "spall_levels":
        if not isinstance(value, list) or not value:
            raise plan_error(
                "spall_levels must be a non-empty array of tables "
                "([[spall_levels]] width_mm = ..., length_mm = ..., depth_mm = ...)"
            )
        return {
            "spall_levels": tuple(
                SpallSize.from_toml(v, f"spall_levels[{i}]")
                for i, v in enumerate(value)
            )
        }
    if not isinstance(value, Mapping):
        raise plan_error(f"[{key}] must be a table")
    if key == "cells":
        out: dict[str, Any] = {}
        for k, v in value.items():
            target = {"speed_rpm": "speed_cells", "load_torque_nm": "load_cells"}.get(k)
            if target is None:
                raise plan_error(
                    f"unknown key cells.{k}"
                    f"{did_you_mean(k, ['speed_rpm', 'load_torque_nm'])}"
                )
            if not isinstance(v, list) or not v or not all(is_number(x) for x in v):
                raise plan_error(
                    f"cells.{k} must be a non-empty array of numbers, got {v!r}"
                )
            out[target] = tuple(float(x) for x in v)
        return out
    if key == "progressions":
        return {"progressions": Progressions.from_toml(value)}
    if key == "machines":
        return {"machines": Machines.from_toml(value)}
    if key == "spall_sizes":
        return _parse_spall_sizes(value)
    return _parse_severity(value)


def _parse_spall_sizes(value: Mapping[str, Any]) -> dict[str, Any]:
    keys = ("between", "weights")
    for k in value:
        if k not in keys:
            raise plan_error(f"unknown key spall_sizes.{k}{did_you_mean(k, keys)}")
    out: dict[str, Any] = {}
    if "between" in value:
        out["spall_between"] = value["between"]
    if "weights" in value:
        w = value["weights"]
        if not isinstance(w, list) or not all(is_number(x) for x in w):
            raise plan_error(
                f"spall_sizes.weights must be an array of numbers, got {w!r}"
            )
        out["spall_level_weights"] = tuple(float(x) for x in w)
    return out


def _parse_severity(value: Mapping[str, Any]) -> dict[str, Any]:
    keys = ("bins_mm3", "names", "min_runs", "max_ratio")
    for k in value:
        if k not in keys:
            raise plan_error(f"unknown key severity.{k}{did_you_mean(k, keys)}")
    out = {}
    if "bins_mm3" in value:
        bins = value["bins_mm3"]
        if not isinstance(bins, list) or not all(is_quantity(b) for b in bins):
            raise plan_error(
                f"severity.bins_mm3 must be an array of numbers, got {bins!r}"
            )
        out["severity_bins"] = tuple(from_file(b, MM**3) for b in bins)
    if "names" in value:
        if not isinstance(value["names"], list):
            raise plan_error("severity.names must be an array of strings")
        out["severity_names"] = tuple(value["names"])
    elif "bins_mm3" in value and len(value["bins_mm3"]) != 2:
        out["severity_names"] = tuple(
            f"class_{k + 1}" for k in range(len(value["bins_mm3"]) + 1)
        )
    if "min_runs" in value:
        out["severity_min_runs"] = value["min_runs"]
    if "max_ratio" in value:
        out["severity_max_ratio"] = value["max_ratio"]
    return out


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
