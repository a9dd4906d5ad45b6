"""The run-level split a model trains on, and the checks that it leaks nothing.

:func:`model_split` wraps :func:`diagnose.splits.split` (the protocol's one
splitter) with the held-out axes of ``gearspall train --split``:
``run``, ``speed``, ``cell``, ``spall_size`` and ``machine`` (a dataset
without the ``machine_id`` column counts each progression, else each run, as a
machine). :func:`check_disjoint` asserts what every model here
relies on: no run id, and no machine id where the column exists, is shared by
train, validation and test. Windows are cut from the runs of one set only,
after this split (:mod:`diagnose.models.windows`). The splitter keeps every
machine on one side whatever the axis (a monitored machine's records on
training cells join the test side as its context), and the check asserts it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from synth.dataset import Dataset

__all__ = ["SPLIT_AXES", "check_disjoint", "model_split"]

SPLIT_AXES = ("speed", "cell", "spall_size", "machine", "run")
"""Values of ``gearspall train --split`` (default ``speed``)."""


def model_split(
    dataset: Dataset, by: str, *, seed: int
) -> dict[str, NDArray[np.int64]]:
    """Train / validation / test run ids of a dataset, held out along ``by``.

    Parameters
    ----------
    dataset : synth.dataset.Dataset
        The open dataset.
    by : {"speed", "cell", "spall_size", "machine", "run"}
        Held-out axis (see :func:`diagnose.splits.split`).
    seed : int
        Seed of the random assignments.

    Returns
    -------
    dict
        ``train``, ``validation``, ``test`` (sorted run ids) and, when the
        split has them, ``test_interpolation`` / ``test_extrapolation`` /
        ``test_healthy``.

    Raises
    ------
    ValueError
        Unknown axis, a dataset that cannot be split that way (no cells, no
        levels), or sets that share a run or machine.
    """
    from diagnose.splits import split

    if by not in SPLIT_AXES:
        raise ValueError(f"--split must be one of {', '.join(SPLIT_AXES)}, got {by!r}")
    s = split(dataset, by=by, seed=seed)
    out = {"train": s.train, "validation": s.validation, "test": s.test}
    for name, ids in s.test_groups.items():
        out[f"test_{name}"] = np.asarray(ids, dtype=np.int64)
    check_disjoint(dataset, out, machines="machine_id" in dataset.labels.columns)
    return out


def check_disjoint(
    dataset: Dataset, sets: dict[str, NDArray[np.int64]], *, machines: bool
) -> None:
    """Raise ``ValueError`` if train, validation and test share a run (or a machine).

    Machines are checked with ``machines=True`` (the dataset has a
    ``machine_id`` column).
    """
    main = ("train", "validation", "test")
    ids = {k: set(np.asarray(sets[k]).tolist()) for k in main}
    for i, a in enumerate(main):
        for b in main[i + 1 :]:
            if ids[a] & ids[b]:
                raise ValueError(f"{a} and {b} share run ids")
    if machines:
        machine = dataset.labels["machine_id"]
        ms = {k: set(machine.loc[sorted(ids[k])].tolist()) for k in main}
        for i, a in enumerate(main):
            for b in main[i + 1 :]:
                if ms[a] & ms[b]:
                    raise ValueError(f"{a} and {b} share machine ids")
