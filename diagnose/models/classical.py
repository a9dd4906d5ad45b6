"""Classical pipelines: per-channel gear features, scaling, and a scikit-learn model.

For every task the pipeline is

``GearFeatures`` (every accelerometer channel, order-tracked from the tach)
→ ``SimpleImputer`` (median; the TSA features of a too-short record are NaN)
→ ``StandardScaler`` → the model,

with the model one of

=======  ======================================  ===================================
model    detect / severity                       size (four standardised outputs)
=======  ======================================  ===================================
``rf``   ``RandomForestClassifier`` (200 trees,  ``RandomForestRegressor`` (200
         balanced class weights)                 trees)
``hgb``  ``HistGradientBoostingClassifier``      a ``HistGradientBoostingRegressor``
         (balanced class weights)                per output
``svm``  ``SVC`` (RBF, balanced class weights)   an ``SVR`` (RBF) per output
=======  ======================================  ===================================

The size model sits in a ``TransformedTargetRegressor`` that standardises the
targets. Every fitted step lives in the pipeline and is fitted on the training
runs only (:func:`fit_pipeline`); the calibration of the scores is fitted
afterwards on the validation runs (:mod:`diagnose.models.calibration`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.pipeline import Pipeline

from diagnose.features import GearFeatures

__all__ = ["CLASSICAL", "fit_pipeline", "make_pipeline", "pipeline_scores"]

CLASSICAL = ("rf", "hgb", "svm")
"""The classical models of ``gearspall train --model``."""


def _estimator(model: str, task: str, seed: int, trees: int) -> Any:
    from sklearn.compose import TransformedTargetRegressor
    from sklearn.ensemble import (
        HistGradientBoostingClassifier,
        HistGradientBoostingRegressor,
        RandomForestClassifier,
        RandomForestRegressor,
    )
    from sklearn.multioutput import MultiOutputRegressor
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC, SVR

    if task in ("detect", "severity"):
        return {
            "rf": lambda: RandomForestClassifier(
                n_estimators=trees,
                class_weight="balanced",
                min_samples_leaf=2,
                random_state=seed,
                n_jobs=2,
            ),
            "hgb": lambda: HistGradientBoostingClassifier(
                class_weight="balanced", random_state=seed
            ),
            "svm": lambda: SVC(kernel="rbf", class_weight="balanced"),
        }[model]()
    regressor = {
        "rf": lambda: RandomForestRegressor(
            n_estimators=trees, min_samples_leaf=2, random_state=seed, n_jobs=2
        ),
        "hgb": lambda: MultiOutputRegressor(
            HistGradientBoostingRegressor(random_state=seed)
        ),
        "svm": lambda: MultiOutputRegressor(SVR(kernel="rbf")),
    }[model]()
    return TransformedTargetRegressor(regressor=regressor, transformer=StandardScaler())


def make_pipeline(
    model: str, task: str, features: GearFeatures, *, seed: int, trees: int = 200
) -> Pipeline:
    """Return the unfitted pipeline of a classical model for a task.

    Parameters
    ----------
    model : {"rf", "hgb", "svm"}
    task : {"detect", "severity", "size"}
    features : GearFeatures
        The first step.
    seed : int
        ``random_state`` of the forest and the boosting.
    trees : int, default 200
        Trees of the random forest (its skops file grows with them) [-].
    """
    from sklearn.impute import SimpleImputer
    from sklearn.preprocessing import StandardScaler

    if model not in CLASSICAL:
        raise ValueError(f"model must be one of {', '.join(CLASSICAL)}, got {model!r}")
    return Pipeline(
        [
            ("features", features),
            ("impute", SimpleImputer(strategy="median", keep_empty_features=True)),
            ("scale", StandardScaler()),
            ("model", _estimator(model, task, seed, trees)),
        ]
    )


def fit_pipeline(
    pipe: Pipeline,
    first_record: NDArray[np.float64],
    features: NDArray[np.float64],
    y: NDArray[Any],
) -> Pipeline:
    """Fit a pipeline on training runs whose features are already computed.

    The feature step learns nothing (it only checks the record shape, here
    on one training record); every later step is fitted on ``features``,
    the training runs' feature matrix, exactly as ``pipe.fit`` on the
    records would, without holding the records in memory.
    """
    pipe.steps[0][1].fit(first_record)
    Pipeline(pipe.steps[1:]).fit(features, y)
    return pipe


def pipeline_scores(
    pipe: Pipeline, features: NDArray[np.float64], task: str, n_classes: int = 2
) -> Any:
    """Uncalibrated scores from a fitted pipeline's steps after the features.

    Returns the detection score (a logit, or the SVM margin) of shape (n,),
    the severity logits (n, n_classes) (log-probabilities, or the SVM's
    one-vs-rest decision values), or the size outputs (n, 4).
    """
    tail = Pipeline(pipe.steps[1:])
    # a forest predicting on several threads adds its trees' outputs in the
    # order the threads finish: the last bits of the scores would vary
    jobs = {k: v for k, v in tail.get_params().items() if k.endswith("n_jobs")}
    tail.set_params(**dict.fromkeys(jobs, 1))
    try:
        return _scores(tail, pipe, features, task, n_classes)
    finally:
        tail.set_params(**jobs)


def _scores(
    tail: Pipeline,
    pipe: Pipeline,
    features: NDArray[np.float64],
    task: str,
    n_classes: int,
) -> Any:
    if task == "size":
        return np.asarray(tail.predict(features), dtype=np.float64).reshape(
            len(features), -1
        )
    est = pipe.steps[-1][1]
    if type(est).__name__ == "RandomForestClassifier":
        p = np.clip(tail.predict_proba(features), 1e-3, 1 - 1e-3)
        d = np.log(p[:, 1] / p[:, 0]) if task == "detect" else np.log(p)
    else:
        d = np.asarray(tail.decision_function(features), dtype=np.float64)
    if task == "detect":
        return d
    if d.ndim == 1:  # two classes only
        d = np.column_stack([-d, d]) / 2
    return _all_classes(d, est.classes_, n_classes)


def _all_classes(
    d: NDArray[np.float64], classes: NDArray[np.int64], n_classes: int
) -> NDArray[np.float64]:
    """Spread logits over all ``n_classes``; a class absent in training gets -30."""
    out = np.full((d.shape[0], n_classes), -30.0)
    out[:, np.asarray(classes, dtype=np.int64)] = d
    return out
