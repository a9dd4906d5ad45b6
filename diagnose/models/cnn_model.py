"""Training, saving and applying the CNN (imports torch: only for ``--model cnn``).

:func:`train_cnn_model` builds the window datasets of the split's sets
(windows cut after the run-level split), trains the network
(:func:`diagnose.models.cnn_train.train_cnn`), writes its weights as
safetensors and returns the validation and test scores on the model scale.
:class:`CNNModel` is the loaded form.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from diagnose.models.cnn import SpallNet, count_macs, count_parameters
from diagnose.models.cnn_data import WindowDataset
from diagnose.models.cnn_train import (
    CNNSettings,
    deterministic,
    predict_runs,
    train_cnn,
)
from diagnose.models.persist import load_torch, save_torch
from diagnose.models.predictions import Scores
from diagnose.models.tasks import size_target
from diagnose.models.windows import WindowSpec, model_input, window_starts
from synth.dataset import Dataset

__all__ = ["CNNModel", "train_cnn_model"]


def train_cnn_model(
    dataset: Dataset,
    sets: dict[str, NDArray[np.int64]],
    *,
    tasks: tuple[str, ...],
    channels: tuple[str, ...],
    tach: str,
    n_classes: int,
    seed: int,
    spec: WindowSpec,
    settings: CNNSettings,
    out: Path,
    progress: Callable[[int, dict[str, float]], None] | None = None,
) -> dict[str, Any]:
    """Train, save and score the CNN; see :func:`train_classical` for the result."""
    truth = size_target(dataset.labels.loc[sets["train"]])
    ok = np.isfinite(truth).all(axis=1)
    mean = truth[ok].mean(axis=0) if ok.any() else np.zeros(truth.shape[1])
    std = truth[ok].std(axis=0) if ok.sum() > 1 else np.ones(truth.shape[1])
    std = np.where(std > 0, std, 1.0)
    data = {
        k: WindowDataset(dataset, sets[k], spec, channels, tach, mean, std)
        for k in ("train", "validation", "test")
    }
    generator = torch.Generator().manual_seed(seed)
    model, history = train_cnn(
        data["train"],
        data["validation"],
        n_classes=n_classes,
        settings=settings,
        generator=generator,
        progress=progress,
    )
    sha = save_torch(model.state_dict(), out / "weights.safetensors")
    scores = {}
    with deterministic(settings.threads):
        for part in ("validation", "test"):
            det, sev, size = predict_runs(model, data[part])
            scores[part] = _scores(tasks, det, sev, size * std + mean)
    return {
        "config": {
            "window": spec.to_dict(),
            "cnn": {
                "n_channels": len(channels),
                "length": spec.length,
                "n_classes": n_classes,
                "parameters": count_parameters(model),
                "macs_per_window": count_macs(model),
            },
            "training": settings.to_dict() | {"epochs_run": len(history)},
            "size_scaling": {"mean": mean.tolist(), "std": std.tolist()},
            "files": {"weights": {"path": "weights.safetensors", "sha256": sha}},
        },
        "scores": scores,
        "history": history,
    }


def _scores(
    tasks: tuple[str, ...],
    det: NDArray[np.float64],
    sev: NDArray[np.float64],
    size: NDArray[np.float64],
) -> Scores:
    return Scores(
        det if "detect" in tasks else None,
        sev if "severity" in tasks else None,
        size if "size" in tasks else None,
    )


class CNNModel:
    """A loaded CNN model directory."""

    def __init__(self, config: dict[str, Any], directory: Path) -> None:
        self.config = config
        c = config["cnn"]
        self.net = SpallNet(c["n_channels"], c["length"], c["n_classes"])
        f = config["files"]["weights"]
        state = load_torch(directory / f["path"], f["sha256"])
        self.net.load_state_dict(state)
        self.net.eval()
        self.spec = WindowSpec.from_dict(config["window"])
        self.channels = tuple(config["channels"])
        self.tach = config["tach"]
        self.tasks = tuple(config["tasks"])
        scale = config["size_scaling"]
        self.mean = np.asarray(scale["mean"])
        self.std = np.asarray(scale["std"])
        self.threads = int(config["training"]["threads"])

    def scores_dataset(self, dataset: Dataset, run_ids: NDArray[np.int64]) -> Scores:
        """Scores of some runs of a dataset (windows ``stride`` apart, averaged)."""
        data = WindowDataset(
            dataset, run_ids, self.spec, self.channels, self.tach, self.mean, self.std
        )
        with deterministic(self.threads):
            det, sev, size = predict_runs(self.net, data)
        return _scores(self.tasks, det, sev, size * self.std + self.mean)

    def scores_record(
        self,
        acc: NDArray[np.float64],
        tach: NDArray[np.float64] | None,
        rpm: float | None,
    ) -> tuple[Scores, int]:
        """Scores of one recording (its windows averaged); also the window count."""
        fs = float(self.config["fs_hz"])
        x = model_input(acc, fs, self.spec, tach=tach, rpm=rpm)
        starts = window_starts(x.shape[1], self.spec.length, self.spec.stride)
        if starts.size == 0:
            raise ValueError(
                f"the recording is shorter than one model window ({self.spec.length} "
                f"{'angle' if self.spec.representation == 'angle' else 'time'} samples)"
            )
        w = torch.from_numpy(np.stack([x[:, s : s + self.spec.length] for s in starts]))
        with deterministic(self.threads), torch.no_grad():
            d, c, z = (
                t.double().numpy().mean(axis=0, keepdims=True) for t in self.net(w)
            )
        return _scores(
            self.tasks, d[:, ...].reshape(1), c, z * self.std + self.mean
        ), int(starts.size)
