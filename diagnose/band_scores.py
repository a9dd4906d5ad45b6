r"""Envelope-line scores of a record, segment by segment and band by band.

A record (one channel) is cut into non-overlapping segments of a common length
:math:`T` (:func:`cut_segments`; the tail is dropped). In each segment and
candidate band (:func:`diagnose.demod_bands.candidate_bands`) the squared
envelope spectrum is read at the harmonics :math:`k f_s` of each shaft, and
each line is expressed in dB above its **local floor**: the median of the
spectrum over the bins within :math:`f_{r}/2` of the line (:math:`f_r` the
faster shaft rate), above 2 Hz, and farther than 2.5 bins from every
harmonic of either shaft, so that neither the line nor a kinematic neighbour
raises its own floor. A shaft's score is the mean over its comb
(:func:`comb_harmonics`) of these line heights [dB].

Segment length (:func:`default_segment_s`): at least 30 revolutions of the
faster shaft, and at least :math:`6/\Delta f` with :math:`\Delta f` the
smallest distance between a scored line and a harmonic of the other shaft,
so that the two are four bins apart beyond their Hann main lobes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.fft
from numpy.typing import NDArray

from diagnose.demod_bands import Band, squared_envelope_spectra

__all__ = [
    "STATISTICS",
    "STATISTIC_UNITS",
    "BandScores",
    "check_statistic",
    "comb_harmonics",
    "cut_segments",
    "default_segment_s",
    "line_and_floor",
    "score_bands",
    "shaft_combs",
]

STATISTIC_UNITS = {
    "line-db": "dB above floor",
    "phase-locked": "floor units, phase-locked",
}
"""Segment statistics of the band scan and how their scores read: the dB comb of
:func:`score_bands`, or each shaft's first phase-locked line
(:func:`diagnose.phase_locked.phase_locked_scores`)."""
STATISTICS = tuple(STATISTIC_UNITS)
"""Names of :data:`STATISTIC_UNITS`."""


def check_statistic(statistic: str) -> None:
    """Raise a ValueError naming the known statistics if ``statistic`` is not one."""
    if statistic not in STATISTICS:
        raise ValueError(
            f"unknown statistic {statistic!r}: use one of {', '.join(STATISTICS)}"
        )


# Harmonics in each shaft's comb.
_N_COMB = 3
# Bins either side of a kinematic line excluded from the floor (Hann lobe).
_GUARD_BINS = 2.5
# Fewest line-free bins a floor may rest on.
_MIN_FLOOR_BINS = 5
# Lowest envelope frequency in a floor [Hz] (leakage of the removed mean).
_FLOOR_MIN_HZ = 2.0
# Revolutions of the faster shaft in a segment, at least.
_MIN_REVOLUTIONS = 30


def comb_harmonics(
    z_self: int, z_other: int | None, n: int = _N_COMB
) -> tuple[int, ...]:
    r"""First ``n`` harmonics of a shaft that coincide with no harmonic of its mate.

    Harmonic :math:`k` of a shaft with :math:`z_s` teeth falls on a harmonic
    of the mate (:math:`z_o` teeth) exactly when :math:`z_s/\gcd(z_s, z_o)`
    divides :math:`k`: such lines mix both shafts and are left out.

    Parameters
    ----------
    z_self, z_other : int
        Tooth counts of the shaft scored and of its mate (None: unknown, then
        harmonics 1..n).
    n : int, default 3
        Harmonics wanted.

    Examples
    --------
    >>> comb_harmonics(32, 80), comb_harmonics(80, 32), comb_harmonics(23, None)
    ((1, 3, 5), (1, 2, 3), (1, 2, 3))
    """
    step = 1 if z_other is None else z_self // math.gcd(z_self, z_other)
    if step == 1:  # mate unknown, or every harmonic shared: keep 1..n
        return tuple(range(1, n + 1))
    out: list[int] = []
    k = 1
    while len(out) < n:
        if k % step:
            out.append(k)
        k += 1
    return tuple(out)


def _kinematic_gap(
    combs: dict[str, tuple[float, tuple[int, ...]]], shaft_hz: Sequence[float]
) -> float:
    """Smallest distance from a scored line to a harmonic of another shaft [Hz]."""
    gap = math.inf
    for f0, harmonics in combs.values():
        for k in harmonics:
            line = k * f0
            for f in shaft_hz:
                if math.isclose(f, f0):
                    continue
                m = round(line / f)
                for mm in (m - 1, m, m + 1):
                    d = abs(line - mm * f)
                    if mm >= 1 and d > 1e-9 * line:
                        gap = min(gap, d)
    return gap


def default_segment_s(
    pinion_hz: float, z_pinion: int, z_gear: int | None, fs: float | None = None
) -> float:
    """Segment length [s]: 30 revolutions of the faster shaft and 6 / (line gap).

    Parameters
    ----------
    pinion_hz : float
        Pinion rate [Hz].
    z_pinion, z_gear : int
        Tooth counts (``z_gear`` None: unknown, the pinion comb alone).
    fs : float, optional
        Sampling rate [Hz]: the length is then rounded up to a sample count
        the FFT factors well (:func:`scipy.fft.next_fast_len`).

    Examples
    --------
    >>> round(default_segment_s(29.7, 32, 80), 4)  # SpectraQuest: 30 revolutions
    1.0101
    >>> default_segment_s(29.7, 32, 80, fs=12_800.0) * 12_800.0  # 2**5 * 3**4 * 5
    12960.0
    """
    shafts = shaft_combs(pinion_hz, z_pinion, z_gear)
    rates = [f for f, _ in shafts.values()]
    seg = _MIN_REVOLUTIONS / max(rates)
    gap = _kinematic_gap(shafts, rates)
    if math.isfinite(gap):
        seg = max(seg, 6.0 / gap)
    if fs is not None:
        seg = scipy.fft.next_fast_len(math.ceil(seg * fs - 1e-6), real=True) / fs
    return seg


def shaft_combs(
    pinion_hz: float, z_pinion: int, z_gear: int | None
) -> dict[str, tuple[float, tuple[int, ...]]]:
    """{shaft: (rate [Hz], comb harmonics)}; the gear only when its count is known.

    Examples
    --------
    >>> shaft_combs(30.0, 32, 80)
    {'pinion': (30.0, (1, 3, 5)), 'gear': (12.0, (1, 2, 3))}
    """
    out = {"pinion": (pinion_hz, comb_harmonics(z_pinion, z_gear))}
    if z_gear is not None:
        out["gear"] = (pinion_hz * z_pinion / z_gear, comb_harmonics(z_gear, z_pinion))
    return out


def cut_segments(
    x: NDArray[np.float64], fs: float, segment_s: float
) -> NDArray[np.float64]:
    """Non-overlapping segments of ``segment_s`` seconds, shape (n_segments, n).

    Raises
    ------
    ValueError
        If the signal holds no whole segment.
    """
    n = round(segment_s * fs)
    count = x.size // n if n > 0 else 0
    if count < 1:
        raise ValueError(
            f"the record ({x.size / fs:.3g} s) holds no {segment_s:.3g} s segment: "
            "give a longer record or a shorter --segment"
        )
    return np.asarray(x[: count * n], dtype=np.float64).reshape(count, n)


@dataclass(frozen=True)
class BandScores:
    """Scores of one record's segments in each candidate band.

    Attributes
    ----------
    bands : list of Band
        Candidate bands (columns).
    scores : dict of str to ndarray, shape (n_segments, n_bands)
        Per shaft (``"pinion"``, and ``"gear"`` when its count is known): mean
        over the comb of the envelope lines in dB above their local floor.
    harmonics : dict of str to tuple of int
        Each shaft's comb.
    shaft_hz : dict of str to float
        Each shaft's rate [Hz].
    segment_s : float
        Segment length [s].
    source : str
        Where the record came from (for reports).
    statistic : str
        Which score (:data:`STATISTICS`): ``"line-db"``, the comb's mean line
        height [dB above floor]; ``"phase-locked"``, the first line's
        phase-locked amplitude [floor units].
    """

    bands: list[Band]
    scores: dict[str, NDArray[np.float64]]
    harmonics: dict[str, tuple[int, ...]]
    shaft_hz: dict[str, float]
    segment_s: float
    source: str = ""
    statistic: str = "line-db"

    @property
    def n_segments(self) -> int:
        """Segments scored."""
        return int(next(iter(self.scores.values())).shape[0])


def line_and_floor(
    freq: NDArray[np.float64],
    amp: NDArray[np.float64],
    line_hz: float,
    *,
    exclude_hz: Sequence[float],
    halfwidth_hz: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Line amplitude at ``line_hz`` and its line-free local floor (module docstring).

    Parameters
    ----------
    freq : ndarray, shape (n_freq,)
        Uniform frequencies [Hz].
    amp : ndarray, shape (..., n_freq)
        Amplitude spectra.
    line_hz : float
        The line [Hz]: the largest bin within one bin of it is read.
    exclude_hz : sequence of float
        Shaft rates [Hz] whose harmonics are kept out of the floor.
    halfwidth_hz : float
        The floor's bins lie within this distance of the line [Hz].

    Returns
    -------
    line, floor : ndarray, shape (...)
        The line's amplitude and the median of the floor's bins.

    Raises
    ------
    ValueError
        If fewer than five line-free bins are left for the floor.
    """
    df = freq[1] - freq[0]
    i0 = round(line_hz / df)
    line = amp[..., max(0, i0 - 1) : i0 + 2].max(axis=-1)
    keep = (np.abs(freq - line_hz) <= halfwidth_hz) & (freq >= _FLOOR_MIN_HZ)
    for f in exclude_hz:
        harmonics = np.arange(1, int((line_hz + halfwidth_hz) / f) + 2) * f
        dist = np.min(np.abs(freq[:, np.newaxis] - harmonics[np.newaxis, :]), axis=1)
        keep &= dist > _GUARD_BINS * df
    keep &= np.abs(freq - line_hz) > _GUARD_BINS * df
    if keep.sum() < _MIN_FLOOR_BINS:
        raise ValueError(
            f"only {int(keep.sum())} line-free bins around {line_hz:.4g} Hz for the "
            "envelope floor: give longer segments (--segment)"
        )
    return line, np.median(amp[..., keep], axis=-1)


