"""``train_model``: from a dataset directory to a saved, calibrated, reported model.

The steps, in order: open the dataset; split its runs (held-out axis
``split``, validation drawn from the training side); check that the training
runs can teach the tasks; train the model (classical pipelines or the CNN) on
the training runs; fit the calibration on the validation runs; score the test
runs once; write the model directory. The directory is assembled under a
temporary name beside ``out`` and renamed when complete, so a model directory
is never half-written.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from diagnose.models.classical import CLASSICAL
from diagnose.models.config import (
    CONFIG,
    check_dataset,
    manifest_hash,
    package_versions,
    write_config,
)
from diagnose.models.predictions import calibrated, fit_calibration, score_metrics
from diagnose.models.runsplit import model_split
from diagnose.models.tasks import check_tasks, expand_task
from synth.dataset import Dataset, Plan, open_dataset

__all__ = ["MODELS", "dataset_layout", "train_model"]

MODELS = ("cnn", *CLASSICAL)
"""Values of ``gearspall train --model``."""


def dataset_layout(dataset: Dataset) -> dict[str, Any]:
    """Gear pair, accelerometer channels, tach and severity names of a dataset."""
    plan = Plan.from_dict(dataset.manifest["plan"])
    pair = plan.gear_pair()
    units = dict(zip(dataset.channels, dataset.units, strict=True))
    tach = [c for c in dataset.channels if c == "tach" or units[c] == "V"]
    if not tach:
        raise ValueError(f"{dataset.url} has no tach channel; the models need one")
    sources = {
        c["name"]: c.get("source", c["name"]) for c in dataset.manifest["channels"]
    }
    acc = [c for c in dataset.channels if c not in tach]
    return {
        "gear_pair": {"name": plan.pair, "teeth": [pair.z_pinion, pair.z_gear]},
        "channels": acc,
        "channel_sources": [sources[c] for c in acc],
        "tach": tach[0],
        "severity_names": ["healthy", *plan.severity_names],
    }


def train_model(
    data: str | os.PathLike[str],
    *,
    model: str,
    task: str,
    out: str | os.PathLike[str],
    seed: int = 0,
    split: str = "speed",
    epochs: int | None = None,
    representation: str = "angle",
    progress: bool = False,
    cnn_options: dict[str, Any] | None = None,
    window: dict[str, Any] | None = None,
    trees: int = 200,
) -> dict[str, Any]:
    """Train a model on a dataset and save it to ``out``.

    Parameters
    ----------
    data : path
        Dataset directory (``gearspall dataset``).
    model : {"cnn", "rf", "hgb", "svm"}
    task : {"detect", "severity", "size", "all"}
    out : path
        Model directory to write (absent, empty, or a model directory, which
        is replaced).
    seed : int, default 0
        Seed of the split and of every random draw of training.
    split : {"speed", "cell", "spall_size", "machine", "run"}, default "speed"
        Held-out axis of the test runs.
    epochs : int, optional
        Most CNN epochs (default 40); classical models have none.
    representation : {"angle", "raw"}, default "angle"
        CNN input (:mod:`diagnose.models.windows`).
    progress : bool, default False
        Show a progress bar with the validation metric.
    cnn_options : dict, optional
        Other :class:`~diagnose.models.cnn_train.CNNSettings` fields.
    window : dict, optional
        Other :class:`~diagnose.models.windows.WindowSpec` fields (``length``,
        ``samples_per_rev``, ``stride``).
    trees : int, default 200
        Trees of the random forest (``model="rf"``).

    Returns
    -------
    dict
        The validation and test metrics (also in ``out/metrics.json``).
    """
    if model not in MODELS:
        raise ValueError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    tasks = expand_task(task)
    if not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    out = Path(out)
    _check_out(out)
    dataset = open_dataset(data)
    sets = model_split(dataset, split, seed=seed)
    layout = dataset_layout(dataset)
    check_tasks(
        dataset.labels.loc[sets["train"]], tasks, f"{dataset.url} ({split} split)"
    )
    tmp = out.with_name(f".{out.name}.partial-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    try:
        result = _train(
            dataset,
            sets,
            layout,
            model=model,
            tasks=tasks,
            seed=seed,
            epochs=epochs,
            representation=representation,
            progress=progress,
            cnn_options=cnn_options or {},
            window=window or {},
            trees=trees,
            out=tmp,
        )
        config = _config(dataset, sets, layout, model, tasks, seed, split, result)
        check_dataset(config, dataset)
        write_config(tmp, config)
        metrics, preds = _metrics(
            dataset, sets, result["scores"], config["calibration"]
        )
        metrics = _json(metrics)
        (tmp / "metrics.json").write_text(json.dumps(metrics, indent=1) + "\n")
        from diagnose.models.training_report import write_training_report

        test_labels = dataset.labels.loc[sets["test"]]
        write_training_report(
            tmp, config, metrics, result["history"], preds["test"], test_labels
        )
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return metrics


def _check_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise OSError(f"--out {out} exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not (out / CONFIG).is_file():
        raise OSError(f"--out {out} is a non-empty directory that holds no model")
    if not out.parent.is_dir():
        raise OSError(f"--out {out}: no such directory {out.parent}")


def _train(
    dataset: Dataset,
    sets: dict[str, np.ndarray],
    layout: dict[str, Any],
    *,
    model: str,
    tasks: tuple[str, ...],
    seed: int,
    epochs: int | None,
    representation: str,
    progress: bool,
    cnn_options: dict[str, Any],
    window: dict[str, Any],
    trees: int,
    out: Path,
) -> dict[str, Any]:
    from tqdm.auto import tqdm

    channels = tuple(layout["channels"])
    n_classes = len(layout["severity_names"])
    common = {
        "tasks": tasks,
        "channels": channels,
        "tach": layout["tach"],
        "n_classes": n_classes,
        "seed": seed,
        "out": out,
    }
    if model == "cnn":
        from diagnose.models.cnn_model import train_cnn_model
        from diagnose.models.cnn_train import CNNSettings
        from diagnose.models.windows import WindowSpec

        settings = CNNSettings(
            tasks=tasks, **({"epochs": epochs} if epochs else {}), **cnn_options
        )
        bar = tqdm(
            total=settings.epochs, desc="train cnn", unit="epoch", disable=not progress
        )

        def step(epoch: int, row: dict[str, float]) -> None:
            bar.update(1)
            bar.set_postfix(
                val_loss=f"{row['val_loss']:.3f}", val=f"{row['val_metric']:.3f}"
            )

        with bar:
            result = train_cnn_model(
                dataset,
                sets,
                spec=WindowSpec(representation=representation, **window),
                settings=settings,
                progress=step,
                **common,
            )
        return result
    from diagnose.models.classical_model import train_classical

    if epochs is not None:
        raise ValueError(f"--epochs applies to the cnn only, not to {model}")
    bar = tqdm(
        total=len(tasks), desc=f"train {model}", unit="task", disable=not progress
    )

    def done(task: str, row: dict[str, float]) -> None:
        bar.update(1)
        bar.set_postfix({f"val_{task}": f"{row['val_metric']:.3f}"})

    with bar:
        result = train_classical(
            dataset,
            sets,
            model=model,
            teeth=tuple(layout["gear_pair"]["teeth"]),
            trees=trees,
            progress=done,
            **common,
        )
    return result


def _config(
    dataset: Dataset,
    sets: dict[str, np.ndarray],
    layout: dict[str, Any],
    model: str,
    tasks: tuple[str, ...],
    seed: int,
    split: str,
    result: dict[str, Any],
) -> dict[str, Any]:
    val_labels = dataset.labels.loc[sets["validation"]]
    calibration = fit_calibration(result["scores"]["validation"], val_labels)
    names = ("numpy", "scipy", "scikit-learn", "skops", "zarr")
    if model == "cnn":
        names += ("torch", "safetensors")
    return {
        "model": model,
        "tasks": list(tasks),
        "seed": seed,
        "dataset": {
            "url": str(dataset.url),
            "manifest_sha256": manifest_hash(dataset.manifest),
            "n_runs": len(dataset),
        },
        **layout,
        "fs_hz": float(dataset.fs),
        "record_samples": int(dataset.n_samples),
        **result["config"],
        "calibration": calibration,
        "split": {"by": split, **{k: v.tolist() for k, v in sets.items()}},
        "versions": package_versions(names),
    }


def _metrics(
    dataset: Dataset,
    sets: dict[str, np.ndarray],
    scores: dict[str, Any],
    cal: dict[str, Any],
) -> dict[str, Any]:
    out, preds = {}, {}
    for part in ("validation", "test"):
        preds[part] = calibrated(scores[part], cal)
        out[part] = score_metrics(preds[part], dataset.labels.loc[sets[part]])
    for group in ("interpolation", "extrapolation"):
        ids = sets.get(f"test_{group}")
        if ids is not None and ids.size:
            pos = np.searchsorted(sets["test"], ids)
            out[f"test_{group}"] = score_metrics(
                _take(preds["test"], pos), dataset.labels.loc[ids]
            )
    return out, preds


def _take(pred: Any, pos: np.ndarray) -> Any:
    from dataclasses import fields, replace

    return replace(
        pred,
        **{
            f.name: None
            if getattr(pred, f.name) is None
            else getattr(pred, f.name)[pos]
            for f in fields(pred)
        },
    )


def _json(v: Any) -> Any:
    import math

    if isinstance(v, dict):
        return {k: _json(x) for k, x in v.items() if not k.startswith("_")}
    if isinstance(v, list | tuple):
        return [_json(x) for x in v]
    if isinstance(v, float | np.floating):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    return v
