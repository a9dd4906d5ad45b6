r"""The physics-derived gear-fault detector: the baseline every model must beat.

:class:`PhysicsDetector` is a scikit-learn estimator over a per-shaft score
computed from the tooth counts and the speed alone, with nothing learned but
the healthy level:

* ``statistic="sidebands"`` (default): the score of
  :func:`diagnose.fault_score.physics_score` (sideband and envelope evidence
  of a localized tooth fault);
* ``statistic="localisation"``: the localisation ratio of each shaft's TSA
  difference signal (:func:`diagnose.localisation.localisation`) in dB, the
  history-free statistic that separated spalled from healthy runs best in
  the detectability study (``docs/detectability.md``).

It is calibrated on healthy signals only. With ``false_alarm`` set, the
threshold is set for that false-alarm rate by the order-statistic rule of
:mod:`diagnose.thresholds` on the largest standardised component (shafts,
and channels of 3-D input), and ``fit`` refuses too few healthy runs for the
rate; without it (the default, kept for the detector's earlier behaviour) a
component is flagged ``n_std`` healthy standard deviations above its healthy
mean, a rule that states no false-alarm rate. The shaft whose score rises
furthest (in healthy standard deviations) is the suspect.

How the speed reaches the estimator is described in :mod:`diagnose.features`
(``rpm`` a number, or ``"column"``: the last column of ``X`` holds each
signal's nominal pinion speed; :func:`split_speed_column`). With 3-D input
and a ``tach`` row (:mod:`diagnose.channels`), every run is resampled to the
shafts' angles from its tach edges first, and the score is read in orders
(:func:`tracked_scores`).

The score itself, :data:`SHAFTS`, :class:`PhysicsScore` and
:func:`gear_frequencies` live in :mod:`diagnose.fault_score` and are also
importable from here.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted, validate_data

from diagnose._validate import integer, positive_number, tooth_count
from diagnose.channels import ChannelLayout, run_layout
from diagnose.fault_score import SHAFTS, PhysicsScore, gear_frequencies, physics_score
from diagnose.localisation import localisation
from diagnose.speed import refine_frequencies
from diagnose.synchronous import Revolutions, shaft_revolutions, synchronous_signals
from diagnose.tach import tach_pulse_times
from diagnose.thresholds import Calibration, calibrate
from diagnose.tsa import tsa
from diagnose.tsa_signals import difference_signal

__all__ = [
    "SHAFTS",
    "STATISTICS",
    "PhysicsDetector",
    "PhysicsScore",
    "gear_frequencies",
    "physics_score",
    "split_speed_column",
    "track_shafts",
    "tracked_scores",
]

#: The statistics :class:`PhysicsDetector` can threshold.
STATISTICS = ("sidebands", "localisation")


def split_speed_column(
    X: NDArray[np.float64], rpm: float | str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Separate the signals from their nominal pinion speeds.

    Parameters
    ----------
    X : ndarray, shape (n_signals, n_samples) or (n_signals, n_samples + 1)
        Signals; with ``rpm="column"`` the last column is each signal's
        nominal pinion speed [rpm].
    rpm : float or "column"
        One nominal pinion speed for every signal [rpm], or ``"column"``.

    Returns
    -------
    signals : ndarray, shape (n_signals, n_samples)
    rpm : ndarray, shape (n_signals,)
        Nominal pinion speed of each signal [rpm].
    """
    if isinstance(rpm, str):
        if rpm != "column":
            raise ValueError(f"rpm must be a positive number or 'column', got {rpm!r}")
        if X.shape[1] < 3:
            raise ValueError(
                f"with rpm='column', X needs >= 2 samples plus the speed column, "
                f"got {X.shape[1]} feature(s)"
            )
        signals, speeds = X[:, :-1], X[:, -1].copy()
        bad = np.flatnonzero(~((speeds > 0) & np.isfinite(speeds)))
        if bad.size:
            raise ValueError(
                f"speed column (last column of X) must hold pinion speeds > 0 rpm; "
                f"row {bad[0]} has {speeds[bad[0]]!r}"
            )
        return signals, speeds
    if isinstance(rpm, bool) or not isinstance(rpm, (int, float, np.number)):
        raise ValueError(f"rpm must be a positive number or 'column', got {rpm!r}")
    if not (np.isfinite(rpm) and rpm > 0):
        raise ValueError(f"rpm must be a positive number or 'column', got {rpm!r}")
    if X.shape[1] < 2:
        raise ValueError(
            f"signals need at least 2 samples, got {X.shape[1]} feature(s)"
        )
    return X, np.full(X.shape[0], float(rpm))


