"""``load_model`` and ``evaluate_model``: a saved model directory applied to new data.

:func:`load_model` reads ``config.json`` (refusing another format version),
then the weights through :mod:`diagnose.models.persist` (which never runs
code). :class:`TrainedModel` predicts dataset runs and recordings after
checking that their gear pair, sampling rate and channels are the model's.
:func:`evaluate_model` scores a dataset: when it is the dataset the model was
trained on (same manifest hash), only its test runs are scored, never a
training or validation run; another dataset is scored on all its usable runs.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from diagnose.models.config import (
    channel_sources,
    check_dataset,
    check_recording,
    manifest_hash,
    read_config,
)
from diagnose.models.predictions import Predictions, calibrated, score_metrics
from synth.dataset import open_dataset

__all__ = ["TrainedModel", "evaluate_model", "load_model"]


class TrainedModel:
    """A loaded model directory.

    Attributes
    ----------
    config : dict
        ``config.json``.
    """

    def __init__(self, directory: Path, config: dict[str, Any]) -> None:
        self.directory = directory
        self.config = config
        if config["model"] == "cnn":
            from diagnose.models.cnn_model import CNNModel

            self._impl: Any = CNNModel(config, directory)
        else:
            from diagnose.models.classical_model import ClassicalModel

            self._impl = ClassicalModel(config, directory)

    def predict_dataset(self, dataset: Any, run_ids: NDArray[np.int64]) -> Predictions:
        """Calibrated predictions of some runs of a dataset."""
        check_dataset(self.config, dataset)
        return calibrated(
            self._impl.scores_dataset(dataset, run_ids), self.config["calibration"]
        )

    def predict_features(self, features: NDArray[np.float64]) -> Predictions:
        """Calibrated predictions from GearFeatures rows (classical models only).

        ``features`` must be what the model's own feature step computes of
        its records (:func:`~diagnose.models.record_features.record_features`
        with the model's pair, channels and tach), e.g. of records re-noised
        by the benchmark.
        """
        if self.config["model"] == "cnn":
            raise ValueError("the cnn reads signals, not features: use predict_dataset")
        F = np.asarray(features, dtype=np.float64)
        return calibrated(self._impl.scores_features(F), self.config["calibration"])

    def check_recording(self, recording: Any, *, teeth: tuple[int, int]) -> None:
        """Refuse a recording of another gear pair, fs or channel set (one line)."""
        check_recording(
            self.config,
            teeth=tuple(teeth),
            fs=float(recording.fs),
            channels=tuple(recording.channels),
        )

    def predict_recording(
        self, recording: Any, *, teeth: tuple[int, int], rpm: float | None = None
    ) -> dict[str, Any]:
        """Return the model's verdict on a recording (the report's ``model`` key).

        Parameters
        ----------
        recording : diagnose.io.Recording
            Must hold the model's accelerometer channels at its ``fs``.
        teeth : (int, int)
            The recording's pinion and gear tooth counts.
        rpm : float, optional
            Constant pinion speed, used when the recording has no pulse tach.
        """
        self.check_recording(recording, teeth=teeth)
        names = zip(self.config["channels"], channel_sources(self.config), strict=True)
        acc = np.stack(
            [
                recording.channel(c if c in recording.channels else src)
                for c, src in names
            ]
        )
        tach = (
            recording.tach if getattr(recording, "tach_kind", None) == "pulse" else None
        )
        if tach is None and rpm is None:
            rpm = _metadata_rpm(recording)
        scores, n = self._impl.scores_record(acc, tach, rpm)
        pred = calibrated(scores, self.config["calibration"])
        return _model_key(self, pred, n)


def _metadata_rpm(recording: Any) -> float | None:
    value = getattr(recording, "metadata", {}).get("speed_rpm")
    try:
        return float(value) if value is not None else None
    except ValueError:
        return None


def _model_key(
    model: TrainedModel, pred: Predictions, n_windows: int
) -> dict[str, Any]:
    from diagnose.models.tasks import SIZE_TARGETS

    cfg = model.config
    out: dict[str, Any] = {
        "directory": str(model.directory),
        "model": cfg["model"],
        "tasks": cfg["tasks"],
        "segments": n_windows,
    }
    if pred.spall_probability is not None:
        out["spall_probability"] = float(pred.spall_probability[0])
        out["spall_detected"] = bool(pred.spall_detected[0])
        out["threshold"] = float(cfg["calibration"]["detect"]["threshold"])
    if pred.severity_probability is not None:
        p = pred.severity_probability[0]
        out["severity"] = cfg["severity_names"][int(np.argmax(p))]
        out["severity_probability"] = dict(
            zip(cfg["severity_names"], map(float, p), strict=True)
        )
    if pred.size is not None:
        level = 1 - cfg["calibration"]["size"]["alpha"]
        out["size"] = {
            t.name: {
                "value": float(pred.size[0, j]),
                "lower": float(pred.size_lower[0, j]),
                "upper": float(pred.size_upper[0, j]),
                "unit": t.unit,
            }
            for j, t in enumerate(SIZE_TARGETS)
        }
        out["size_interval"] = f"{level:.0%} split-conformal, valid if spalled"
    return out


def load_model(directory: str | os.PathLike[str]) -> TrainedModel:
    """Load a model directory written by :func:`diagnose.models.train_model`.

    Raises
    ------
    OSError
        No such directory, or a file missing.
    ValueError
        Another format version, or a model file that is not what was saved.
    """
    d = Path(directory)
    return TrainedModel(d, read_config(d))


def evaluate_model(
    directory: str | os.PathLike[str], data: str | os.PathLike[str]
) -> dict[str, Any]:
    """Metrics of a saved model on a dataset.

    Returns
    -------
    dict
        ``runs`` ("test runs of the training split" or "all usable runs"),
        ``metrics`` (by set: ``test`` and, on the training dataset, the
        interpolation / extrapolation groups) and ``_predictions`` /
        ``_labels`` for plotting.
    """
    model = load_model(directory)
    dataset = open_dataset(data)
    check_dataset(model.config, dataset)
    split = model.config["split"]
    if manifest_hash(dataset.manifest) == model.config["dataset"]["manifest_sha256"]:
        ids = np.asarray(split["test"], dtype=np.int64)
        which = f"test runs of the training split (held out by {split['by']})"
        groups = {
            g: np.asarray(split[f"test_{g}"], np.int64)
            for g in ("interpolation", "extrapolation")
            if split.get(f"test_{g}")
        }
    else:
        ids = dataset.usable().index.to_numpy(np.int64)
        which = "all usable runs (not the training dataset)"
        groups = {}
    from diagnose.models.tasks import check_tasks

    check_tasks(dataset.labels.loc[ids], tuple(model.config["tasks"]), str(dataset.url))
    pred = model.predict_dataset(dataset, ids)
    labels = dataset.labels.loc[ids]
    metrics = {"test": score_metrics(pred, labels)}
    for g, gids in groups.items():
        pos = np.searchsorted(ids, gids)
        from diagnose.models.train import _take

        metrics[f"test_{g}"] = score_metrics(_take(pred, pos), dataset.labels.loc[gids])
    return {
        "model": model.config["model"],
        "tasks": model.config["tasks"],
        "dataset": str(dataset.url),
        "runs": which,
        "n_runs": int(ids.size),
        "metrics": metrics,
        "_predictions": pred,
        "_labels": labels,
    }
