"""The training report of a model directory: learning curves, confusion, sizes.

``report.md`` states the dataset, the split, the counts and the validation
and test metrics, and links three figures: ``learning_curves.png`` (CNN: the
losses and the validation metric per epoch; classical: the validation metric
against the share of training runs), ``confusion.png`` (test runs, detection
and severity) and ``sizes.png`` (test runs: predicted against true size with
the calibrated intervals). :func:`plot_evaluation` draws the last two for
``gearspall evaluate --plot``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from diagnose.models.predictions import Predictions
from diagnose.models.tasks import (
    SIZE_TARGETS,
    detect_target,
    severity_target,
    size_from_model,
    size_target,
)

__all__ = ["metrics_markdown", "plot_evaluation", "write_training_report"]


def write_training_report(
    directory: Path,
    config: dict[str, Any],
    metrics: dict[str, Any],
    history: list[dict[str, Any]],
    test: Predictions,
    test_labels: pd.DataFrame,
) -> None:
    """Write ``report.md`` and its figures into a model directory."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = _learning_curves(config, history)
    fig.savefig(directory / "learning_curves.png", dpi=90)
    plt.close(fig)
    fig = plot_evaluation(test, test_labels, config["severity_names"])
    fig.savefig(directory / "evaluation.png", dpi=90)
    plt.close(fig)
    split = config["split"]
    lines = [
        f"# Training report: {config['model']} ({', '.join(config['tasks'])})",
        "",
        f"* dataset: `{config['dataset']['url']}` (manifest SHA-256 "
        f"`{config['dataset']['manifest_sha256'][:16]}...`, "
        f"{config['dataset']['n_runs']} runs)",
        f"* gear pair {config['gear_pair']['name']} "
        f"({config['gear_pair']['teeth'][0]}/{config['gear_pair']['teeth'][1]} teeth), "
        f"fs {config['fs_hz']:g} Hz, channels {', '.join(config['channels'])}, "
        f"tach {config['tach']}",
        f"* split by {split['by']}: {len(split['train'])} training, "
        f"{len(split['validation'])} validation (from the training side), "
        f"{len(split['test'])} test runs; seed {config['seed']}",
    ]
    if "window" in config:
        w = config["window"]
        lines.append(
            f"* input: {w['representation']} windows of {w['length']} samples"
            + (
                f" ({w['length'] / w['samples_per_rev']:g} pinion revolutions)"
                if w["representation"] == "angle"
                else ""
            )
            + f"; {config['cnn']['parameters']} parameters, "
            f"{config['cnn']['macs_per_window'] / 1e6:.2f} M multiply-accumulates "
            "per window; "
            f"{config['training']['epochs_run']} epochs (early stopping)"
        )
    lines += ["", "![learning curves](learning_curves.png)", ""]
    lines += metrics_markdown(metrics)
    lines += ["", "Test runs: ![confusion and sizes](evaluation.png)", ""]
    (directory / "report.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def metrics_markdown(metrics: dict[str, Any]) -> list[str]:
    """Markdown tables of metrics by set (detection, severity, sizing)."""

    def f(v: Any) -> str:
        return "n/a" if v is None else f"{v:.3f}"

    parts = [k for k in metrics if isinstance(metrics[k], dict)]
    out = []
    cls = [(p, t) for p in parts for t in ("detect", "severity") if t in metrics[p]]
    if cls:
        out += [
            "| set | task | runs | balanced accuracy | macro-F1 | AUROC | ECE |",
            "|---|---|---|---|---|---|---|",
        ]
        for p, t in cls:
            m = metrics[p][t]
            out.append(
                f"| {p} | {t} | {m['n']} | {f(m.get('balanced_accuracy'))} | "
                f"{f(m.get('macro_f1'))} | {f(m.get('auroc'))} | {f(m.get('ece'))} |"
            )
        out.append("")
    siz = [p for p in parts if "size" in metrics[p]]
    if siz:
        out += [
            "| set | size | unit | runs | MAE | RMSE | R² | Spearman ρ "
            "| 90 % interval coverage |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for p in siz:
            for name, m in metrics[p]["size"].items():
                out.append(
                    f"| {p} | {name} | {m['unit']} | {m['n']} | {f(m['mae'])} | "
                    f"{f(m['rmse'])} | {f(m['r2'])} | {f(m['spearman'])} | "
                    f"{f(m.get('coverage'))} |"
                )
        out.append("")
    return out


def _learning_curves(config: dict[str, Any], history: list[dict[str, Any]]) -> Any:
    import matplotlib.pyplot as plt

    if config["model"] == "cnn":
        fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
        ep = [h["epoch"] for h in history]
        a.plot(ep, [h["train_loss"] for h in history], label="training")
        a.plot(ep, [h["val_loss"] for h in history], label="validation")
        a.set(xlabel="epoch", ylabel="loss", title="loss")
        a.legend()
        b.plot(ep, [h["val_metric"] for h in history], color="C2")
        first = config["tasks"][0]
        b.set(
            xlabel="epoch",
            title=f"validation metric ({first})",
            ylabel="balanced accuracy" if first != "size" else "- size MAE (std units)",
        )
    else:
        fig, ax = plt.subplots(figsize=(5, 3.5))
        for task in config["tasks"]:
            rows = [h for h in history if h["task"] == task]
            ax.plot(
                [r["n_train"] for r in rows],
                [r["val_metric"] for r in rows],
                "o-",
                label=f"{task} ({'MAE' if task == 'size' else 'balanced accuracy'})",
            )
        ax.set(
            xlabel="training runs", ylabel="validation metric", title="learning curve"
        )
        ax.legend()
    fig.tight_layout()
    return fig


def plot_evaluation(pred: Predictions, labels: pd.DataFrame, names: list[str]) -> Any:
    """Confusion matrices and predicted-vs-true sizes with intervals."""
    import matplotlib.pyplot as plt

    panels: list[str] = []
    if pred.spall_probability is not None:
        panels.append("detect")
    if pred.severity_probability is not None:
        panels.append("severity")
    if pred.size is not None:
        panels += [t.name for t in SIZE_TARGETS]
    fig, axes = plt.subplots(
        1, max(len(panels), 1), figsize=(3.3 * max(len(panels), 1), 3.3), squeeze=False
    )
    truth = size_from_model(size_target(labels))
    spalled = np.isfinite(truth).all(axis=1)
    for ax, panel in zip(axes[0], panels, strict=False):
        if panel in ("detect", "severity"):
            if panel == "detect":
                y, ticks = detect_target(labels), ["healthy", "spalled"]
                d = pred.spall_detected.astype(float)
                p = np.column_stack([1 - d, d])
            else:
                y, p, ticks = severity_target(labels), pred.severity_probability, names
            k = len(ticks)
            cm = np.zeros((k, k), int)
            np.add.at(cm, (y, p.argmax(axis=1)), 1)
            ax.imshow(cm, cmap="Blues")
            for i in range(k):
                for j in range(k):
                    ax.text(j, i, str(cm[i, j]), ha="center", va="center", fontsize=8)
            ax.set_xticks(range(k), ticks, rotation=45, ha="right", fontsize=7)
            ax.set_yticks(range(k), ticks, fontsize=7)
            ax.set(xlabel="predicted", ylabel="true", title=panel)
            continue
        j = [t.name for t in SIZE_TARGETS].index(panel)
        t = SIZE_TARGETS[j]
        yt, yp = truth[spalled, j], pred.size[spalled, j]
        lo, hi = pred.size_lower[spalled, j], pred.size_upper[spalled, j]
        ax.errorbar(
            yt, yp, yerr=[yp - lo, hi - yp], fmt="o", ms=3, alpha=0.5, elinewidth=0.5
        )
        span = [np.nanmin(yt), np.nanmax(yt)]
        ax.plot(span, span, "k--", lw=0.8)
        if t.log:
            ax.set(xscale="log", yscale="log")
        ax.set(xlabel=f"true [{t.unit}]", ylabel=f"predicted [{t.unit}]", title=t.name)
    fig.tight_layout()
    return fig