def track_shafts(
    x: ArrayLike,
    tach: ArrayLike,
    fs: float,
    *,
    z_pinion: int,
    z_gear: int,
    pulses_per_rev: int = 1,
    gear: bool = True,
) -> tuple[Revolutions, Revolutions | None]:
    """Resample one run's channels to the pinion's and the gear's angle.

    Parameters
    ----------
    x : array_like, shape (n_channels, n_samples)
        Accelerometer channels of one run [unit].
    tach : array_like, shape (n_samples,)
        Its tach channel, ``pulses_per_rev`` pulses per pinion revolution [V].
    fs : float
        Sampling rate [Hz].
    z_pinion, z_gear : int
        Tooth counts [-].
    pulses_per_rev : int, default 1
        Tach pulses per pinion revolution [-].
    gear : bool, default True
        Also resample to the gear's angle (``speed_ratio = z_pinion /
        z_gear``); False returns None in its place.

    Returns
    -------
    (Revolutions, Revolutions or None)
        Pinion and gear revolutions (:func:`diagnose.synchronous.shaft_revolutions`).
    """
    pulses = tach_pulse_times(tach, fs, pulses_per_rev=pulses_per_rev)
    pin = shaft_revolutions(x, fs, pulse_times=pulses)
    if not gear:
        return pin, None
    ratio = tooth_count(z_pinion, "z_pinion") / tooth_count(z_gear, "z_gear")
    return pin, shaft_revolutions(x, fs, pulse_times=pulses, speed_ratio=ratio)


def tracked_scores(
    pinion: Revolutions,
    gear: Revolutions | None,
    *,
    statistic: str,
    z_pinion: int,
    z_gear: int,
    **score_options: Any,
) -> NDArray[np.float64]:
    """Per-shaft scores of one order-tracked run, shape (..., 2) [dB].

    Parameters
    ----------
    pinion, gear : Revolutions
        The run's channels at constant pinion and gear angle
        (:func:`track_shafts`); ``gear`` is only needed for
        ``"localisation"``.
    statistic : {"sidebands", "localisation"}
        ``"sidebands"``: :func:`physics_score` of the pinion-angle signal,
        read in pinion orders (``fs`` = samples per revolution, pinion rate
        1). ``"localisation"``: 10 log10 of the localisation ratio of each
        shaft's TSA difference signal (two tooth pitches of that shaft).
    z_pinion, z_gear : int
        Tooth counts [-].
    **score_options
        Passed to :func:`physics_score` (``n_sidebands``, ...).

    Returns
    -------
    ndarray, shape (..., 2)
        Over :data:`SHAFTS`; the leading axes are the channels'.
    """
    if statistic == "sidebands":
        ps = physics_score(
            pinion.angle_signal(),
            float(pinion.samples_per_rev),
            pinion_hz=1.0,
            z_pinion=z_pinion,
            z_gear=z_gear,
            **score_options,
        )
        return ps.score_db
    if statistic != "localisation":
        raise ValueError(f"statistic must be one of {STATISTICS}, got {statistic!r}")
    if gear is None:
        raise ValueError("the localisation statistic needs the gear revolutions too")
    out = []
    for revs, z in ((pinion, z_pinion), (gear, z_gear)):
        sync = synchronous_signals(revs.revs, n_teeth=z)
        out.append(localisation(sync.difference, n_teeth=z).ratio_db)
    return np.stack(out, axis=-1)


