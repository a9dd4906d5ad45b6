"""What a model learns from a dataset's label table: the tasks and their targets.

Three tasks, each a function of the label row of a run:

``detect``
    healthy (0) or spalled (1), from the ``spalled`` column;
``severity``
    the severity class, from the ``severity`` column (0 = healthy, then the
    plan's classes by removed volume, named in ``severity_name``);
``size``
    the spall's size, regressed on spalled runs only: width, length and depth
    [mm] and the removed volume as ``log(volume / mm^3)`` (it spans three
    decades, so its error is relative). Healthy runs have no size.

Labels are in SI in the table (m, m^3); targets are in mm and mm^3 (the units
the reports print), converted here once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import NDArray

__all__ = [
    "SIZE_TARGETS",
    "TASKS",
    "SizeTarget",
    "check_tasks",
    "detect_target",
    "expand_task",
    "severity_target",
    "size_from_model",
    "size_target",
]

TASKS = ("detect", "severity", "size")
"""The tasks, in the order ``--task all`` trains them."""


@dataclass(frozen=True, slots=True)
class SizeTarget:
    """One regressed size: label column, name, unit and whether it is a log."""

    column: str
    name: str
    unit: str
    scale: float  # SI label x scale = target unit
    log: bool = False


SIZE_TARGETS: tuple[SizeTarget, ...] = (
    SizeTarget("spall_width", "width", "mm", 1e3),
    SizeTarget("spall_length", "length", "mm", 1e3),
    SizeTarget("spall_depth", "depth", "mm", 1e3),
    SizeTarget("removed_volume", "volume", "mm^3", 1e9, log=True),
)
"""The size targets, in model-output order."""


def expand_task(task: str) -> tuple[str, ...]:
    """Return the tasks of a ``--task`` value (``"all"`` is every task)."""
    if task == "all":
        return TASKS
    if task not in TASKS:
        raise ValueError(f"task must be one of {', '.join(TASKS)} or all, got {task!r}")
    return (task,)


def detect_target(labels: pd.DataFrame) -> NDArray[np.int64]:
    """Return 1 for spalled runs, 0 for healthy ones."""
    return labels["spalled"].to_numpy(bool).astype(np.int64)


def severity_target(labels: pd.DataFrame) -> NDArray[np.int64]:
    """Return the severity class of each run (0 = healthy)."""
    return labels["severity"].to_numpy(np.int64)


def size_target(labels: pd.DataFrame) -> NDArray[np.float64]:
    """Return the size targets of spalled runs, shape (n_runs, 4), NaN for healthy.

    Columns follow :data:`SIZE_TARGETS`: width, length, depth [mm] and
    ``log(volume / mm^3)``.
    """
    out = np.full((len(labels), len(SIZE_TARGETS)), np.nan)
    spalled = labels["spalled"].to_numpy(bool)
    for j, t in enumerate(SIZE_TARGETS):
        v = labels[t.column].to_numpy(np.float64) * t.scale
        if t.log:
            with np.errstate(divide="ignore", invalid="ignore"):
                v = np.log(v)
        out[:, j] = np.where(spalled, v, np.nan)
    return out


def size_from_model(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Turn model-scale size outputs (log volume) into reported units (mm, mm^3)."""
    out = np.array(values, dtype=np.float64, copy=True)
    for j, t in enumerate(SIZE_TARGETS):
        if t.log:
            out[..., j] = np.exp(out[..., j])
    return out


def check_tasks(labels: pd.DataFrame, tasks: tuple[str, ...], where: str) -> None:
    """Refuse, in one line, a task the label table cannot teach.

    Parameters
    ----------
    labels : pandas.DataFrame
        Label rows of the runs that will train the model.
    tasks : tuple of str
        Tasks asked for.
    where : str
        Name of the runs in the message (e.g. the dataset directory).
    """
    need = {
        "detect": ("spalled",),
        "severity": ("severity", "severity_name"),
        "size": ("spalled", *(t.column for t in SIZE_TARGETS)),
    }
    for task in tasks:
        missing = [c for c in need[task] if c not in labels.columns]
        if missing:
            raise ValueError(
                f"{where} has no {', '.join(missing)} label column(s): it cannot "
                f"train task {task!r}"
            )
    if "detect" in tasks and len(np.unique(detect_target(labels))) < 2:
        raise ValueError(
            f"{where}: the training runs are all healthy or all spalled; task "
            "'detect' needs both"
        )
    if "severity" in tasks and len(np.unique(severity_target(labels))) < 2:
        raise ValueError(
            f"{where}: the training runs hold a single severity class; task "
            "'severity' needs at least two"
        )
    if "size" in tasks:
        sizes = size_target(labels)
        if not np.isfinite(sizes).all(axis=1).any():
            raise ValueError(
                f"{where} has no spalled training run with a spall size: task "
                "'size' needs spall sizes"
            )
