"""Training and applying the CNN on the CPU, deterministically (imports torch).

:func:`train_cnn` fits :class:`~diagnose.models.cnn.SpallNet` on the windows of
the training runs with AdamW, augments every batch (:func:`augment`), and
stops early on the loss of the validation runs' windows (the validation runs
are drawn from the training side of the split; the test runs are never seen
here). Every random draw (initial weights, window positions, order,
augmentation) comes from one :class:`torch.Generator`, and the run uses
``torch.use_deterministic_algorithms(True)`` with a fixed number of threads,
so the same seed gives the same weights bit for bit on the same machine and
library versions. :func:`predict_runs` averages each run's window logits (and
size outputs) into run-level predictions.
"""

from __future__ import annotations

import contextlib
import copy
import math
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn
from torch.utils.data import DataLoader

from diagnose.models.cnn import SpallNet
from diagnose.models.cnn_data import ChunkSampler, WindowDataset

__all__ = ["CNNSettings", "augment", "deterministic", "predict_runs", "train_cnn"]


@dataclass(frozen=True, slots=True, kw_only=True)
class CNNSettings:
    """Hyper-parameters of CNN training (stored in the model's config).

    Parameters
    ----------
    epochs : int, default 40
        Most epochs [-].
    patience : int, default 6
        Epochs without a better validation loss before stopping [-].
    batch_size : int, default 64
    lr : float, default 3e-3
        AdamW learning rate.
    weight_decay : float, default 1e-4
    windows_per_run : int, default 12
        Random windows drawn from each training run per epoch [-].
    threads : int, default 2
        ``torch.set_num_threads`` during training [-].
    snr_db : (float, float), default (0, 40)
        Range of the SNR of the added white noise, per window [dB].
    noise_prob, dropout_prob : float, default 0.5, 0.1
        Probability of adding noise to a window; of zeroing a channel.
    gain : (float, float), default (0.5, 2.0)
        Range of the log-uniform gain of each channel of a window [-].
    """

    epochs: int = 40
    patience: int = 6
    batch_size: int = 64
    lr: float = 3e-3
    weight_decay: float = 1e-4
    windows_per_run: int = 12
    threads: int = 2
    snr_db: tuple[float, float] = (0.0, 40.0)
    noise_prob: float = 0.5
    gain: tuple[float, float] = (0.5, 2.0)
    dropout_prob: float = 0.1
    augment: bool = True
    tasks: tuple[str, ...] = field(default=("detect", "severity", "size"))

    def to_dict(self) -> dict[str, Any]:
        """Return the settings as a JSON-able dict."""
        d = asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


@contextlib.contextmanager
def deterministic(threads: int) -> Iterator[None]:
    """Run a block with deterministic algorithms and ``threads`` intra-op threads."""
    prev_det = torch.are_deterministic_algorithms_enabled()
    prev_threads = torch.get_num_threads()
    torch.use_deterministic_algorithms(True)
    torch.set_num_threads(threads)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(prev_det)
        torch.set_num_threads(prev_threads)


def augment(
    x: torch.Tensor, s: CNNSettings, generator: torch.Generator
) -> torch.Tensor:
    """Augment a batch of windows (batch, channels, length).

    Per window: white noise at an SNR uniform on ``s.snr_db`` re the window's
    power (with probability ``s.noise_prob``); per channel: a log-uniform
    gain on ``s.gain`` and, with probability ``s.dropout_prob``, zeroing
    (a window that loses every channel keeps one at random).
    """
    b, c, _ = x.shape
    opts = {"generator": generator, "dtype": x.dtype}
    power = x.pow(2).mean(dim=2, keepdim=True)
    lo, hi = s.snr_db
    snr = lo + (hi - lo) * torch.rand((b, 1, 1), **opts)
    noisy = torch.rand((b, 1, 1), **opts) < s.noise_prob
    sigma = torch.sqrt(power * 10.0 ** (-snr / 10.0)) * noisy
    x = x + sigma * torch.randn(x.shape, **opts)
    g_lo, g_hi = math.log(s.gain[0]), math.log(s.gain[1])
    x = x * torch.exp(g_lo + (g_hi - g_lo) * torch.rand((b, c, 1), **opts))
    keep = torch.rand((b, c, 1), **opts) >= s.dropout_prob
    # a window that lost every channel keeps one, drawn at random
    spare = torch.randint(c, (b,), generator=generator)
    lost = ~keep.any(dim=1)[:, 0]
    keep[lost, spare[lost], 0] = True
    return x * keep


def _losses(
    out: tuple[torch.Tensor, ...],
    batch: tuple[torch.Tensor, ...],
    tasks: tuple[str, ...],
    weights: dict[str, torch.Tensor],
) -> torch.Tensor:
    det, sev, size = out
    _, y_det, y_sev, y_size, mask, _ = batch
    loss = det.new_zeros(())
    if "detect" in tasks:
        loss = loss + nn.functional.binary_cross_entropy_with_logits(
            det, y_det, pos_weight=weights["pos"]
        )
    if "severity" in tasks:
        loss = loss + nn.functional.cross_entropy(sev, y_sev, weight=weights["class"])
    if "size" in tasks and mask.any():
        loss = loss + ((size - y_size) ** 2)[mask].mean()
    return loss