def _constant_speed_localisation(
    x: NDArray[np.float64], fs: float, pinion_hz: NDArray[np.float64], zp: int, zg: int
) -> NDArray[np.float64]:
    """Localisation [dB] of each shaft's TSA at a known constant speed, (n, 2)."""
    out = np.full((x.shape[0], 2), np.nan)
    for i, row in enumerate(x):
        for j, (ratio, z) in enumerate(((1.0, zp), (zp / zg, zg))):
            result = tsa(row, fs, rpm=60.0 * pinion_hz[i], speed_ratio=ratio)
            sig = result.signal - result.signal.mean()
            d = difference_signal(sig, n_teeth=z)
            out[i, j] = localisation(d, n_teeth=z).ratio_db
    return out


class PhysicsDetector(BaseEstimator):
    """Physics-derived detector of a localized tooth fault, calibrated on healthy data.

    ``fit`` sees healthy signals only and learns, per shaft (and channel of
    3-D input), the mean and the standard deviation of the score. A signal's
    statistic is its largest standardised score ``(score - mean) / std``; it
    is flagged when that exceeds ``z_threshold_``: the value that
    ``false_alarm`` of healthy runs exceed (order-statistic rule,
    :mod:`diagnose.thresholds`), or ``n_std`` without ``false_alarm``. The
    suspect shaft is the one whose score is the most standard deviations
    above its healthy mean.

    Parameters
    ----------
    fs : float, default 10000.0
        Sampling frequency [Hz].
    z_pinion, z_gear : int, default 27, 31
        Tooth counts [-].
    rpm : float or "column", default 600.0
        Nominal pinion speed of every signal [rpm], or ``"column"``: the last
        column of ``X`` holds each signal's nominal pinion speed [rpm]
        (dataset runs differ in speed). Either way the speed is refined on
        each signal's mesh line within ``speed_tolerance``. Not used with a
        tach.
    speed_tolerance : float, default 0.02
        Relative search half-width for the refinement; 0 uses the nominal
        speed as given (e.g. from a tach) [-].
    n_std : float, default 3.0
        Threshold in healthy standard deviations above the healthy mean,
        used only when ``false_alarm`` is None [-].
    n_sidebands, n_envelope_lines, n_harmonics, line_tolerance
        Passed to :func:`physics_score`.
    statistic : {"sidebands", "localisation"}, default "sidebands"
        The score thresholded (module docstring).
    false_alarm : float, optional
        False-alarm rate the threshold is set for [-]; ``fit`` then needs at
        least :func:`diagnose.thresholds.min_healthy_runs` healthy signals
        (19 for 0.05, 99 for 0.01).
    channels, tach, pulses_per_rev
        The 3-D input contract (:mod:`diagnose.channels`): row names, the
        tach row (index or name, or None), tach pulses per pinion revolution.

    Attributes
    ----------
    n_features_in_ : int
        Columns of ``X`` seen in :meth:`fit` (channels per run for 3-D input).
    healthy_mean_, healthy_std_ : ndarray, shape (2,) or (n_accelerometers, 2)
        Per-shaft mean and sample standard deviation (ddof=1) of the healthy
        scores [dB], in the order of :data:`SHAFTS`.
    z_threshold_ : float
        Threshold on the largest standardised score [healthy std].
    threshold_ : ndarray, like ``healthy_mean_``
        ``healthy_mean_ + z_threshold_ * healthy_std_`` [dB].
    n_healthy_ : int
        Healthy signals used.
    channel_names_ : tuple of str or None
        Accelerometer channels of 3-D input (None for 2-D).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = rng.normal(size=(6, 4000))
    >>> det = PhysicsDetector(fs=4000.0, z_pinion=20, z_gear=30, rpm=1200.0).fit(X)
    >>> det.predict(X).shape
    (6,)
    >>> det = det.set_params(false_alarm=0.05)
    >>> det.fit(X)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: 6 healthy runs cannot calibrate a false-alarm rate of 0.05: need ...
    """

    def __init__(
        self,
        fs: float = 10_000.0,
        z_pinion: int = 27,
        z_gear: int = 31,
        rpm: float | str = 600.0,
        speed_tolerance: float = 0.02,
        n_std: float = 3.0,
        n_sidebands: int | None = None,
        n_envelope_lines: int = 10,
        n_harmonics: int | None = None,
        line_tolerance: float = 0.0,
        statistic: str = "sidebands",
        false_alarm: float | None = None,
        channels: Sequence[str] | None = None,
        tach: int | str | None = None,
        pulses_per_rev: int = 1,
    ) -> None:
        self.fs = fs
        self.z_pinion = z_pinion
        self.z_gear = z_gear
        self.rpm = rpm
        self.speed_tolerance = speed_tolerance
        self.n_std = n_std
        self.n_sidebands = n_sidebands
        self.n_envelope_lines = n_envelope_lines
        self.n_harmonics = n_harmonics
        self.line_tolerance = line_tolerance
        self.statistic = statistic
        self.false_alarm = false_alarm
        self.channels = channels
        self.tach = tach
        self.pulses_per_rev = pulses_per_rev

    def fit(self, X: ArrayLike, y: object = None) -> PhysicsDetector:
        """Learn the healthy baseline from healthy signals only.

        Parameters
        ----------
        X : array_like, shape (n_signals, n_samples[+1]) or 3-D
            Healthy signals (plus the speed column if ``rpm="column"``), or
            runs of several channels (n_runs, n_channels, n_samples).
        y : ignored
            Present for API consistency; labels are never used, so a fault
            cannot leak into the threshold.

        Returns
        -------
        self
        """
        X = validate_data(self, X, dtype=np.float64, allow_nd=True)
        if not (np.isfinite(self.n_std) and self.n_std >= 0):
            raise ValueError(f"n_std must be >= 0, got {self.n_std!r}")
        if X.shape[0] < 2:
            raise ValueError(
                f"the healthy baseline needs at least 2 signals, got "
                f"{X.shape[0]} sample(s); n_samples=1 gives no spread"
            )
        self.channel_names_ = self._layout(X).names if X.ndim == 3 else None
        cal = calibrate(
            self._scores(X), false_alarm=self.false_alarm, n_std=float(self.n_std)
        )
        self.calibration_ = cal
        self.healthy_mean_ = cal.mean
        self.healthy_std_ = cal.std
        self.z_threshold_ = cal.z_threshold
        self.threshold_ = cal.threshold
        self.n_healthy_ = int(X.shape[0])
        return self

    def score_shafts(self, X: ArrayLike) -> NDArray[np.float64]:
        """Uncalibrated per-shaft scores [dB], shape (n_signals, [n_channels,] 2)."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False, allow_nd=True)
        return self._scores(X)

    def evidence(self, X: ArrayLike) -> PhysicsScore:
        """Full :class:`PhysicsScore` (fractions, speeds) of each 2-D signal."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        return self._evidence(X)

    def exceedance(self, X: ArrayLike) -> NDArray[np.float64]:
        """Per-component ``(score - threshold) / healthy_std``, like the scores."""
        z = self.standard_scores(self.score_shafts(X))
        ex: NDArray[np.float64] = z - self.z_threshold_
        return ex

    def decision_function(self, X: ArrayLike) -> NDArray[np.float64]:
        """Largest per-component exceedance; > 0 flags a fault [healthy std]."""
        ex = self.exceedance(X)
        out: NDArray[np.float64] = ex.reshape(ex.shape[0], -1).max(axis=1)
        return out

    def predict(self, X: ArrayLike) -> NDArray[np.int64]:
        """1 where a localized fault is flagged, 0 where the signal looks healthy."""
        return (self.decision_function(X) > 0).astype(np.int64)

    def suspect_shaft(self, X: ArrayLike) -> NDArray[np.str_]:
        """Name (from :data:`SHAFTS`) of the shaft most above its healthy mean."""
        z = self.standard_scores(self.score_shafts(X))
        if z.ndim == 3:
            z = z.max(axis=1)  # the channel that shows each shaft best
        return np.asarray(SHAFTS)[np.argmax(z, axis=-1)]

    def standard_scores(self, scores: ArrayLike) -> NDArray[np.float64]:
        """Per-shaft ``(score - healthy_mean_) / healthy_std_`` of given scores.

        Parameters
        ----------
        scores : array_like, shape (..., 2) or (..., n_channels, 2)
            Per-shaft scores [dB] (:meth:`score_shafts`, or the ``score_db``
            of a :class:`PhysicsScore` of signals of the fitted length).

        Returns
        -------
        ndarray, same shape
            Healthy standard deviations above the healthy mean [-]; the
            suspect shaft is the one with the largest value.
        """
        check_is_fitted(self)
        cal: Calibration = self.calibration_
        return cal.standard(scores)

    def _layout(self, X: NDArray[np.float64]) -> ChannelLayout:
        return run_layout(
            X.shape, self.channels, self.tach, self.rpm, two_d="(n_signals, n_samples)"
        )

    def _check_params(self) -> None:
        positive_number(self.fs, "fs")
        tooth_count(self.z_pinion, "z_pinion")
        tooth_count(self.z_gear, "z_gear")
        integer(self.pulses_per_rev, "pulses_per_rev", minimum=1)
        if self.statistic not in STATISTICS:
            raise ValueError(
                f"statistic must be one of {STATISTICS}, got {self.statistic!r}"
            )

    def _score_options(self) -> dict[str, Any]:
        return {
            "n_harmonics": self.n_harmonics,
            "n_sidebands": self.n_sidebands,
            "n_envelope_lines": self.n_envelope_lines,
            "line_tolerance": self.line_tolerance,
        }

    def _scores(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return the statistic's scores of validated input, (n, [C,] 2)."""
        self._check_params()
        if X.ndim == 2:
            if self.channel_names_ is not None:
                raise ValueError("fitted on 3-D input (runs, channels, samples)")
            return self._flat_scores(X)
        lay = self._layout(X)
        if lay.names != self.channel_names_:
            raise ValueError(
                f"X has channels {lay.names}, fitted on {self.channel_names_}"
            )
        acc = X[:, list(lay.accelerometers), :]
        n_runs, n_ch, n = acc.shape
        if lay.tach is None:
            return self._flat_scores(acc.reshape(n_runs * n_ch, n)).reshape(
                n_runs, n_ch, 2
            )
        zp, zg = int(self.z_pinion), int(self.z_gear)
        out = np.empty((n_runs, n_ch, 2))
        for i in range(n_runs):
            pin, gear = track_shafts(
                acc[i], X[i, lay.tach], float(self.fs), z_pinion=zp, z_gear=zg,
                pulses_per_rev=self.pulses_per_rev,
                gear=self.statistic == "localisation",
            )  # fmt: skip
            out[i] = tracked_scores(
                pin, gear, statistic=self.statistic, z_pinion=zp, z_gear=zg,
                **(self._score_options() if self.statistic == "sidebands" else {}),
            )  # fmt: skip
        return out

    def _flat_scores(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        """Scores of one-channel signals at a nominal (refined) speed, (n, 2)."""
        if self.statistic == "sidebands":
            return self._evidence(X).score_db
        signals, rpm = split_speed_column(X, self.rpm)
        fs = positive_number(self.fs, "fs")
        pinion_hz = refine_frequencies(
            signals, fs, nominal_hz=rpm / 60.0, n_teeth=self.z_pinion,
            speed_tolerance=self.speed_tolerance,
        )  # fmt: skip
        return _constant_speed_localisation(
            signals, fs, pinion_hz, int(self.z_pinion), int(self.z_gear)
        )

    def _evidence(self, X: NDArray[np.float64]) -> PhysicsScore:
        signals, rpm = split_speed_column(X, self.rpm)
        fs = positive_number(self.fs, "fs")
        tooth_count(self.z_pinion, "z_pinion")
        tooth_count(self.z_gear, "z_gear")
        pinion_hz = refine_frequencies(
            signals, fs, nominal_hz=rpm / 60.0, n_teeth=self.z_pinion,
            speed_tolerance=self.speed_tolerance,
        )  # fmt: skip
        return physics_score(
            signals, fs, pinion_hz=pinion_hz, z_pinion=self.z_pinion,
            z_gear=self.z_gear, **self._score_options(),
        )  # fmt: skip
