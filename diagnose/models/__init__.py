"""Diagnostic models that detect and size spalls: scikit-learn pipelines and a 1-D CNN.

Importing this package loads neither scikit-learn nor torch; the names below
resolve on first use, and torch is imported only by the CNN modules
(``cnn``, ``cnn_data``, ``cnn_train``, ``cnn_model``). The modules, in data
flow order (docs/models.md has the full story):

=====================  ===========================================================
module                 owns
=====================  ===========================================================
``tasks``              the tasks (detect, severity, size) and their targets
``runsplit``           the run-level split of ``--split`` and its leak checks
``windows``            the CNN input (raw or angle-resampled) and its windows
``record_features``    tach-aware GearFeatures of dataset records; the memo
``classical``          the scikit-learn pipelines (rf, hgb, svm)
``classical_model``    training, saving and applying them
``cnn``                ``SpallNet``, parameter and MAC counts (torch)
``cnn_data``           the streaming window ``torch.utils.data.Dataset`` (torch)
``cnn_train``          augmentation, deterministic training, run-level outputs
``cnn_model``          training, saving and applying the CNN (torch)
``calibration``        Platt / temperature scaling, split-conformal, ECE
``predictions``        calibrated run-level predictions and their metrics
``metrics``            the figures a model is judged by
``config``             config.json: what the model needs, checks on load
``persist``            skops / safetensors files that cannot run code
``train``              ``train_model``: dataset → model directory
``predictor``          ``load_model``: model directory → predictions
``training_report``    report.md and its figures
=====================  ===========================================================
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "MODELS": "diagnose.models.train",
    "TASKS": "diagnose.models.tasks",
    "train_model": "diagnose.models.train",
    "load_model": "diagnose.models.predictor",
    "evaluate_model": "diagnose.models.predictor",
    "TrainedModel": "diagnose.models.predictor",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    """Import the module that defines ``name`` on first access (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
