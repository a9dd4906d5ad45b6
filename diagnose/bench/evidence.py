"""What the threshold detectors and the classical models read of each run, cached.

For every usable run, at the stored noise or re-noised to one SNR level
(:mod:`diagnose.bench.noise`): the tach-aware :class:`~diagnose.features.GearFeatures`
row the classical models are trained on (the same transformer,
:func:`~diagnose.models.record_features.record_features`) and the physics
detector's per-shaft localisation scores
(:meth:`~diagnose.baseline.PhysicsDetector.score_shafts`, ``statistic=
"localisation"``). Neither depends on any label or fit: the detectors learn
only their thresholds, on training runs, later. Blocks of runs are computed
in worker processes and cached under ``RESULTS/cache`` as ``.npz`` (no
pickle), keyed by the dataset's manifest hash and the noise condition, so a
rerun of the benchmark reads them back.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Evidence", "compute_evidence"]


@dataclass(frozen=True, slots=True)
class Evidence:
    """Features and physics scores of some runs under one noise condition.

    Attributes
    ----------
    run_ids : ndarray of int, shape (n,)
    features : ndarray, shape (n, n_features)
    physics : ndarray, shape (n, 2)
        Localisation scores of the pinion and the gear [dB].
    names : tuple of str
        Feature names.
    condition : str
        ``"stored"`` or ``"snr=<dB>"``.
    """

    run_ids: NDArray[np.int64]
    features: NDArray[np.float64]
    physics: NDArray[np.float64]
    names: tuple[str, ...]
    condition: str

    def take(self, ids: NDArray[np.int64]) -> tuple[NDArray[np.float64], ...]:
        """Return (features, physics) of some of the runs, in the order given."""
        pos = np.searchsorted(self.run_ids, ids)
        if np.any(pos >= self.run_ids.size) or np.any(self.run_ids[pos] != ids):
            raise KeyError("some runs have no evidence under this condition")
        return self.features[pos], self.physics[pos]


def _block(
    args: tuple[Any, ...],
) -> tuple[NDArray[np.float64] | None, NDArray[np.float64]]:
    url, ids, snr, seed, layout, want_features = args
    from diagnose.baseline import PhysicsDetector
    from diagnose.bench.noise import NoisyDataset
    from diagnose.models.record_features import record_features
    from synth.dataset import open_dataset

    ds = open_dataset(url)
    src = ds if snr is None else NoisyDataset(ds, snr, layout["tach"], seed)
    names = [*layout["channels"], layout["tach"]]
    X = np.asarray(src.load(ids, names), dtype=np.float64)
    teeth = tuple(layout["gear_pair"]["teeth"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        feats = record_features(ds.fs, teeth, layout["channels"], layout["tach"])
        F = feats.fit_transform(X) if want_features else None
        det = PhysicsDetector(
            fs=ds.fs,
            z_pinion=teeth[0],
            z_gear=teeth[1],
            channels=names,
            tach=layout["tach"],
            statistic="localisation",
        )
        # score_shafts needs a fitted detector; the fit sets only thresholds,
        # which the scores do not use (a lone run is passed twice: the fit
        # needs two)
        loc = det.fit(X[[0, -1]] if len(X) > 1 else X[[0, 0]]).score_shafts(X)
    return F, np.asarray(loc, dtype=np.float64)


def compute_evidence(
    dataset: Any,
    run_ids: NDArray[np.int64],
    layout: dict[str, Any],
    cache: Path,
    *,
    snr_db: float | None = None,
    seed: int = 0,
    workers: int = 2,
    progress: bool = False,
) -> Evidence:
    """Features and physics scores of ``run_ids`` (stored noise, or re-noised).

    Parameters
    ----------
    dataset : synth.dataset.Dataset
    run_ids : ndarray of int
    layout : dict
        :func:`diagnose.models.train.dataset_layout` of the dataset.
    cache : path
        Directory of the cache files.
    snr_db : float, optional
        Re-noise the accelerometers to this SNR [dB] first.
    seed : int, default 0
        Seed of the added noise.
    workers : int, default 2
        Worker processes [-].
    progress : bool, default False
        Show a progress bar.
    """
    from diagnose.models.config import manifest_hash
    from diagnose.models.record_features import record_features

    ids = np.sort(np.asarray(run_ids, dtype=np.int64))
    condition = "stored" if snr_db is None else f"snr={snr_db:g}"
    names = tuple(
        record_features(
            dataset.fs,
            tuple(layout["gear_pair"]["teeth"]),
            layout["channels"],
            layout["tach"],
        )
        .fit(np.zeros((1, len(layout["channels"]) + 1, 8)))
        .get_feature_names_out()
    )
    key = json.dumps(
        [manifest_hash(dataset.manifest), condition, seed, names], sort_keys=True
    )
    path = Path(cache) / f"evidence-{hashlib.sha256(key.encode()).hexdigest()[:20]}.npz"
    known: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    if path.exists():
        with np.load(path, allow_pickle=False) as z:
            known = {
                int(r): (f, p)
                for r, f, p in zip(
                    z["run_ids"], z["features"], z["physics"], strict=True
                )
            }
    todo = np.array([i for i in ids.tolist() if i not in known], dtype=np.int64)
    if todo.size:
        F_new, P_new = _compute(
            dataset, todo, layout, snr_db, seed, workers, progress, condition
        )
        known.update(
            (int(r), (f, p)) for r, f, p in zip(todo, F_new, P_new, strict=True)
        )
        _save(path, known)
    F = np.stack([known[i][0] for i in ids.tolist()]) if ids.size else np.zeros((0, 1))
    loc = (
        np.stack([known[i][1] for i in ids.tolist()]) if ids.size else np.zeros((0, 2))
    )
    return Evidence(ids, F, loc, names, condition)


def _save(
    path: Path, known: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]]
) -> None:
    ids = np.array(sorted(known), dtype=np.int64)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.partial.npz")
    np.savez(
        tmp,
        run_ids=ids,
        features=np.stack([known[i][0] for i in ids.tolist()]),
        physics=np.stack([known[i][1] for i in ids.tolist()]),
    )
    os.replace(tmp, path)


def _compute(
    dataset: Any,
    ids: NDArray[np.int64],
    layout: dict[str, Any],
    snr_db: float | None,
    seed: int,
    workers: int,
    progress: bool,
    condition: str,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    from joblib import Parallel, delayed
    from tqdm.auto import tqdm

    from diagnose.models.record_features import feature_matrix, record_features

    blocks = [ids[i : i + 8] for i in range(0, ids.size, 8)]
    # at the stored noise the features are those the models train on: read
    # them through the models' memo (diagnose.models.record_features)
    stored = snr_db is None
    tasks = [(str(dataset.url), b, snr_db, seed, layout, not stored) for b in blocks]
    bar = tqdm(
        total=ids.size, desc=f"evidence ({condition})", unit="run", disable=not progress
    )
    parts = []
    with bar:
        if workers > 1 and len(blocks) > 1:
            gen = Parallel(n_jobs=workers, return_as="generator")(
                delayed(_block)(t) for t in tasks
            )
        else:
            gen = (_block(t) for t in tasks)
        for b, part in zip(blocks, gen, strict=True):
            parts.append(part)
            bar.update(b.size)
    loc = np.concatenate([p[1] for p in parts])
    if stored:
        feats = record_features(
            dataset.fs,
            tuple(layout["gear_pair"]["teeth"]),
            layout["channels"],
            layout["tach"],
        )
        F = feature_matrix(dataset, ids, feats, n_jobs=workers)
    else:
        F = np.concatenate([p[0] for p in parts])
    return F, loc
