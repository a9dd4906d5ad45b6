"""``simulate``: one run of the 6-DOF model, from parameters to a :class:`Response`.

Builds the model (:func:`synth.dynamics.build_model`), integrates it with the
compiled RK4 kernel, decimates to the output rate through a zero-phase Kaiser
FIR (or keeps every integrator step) and assembles the channels.

References
----------
.. [1] Cheng et al. (2022), Machines 10(2), 154: Eqs. 24-34, simulated
   (the full reference: docs/physics.md §10).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
import scipy.signal
from numpy.typing import NDArray

from synth import _kernels as _k
from synth.dynamics.build import build_model
from synth.dynamics.config import Conditions
from synth.dynamics.linear import omega_from_rpm
from synth.dynamics.model import (
    DynamicModel,
    run_model,
    run_model_channels,
    run_model_decimated,
)
from synth.dynamics.response import Response
from synth.params import GearPair, Spall, check_number
from synth.stiffness import MeshStiffness

__all__ = [
    "DECIMATION_MARGIN",
    "DECIMATION_PASSBAND",
    "DECIMATION_STOPBAND_DB",
    "SIMULATED_CHANNELS",
    "decimation_taps",
    "simulate",
    "simulate_channels",
]

DECIMATION_PASSBAND = 0.4
"""Usable band of a resampled Response: flat (ripple < 1e-3 dB) to this fraction of
``fs``; the anti-aliasing FIR attenuates ≥ ``DECIMATION_STOPBAND_DB`` from fs/2 up."""

DECIMATION_STOPBAND_DB = 90.0
"""Kaiser design attenuation of the anti-aliasing FIR [dB] (≥ 80 dB at fs/2)."""

DECIMATION_MARGIN = 32
"""Output samples simulated at each end for the FIR's window (its half length is
28.6 q + 1 integrator steps, < 30 output samples)."""


SIMULATED_CHANNELS = (
    *(c for c in _k.CHANNELS if not c.startswith(("u_", "du_", "ddu_"))),
    "theta_p",
)
"""Response channels :func:`simulate_channels` can return."""


@functools.lru_cache(maxsize=16)
def decimation_taps(q: int) -> NDArray[np.float64]:
    """Return the anti-aliasing FIR for decimation by q (zero phase, odd length).

    Kaiser window design (``scipy.signal.kaiserord``) with the transition band from
    ``DECIMATION_PASSBAND`` fs to fs/2 (fs the output rate) and
    ``DECIMATION_STOPBAND_DB`` attenuation, cutoff in the middle: everything at or
    above fs/2 (which would fold into the band) is ≥ 80 dB down, the band below
    0.4 fs passes flat. Unit DC gain. Cached per q: do not modify the result.
    """
    width = 2.0 * (0.5 - DECIMATION_PASSBAND) / q  # of the integrator's Nyquist
    numtaps, beta = scipy.signal.kaiserord(DECIMATION_STOPBAND_DB, width)
    numtaps |= 1
    cutoff = (0.5 + DECIMATION_PASSBAND) / q
    taps = scipy.signal.firwin(numtaps, cutoff, window=("kaiser", beta))
    return taps / taps.sum()


def _check_sampling(fs: float, duration: float, max_frequency: float | None) -> None:
    check_number("fs", fs, positive=True)
    if max_frequency is not None:
        check_number("max_frequency", max_frequency, positive=True)
        if fs < 2 * max_frequency:
            raise ValueError(
                f"fs = {fs:g} Hz is below twice the highest requested frequency "
                f"{max_frequency:g} Hz"
            )
    check_number("duration", duration, positive=True)
    if duration * fs < 2:
        raise ValueError(
            f"duration {duration:g} s at fs {fs:g} Hz gives fewer than 2 samples"
        )


def _output_rows(
    model: DynamicModel,
    record_from: int,
    n_margin: int,
    n_out: int,
    resample: bool,
) -> NDArray[np.float64]:
    """Integrate and return the recorded rows at the output rate (or every step)."""
    q = model.decimation
    if resample and q > 1:
        # = scipy.signal.resample_poly(out, 1, q, axis=0)[m : m + n_out] (its Kaiser
        # FIR), computing only the kept rows, whose windows lie inside the margin,
        # fused with the integration (no record of every node)
        taps = decimation_taps(q)
        m = n_margin // q
        half = (taps.size - 1) // 2
        if m * q >= half and (m + n_out - 1) * q + half <= model.n_steps - record_from:
            return run_model_decimated(
                model,
                record_from=record_from,
                taps=taps,
                decimation=q,
                first=m,
                n_out=n_out,
            )
        out = run_model(model, record_from=record_from)
        dec = scipy.signal.resample_poly(
            np.ascontiguousarray(out.T), 1, q, axis=1, window=taps.copy()
        )
        return dec[:, m : m + n_out].T
    out = run_model(model, record_from=record_from)
    if resample:
        return out[n_margin : n_margin + n_out]
    return out[: n_out * q]


def _response(
    out: NDArray[np.float64],
    model: DynamicModel,
    *,
    rate: float,
    decimation: int,
) -> Response:
    """Assemble the :class:`Response` of the output rows ``out`` at ``rate``."""
    # θ, ω, α of both gears and the DTE in one compiled pass
    rot = _k.rotations(out, model.par, 1.0 / rate)
    ch = {name: out[:, i] for i, name in enumerate(_k.CHANNELS)}
    kinematics = ("x_p", "x_g", "y_p", "y_g", "vx_p", "vx_g", "vy_p", "vy_g")
    forces = ("ax_p", "ax_g", "ay_p", "ay_g", "mesh_force", "friction_force")
    return Response(
        time=np.arange(out.shape[0]) / rate,
        fs=float(rate),
        theta_p=rot[0],
        theta_g=rot[1],
        omega_p=rot[2],
        omega_g=rot[3],
        alpha_p=rot[4],
        alpha_g=rot[5],
        dte=rot[6],
        **{name: ch[name] for name in (*kinematics, *forces)},
        delta=ch["delta"],
        stiffness=ch["stiffness"],
        backlash=ch["backlash"],
        drive_torque=ch["drive_torque"],
        speed_rpm=model.speed_rpm,
        pair=model.pair,
        spall=model.spall,
        k_mean=model.k_mean,
        omega_n=model.omega_n,
        omega=omega_from_rpm(model.pair, model.speed_rpm, model.k_mean),
        step=model.step,
        decimation=decimation,
        input_torque=model.input_torque,
    )


def simulate(
    pair: GearPair,
    spall: Spall | None = None,
    *,
    speed_rpm: float,
    duration: float,
    fs: float,
    conditions: Conditions | None = None,
    stiffness: MeshStiffness | None = None,
    resample: bool = True,
    max_frequency: float | None = None,
    **records: Any,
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
    conditions : Conditions, optional
        All parameter records at once (default: every record's defaults, which
        reproduce the paper).
    stiffness : MeshStiffness, optional
        Mesh-stiffness table over one pinion revolution (default:
        ``synth.stiffness.mesh_stiffness(pair, spall)``, cached per pair).
    resample : bool, default True
        True: anti-alias (Kaiser-designed FIR, zero phase, ≥ 80 dB from fs/2 up,
        flat to 0.4 fs: the usable band) and decimate to ``fs``; False: return
        every integrator step (rate ``fs * decimation``).
    max_frequency : float, optional
        Highest frequency of interest [Hz]; ``fs`` must be at least twice it.
    **records
        Any record of :class:`Conditions` by its name, replacing the one in
        ``conditions``: ``load`` (:class:`Load`), ``support``
        (:class:`Support`), ``mesh`` (:class:`MeshModel`), ``backlash``
        (:class:`~synth.excitation.Backlash`), ``friction``
        (:class:`~synth.excitation.Friction`), ``transmission_error``
        (:class:`~synth.excitation.TransmissionError`), ``errors``
        (:class:`~synth.excitation.ManufacturingErrors`), ``profile``
        (:class:`SpeedProfile`), ``drive`` (:class:`SpeedControl`),
        ``integration`` (:class:`Integration`).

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
    TypeError
        A keyword that is not a parameter record.

    Examples
    --------
    >>> from synth.stiffness import rectangular_stiffness
    >>> pair = GearPair.paper()
    >>> r = simulate(pair, speed_rpm=600, duration=0.05, fs=10_000,
    ...              stiffness=rectangular_stiffness(pair))
    >>> r.time.size, round(r.fs)
    (500, 10000)
    """
    _check_sampling(fs, duration, max_frequency)
    # the FIR's half length is < 30 output samples for every q (kaiserord)
    margin = DECIMATION_MARGIN / fs if resample else 0.0
    model = build_model(
        pair,
        spall,
        speed_rpm=speed_rpm,
        duration=duration,
        fs=fs,
        conditions=Conditions.of(conditions, records),
        stiffness=stiffness,
        margin=margin,
    )
    q = model.decimation
    n_margin = round(margin * fs) * q
    n_settle = round(-model.t0 / model.step) - n_margin
    out = _output_rows(model, n_settle, n_margin, round(duration * fs), resample)
    return _response(
        out, model, rate=fs if resample else fs * q, decimation=q if resample else 1
    )


