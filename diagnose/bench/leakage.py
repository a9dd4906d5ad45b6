"""The leakage check printed with every benchmark table.

A method leaks when a run it is scored on, or a run of the same machine (one
gear pair: its records share manufacturing errors, supports and sensor path),
was among the runs it read while fitting. Every :class:`~diagnose.bench.protocol.Fit`
records both sets of run ids; this module checks them against the dataset's
labels, fit by fit.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["LeakageError", "check_leakage"]


class LeakageError(RuntimeError):
    """A method was scored on runs (or machines) it had seen while fitting."""


def _machines(labels: pd.DataFrame, ids: np.ndarray) -> set[int]:
    if "machine_id" in labels.columns:
        return set(labels.loc[ids, "machine_id"].astype(np.int64).tolist())
    return set(np.asarray(ids).tolist())


def check_leakage(fits: Sequence[Any], labels: pd.DataFrame) -> list[dict[str, Any]]:
    """Return one row per fit: run and machine ids shared between fitting and test.

    Parameters
    ----------
    fits : sequence of Fit
        Every fitted method of a benchmark.
    labels : DataFrame
        The dataset's labels (``machine_id`` when it has machines).

    Returns
    -------
    list of dict
        ``axis``, ``seed``, ``method``, ``n_fit``, ``n_test``,
        ``shared_runs``, ``shared_machines`` and ``ok``.
    """
    rows = []
    for f in fits:
        runs = np.intersect1d(f.fit_ids, f.test_ids)
        machines = _machines(labels, f.fit_ids) & _machines(labels, f.test_ids)
        rows.append(
            {
                "axis": f.axis,
                "seed": int(f.seed),
                "method": f.method,
                "n_fit": int(np.asarray(f.fit_ids).size),
                "n_test": int(np.asarray(f.test_ids).size),
                "shared_runs": int(runs.size),
                "shared_machines": len(machines),
                "ok": bool(runs.size == 0 and not machines),
            }
        )
    return rows
