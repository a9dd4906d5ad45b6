"""``gearspall evaluate``: score a saved model on a dataset.

On the dataset the model was trained on, only its held-out test runs are
scored; on another dataset (same gear pair, fs and channels), every usable
run. Prints balanced accuracy, macro-F1, AUROC and ECE for detection and
severity, and MAE / RMSE [mm, mm^3], R^2, Spearman's rho and the calibrated
interval's coverage for each size.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

__all__ = ["HELP", "add_arguments", "run"]

HELP = "score a saved model on a dataset (detection, severity and sizing metrics)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall evaluate``."""
    parser.add_argument(
        "--model",
        type=Path,
        required=True,
        metavar="MODELDIR",
        help="model directory written by gearspall train",
    )
    parser.add_argument(
        "--data", type=Path, required=True, metavar="DIR", help="dataset directory"
    )
    parser.add_argument(
        "--json", type=Path, metavar="OUT.json", help="write the metrics as JSON"
    )
    parser.add_argument(
        "--plot",
        type=Path,
        metavar="OUT.png",
        help="write the confusion matrices and predicted-vs-true sizes",
    )


def run(args: argparse.Namespace) -> int:
    """Evaluate; user errors raise ValueError/OSError (one line, exit 2)."""
    for flag, path in (("--json", args.json), ("--plot", args.plot)):
        if path is not None and not path.parent.is_dir():
            raise OSError(f"{flag} {path}: no such directory {path.parent}")
    if not args.data.exists():
        raise OSError(f"--data {args.data}: no such dataset directory")
    from diagnose.models.predictor import evaluate_model
    from diagnose.models.train import _json
    from diagnose.models.training_report import metrics_markdown, plot_evaluation

    result = evaluate_model(args.model, args.data)
    print(
        f"{result['model']} ({', '.join(result['tasks'])}) on {result['dataset']}: "
        f"{result['n_runs']} {result['runs']}"
    )
    print("\n".join(metrics_markdown(result["metrics"])))
    if args.json is not None:
        body = _json({k: v for k, v in result.items() if not k.startswith("_")})
        args.json.write_text(json.dumps(body, indent=1, allow_nan=False) + "\n")
    if args.plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from diagnose.models.predictor import load_model

        names = load_model(args.model).config["severity_names"]
        fig = plot_evaluation(result["_predictions"], result["_labels"], names)
        fig.savefig(args.plot, dpi=90)
        plt.close(fig)
    return 0
