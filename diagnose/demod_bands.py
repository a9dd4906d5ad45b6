r"""Candidate demodulation bands and the squared envelope spectrum in each of them.

A localized tooth fault hits once per revolution of its shaft; the impacts
excite the structure over a wide frequency range, and demodulating a band
where they stand above the gear mesh gives envelope lines at the shaft's
harmonics. Which band that is depends on the machine and the sensor, so the
band is chosen from the data (:mod:`diagnose.band_baseline`) among the
candidates listed here.

Candidates are the bands of the 1/3-binary tree of the fast kurtogram
(Antoni 2007, the filter bank of :func:`diagnose.kurtogram.fast_kurtogram`):
level :math:`k` cuts :math:`[0, f_s/2]` into :math:`2^k` bands and level
:math:`k + \log_2 3 - 1` into :math:`3 \cdot 2^{k-1}`. Only bands at least
:math:`\max(1.5 f_m, 10 f_r)` wide are kept (:func:`candidate_bands`): a
narrower band can isolate one mesh harmonic with its sideband family, whose
load-dependent but healthy modulation then dominates the band's envelope
(docs/recording_verdict.md).

:func:`squared_envelope_spectra` computes, for every segment and band, the
amplitude spectrum of the squared envelope (SES, Randall & Antoni 2011): the
analytic signal restricted to the band with raised-cosine edges, its squared
magnitude with the mean removed, Hann-windowed.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.fft
import scipy.signal
from numpy.typing import NDArray

__all__ = [
    "Band",
    "band_tree",
    "candidate_bands",
    "envelope_spectra",
    "squared_envelope_spectra",
    "squared_envelopes",
]

# Width of each raised-cosine band edge as a fraction of the band width [-].
_TRANSITION = 0.25


@dataclass(frozen=True)
class Band:
    """A demodulation band ``[lo, hi]`` [Hz]."""

    lo: float
    hi: float

    @property
    def width(self) -> float:
        """Band width [Hz]."""
        return self.hi - self.lo

    def label(self) -> str:
        """``"3200-4800 Hz"``: how reports name the band."""
        return f"{self.lo:.0f}-{self.hi:.0f} Hz"


def band_tree(fs: float, *, min_width_hz: float, max_level: int = 8) -> list[Band]:
    r"""Bands of the 1/3-binary kurtogram tree at least ``min_width_hz`` wide.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz].
    min_width_hz : float
        Narrowest band kept [Hz].
    max_level : int, default 8
        Deepest integer level of the tree.

    Returns
    -------
    list of Band
        In order of level, then frequency; level 0 is :math:`[0, f_s/2]`.

    Examples
    --------
    >>> [b.label() for b in band_tree(12_800.0, min_width_hz=3000.0)]
    ['0-6400 Hz', '0-3200 Hz', '3200-6400 Hz']
    """
    levels = [0.0]
    for k in range(1, max_level + 1):
        levels.append(float(k))
        if k < max_level:
            levels.append(k + math.log2(3.0) - 1.0)
    out: list[Band] = []
    for level in levels:
        n = round(2.0**level)
        width = fs / 2 / n
        if width < min_width_hz:
            continue
        out += [Band(i * width, (i + 1) * width) for i in range(n)]
    return out


def candidate_bands(fs: float, *, mesh_hz: float, shaft_hz: float) -> list[Band]:
    r"""Tree bands at least :math:`\max(1.5 f_m, 10 f_r)` wide.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz].
    mesh_hz : float
        Mesh frequency :math:`f_m` [Hz].
    shaft_hz : float
        Faster shaft rate :math:`f_r` [Hz] (the envelope lines to carry).

    Returns
    -------
    list of Band
        At least the whole band :math:`[0, f_s/2]`.
    """
    bands = band_tree(fs, min_width_hz=max(1.5 * mesh_hz, 10.0 * shaft_hz))
    return bands or [Band(0.0, fs / 2)]


def _band_gain(freq: NDArray[np.float64], band: Band) -> NDArray[np.float64]:
    """Raised-cosine gain of ``band`` on ``freq`` >= 0, edges centred on its edges."""
    tw = _TRANSITION * band.width
    rise = np.clip((freq - (band.lo - tw / 2)) / tw, 0.0, 1.0)
    fall = np.clip(((band.hi + tw / 2) - freq) / tw, 0.0, 1.0)
    gain = 0.25 * (1 - np.cos(np.pi * rise)) * (1 - np.cos(np.pi * fall))
    if band.lo <= 0:  # no lower edge at DC
        gain = np.where(freq <= band.hi - tw / 2, 1.0, gain)
    return gain


def squared_envelopes(
    segments: NDArray[np.float64], fs: float, bands: Sequence[Band]
) -> Iterator[tuple[int, NDArray[np.float64]]]:
    r"""Squared envelope of every segment in each band, mean removed.

    For a segment :math:`x` (mean removed) and band :math:`b`, the complex
    envelope is :math:`c_b = \mathcal{F}^{-1}\{2 X(f) g_b(f)\}` over
    :math:`f > 0` (raised-cosine gain :math:`g_b`, the DC bin kept only for a
    band from 0); :math:`|c_b|^2` with its mean removed is yielded.

    Parameters
    ----------
    segments : ndarray, shape (n_segments, n)
        Segments of one channel [unit].
    fs : float
        Sampling rate [Hz].
    bands : sequence of Band
        Demodulation bands.

    Yields
    ------
    j : int
        Index of the band in ``bands``.
    envelope : ndarray, shape (n_segments, n)
        Squared envelope [unit²], each segment's mean removed.
    """
    x = np.atleast_2d(np.asarray(segments, dtype=np.float64))
    x = x - x.mean(axis=-1, keepdims=True)
    n = x.shape[-1]
    spectrum = scipy.fft.fft(x, axis=-1)
    f_full = scipy.fft.fftfreq(n, 1.0 / fs)
    positive = f_full > 0
    for j, band in enumerate(bands):
        gain = np.zeros(n)
        gain[positive] = 2.0 * _band_gain(f_full[positive], band)
        gain[0] = 1.0 if band.lo <= 0 else 0.0
        c = scipy.fft.ifft(spectrum * gain, axis=-1)
        e = c.real**2 + c.imag**2
        e -= e.mean(axis=-1, keepdims=True)
        yield j, e


def squared_envelope_spectra(
    segments: NDArray[np.float64],
    fs: float,
    bands: Sequence[Band],
    *,
    f_max_hz: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Squared envelope spectrum of every segment in every band.

    The squared envelopes of :func:`squared_envelopes`, Hann-windowed and
    transformed, scaled by :math:`2/\sum w` so that a sinusoidal fluctuation
    of the squared envelope of amplitude :math:`A` on a bin reads :math:`A`.

    Parameters
    ----------
    segments : ndarray, shape (n_segments, n)
        Segments of one channel [unit].
    fs : float
        Sampling rate [Hz].
    bands : sequence of Band
        Demodulation bands.
    f_max_hz : float
        Highest envelope frequency kept [Hz].

    Returns
    -------
    freq : ndarray, shape (n_freq,)
        Envelope-spectrum frequencies [Hz], bin spacing ``fs / n``.
    amplitude : ndarray, shape (n_segments, n_bands, n_freq)
        Amplitude [unit²].
    """
    x = np.atleast_2d(np.asarray(segments, dtype=np.float64))
    freq = _kept_freq(x.shape[-1], fs, f_max_hz)
    out = np.empty((x.shape[0], len(bands), freq.size))
    for j, e in squared_envelopes(x, fs, bands):
        out[:, j, :] = envelope_spectra(e, fs, f_max_hz=f_max_hz)[1]
    return freq, out


