r"""Order domain: tach pulses, angular resampling, time-synchronous averaging.

The chain is: tach channel → :func:`tach_pulse_times` (one time per
revolution of the tach shaft) → :func:`angular_resample` (constant samples per
revolution of the *shaft under study*, via the speed ratio) → :func:`tsa` (the
average over revolutions) → :func:`regular_signal`, :func:`residual_signal`,
:func:`difference_signal` and :func:`mesh_band_signal` for the indicators in
:mod:`diagnose.indicators`.

Speed ratio convention: ``speed_ratio`` is the number of revolutions the shaft
under study makes per revolution of the reference (tach or ``rpm``) shaft. For
one mesh, with the tach on a shaft whose gear has :math:`Z_{ref}` teeth and the
shaft under study carrying :math:`Z` teeth, it is :math:`Z_{ref}/Z`
(:func:`speed_ratio`).

In a TSA of one revolution every DFT bin is an order: bin :math:`k` is order
:math:`k` (cycles per revolution), so the regular, residual and difference
signals are exact order-domain masks (no leakage, no window).

References
----------
.. [1] McFadden, P. D. (1987). A revised model for the extraction of periodic
   waveforms by time domain averaging. Mechanical Systems and Signal
   Processing, 1(1), 83-95. https://doi.org/10.1016/0888-3270(87)90085-9
.. [2] Lebold, M., McClintic, K., Campbell, R., Byington, C. and Maynard, K.
   (2000). Review of vibration analysis methods for gearbox diagnostics and
   prognostics. Proceedings of the 54th Meeting of the Society for Machinery
   Failure Prevention Technology, 623-634.
.. [3] Bonnardot, F., El Badaoui, M., Randall, R. B., Danière, J. and
   Guillet, F. (2005). Use of the acceleration signal of a gearbox in order to
   perform angular resampling (with limited speed fluctuation). Mechanical
   Systems and Signal Processing, 19(4), 766-785.
   https://doi.org/10.1016/j.ymssp.2004.05.001
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.interpolate
import scipy.ndimage
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from diagnose._validate import positive_number, signal_array
from diagnose.spectral import amplitude_spectrum, spectral_peak

__all__ = [
    "TSAResult",
    "angular_resample",
    "difference_signal",
    "mesh_band_signal",
    "refine_speed",
    "regular_signal",
    "residual_signal",
    "speed_ratio",
    "tach_pulse_times",
    "tsa",
]


def speed_ratio(teeth_reference: int, teeth_study: int) -> float:
    r"""Revolutions of the shaft under study per revolution of the reference shaft.

    Parameters
    ----------
    teeth_reference : int
        Teeth of the gear on the reference (tach) shaft, :math:`Z_{ref}`.
    teeth_study : int
        Teeth of the mating gear on the shaft under study, :math:`Z`.

    Returns
    -------
    float
        :math:`Z_{ref} / Z` [-] (equal mesh frequency on both sides).

    Examples
    --------
    >>> speed_ratio(32, 80)  # tach on the 32-tooth pinion, study the 80-tooth gear
    0.4
    """
    for v, name in ((teeth_reference, "teeth_reference"), (teeth_study, "teeth_study")):
        if not (isinstance(v, int | np.integer) and v >= 1):
            raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
    return teeth_reference / teeth_study


# --------------------------------------------------------------------------
# tach
# --------------------------------------------------------------------------
def tach_pulse_times(
    tach: ArrayLike,
    fs: float,
    *,
    threshold: float | None = None,
    hysteresis: float | None = None,
    pulses_per_rev: int = 1,
    repair: bool = True,
) -> NDArray[np.float64]:
    """Find the tach shaft's revolution times in a pulse (key-phasor) channel.

    A Schmitt trigger (``threshold ± hysteresis/2``) finds each rising edge;
    the edge time is where the signal crosses ``threshold`` between the two
    samples that bracket it, from the cubic through the four nearest samples
    (sub-sample accuracy: on a smooth edge rising 10-90 % over 3, 7 and 11
    samples the error is below 0.01, 1e-3 and 1e-4 samples).
    Pulses closer than half the median interval to the previous pulse are
    duplicates and are dropped; an interval close to ``m`` median intervals
    (``m >= 2``, within 25 %) is a run of ``m - 1`` missing pulses and is
    filled with evenly spaced times. Each repair is reported with a
    :class:`UserWarning`. Finally every ``pulses_per_rev``-th pulse, starting
    with the first, is kept.

    Parameters
    ----------
    tach : array_like, shape (n_samples,)
        Tach signal [V or any unit].
    fs : float
        Sampling rate [Hz].
    threshold : float, optional
        Trigger level [unit of tach]; default midway between the 1st and
        99th percentiles.
    hysteresis : float, optional
        Full width of the hysteresis band [unit of tach]; default 20 % of the
        1st-99th percentile range.
    pulses_per_rev : int, default 1
        Tach pulses per revolution of the tach shaft.
    repair : bool, default True
        Drop duplicate and fill missing pulses (see above); with False the
        raw edges are returned.

    Returns
    -------
    times : ndarray, shape (n_revolutions + 1,)
        Start time of each detected revolution [s], measured from the first
        sample (t = 0).
    """
    fs = positive_number(fs, "fs")
    x = np.asarray(tach, dtype=np.float64)
    if x.ndim != 1 or x.size < 4:
        raise ValueError(
            f"tach must be one channel of >= 4 samples, got shape {x.shape}"
        )
    if not np.all(np.isfinite(x)):
        raise ValueError("tach contains NaN or infinite values")
    if not (isinstance(pulses_per_rev, int | np.integer) and pulses_per_rev >= 1):
        raise ValueError(
            f"pulses_per_rev must be an integer >= 1, got {pulses_per_rev!r}"
        )
    p_lo, p_hi = np.percentile(x, [1.0, 99.0])
    span = p_hi - p_lo
    if threshold is None:
        if span <= 0:
            raise ValueError("tach signal is constant: no pulses to detect")
        threshold = 0.5 * (p_lo + p_hi)
    if hysteresis is None:
        hysteresis = 0.2 * span
    if hysteresis < 0:
        raise ValueError(f"hysteresis must be >= 0, got {hysteresis}")
    upper, lower = threshold + hysteresis / 2, threshold - hysteresis / 2
    idx = np.arange(x.size)
    # Schmitt trigger state: +1 after the last excursion above `upper`,
    # -1 after the last one below `lower` (forward fill of the events).
    event = np.where(x > upper, 1, np.where(x < lower, -1, 0))
    last = np.maximum.accumulate(np.where(event != 0, idx, -1))
    state = np.where(last >= 0, event[np.maximum(last, 0)], 0)
    rise = np.flatnonzero((state[1:] == 1) & (state[:-1] == -1)) + 1
    # last sample below the threshold before each rise, and linear crossing
    below = np.maximum.accumulate(np.where(x < threshold, idx, -1))
    j = below[rise]
    j = j[(j >= 0) & (j + 1 < x.size)]
    times = (j + _crossing(x, j, threshold)) / fs
    if times.size < 2:
        raise ValueError(
            f"found {times.size} tach pulse(s); need at least 2 "
            f"(threshold {threshold:.4g}, hysteresis {hysteresis:.4g})"
        )
    if repair:
        times = _repair_pulses(times)
    return times[::pulses_per_rev]


def _crossing(
    x: NDArray[np.float64], j: NDArray[np.intp], level: float
) -> NDArray[np.float64]:
    """Fraction u in [0, 1] where x crosses ``level`` between samples j and j+1.

    Linear interpolation, refined by Newton steps on the cubic through samples
    j-1 .. j+2 where those exist (twice as accurate as the straight line on a
    3-sample edge, about 100 times on a 10-sample edge).
    """
    x0, x1 = x[j], x[j + 1]
    u = np.clip((level - x0) / (x1 - x0), 0.0, 1.0)
    inner = (j >= 1) & (j + 2 < x.size)
    if not np.any(inner):
        return u
    ji = j[inner]
    xm, a, b, xp = x[ji - 1], x[ji], x[ji + 1], x[ji + 2]
    # Lagrange cubic on nodes -1, 0, 1, 2 written as c0 + c1 u + c2 u^2 + c3 u^3
    c0 = a
    c1 = -xm / 3 - a / 2 + b - xp / 6
    c2 = xm / 2 - a + b / 2
    c3 = -xm / 6 + a / 2 - b / 2 + xp / 6
    v = u[inner].copy()
    for _ in range(4):
        f = c0 + v * (c1 + v * (c2 + v * c3)) - level
        df = c1 + v * (2 * c2 + 3 * v * c3)
        step = np.divide(f, df, out=np.zeros_like(f), where=df > 0)
        v = np.clip(v - step, 0.0, 1.0)
    u[inner] = v
    return u


def _repair_pulses(times: NDArray[np.float64]) -> NDArray[np.float64]:
    period = float(np.median(np.diff(times)))
    kept = [times[0]]
    n_dup = 0
    for t in times[1:]:
        if t - kept[-1] < 0.5 * period:
            n_dup += 1
        else:
            kept.append(t)
    out = [kept[0]]
    n_fill = 0
    for t in kept[1:]:
        gap = (t - out[-1]) / period
        m = round(gap)
        if m >= 2 and abs(gap - m) < 0.25 * m:
            out.extend(out[-1] + (t - out[-1]) * np.arange(1, m) / m)
            n_fill += m - 1
        out.append(t)
    if n_dup:
        warnings.warn(
            f"dropped {n_dup} duplicate tach pulse(s)", UserWarning, stacklevel=3
        )
    if n_fill:
        warnings.warn(
            f"filled {n_fill} missing tach pulse(s)", UserWarning, stacklevel=3
        )
    return np.asarray(out)


# --------------------------------------------------------------------------
# resampling and averaging
# --------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class TSAResult:
    """Result of :func:`tsa`.

    Attributes
    ----------
    signal : ndarray, shape (..., samples_per_rev)
        Time-synchronous average over one revolution of the shaft under
        study, starting at its reference angle [unit of x].
    samples_per_rev : int
        Samples per revolution.
    n_revolutions : int
        Number of revolutions averaged; asynchronous content is reduced by
        ``1/sqrt(n_revolutions)`` in amplitude.
    rpm : float
        Mean speed of the shaft under study over the averaged revolutions
        [rev/min].
    start_times : ndarray, shape (n_revolutions,)
        Start time of each averaged revolution [s].
    """

    signal: NDArray[np.float64]
    samples_per_rev: int
    n_revolutions: int
    rpm: float
    start_times: NDArray[np.float64]

    @property
    def shaft_hz(self) -> float:
        """Mean rotation frequency of the shaft under study [Hz]."""
        return self.rpm / 60.0

    @property
    def angle(self) -> NDArray[np.float64]:
        """Shaft angle of each TSA sample, shape (samples_per_rev,) [rad]."""
        return 2 * np.pi * np.arange(self.samples_per_rev) / self.samples_per_rev


def _revolution_clock(
    n_samples: int,
    fs: float,
    pulse_times: ArrayLike | None,
    rpm: float | None,
    ratio: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Knots (revolutions of the shaft under study, time [s])."""
    if pulse_times is not None:
        tp = np.asarray(pulse_times, dtype=np.float64)
        if tp.ndim != 1 or tp.size < 2:
            raise ValueError("pulse_times must be 1-D with at least 2 pulses")
        if not np.all(np.isfinite(tp)) or np.any(np.diff(tp) <= 0):
            raise ValueError("pulse_times must be finite and strictly increasing")
        if tp[0] < 0 or tp[-1] > (n_samples - 1) / fs:
            raise ValueError(
                "pulse_times must lie within the record "
                f"[0, {(n_samples - 1) / fs:.6g}] s"
            )
        return ratio * np.arange(tp.size, dtype=np.float64), tp
    assert rpm is not None
    f_study = ratio * rpm / 60.0
    t_end = (n_samples - 1) / fs
    return np.array([0.0, f_study * t_end]), np.array([0.0, t_end])


