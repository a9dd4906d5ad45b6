"""Simulators of the dataset generator: from one run's label row to its signals.

The simulator is pluggable. It is any picklable callable

``simulator(spec: RunSpec, *, rng: numpy.random.Generator) -> RunSignals``

with a method ``channels(unit) -> tuple[Channel, ...]`` declaring the stored
channels. ``rng`` is ``numpy.random.default_rng(spec.seed)``, so a run is a
function of its label row alone; it raises :class:`RunFailed` for a run that
cannot be simulated (a diverged integration), which is recorded, not fatal.

:class:`PhysicsSimulator` (the default) runs :func:`synth.dynamics.simulate`
at the integrator's rate, then the sensor model of :mod:`synth.sensor`.
:func:`physics_response` is the one place where a run's parameters meet the
physics, and it names none of them: every drawn parameter's registry entry
says which record field it sets (:data:`~synth.dataset.parameters.PARAMETERS`,
``sets``), and :func:`run_conditions` applies them. Only the speed profile
and the pitch-error pattern are bound by hand (they are not one field each).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from synth.dataset.parameters import PARAMETERS
from synth.dataset.runspec import RunSpec, record_fields
from synth.dynamics import (
    Conditions,
    IntegrationError,
    ManufacturingErrors,
    Response,
    SpeedProfile,
    simulate,
    simulate_channels,
)
from synth.params import GearPair
from synth.sensor import Channel, SensorModel, channels_for

__all__ = [
    "PhysicsSimulator",
    "RunFailed",
    "RunSignals",
    "Simulator",
    "first_line",
    "gear_pair",
    "physics_response",
    "resimulate",
    "run_conditions",
    "sensor_model",
    "simulate_physics",
    "speed_profile",
    "twin_spec",
]


class RunFailed(Exception):
    """A run could not be simulated (e.g. its integration diverged); reason kept."""


class RunSignals(NamedTuple):
    """What a simulator returns for one run."""

    signals: NDArray[np.float32]
    """Shape (n_channels, n_samples), in the channels' units."""
    channel_names: tuple[str, ...]
    units: tuple[str, ...]


class Simulator(Protocol):
    """The contract of a pluggable simulator (see the module docstring)."""

    def channels(self, unit: str) -> tuple[Channel, ...]:
        """Return the stored channels, in order, with accelerations in ``unit``."""
        ...

    def __call__(self, spec: RunSpec, *, rng: np.random.Generator) -> RunSignals:
        """Simulate one run."""
        ...


def first_line(exc: BaseException) -> str:
    """Return the first line of an exception's message (its type name if empty)."""
    return (str(exc).splitlines() or [type(exc).__name__])[0]


@functools.lru_cache(maxsize=4)
def gear_pair(name: str) -> GearPair:
    """Return the gear pair a run names (``"paper"``: Table 2 of Cheng et al.)."""
    if name != "paper":
        raise ValueError(f"unknown gear pair {name!r}")
    return GearPair.paper()


def sensor_model(spec: RunSpec) -> SensorModel:
    """Return the run's sensor model: rate, unit and the drawn ``sensor.*`` fields."""
    return SensorModel(
        fs=spec.fs, unit=spec.sensor_unit, **record_fields(spec, "sensor")
    )


def speed_profile(spec: RunSpec, settle: float) -> tuple[float, SpeedProfile]:
    """(speed_rpm at the simulator's t = 0, SpeedProfile) for a run.

    Ramps are laid so that the *stored* record runs from (1 -/+ v) to
    (1 +/- v) times the mean speed, the sensor's settling margins (``settle``
    seconds before and after the record) on the same line.
    """
    mean, v, kind = spec.speed_rpm, spec.speed_variation, spec.speed_profile
    if kind == "constant" or v == 0:
        return mean, SpeedProfile()
    if kind == "fluctuation":
        return mean, SpeedProfile(
            kind="fluctuation",
            fluctuation=v,
            fluctuation_hz=spec.speed_fluctuation_frequency,
        )
    sign = 1.0 if kind == "ramp_up" else -1.0
    start, end = mean * (1 - sign * v), mean * (1 + sign * v)
    slope = (end - start) / spec.duration
    return start - slope * settle, SpeedProfile(
        kind="ramp", end_rpm=end + slope * settle
    )


