r"""Spectra, order spectra, envelope analysis, kurtogram, cepstrum and line tables.

Every function works along the last axis of its input and broadcasts over any
leading axes, unless its docstring says it takes one signal. Frequencies are in
hertz when a sampling rate ``fs`` [Hz] is given, and in orders (cycles per
revolution) when the input is angle-domain and ``fs`` is replaced by
``samples_per_rev``: every routine here only needs a uniform sampling of some
independent variable, so all of them can be used in orders by passing the
samples per revolution as ``fs``.

Amplitude scaling
-----------------
:func:`amplitude_spectrum` is single-sided and *amplitude* scaled: the
windowed DFT is divided by the window's coherent gain :math:`\sum_n w_n` and
doubled away from DC and Nyquist, so that a sinusoid :math:`A\cos(2\pi f t)`
with :math:`f` exactly on a bin reads :math:`A`. Between bins the reading
drops by the window's scalloping loss (Hann: up to 15 %); the table functions
:func:`spectral_peak`, :func:`mesh_harmonics` and :func:`sidebands` undo that
loss with the window's own kernel (two-bin interpolation, [1]_), so they read
off-bin lines to a small fraction of a percent.

References
----------
.. [1] Grandke, T. (1983). Interpolation algorithms for discrete Fourier
   transforms of weighted signals. IEEE Transactions on Instrumentation and
   Measurement, 32(2), 350-355. https://doi.org/10.1109/TIM.1983.4315077
.. [2] Antoni, J. (2007). Fast computation of the kurtogram for the detection
   of transient faults. Mechanical Systems and Signal Processing, 21(1),
   108-124. https://doi.org/10.1016/j.ymssp.2005.12.002
.. [3] Randall, R. B. (2011). Vibration-based Condition Monitoring.
   Wiley. Chapters 3 (spectra, cepstrum) and 5 (envelope analysis).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.fft
import scipy.signal
import scipy.stats
from numpy.typing import ArrayLike, NDArray

from diagnose._validate import positive_number, signal_array

__all__ = [
    "Kurtogram",
    "amplitude_spectrum",
    "envelope",
    "envelope_autocorrelation",
    "envelope_spectrum",
    "fast_kurtogram",
    "mesh_harmonics",
    "order_spectrum",
    "real_cepstrum",
    "sidebands",
    "spectral_peak",
    "welch_psd",
]

WindowSpec = str | tuple[str | float, ...]


# --------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------
def _check_band(band: Sequence[float] | None, fs: float) -> tuple[float, float] | None:
    if band is None:
        return None
    lo, hi = (float(b) for b in band)
    if not (0.0 <= lo < hi):
        raise ValueError(f"band must satisfy 0 <= low < high, got {band!r}")
    if lo >= fs / 2:
        raise ValueError(f"band low edge {lo} Hz is at or above Nyquist {fs / 2} Hz")
    return lo, hi


@functools.lru_cache(maxsize=8)
def _get_window(window: WindowSpec, n: int) -> NDArray[np.float64]:
    """Periodic window of length ``n``, cached (read-only)."""
    w: NDArray[np.float64] = scipy.signal.get_window(window, n, fftbins=True)
    w.flags.writeable = False
    return w


# --------------------------------------------------------------------------
# spectra
# --------------------------------------------------------------------------
def amplitude_spectrum(
    x: ArrayLike, fs: float, *, window: WindowSpec = "hann"
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Single-sided amplitude spectrum, corrected for the window's coherent gain.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signal [any unit, e.g. m/s^2].
    fs : float
        Sampling rate [Hz] (or samples per revolution for angle-domain input).
    window : str or tuple, default "hann"
        Any window understood by :func:`scipy.signal.get_window` (periodic
        form). Use ``"flattop"`` to read off-bin lines without interpolation,
        ``"boxcar"`` for exactly periodic records such as a TSA.

    Returns
    -------
    freq : ndarray, shape (n_samples // 2 + 1,)
        Frequencies [Hz] (or orders).
    amp : ndarray, shape (..., n_samples // 2 + 1)
        Amplitude [unit of x]: a sinusoid :math:`A\cos(2\pi f t + \phi)` with
        :math:`f` on a bin reads :math:`A`; a DC offset :math:`c` reads
        :math:`|c|`.

    Notes
    -----
    :math:`A_k = c_k |\sum_n w_n x_n e^{-2\pi i k n / N}| / \sum_n w_n`, with
    :math:`c_k = 2` except :math:`c_0 = 1` and, for even :math:`N`,
    :math:`c_{N/2} = 1`. The mean is not removed.

    Examples
    --------
    >>> import numpy as np
    >>> fs = 1000.0
    >>> t = np.arange(1000) / fs
    >>> f, a = amplitude_spectrum(3.0 * np.cos(2 * np.pi * 50 * t), fs)
    >>> round(float(a[50]), 12)
    3.0
    """
    fs = positive_number(fs, "fs")
    arr = signal_array(x)
    n = arr.shape[-1]
    w = _get_window(window, n)
    spec = np.fft.rfft(arr * w, axis=-1)
    amp = np.abs(spec) * (2.0 / np.sum(w))
    amp[..., 0] *= 0.5
    if n % 2 == 0:
        amp[..., -1] *= 0.5
    freq = np.fft.rfftfreq(n, d=1.0 / fs).astype(np.float64)
    return freq, amp


