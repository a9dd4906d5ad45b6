r"""Phase-locked envelope lines: the part of a line that keeps its phase over a record.

A localized tooth fault strikes at the same angle of its shaft every
revolution, so its squared-envelope lines at the shaft harmonics keep one phase
over the whole record. Broadband noise does not, nor does modulation that
wanders. The dB line heights of :mod:`diagnose.band_scores`, averaged over
segments, cannot tell the two apart; this module measures the phase-locked part
(docs/recording_verdict.md, "Phase-locked lines").

Method. The record is cut into segments :math:`j = 1 \dots m` of length
:math:`T` starting at :math:`t_j = (j - 1) T`. In each segment and band
(:func:`diagnose.demod_bands.squared_envelopes`) the complex coefficient of
the Hann-windowed squared envelope :math:`e_j` at the line's exact frequency
:math:`f` is taken with its phase referred to the record's start,

.. math::

    X_j = \frac{2}{\sum_n w_n} \sum_n w_n \, e_j[n] \,
          e^{-2\pi i f (t_j + n/f_s)},

so that a fluctuation :math:`A \cos(2\pi f t + \varphi)` of the squared
envelope gives :math:`X_j = A e^{i\varphi}` in every segment (up to the
window's leakage of other lines). Each coefficient is divided by the
segment's local floor :math:`a_j` (:func:`diagnose.band_scores.line_and_floor`,
the median amplitude of the line-free bins around the line) and projected on
the direction of the *other* segments' sum:

.. math::

    Z_j = X_j / a_j, \qquad R_j = \sum_{i \ne j} Z_i, \qquad
    y_j = \operatorname{Re}(Z_j \bar R_j) / |R_j| .

For a phase-locked line of amplitude :math:`A`, :math:`y_j \to A / a`; for
noise, or a line whose phase changes from segment to segment,
:math:`E[y_j] = 0`, because :math:`Z_j` is independent of its reference
:math:`R_j`. The record's phase-locked amplitude is the mean of the
:math:`y_j` [floor units, -]; its standard error is estimated as
:math:`s_y / \sqrt{m}` (approximate: the references share segments).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.signal
from numpy.typing import NDArray

from diagnose.band_scores import BandScores, cut_segments, line_and_floor, shaft_combs
from diagnose.demod_bands import Band, envelope_spectra, squared_envelopes

__all__ = [
    "PhaseLockedLines",
    "line_coefficients",
    "phase_locked_lines",
    "phase_locked_scores",
]


def line_coefficients(
    envelopes: NDArray[np.float64],
    fs: float,
    lines_hz: Sequence[float],
    *,
    segment_s: float,
) -> NDArray[np.complex128]:
    r"""Complex coefficients :math:`X_j` of segment envelopes at exact frequencies.

    Parameters
    ----------
    envelopes : ndarray, shape (n_segments, ..., n)
        Squared envelopes of consecutive segments, mean removed [unit²].
    fs : float
        Sampling rate [Hz].
    lines_hz : sequence of float
        Line frequencies [Hz].
    segment_s : float
        Spacing of the segments' starts [s] (segment j starts at j·segment_s).

    Returns
    -------
    ndarray, shape (n_segments, ..., n_lines)
        :math:`X_j` of the module docstring [unit²]; on a bin of the segment's
        DFT it equals the Hann-windowed ``rfft`` bin times ``2/Σw`` and the
        phase factor of the segment's start.
    """
    e = np.asarray(envelopes, dtype=np.float64)
    m, n = e.shape[0], e.shape[-1]
    window = scipy.signal.get_window("hann", n, fftbins=True)
    scale = 2.0 / window.sum()
    tau = np.arange(n) / fs
    f = np.asarray(lines_hz, dtype=np.float64)
    kernel = window[:, np.newaxis] * np.exp(-2j * np.pi * tau[:, np.newaxis] * f)
    start = np.exp(-2j * np.pi * np.outer(np.arange(m) * segment_s, f))
    start = start.reshape((m,) + (1,) * (e.ndim - 2) + (f.size,))
    out: NDArray[np.complex128] = (e @ kernel) * scale * start
    return out


def _projected(z: NDArray[np.complex128]) -> NDArray[np.float64]:
    """y_j: each segment's Z_j projected on the direction of the others' sum."""
    ref = z.sum(axis=0, keepdims=True) - z
    size = np.abs(ref)
    with np.errstate(invalid="ignore", divide="ignore"):
        y = (z * np.conj(ref)).real / size
    out: NDArray[np.float64] = np.where(size > 0, y, 0.0)
    return out


@dataclass(frozen=True)
class PhaseLockedLines:
    """Phase-locked amplitudes of each shaft's comb, per segment and band.

    Attributes
    ----------
    bands : list of Band
        Demodulation bands.
    scores : dict of str to ndarray, shape (n_segments, n_bands, n_harmonics)
        Per shaft: the projections :math:`y_j` [floor units, -].
    harmonics : dict of str to tuple of int
        Each shaft's comb (:func:`diagnose.band_scores.comb_harmonics`).
    shaft_hz : dict of str to float
        Each shaft's rate [Hz].
    segment_s : float
        Segment length [s].
    """

    bands: list[Band]
    scores: dict[str, NDArray[np.float64]]
    harmonics: dict[str, tuple[int, ...]]
    shaft_hz: dict[str, float]
    segment_s: float

    @property
    def n_segments(self) -> int:
        """Segments scored."""
        return int(next(iter(self.scores.values())).shape[0])

    def mean(self, shaft: str) -> NDArray[np.float64]:
        """Return the record's phase-locked amplitude, shape (n_bands, n_harmonics)."""
        out: NDArray[np.float64] = self.scores[shaft].mean(axis=0)
        return out

    def stderr(self, shaft: str) -> NDArray[np.float64]:
        """Return the standard error of :meth:`mean`, shape (n_bands, n_harmonics)."""
        y = self.scores[shaft]
        out: NDArray[np.float64] = y.std(axis=0, ddof=1) / np.sqrt(y.shape[0])
        return out


