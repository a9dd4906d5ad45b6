"""Detectors with a threshold at a stated false-alarm rate on healthy training runs.

The benchmark's baselines that learn nothing but a threshold:

* ``physics``: the physics-derived detector, the localisation scores of
  :class:`~diagnose.baseline.PhysicsDetector` (sidebands at each shaft's
  rate around the mesh harmonics and the envelope line at that rate, on the
  tach's angle grid), largest standardised shaft score of any accelerometer;
* ``indicator:<name>``: one condition indicator of the time-synchronous
  average (FM4, NA4, NB4, M6A, SER, ...; :mod:`diagnose.indicators`), of
  either shaft's TSA on any accelerometer, largest standardised value.

Each is standardised per component and thresholded on the **healthy training
runs only** (:func:`diagnose.thresholds.calibrate`, split-conformal at the
stated false-alarm rate); a larger value means more suspicious for every
indicator listed (they all rise with a localised tooth fault).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from diagnose.thresholds import calibrate

__all__ = ["INDICATORS", "ThresholdDetector", "indicator_columns"]

INDICATORS = ("fm4", "na4", "nb4", "m6a", "m8a", "ser", "er")
"""Indicators benchmarked alone (``{shaft}_tsa_{name}`` features)."""


def indicator_columns(names: Sequence[str], indicator: str) -> NDArray[np.int64]:
    """Columns of one TSA indicator, every accelerometer and shaft."""
    cols = [
        i
        for i, n in enumerate(names)
        if n.endswith(f"pinion_tsa_{indicator}") or n.endswith(f"gear_tsa_{indicator}")
    ]
    if not cols:
        raise ValueError(f"no feature holds the indicator {indicator!r}")
    return np.asarray(cols, dtype=np.int64)


@dataclass
class ThresholdDetector:
    """Standardise per component, take the largest, threshold it (healthy runs only).

    Parameters
    ----------
    false_alarm : float
        Rate the threshold is set for on the healthy training runs [-].
    """

    false_alarm: float

    def fit(self, healthy: NDArray[np.float64]) -> ThresholdDetector:
        """Calibrate on the scores of healthy training runs, shape (n, components)."""
        s = np.asarray(healthy, dtype=np.float64)
        # components undefined on some healthy run (a TSA of a record shorter
        # than a revolution) cannot be standardised: left out
        self.keep_ = np.all(np.isfinite(s), axis=0)
        if not self.keep_.any():
            raise ValueError("no score component is finite on every healthy run")
        self.calibration_ = calibrate(s[:, self.keep_], false_alarm=self.false_alarm)
        return self

    def statistic(self, scores: NDArray[np.float64]) -> NDArray[np.float64]:
        """Largest standardised component of each run [healthy std]."""
        s = np.asarray(scores, dtype=np.float64)[:, self.keep_]
        s = np.where(np.isfinite(s), s, -np.inf)
        return np.asarray(self.calibration_.statistic(s), dtype=np.float64)

    @property
    def threshold(self) -> float:
        """The threshold on :meth:`statistic` [healthy std]."""
        return float(self.calibration_.z_threshold)

    def decide(self, scores: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Return True where a run is declared spalled."""
        return self.statistic(scores) > self.threshold