def _kept_freq(n: int, fs: float, f_max_hz: float) -> NDArray[np.float64]:
    """Frequencies of an n-sample real FFT up to ``f_max_hz`` [Hz]."""
    freq = scipy.fft.rfftfreq(n, 1.0 / fs)
    keep = int(np.searchsorted(freq, f_max_hz, side="right"))
    out: NDArray[np.float64] = freq[:keep]
    return out


def envelope_spectra(
    envelopes: NDArray[np.float64], fs: float, *, f_max_hz: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Amplitude spectra of squared envelopes (:func:`squared_envelopes`).

    Hann window, scaled by :math:`2/\sum w` so that a sinusoidal fluctuation of
    amplitude :math:`A` on a bin reads :math:`A`; bins up to ``f_max_hz``.

    Parameters
    ----------
    envelopes : ndarray, shape (..., n)
        Squared envelopes, mean removed [unit²].
    fs : float
        Sampling rate [Hz].
    f_max_hz : float
        Highest envelope frequency kept [Hz].

    Returns
    -------
    freq : ndarray, shape (n_freq,)
        Frequencies [Hz], bin spacing ``fs / n``.
    amplitude : ndarray, shape (..., n_freq)
        Amplitude [unit²].
    """
    n = envelopes.shape[-1]
    window = scipy.signal.get_window("hann", n, fftbins=True)
    scale = 2.0 / window.sum()
    freq = _kept_freq(n, fs, f_max_hz)
    amp = np.abs(scipy.fft.rfft(envelopes * window, axis=-1)[..., : freq.size]) * scale
    return freq, amp
