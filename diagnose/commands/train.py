"""``gearspall train``: train a spall model on a generated dataset and save it.

Parses the flags and calls :func:`diagnose.models.train.train_model`, which
splits the dataset's runs, trains on the training runs, calibrates on the
validation runs, scores the test runs once and writes the model directory
(config.json, the weights, metrics.json, report.md and its figures). The
library is imported when the command runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["HELP", "add_arguments", "run"]

HELP = "train a spall detection / severity / sizing model on a dataset"

_MODELS = ("cnn", "rf", "hgb", "svm")
_TASKS = ("detect", "severity", "size", "all")
_SPLITS = ("speed", "cell", "spall_size", "machine", "run")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall train``."""
    parser.add_argument(
        "--data",
        type=Path,
        required=True,
        metavar="DIR",
        help="dataset directory (gearspall dataset --out DIR)",
    )
    parser.add_argument(
        "--model",
        choices=_MODELS,
        required=True,
        help="cnn: the small 1-D CNN (needs gearspall[ml]); rf / hgb / svm: "
        "gear features + random forest / histogram gradient boosting / RBF SVM",
    )
    parser.add_argument(
        "--task",
        choices=_TASKS,
        default="all",
        help="detect (healthy/spalled), severity (class by removed volume), size "
        "(width, length, depth [mm], removed volume [mm^3]) or all (default)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="MODELDIR",
        help="model directory to write (replaced if it holds a model)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        metavar="S",
        help="seed of the split and of training (default 0)",
    )
    parser.add_argument(
        "--epochs",
        type=int,
        metavar="N",
        help="most CNN epochs, early stopping on the validation "
        "runs' loss (default 40; cnn only)",
    )
    parser.add_argument(
        "--split",
        choices=_SPLITS,
        default="speed",
        help="held-out axis of the test runs: whole speed cells (default), speed x "
        "load cells, spall size levels, monitored machines (needs the machine_id "
        "label), or random runs; validation runs come from the training side",
    )
    parser.add_argument(
        "--input",
        choices=("angle", "raw"),
        default="angle",
        help="CNN input: windows resampled to pinion angle from the tach (default) "
        "or raw time samples",
    )


def run(args: argparse.Namespace) -> int:
    """Train and save; user errors raise ValueError/OSError (one line, exit 2)."""
    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    if args.epochs is not None and args.epochs < 1:
        raise ValueError(f"--epochs must be >= 1, got {args.epochs}")
    if not args.data.exists():
        raise OSError(f"--data {args.data}: no such dataset directory")
    if args.model == "cnn":
        _require_torch()
    from diagnose.models.train import train_model
    from diagnose.models.training_report import metrics_markdown

    metrics = train_model(
        args.data,
        model=args.model,
        task=args.task,
        out=args.out,
        seed=args.seed,
        split=args.split,
        epochs=args.epochs,
        representation=args.input,
        progress=True,
    )
    print(
        "\n".join(
            metrics_markdown({k: v for k, v in metrics.items() if k != "validation"})
        )
    )
    print(f"model saved to {args.out} (report: {args.out / 'report.md'})")
    return 0


def _require_torch() -> None:
    import importlib.util

    if (
        importlib.util.find_spec("torch") is None
        or importlib.util.find_spec("safetensors") is None
    ):
        raise ValueError(
            "--model cnn needs torch and safetensors: pip install 'gearspall[ml]'"
        )
