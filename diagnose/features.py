r"""Named gear-condition features of vibration signals, as a scikit-learn transformer.

:class:`GearFeatures` maps signals of shape ``(n_signals, n_samples)`` to the
feature matrix ``(n_signals, n_features)`` whose columns are
:data:`FEATURE_NAMES`:

=====================================  =========================================
name                                   meaning (unit)
=====================================  =========================================
``rms``                                RMS of the mean-removed signal [unit]
``kurtosis``                           Pearson kurtosis of the signal [-]
``crest_factor``                       max \|x\| / RMS, mean removed [-]
``mesh_power_fraction``                mesh-harmonic power / variance [-]
``{shaft}_sideband_fraction``          sideband-family power / variance [-]
``{shaft}_envelope_fraction``          envelope comb power / envelope var. [-]
``{shaft}_physics_score_db``           the physics-derived score [dB]
``{shaft}_tsa_{indicator}``            :func:`diagnose.indicators.gear_indicators`
                                       of the TSA of that shaft: ``rms``,
                                       ``kurtosis``, ``crest_factor``, ``fm0``,
                                       ``fm4``, ``m6a``, ``m8a``, ``na4``,
                                       ``nb4``, ``er``, ``eo``, ``si``, ``slf``,
                                       ``ser``
=====================================  =========================================

with ``{shaft}`` = ``pinion`` then ``gear``. The fractions and the score are
those of :func:`diagnose.baseline.physics_score` (so the physics-derived
detector's evidence is available to any model); ``na4`` and ``nb4`` are the
single-record forms (the run-normalised forms need the record history, which a
row-wise transformer does not see).

How each signal's speed reaches the transformer
-----------------------------------------------
Dataset runs differ in speed, so the speed is *data*, carried with each
signal, not a hyper-parameter: with ``rpm="column"`` the **last column of X is
that signal's nominal pinion speed [rpm]** and the other columns are its
samples. A number travels with its row through ``Pipeline``, ``train_test_split``,
cross-validation and grouping by run without any metadata routing, and it is
the quantity every dataset stores for a run (a tach gives it too: the mean
pinion rpm from the pulses). Either way the speed is then refined on each
signal's own mesh line within ``speed_tolerance`` (:func:`diagnose.tsa.refine_speed`),
so a nominal value is enough; ``speed_tolerance=0`` trusts it exactly (use
that for a tach-measured speed). ``rpm`` given as a number applies one nominal
speed to every signal (one operating condition, and the form the
scikit-learn estimator checks exercise). The speed itself is *not* a
feature, so a model cannot key on the operating condition.

Records shorter than one revolution of a shaft cannot be time-synchronously
averaged: that shaft's ``*_tsa_*`` features are NaN (with a
:class:`UserWarning`), the value every scikit-learn imputer and histogram
gradient boosting understand.

Several channels and a tach (computed order tracking)
-----------------------------------------------------
``X`` of shape ``(n_runs, n_channels, n_samples)`` holds several channels of
each run (a dataset's ``signals``, a :class:`~diagnose.io.Recording`'s
``data``); ``channels`` names them, and ``tach`` says which one is the tach
(its index or name; a once-per-pinion-revolution pulse, or
``pulses_per_rev`` pulses). Every other channel is an accelerometer and gets
its own copy of the features, named ``{channel}__{feature}`` (e.g.
``acc_pinion_y__pinion_tsa_fm4``), from :data:`CHANNEL_FEATURES`: the 40
:data:`FEATURE_NAMES` and the localisation ratio of each shaft's difference
signal (:func:`diagnose.localisation.localisation`), ``{shaft}_tsa_loc``.

With a tach, each run is **resampled to the angle of each shaft from the
tach edges** (:func:`diagnose.synchronous.shaft_revolutions`) before the
synchronous average, the difference and residual signals, and the sideband
and envelope fractions, which are then read in orders
(:func:`physics_score` of the angle-domain signal); a ramp or a speed
fluctuation no longer smears them. ``rpm`` and ``speed_tolerance`` are not
used. The raw ``rms``, ``kurtosis`` and ``crest_factor`` stay time-domain.
Without a tach (``tach=None``), 3-D input is handled channel by channel as
2-D input is, at the one nominal ``rpm`` refined on each channel's mesh line
(a per-run speed needs a tach in 3-D input). The angle of the localisation
peak is *not* a feature: where the faulty tooth sits relative to the tach is
arbitrary on a real machine (in the simulator it is always tooth 0), and a
model must not learn it.

2-D input (one channel, no tach) gives exactly :data:`FEATURE_NAMES`, as
before.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from diagnose._validate import integer, positive_number, tooth_count, unit_fraction
from diagnose.baseline import split_speed_column
from diagnose.channels import ChannelLayout, run_layout
from diagnose.fault_score import SHAFTS, physics_score
from diagnose.indicators import GEAR_INDICATORS, gear_indicators
from diagnose.localisation import localisation
from diagnose.speed import refine_frequencies
from diagnose.synchronous import Revolutions, shaft_revolutions, synchronous_signals
from diagnose.tach import tach_pulse_times
from diagnose.tsa import tsa
from diagnose.tsa_signals import difference_signal

__all__ = [
    "CHANNEL_FEATURES",
    "FEATURE_NAMES",
    "LOCALISATION_FEATURES",
    "TSA_INDICATORS",
    "GearFeatures",
    "gear_features",
    "tracked_gear_features",
]

#: Indicators of :func:`diagnose.indicators.gear_indicators`, in its order.
TSA_INDICATORS: tuple[str, ...] = GEAR_INDICATORS

#: Output columns of :class:`GearFeatures`, in order.
FEATURE_NAMES: tuple[str, ...] = (
    "rms",
    "kurtosis",
    "crest_factor",
    "mesh_power_fraction",
    *(
        f"{shaft}_{name}"
        for shaft in SHAFTS
        for name in ("sideband_fraction", "envelope_fraction", "physics_score_db")
    ),
    *(f"{shaft}_tsa_{name}" for shaft in SHAFTS for name in TSA_INDICATORS),
)

#: Localisation ratio of each shaft's TSA difference signal (two tooth pitches).
LOCALISATION_FEATURES: tuple[str, ...] = tuple(f"{shaft}_tsa_loc" for shaft in SHAFTS)

#: Features of each accelerometer channel of 3-D input, in order.
CHANNEL_FEATURES: tuple[str, ...] = (*FEATURE_NAMES, *LOCALISATION_FEATURES)


def gear_features(
    x: ArrayLike,
    fs: float,
    *,
    pinion_hz: ArrayLike,
    z_pinion: int,
    z_gear: int,
) -> NDArray[np.float64]:
    """Compute :data:`FEATURE_NAMES` for signals whose pinion speed is known.

    Parameters
    ----------
    x : array_like, shape (n_signals, n_samples)
        Vibration signals [unit, e.g. m/s^2].
    fs : float
        Sampling frequency [Hz].
    pinion_hz : array_like, shape (n_signals,) or scalar
        Pinion rotation frequency of each signal [Hz] (refined or measured).
    z_pinion, z_gear : int
        Tooth counts [-].

    Returns
    -------
    features : ndarray, shape (n_signals, len(FEATURE_NAMES))
        Columns in the order of :data:`FEATURE_NAMES`. Time-domain ratios of
        a constant signal are 0; TSA features of a shaft with less than one
        revolution in the record are NaN.
    """
    out, short = _constant_speed_features(
        x, fs, pinion_hz=pinion_hz, z_pinion=z_pinion, z_gear=z_gear, loc=False
    )
    _warn_short(short)
    return out


def _warn_short(short: int) -> None:
    if short:
        warnings.warn(
            f"{short} signal-shaft pair(s) hold less than one revolution (or too "
            f"few samples per revolution for the mesh order); their TSA "
            f"features are NaN",
            UserWarning,
            stacklevel=3,
        )


def _time_domain(x: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """RMS, kurtosis and crest factor of mean-removed signals (last axis)."""
    centred = x - x.mean(axis=-1, keepdims=True)
    var = np.mean(centred**2, axis=-1)
    rms = np.sqrt(var)
    peak = np.max(np.abs(centred), axis=-1)
    crest = np.divide(peak, rms, out=np.zeros_like(rms), where=rms > 0)
    kurt = np.divide(
        np.mean(centred**4, axis=-1), var**2, out=np.zeros_like(var), where=var > 0
    )
    return [rms, kurt, crest]


def _spectral(
    x: NDArray[np.float64], fs: float, pinion_hz: ArrayLike, z_pinion: int, z_gear: int
) -> list[NDArray[np.float64]]:
    """Return the mesh fraction, then each shaft's fractions and score."""
    ps = physics_score(x, fs, pinion_hz=pinion_hz, z_pinion=z_pinion, z_gear=z_gear)
    out = [ps.mesh_fraction]
    for j in range(len(SHAFTS)):
        out += [
            ps.sideband_fraction[..., j],
            ps.envelope_fraction[..., j],
            ps.score_db[..., j],
        ]
    return out