def angular_resample(
    x: ArrayLike,
    fs: float,
    *,
    pulse_times: ArrayLike | None = None,
    rpm: float | None = None,
    samples_per_rev: int | None = None,
    speed_ratio: float = 1.0,
    anti_alias: bool = True,
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """Resample a signal to constant samples per revolution of the shaft under study.

    The angle of the shaft under study is known at the reference pulses
    (``speed_ratio`` revolutions per pulse) and interpolated between them by
    a cubic spline of time versus angle (a constant speed for ``rpm``). The
    signal is then read at equal angle steps by quintic B-spline
    interpolation (:func:`scipy.ndimage.map_coordinates`, ``order=5``; it
    passes through every sample, and reads a tone at 8 % of ``fs`` to about
    1e-5 of its amplitude) [3]_. When the angular sampling is slower than
    ``fs`` anywhere in the record, the signal is first low-pass filtered
    (zero-phase 8th-order Butterworth, applied forwards and backwards) at
    80 % of the angular Nyquist frequency at the slowest speed.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signal sampled uniformly in time [unit]; sample 0 is at t = 0.
    fs : float
        Sampling rate [Hz].
    pulse_times : array_like, shape (n_pulses,), optional
        One time per revolution of the reference shaft [s] (from
        :func:`tach_pulse_times`). Exactly one of ``pulse_times`` and
        ``rpm`` is given.
    rpm : float, optional
        Constant speed of the reference shaft [rev/min]; revolution 0 starts
        at t = 0.
    samples_per_rev : int, optional
        Samples per revolution of the shaft under study; default the power
        of two at or above ``fs`` divided by the slowest rotation frequency
        (no anti-alias filtering needed).
    speed_ratio : float, default 1.0
        Revolutions of the shaft under study per reference revolution
        (:func:`speed_ratio`).
    anti_alias : bool, default True
        Apply the low-pass filter described above when needed.

    Returns
    -------
    revs : ndarray, shape (..., n_revolutions, samples_per_rev)
        The signal over each complete revolution of the shaft under study.
    start_times : ndarray, shape (n_revolutions,)
        Start time of each revolution [s].
    samples_per_rev : int
        The samples per revolution used.
    """
    fs = positive_number(fs, "fs")
    arr = signal_array(x, min_len=4)
    ratio = positive_number(speed_ratio, "speed_ratio")
    if (pulse_times is None) == (rpm is None):
        raise ValueError("give exactly one of pulse_times and rpm")
    if rpm is not None:
        rpm = positive_number(rpm, "rpm")
    n = arr.shape[-1]
    knots_rev, knots_t = _revolution_clock(n, fs, pulse_times, rpm, ratio)
    if knots_rev.size >= 4:
        t_of_rev = scipy.interpolate.CubicSpline(knots_rev, knots_t)
        rev_of_t = scipy.interpolate.CubicSpline(knots_t, knots_rev)
        speed = rev_of_t.derivative()(np.linspace(knots_t[0], knots_t[-1], 1024))
    else:
        t_of_rev = scipy.interpolate.interp1d(knots_rev, knots_t)
        speed = np.diff(knots_rev) / np.diff(knots_t)
    f_min = float(np.min(speed))
    if f_min <= 0:
        raise ValueError("the shaft speed implied by pulse_times is not positive")
    if samples_per_rev is None:
        samples_per_rev = int(2 ** np.ceil(np.log2(fs / f_min)))
    if not (isinstance(samples_per_rev, int | np.integer) and samples_per_rev >= 8):
        raise ValueError(
            f"samples_per_rev must be an integer >= 8, got {samples_per_rev!r}"
        )
    spr = int(samples_per_rev)
    # revolution k is complete if its last sample, at angle k + 1 - 1/spr, is
    # inside the clock's span
    first = int(np.ceil(knots_rev[0] - 1e-9))
    last = int(np.floor(knots_rev[-1] + 1.0 / spr + 1e-9))
    n_revs = last - first
    if n_revs < 1:
        raise ValueError(
            "the record holds no complete revolution of the shaft under study"
        )
    angles = first + np.arange(n_revs * spr) / spr
    t_query = np.clip(t_of_rev(angles), 0.0, (n - 1) / fs)
    angular_nyquist = 0.5 * spr * f_min
    if anti_alias and angular_nyquist < 0.5 * fs:
        sos = scipy.signal.butter(
            8, 0.8 * angular_nyquist, btype="lowpass", fs=fs, output="sos"
        )
        arr = scipy.signal.sosfiltfilt(sos, arr, axis=-1)
    coords = (t_query * fs)[np.newaxis, :]  # fractional sample index
    flat = arr.reshape(-1, n)
    resampled = np.stack(
        [
            scipy.ndimage.map_coordinates(row, coords, order=5, mode="mirror")
            for row in flat
        ]
    )
    revs = resampled.reshape(*arr.shape[:-1], n_revs, spr)
    starts = t_of_rev(first + np.arange(n_revs).astype(float))
    return revs, np.asarray(starts, dtype=np.float64), spr


def refine_speed(
    x: ArrayLike,
    fs: float,
    *,
    nominal_rpm: float,
    n_teeth: int,
    harmonic: int = 1,
    search: float = 0.05,
    min_snr_db: float = 10.0,
) -> float:
    """Refine a nominal shaft speed on the mesh line of the spectrum.

    The largest line within ``±search`` (relative) of the nominal mesh
    harmonic ``harmonic * n_teeth * nominal_rpm / 60`` is read between bins
    (Hann window, :func:`diagnose.spectral.spectral_peak`), and the speed is
    that frequency divided by ``harmonic * n_teeth``. The line must stand
    ``min_snr_db`` above the local floor (the median amplitude within
    ``±2 search`` of the nominal frequency); otherwise the spectrum holds no
    mesh line to refine on (e.g. noise only), a ``UserWarning`` is issued and
    the nominal speed is returned unchanged.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signal [unit]; leading axes are averaged in the amplitude spectrum.
    fs : float
        Sampling rate [Hz].
    nominal_rpm : float
        Nominal speed of the shaft carrying ``n_teeth`` [rev/min].
    n_teeth : int
        Teeth on that shaft's gear (the mesh order).
    harmonic : int, default 1
        Mesh harmonic used (a higher one is more precise if it is clean).
    search : float, default 0.05
        Relative half-width of the search interval [-].
    min_snr_db : float, default 10.0
        Least height of the line above the local median floor [dB]. It is
        raised to ``10 log10(log2 N) + 3`` dB when the search interval holds
        ``N`` bins so many that the largest noise bin comes near it (white
        noise: about 8 dB for ``N`` = 100, 11 dB for ``N`` = 10^4).

    Returns
    -------
    float
        Refined speed [rev/min], or ``nominal_rpm`` if no line stands
        ``min_snr_db`` above the floor. Its resolution is about ``60 * fs /
        (n_samples * harmonic * n_teeth)`` times the interpolation error (a
        few percent of a bin for a clean line).
    """
    fs = positive_number(fs, "fs")
    nominal_rpm = positive_number(nominal_rpm, "nominal_rpm")
    if not (isinstance(n_teeth, int | np.integer) and n_teeth >= 1):
        raise ValueError(f"n_teeth must be an integer >= 1, got {n_teeth!r}")
    if not (isinstance(harmonic, int | np.integer) and harmonic >= 1):
        raise ValueError(f"harmonic must be an integer >= 1, got {harmonic!r}")
    if not 0 < search < 1:
        raise ValueError(f"search must be in (0, 1), got {search}")
    f_nom = harmonic * n_teeth * nominal_rpm / 60.0
    if f_nom * (1 - search) >= fs / 2:
        raise ValueError(
            f"nominal mesh harmonic {f_nom:.6g} Hz is above Nyquist {fs / 2:.6g} Hz"
        )
    rpm, snr_db, threshold_db = _refine_speed(
        signal_array(x, min_len=4),
        fs,
        f_nom=f_nom,
        order=harmonic * n_teeth,
        search=search,
        min_snr_db=min_snr_db,
    )
    if not snr_db >= threshold_db:
        warnings.warn(
            f"no mesh line near {f_nom:.6g} Hz: the largest is {snr_db:.3g} dB "
            f"above the local floor (< {threshold_db:.3g} dB); keeping the nominal "
            f"{nominal_rpm:.6g} rpm",
            UserWarning,
            stacklevel=2,
        )
        return float(nominal_rpm)
    return rpm


def _refine_speed(
    arr: NDArray[np.float64],
    fs: float,
    *,
    f_nom: float,
    order: int,
    search: float,
    min_snr_db: float,
) -> tuple[float, float, float]:
    """Speed [rpm] read on the line nearest ``f_nom``, its height and threshold.

    The height [dB] is the largest bin within ``±search`` of ``f_nom`` over
    the median of the bins within ``±2 search`` (inf on a zero floor). The
    threshold [dB] is ``min_snr_db``, raised to 3 dB above the expected
    largest of the ``N`` searched noise bins, ``10 log10(log2 N)`` (Rayleigh
    amplitudes exceed ``r`` times their median with probability ``2**-r**2``).
    """
    freq, amp = amplitude_spectrum(arr, fs, window="hann")
    amp = amp.reshape(-1, amp.shape[-1]).mean(axis=0)
    f_pk, _ = spectral_peak(freq, amp, [f_nom], search_hz=search * f_nom, window="hann")
    near = np.abs(freq - f_nom) <= search * f_nom
    local = np.abs(freq - f_nom) <= 2 * search * f_nom
    n_near = max(int(np.count_nonzero(near)), 2)
    threshold_db = max(min_snr_db, 10 * math.log10(math.log2(n_near)) + 3.0)
    peak = float(np.max(amp[near])) if np.any(near) else 0.0
    floor = float(np.median(amp[local])) if np.any(local) else 0.0
    if floor > 0:
        snr_db = 20 * math.log10(max(peak / floor, 1e-300))
    else:
        snr_db = math.inf if peak > 0 else -math.inf
    return float(60.0 * f_pk[0] / order), snr_db, threshold_db


def tsa(
    x: ArrayLike,
    fs: float,
    *,
    pulse_times: ArrayLike | None = None,
    rpm: float | None = None,
    nominal_rpm: float | None = None,
    n_teeth: int | None = None,
    samples_per_rev: int | None = None,
    speed_ratio: float = 1.0,
    n_revolutions: int | None = None,
    anti_alias: bool = True,
) -> TSAResult:
    """Time-synchronous average over revolutions of the shaft under study.

    The speed reference is one of: tach ``pulse_times`` (one per reference
    revolution), a constant ``rpm``, or a ``nominal_rpm`` refined on the
    mesh line of ``n_teeth`` (:func:`refine_speed`). The signal is resampled
    to constant angle (:func:`angular_resample`) and averaged over complete
    revolutions [1]_; content not synchronous with the shaft falls as
    ``1/sqrt(n_revolutions)``.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signal [unit]; sample 0 at t = 0.
    fs : float
        Sampling rate [Hz].
    pulse_times : array_like, shape (n_pulses,), optional
        Reference revolution times [s].
    rpm : float, optional
        Constant reference speed [rev/min].
    nominal_rpm : float, optional
        Nominal reference speed [rev/min], refined on the mesh line (needs
        ``n_teeth``).
    n_teeth : int, optional
        Teeth on the reference shaft's gear, for ``nominal_rpm``.
    samples_per_rev : int, optional
        See :func:`angular_resample`.
    speed_ratio : float, default 1.0
        Revolutions of the shaft under study per reference revolution
        (:func:`speed_ratio`).
    n_revolutions : int, optional
        Average only the first ``n_revolutions`` complete revolutions;
        default all.
    anti_alias : bool, default True
        See :func:`angular_resample`.

    Returns
    -------
    TSAResult
        The average, the samples per revolution, the count of revolutions
        averaged and the mean speed of the shaft under study.
    """
    fs = positive_number(fs, "fs")
    given = sum(v is not None for v in (pulse_times, rpm, nominal_rpm))
    if given != 1:
        raise ValueError("give exactly one of pulse_times, rpm and nominal_rpm")
    if nominal_rpm is not None:
        if n_teeth is None:
            raise ValueError("nominal_rpm needs n_teeth to locate the mesh line")
        rpm = refine_speed(x, fs, nominal_rpm=nominal_rpm, n_teeth=n_teeth)
    revs, starts, spr = angular_resample(
        x,
        fs,
        pulse_times=pulse_times,
        rpm=rpm,
        samples_per_rev=samples_per_rev,
        speed_ratio=speed_ratio,
        anti_alias=anti_alias,
    )
    n_avail = revs.shape[-2]
    if n_revolutions is not None:
        if not (isinstance(n_revolutions, int | np.integer) and n_revolutions >= 1):
            raise ValueError(
                f"n_revolutions must be an integer >= 1, got {n_revolutions!r}"
            )
        if n_revolutions > n_avail:
            raise ValueError(
                f"n_revolutions={n_revolutions} exceeds the {n_avail} "
                "complete revolutions"
            )
        n_avail = int(n_revolutions)
    revs = revs[..., :n_avail, :]
    starts = starts[:n_avail]
    if pulse_times is not None:
        knots_rev, knots_t = _revolution_clock(
            np.shape(x)[-1], fs, pulse_times, None, speed_ratio
        )
        t_end = np.interp(np.ceil(knots_rev[0] - 1e-9) + n_avail, knots_rev, knots_t)
        mean_rpm = 60.0 * n_avail / (t_end - starts[0])
    else:
        assert rpm is not None
        mean_rpm = rpm * speed_ratio
    return TSAResult(
        signal=revs.mean(axis=-2),
        samples_per_rev=spr,
        n_revolutions=n_avail,
        rpm=float(mean_rpm),
        start_times=starts,
    )


# --------------------------------------------------------------------------
# regular / residual / difference / mesh band
# --------------------------------------------------------------------------
def _mesh_orders(n_teeth: int | Sequence[int]) -> list[int]:
    msg = f"n_teeth must be an integer >= 1 or a sequence of them, got {n_teeth!r}"
    if isinstance(n_teeth, int | np.integer):
        teeth: list[object] = [n_teeth]
    elif isinstance(n_teeth, Sequence | np.ndarray) and not isinstance(n_teeth, str):
        teeth = list(n_teeth)
    else:
        raise ValueError(msg)
    if not teeth or not all(isinstance(z, int | np.integer) and z >= 1 for z in teeth):
        raise ValueError(msg)
    return [int(z) for z in teeth]  # type: ignore[call-overload]


def _order_mask(
    n: int,
    teeth: list[int],
    n_shaft_harmonics: int,
    n_mesh_harmonics: int | None,
    n_sidebands: int,
) -> NDArray[np.bool_]:
    n_orders = n // 2 + 1
    if not (isinstance(n_shaft_harmonics, int | np.integer) and n_shaft_harmonics >= 0):
        raise ValueError(
            f"n_shaft_harmonics must be an integer >= 0, got {n_shaft_harmonics!r}"
        )
    if not (isinstance(n_sidebands, int | np.integer) and n_sidebands >= 0):
        raise ValueError(f"n_sidebands must be an integer >= 0, got {n_sidebands!r}")
    if n_mesh_harmonics is not None and not (
        isinstance(n_mesh_harmonics, int | np.integer) and n_mesh_harmonics >= 1
    ):
        raise ValueError(
            f"n_mesh_harmonics must be an integer >= 1, got {n_mesh_harmonics!r}"
        )
    mask = np.zeros(n_orders, dtype=bool)
    mask[0] = True  # the mean belongs to the regular signal
    mask[1 : min(n_shaft_harmonics, n_orders - 1) + 1] = True
    for z in teeth:
        if z > n_orders - 1:
            raise ValueError(
                f"mesh order {z} is above the TSA's Nyquist order {n_orders - 1}; "
                "use more samples per revolution"
            )
        k_max = (n_orders - 1) // z
        if n_mesh_harmonics is not None:
            k_max = min(k_max, int(n_mesh_harmonics))
        for k in range(1, k_max + 1):
            lo, hi = k * z - n_sidebands, k * z + n_sidebands
            mask[max(lo, 0) : min(hi, n_orders - 1) + 1] = True
    return mask


def regular_signal(
    tsa_signal: ArrayLike,
    *,
    n_teeth: int | Sequence[int],
    n_shaft_harmonics: int = 3,
    n_mesh_harmonics: int | None = None,
    n_sidebands: int = 0,
) -> NDArray[np.float64]:
    """Regular signal: the shaft and mesh harmonics of a TSA.

    Keeps, in the order domain of one revolution, the mean, the shaft orders
    ``1..n_shaft_harmonics``, the mesh orders ``k * n_teeth`` for ``k = 1 ..
    n_mesh_harmonics`` and, if ``n_sidebands > 0``, the orders ``k * n_teeth
    ± 1..n_sidebands`` around each of them [2]_. ``regular + residual ==
    tsa`` for the same arguments with ``n_sidebands = 0``.

    Parameters
    ----------
    tsa_signal : array_like, shape (..., samples_per_rev)
        TSA over exactly one revolution [unit].
    n_teeth : int or sequence of int
        Teeth on the shaft's gear(s): the mesh order(s).
    n_shaft_harmonics : int, default 3
        Shaft orders kept (0 keeps none but the mean).
    n_mesh_harmonics : int, optional
        Mesh harmonics kept; default all up to the Nyquist order.
    n_sidebands : int, default 0
        Sideband orders kept on each side of every mesh harmonic.

    Returns
    -------
    regular : ndarray, shape (..., samples_per_rev)
        Regular signal [unit].
    """
    x = signal_array(tsa_signal, name="tsa_signal", min_len=4)
    mask = _order_mask(
        x.shape[-1],
        _mesh_orders(n_teeth),
        n_shaft_harmonics,
        n_mesh_harmonics,
        n_sidebands,
    )
    spec = np.fft.rfft(x, axis=-1)
    out: NDArray[np.float64] = np.fft.irfft(spec * mask, n=x.shape[-1], axis=-1)
    return out


def residual_signal(
    tsa_signal: ArrayLike,
    *,
    n_teeth: int | Sequence[int],
    n_shaft_harmonics: int = 3,
    n_mesh_harmonics: int | None = None,
) -> NDArray[np.float64]:
    """Residual signal: the TSA minus its shaft and mesh harmonics (and mean).

    Parameters
    ----------
    tsa_signal : array_like, shape (..., samples_per_rev)
        TSA over one revolution [unit].
    n_teeth, n_shaft_harmonics, n_mesh_harmonics
        As in :func:`regular_signal` (with ``n_sidebands = 0``).

    Returns
    -------
    residual : ndarray, shape (..., samples_per_rev)
        ``tsa_signal - regular_signal(..., n_sidebands=0)`` [unit].
    """
    x = signal_array(tsa_signal, name="tsa_signal", min_len=4)
    return x - regular_signal(
        x,
        n_teeth=n_teeth,
        n_shaft_harmonics=n_shaft_harmonics,
        n_mesh_harmonics=n_mesh_harmonics,
        n_sidebands=0,
    )


def difference_signal(
    tsa_signal: ArrayLike,
    *,
    n_teeth: int | Sequence[int],
    n_shaft_harmonics: int = 3,
    n_mesh_harmonics: int | None = None,
    n_sidebands: int = 1,
) -> NDArray[np.float64]:
    """Difference signal: the residual minus the first-order mesh sidebands.

    Lebold's convention [2]_: ``difference = tsa - regular(n_sidebands=1)``,
    i.e. the residual with the orders ``k * n_teeth ± 1`` also removed.

    Parameters
    ----------
    tsa_signal : array_like, shape (..., samples_per_rev)
        TSA over one revolution [unit].
    n_teeth, n_shaft_harmonics, n_mesh_harmonics
        As in :func:`regular_signal`.
    n_sidebands : int, default 1
        Sideband orders removed on each side of each mesh harmonic.

    Returns
    -------
    difference : ndarray, shape (..., samples_per_rev)
        Difference signal [unit].
    """
    x = signal_array(tsa_signal, name="tsa_signal", min_len=4)
    return x - regular_signal(
        x,
        n_teeth=n_teeth,
        n_shaft_harmonics=n_shaft_harmonics,
        n_mesh_harmonics=n_mesh_harmonics,
        n_sidebands=n_sidebands,
    )


def mesh_band_signal(
    tsa_signal: ArrayLike,
    *,
    n_teeth: int,
    harmonic: int | None = None,
    half_width: int | None = None,
) -> NDArray[np.float64]:
    """Band-passed mesh signal ``b`` for NB4: sidebands of one mesh harmonic.

    Keeps the orders ``k * n_teeth ± 1..half_width`` of the TSA and removes
    everything else, including the mesh line ``k * n_teeth`` itself.

    Parameters
    ----------
    tsa_signal : array_like, shape (..., samples_per_rev)
        TSA over one revolution [unit].
    n_teeth : int
        Mesh order.
    harmonic : int, optional
        Mesh harmonic ``k``; default the one with the largest amplitude
        (taken over all leading axes together).
    half_width : int, optional
        Sideband orders kept on each side; default ``n_teeth // 2 - 1`` (at
        least 1), so that neighbouring harmonics' bands do not touch.

    Returns
    -------
    b : ndarray, shape (..., samples_per_rev)
        Band-passed signal [unit].
    """
    x = signal_array(tsa_signal, name="tsa_signal", min_len=4)
    (z,) = _mesh_orders(n_teeth)
    n = x.shape[-1]
    n_orders = n // 2 + 1
    k_max = (n_orders - 1) // z
    if k_max < 1:
        raise ValueError(
            f"mesh order {z} is above the TSA's Nyquist order {n_orders - 1}"
        )
    spec = np.fft.rfft(x, axis=-1)
    if harmonic is None:
        power = np.sum(np.abs(spec.reshape(-1, n_orders)) ** 2, axis=0)
        harmonic = int(np.argmax(power[z * np.arange(1, k_max + 1)])) + 1
    if not (isinstance(harmonic, int | np.integer) and 1 <= harmonic <= k_max):
        raise ValueError(
            f"harmonic must be an integer in [1, {k_max}], got {harmonic!r}"
        )
    if half_width is None:
        half_width = max(1, z // 2 - 1)
    if not (isinstance(half_width, int | np.integer) and half_width >= 1):
        raise ValueError(f"half_width must be an integer >= 1, got {half_width!r}")
    c = harmonic * z
    mask = np.zeros(n_orders, dtype=bool)
    mask[max(1, c - half_width) : min(n_orders, c + half_width + 1)] = True
    mask[c] = False
    out: NDArray[np.float64] = np.fft.irfft(spec * mask, n=n, axis=-1)
    return out