def _class_weights(data: WindowDataset, n_classes: int) -> dict[str, torch.Tensor]:
    pos = float(data.detect.mean())
    counts = np.bincount(data.severity, minlength=n_classes).astype(np.float64)
    w = np.where(counts > 0, counts.sum() / np.maximum(counts, 1) / n_classes, 0.0)
    return {
        "pos": torch.tensor((1 - pos) / max(pos, 1e-6), dtype=torch.float32),
        "class": torch.tensor(w, dtype=torch.float32),
    }


def train_cnn(
    train: WindowDataset,
    validation: WindowDataset,
    *,
    n_classes: int,
    settings: CNNSettings,
    generator: torch.Generator,
    progress: Callable[[int, dict[str, float]], None] | None = None,
) -> tuple[SpallNet, list[dict[str, float]]]:
    """Train the CNN with early stopping on the validation loss.

    Parameters
    ----------
    train, validation : WindowDataset
        Windows of the training and the validation runs.
    n_classes : int
        Severity classes, healthy included.
    settings : CNNSettings
    generator : torch.Generator
        The source of every random draw.
    progress : callable, optional
        Called after each epoch with (epoch, history row).

    Returns
    -------
    model : SpallNet
        The weights of the best validation epoch, in eval mode.
    history : list of dict
        Per epoch: ``epoch``, ``train_loss``, ``val_loss`` and ``val_metric``
        (run-level balanced accuracy of detection, or of severity, or minus
        the size MAE in standard units, by the first task trained).
    """
    s = settings
    with deterministic(s.threads):
        model = SpallNet(len(train.channels), train.spec.length, n_classes)
        model.reset_parameters(generator)
        opt = torch.optim.AdamW(
            model.parameters(), lr=s.lr, weight_decay=s.weight_decay
        )
        weights = _class_weights(train, n_classes)
        best, best_loss, since, history = None, math.inf, 0, []
        for epoch in range(1, s.epochs + 1):
            train.draw(s.windows_per_run, generator)
            loader = DataLoader(
                train,
                batch_size=s.batch_size,
                sampler=ChunkSampler(train, generator),
                drop_last=True,
            )
            model.train()
            total, n = 0.0, 0
            for batch in loader:
                x = augment(batch[0], s, generator) if s.augment else batch[0]
                loss = _losses(model(x), batch, s.tasks, weights)
                opt.zero_grad()
                loss.backward()
                opt.step()
                total, n = total + float(loss.detach()) * len(x), n + len(x)
            val_loss, metric = _validate(model, validation, s, weights)
            row = {
                "epoch": epoch,
                "train_loss": total / max(n, 1),
                "val_loss": val_loss,
                "val_metric": metric,
            }
            history.append(row)
            if val_loss < best_loss - 1e-6:
                best, best_loss, since = copy.deepcopy(model.state_dict()), val_loss, 0
            else:
                since += 1
            if progress is not None:
                progress(epoch, row)
            if since >= s.patience:
                break
        assert best is not None
        model.load_state_dict(best)
        model.eval()
    return model, history


def _validate(
    model: SpallNet,
    data: WindowDataset,
    s: CNNSettings,
    weights: dict[str, torch.Tensor],
) -> tuple[float, float]:
    model.eval()
    total, n = 0.0, 0
    with torch.no_grad():
        for batch in DataLoader(data, batch_size=256):
            loss = _losses(model(batch[0]), batch, s.tasks, weights)
            total, n = total + float(loss) * len(batch[0]), n + len(batch[0])
    det, sev, size = predict_runs(model, data)
    first = s.tasks[0]
    if first == "detect":
        metric = _balanced_accuracy(data.detect.astype(int), (det > 0).astype(int))
    elif first == "severity":
        metric = _balanced_accuracy(data.severity, sev.argmax(axis=1))
    else:
        m = data.size_mask
        metric = -float(np.abs(size - data.size)[m].mean()) if m.any() else math.nan
    return total / max(n, 1), metric


def _balanced_accuracy(y: NDArray[np.int64], pred: NDArray[np.int64]) -> float:
    recalls = [float(np.mean(pred[y == k] == k)) for k in np.unique(y)]
    return float(np.mean(recalls))


def predict_runs(
    model: SpallNet, data: WindowDataset, batch_size: int = 256
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Run-level outputs: the mean over each run's windows.

    Returns
    -------
    detect : ndarray, shape (n_runs,)
        Mean detection logit.
    severity : ndarray, shape (n_runs, n_classes)
        Mean severity logits.
    size : ndarray, shape (n_runs, n_sizes)
        Mean standardised size outputs.
    """
    model.eval()
    n_runs = data.run_ids.size
    det = np.zeros(n_runs)
    sev = np.zeros((n_runs, model.n_classes))
    size = np.zeros((n_runs, model.n_sizes))
    count = np.zeros(n_runs)
    with torch.no_grad():
        for batch in DataLoader(data, batch_size=batch_size):
            d, c, z = model(batch[0])
            k = batch[5].numpy()
            np.add.at(det, k, d.double().numpy())
            np.add.at(sev, k, c.double().numpy())
            np.add.at(size, k, z.double().numpy())
            np.add.at(count, k, 1.0)
    count = np.maximum(count, 1.0)
    return det / count, sev / count[:, None], size / count[:, None]