def phase_locked_lines(
    x: NDArray[np.float64],
    fs: float,
    *,
    pinion_hz: float,
    z_pinion: int,
    z_gear: int | None,
    bands: Sequence[Band],
    segment_s: float,
) -> PhaseLockedLines:
    r"""Phase-locked amplitude of each shaft's envelope comb, segment by segment.

    Parameters
    ----------
    x : ndarray, shape (n_samples,)
        One channel [unit].
    fs : float
        Sampling rate [Hz].
    pinion_hz : float
        Pinion rate [Hz] of this record (refined on the mesh line or
        measured); the phase of a line drifts by :math:`2\pi k\,\delta f\,t`
        for a rate error :math:`\delta f`, so it must be accurate to a small
        fraction of 1/(k × record length).
    z_pinion, z_gear : int
        Tooth counts; ``z_gear`` None when unknown (the pinion alone).
    bands : sequence of Band
        Demodulation bands.
    segment_s : float
        Segment length [s] (:func:`diagnose.band_scores.default_segment_s`).

    Returns
    -------
    PhaseLockedLines

    Raises
    ------
    ValueError
        If the record holds fewer than two segments (no reference phase), or a
        floor has fewer than five line-free bins.
    """
    shafts = shaft_combs(pinion_hz, z_pinion, z_gear)
    rates = [f for f, _ in shafts.values()]
    halfwidth = max(rates) / 2
    seg = cut_segments(np.asarray(x, dtype=np.float64), fs, segment_s)
    if seg.shape[0] < 2:
        raise ValueError(
            f"the record holds {seg.shape[0]} segment of {segment_s:.3g} s: a "
            "phase-locked line needs at least two (a longer record or a shorter "
            "--segment)"
        )
    step = seg.shape[1] / fs  # segment starts, exactly as cut
    f_max = max(max(h) * f for f, h in shafts.values()) + 2 * halfwidth
    env = np.empty((seg.shape[0], len(bands), seg.shape[1]))
    for j, e in squared_envelopes(seg, fs, bands):
        env[:, j, :] = e
    freq, amp = envelope_spectra(env, fs, f_max_hz=f_max)
    scores = {}
    for name, (f0, harmonics) in shafts.items():
        lines = [k * f0 for k in harmonics]
        coef = line_coefficients(env, fs, lines, segment_s=step)
        floors = np.stack(
            [
                line_and_floor(freq, amp, f, exclude_hz=rates, halfwidth_hz=halfwidth)[
                    1
                ]
                for f in lines
            ],
            axis=-1,
        )
        tiny = np.finfo(float).tiny
        scores[name] = _projected(coef / np.maximum(floors, tiny))
    return PhaseLockedLines(
        bands=list(bands),
        scores=scores,
        harmonics={k: h for k, (_, h) in shafts.items()},
        shaft_hz={k: f for k, (f, _) in shafts.items()},
        segment_s=float(step),
    )


def phase_locked_scores(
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
    """Band-scan scores from each shaft's first phase-locked line (``"phase-locked"``).

    :func:`phase_locked_lines` reduced to the first line of each shaft's comb:
    the phase of harmonic k drifts k times faster than the first's for a given
    speed error, so the first line keeps its phase best. Parameters as in
    :func:`phase_locked_lines`.

    Returns
    -------
    BandScores
        ``scores[shaft]`` (n_segments, n_bands) in floor units, ``harmonics``
        ``(1,)`` for each shaft, ``statistic`` ``"phase-locked"``.
    """
    pl = phase_locked_lines(
        x, fs, pinion_hz=pinion_hz, z_pinion=z_pinion, z_gear=z_gear, bands=bands,
        segment_s=segment_s,
    )  # fmt: skip
    return BandScores(
        bands=list(bands),
        scores={s: y[:, :, 0] for s, y in pl.scores.items()},
        harmonics={s: h[:1] for s, h in pl.harmonics.items()},
        shaft_hz=pl.shaft_hz,
        segment_s=float(segment_s),
        source=source,
        statistic="phase-locked",
    )
