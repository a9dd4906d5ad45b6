r"""Test runs re-noised to a stated SNR, deterministically, with no test-time fit.

A dataset run stores its accelerometer channels with white Gaussian noise
already added at the run's ``snr_db`` (:func:`synth.sensor.add_noise`: per
channel, noise power :math:`P_c 10^{-\mathrm{SNR}/10}` with :math:`P_c` the
mean square of the noise-free channel). Adding independent white noise of
power

.. math:: P_a = P_c \left(10^{-t/10} - 10^{-s/10}\right),
          \qquad P_c = \frac{\overline{x^2}}{1 + 10^{-s/10}},

to a record stored at SNR :math:`s` gives total noise :math:`P_c 10^{-t/10}`:
the record at SNR :math:`t \le s` (``docs/benchmark.md``). :math:`P_c` is
estimated from the stored record's mean square (its noise is independent of
the signal), so only *lower* SNRs can be reached; the sweep therefore uses the
test runs stored at or above its highest level, the same runs at every level.
The tach channel carries no noise and is left alone. Every draw comes from a
generator seeded by ``(seed, run id, level)``, so a level's records are the
same whichever method, split or seed reads them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["SNR_LEVELS", "NoisyDataset", "noise_rng", "renoise"]

SNR_LEVELS = tuple(float(v) for v in range(-4, 11, 2))
"""The SNR sweep of the protocol: -4 ... 10 dB in 2 dB steps [dB]."""


def noise_rng(seed: int, run_id: int, snr_db: float) -> np.random.Generator:
    """Return the generator of one run's extra noise at one level."""
    return np.random.default_rng([int(seed), int(run_id), round(10 * snr_db) + 10_000])


def renoise(
    x: NDArray[np.floating[Any]],
    stored_snr_db: float,
    snr_db: float,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """Add white noise to noisy channels so that their SNR becomes ``snr_db``.

    Parameters
    ----------
    x : ndarray, shape (n_channels, n_samples)
        Accelerometer channels stored at ``stored_snr_db`` [any unit].
    stored_snr_db : float
        Their SNR [dB] (the run's ``snr_db`` label).
    snr_db : float
        Target SNR [dB], at most ``stored_snr_db``.
    rng : numpy.random.Generator
        Source of the added noise (:func:`noise_rng`).

    Returns
    -------
    ndarray, shape (n_channels, n_samples)
    """
    x = np.asarray(x, dtype=np.float64)
    if not (math.isfinite(snr_db) and not math.isnan(stored_snr_db)):
        raise ValueError(f"SNRs must be numbers, got {stored_snr_db!r}, {snr_db!r}")
    if snr_db > stored_snr_db:
        raise ValueError(
            f"a record stored at {stored_snr_db:.2f} dB cannot be re-noised to the "
            f"higher SNR {snr_db:.2f} dB (noise cannot be removed)"
        )
    g = 10.0 ** (-stored_snr_db / 10.0) if math.isfinite(stored_snr_db) else 0.0
    clean_power = np.mean(x**2, axis=-1, keepdims=True) / (1.0 + g)
    sigma = np.sqrt(clean_power * (10.0 ** (-snr_db / 10.0) - g))
    return x + sigma * rng.standard_normal(x.shape)


class NoisyDataset:
    """A dataset whose ``load`` returns the accelerometers re-noised to one SNR.

    Everything else (labels, manifest, fs, channels, chunks) is the wrapped
    dataset's, so a model reads it as it reads the dataset.

    Parameters
    ----------
    dataset : synth.dataset.Dataset
    snr_db : float
        Target SNR [dB]; every run loaded must be stored at or above it.
    tach : str
        Name of the tach channel (left as stored).
    seed : int, default 0
        Seed of the added noise.
    """

    def __init__(self, dataset: Any, snr_db: float, tach: str, seed: int = 0) -> None:
        self._ds = dataset
        self.snr_db = float(snr_db)
        self.tach = tach
        self.seed = int(seed)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._ds, name)

    def load(
        self, run_ids: Sequence[int] | NDArray[np.integer[Any]], channels: Sequence[str]
    ) -> NDArray[np.float32]:
        """Signals of some runs, shape (n, len(channels), n_samples), re-noised."""
        ids = np.asarray(run_ids, dtype=np.int64)
        x = np.asarray(self._ds.load(ids, list(channels)), dtype=np.float64)
        acc = [k for k, c in enumerate(channels) if c != self.tach]
        snr = self._ds.labels.loc[ids, "snr_db"].to_numpy(np.float64)
        for j, run in enumerate(ids.tolist()):
            rng = noise_rng(self.seed, run, self.snr_db)
            x[j, acc] = renoise(x[j, acc], snr[j], self.snr_db, rng)
        return x.astype(np.float32)
