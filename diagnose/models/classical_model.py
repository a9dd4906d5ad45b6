"""Training, saving and applying the classical pipelines (no torch).

:func:`train_classical` fits one pipeline per task
(:func:`diagnose.models.classical.make_pipeline`) on the training runs'
features, writes each with skops, and returns the validation and test
scores. :class:`ClassicalModel` is the loaded form.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from diagnose.features import GearFeatures
from diagnose.models.classical import fit_pipeline, make_pipeline, pipeline_scores
from diagnose.models.persist import load_sklearn, save_sklearn
from diagnose.models.predictions import Scores
from diagnose.models.record_features import (
    constant_speed_tach,
    feature_matrix,
    record_features,
)
from diagnose.models.tasks import detect_target, severity_target, size_target
from synth.dataset import Dataset

__all__ = ["ClassicalModel", "train_classical"]

_TARGETS = {"detect": detect_target, "severity": severity_target, "size": size_target}


def train_classical(
    dataset: Dataset,
    sets: dict[str, NDArray[np.int64]],
    *,
    model: str,
    tasks: tuple[str, ...],
    teeth: tuple[int, int],
    channels: tuple[str, ...],
    tach: str,
    n_classes: int,
    seed: int,
    out: Path,
    trees: int = 200,
    progress: Callable[[str, dict[str, float]], None] | None = None,
) -> dict[str, Any]:
    """Fit, save and score the pipelines of the given tasks.

    Returns
    -------
    dict
        ``config`` (the part of config.json: features, files), ``scores``
        (validation and test :class:`Scores`) and ``history`` (learning curve
        rows: training fraction, task, validation metric).
    """
    feats = record_features(dataset.fs, teeth, channels, tach)
    ids = {k: sets[k] for k in ("train", "validation", "test")}
    every = np.concatenate(list(ids.values()))
    F_all = feature_matrix(dataset, every, feats)
    F = dict(
        zip(
            ids,
            np.split(F_all, np.cumsum([v.size for v in ids.values()])[:-1]),
            strict=True,
        )
    )
    first = dataset.load(ids["train"][:1], [*channels, tach])
    lab = {k: dataset.labels.loc[v] for k, v in ids.items()}
    files, history = {}, []
    scores: dict[str, dict[str, Any]] = {"validation": {}, "test": {}}
    for task in tasks:
        y = _TARGETS[task](lab["train"])
        keep = np.isfinite(y).all(axis=1) if task == "size" else np.ones(len(y), bool)
        opts = {"seed": seed, "trees": trees}
        history += _learning_curve(model, task, feats, first, F, lab, keep, opts)
        pipe = make_pipeline(model, task, feats, **opts)
        fit_pipeline(pipe, first, F["train"][keep], y[keep])
        s = pipeline_scores(pipe, F["validation"], task, n_classes)
        yv = _TARGETS[task](lab["validation"])
        history.append(
            {
                "task": task,
                "train_fraction": 1.0,
                "n_train": int(keep.sum()),
                "val_metric": _metric(task, s, yv),
            }
        )
        path = out / f"{task}.skops"
        files[task] = {"path": path.name, "sha256": save_sklearn(pipe, path)}
        for part in ("validation", "test"):
            scores[part][task] = pipeline_scores(pipe, F[part], task, n_classes)
        if progress is not None:
            progress(task, history[-1])
    return {
        "config": {
            "features": feats.get_params() | {"channels": list(feats.channels)},
            "files": files,
        },
        "scores": {
            k: Scores(v.get("detect"), v.get("severity"), v.get("size"))
            for k, v in scores.items()
        },
        "history": history,
    }


def _learning_curve(
    model: str,
    task: str,
    feats: GearFeatures,
    first: NDArray[np.float32],
    F: dict[str, NDArray[np.float64]],
    lab: dict[str, Any],
    keep: NDArray[np.bool_],
    opts: dict[str, int],
) -> list[dict[str, Any]]:
    """Score the pipeline fitted on growing shares of the training runs (validation)."""
    rows = []
    y = _TARGETS[task](lab["train"])
    yv = _TARGETS[task](lab["validation"])
    order = np.random.default_rng(opts["seed"]).permutation(len(y))
    n_classes = int(max(np.nanmax(y), np.nanmax(yv))) + 1 if task != "size" else 0
    for frac in (0.25, 0.5, 0.75):
        sub = np.sort(order[: max(4, round(frac * len(y)))])
        sub = sub[keep[sub]]
        if task != "size" and len(np.unique(y[sub])) < 2:
            continue
        pipe = fit_pipeline(
            make_pipeline(model, task, feats, **opts), first, F["train"][sub], y[sub]
        )
        s = pipeline_scores(pipe, F["validation"], task, n_classes)
        rows.append(
            {
                "task": task,
                "train_fraction": frac,
                "n_train": int(sub.size),
                "val_metric": _metric(task, s, yv),
            }
        )
    return rows


def _metric(task: str, s: NDArray[np.float64], y: NDArray[Any]) -> float:
    """Balanced accuracy (detect, severity) or size MAE on the model scale."""
    if task == "size":
        ok = np.isfinite(y).all(axis=1)
        return float(np.mean(np.abs(s[ok] - y[ok]))) if ok.any() else float("nan")
    pred = (s > 0).astype(int) if task == "detect" else s.argmax(axis=1)
    return float(np.mean([np.mean(pred[y == k] == k) for k in np.unique(y)]))


class ClassicalModel:
    """Loaded classical pipelines of a model directory."""

    def __init__(self, config: dict[str, Any], directory: Path) -> None:
        self.config = config
        self.pipes = {
            task: load_sklearn(directory / f["path"], f["sha256"])
            for task, f in config["files"].items()
        }
        self.channels = tuple(config["channels"])
        self.tach = config["tach"]
        self.n_classes = len(config["severity_names"])

    def _from_features(self, F: NDArray[np.float64]) -> Scores:
        s = {t: pipeline_scores(p, F, t, self.n_classes) for t, p in self.pipes.items()}
        return Scores(s.get("detect"), s.get("severity"), s.get("size"))

    def scores_features(self, F: NDArray[np.float64]) -> Scores:
        """Scores of feature rows computed by the pipelines' own feature step."""
        after = next(iter(self.pipes.values())).steps[1][1]
        expected = getattr(after, "n_features_in_", F.shape[-1])
        if F.ndim != 2 or F.shape[1] != expected:
            raise ValueError(f"features must have shape (n, {expected}), got {F.shape}")
        return self._from_features(F)

    @property
    def feature_step(self) -> Any:
        """The GearFeatures step every pipeline of the model starts with."""
        return next(iter(self.pipes.values())).steps[0][1]

    def scores_dataset(self, dataset: Dataset, run_ids: NDArray[np.int64]) -> Scores:
        """Scores of some runs of a dataset."""
        feats = next(iter(self.pipes.values())).steps[0][1]
        return self._from_features(feature_matrix(dataset, run_ids, feats))

    def scores_record(
        self,
        acc: NDArray[np.float64],
        tach: NDArray[np.float64] | None,
        rpm: float | None,
    ) -> tuple[Scores, int]:
        """Scores of one recording: the mean over its segments of the training length.

        Returns the scores (one row) and the number of segments.
        """
        n_seg = int(self.config["record_samples"])
        fs = float(self.config["fs_hz"])
        n = acc.shape[1]
        if n < n_seg:
            raise ValueError(
                f"the recording ({n / fs:.3g} s) is shorter than the model's training "
                f"records ({n_seg / fs:.3g} s)"
            )
        if tach is None:
            if rpm is None:
                raise ValueError("the model needs a tach channel or --rpm")
            tach = constant_speed_tach(n, fs, rpm)
        starts = range(0, n - n_seg + 1, n_seg)
        X = np.stack(
            [np.vstack([acc[:, s : s + n_seg], tach[s : s + n_seg]]) for s in starts]
        )
        F = next(iter(self.pipes.values())).steps[0][1].transform(X)
        s = self._from_features(F)
        mean = Scores(
            *(
                None if v is None else v.mean(axis=0, keepdims=True)
                for v in (s.detect, s.severity, s.size)
            )
        )
        return mean, len(starts)
