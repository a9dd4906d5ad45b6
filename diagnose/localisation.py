r"""Localisation of a tooth fault in the synchronous difference signal.

A spall on one tooth changes the mesh for as long as that tooth is in
contact: about two tooth pitches of the shaft's revolution for a
high-contact-ratio pair (contact ratio 2.1 for the paper's gears), less for
a standard pair. In the TSA that part is spread over the mesh harmonics (the
stiffness loss detunes them), which the Lebold difference signal removes;
what remains is local. The statistics here measure how much of the
difference signal's energy is concentrated in one such window:

* :func:`window_energy`: the circular moving mean of :math:`d^2` over a
  window of ``window_teeth`` tooth pitches, at every angle;
* :func:`localisation` (history-free): the peak-to-mean ratio of that
  energy, and the angle of the peak. It is 1 for energy spread evenly over
  the revolution, :math:`Z/w` for energy in one window of ``w`` teeth;
* :func:`monitored_peak` (a machine compared with its own past): the test
  difference signal minus its least-squares fit by the same machine's healthy
  reference difference signals (which absorbs a load change or a gain drift),
  then the peak-to-*median* ratio of the windowed energy of what is left. It
  is scale-free (neither the noise level nor a change spread evenly over the
  revolution moves it), so one threshold serves all noise levels.

Conventions and the measurements that chose them (window of two teeth, the
median in the monitored ratio): ``docs/signal_processing.md`` and
``docs/detectability.md``.

References
----------
.. [1] Lebold, M., McClintic, K., Campbell, R., Byington, C. and Maynard, K.
   (2000). Review of vibration analysis methods for gearbox diagnostics and
   prognostics. Proc. 54th Meeting of the Society for Machinery Failure
   Prevention Technology, 623-634. (The difference signal.)
.. [2] McFadden, P. D. (1987). Examination of a technique for the early
   detection of failure in gears by signal processing of the time domain
   average of the meshing vibration. Mechanical Systems and Signal
   Processing, 1(2), 173-183. (Localisation of a tooth fault in the TSA.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from diagnose._validate import positive_number, signal_array, tooth_count

__all__ = [
    "WINDOW_TEETH",
    "Localisation",
    "baseline_residual",
    "localisation",
    "monitored_peak",
    "window_energy",
]

#: Default window [tooth pitches]: about one tooth's contact for contact ratio ~2.
WINDOW_TEETH = 2.0

# Floor of an energy before a ratio (a constant signal has none) [unit^2].
_ENERGY_FLOOR = 1e-300


@dataclass(frozen=True, slots=True)
class Localisation:
    """Concentration of a signal's energy in one angular window.

    Attributes
    ----------
    ratio : ndarray, shape (...)
        Peak of the windowed energy over its mean (:func:`localisation`) or
        its median (:func:`monitored_peak`) [-].
    angle : ndarray, shape (...)
        Shaft angle of the centre of the peak window [rad], in [0, 2 pi).
    """

    ratio: NDArray[np.float64]
    angle: NDArray[np.float64]

    @property
    def ratio_db(self) -> NDArray[np.float64]:
        """``10 log10(ratio)`` [dB]."""
        r: NDArray[np.float64] = 10.0 * np.log10(np.maximum(self.ratio, 1e-300))
        return r


def _window(n: int, n_teeth: int, window_teeth: float) -> int:
    """Window length in samples: ``window_teeth`` pitches of ``n / n_teeth``."""
    return max(1, min(n, round(window_teeth * n / n_teeth)))


def window_energy(
    d: ArrayLike, *, n_teeth: int, window_teeth: float = WINDOW_TEETH
) -> NDArray[np.float64]:
    r"""Circular moving mean of :math:`d^2` over a window of tooth pitches.

    Parameters
    ----------
    d : array_like, shape (..., n)
        One revolution of a synchronous signal (e.g. the difference signal)
        [unit].
    n_teeth : int
        Teeth of the shaft's gear [-].
    window_teeth : float, default 2.0
        Window length in tooth pitches [-] (rounded to whole samples, at
        least one).

    Returns
    -------
    ndarray, shape (..., n)
        :math:`e_j = \frac{1}{w}\sum_{i=0}^{w-1} d_{(j+i) \bmod n}^2`: the
        window starting at sample ``j`` [unit^2].
    """
    z = tooth_count(n_teeth, "n_teeth")
    wt = positive_number(window_teeth, "window_teeth")
    x = signal_array(d, name="d", min_len=2)
    n = x.shape[-1]
    w = _window(n, z, wt)
    e2 = x**2
    wrapped = np.concatenate([e2, e2[..., : w - 1]], axis=-1)
    c = np.cumsum(wrapped, axis=-1)
    c = np.concatenate([np.zeros((*c.shape[:-1], 1)), c], axis=-1)
    out: NDArray[np.float64] = (c[..., w : w + n] - c[..., :n]) / w
    return out


def _peak(
    e: NDArray[np.float64], ref: NDArray[np.float64], n: int, w: int
) -> Localisation:
    k = np.argmax(e, axis=-1)
    ratio = e.max(axis=-1) / np.maximum(ref, _ENERGY_FLOOR)
    angle = np.mod(2 * np.pi * (k + 0.5 * (w - 1)) / n, 2 * np.pi)
    return Localisation(np.asarray(ratio), np.asarray(angle))


def localisation(
    d: ArrayLike, *, n_teeth: int, window_teeth: float = WINDOW_TEETH
) -> Localisation:
    """Peak-to-mean ratio of the windowed energy of ``d``, and where it peaks.

    Parameters
    ----------
    d : array_like, shape (..., n)
        One revolution of the difference signal [unit].
    n_teeth : int
        Teeth of the shaft's gear [-].
    window_teeth : float, default 2.0
        Window length in tooth pitches [-].

    Returns
    -------
    Localisation
        ``ratio`` = max / mean of :func:`window_energy` (1 for energy
        spread evenly, up to ``n / w`` for all of it in one window; a
        constant signal gives 0), ``angle`` of the peak window's centre.

    Examples
    --------
    >>> d = np.zeros(270); d[:20] = 1.0  # all the energy within two of 27 teeth
    >>> round(float(localisation(d, n_teeth=27).ratio), 2)
    13.5
    """
    e = window_energy(d, n_teeth=n_teeth, window_teeth=window_teeth)
    n = e.shape[-1]
    return _peak(e, e.mean(axis=-1), n, _window(n, int(n_teeth), float(window_teeth)))


def baseline_residual(
    d: ArrayLike, references: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Remove from a signal its least-squares fit by reference signals.

    Parameters
    ----------
    d : array_like, shape (n_channels, n)
        Difference signals of the record under test, one per channel [unit].
    references : array_like, shape (n_references, n_channels, n)
        Difference signals of healthy reference records of the same machine,
        on the same angle grid [unit].

    Returns
    -------
    residual : ndarray, shape (n_channels, n)
        :math:`r = d - D\beta`, with :math:`\beta` minimising
        :math:`\lVert d - D\beta \rVert^2` per channel [unit].
    beta : ndarray, shape (n_channels, n_references)
        The fitted weights [-].
    """
    x = signal_array(d, name="d")
    refs = np.asarray(references, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError(f"d must have shape (n_channels, n), got {x.shape}")
    if refs.ndim != 3 or refs.shape[1:] != x.shape or refs.shape[0] < 1:
        raise ValueError(
            f"references must have shape (n_references, {x.shape[0]}, {x.shape[1]}), "
            f"got {refs.shape}"
        )
    if not np.all(np.isfinite(refs)):
        raise ValueError("references contain NaN or infinite values")
    residual = np.empty_like(x)
    beta = np.empty((x.shape[0], refs.shape[0]))
    for c in range(x.shape[0]):
        basis = refs[:, c, :].T  # (n, B)
        beta[c], *_ = np.linalg.lstsq(basis, x[c], rcond=None)
        residual[c] = x[c] - basis @ beta[c]
    return residual, beta


def monitored_peak(
    d: ArrayLike,
    references: ArrayLike,
    *,
    n_teeth: int,
    window_teeth: float = WINDOW_TEETH,
) -> Localisation:
    """Localised change of a difference signal against the machine's own references.

    Parameters
    ----------
    d : array_like, shape (n_channels, n)
        Difference signals of the record under test [unit].
    references : array_like, shape (n_references, n_channels, n)
        Difference signals of the same machine's healthy records, near the
        same speed, on the same angle grid [unit].
    n_teeth : int
        Teeth of the shaft's gear [-].
    window_teeth : float, default 2.0
        Window length in tooth pitches [-].

    Returns
    -------
    Localisation, arrays of shape (n_channels,)
        ``ratio`` = max / median over the revolution of the windowed energy
        of :func:`baseline_residual`'s residual.
    """
    r, _ = baseline_residual(d, references)
    e = window_energy(r, n_teeth=n_teeth, window_teeth=window_teeth)
    n = e.shape[-1]
    w = _window(n, int(n_teeth), float(window_teeth))
    return _peak(e, np.median(e, axis=-1), n, w)
