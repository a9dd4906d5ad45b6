"""From a model's raw scores to calibrated run-level predictions, and back to metrics.

A model (classical or CNN) gives, per run, a detection score, severity
logits and size outputs on the model scale (mm and log mm^3, see
:mod:`diagnose.models.tasks`). :func:`fit_calibration` fits, on the
validation runs, Platt scaling of the detection score, a temperature for the
severity logits and split-conformal half-widths of the sizes (90 % by
default); :func:`calibrated` applies them, giving :class:`Predictions`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from diagnose.models.calibration import (
    conformal_halfwidth,
    fit_platt,
    fit_temperature,
    platt,
    softmax,
)
from diagnose.models.metrics import classification_metrics, size_metrics
from diagnose.models.tasks import (
    SIZE_TARGETS,
    detect_target,
    severity_target,
    size_from_model,
    size_target,
)

__all__ = ["Predictions", "Scores", "calibrated", "fit_calibration", "score_metrics"]

ALPHA = 0.1
"""Miscoverage of the size intervals (90 % intervals)."""


@dataclass(frozen=True, slots=True)
class Scores:
    """Uncalibrated run-level outputs of a model (None for a task not trained).

    Attributes
    ----------
    detect : ndarray, shape (n,)
        Detection score (logit or margin).
    severity : ndarray, shape (n, n_classes)
        Severity logits.
    size : ndarray, shape (n, 4)
        Sizes on the model scale: mm, and log(volume / mm^3).
    """

    detect: NDArray[np.float64] | None
    severity: NDArray[np.float64] | None
    size: NDArray[np.float64] | None


@dataclass(frozen=True, slots=True)
class Predictions:
    """Calibrated run-level predictions (None for a task not trained).

    Attributes
    ----------
    spall_probability : ndarray, shape (n,)
    spall_detected : ndarray of bool, shape (n,)
        ``spall_probability >= threshold`` (the threshold chosen on the
        validation runs).
    severity_probability : ndarray, shape (n, n_classes)
    size, size_lower, size_upper : ndarray, shape (n, 4)
        Width, length, depth [mm] and removed volume [mm^3], with the
        calibrated interval (valid for a spalled run).
    """

    spall_probability: NDArray[np.float64] | None
    spall_detected: NDArray[np.bool_] | None
    severity_probability: NDArray[np.float64] | None
    size: NDArray[np.float64] | None
    size_lower: NDArray[np.float64] | None
    size_upper: NDArray[np.float64] | None


def fit_calibration(scores: Scores, labels: pd.DataFrame) -> dict[str, Any]:
    """Fit the calibration on the validation runs' scores and labels."""
    out: dict[str, Any] = {}
    if scores.detect is not None:
        y = detect_target(labels)
        a, b = fit_platt(scores.detect, y)
        out["detect"] = {
            "method": "platt",
            "a": a,
            "b": b,
            "threshold": _best_threshold(platt(scores.detect, a, b), y),
        }
    if scores.severity is not None:
        t = fit_temperature(scores.severity, severity_target(labels))
        out["severity"] = {"method": "temperature", "temperature": t}
    if scores.size is not None:
        truth = size_target(labels)
        spalled = np.isfinite(truth).all(axis=1)
        res = np.abs(scores.size[spalled] - truth[spalled])
        out["size"] = {
            "method": "split conformal, absolute residuals on the model scale",
            "alpha": ALPHA,
            "n_validation": int(spalled.sum()),
            "halfwidth": [
                conformal_halfwidth(res[:, j], ALPHA) for j in range(res.shape[1])
            ],
        }
    return out


def _best_threshold(p: NDArray[np.float64], y: NDArray[np.int64]) -> float:
    """Return the probability threshold of the best validation balanced accuracy.

    With 3 spalled runs to 1 healthy, a calibrated probability rarely falls
    below 0.5 for a weak detector; the decision threshold is therefore chosen
    on the validation runs (midway between neighbouring probabilities).
    """
    if len(np.unique(y)) < 2:
        return 0.5
    cand = np.unique(p)
    mids = np.concatenate([[0.0], (cand[1:] + cand[:-1]) / 2, [1.0]])
    best, best_ba = 0.5, -1.0
    for t in mids:
        pred = p >= t
        ba = 0.5 * (np.mean(pred[y == 1]) + np.mean(~pred[y == 0]))
        if ba > best_ba + 1e-12:
            best, best_ba = float(t), float(ba)
    return best


def calibrated(scores: Scores, calibration: dict[str, Any]) -> Predictions:
    """Apply a fitted calibration to scores."""
    p_det = detected = p_sev = size = lo = hi = None
    if scores.detect is not None:
        c = calibration["detect"]
        p_det = platt(scores.detect, c["a"], c["b"])
        detected = p_det >= c["threshold"]
    if scores.severity is not None:
        p_sev = softmax(scores.severity, calibration["severity"]["temperature"])
    if scores.size is not None:
        q = np.array(
            [np.inf if h is None else h for h in calibration["size"]["halfwidth"]],
            dtype=np.float64,
        )
        size = size_from_model(scores.size)
        lo = size_from_model(scores.size - q)
        hi = size_from_model(scores.size + q)
        for j, t in enumerate(SIZE_TARGETS):
            if not t.log:
                size[:, j] = np.maximum(size[:, j], 0.0)
                lo[:, j] = np.maximum(lo[:, j], 0.0)
    return Predictions(p_det, detected, p_sev, size, lo, hi)


def score_metrics(pred: Predictions, labels: pd.DataFrame) -> dict[str, Any]:
    """Score predictions against the label rows of the same runs."""
    out: dict[str, Any] = {"n_runs": len(labels)}
    if pred.spall_probability is not None:
        y = detect_target(labels)
        assert pred.spall_detected is not None
        out["detect"] = classification_metrics(
            y, pred.spall_probability, decided=pred.spall_detected.astype(np.int64)
        )
        out["detect"]["by_spall_level"] = _recall_by_level(labels, pred.spall_detected)
    if pred.severity_probability is not None:
        out["severity"] = classification_metrics(
            severity_target(labels), pred.severity_probability
        )
    if pred.size is not None:
        truth = size_from_model(size_target(labels))
        spalled = np.isfinite(truth).all(axis=1)
        assert pred.size_lower is not None and pred.size_upper is not None
        out["size"] = size_metrics(
            truth[spalled],
            pred.size[spalled],
            pred.size_lower[spalled],
            pred.size_upper[spalled],
        )
    return out


def _recall_by_level(
    labels: pd.DataFrame, detected: NDArray[np.bool_]
) -> dict[str, Any]:
    """Return the detection rate by spall level (and the healthy false-alarm rate)."""
    if "spall_level" not in labels.columns:
        return {}
    out: dict[str, Any] = {}
    spalled = labels["spalled"].to_numpy(bool)
    level = labels["spall_level"].to_numpy(np.int64)
    if (~spalled).any():
        out["healthy_false_alarm"] = float(detected[~spalled].mean())
    for lv in np.unique(level[spalled]):
        m = spalled & (level == lv)
        name = "between levels" if lv < 0 else f"L{lv + 1}"
        out[name] = {"n": int(m.sum()), "detected": float(detected[m].mean())}
    return out