def simulate_channels(
    pair: GearPair,
    spall: Spall | None = None,
    *,
    speed_rpm: float,
    duration: float,
    fs: float,
    channels: tuple[str, ...],
    conditions: Conditions | None = None,
    stiffness: MeshStiffness | None = None,
    **records: Any,
) -> tuple[NDArray[np.float64], float]:
    """Simulate like ``simulate(..., resample=False)``, recording only some channels.

    The same run and the same values bit for bit as the attributes of
    :func:`simulate`'s :class:`Response` with ``resample=False`` (every
    integrator step), but only ``channels`` are recorded: what a sensor model
    that filters at the integrator rate needs (the dataset's four bearing
    accelerations and the pinion angle), without the record of all 24 kernel
    channels, the rotations and the Response.

    Parameters
    ----------
    pair, spall, speed_rpm, duration, fs, conditions, stiffness, **records
        As :func:`simulate`.
    channels : tuple of str
        Names among :data:`SIMULATED_CHANNELS` (Response attribute names:
        ``"ax_p"``, ``"y_g"``, ``"mesh_force"``, ..., ``"theta_p"``).

    Returns
    -------
    signals : ndarray, shape (len(channels), n)
        Row j is channel ``channels[j]`` at the integrator rate, n =
        ``round(duration * fs)`` times the decimation.
    rate : float
        The integrator rate ``fs * decimation`` [Hz].

    Examples
    --------
    >>> from synth.stiffness import rectangular_stiffness
    >>> pair = GearPair.paper()
    >>> x, rate = simulate_channels(pair, speed_rpm=600, duration=0.01, fs=10_000,
    ...                             channels=("ay_p", "theta_p"),
    ...                             stiffness=rectangular_stiffness(pair))
    >>> x.shape, round(rate)
    ((2, 900), 90000)
    """
    bad = [c for c in channels if c not in SIMULATED_CHANNELS]
    if bad:
        raise ValueError(
            f"unknown channel(s) {', '.join(map(repr, bad))}; choose from "
            f"{', '.join(SIMULATED_CHANNELS)}"
        )
    _check_sampling(fs, duration, None)
    model = build_model(
        pair,
        spall,
        speed_rpm=speed_rpm,
        duration=duration,
        fs=fs,
        conditions=Conditions.of(conditions, records),
        stiffness=stiffness,
    )
    q = model.decimation
    n = round(duration * fs) * q
    # the pinion angle is the recorded vibration u_p plus the prescribed angle
    out = run_model_channels(
        model,
        record_from=round(-model.t0 / model.step),
        channels=tuple("u_p" if c == "theta_p" else c for c in channels),
        n_rec=n,
    )
    rate = fs * q
    for j, c in enumerate(channels):
        if c == "theta_p":  # as the Response's: on the record's time grid
            out[j] += _k.prescribed_angle(model.par, 0.0, 1.0 / rate, n)
    return out, rate
