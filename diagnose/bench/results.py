"""The benchmark's tables: mean ± std over seeds, Markdown and JSON, and its plots.

Every row of the protocol is one (axis, seed, noise condition, group,
method); :func:`summarise` takes mean and sample standard deviation over the
seeds of each figure. :func:`markdown` writes the tables of ``results.md``:
the leakage check first, then one table per held-out axis, the SNR sweep,
detection by size level, sizing, the perturbed-simulator set, the monitored
machines and the real recordings, and the goals with what was measured.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["figures", "markdown", "summarise"]

DETECTION = (
    "balanced_accuracy",
    "balanced_accuracy_table1",
    "macro_f1",
    "auroc",
    "ece",
    "false_alarm",
)
SIZING = ("width", "length", "depth", "volume")
KEYS = ("axis", "condition", "group", "method")


def _flat(row: dict[str, Any]) -> dict[str, Any]:
    out = {k: row[k] for k in (*KEYS, "seed", "n", "n_spalled")}
    out |= {m: row.get(m, math.nan) for m in DETECTION}
    out |= {f"level:{k}": v for k, v in row.get("by_level", {}).items()}
    for t, m in (row.get("size") or {}).items():
        for k in ("mae", "rmse", "r2", "spearman", "coverage"):
            out[f"size:{t}:{k}"] = m.get(k, math.nan)
    return out


def summarise(rows: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """Mean, std and seed count of every figure, by (axis, condition, group, method)."""
    df = pd.DataFrame([_flat(r) for r in rows])
    if df.empty:
        return df
    num = [c for c in df.columns if c not in (*KEYS, "seed")]
    df[num] = df[num].astype(float)
    g = df.groupby(list(KEYS), sort=False)[num]
    out = g.mean().add_suffix(":mean").join(g.std(ddof=1).add_suffix(":std"))
    out["seeds"] = df.groupby(list(KEYS), sort=False)["seed"].nunique()
    return out.reset_index()


def _pm(row: pd.Series, key: str, scale: float = 1.0, digits: int = 3) -> str:
    m, s = row.get(f"{key}:mean", math.nan), row.get(f"{key}:std", math.nan)
    if m is None or not np.isfinite(m):
        return "–"
    txt = f"{m * scale:.{digits}f}"
    return txt + (f" ± {s * scale:.{digits}f}" if np.isfinite(s) else "")


def _table(header: Sequence[str], body: Sequence[Sequence[str]]) -> list[str]:
    if not body:
        return []
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in body]


def _detection_table(s: pd.DataFrame) -> list[str]:
    body = []
    for _, r in s.iterrows():
        body.append(
            [
                r["method"],
                r["group"],
                f"{r['n:mean']:.0f}",
                _pm(r, "balanced_accuracy"),
                _pm(r, "balanced_accuracy_table1"),
                _pm(r, "macro_f1"),
                _pm(r, "auroc"),
                _pm(r, "ece"),
                _pm(r, "false_alarm"),
            ]
        )
    return _table(
        [
            "method",
            "test runs",
            "n",
            "balanced acc.",
            "bal. acc. ≥ Table 1",
            "macro-F1",
            "AUROC",
            "ECE",
            "false alarms",
        ],
        body,
    )


def _snr_table(s: pd.DataFrame, key: str) -> list[str]:
    snr = s[s["condition"].str.startswith("snr=")]
    if snr.empty:
        return []
    levels = sorted({float(c[4:]) for c in snr["condition"]})
    body = []
    for m, g in snr.groupby("method", sort=False):
        cells = []
        for t in levels:
            r = g[g["condition"] == f"snr={t:g}"]
            cells.append(_pm(r.iloc[0], key, 100, 1) if len(r) else "–")
        body.append([m, *cells])
    return _table(["method", *(f"{t:g} dB" for t in levels)], body)


def _level_table(s: pd.DataFrame) -> list[str]:
    cols = [c[:-5] for c in s.columns if c.startswith("level:") and c.endswith(":mean")]
    cols = sorted(cols, key=lambda c: (c == "level:between levels", len(c), c))
    if not cols:
        return []
    body = []
    for _, r in s.iterrows():
        body.append(
            [
                r["method"],
                _pm(r, "false_alarm", 100, 1),
                *(_pm(r, c, 100, 0) for c in cols),
            ]
        )
    return _table(["method", "false alarms %", *(c[6:] + " %" for c in cols)], body)


def _size_table(s: pd.DataFrame) -> list[str]:
    body = []
    for _, r in s.iterrows():
        if not np.isfinite(r.get("size:volume:mae:mean", math.nan)):
            continue
        cells = [r["method"], r["group"]]
        for t in SIZING:
            cells.append(_pm(r, f"size:{t}:mae", 1, 2))
        cells += [
            _pm(r, "size:volume:r2", 1, 2),
            _pm(r, "size:volume:spearman", 1, 2),
            _pm(r, "size:volume:coverage", 100, 0),
        ]
        body.append(cells)
    if not body:
        return []
    head = [
        "method",
        "test runs",
        "width MAE mm",
        "length MAE mm",
        "depth MAE mm",
        "volume MAE mm³",
        "volume R²",
        "volume ρ",
        "90 % interval coverage %",
    ]
    return _table(head, body)


AXIS_TITLES = {
    "speed": "Held-out speed cells (whole speeds never seen in training)",
    "cell": "Held-out speed × load cells",
    "spall_size": "Held-out spall sizes (whole size levels never seen in training)",
    "machine": "Held-out machines (monitored machines unseen in training)",
}


def headline_table(summary: pd.DataFrame, snr_axis: str) -> list[str]:
    """Return the one-table summary: balanced accuracy [%] by method and held-out axis.

    Each cell is the balanced accuracy on all size levels, then on the
    healthy runs and the spalls at or above Table 1's size, at the stored
    noise on every held-out test run of the axis (mean over seeds); the last
    columns are the SNR sweep's lowest and 0 dB levels (spalls ≥ Table 1).
    """
    if summary.empty:
        return []
    st = summary[(summary["condition"] == "stored") & (summary["group"] == "all")]
    axes = [a for a in AXIS_TITLES if a in set(st["axis"])]
    snr = summary[
        (summary["axis"] == snr_axis) & summary["condition"].str.startswith("snr=")
    ]
    levels = sorted({float(c[4:]) for c in snr["condition"]})
    shown = sorted({t for t in (*levels[:1], 0.0) if t in levels})

    def cell(r: pd.DataFrame) -> str:
        if r.empty:
            return "–"
        a = r.iloc[0].get("balanced_accuracy:mean", math.nan)
        b = r.iloc[0].get("balanced_accuracy_table1:mean", math.nan)
        fmt = [f"{100 * v:.0f}" if np.isfinite(v) else "–" for v in (a, b)]
        return " / ".join(fmt)

    body = []
    for m in dict.fromkeys(st["method"]):
        row = [m]
        row += [cell(st[(st["axis"] == a) & (st["method"] == m)]) for a in axes]
        for t in shown:
            r = snr[(snr["condition"] == f"snr={t:g}") & (snr["method"] == m)]
            v = r.iloc[0]["balanced_accuracy_table1:mean"] if len(r) else math.nan
            row.append(f"{100 * v:.0f}" if np.isfinite(v) else "–")
        body.append(row)
    header = ["method", *(AXIS_SHORT[a] for a in axes)]
    header += [f"{snr_axis}, {t:g} dB, ≥ Table 1" for t in shown]
    return _table(header, body)


AXIS_SHORT = {
    "speed": "held-out speeds",
    "cell": "held-out cells",
    "spall_size": "held-out sizes",
    "machine": "held-out machines",
}
"""Column names of :func:`headline_table`."""


def rewrite_markdown(results_dir: str | Path) -> Path:
    """Rewrite ``results.md`` of a finished run from its ``results.json``.

    For a run made by an older version of this module: the tables are
    recomputed from the stored per-seed rows, nothing is re-scored.
    """
    import json

    d = Path(results_dir)
    result = json.loads((d / "results.json").read_text())
    (d / "results.md").write_text(markdown(result, summarise(result["rows"])))
    return d / "results.md"


def markdown(result: dict[str, Any], summary: pd.DataFrame) -> str:
    """Return ``results.md``."""
    cfg = result["config"]
    lines = [
        "# gearspall benchmark",
        "",
        f"Command: `{result['command']}`",
        "",
        f"Dataset: `{result['dataset']['url']}` ({result['dataset']['n_usable']} "
        f"usable runs, manifest sha256 `{result['dataset']['manifest_sha256'][:16]}…`);"
        " "
        f"seeds {', '.join(map(str, cfg['seeds']))}; threshold detectors at a "
        f"{cfg['false_alarm']:.0%} false-alarm rate on healthy training runs; "
        f"{'quick' if cfg['quick'] else 'full'} size. Mean ± std over seeds. "
        "`docs/benchmark.md` explains every column.",
        "",
    ]
    if result.get("elapsed_s") is not None:
        mach = result.get("machine", {})
        load = mach.get("load_average") or [math.nan]
        lines += [
            f"Wall time {result['elapsed_s'] / 60:.1f} min on {mach.get('cpus')} "
            f"CPUs (load average {load[-1]:.1f} over the last 15 min at the end; "
            "models and feature caches of an earlier run into the same "
            "directory are reused, which shortens it).",
            "",
        ]
    leak = result["leakage"]
    bad = [r for r in leak if not r["ok"]]
    lines += [
        "## Leakage check",
        "",
        f"{len(leak)} fits checked (every method, axis and seed): "
        + (
            "**all disjoint** — no run and no machine that a method was scored "
            "on was read while fitting it."
            if not bad
            else f"**LEAKAGE in {len(bad)} fit(s)**: "
            + "; ".join(
                f"{r['method']} on {r['axis']} seed {r['seed']}: "
                f"{r['shared_runs']} runs, {r['shared_machines']} machines"
                for r in bad[:5]
            )
        ),
        "",
    ]
    if summary.empty:
        return "\n".join(lines) + "\n"
    head = headline_table(summary, cfg["snr_axis"])
    if head:
        lines += [
            "## Summary",
            "",
            "Balanced accuracy [%] at the stored noise, all size levels / "
            "healthy and spalls ≥ Table 1's size, every held-out test run of "
            "each axis, mean over seeds; the last columns re-noise the "
            f"{cfg['snr_axis']} axis's test runs (sections below):",
            "",
            *head,
            "",
        ]
    for axis, title in AXIS_TITLES.items():
        s = summary[(summary["axis"] == axis) & (summary["condition"] == "stored")]
        if axis in result["notes"].get("skipped_axes", {}):
            lines += [
                f"## {title}",
                "",
                "Not evaluated: " + result["notes"]["skipped_axes"][axis],
                "",
            ]
        if s.empty:
            continue
        lines += [
            f"## {title}",
            "",
            "Detection at the stored noise (SNR per run as drawn by the plan):",
            "",
            *_detection_table(s),
            "",
        ]
        lv = _level_table(s[s["group"] == "all"])
        if lv:
            lines += [
                "Detection rate by spall size level (all held-out test runs):",
                "",
                *lv,
                "",
            ]
        sz = _size_table(s)
        if sz:
            lines += ["Sizing of the spalled test runs:", "", *sz, ""]
    snr_axis = cfg["snr_axis"]
    s = summary[summary["axis"] == snr_axis]
    t = _snr_table(s, "balanced_accuracy_table1")
    if t:
        n = result["notes"].get("snr_runs", 0)
        lines += [
            "## SNR sweep",
            "",
            f"The {snr_axis} axis's held-out test runs stored at ≥ "
            f"{max(cfg['snr_levels']):g} dB ({n} runs), re-noised to each level "
            "(`diagnose/bench/noise.py`; no test-time adaptation, thresholds and "
            "models as trained). Balanced accuracy [%] on healthy runs and spalls "
            "at or above Table 1's size:",
            "",
            *t,
            "",
            "Balanced accuracy [%] over all size levels:",
            "",
            *_snr_table(s, "balanced_accuracy"),
            "",
        ]
    p = summary[(summary["axis"] == snr_axis) & (summary["condition"] == "perturbed")]
    lines += ["## Perturbed simulator", ""]
    if p.empty:
        lines += [result["notes"].get("perturbed", "Not evaluated."), ""]
    else:
        lines += [
            result["notes"].get("perturbed", ""),
            "",
            *_detection_table(p),
            "",
            *_level_table(p),
            "",
        ]
    for key, title in (
        ("monitored", "Monitored machines"),
        ("real", "Real recordings"),
    ):
        sec = result.get(key)
        lines += [f"## {title}", ""]
        lines += sec["markdown"] if sec else ["Not evaluated."]
        lines += [""]
    if result.get("goals"):
        lines += [
            "## Goals",
            "",
            *_table(
                ["goal", "measured", "met"],
                [[g["goal"], g["measured"], g["met"]] for g in result["goals"]],
            ),
            "",
        ]
    return "\n".join(lines) + "\n"


def figures(
    result: dict[str, Any],
    summary: pd.DataFrame,
    out: Path,
    volume: tuple[np.ndarray, np.ndarray] | None,
) -> list[str]:
    """Write the plots (balanced accuracy vs SNR, detection by level, volume)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    axis = result["config"]["snr_axis"]
    # one colour per method over every plot (more methods than a 10-colour cycle)
    names = list(dict.fromkeys(summary["method"])) if not summary.empty else []
    cmap = plt.get_cmap("tab20")
    colour = {m: cmap(i % 20) for i, m in enumerate(names)}
    s = summary[(summary["axis"] == axis) & summary["condition"].str.startswith("snr=")]
    if not s.empty:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
        for ax, key, title in zip(
            axes,
            ("balanced_accuracy_table1", "balanced_accuracy"),
            ("spalls ≥ Table 1's size", "all size levels"),
            strict=True,
        ):
            for m, g in s.groupby("method", sort=False):
                t = np.array([float(c[4:]) for c in g["condition"]])
                o = np.argsort(t)
                y = 100 * g[f"{key}:mean"].to_numpy()[o]
                e = 100 * np.nan_to_num(g[f"{key}:std"].to_numpy()[o])
                style = "-o" if not m.startswith("indicator") else ":."
                ax.errorbar(
                    t[o], y, yerr=e, fmt=style, capsize=2, label=m, ms=4, c=colour[m]
                )
            ax.axhline(50, color="0.6", lw=0.8)
            ax.set(xlabel="SNR [dB]", title=f"held-out {axis} cells: {title}")
            ax.grid(alpha=0.3)
        axes[0].set_ylabel("balanced accuracy [%]")
        axes[1].legend(fontsize=7, ncol=2, loc="lower right")
        fig.tight_layout()
        fig.savefig(out / "balanced_accuracy_vs_snr.png", dpi=120)
        plt.close(fig)
        written.append("balanced_accuracy_vs_snr.png")
    s = summary[
        (summary["axis"] == axis)
        & (summary["condition"] == "stored")
        & (summary["group"] == "all")
    ]
    cols = [
        c[:-5] for c in s.columns if c.startswith("level:L") and c.endswith(":mean")
    ]
    cols = sorted(cols, key=lambda c: int(c[7:]))
    if not s.empty and cols:
        fig, ax = plt.subplots(figsize=(8, 4.2))
        # the healthy runs' flag rate first: a detection rate reads against it
        cols = ["false_alarm", *cols]
        x = np.arange(len(cols))
        for _, r in s.iterrows():
            style = "-o" if not r["method"].startswith("indicator") else ":."
            ax.plot(
                x,
                [100 * r[f"{c}:mean"] for c in cols],
                style,
                label=r["method"],
                ms=4,
                c=colour[r["method"]],
            )
        ax.axvline(0.5, color="0.6", lw=0.8)
        ax.set_xticks(x, ["healthy", *(c[6:] for c in cols[1:])])
        ax.set(
            xlabel="healthy runs (false alarms), then spall size level (L1 smallest;"
            " L6 is Table 1 in the default plan)",
            ylabel="runs flagged [%]",
            title=f"held-out {axis} cells, stored noise: detection by size",
        )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(out / "detection_by_level.png", dpi=120)
        plt.close(fig)
        written.append("detection_by_level.png")
    if volume is not None and volume[0].size:
        true, pred = volume
        fig, ax = plt.subplots(figsize=(5, 4.6))
        ax.loglog(true, pred, "o", ms=4, alpha=0.7, label="test runs")
        lim = [min(true.min(), pred.min()) * 0.7, max(true.max(), pred.max()) * 1.4]
        ax.plot(lim, lim, "k--", lw=0.8, label="predicted = true")
        ax.set(
            xlabel="true removed volume [mm³]",
            ylabel="predicted removed volume [mm³]",
            title=f"rf, held-out {axis} cells, seed {result['config']['seeds'][0]}",
        )
        ax.legend()
        ax.grid(alpha=0.3, which="both")
        fig.tight_layout()
        fig.savefig(out / "volume_predicted_vs_true.png", dpi=120)
        plt.close(fig)
        written.append("volume_predicted_vs_true.png")
    return written
