"""Monitored machines: each held-out machine against its own healthy history.

Field monitoring compares a machine with itself. On the ``machine`` axis the
test split holds whole monitored machines that no method saw in training; for
each, :class:`~diagnose.monitoring.MonitoredDetector` (references and a
threshold per machine, ``threshold_scope="machine"``) is fitted on the
machine's own healthy records and then scores

* its spalled records (detection rate, all of them and those at or above
  Table 1's size), and
* each healthy record *left out of the fit* (the detector refitted on the
  others): the false-alarm rate, measured on records the fit never read.

The false-alarm rate set is the benchmark's, or ``1/n`` when the machine's
``n`` healthy records cannot calibrate it (recorded with the row). No label of
the machine is used: its history is healthy by construction, as a monitored
machine's baseline is in the field.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from diagnose.bench.scoring import TABLE1_VOLUME

__all__ = ["monitored_rows", "monitored_section"]


def _detector(ds: Any, layout: dict[str, Any], fa: float) -> Any:
    from diagnose.monitoring import MonitoredDetector

    teeth = layout["gear_pair"]["teeth"]
    return MonitoredDetector(
        fs=float(ds.fs),
        z_pinion=int(teeth[0]),
        z_gear=int(teeth[1]),
        channels=[*layout["channels"], layout["tach"]],
        tach=layout["tach"],
        false_alarm=fa,
        threshold_scope="machine",
    )


def _first_fit(
    ds: Any, layout: dict[str, Any], rates: list[float], X: np.ndarray, m: int
) -> tuple[float, Any]:
    """Fit at the first rate of ``rates`` that ``X`` can calibrate."""
    err: ValueError | None = None
    for fa in rates:
        try:
            return fa, _detector(ds, layout, fa).fit(X, machines=np.full(len(X), m))
        except ValueError as e:
            err = e
    assert err is not None
    raise err


def monitored_rows(ds: Any, seeds: tuple[int, ...], false_alarm: float) -> list[dict]:
    """One row per (seed, held-out monitored machine)."""
    from diagnose.models.runsplit import model_split
    from diagnose.models.train import dataset_layout

    lab = ds.labels
    if "machine_kind" not in lab.columns:
        return []
    layout = dataset_layout(ds)
    names = [*layout["channels"], layout["tach"]]
    rows = []
    for seed in seeds:
        sets = model_split(ds, "machine", seed=seed)
        test = lab.loc[sets["test"]]
        mon = test[test["machine_kind"] == "monitored"]
        for m, g in mon.groupby("machine_id"):
            healthy = g.index[~g["spalled"].to_numpy(bool)].to_numpy(np.int64)
            spalled = g.index[g["spalled"].to_numpy(bool)].to_numpy(np.int64)
            n = healthy.size
            row: dict[str, Any] = {
                "seed": seed,
                "machine": int(m),
                "n_healthy": int(n),
                "n_spalled": int(spalled.size),
            }
            X = np.asarray(ds.load(np.r_[healthy, spalled], names), dtype=np.float64)
            Xh, Xs = X[:n], X[n:]
            # the stated rate, else the smallest the n - 1 records of a
            # left-out fit calibrate (only runs with a same-speed reference
            # count, so the need is found by trying)
            rates = [false_alarm] + [
                1.0 / k + 1e-9 for k in range(n - 1, 2, -1) if 1.0 / k > false_alarm
            ]
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)
                    fa, first = _first_fit(ds, layout, rates, Xh[1:], m)
                    row["false_alarm_set"] = fa
                    det = _detector(ds, layout, fa).fit(Xh, machines=np.full(n, m))
                    hit = det.predict(Xs, machines=np.full(len(Xs), m)).astype(bool)
                    alarms = [bool(first.predict(Xh[:1], machines=[m])[0])]
                    for k in range(1, n):
                        keep = np.delete(np.arange(n), k)
                        d = _detector(ds, layout, fa).fit(
                            Xh[keep], machines=np.full(n - 1, m)
                        )
                        alarms.append(bool(d.predict(Xh[k : k + 1], machines=[m])[0]))
            except ValueError as e:
                row["error"] = str(e)
                row.setdefault("false_alarm_set", float("nan"))
                rows.append(row)
                continue
            big = lab.loc[spalled, "removed_volume"].to_numpy() >= TABLE1_VOLUME * (
                1 - 1e-9
            )
            row |= {
                "detected": float(hit.mean()) if hit.size else float("nan"),
                "detected_table1": float(hit[big].mean())
                if big.any()
                else float("nan"),
                "n_table1": int(big.sum()),
                "false_alarm": float(np.mean(alarms)),
            }
            rows.append(row)
    return rows


def monitored_section(rows: list[dict], false_alarm: float) -> dict[str, Any]:
    """Return the ``monitored`` entry of the results (rows, summary, Markdown)."""
    from diagnose.bench.results import _table

    ok = [r for r in rows if "error" not in r]
    md = [
        "Each held-out monitored machine against its own healthy records "
        "(`diagnose/bench/monitored.py`): detection of its spalled records, and "
        "false alarms on each healthy record left out of the fit.",
        "",
    ]
    if not rows:
        return {"rows": [], "markdown": [*md, "Not evaluated: no monitored machine."]}
    body = [
        [
            str(r["seed"]),
            str(r["machine"]),
            str(r["n_healthy"]),
            f"{r['false_alarm_set']:.3f}",
            *(
                (
                    f"{r['detected']:.0%}",
                    f"{r['detected_table1']:.0%} of {r['n_table1']}",
                    f"{r['false_alarm']:.0%}",
                )
                if "error" not in r
                else ("–", "–", r["error"])
            ),
        ]
        for r in rows
    ]
    md += _table(
        [
            "seed",
            "machine",
            "healthy records",
            "false-alarm rate set",
            "spalled detected",
            "≥ Table 1 detected",
            "false alarms (left out)",
        ],
        body,
    )
    summary = {}
    if ok:
        for k in ("detected", "detected_table1", "false_alarm"):
            v = np.array([r[k] for r in ok], dtype=float)
            summary[k] = float(np.nanmean(v)) if np.isfinite(v).any() else float("nan")
        summary["false_alarm_set"] = float(max(r["false_alarm_set"] for r in ok))
        md += [
            "",
            f"Mean over machines and seeds: {summary['detected_table1']:.1%} of "
            f"spalls ≥ Table 1 detected, {summary['detected']:.1%} of all spalled "
            f"records, {summary['false_alarm']:.1%} false alarms on left-out healthy "
            f"records (rate set {summary['false_alarm_set']:.3f}; the benchmark's "
            f"{false_alarm:.0%} needs ≥ {round(1 / false_alarm) - 1} healthy records "
            "per machine).",
        ]
    return {"rows": rows, "summary": summary, "markdown": md}