def _constant_speed_features(
    x: ArrayLike,
    fs: float,
    *,
    pinion_hz: ArrayLike,
    z_pinion: int,
    z_gear: int,
    loc: bool,
) -> tuple[NDArray[np.float64], int]:
    """Features at a known constant speed, and the count of too-short shafts."""
    fs = positive_number(fs, "fs")
    z_pinion = tooth_count(z_pinion, "z_pinion")
    z_gear = tooth_count(z_gear, "z_gear")
    x = np.atleast_2d(np.asarray(x, dtype=np.float64))
    if x.ndim != 2:
        raise ValueError(f"x must have shape (n_signals, n_samples), got {x.shape}")
    n_signals = x.shape[0]
    fp = np.broadcast_to(np.asarray(pinion_hz, dtype=np.float64), (n_signals,))
    columns = _time_domain(x) + _spectral(x, fs, fp, z_pinion, z_gear)
    centred = x - x.mean(axis=1, keepdims=True)
    n_ind = len(TSA_INDICATORS)
    tsa_part = np.full((n_signals, len(SHAFTS) * n_ind), np.nan)
    loc_part = np.full((n_signals, len(SHAFTS)), np.nan)
    short = 0
    for i in range(n_signals):
        for j, (ratio, z) in enumerate(((1.0, z_pinion), (z_pinion / z_gear, z_gear))):
            result = _tsa_indicators(centred[i], fs, 60.0 * fp[i], ratio, z, loc)
            if result is None:
                short += 1
                continue
            tsa_part[i, j * n_ind : (j + 1) * n_ind], loc_part[i, j] = result
    parts = [np.column_stack(columns), tsa_part]
    if loc:
        parts.append(loc_part)
    return np.hstack(parts), short


