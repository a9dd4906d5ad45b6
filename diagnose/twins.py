r"""Noise-free twin runs, and noise added afterwards exactly as the sensor adds it.

A dataset run is a function of its label row (:func:`synth.dataset.resimulate`).
Two variants of it answer how large a spall's signature is and whether a
detector can see it:

* the run **without noise** (``snr_db = inf``): what the accelerometers would
  record with a perfect sensor;
* its **healthy twin**: the same run (machine, condition, speed profile,
  errors, supports, sensor path) without the spall, also without noise.

The spall's component of the signal is their difference, exactly; the
healthy twin is what a detector must see past. Noise is then added the way
:func:`synth.sensor.add_noise` adds it: white Gaussian noise per channel of
standard deviation :math:`\sigma_c = \sqrt{P_c 10^{-\mathrm{SNR}/10}}`, with
:math:`P_c` the mean square of the channel's noise-free record
(:func:`noise_sigma`). The tach carries no noise, so the pulse times, and with
them the angle grid, are those of the noise-free record; angular resampling,
averaging and the TSA masks are linear, so the order-domain view of
``clean + sigma * unit`` is that of the clean record plus ``sigma`` times that
of the unit noise. One simulation then serves any number of noise draws and
SNR levels (:func:`noisy_revolutions`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from diagnose.synchronous import Revolutions
from synth.dataset import RunSpec, simulate_physics

__all__ = [
    "clean_signals",
    "noise_sigma",
    "noisy_revolutions",
    "twin_spec",
]

_SPALL_NAN = (
    "spall_width",
    "spall_length",
    "spall_depth",
    "spall_angle",
    "spall_x_start",
)


def twin_spec(
    spec: RunSpec | Mapping[str, Any], *, spall: bool = True, noise: bool = False
) -> RunSpec:
    """Return the run of a label row, with or without its spall and its noise.

    Parameters
    ----------
    spec : RunSpec or mapping
        A run or its label row.
    spall : bool, default True
        Keep the spall; False gives the healthy twin (every other drawn
        parameter, seeds included, unchanged).
    noise : bool, default False
        Keep the run's sensor noise (its ``snr_db``); False sets
        ``snr_db = inf``.

    Returns
    -------
    RunSpec
    """
    s = spec if isinstance(spec, RunSpec) else RunSpec.from_row(spec)
    changes: dict[str, Any] = {}
    if not noise:
        changes["snr_db"] = math.inf
    if not spall and s.spalled:
        changes |= dict.fromkeys(_SPALL_NAN, math.nan)
        changes |= {"spalled": False, "spall_tooth": -1, "spall_level": -1}
    return dataclasses.replace(s, **changes)


def clean_signals(
    spec: RunSpec | Mapping[str, Any], *, spall: bool = True
) -> NDArray[np.float64]:
    """Simulate a run noise-free (with or without its spall), shape (n_channels, n).

    The physics simulator of the dataset generator
    (:func:`synth.dataset.simulate_physics`), stored channels in order; the
    tach is the last row.
    """
    s = twin_spec(spec, spall=spall, noise=False)
    sig = simulate_physics(s, rng=np.random.default_rng(s.seed)).signals
    return np.asarray(sig, dtype=np.float64)


def noise_sigma(clean: ArrayLike, snr_db: ArrayLike) -> NDArray[np.float64]:
    r"""Noise standard deviation per channel, as :func:`synth.sensor.add_noise` sets it.

    Parameters
    ----------
    clean : array_like, shape (n_channels, n_samples)
        Noise-free accelerometer channels [unit].
    snr_db : float or array_like, shape (n_channels,)
        Signal-to-noise ratio [dB].

    Returns
    -------
    ndarray, shape (n_channels,)
        :math:`\sqrt{P_c 10^{-\mathrm{SNR}/10}}` [unit].
    """
    power = np.mean(np.asarray(clean, dtype=np.float64) ** 2, axis=-1)
    out: NDArray[np.float64] = np.sqrt(
        power * 10.0 ** (-np.asarray(snr_db, dtype=np.float64) / 10.0)
    )
    return out


def noisy_revolutions(
    clean: Revolutions, unit: Revolutions, sigma: ArrayLike
) -> Revolutions:
    """Return the revolutions of ``clean + sigma * unit`` from both parts' own.

    Parameters
    ----------
    clean, unit : Revolutions
        The noise-free record's and a unit-variance white noise's revolutions,
        on the same angle grid (same pulse times and samples per revolution).
    sigma : array_like, shape (n_channels,)
        Noise standard deviation per channel (:func:`noise_sigma`).

    Returns
    -------
    Revolutions
        Equal to resampling the noisy record (every step is linear).
    """
    if clean.revs.shape != unit.revs.shape:
        raise ValueError(
            f"clean and unit revolutions differ in shape: {clean.revs.shape} vs "
            f"{unit.revs.shape}"
        )
    s = np.asarray(sigma, dtype=np.float64)[..., None, None]
    return dataclasses.replace(clean, revs=clean.revs + s * unit.revs)
