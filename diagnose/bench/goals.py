"""The benchmark issue's goals, each with what was measured and whether it is met.

Every goal is stated on the best method for it (named), from the summary
table; a goal the run could not measure (an axis skipped, a set too small)
says so rather than passing.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["goals"]


def _best(rows: pd.DataFrame, key: str) -> tuple[str, float]:
    col = f"{key}:mean"
    if rows.empty or col not in rows or not np.isfinite(rows[col]).any():
        return "–", math.nan
    r = rows.loc[rows[col].idxmax()]
    return str(r["method"]), float(r[col])


def _goal(text: str, measured: str, value: float, ok: bool) -> dict[str, Any]:
    met = "not measured" if not np.isfinite(value) else ("yes" if ok else "no")
    return {"goal": text, "measured": measured, "met": met}


def _snr_min(s: pd.DataFrame, key: str, lo: float, hi: float) -> tuple[str, float]:
    """Best method by its lowest value over the SNR levels in [lo, hi]."""
    snr = s[s["condition"].str.startswith("snr=")].copy()
    if snr.empty:
        return "–", math.nan
    snr["t"] = [float(c[4:]) for c in snr["condition"]]
    snr = snr[(snr["t"] >= lo) & (snr["t"] <= hi)]
    worst = snr.groupby("method")[f"{key}:mean"].min()
    if worst.empty or not np.isfinite(worst).any():
        return "–", math.nan
    return str(worst.idxmax()), float(worst.max())


def goals(summary: pd.DataFrame, axis: str, ranges: dict[str, float]) -> list[dict]:
    """Return the goal rows (``goal``, ``measured``, ``met``)."""
    if summary.empty:
        return []
    s = summary[summary["axis"] == axis]
    out = []
    for key, floor, what in (
        ("balanced_accuracy_table1", 0.98, "spalls ≥ Table 1"),
        ("balanced_accuracy", 0.90, "all size levels"),
    ):
        m, v = _snr_min(s, key, 0.0, math.inf)
        out.append(
            _goal(
                f"held-out {axis} cells, SNR ≥ 0 dB, {what}: balanced "
                f"accuracy ≥ {floor:.0%}",
                f"{v:.1%} ({m}, lowest level)",
                v,
                v >= floor,
            )
        )
    for t, floor in ((-4.0, 0.85), (0.0, 0.95)):
        m, v = _snr_min(s, "balanced_accuracy_table1", t, t)
        out.append(
            _goal(
                f"{t:g} dB, spalls ≥ Table 1: ≥ {floor:.0%}",
                f"{v:.1%} ({m})",
                v,
                v >= floor,
            )
        )
    snr = s[s["condition"].str.startswith("snr=")]
    snr = snr[[float(c[4:]) <= 0.0 for c in snr["condition"]]]
    if not snr.empty and "cnn" in set(snr["method"]):
        shown = sorted({float(c[4:]) for c in snr["condition"]})
        by = snr.groupby("method")["balanced_accuracy:mean"].mean()
        others = by.drop("cnn")
        gap = float(by["cnn"] - others.max()) if len(others) else math.nan
        out.append(
            _goal(
                "CNN ≥ 5 points above every other method at SNR ≤ 0 dB",
                f"{100 * gap:+.1f} points vs {others.idxmax()} (balanced "
                f"accuracy, mean over {', '.join(f'{t:g}' for t in shown)} dB)",
                gap,
                gap >= 0.05,
            )
        )
    stored = s[(s["condition"] == "stored") & (s["group"] == "all")]
    col = "size:volume:mae:mean"
    # no sizing column at all when no model was trained (detectors only)
    sized = stored[np.isfinite(stored[col])] if col in stored else stored.iloc[:0]
    if not sized.empty:
        r = sized.loc[sized["size:volume:mae:mean"].idxmin()]
        v = r["size:volume:mae:mean"] / ranges["volume"]
        out.append(
            _goal(
                "removed-volume MAE ≤ 15 % of its range",
                f"{v:.1%} ({r['method']})",
                v,
                v <= 0.15,
            )
        )
        for t in ("length", "width", "depth"):
            rr = sized.loc[sized[f"size:{t}:mae:mean"].idxmin()]
            v = rr[f"size:{t}:mae:mean"] / ranges[t]
            out.append(
                _goal(
                    f"{t} MAE ≤ 20 % of its range",
                    f"{v:.1%} ({rr['method']})",
                    v,
                    v <= 0.20,
                )
            )
        m, v = _best(sized, "size:volume:r2")
        out.append(_goal("volume R² ≥ 0.8", f"{v:.2f} ({m})", v, v >= 0.8))
        cov = sized["size:volume:coverage:mean"]
        out.append(
            _goal(
                "90 % intervals cover 88–92 % (volume)",
                ", ".join(
                    f"{c:.0%} ({mm})"
                    for c, mm in zip(cov, sized["method"], strict=True)
                ),
                float(cov.mean()),
                bool(((cov >= 0.88) & (cov <= 0.92)).any()),
            )
        )
    p = s[s["condition"] == "perturbed"]
    m, v = _best(p, "balanced_accuracy_table1")
    out.append(
        _goal(
            "perturbed simulator, spalls ≥ Table 1: ≥ 90 %",
            f"{v:.1%} ({m})",
            v,
            v >= 0.90,
        )
    )
    return out


def extra_goals(result: dict[str, Any]) -> list[dict]:
    """Return the goals of the monitored machines and the real recordings."""
    out = []
    mon = (result.get("monitored") or {}).get("summary") or {}
    if mon:
        d, fa, rate = mon["detected_table1"], mon["false_alarm"], mon["false_alarm_set"]
        out.append(
            _goal(
                "monitored machines: Table 1's spall ≥ 99 % detected at ≤ 1 % "
                "false alarms",
                f"{d:.1%} detected, {fa:.1%} false alarms "
                f"(threshold set for {rate:.1%})",
                d,
                d >= 0.99 and fa <= 0.01 and rate <= 0.01,
            )
        )
    real = result.get("real")
    if real:
        v = [x for x in real["verdicts"] if "error" not in x]
        if not v:
            out.append(
                _goal(
                    "SpectraQuest (a): physics verdict right at every load",
                    "not evaluated (the recordings are too short for the "
                    "verdict's baseline; see Real recordings)",
                    math.nan,
                    False,
                )
            )
        else:
            ok = sum((not x["healthy_flagged"]) and x["broken_flagged"] for x in v)
            out.append(
                _goal(
                    "SpectraQuest (a): physics verdict right at every load",
                    f"{ok} of {len(v)} loads",
                    float(ok),
                    ok == len(v),
                )
            )
        b = real["own_segments"]
        if b:
            loads = sorted({r["load"] for r in b})
            best = max(
                {r["method"] for r in b},
                key=lambda m: min(r["auroc"] for r in b if r["method"] == m),
            )
            worst = min(r["auroc"] for r in b if r["method"] == best)
            out.append(
                _goal(
                    "SpectraQuest (b): broken separated at every load",
                    f"{best}: lowest AUROC {worst:.2f} over loads "
                    f"{', '.join(map(str, loads))} %",
                    worst,
                    worst >= 0.999,
                )
            )
    return out
