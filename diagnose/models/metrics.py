"""The figures a model is judged by (docs/models.md), on run-level predictions.

Detection and severity: balanced accuracy, macro-F1, AUROC (one-vs-rest,
macro, for severity), expected calibration error. Sizing, per target: MAE and
RMSE (mm, or mm^3 for the volume), R^2, Spearman's rho and the coverage of the
calibrated intervals. A metric that a set of runs cannot define (AUROC on one
class, R^2 of fewer than two runs) is NaN, written as null in JSON.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from diagnose.models.calibration import expected_calibration_error
from diagnose.models.tasks import SIZE_TARGETS

__all__ = ["classification_metrics", "size_metrics"]


def classification_metrics(
    y: NDArray[np.int64],
    prob: NDArray[np.float64],
    decided: NDArray[np.int64] | None = None,
) -> dict[str, Any]:
    """Balanced accuracy, macro-F1, AUROC, ECE and the confusion matrix.

    Parameters
    ----------
    y : ndarray of int, shape (n,)
        True classes.
    prob : ndarray, shape (n,) or (n, n_classes)
        Calibrated probability of class 1 (binary) or of every class.
    decided : ndarray of int, shape (n,), optional
        The decisions (default: the most probable class); balanced accuracy,
        macro-F1 and the confusion matrix count these.

    Returns
    -------
    dict
        ``n``, ``balanced_accuracy``, ``macro_f1``, ``auroc``, ``ece`` and
        ``confusion`` (rows true, columns predicted, over the classes of the
        model).
    """
    from sklearn.metrics import (
        balanced_accuracy_score,
        confusion_matrix,
        f1_score,
        roc_auc_score,
    )

    p = np.column_stack([1 - prob, prob]) if prob.ndim == 1 else prob
    pred = p.argmax(axis=1) if decided is None else np.asarray(decided)
    labels = np.arange(p.shape[1])
    out: dict[str, Any] = {"n": len(y)}
    if len(y) == 0:
        return out | {
            "balanced_accuracy": math.nan,
            "macro_f1": math.nan,
            "auroc": math.nan,
            "ece": math.nan,
            "confusion": [],
        }
    out["balanced_accuracy"] = float(balanced_accuracy_score(y, pred))
    present = np.unique(y)
    out["macro_f1"] = float(
        f1_score(y, pred, labels=present, average="macro", zero_division=0)
    )
    out["auroc"] = _auroc(y, p, present, roc_auc_score)
    out["ece"] = expected_calibration_error(prob, y)
    out["confusion"] = confusion_matrix(y, pred, labels=labels).tolist()
    return out


def _auroc(
    y: NDArray[np.int64], p: NDArray[np.float64], present: NDArray[np.int64], roc: Any
) -> float:
    if len(present) < 2:
        return math.nan
    if p.shape[1] == 2:
        return float(roc(y, p[:, 1]))
    # one-vs-rest over the classes present, each against the rest
    scores = [roc((y == k).astype(int), p[:, k]) for k in present]
    return float(np.mean(scores))


def size_metrics(
    true: NDArray[np.float64],
    pred: NDArray[np.float64],
    lower: NDArray[np.float64] | None = None,
    upper: NDArray[np.float64] | None = None,
) -> dict[str, Any]:
    """MAE, RMSE, R^2, Spearman's rho and interval coverage per size target.

    Parameters
    ----------
    true, pred : ndarray, shape (n, 4)
        True and predicted sizes in reported units (mm, mm^3), columns as
        :data:`~diagnose.models.tasks.SIZE_TARGETS`.
    lower, upper : ndarray, shape (n, 4), optional
        The calibrated interval.

    Returns
    -------
    dict
        One dict per target name with ``unit``, ``n``, ``mae``, ``rmse``,
        ``r2``, ``spearman`` and ``coverage``; the volume's R^2 and rho are
        also given on log volume (``r2_log``).
    """
    from scipy.stats import spearmanr

    out: dict[str, Any] = {}
    for j, t in enumerate(SIZE_TARGETS):
        yt, yp = true[:, j], pred[:, j]
        ok = np.isfinite(yt) & np.isfinite(yp)
        yt, yp = yt[ok], yp[ok]
        m: dict[str, Any] = {"unit": t.unit, "n": int(ok.sum())}
        err = yp - yt
        m["mae"] = float(np.mean(np.abs(err))) if err.size else math.nan
        m["rmse"] = float(np.sqrt(np.mean(err**2))) if err.size else math.nan
        m["r2"] = _r2(yt, yp)
        if t.log:
            m["r2_log"] = _r2(np.log(yt), np.log(yp)) if yt.size else math.nan
        m["spearman"] = (
            float(spearmanr(yt, yp).statistic)
            if yt.size > 2 and np.ptp(yt) > 0 and np.ptp(yp) > 0
            else math.nan
        )
        if lower is not None and upper is not None:
            lo, hi = lower[ok, j], upper[ok, j]
            m["coverage"] = (
                float(np.mean((yt >= lo) & (yt <= hi))) if yt.size else math.nan
            )
        out[t.name] = m
    return out


def _r2(yt: NDArray[np.float64], yp: NDArray[np.float64]) -> float:
    if yt.size < 2 or np.ptp(yt) == 0:
        return math.nan
    return float(1.0 - np.sum((yp - yt) ** 2) / np.sum((yt - yt.mean()) ** 2))
