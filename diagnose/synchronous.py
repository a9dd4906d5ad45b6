r"""Computed order tracking of multi-channel records, and their synchronous signals.

The order-domain chain of a record with a tach channel, for every
accelerometer channel at once:

1. :func:`shaft_revolutions`: the tach edges (:func:`diagnose.tach.tach_pulse_times`)
   give the reference shaft's angle at each pulse, and each channel is read at
   equal angle steps of the shaft under study (:func:`diagnose.tsa.angular_resample`:
   cubic time-of-angle spline, quintic B-spline reading). The result is one
   row of ``samples_per_rev`` samples per complete revolution, whatever the
   speed did during the record (ramps, fluctuations).
2. :func:`synchronous_signals`: the time-synchronous average (TSA) over those
   revolutions, its Lebold difference and residual signals
   (:mod:`diagnose.tsa_signals`), and the variance of the average's
   *asynchronous* part estimated from the revolution-to-revolution scatter
   (McFadden's :math:`1/R` law [1]_): sensor noise, gear-rate content seen from
   the pinion, anything not locked to the shaft. A monitored comparison
   normalises by it (:mod:`diagnose.localisation`).

Every step is linear in the signal (the angle grid depends on the tach only),
so the revolutions of a record plus noise are the record's revolutions plus
the noise's: :mod:`diagnose.detectability` uses that to add many noise draws
to one noise-free simulation.

Conventions: ``docs/signal_processing.md`` (order analysis; TSA-derived
signals).

References
----------
.. [1] McFadden, P. D. (1987). A revised model for the extraction of periodic
   waveforms by time domain averaging. Mechanical Systems and Signal
   Processing, 1(1), 83-95. https://doi.org/10.1016/0888-3270(87)90085-9
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from diagnose._validate import integer, positive_number, tooth_count
from diagnose.tsa import angular_resample
from diagnose.tsa_signals import difference_signal, residual_signal

__all__ = [
    "Revolutions",
    "SynchronousSignals",
    "shaft_revolutions",
    "synchronous_signals",
]


@dataclass(frozen=True, slots=True)
class Revolutions:
    """Channels read at constant angle of one shaft (:func:`shaft_revolutions`).

    Attributes
    ----------
    revs : ndarray, shape (..., n_revolutions, samples_per_rev)
        One row per complete revolution, starting at the shaft's reference
        angle [unit of the signal].
    start_times : ndarray, shape (n_revolutions,)
        Start of each revolution [s].
    samples_per_rev : int
        Samples per revolution [-].
    rpm : float
        Mean speed of the shaft over the revolutions [rev/min].
    """

    revs: NDArray[np.float64]
    start_times: NDArray[np.float64]
    samples_per_rev: int
    rpm: float

    @property
    def n_revolutions(self) -> int:
        """Complete revolutions [-]."""
        return int(self.revs.shape[-2])

    def angle_signal(self) -> NDArray[np.float64]:
        """Return the revolutions end to end, (..., n_revolutions * samples_per_rev).

        A signal sampled at constant shaft angle: pass ``samples_per_rev`` as
        the sampling rate and 1 as the shaft rate to any spectral function,
        and frequencies read in orders of this shaft.
        """
        r = self.revs
        return r.reshape(*r.shape[:-2], r.shape[-2] * r.shape[-1])


def shaft_revolutions(
    x: ArrayLike,
    fs: float,
    *,
    pulse_times: ArrayLike,
    speed_ratio: float = 1.0,
    samples_per_rev: int | None = None,
) -> Revolutions:
    """Resample channels to constant angle of a shaft from tach pulse times.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Channels sampled uniformly in time [unit]; sample 0 at t = 0.
    fs : float
        Sampling rate [Hz].
    pulse_times : array_like, shape (n_pulses,)
        One time per reference-shaft revolution [s]
        (:func:`diagnose.tach.tach_pulse_times`).
    speed_ratio : float, default 1.0
        Revolutions of the shaft under study per reference revolution
        (``z_pinion / z_gear`` for the gear when the tach is on the pinion).
    samples_per_rev : int, optional
        Default: the power of two at or above ``fs`` / slowest rotation
        frequency (no anti-alias filter needed).

    Returns
    -------
    Revolutions
    """
    fs = positive_number(fs, "fs")
    revs, starts, spr = angular_resample(
        x,
        fs,
        pulse_times=pulse_times,
        samples_per_rev=samples_per_rev,
        speed_ratio=speed_ratio,
    )
    tp = np.asarray(pulse_times, dtype=np.float64)
    n_rev = revs.shape[-2]
    # the shaft under study has turned speed_ratio * k revolutions at pulse k;
    # the last complete revolution ends where it has turned n_rev
    end = np.interp(n_rev, speed_ratio * np.arange(tp.size), tp)
    rpm = 60.0 * n_rev / (end - starts[0])
    return Revolutions(revs, starts, spr, float(rpm))


@dataclass(frozen=True, slots=True)
class SynchronousSignals:
    """TSA-derived signals of several channels (:func:`synchronous_signals`).

    Attributes
    ----------
    tsa : ndarray, shape (..., samples_per_rev)
        Time-synchronous average, mean removed [unit].
    difference, residual : ndarray, shape (..., samples_per_rev)
        Lebold's difference signal and the residual of the TSA
        (``docs/signal_processing.md``) [unit].
    difference_noise : ndarray, shape (...)
        Expected mean square of the asynchronous part left in
        ``difference``: the revolution-to-revolution variance of the
        difference-masked revolutions, averaged over angle, divided by the
        number of revolutions [unit^2]; NaN with one revolution.
    n_revolutions : int
        Revolutions averaged [-].
    n_teeth : int
        Mesh order of the shaft (its tooth count) [-].
    """

    tsa: NDArray[np.float64]
    difference: NDArray[np.float64]
    residual: NDArray[np.float64]
    difference_noise: NDArray[np.float64]
    n_revolutions: int
    n_teeth: int


def synchronous_signals(
    revs: ArrayLike,
    *,
    n_teeth: int,
    n_shaft_harmonics: int = 3,
    n_sidebands: int = 1,
) -> SynchronousSignals:
    r"""TSA, difference and residual signals of revolutions, with the TSA's noise.

    Parameters
    ----------
    revs : array_like, shape (..., n_revolutions, samples_per_rev)
        Revolutions of the shaft under study (:attr:`Revolutions.revs`).
    n_teeth : int
        Teeth of that shaft's gear: its mesh order [-].
    n_shaft_harmonics : int, default 3
        Shaft orders removed with the regular signal [-].
    n_sidebands : int, default 1
        Sideband orders around each mesh harmonic removed from the
        difference signal [-] (Lebold's convention: 1).

    Returns
    -------
    SynchronousSignals

    Notes
    -----
    With :math:`D_r(\theta)` the difference-masked revolution :math:`r` of
    :math:`R`, the asynchronous variance left in their mean is estimated as

    .. math::
        \sigma^2_{\bar d} = \frac{1}{R} \cdot \frac{1}{N}\sum_\theta
        \frac{1}{R - 1}\sum_r \big(D_r(\theta) - \bar D(\theta)\big)^2,

    McFadden's :math:`1/R` reduction [1]_ of the per-revolution scatter (the
    masks are linear, so the mask of the mean is the mean of the masks).
    """
    z = tooth_count(n_teeth, "n_teeth")
    integer(n_shaft_harmonics, "n_shaft_harmonics", minimum=0)
    integer(n_sidebands, "n_sidebands", minimum=0)
    r = np.asarray(revs, dtype=np.float64)
    if r.ndim < 2:
        raise ValueError(
            f"revs must have shape (..., n_revolutions, samples_per_rev), got {r.shape}"
        )
    n_rev = r.shape[-2]
    if n_rev < 1:
        raise ValueError("revs holds no revolution")
    masked = difference_signal(
        r, n_teeth=z, n_shaft_harmonics=n_shaft_harmonics, n_sidebands=n_sidebands
    )
    avg = r.mean(axis=-2)
    avg = avg - avg.mean(axis=-1, keepdims=True)
    diff = masked.mean(axis=-2)
    resid = residual_signal(avg, n_teeth=z, n_shaft_harmonics=n_shaft_harmonics)
    if n_rev >= 2:
        noise = masked.var(axis=-2, ddof=1).mean(axis=-1) / n_rev
    else:
        noise = np.full(avg.shape[:-1], np.nan)
    return SynchronousSignals(avg, diff, resid, np.asarray(noise), n_rev, z)