def _tsa_indicators(
    x: NDArray[np.float64],
    fs: float,
    pinion_rpm: float,
    ratio: float,
    z: int,
    loc: bool,
) -> tuple[NDArray[np.float64], float] | None:
    """Return one shaft's TSA indicators and localisation, or None if no TSA fits."""
    shaft_hz = pinion_rpm / 60.0 * ratio
    n = x.shape[-1]
    # A TSA needs a complete revolution, and its order spectrum must hold the
    # mesh order with its sidebands (gear_indicators' SER uses up to 6).
    spr = int(2 ** np.ceil(np.log2(fs / shaft_hz)))
    if (n - 1) / fs * shaft_hz < 1.0 or spr // 2 < z + 2 or spr < 8:
        return None
    if np.ptp(x) == 0:
        return np.zeros(len(TSA_INDICATORS)), 0.0
    result = tsa(x, fs, rpm=pinion_rpm, speed_ratio=ratio)
    return _indicators_of(result.signal, z, loc)


def _indicators_of(
    tsa_signal: NDArray[np.float64], z: int, loc: bool
) -> tuple[NDArray[np.float64], float]:
    """:data:`TSA_INDICATORS` of one TSA, and its localisation ratio (or NaN)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ind = gear_indicators(tsa_signal, n_teeth=z)
    ratio = np.nan
    if loc:
        d = difference_signal(tsa_signal - tsa_signal.mean(), n_teeth=z)
        ratio = float(localisation(d, n_teeth=z).ratio)
    return np.array([ind[name] for name in TSA_INDICATORS]), ratio


def tracked_gear_features(
    x: ArrayLike,
    tach: ArrayLike,
    fs: float,
    *,
    z_pinion: int,
    z_gear: int,
    pulses_per_rev: int = 1,
) -> NDArray[np.float64]:
    """Compute :data:`CHANNEL_FEATURES` of one run, order-tracked by its tach.

    Parameters
    ----------
    x : array_like, shape (n_channels, n_samples)
        Accelerometer channels of one run [unit, e.g. m/s^2].
    tach : array_like, shape (n_samples,)
        Its tach channel [V]: ``pulses_per_rev`` pulses per pinion revolution.
    fs : float
        Sampling frequency [Hz].
    z_pinion, z_gear : int
        Tooth counts [-].
    pulses_per_rev : int, default 1
        Tach pulses per pinion revolution [-].

    Returns
    -------
    features : ndarray, shape (n_channels, len(CHANNEL_FEATURES))
        Per channel: the time-domain ``rms``, ``kurtosis``, ``crest_factor``;
        the fractions and score of :func:`physics_score` read in pinion orders
        on the signal resampled to pinion angle; each shaft's TSA
        indicators and localisation ratio from its own angle resampling. A
        shaft with no complete revolution (or too few samples per
        revolution for its mesh order) gives NaN for its TSA columns.
    """
    feats, short = _tracked(
        x, tach, fs, z_pinion=z_pinion, z_gear=z_gear, pulses_per_rev=pulses_per_rev
    )
    _warn_short(short)
    return feats


def _tracked(
    x: ArrayLike,
    tach: ArrayLike,
    fs: float,
    *,
    z_pinion: int,
    z_gear: int,
    pulses_per_rev: int,
) -> tuple[NDArray[np.float64], int]:
    fs = positive_number(fs, "fs")
    z_pinion = tooth_count(z_pinion, "z_pinion")
    z_gear = tooth_count(z_gear, "z_gear")
    acc = np.atleast_2d(np.asarray(x, dtype=np.float64))
    pulses = tach_pulse_times(tach, fs, pulses_per_rev=pulses_per_rev)
    n_ch = acc.shape[0]
    n_ind = len(TSA_INDICATORS)
    columns = _time_domain(acc)
    tsa_part = np.full((n_ch, len(SHAFTS) * n_ind), np.nan)
    loc_part = np.full((n_ch, len(SHAFTS)), np.nan)
    short = 0
    spectral = [np.full(n_ch, np.nan) for _ in range(1 + 3 * len(SHAFTS))]
    for j, (ratio, z) in enumerate(((1.0, z_pinion), (z_pinion / z_gear, z_gear))):
        revs = _revolutions(acc, fs, pulses, ratio, z)
        if revs is None:
            short += n_ch
            continue
        if j == 0:  # sidebands and envelope of the whole record, in pinion orders
            spectral = _spectral(
                revs.angle_signal(), revs.samples_per_rev, 1.0, z_pinion, z_gear
            )
        sync = synchronous_signals(revs.revs, n_teeth=z)
        for c in range(n_ch):
            tsa_part[c, j * n_ind : (j + 1) * n_ind], _ = _indicators_of(
                sync.tsa[c], z, loc=False
            )
        loc_part[:, j] = localisation(sync.difference, n_teeth=z).ratio
    out = np.hstack([np.column_stack(columns + spectral), tsa_part, loc_part])
    return out, short


def _revolutions(
    acc: NDArray[np.float64],
    fs: float,
    pulses: NDArray[np.float64],
    ratio: float,
    z: int,
) -> Revolutions | None:
    """One shaft's revolutions, or None when no complete one fits."""
    try:
        revs = shaft_revolutions(acc, fs, pulse_times=pulses, speed_ratio=ratio)
    except ValueError as exc:
        if "no complete revolution" in str(exc):
            return None
        raise
    if revs.samples_per_rev // 2 < z + 2:
        return None
    return revs


