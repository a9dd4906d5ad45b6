"""Gear features of multi-channel records with a tach, as a scikit-learn transformer.

:class:`RecordFeatures` maps records of shape ``(n_records, n_channels + 1,
n_samples)`` (the accelerometer channels, then the pinion tach) to
``(n_records, n_channels * len(FEATURE_NAMES))``: the features of
:class:`diagnose.features.GearFeatures` on every accelerometer channel, named
``{channel}_{feature}``. Each record's nominal pinion speed is its mean tach
rate (one pulse per revolution), refined on the mesh line by ``GearFeatures``.
A recording without a tach but with a known constant speed gets a pulse train
at that speed (:func:`constant_speed_tach`).

This is the classical models' first step. It learns nothing in ``fit``
(GearFeatures is stateless), so it cannot leak information from any set of
runs; :func:`feature_matrix` computes it over a dataset's runs in batches and
in parallel, without loading the dataset, and memoises the result on disk.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted

from synth.dataset import Dataset

__all__ = ["RecordFeatures", "constant_speed_tach", "feature_matrix"]


class RecordFeatures(TransformerMixin, BaseEstimator):
    """Per-channel :class:`~diagnose.features.GearFeatures` of records with a tach.

    Parameters
    ----------
    fs : float, default 10000.0
        Sampling rate [Hz].
    z_pinion, z_gear : int, default 27, 31
        Tooth counts [-].
    channels : tuple of str, default ("acc",)
        Names of the accelerometer channels, in input order; the tach follows
        them in the input.
    speed_tolerance : float, default 0.02
        Relative range within which GearFeatures refines the tach's speed [-].

    Attributes
    ----------
    n_features_in_ : int
        Channels of the input, tach included.
    """

    def __init__(
        self,
        fs: float = 10_000.0,
        z_pinion: int = 27,
        z_gear: int = 31,
        channels: tuple[str, ...] = ("acc",),
        speed_tolerance: float = 0.02,
    ) -> None:
        self.fs = fs
        self.z_pinion = z_pinion
        self.z_gear = z_gear
        self.channels = channels
        self.speed_tolerance = speed_tolerance

    def _check(self, X: ArrayLike) -> NDArray[np.float64]:
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 3 or X.shape[1] != len(self.channels) + 1:
            raise ValueError(
                f"records must have shape (n, {len(self.channels) + 1}, n_samples) "
                f"(channels {', '.join(self.channels)}, then the tach), got {X.shape}"
            )
        return X

    def fit(self, X: ArrayLike, y: object = None) -> RecordFeatures:
        """Check the shape of ``X``; learn nothing else."""
        X = self._check(X)
        self.n_features_in_ = X.shape[1]
        return self

    def transform(self, X: ArrayLike) -> NDArray[np.float64]:
        """Return the features, shape (n_records, n_channels * 38)."""
        from diagnose.features import GearFeatures
        from diagnose.tach import tach_pulse_times

        check_is_fitted(self)
        X = self._check(X)
        rpm = np.array(
            [60.0 / np.mean(np.diff(tach_pulse_times(r[-1], self.fs))) for r in X]
        )
        gf = GearFeatures(
            fs=self.fs,
            z_pinion=self.z_pinion,
            z_gear=self.z_gear,
            rpm="column",
            speed_tolerance=self.speed_tolerance,
        )
        parts = []
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # NaN TSA of short records
            for c in range(len(self.channels)):
                parts.append(gf.fit_transform(np.column_stack([X[:, c], rpm])))
        return np.hstack(parts)

    def get_feature_names_out(
        self, input_features: object = None
    ) -> NDArray[np.object_]:
        """``{channel}_{feature}`` for every channel and GearFeatures feature."""
        from diagnose.features import FEATURE_NAMES

        check_is_fitted(self)
        return np.asarray(
            [f"{c}_{f}" for c in self.channels for f in FEATURE_NAMES], dtype=object
        )


def constant_speed_tach(n_samples: int, fs: float, rpm: float) -> NDArray[np.float64]:
    """Return a once-per-revolution pulse train (5 V, 5 % duty) at ``rpm``."""
    t = np.arange(n_samples) / fs
    phase = np.mod(t * rpm / 60.0, 1.0)
    return np.where(phase < 0.05, 5.0, 0.0)


def _batch(
    url: str, ids: NDArray[np.int64], names: list[str], params: dict[str, object]
) -> NDArray[np.float64]:
    from synth.dataset import open_dataset

    X = open_dataset(url).load(ids, names)
    return RecordFeatures(**params).fit(X).transform(X)  # type: ignore[arg-type]


def feature_matrix(
    dataset: Dataset,
    run_ids: Sequence[int] | NDArray[np.int64],
    features: RecordFeatures,
    tach: str,
    *,
    n_jobs: int = 2,
    batch_size: int = 16,
    cache_dir: str | os.PathLike[str] | None = None,
) -> NDArray[np.float64]:
    """Features of some runs of a dataset, batch by batch, memoised on disk.

    Parameters
    ----------
    dataset : synth.dataset.Dataset
    run_ids : sequence of int
    features : RecordFeatures
        Its ``channels`` are read, with ``tach`` after them.
    tach : str
        Name of the tach channel.
    n_jobs : int, default 2
        Worker processes (joblib) [-].
    batch_size : int, default 16
        Runs per batch [-].
    cache_dir : path, optional
        Where the memo lives; default ``$GEARSPALL_CACHE`` or
        ``~/.cache/gearspall``. Its files are ``.npz`` arrays read without
        pickle, keyed by the dataset's manifest hash and the feature settings.

    Returns
    -------
    ndarray, shape (len(run_ids), n_features)
    """
    from joblib import Parallel, delayed

    from diagnose.models.config import manifest_hash

    ids = np.asarray(run_ids, dtype=np.int64)
    params = features.get_params()
    key = json.dumps(
        {"manifest": manifest_hash(dataset.manifest), "params": params, "tach": tach},
        sort_keys=True,
        default=list,
    )
    root = Path(
        cache_dir
        or os.environ.get("GEARSPALL_CACHE")
        or Path.home() / ".cache" / "gearspall"
    )
    path = root / f"features-{hashlib.sha256(key.encode()).hexdigest()[:20]}.npz"
    known: dict[int, NDArray[np.float64]] = {}
    if path.exists():
        with np.load(path, allow_pickle=False) as z:
            known = dict(zip(z["run_ids"].tolist(), z["features"], strict=True))
    todo = np.array([i for i in ids.tolist() if i not in known], dtype=np.int64)
    if todo.size:
        names = [*features.channels, tach]
        batches = [todo[i : i + batch_size] for i in range(0, todo.size, batch_size)]
        out = Parallel(n_jobs=n_jobs)(
            delayed(_batch)(dataset.url, b, names, params) for b in batches
        )
        for b, f in zip(batches, out, strict=True):
            known.update(zip(b.tolist(), f, strict=True))
        _save_memo(path, known)
    return np.stack([known[i] for i in ids.tolist()])


def _save_memo(path: Path, known: dict[int, NDArray[np.float64]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    ids = np.array(sorted(known), dtype=np.int64)
    tmp = path.with_suffix(f".{os.getpid()}.partial.npz")
    np.savez(tmp, run_ids=ids, features=np.stack([known[i] for i in ids.tolist()]))
    os.replace(tmp, path)
