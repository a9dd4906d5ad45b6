"""The classical models' first step: tach-aware GearFeatures of dataset records.

:func:`record_features` configures :class:`diagnose.features.GearFeatures` for
records of shape ``(n_records, n_channels + 1, n_samples)``: the
accelerometer channels, then the pinion tach (one pulse per revolution).
Every record is order-tracked from its own tach edges, and every
accelerometer channel gets its own :data:`~diagnose.features.CHANNEL_FEATURES`,
named ``{channel}__{feature}``. A recording without a tach but with a known
constant speed gets a pulse train at that speed (:func:`constant_speed_tach`).

GearFeatures learns nothing in ``fit``, so it cannot leak information from
any set of runs; :func:`feature_matrix` computes it over a dataset's runs in
batches and in parallel, without loading the dataset, and memoises the
result on disk.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from diagnose.features import GearFeatures
from synth.dataset import Dataset

__all__ = ["constant_speed_tach", "feature_matrix", "record_features"]

_PARALLEL_RUNS = 64
"""Fewer runs to compute are computed in this process (about 0.2 s a run)."""


def record_features(
    fs: float, teeth: tuple[int, int], channels: Sequence[str], tach: str
) -> GearFeatures:
    """Return the GearFeatures of records holding ``channels`` then ``tach``.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz].
    teeth : (int, int)
        Pinion and gear tooth counts [-].
    channels : sequence of str
        Accelerometer channels, in input order.
    tach : str
        Name of the tach row, the last of every record.
    """
    return GearFeatures(
        fs=float(fs),
        z_pinion=int(teeth[0]),
        z_gear=int(teeth[1]),
        channels=(*channels, tach),
        tach=tach,
    )


def constant_speed_tach(n_samples: int, fs: float, rpm: float) -> NDArray[np.float64]:
    """Return a once-per-revolution pulse train (5 V, 5 % duty) at ``rpm``."""
    t = np.arange(n_samples) / fs
    phase = np.mod(t * rpm / 60.0, 1.0)
    return np.where(phase < 0.05, 5.0, 0.0)


def _batch(
    url: str, ids: NDArray[np.int64], names: list[str], params: dict[str, object]
) -> NDArray[np.float64]:
    import warnings

    from synth.dataset import open_dataset

    X = open_dataset(url).load(ids, names)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # NaN TSA of short records
        return GearFeatures(**params).fit_transform(X)  # type: ignore[arg-type]


def feature_matrix(
    dataset: Dataset,
    run_ids: Sequence[int] | NDArray[np.int64],
    features: GearFeatures,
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
    features : GearFeatures
        From :func:`record_features`: its ``channels`` (the tach last) are read.
    n_jobs : int, default 2
        Worker processes (joblib) for 64 runs or more [-].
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
        {"manifest": manifest_hash(dataset.manifest), "params": params},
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
        names = list(features.channels)
        batches = [todo[i : i + batch_size] for i in range(0, todo.size, batch_size)]
        if n_jobs > 1 and todo.size >= _PARALLEL_RUNS:
            out = Parallel(n_jobs=n_jobs)(
                delayed(_batch)(dataset.url, b, names, params) for b in batches
            )
        else:  # starting workers costs more than a few runs' features
            out = [_batch(dataset.url, b, names, params) for b in batches]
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