def run_conditions(spec: RunSpec, base: Conditions) -> Conditions:
    """Apply a run's drawn parameters to the records of ``base``.

    Every parameter whose registry entry ``sets`` a field of a
    :class:`~synth.dynamics.Conditions` record sets it
    (:func:`~synth.dataset.draw.record_fields`); ``form="factor"`` multiplies
    the record's own value.

    Parameters
    ----------
    spec : RunSpec
        The run.
    base : Conditions
        The records before the drawn values (the defaults, with the speed
        profile and the pitch-error pattern already bound).

    Returns
    -------
    Conditions
    """
    factors = {p.sets for p in PARAMETERS.values() if p.form == "factor"}
    changed = {}
    for name in (f.name for f in dataclasses.fields(base)):
        fields = record_fields(spec, name)
        if not fields:
            continue
        record = getattr(base, name)
        for attr, value in fields.items():
            if f"{name}.{attr}" in factors:
                fields[attr] = getattr(record, attr) * value
        changed[name] = dataclasses.replace(record, **fields)
    return dataclasses.replace(base, **changed)


class _RunInputs(NamedTuple):
    pair: GearPair
    sensor: SensorModel
    speed_rpm: float
    duration: float
    conditions: Conditions


def _run_inputs(spec: RunSpec) -> _RunInputs:
    """Return the pair, sensor, start speed, simulated span and records of a run."""
    pair = gear_pair(spec.pair)
    try:
        sensor = sensor_model(spec)
    except ValueError as exc:
        raise RunFailed(f"sensor model refused the run: {first_line(exc)}") from exc
    settle = sensor.settle_samples / spec.fs
    start_rpm, profile = speed_profile(spec, settle)
    errors = ManufacturingErrors.random(
        np.random.default_rng(spec.pair_seed),
        pair,
        eccentricity=0.0,
        pitch_error_rms=spec.pitch_error,
    )
    conditions = run_conditions(spec, Conditions(errors=errors, profile=profile))
    duration = sensor.total_samples(spec.n_samples) / spec.fs
    return _RunInputs(pair, sensor, start_rpm, duration, conditions)


@contextlib.contextmanager
def _physics_refusals() -> Iterator[None]:
    """Turn the physics' refusals of a run into :class:`RunFailed`."""
    try:
        yield
    except IntegrationError as exc:
        raise RunFailed(first_line(exc)) from exc
    except ValueError as exc:  # the physics refuses the parameters
        raise RunFailed(f"physics refused the run: {first_line(exc)}") from exc


def physics_response(spec: RunSpec) -> tuple[Response, SensorModel]:
    """Run the dynamics of one run: the response the sensor model records.

    Parameters
    ----------
    spec : RunSpec
        The run (SI units).

    Returns
    -------
    response : synth.dynamics.Response
        At the integrator rate, ``sensor.settle_samples`` output samples
        longer than the record at each end; the record starts at input
        sample ``round(sensor.settle_samples * response.fs / spec.fs)``.
    sensor : SensorModel
        The run's sensor model.

    Raises
    ------
    RunFailed
        As :func:`simulate_physics`.

    Notes
    -----
    The drawn parameters set their records through the registry (``sets``:
    ``load_torque`` is :attr:`synth.dynamics.Load.gear_torque`, the support
    factors multiply :class:`~synth.dynamics.Support`'s defaults, both flanks
    get the drawn R_a and D, ...). By hand: the speed profile
    (:func:`speed_profile`) and :class:`~synth.dynamics.ManufacturingErrors`,
    whose phases and pitch-error random walk are drawn from
    ``default_rng(spec.pair_seed)`` (so the records of a progression share
    them). The dynamics run at the integrator's rate (``resample=False``) for
    ``sensor.settle_time`` more than the record at each end; the sensor
    filters that, samples it at ``spec.fs`` and drops the margins.
    """
    run = _run_inputs(spec)
    with _physics_refusals():
        response = simulate(
            run.pair,
            spec.spall(),
            speed_rpm=run.speed_rpm,
            duration=run.duration,
            fs=spec.fs,
            conditions=run.conditions,
            resample=False,
        )
    return response, run.sensor