def _line_db(
    freq: NDArray[np.float64],
    amp: NDArray[np.float64],
    line_hz: float,
    *,
    exclude_hz: Sequence[float],
    halfwidth_hz: float,
) -> NDArray[np.float64]:
    """Height of the line at ``line_hz`` above its line-free local floor [dB]."""
    line, floor = line_and_floor(
        freq, amp, line_hz, exclude_hz=exclude_hz, halfwidth_hz=halfwidth_hz
    )
    tiny = np.finfo(float).tiny
    out: NDArray[np.float64] = 20.0 * np.log10(
        np.maximum(line, tiny) / np.maximum(floor, tiny)
    )
    return out


def score_bands(
    x: NDArray[np.float64],
    fs: float,
    *,
    pinion_hz: float,
    z_pinion: int,
    z_gear: int | None,
    bands: Sequence[Band],
    segment_s: float,
    source: str = "",
) -> BandScores:
    """Score every segment of ``x`` in every band, for each shaft.

    Parameters
    ----------
    x : ndarray, shape (n_samples,)
        One channel [unit].
    fs : float
        Sampling rate [Hz].
    pinion_hz : float
        Pinion rate [Hz] of this record (refined on the mesh line or measured).
    z_pinion, z_gear : int
        Tooth counts; ``z_gear`` None when unknown (the pinion alone is
        scored and only its harmonics are kept out of the floors).
    bands : sequence of Band
        Candidate bands.
    segment_s : float
        Segment length [s] (:func:`default_segment_s`).
    source : str, optional
        Name of the record.

    Returns
    -------
    BandScores
    """
    shafts = shaft_combs(pinion_hz, z_pinion, z_gear)
    rates = [f for f, _ in shafts.values()]
    halfwidth = max(rates) / 2
    f_max = max(max(h) * f for f, h in shafts.values()) + 2 * halfwidth
    freq, amp = squared_envelope_spectra(
        cut_segments(x, fs, segment_s), fs, bands, f_max_hz=f_max
    )
    scores = {}
    for name, (f0, harmonics) in shafts.items():
        per_line = [
            _line_db(freq, amp, k * f0, exclude_hz=rates, halfwidth_hz=halfwidth)
            for k in harmonics
        ]
        scores[name] = np.mean(per_line, axis=0)
    return BandScores(
        bands=list(bands),
        scores=scores,
        harmonics={k: h for k, (_, h) in shafts.items()},
        shaft_hz={k: f for k, (f, _) in shafts.items()},
        segment_s=float(segment_s),
        source=source,
    )
