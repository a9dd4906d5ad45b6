"""The detection and sizing figures of one method on one set of runs.

Detection: balanced accuracy, macro-F1 and AUROC of the run decisions and
scores, expected calibration error where the method gives a probability, the
false-alarm rate on the healthy runs, the detection rate by spall size level,
and the balanced accuracy on the healthy runs plus the spalls at or above
Table 1's size (the goals of ``docs/benchmark.md`` are stated on it). Sizing
(models only): :func:`diagnose.models.metrics.size_metrics` on the spalled
runs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from diagnose.models.metrics import classification_metrics
from diagnose.models.predictions import Predictions
from synth import Spall

__all__ = ["TABLE1_VOLUME", "detection_figures", "sizing_figures"]

TABLE1_VOLUME = Spall.paper().removed_volume
"""Removed volume of Table 1's spall (4 x 16 x 2 mm, about 67 mm^3) [m^3]."""


def _level_names(labels: pd.DataFrame) -> NDArray[np.str_]:
    level = None
    if "spall_level" in labels:
        level = labels["spall_level"].to_numpy(np.int64)
    spalled = labels["spalled"].to_numpy(bool)
    if level is None:
        return np.where(spalled, "spalled", "healthy")
    return np.array(
        [
            "healthy" if not s else ("between levels" if lv < 0 else f"L{lv + 1}")
            for s, lv in zip(spalled, level, strict=True)
        ]
    )


def detection_figures(
    labels: pd.DataFrame,
    score: NDArray[np.float64],
    decided: NDArray[np.bool_],
    probability: NDArray[np.float64] | None = None,
) -> dict[str, Any]:
    """Return the detection figures of one method on the runs of ``labels``.

    Parameters
    ----------
    labels : DataFrame
        Label rows of the runs.
    score : ndarray, shape (n,)
        Larger means more suspicious (AUROC).
    decided : ndarray of bool, shape (n,)
        The method's decisions.
    probability : ndarray, shape (n,), optional
        Calibrated probability of a spall (ECE); NaN ECE without.
    """
    from sklearn.metrics import balanced_accuracy_score, f1_score, roc_auc_score

    y = labels["spalled"].to_numpy(np.int64)
    d = np.asarray(decided, dtype=bool)
    s = np.asarray(score, dtype=np.float64)
    out: dict[str, Any] = {"n": int(y.size), "n_spalled": int(y.sum())}
    two = y.size and 0 < y.sum() < y.size
    if probability is not None:
        m = classification_metrics(y, np.asarray(probability), d.astype(np.int64))
        out["ece"] = m["ece"]
    else:
        out["ece"] = math.nan
    out["balanced_accuracy"] = float(balanced_accuracy_score(y, d)) if two else math.nan
    out["macro_f1"] = (
        float(f1_score(y, d, average="macro", zero_division=0)) if two else math.nan
    )
    finite = np.where(np.isfinite(s), s, np.nanmin(s[np.isfinite(s)], initial=0) - 1)
    out["auroc"] = float(roc_auc_score(y, finite)) if two else math.nan
    out["false_alarm"] = float(d[y == 0].mean()) if (y == 0).any() else math.nan
    vol = labels["removed_volume"].to_numpy(np.float64)
    big = (y == 0) | (vol >= TABLE1_VOLUME * (1 - 1e-9))
    yb = y[big]
    out["balanced_accuracy_table1"] = (
        float(balanced_accuracy_score(yb, d[big]))
        if yb.size and 0 < yb.sum() < yb.size
        else math.nan
    )
    names = _level_names(labels)
    out["by_level"] = {
        n: float(d[names == n].mean())
        for n in sorted(set(names.tolist()))
        if n != "healthy"
    }
    return out


def sizing_figures(labels: pd.DataFrame, pred: Predictions) -> dict[str, Any] | None:
    """Sizing figures of the spalled runs (None when the model does not size)."""
    if pred.size is None:
        return None
    from diagnose.models.metrics import size_metrics
    from diagnose.models.tasks import size_from_model, size_target

    truth = size_from_model(size_target(labels))
    spalled = np.isfinite(truth).all(axis=1)
    if not spalled.any():
        return None
    assert pred.size_lower is not None and pred.size_upper is not None
    return size_metrics(
        truth[spalled],
        pred.size[spalled],
        pred.size_lower[spalled],
        pred.size_upper[spalled],
    )