def simulate_physics(spec: RunSpec, *, rng: np.random.Generator) -> RunSignals:
    """Simulate one run with the 6-DOF physics and the sensor model.

    The run of :func:`physics_response`, recording only what the sensor model
    reads (:func:`synth.dynamics.simulate_channels`: the four bearing
    accelerations and the pinion angle at the integrator rate, the same values
    bit for bit as the Response's).

    Parameters
    ----------
    spec : RunSpec
        The run (SI units).
    rng : numpy.random.Generator
        ``default_rng(spec.seed)``: the sensor noise.

    Returns
    -------
    RunSignals
        float32 (5, n_samples): four housing accelerometers and the tach.

    Raises
    ------
    RunFailed
        If the integration diverges (:class:`synth.dynamics.IntegrationError`),
        or the physics or the sensor model refuses the run's parameters (a
        ``ValueError``, e.g. a spall that reaches the root fillet).
    """
    run = _run_inputs(spec)
    ch = run.sensor.channels
    sources = tuple(c.source for c in ch)
    with _physics_refusals():
        rec, rate = simulate_channels(
            run.pair,
            spec.spall(),
            speed_rpm=run.speed_rpm,
            duration=run.duration,
            fs=spec.fs,
            channels=sources,
            conditions=run.conditions,
        )
    try:
        signals = run.sensor.measure(
            rec[:-1], rec[-1], fs_in=rate, n_samples=spec.n_samples, rng=rng
        )
    except ValueError as exc:
        raise RunFailed(f"sensor model refused the run: {first_line(exc)}") from exc
    return RunSignals(signals, tuple(c.name for c in ch), tuple(c.unit for c in ch))


@dataclass(frozen=True, slots=True, kw_only=True)
class PhysicsSimulator:
    """The default simulator: :func:`simulate_physics`."""

    def channels(self, unit: str) -> tuple[Channel, ...]:
        """Return the stored channels (:data:`synth.sensor.CHANNELS`) in ``unit``."""
        return channels_for(unit)

    def __call__(self, spec: RunSpec, *, rng: np.random.Generator) -> RunSignals:
        """Simulate one run, see :func:`simulate_physics`."""
        return simulate_physics(spec, rng=rng)


def twin_spec(
    spec: RunSpec, *, spall: bool = True, noise: bool = True, errors: bool = True
) -> RunSpec:
    """Return the run without its spall, sensor noise or manufacturing errors.

    Parameters
    ----------
    spec : RunSpec
    spall, noise, errors : bool, default True
        Keep the spall / the sensor noise (``snr_db``) / the eccentricities
        and pitch errors. Everything else (the pair's surface, backlash,
        transmission error, supports, transfer path, operating point, seeds)
        stays.

    Returns
    -------
    RunSpec
        ``spec`` itself when all three are kept.
    """
    changes: dict[str, Any] = {}
    if not spall and spec.spalled:
        changes.update(
            spalled=False, spall_tooth=-1, spall_level=-1, spall_between=-1,
            spall_x_position=math.nan,
            **{f: math.nan for f in (
                "spall_width", "spall_length", "spall_depth", "spall_angle",
                "spall_x_start",
            )},
        )  # fmt: skip
    if not noise:
        changes["snr_db"] = math.inf
    if not errors:
        changes.update(eccentricity_pinion=0.0, eccentricity_gear=0.0, pitch_error=0.0)
    return dataclasses.replace(spec, **changes) if changes else spec


def resimulate(
    spec: RunSpec | Mapping[str, Any],
    simulator: Simulator | None = None,
    *,
    spall: bool = True,
    noise: bool = True,
    errors: bool = True,
) -> NDArray[np.float32]:
    """Simulate a run again from its label row (or spec): its signals, or a twin's.

    With every flag True the result is the stored signal, bit for bit. The
    twins for a detectability map are the same run without the spall, without
    the sensor noise or without the manufacturing errors (:func:`twin_spec`):
    ``resimulate(row, spall=False, noise=False)`` is the noise-free healthy
    twin of a spalled run.

    Parameters
    ----------
    spec : RunSpec or mapping
        A :class:`RunSpec` or a label row (``labels.loc[run_id]``).
    simulator : Simulator, optional
        Default :class:`PhysicsSimulator`.
    spall, noise, errors : bool, default True
        Keep the spall / the sensor noise / the manufacturing errors.

    Returns
    -------
    ndarray of float32, shape (n_channels, n_samples)

    Notes
    -----
    With ``noise=True`` a twin draws its noise from the run's own seed, the
    same unit-variance realisation scaled to the twin's own noise-free power
    (the SNR is relative to each channel's power), so the twin's noise is not
    the stored run's noise sample for sample; take ``noise=False`` twins and
    add noise afterwards to compare components exactly. The tach carries no
    noise and is the same in every twin.
    """
    if not isinstance(spec, RunSpec):
        spec = RunSpec.from_row(spec)
    spec = twin_spec(spec, spall=spall, noise=noise, errors=errors)
    sim = PhysicsSimulator() if simulator is None else simulator
    return sim(spec, rng=np.random.default_rng(spec.seed)).signals
