"""The verdict without a healthy baseline: the physics score against a threshold.

``score`` is the per-shaft score of :func:`diagnose.fault_score.physics_score`
[dB]. The score of a healthy gearbox depends on the machine, the sensor
position and the record length, so no universal threshold exists:

1. with healthy baseline recordings the verdict is the band scan of
   :mod:`diagnose.recording_verdict` instead (the envelope lines in the
   demodulation band where the record most exceeds its baseline);
2. ``threshold_db``: a threshold the user calibrated elsewhere, applied to both
   shafts' scores (the suspect is the higher-scoring shaft);
3. neither: ``spall_detected`` and ``suspect_shaft`` are ``None`` and the
   score is reported uncalibrated. A verdict from an uncalibrated score would
   be a guess.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from diagnose.fault_score import SHAFTS

__all__ = ["verdict"]


def verdict(
    score_db: NDArray[np.float64] | None, *, threshold_db: float | None
) -> dict[str, Any]:
    """Decide the verdict of one analysed signal from its physics score.

    Parameters
    ----------
    score_db : ndarray, shape (2,), or None
        Per-shaft score of the analysed signal [dB], in the order of
        :data:`~diagnose.fault_score.SHAFTS`; None when it was not computed
        (gear tooth count unknown).
    threshold_db : float or None
        Explicit threshold [dB].

    Returns
    -------
    dict
        ``spall_detected`` (bool or None), ``score`` [dB] and
        ``suspect_shaft`` of the higher-scoring shaft, ``threshold`` [dB] and
        ``threshold_source``.
    """
    if score_db is None:
        if threshold_db is not None:
            raise ValueError(
                "--threshold applies to the physics score, which needs both tooth "
                "counts: give --teeth Z_PINION Z_GEAR, or a --baseline"
            )
        return {
            "spall_detected": None,
            "score": None,
            "suspect_shaft": None,
            "threshold": None,
            "threshold_source": "none given: use --baseline healthy recordings",
        }
    if threshold_db is not None:
        return _given_threshold(score_db, threshold_db)
    j = int(np.argmax(score_db))
    return {
        "spall_detected": None,
        "score": float(score_db[j]),
        "suspect_shaft": None,
        "threshold": None,
        "threshold_source": "none given: use --baseline healthy recordings or "
        "--threshold",
    }


def _given_threshold(
    score_db: NDArray[np.float64], threshold_db: float
) -> dict[str, Any]:
    """Verdict against a threshold the user calibrated elsewhere [dB]."""
    thr = float(threshold_db)
    if not math.isfinite(thr):
        raise ValueError(f"threshold must be a finite number [dB], got {threshold_db}")
    j = int(np.argmax(score_db))
    return {
        "spall_detected": bool(score_db[j] > thr),
        "score": float(score_db[j]),
        "suspect_shaft": SHAFTS[j],
        "threshold": thr,
        "threshold_source": "given threshold",
    }