def welch_psd(
    x: ArrayLike,
    fs: float,
    *,
    nperseg: int | None = None,
    window: WindowSpec = "hann",
    noverlap: int | None = None,
    average: str = "mean",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One-sided power spectral density by Welch's method.

    A thin wrapper of :func:`scipy.signal.welch` with ``scaling="density"``
    and constant detrending.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signal [unit].
    fs : float
        Sampling rate [Hz].
    nperseg : int, optional
        Segment length [samples]; default ``min(n_samples, 4096)``.
    window : str or tuple, default "hann"
        Window of each segment.
    noverlap : int, optional
        Overlap [samples]; default half a segment.
    average : {"mean", "median"}, default "mean"
        How segment periodograms are combined.

    Returns
    -------
    freq : ndarray, shape (nperseg // 2 + 1,)
        Frequencies [Hz].
    psd : ndarray, shape (..., nperseg // 2 + 1)
        Power spectral density [unit^2/Hz]; its integral over frequency is
        the signal's variance.
    """
    fs = positive_number(fs, "fs")
    arr = signal_array(x)
    n = arr.shape[-1]
    if nperseg is None:
        nperseg = min(n, 4096)
    if not (isinstance(nperseg, int | np.integer) and 2 <= nperseg <= n):
        raise ValueError(f"nperseg must be an integer in [2, {n}], got {nperseg!r}")
    freq, psd = scipy.signal.welch(
        arr,
        fs=fs,
        window=window,
        nperseg=int(nperseg),
        noverlap=noverlap,
        detrend="constant",
        scaling="density",
        average=average,
        axis=-1,
    )
    return freq, psd


def order_spectrum(
    x_angle: ArrayLike, samples_per_rev: float, *, window: WindowSpec = "hann"
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Amplitude spectrum of an angle-domain signal, in orders.

    Parameters
    ----------
    x_angle : array_like, shape (..., n_samples)
        Signal sampled at constant shaft-angle increments (e.g. the output of
        :func:`diagnose.tsa.angular_resample` flattened, or a TSA) [unit].
    samples_per_rev : float
        Samples per shaft revolution [1/rev].
    window : str or tuple, default "hann"
        As in :func:`amplitude_spectrum`; use ``"boxcar"`` for a record of a
        whole number of revolutions (e.g. a TSA) so that each order is a bin.

    Returns
    -------
    orders : ndarray, shape (n_samples // 2 + 1,)
        Orders [cycles/rev]; the resolution is ``1 / n_revolutions``.
    amp : ndarray, shape (..., n_samples // 2 + 1)
        Amplitude [unit of x], scaled as in :func:`amplitude_spectrum`.
    """
    return amplitude_spectrum(
        x_angle, positive_number(samples_per_rev, "samples_per_rev"), window=window
    )


# --------------------------------------------------------------------------
# off-bin peak reading
# --------------------------------------------------------------------------
@functools.lru_cache(maxsize=32)
def _window_kernel(window: WindowSpec, n: int) -> tuple[NDArray[np.float64], ...]:
    """Normalised magnitude of the window's DTFT on [0, 1] bins, and the ratio map."""
    n_ref = int(min(max(n, 64), 2048))  # kernel shape error < (1.5 pi / n_ref)^2 / 6
    w = scipy.signal.get_window(window, n_ref, fftbins=True)
    delta = np.linspace(0.0, 1.5, 1501)
    phase = np.exp(-2j * np.pi * np.outer(delta, np.arange(n_ref)) / n_ref)
    kern = np.abs(phase @ w) / np.sum(w)
    half = delta <= 0.5
    d_half = delta[half]
    ratio = np.interp(1.0 - d_half, delta, kern) / kern[half]
    return delta, kern, d_half, ratio


def _interp_peaks(
    amp: NDArray[np.float64], k: NDArray[np.intp], window: WindowSpec | None, n_fft: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return (bin offset, corrected amplitude) for local-maximum bins ``k``."""
    n_bins = amp.shape[-1]
    a0 = amp[k]
    left = amp[np.clip(k - 1, 0, n_bins - 1)]
    right = amp[np.clip(k + 1, 0, n_bins - 1)]
    left = np.where(k > 0, left, 0.0)
    right = np.where(k < n_bins - 1, right, 0.0)
    side = np.where(right >= left, 1.0, -1.0)
    neigh = np.maximum(left, right)
    interior = (a0 >= left) & (a0 >= right) & (a0 > 0)
    if window is None:
        # parabolic interpolation of the log amplitude (frequency only)
        la, l0, lr = (np.log(np.maximum(v, 1e-300)) for v in (left, a0, right))
        den = la - 2 * l0 + lr
        offs = np.where(
            interior & (den < 0), 0.5 * (la - lr) / np.where(den < 0, den, -1.0), 0.0
        )
        return offs, a0.copy()
    _, kern, d_half, ratio = _window_kernel(window, n_fft)
    delta_grid = np.linspace(0.0, 1.5, kern.size)
    rho = np.divide(neigh, a0, out=np.zeros_like(a0), where=a0 > 0)
    d = np.interp(rho, ratio, d_half)  # ratio increases monotonically with d
    d = np.where(interior, d, 0.0)
    gain = np.interp(d, delta_grid, kern)
    return side * d, a0 / gain


def spectral_peak(
    freq: ArrayLike,
    amp: ArrayLike,
    f0: ArrayLike,
    *,
    search_hz: float | None = None,
    window: WindowSpec | None = "hann",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Frequency and amplitude of the largest line near ``f0``, read between bins.

    The largest bin within ``f0 ± search_hz`` is located; its offset from the
    bin centre is obtained from the ratio of the larger neighbour to it by
    inverting the window's kernel, and the amplitude is divided by the
    kernel's gain at that offset (two-bin interpolation [1]_). For an
    isolated sinusoid this is exact up to the interference of other lines.

    Parameters
    ----------
    freq : array_like, shape (n_freq,)
        Uniform frequency axis [Hz] from :func:`amplitude_spectrum`.
    amp : array_like, shape (n_freq,)
        Amplitude spectrum computed with ``window`` and no zero padding.
    f0 : array_like, shape (n_lines,)
        Nominal line frequencies [Hz].
    search_hz : float, optional
        Half-width of the search interval [Hz]; default two bins.
    window : str, tuple or None, default "hann"
        The window used for ``amp``. ``None``: no amplitude correction, the
        frequency from a parabola through the log amplitudes.

    Returns
    -------
    f_peak : ndarray, shape (n_lines,)
        Interpolated line frequencies [Hz]; NaN where ``f0`` is outside the
        axis.
    a_peak : ndarray, shape (n_lines,)
        Interpolated line amplitudes [unit of amp]; NaN likewise.
    """
    freq = np.asarray(freq, dtype=np.float64)
    amp = np.asarray(amp, dtype=np.float64)
    if freq.ndim != 1 or amp.shape != freq.shape:
        raise ValueError(
            "freq and amp must be 1-D of equal length, "
            f"got {freq.shape} and {amp.shape}"
        )
    if freq.size < 3:
        raise ValueError(f"need at least 3 frequency bins, got {freq.size}")
    df = float(freq[1] - freq[0])
    if df <= 0:
        raise ValueError("freq must be increasing")
    f0 = np.atleast_1d(np.asarray(f0, dtype=np.float64))
    half = 2 if search_hz is None else max(0, int(np.ceil(search_hz / df)))
    n_bins = freq.size
    centre = np.rint((f0 - freq[0]) / df).astype(np.intp)
    valid = (f0 >= freq[0] - 0.5 * df) & (f0 <= freq[-1] + 0.5 * df) & np.isfinite(f0)
    centre = np.clip(centre, 0, n_bins - 1)
    offs = np.arange(-half, half + 1)
    idx = np.clip(centre[:, None] + offs[None, :], 0, n_bins - 1)
    k = idx[np.arange(idx.shape[0]), np.argmax(amp[idx], axis=1)]
    d, a = _interp_peaks(amp, k, window, 2 * (n_bins - 1))
    f_peak = freq[k] + d * df
    f_peak = np.where(valid, f_peak, np.nan)
    a_peak = np.where(valid, a, np.nan)
    return f_peak, a_peak


def _local_floor(
    amp: NDArray[np.float64], k: NDArray[np.intp], half_width: int, guard: int
) -> NDArray[np.float64]:
    """Median amplitude in ``k ± half_width`` bins, excluding ``k ± guard``."""
    n = amp.size
    out = np.empty(k.size)
    for i, kk in enumerate(k):
        lo, hi = max(0, kk - half_width), min(n, kk + half_width + 1)
        seg = np.concatenate(
            [amp[lo : max(lo, kk - guard)], amp[min(hi, kk + guard + 1) : hi]]
        )
        out[i] = np.median(seg) if seg.size else np.nan
    return out


def _db(ratio: NDArray[np.float64]) -> NDArray[np.float64]:
    with np.errstate(divide="ignore", invalid="ignore"):
        return 20.0 * np.log10(ratio)


def mesh_harmonics(
    freq: ArrayLike,
    amp: ArrayLike,
    *,
    mesh_hz: float,
    n_harmonics: int | None = None,
    shaft_hz: float | None = None,
    window: WindowSpec | None = "hann",
    search_hz: float | None = None,
    floor_halfwidth_hz: float | None = None,
) -> pd.DataFrame:
    r"""Table of the mesh frequency and its harmonics read from a spectrum.

    Parameters
    ----------
    freq, amp : array_like, shape (n_freq,)
        One amplitude spectrum from :func:`amplitude_spectrum` (or
        :func:`order_spectrum`, then every frequency is in orders).
    mesh_hz : float
        Mesh frequency :math:`f_m = Z f_r` [Hz] (or mesh order).
    n_harmonics : int, optional
        Harmonics ``1..n_harmonics``; default all below the last bin.
    shaft_hz : float, optional
        Rotation frequency of the shaft whose orders are wanted [Hz]; fills
        the ``order`` column (NaN when omitted).
    window : str, tuple or None, default "hann"
        Window used for ``amp`` (see :func:`spectral_peak`).
    search_hz : float, optional
        Search half-width around each nominal harmonic [Hz]; default two bins.
    floor_halfwidth_hz : float, optional
        Half-width of the interval over which the local floor is taken
        [Hz]; default ``mesh_hz / 4``.

    Returns
    -------
    pandas.DataFrame
        One row per harmonic with columns ``harmonic`` (k), ``order``
        (:math:`k f_m / f_r`), ``frequency_hz`` (interpolated peak),
        ``amplitude`` (interpolated, unit of amp), ``floor`` (median of the
        spectrum within ``floor_halfwidth_hz`` of the line, excluding the
        line's own main lobe and search interval) and ``db_above_floor``
        (:math:`20\log_{10}(amplitude/floor)`).
    """
    freq_a = np.asarray(freq, dtype=np.float64)
    amp_a = np.asarray(amp, dtype=np.float64)
    mesh_hz = positive_number(mesh_hz, "mesh_hz")
    if shaft_hz is not None:
        shaft_hz = positive_number(shaft_hz, "shaft_hz")
    if freq_a.ndim != 1 or amp_a.shape != freq_a.shape:
        raise ValueError(
            "freq and amp must be 1-D of equal length, "
            f"got {freq_a.shape} and {amp_a.shape}"
        )
    n_max = int(np.floor(freq_a[-1] / mesh_hz))
    if n_harmonics is None:
        n_harmonics = n_max
    if n_harmonics < 1 or n_max < 1:
        raise ValueError(
            f"no mesh harmonic of {mesh_hz} below the last bin {freq_a[-1]}"
        )
    n_harmonics = min(int(n_harmonics), n_max)
    k = np.arange(1, n_harmonics + 1)
    f_pk, a_pk = spectral_peak(
        freq_a, amp_a, k * mesh_hz, search_hz=search_hz, window=window
    )
    df = freq_a[1] - freq_a[0]
    fw = mesh_hz / 4 if floor_halfwidth_hz is None else float(floor_halfwidth_hz)
    search_bins = 2 if search_hz is None else int(np.ceil(search_hz / df))
    kb = np.clip(np.rint(f_pk / df).astype(np.intp), 0, freq_a.size - 1)
    floor = _local_floor(amp_a, kb, max(int(fw / df), search_bins + 8), search_bins + 6)
    return pd.DataFrame(
        {
            "harmonic": k,
            "order": k * mesh_hz / shaft_hz if shaft_hz else np.full(k.size, np.nan),
            "frequency_hz": f_pk,
            "amplitude": a_pk,
            "floor": floor,
            "db_above_floor": _db(a_pk / floor),
        }
    )


def sidebands(
    freq: ArrayLike,
    amp: ArrayLike,
    *,
    mesh_hz: float,
    shaft_hz: float,
    n_harmonics: int = 3,
    n_sidebands: int = 3,
    window: WindowSpec | None = "hann",
    search_hz: float | None = None,
    floor_halfwidth_hz: float | None = None,
) -> pd.DataFrame:
    r"""Table of sidebands :math:`k f_m + n f_r` around the mesh harmonics.

    Call once per shaft (``shaft_hz`` = pinion or gear rotation frequency)
    to get each shaft's sideband family.

    Parameters
    ----------
    freq, amp : array_like, shape (n_freq,)
        One amplitude spectrum (see :func:`mesh_harmonics`).
    mesh_hz : float
        Mesh frequency [Hz].
    shaft_hz : float
        Sideband spacing: the rotation frequency of the shaft [Hz].
    n_harmonics : int, default 3
        Mesh harmonics ``k = 1..n_harmonics`` (those whose sidebands fall
        below the last bin).
    n_sidebands : int, default 3
        Sideband orders ``n = ±1..±n_sidebands``.
    window, search_hz, floor_halfwidth_hz
        As in :func:`mesh_harmonics`; default search two bins, floor
        half-width ``shaft_hz / 2``.

    Returns
    -------
    pandas.DataFrame
        One row per (k, n), n ≠ 0, with columns ``harmonic`` (k),
        ``order_n`` (n), ``frequency_hz`` (interpolated), ``amplitude``,
        ``mesh_amplitude`` (the line at :math:`k f_m`), ``db_re_mesh``
        (:math:`20\log_{10}(A_{k,n}/A_{k,0})`), ``floor``, ``db_above_floor``
        and ``asymmetry`` :math:`(A_{k,+|n|} - A_{k,-|n|}) / (A_{k,+|n|} +
        A_{k,-|n|})`, the same on both rows of a pair (positive: upper
        sideband stronger).
    """
    freq_a = np.asarray(freq, dtype=np.float64)
    amp_a = np.asarray(amp, dtype=np.float64)
    mesh_hz = positive_number(mesh_hz, "mesh_hz")
    shaft_hz = positive_number(shaft_hz, "shaft_hz")
    if freq_a.ndim != 1 or amp_a.shape != freq_a.shape:
        raise ValueError(
            "freq and amp must be 1-D of equal length, "
            f"got {freq_a.shape} and {amp_a.shape}"
        )
    if n_sidebands < 1 or n_harmonics < 1:
        raise ValueError(
            "n_harmonics and n_sidebands must be >= 1, "
            f"got {n_harmonics}, {n_sidebands}"
        )
    if n_sidebands * shaft_hz >= mesh_hz:
        raise ValueError(
            f"n_sidebands * shaft_hz = {n_sidebands * shaft_hz} reaches the next mesh "
            f"harmonic spacing {mesh_hz}"
        )
    k_max = int(np.floor((freq_a[-1] - n_sidebands * shaft_hz) / mesh_hz))
    if k_max < 1:
        raise ValueError("no mesh harmonic with all its sidebands below the last bin")
    ks = np.arange(1, min(int(n_harmonics), k_max) + 1)
    ns = np.concatenate([np.arange(-n_sidebands, 0), np.arange(1, n_sidebands + 1)])
    kk, nn = (g.ravel() for g in np.meshgrid(ks, ns, indexing="ij"))
    f_nom = kk * mesh_hz + nn * shaft_hz
    f_pk, a_pk = spectral_peak(freq_a, amp_a, f_nom, search_hz=search_hz, window=window)
    _, a_mesh = spectral_peak(
        freq_a, amp_a, ks * mesh_hz, search_hz=search_hz, window=window
    )
    a_mesh_rows = a_mesh[kk - 1]
    df = freq_a[1] - freq_a[0]
    fw = shaft_hz / 2 if floor_halfwidth_hz is None else float(floor_halfwidth_hz)
    search_bins = 2 if search_hz is None else int(np.ceil(search_hz / df))
    kb = np.clip(np.rint(f_pk / df).astype(np.intp), 0, freq_a.size - 1)
    floor = _local_floor(amp_a, kb, max(int(fw / df), search_bins + 8), search_bins + 6)
    table = pd.DataFrame(
        {
            "harmonic": kk,
            "order_n": nn,
            "frequency_hz": f_pk,
            "amplitude": a_pk,
            "mesh_amplitude": a_mesh_rows,
            "db_re_mesh": _db(a_pk / a_mesh_rows),
            "floor": floor,
            "db_above_floor": _db(a_pk / floor),
        }
    )
    upper = table.set_index(["harmonic", "order_n"])["amplitude"]
    a_up = upper.reindex(list(zip(kk, np.abs(nn), strict=True))).to_numpy()
    a_lo = upper.reindex(list(zip(kk, -np.abs(nn), strict=True))).to_numpy()
    with np.errstate(divide="ignore", invalid="ignore"):
        table["asymmetry"] = (a_up - a_lo) / (a_up + a_lo)
    return table


# --------------------------------------------------------------------------
# envelope analysis
# --------------------------------------------------------------------------
def _bandpass(
    x: NDArray[np.float64], fs: float, band: tuple[float, float] | None, order: int
) -> NDArray[np.float64]:
    if band is None:
        return x
    lo, hi = band
    nyq = fs / 2
    if lo <= 0 and hi >= nyq:
        return x
    if lo <= 0:
        sos = scipy.signal.butter(order, hi, btype="lowpass", fs=fs, output="sos")
    elif hi >= nyq:
        sos = scipy.signal.butter(order, lo, btype="highpass", fs=fs, output="sos")
    else:
        sos = scipy.signal.butter(
            order, [lo, hi], btype="bandpass", fs=fs, output="sos"
        )
    y: NDArray[np.float64] = scipy.signal.sosfiltfilt(sos, x, axis=-1)
    return y


def envelope(
    x: ArrayLike,
    fs: float,
    *,
    band: Sequence[float] | None = None,
    squared: bool = False,
    filter_order: int = 4,
) -> NDArray[np.float64]:
    r"""Envelope :math:`|x_b + i\,\mathcal{H}\{x_b\}|` of the (band-passed) signal.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signal [unit].
    fs : float
        Sampling rate [Hz].
    band : (float, float), optional
        Pass band ``(low, high)`` [Hz]: a zero-phase Butterworth filter of
        ``filter_order`` (applied forwards and backwards with
        :func:`scipy.signal.sosfiltfilt`); ``low = 0`` gives a low-pass and
        ``high >= fs/2`` a high-pass. Default: no filtering (the mean is
        still removed before the Hilbert transform).
    squared : bool, default False
        Return the squared envelope :math:`|x_b + i\mathcal{H}\{x_b\}|^2`
        [unit^2].
    filter_order : int, default 4
        Butterworth order of each pass.

    Returns
    -------
    env : ndarray, shape (..., n_samples)
        Envelope [unit] (or squared envelope [unit^2]).
    """
    fs = positive_number(fs, "fs")
    arr = signal_array(x)
    b = _check_band(band, fs)
    if not (isinstance(filter_order, int | np.integer) and filter_order >= 1):
        raise ValueError(f"filter_order must be an integer >= 1, got {filter_order!r}")
    xb = _bandpass(arr - arr.mean(axis=-1, keepdims=True), fs, b, int(filter_order))
    analytic = scipy.signal.hilbert(xb, axis=-1)
    env: NDArray[np.float64] = np.abs(analytic)
    return env**2 if squared else env


def envelope_spectrum(
    x: ArrayLike,
    fs: float,
    *,
    band: Sequence[float] | None = None,
    squared: bool = False,
    window: WindowSpec = "hann",
    filter_order: int = 4,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Amplitude spectrum of the mean-removed (squared) envelope.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signal [unit].
    fs : float
        Sampling rate [Hz].
    band, squared, filter_order
        See :func:`envelope`. The squared envelope spectrum is the usual
        choice for bearing/gear impulses [3]_.
    window : str or tuple, default "hann"
        Window for :func:`amplitude_spectrum`.

    Returns
    -------
    freq : ndarray, shape (n_samples // 2 + 1,)
        Frequencies [Hz].
    amp : ndarray, shape (..., n_samples // 2 + 1)
        Amplitude of the envelope's fluctuation [unit or unit^2].
    """
    env = envelope(x, fs, band=band, squared=squared, filter_order=filter_order)
    env = env - env.mean(axis=-1, keepdims=True)
    return amplitude_spectrum(env, fs, window=window)


def envelope_autocorrelation(
    x: ArrayLike,
    fs: float,
    *,
    band: Sequence[float] | None = None,
    squared: bool = True,
    max_lag_s: float | None = None,
    filter_order: int = 4,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Normalised autocorrelation of the mean-removed (squared) envelope.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signal [unit].
    fs : float
        Sampling rate [Hz].
    band, squared, filter_order
        See :func:`envelope` (here ``squared`` defaults to True).
    max_lag_s : float, optional
        Largest lag returned [s]; default half the record.

    Returns
    -------
    lag_s : ndarray, shape (n_lags,)
        Lags [s], starting at 0.
    r : ndarray, shape (..., n_lags)
        Biased autocorrelation estimate divided by its zero-lag value
        (``r[..., 0] == 1``; 0 for a constant envelope). Computed by FFT
        with zero padding (:func:`scipy.signal.fftconvolve`), so it is
        linear, not circular.
    """
    fs = positive_number(fs, "fs")
    env = envelope(x, fs, band=band, squared=squared, filter_order=filter_order)
    e = env - env.mean(axis=-1, keepdims=True)
    n = e.shape[-1]
    n_lags = n // 2 if max_lag_s is None else int(np.floor(max_lag_s * fs)) + 1
    if not 1 <= n_lags <= n:
        raise ValueError(f"max_lag_s must be in [0, {(n - 1) / fs}] s, got {max_lag_s}")
    full = scipy.signal.fftconvolve(e, e[..., ::-1], mode="full", axes=-1)
    r = full[..., n - 1 : n - 1 + n_lags]
    r0 = r[..., :1]
    r = np.divide(r, r0, out=np.zeros_like(r), where=r0 > 0)
    return np.arange(n_lags) / fs, r


def real_cepstrum(
    x: ArrayLike, fs: float, *, window: WindowSpec = "boxcar"
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Real cepstrum :math:`c = \mathcal{F}^{-1}\{\ln|\mathcal{F}\{w x\}|\}`.

    Families of lines spaced :math:`\Delta f` (harmonics or sidebands) give
    peaks (rahmonics) at quefrency :math:`1/\Delta f` and its multiples [3]_.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signal [unit].
    fs : float
        Sampling rate [Hz].
    window : str or tuple, default "boxcar"
        Window applied before the FFT.

    Returns
    -------
    quefrency_s : ndarray, shape (n_samples // 2 + 1,)
        Quefrency [s] (the cepstrum is even; only the first half is returned).
    c : ndarray, shape (..., n_samples // 2 + 1)
        Real cepstrum [-] (natural log). Bins with zero magnitude are
        floored at ``1e-12`` times the spectrum's maximum.
    """
    fs = positive_number(fs, "fs")
    arr = signal_array(x, min_len=4)
    n = arr.shape[-1]
    w = _get_window(window, n)
    mag = np.abs(np.fft.rfft(arr * w, axis=-1))
    floor = 1e-12 * np.max(mag, axis=-1, keepdims=True)
    floor = np.where(floor > 0, floor, 1e-300)
    c = np.fft.irfft(np.log(np.maximum(mag, floor)), n=n, axis=-1)
    m = n // 2 + 1
    return np.arange(m) / fs, c[..., :m]


# --------------------------------------------------------------------------
# fast kurtogram
# --------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Kurtogram:
    """Result of :func:`fast_kurtogram`.

    Attributes
    ----------
    center_hz : float
        Centre frequency of the band with the largest spectral kurtosis [Hz].
    bandwidth_hz : float
        Its bandwidth [Hz].
    level : float
        Its level :math:`k` (bandwidth ``fs / 2**(k + 1)``): 0, 1, 1.585, 2,
        2.585, ... (the 1/3-binary tree; 1.585 is printed as 1.6 in [2]_).
    kurtosis : float
        Its spectral kurtosis [-] (0 for stationary Gaussian noise).
    grid : ndarray, shape (n_rows, n_cols)
        Spectral kurtosis of every band, each row spread over ``n_cols =
        3 * 2**n_levels`` equal frequency cells for display.
    levels : ndarray, shape (n_rows,)
        Level of each row.
    freq_hz : ndarray, shape (n_cols,)
        Centre frequency of each grid column [Hz].
    threshold : ndarray, shape (n_rows,)
        Spectral kurtosis each row's maximum must exceed to reject
        stationary Gaussian noise at the family-wise level ``alpha``.
    significant : bool
        Whether the best band exceeds its row's threshold.
    """

    center_hz: float
    bandwidth_hz: float
    level: float
    kurtosis: float
    grid: NDArray[np.float64]
    levels: NDArray[np.float64]
    freq_hz: NDArray[np.float64]
    threshold: NDArray[np.float64]
    significant: bool

    @property
    def band(self) -> tuple[float, float]:
        """Pass band ``(low, high)`` of the best cell [Hz]."""
        return (
            self.center_hz - self.bandwidth_hz / 2,
            self.center_hz + self.bandwidth_hz / 2,
        )


_KURTOGRAM_EDGE = 0.05  # fraction of the record tapered at each end
_KURTOGRAM_SETTLE = 4.0  # band filter settling time, in units of 1/bandwidth


def _sk_threshold(k_eff: float, z: float) -> float:
    r"""Upper ``z``-sigma point of the SK estimate of ``k_eff`` Gaussian samples.

    Under the null hypothesis, :math:`R = SK + 2` estimated from :math:`K`
    independent complex Gaussian samples is strongly right-skewed
    (skewness about :math:`9.5/\sqrt{K}`), but :math:`R^{-2}` is close to
    normal with mean :math:`1/4 + 1.25/K` and standard deviation
    :math:`1/(2\sqrt{K})` (fitted by simulation for K = 32 ... 4000; the
    false-alarm rate matches the nominal one for K >= 250 and is lower below).
    Returns ``inf`` when K is too small for the level to be reachable.
    """
    if k_eff < 1:
        return float("inf")
    y = 0.25 + 1.25 / k_eff - z * 0.5 / math.sqrt(k_eff)
    return float(y**-0.5 - 2.0) if y > 0 else float("inf")


def _kurtogram_levels(n_levels: int) -> NDArray[np.float64]:
    lev = [0.0]
    for k in range(1, n_levels + 1):
        lev.append(float(k))
        if k < n_levels:
            lev.append(k + math.log2(3.0) - 1.0)
    return np.asarray(lev)


def fast_kurtogram(
    x: ArrayLike,
    fs: float,
    *,
    n_levels: int | None = None,
    transition: float = 0.25,
    alpha: float = 0.01,
    min_bandwidth_hz: float = 0.0,
) -> Kurtogram:
    r"""Antoni's fast kurtogram: spectral kurtosis on a 1/3-binary band tree.

    Level :math:`k` splits :math:`[0, f_s/2]` into bands of width
    :math:`f_s / 2^{k+1}`: levels 0, 1, 2, ... give 1, 2, 4, ... bands and
    the intermediate levels :math:`k + \log_2 3 - 1` give :math:`3 \cdot
    2^{k-1}` bands [2]_. In each band the complex envelope :math:`c` is
    formed and its spectral kurtosis

    .. math:: SK = \frac{\langle |c|^4 \rangle}{\langle |c|^2 \rangle^2} - 2

    is 0 for stationary Gaussian noise and large for repetitive transients.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
        One signal [unit].
    fs : float
        Sampling rate [Hz].
    n_levels : int, optional
        Deepest (integer) level; default the largest with at least 256
        samples of complex envelope per band, capped at 8.
    transition : float, default 0.25
        Width of each band's raised-cosine edges as a fraction of its
        bandwidth; adjacent bands' gains sum to one.
    alpha : float, default 0.01
        Family-wise false-alarm probability for :attr:`Kurtogram.threshold`.
    min_bandwidth_hz : float, default 0.0
        Narrowest band eligible as the best one [Hz] (all cells stay in the
        grid). A band of width B carries envelope modulation only up to
        about B, so to see a fault frequency f and its harmonics in the
        envelope, ask for a few times f.

    Returns
    -------
    Kurtogram
        Best band, the full grid and the significance thresholds.

    Notes
    -----
    The filter bank is realised in the frequency domain instead of Antoni's
    cascade of quasi-analytic FIR filters: each band's complex envelope is
    the inverse FFT of the analytic signal's spectrum over the band (shifted
    to zero frequency, tapered, 2× oversampled). The band grid, the SK
    estimator and the decision are those of [2]_. Because this filtering is
    circular, the record is first tapered over 5 % at each end (Tukey
    window), and SK is evaluated only on envelope samples in the untapered
    centre, a further ``4 / bandwidth`` away from the taper; otherwise the
    discontinuity where the record wraps around would read as a transient in
    narrow bands next to strong tones. Under the Gaussian null
    hypothesis the estimator is asymptotically normal with standard deviation
    :math:`2/\sqrt{K}`, :math:`K = (\sum g^2)^2 / \sum g^4` (band gains
    :math:`g` over the DFT bins) times the fraction of the record used being
    the number of independent complex-envelope samples, about :math:`n B/f_s`
    for a band of width :math:`B`. It is however strongly right-skewed at the
    deep levels, so the threshold at the per-cell level
    :math:`\alpha/n_{cells}` (Bonferroni over all cells) is taken on the
    normalising transform :math:`(SK + 2)^{-2}` (see ``_sk_threshold``).

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> kg = fast_kurtogram(rng.standard_normal(8192), 1000.0)
    >>> bool(kg.significant)
    False
    """
    fs = positive_number(fs, "fs")
    arr = signal_array(x, min_len=64)
    if arr.ndim != 1:
        raise ValueError(
            f"fast_kurtogram takes one signal of shape (n,), got {arr.shape}"
        )
    n = arr.size
    if n_levels is None:
        n_levels = int(min(8, max(1, np.floor(np.log2(n / 256.0)) - 1)))
    if not (isinstance(n_levels, int | np.integer) and n_levels >= 1):
        raise ValueError(f"n_levels must be an integer >= 1, got {n_levels!r}")
    if n / 2 ** (n_levels + 1) < 8:
        raise ValueError(
            f"n_levels={n_levels} leaves fewer than 8 samples per band for {n} samples"
        )
    if not 0.0 <= transition <= 1.0:
        raise ValueError(f"transition must be in [0, 1], got {transition}")
    if not 0.0 <= min_bandwidth_hz <= fs / 2:
        raise ValueError(
            f"min_bandwidth_hz must be in [0, fs/2 = {fs / 2}], got {min_bandwidth_hz}"
        )
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1), got {alpha}")

    # Taper the ends so the record's circular wrap is not a transient, and
    # judge each band only on the untapered centre (see Notes).
    taper = scipy.signal.get_window(("tukey", 2 * _KURTOGRAM_EDGE), n, fftbins=False)
    spec = np.fft.fft((arr - arr.mean()) * taper)
    duration = n / fs
    df = fs / n
    n_pos = n // 2 + 1
    pos = spec[:n_pos].copy()
    pos[1 : (n + 1) // 2] *= 2.0  # analytic signal spectrum

    levels = _kurtogram_levels(int(n_levels))
    n_cols = 3 * 2 ** int(n_levels)
    grid = np.zeros((levels.size, n_cols))
    thresholds = np.zeros(levels.size)
    n_cells = 0
    for lev in levels:
        n_cells += round(2.0**lev)
    z = scipy.stats.norm.isf(alpha / n_cells)
    best = (-np.inf, 0.0, 0.0, 0.0)
    pad = int(np.ceil(0.75 * fs / 2 / df)) + 2  # room for the first/last band edges
    padded = np.concatenate([np.zeros(pad, complex), pos, np.zeros(pad, complex)])
    for row, lev in enumerate(levels):
        n_bands = round(2.0**lev)
        bw = fs / 2 / n_bands
        tw = transition * bw
        margin = _KURTOGRAM_EDGE + _KURTOGRAM_SETTLE / (bw * duration)
        # every band of the row spans the same bins relative to its start and
        # has the same raised-cosine taper (to within its sub-bin placement),
        # so the whole row is one batched inverse FFT
        f_lo = np.arange(n_bands) * bw
        start = np.rint((f_lo - tw / 2) / df).astype(np.intp)
        m = int(np.ceil((bw + tw) / df)) + 1
        f_rel = np.arange(m) * df - tw / 2  # frequency above each band's low edge
        if tw > 0:
            rise = 0.5 * (1 - np.cos(np.pi * np.clip(f_rel / tw + 0.5, 0.0, 1.0)))
            fall = 0.5 * (
                1 + np.cos(np.pi * np.clip((f_rel - bw) / tw + 0.5, 0.0, 1.0))
            )
        else:
            rise = (f_rel >= 0).astype(float)
            fall = (f_rel < bw).astype(float)
        gain = np.broadcast_to(rise * fall, (n_bands, m)).copy()
        # no taper at 0 Hz nor at Nyquist (bins beyond them are masked below)
        gain[-1] = rise
        gain[0] = fall if n_bands > 1 else 1.0
        idx = start[:, None] + np.arange(m)[None, :]
        gain[(idx < 0) | (idx >= n_pos)] = 0.0
        # degrees of freedom of an interior band set the row's threshold
        g_mid = gain[n_bands // 2]
        dof = np.sum(g_mid**2) ** 2 / np.sum(g_mid**4)
        n_env = scipy.fft.next_fast_len(2 * m)
        buf = np.zeros((n_bands, n_env), dtype=np.complex64)
        buf[:, :m] = padded[idx + pad] * gain
        c = scipy.fft.ifft(buf, axis=-1, overwrite_x=True)
        env2 = c.real**2 + c.imag**2
        i_cut = int(np.ceil(margin * n_env))
        if n_env - 2 * i_cut >= 16:
            env2 = env2[:, i_cut : n_env - i_cut]
        p2 = np.mean(env2, axis=-1)
        sk_row = (
            np.divide(
                np.mean(env2**2, axis=-1),
                p2**2,
                out=np.full(n_bands, 2.0),
                where=p2 > 0,
            )
            - 2.0
        )
        eligible = np.flatnonzero(np.full(n_bands, bw >= min_bandwidth_hz))
        if eligible.size:
            i = int(eligible[np.argmax(sk_row[eligible])])
            if sk_row[i] > best[0]:
                best = (float(sk_row[i]), f_lo[i] + bw / 2, bw, float(lev))
        grid[row] = np.repeat(sk_row, n_cols // n_bands)
        thresholds[row] = _sk_threshold(dof * max(1.0 - 2 * margin, 0.0), z)
    sk_best, fc, bw_best, lev_best = best
    row_best = int(np.flatnonzero(levels == lev_best)[0])
    freq_cols = (np.arange(n_cols) + 0.5) * fs / 2 / n_cols
    return Kurtogram(
        center_hz=float(fc),
        bandwidth_hz=float(bw_best),
        level=float(lev_best),
        kurtosis=float(sk_best),
        grid=grid,
        levels=levels,
        freq_hz=freq_cols,
        threshold=thresholds,
        significant=bool(sk_best > thresholds[row_best]),
    )