class GearFeatures(TransformerMixin, BaseEstimator):
    """Gear-condition features of vibration signals (see :data:`FEATURE_NAMES`).

    Stateless apart from input validation: ``fit`` learns nothing from the
    data, so it cannot leak anything from a test split.

    Parameters
    ----------
    fs : float, default 10000.0
        Sampling frequency of every signal [Hz].
    z_pinion, z_gear : int, default 27, 31
        Tooth counts of the pinion and the gear [-].
    rpm : float or "column", default 600.0
        Nominal pinion speed of every signal [rpm]; or ``"column"``: the last
        column of ``X`` is each signal's own nominal pinion speed [rpm] (see
        the module docstring for why this is how speed travels). Not used
        with a tach; ``"column"`` is for 2-D input only.
    speed_tolerance : float, default 0.02
        Relative half-width within which each signal's speed is refined on
        its mesh line; 0 uses the given speed exactly [-]. Not used with a
        tach.
    channels : sequence of str, optional
        Names of the rows of 3-D input (:mod:`diagnose.channels`); default
        ``ch0, ch1, ...``. Prefixes the feature names.
    tach : int, str or None, default None
        Row (index or name) of 3-D input holding the tach; with it every run
        is order-tracked (module docstring).
    pulses_per_rev : int, default 1
        Tach pulses per pinion revolution [-].

    Attributes
    ----------
    n_features_in_ : int
        Columns of ``X`` seen in :meth:`fit` (samples, plus one with
        ``rpm="column"``), or channels per run for 3-D input.
    channel_names_ : tuple of str or None
        Accelerometer channels of 3-D input, in feature order (None for 2-D).

    Examples
    --------
    >>> fs, rpm = 10_000.0, 600.0
    >>> t = np.arange(20_000) / fs
    >>> x = np.sin(2 * np.pi * 27 * rpm / 60 * t)
    >>> gf = GearFeatures(fs=fs, z_pinion=27, z_gear=31, rpm=rpm)
    >>> gf.fit_transform(x[None, :]).shape == (1, len(FEATURE_NAMES))
    True
    >>> X = np.column_stack([x[None, :], [rpm]])  # speed carried in the last column
    >>> gf.set_params(rpm="column").fit_transform(X).shape == (1, len(FEATURE_NAMES))
    True

    Two channels and a tach (a once-per-revolution pulse at angle 0):

    >>> tach = 5.0 * ((rpm / 60 * t) % 1.0 < 0.05)
    >>> X3 = np.stack([x, 0.5 * x, tach])[None]  # (n_runs, n_channels, n_samples)
    >>> gf3 = GearFeatures(fs=fs, channels=("ax", "ay", "tach"), tach="tach")
    >>> names = gf3.fit(X3).get_feature_names_out()
    >>> gf3.transform(X3).shape == (1, 2 * len(CHANNEL_FEATURES)), names[0]
    (True, 'ax__rms')
    """

    def __init__(
        self,
        fs: float = 10_000.0,
        z_pinion: int = 27,
        z_gear: int = 31,
        rpm: float | str = 600.0,
        speed_tolerance: float = 0.02,
        channels: Sequence[str] | None = None,
        tach: int | str | None = None,
        pulses_per_rev: int = 1,
    ) -> None:
        self.fs = fs
        self.z_pinion = z_pinion
        self.z_gear = z_gear
        self.rpm = rpm
        self.speed_tolerance = speed_tolerance
        self.channels = channels
        self.tach = tach
        self.pulses_per_rev = pulses_per_rev

    def fit(self, X: ArrayLike, y: object = None) -> GearFeatures:
        """Validate ``X`` and the parameters; learn nothing else.

        Parameters
        ----------
        X : array_like, shape (n_signals, n_samples[+1]) or 3-D
            Signals (with the speed column when ``rpm="column"``), or runs of
            several channels, (n_runs, n_channels, n_samples)
            (:mod:`diagnose.channels`).
        y : ignored

        Returns
        -------
        self
        """
        X = validate_data(self, X, dtype=np.float64, allow_nd=True)
        self._check_params()
        self.channel_names_ = self._layout(X).names if X.ndim == 3 else None
        if X.ndim == 2:
            split_speed_column(X, self.rpm)
        return self

    def transform(self, X: ArrayLike) -> NDArray[np.float64]:
        """Return the features, shape (n_signals, n_features_out)."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False, allow_nd=True)
        self._check_params()
        fs = float(self.fs)
        if X.ndim == 3:
            return self._transform_runs(X, fs)
        if self.channel_names_ is not None:
            raise ValueError("fitted on 3-D input (runs, channels, samples); got 2-D")
        signals, rpm = split_speed_column(X, self.rpm)
        pinion_hz = refine_frequencies(
            signals, fs, nominal_hz=rpm / 60.0, n_teeth=self.z_pinion,
            speed_tolerance=self.speed_tolerance,
        )  # fmt: skip
        return gear_features(
            signals, fs, pinion_hz=pinion_hz, z_pinion=self.z_pinion, z_gear=self.z_gear
        )

    def get_feature_names_out(
        self, input_features: object = None
    ) -> NDArray[np.object_]:
        """Names of the output columns.

        :data:`FEATURE_NAMES` for 2-D input; ``{channel}__{feature}`` over
        the accelerometer channels and :data:`CHANNEL_FEATURES` for 3-D input.
        """
        check_is_fitted(self)
        if self.channel_names_ is None:
            return np.asarray(FEATURE_NAMES, dtype=object)
        return np.asarray(
            [f"{ch}__{f}" for ch in self.channel_names_ for f in CHANNEL_FEATURES],
            dtype=object,
        )

    def _layout(self, X: NDArray[np.float64]) -> ChannelLayout:
        return run_layout(
            X.shape, self.channels, self.tach, self.rpm, two_d="(n_runs, n_samples)"
        )

    def _transform_runs(self, X: NDArray[np.float64], fs: float) -> NDArray[np.float64]:
        """Features of 3-D input, shape (n_runs, n_accelerometers * n_features)."""
        lay = self._layout(X)
        if lay.names != self.channel_names_:
            raise ValueError(
                f"X has channels {lay.names}, fitted on {self.channel_names_}"
            )
        acc = X[:, list(lay.accelerometers), :]
        n_runs, n_ch, n = acc.shape
        if lay.tach is None:
            flat = acc.reshape(n_runs * n_ch, n)
            _, rpm = split_speed_column(flat, self.rpm)
            pinion_hz = refine_frequencies(
                flat, fs, nominal_hz=rpm / 60.0, n_teeth=self.z_pinion,
                speed_tolerance=self.speed_tolerance,
            )  # fmt: skip
            feats, short = _constant_speed_features(
                flat, fs, pinion_hz=pinion_hz, z_pinion=self.z_pinion,
                z_gear=self.z_gear, loc=True,
            )  # fmt: skip
            _warn_short(short)
            return feats.reshape(n_runs, -1)
        out = np.empty((n_runs, n_ch * len(CHANNEL_FEATURES)))
        short = 0
        for i in range(n_runs):
            f, s = _tracked(
                acc[i], X[i, lay.tach], fs, z_pinion=self.z_pinion,
                z_gear=self.z_gear, pulses_per_rev=self.pulses_per_rev,
            )  # fmt: skip
            out[i] = f.ravel()
            short += s
        _warn_short(short)
        return out

    def _check_params(self) -> None:
        positive_number(self.fs, "fs")
        tooth_count(self.z_pinion, "z_pinion")
        tooth_count(self.z_gear, "z_gear")
        unit_fraction(self.speed_tolerance, "speed_tolerance")
        integer(self.pulses_per_rev, "pulses_per_rev", minimum=1)
