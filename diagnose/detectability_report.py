"""The detectability map as tables, Markdown, JSON and a heat map.

:func:`rate_table`, :func:`power_table` and :func:`smallest_detected` turn a
:class:`~diagnose.detectability.DetectabilityMap` into size × speed tables;
:func:`markdown` writes them all with the command and the configuration that
produced them; :func:`plot_map` draws the true-positive rates as heat maps
(one row per regime, one column per SNR band; matplotlib is imported only
when drawing); :func:`write_report` writes ``detectability.md``,
``detectability.json`` and ``detectability.png`` into a directory.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from diagnose.detectability import DetectabilityMap

__all__ = [
    "POWER_COLUMNS",
    "as_json",
    "markdown",
    "plot_map",
    "power_table",
    "rate_table",
    "regimes_of",
    "smallest_detected",
    "write_report",
]

#: Twin component powers of the map, with what each compares [dB].
POWER_COLUMNS: dict[str, str] = {
    "spall_vs_signal_db": "spall component vs the signal (raw record)",
    "spall_vs_healthy_d_db": "spall component vs the healthy TSA difference signal "
    "(the machine's own errors: what a fleet detector sees past)",
    "spall_vs_own_mismatch_db": "spall component vs what the machine's own healthy "
    "references leave of the healthy twin (what a monitored detector sees past; "
    "inf: a reference equals the twin, only noise limits)",
    "spall_vs_noise_0db_db": "spall component vs the noise left in the TSA "
    "difference signal at 0 dB SNR (add the SNR for other levels)",
}

HEALTHY_ROW = "healthy (false alarms)"


def _band_name(band: tuple[float, float]) -> str:
    return f"{band[0]:g} to {band[1]:g} dB"


def regimes_of(dmap: DetectabilityMap) -> list[str]:
    """Regime:statistic names present in the map, fleet first."""
    return sorted(
        set(dmap.rates["regime"]), key=lambda r: (not r.startswith("fleet"), r)
    )


def rate_table(
    dmap: DetectabilityMap, regime: str, band: int, *, runs: bool = False
) -> pd.DataFrame:
    """Rates [%] by size bin (rows, then the healthy row) × speed band (columns).

    Parameters
    ----------
    dmap : DetectabilityMap
    regime : str
        ``"fleet:localisation"``, ``"fleet:sidebands"`` or ``"monitored:peak"``.
    band : int
        Index of the SNR band.
    runs : bool, default False
        Return the number of runs per cell instead of the rates.

    Returns
    -------
    pandas.DataFrame
        True-positive rates of each size bin and, last, the realised
        false-alarm rate on held-out healthy runs; NaN where no run was
        evaluated.
    """
    r = dmap.rates
    sel = r[(r["regime"] == regime) & (r["band"] == band)]
    index = [*dmap.sizes.names, HEALTHY_ROW]
    table = pd.DataFrame(np.nan, index=index, columns=list(dmap.speeds.names))
    for row in sel.itertuples():
        name = HEALTHY_ROW if row.size < 0 else dmap.sizes.names[row.size]
        table.loc[name, dmap.speeds.names[row.speed]] = (
            row.n_runs if runs else 100.0 * row.rate
        )
    return table


def power_table(dmap: DetectabilityMap, column: str) -> pd.DataFrame:
    """Median over spalled runs of a twin component power [dB], size × speed."""
    p = dmap.powers
    table = pd.DataFrame(
        np.nan, index=list(dmap.sizes.names), columns=list(dmap.speeds.names)
    )
    if p.empty or column not in p:
        return table
    for (k, g), vals in p.groupby(["size", "speed"])[column]:
        v = vals.to_numpy(dtype=np.float64)
        v = v[~np.isnan(v)]
        if v.size and k >= 0:
            table.loc[dmap.sizes.names[k], dmap.speeds.names[g]] = float(np.median(v))
    return table


def smallest_detected(
    dmap: DetectabilityMap, regime: str, band: int, *, goal: float = 0.9
) -> pd.Series:
    """Per speed band, the smallest size bin detected at >= ``goal`` (every larger too).

    Returns "none" where even the largest bin misses the goal, "" where the
    cell was not evaluated.
    """
    tpr = rate_table(dmap, regime, band).drop(index=HEALTHY_ROW) / 100.0
    out = {}
    for speed in tpr.columns:
        col = tpr[speed].to_numpy(dtype=np.float64)
        if np.all(np.isnan(col)):
            out[speed] = ""
            continue
        best = "none"
        for k in range(len(col) - 1, -1, -1):
            if np.isnan(col[k]) or col[k] < goal:
                break
            best = tpr.index[k]
        out[speed] = best
    return pd.Series(out)


def _fmt(v: Any, digits: int = 0) -> str:
    if isinstance(v, str):
        return v
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, float) and math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}f}"


def _md(table: pd.DataFrame, corner: str, digits: int = 0) -> str:
    head = "| " + " | ".join([corner, *map(str, table.columns)]) + " |"
    rule = "|" + "---|" * (len(table.columns) + 1)
    lines = [head, rule]
    for name, row in table.iterrows():
        lines.append(
            "| " + " | ".join([str(name), *(_fmt(v, digits) for v in row)]) + " |"
        )
    return "\n".join(lines)


def _with_runs(dmap: DetectabilityMap, regime: str, band: int) -> pd.DataFrame:
    rates = rate_table(dmap, regime, band)
    runs = rate_table(dmap, regime, band, runs=True)
    out = rates.astype(object)
    for i in rates.index:
        for c in rates.columns:
            v = rates.loc[i, c]
            out.loc[i, c] = "" if np.isnan(v) else f"{v:.0f} ({runs.loc[i, c]:.0f})"
    return out


def markdown(dmap: DetectabilityMap, *, command: str, source: str) -> str:
    """Write the whole map as one Markdown document.

    Parameters
    ----------
    dmap : DetectabilityMap
    command : str
        The command line that produced it.
    source : str
        The dataset it was computed on (path, and what its manifest says).

    Returns
    -------
    str
    """
    cfg = dmap.config
    fa = f"{100 * cfg.false_alarm:g} %"
    lines = [
        "# Detectability map",
        "",
        f"Command: `{command}`",
        "",
        f"Dataset: {source}",
        "",
        f"Noise: {cfg.draws} draw(s) per run and SNR band, SNR uniform in the band, "
        f"added to the noise-free re-simulated run as the sensor adds it; seed "
        f"{cfg.seed}. Thresholds at a nominal {fa} false-alarm rate (order "
        f"statistic of the largest standardised channel score, "
        f"diagnose.thresholds). Rates in %, runs per cell in parentheses; the "
        f"last row of each table is the realised false-alarm rate on held-out "
        f"healthy runs.",
        "",
        "## Twin component powers (median over spalled runs) [dB]",
        "",
    ]
    for col, what in POWER_COLUMNS.items():
        lines += [
            f"**{col}**: {what}.",
            "",
            _md(power_table(dmap, col), "size \\ rpm", 1),
            "",
        ]
    for regime in regimes_of(dmap):
        lines += [f"## {regime}: true-positive rate at {fa} false alarms", ""]
        for b, band in enumerate(cfg.snr_bands):
            lines += [
                f"SNR {_band_name(band)}",
                "",
                _md(_with_runs(dmap, regime, b), "size \\ rpm"),
                "",
            ]
    lines += ["## Smallest size bin detected at >= 90 % (every larger bin too)", ""]
    for regime in regimes_of(dmap):
        table = pd.DataFrame(
            {
                _band_name(band): smallest_detected(dmap, regime, b)
                for b, band in enumerate(cfg.snr_bands)
            }
        ).T
        lines += [f"{regime}", "", _md(table, "SNR \\ rpm"), ""]
    if dmap.notes:
        lines += ["## Notes", "", *(f"* {n}" for n in dmap.notes), ""]
    return "\n".join(lines)


def _json_ready(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def as_json(dmap: DetectabilityMap, *, command: str, source: str) -> dict[str, Any]:
    """Return the map as a JSON-ready dict (config, bins, rates, powers, notes)."""
    cfg = dataclasses.asdict(dmap.config)
    return {
        "command": command,
        "source": source,
        "config": cfg,
        "sizes": list(dmap.sizes.names),
        "speeds": list(dmap.speeds.names),
        "snr_bands": [list(b) for b in dmap.config.snr_bands],
        "rates": [
            {k: _json_ready(v) for k, v in row.items()}
            for row in dmap.rates.to_dict(orient="records")
        ],
        "powers": [
            {k: _json_ready(v) for k, v in row.items()}
            for row in dmap.powers.to_dict(orient="records")
        ],
        "notes": list(dmap.notes),
    }


def plot_map(dmap: DetectabilityMap, path: str | Path) -> None:
    """Heat maps of the true-positive rates: regimes × SNR bands, size × speed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    regimes = regimes_of(dmap)
    bands = dmap.config.snr_bands
    fig, axes = plt.subplots(
        len(regimes),
        len(bands),
        figsize=(3.2 * len(bands) + 1.5, 2.6 * len(regimes) + 0.8),
        squeeze=False,
        constrained_layout=True,
    )
    image = None
    for i, regime in enumerate(regimes):
        for b, band in enumerate(bands):
            ax = axes[i][b]
            t = rate_table(dmap, regime, b).drop(index=HEALTHY_ROW)
            image = ax.imshow(
                t.to_numpy(dtype=float),
                vmin=0,
                vmax=100,
                cmap="viridis",
                aspect="auto",
                origin="lower",
            )
            for (r, c), v in np.ndenumerate(t.to_numpy(dtype=float)):
                if not np.isnan(v):
                    ax.text(c, r, f"{v:.0f}", ha="center", va="center", fontsize=7,
                            color="white" if v < 60 else "black")  # fmt: skip
            ax.set_xticks(range(len(t.columns)), list(t.columns), fontsize=7)
            ax.set_yticks(
                range(len(t.index)), [n.split(" ")[0] for n in t.index], fontsize=7
            )
            fa = rate_table(dmap, regime, b).loc[HEALTHY_ROW].to_numpy(dtype=float)
            fa_txt = "n/a" if np.all(np.isnan(fa)) else f"{np.nanmean(fa):.1f} %"
            ax.set_title(f"{regime}\n{_band_name(band)}, FA {fa_txt}", fontsize=8)
            if i == len(regimes) - 1:
                ax.set_xlabel("pinion speed [rpm]", fontsize=8)
            if b == 0:
                ax.set_ylabel("spall size", fontsize=8)
    if image is not None:
        fig.colorbar(
            image,
            ax=axes,
            shrink=0.8,
            label=f"TPR [%] at {100 * dmap.config.false_alarm:g} % FA",
        )
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_report(
    dmap: DetectabilityMap,
    out: str | Path,
    *,
    command: str,
    source: str,
    plot: bool = True,
) -> dict[str, Path]:
    """Write ``detectability.md``, ``.json`` and (with ``plot``) ``.png`` into ``out``.

    Each file is written to a temporary name and renamed when complete, so
    an interrupted run leaves no half-written report.

    Returns
    -------
    dict of str to Path
        The files written, by kind.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "markdown": out / "detectability.md",
        "json": out / "detectability.json",
    }
    texts = {
        "markdown": markdown(dmap, command=command, source=source),
        "json": json.dumps(as_json(dmap, command=command, source=source), indent=1),
    }
    for kind, path in paths.items():
        tmp = path.with_suffix(path.suffix + ".partial")
        tmp.write_text(texts[kind], encoding="utf-8")
        tmp.replace(path)
    if plot:
        png = out / "detectability.png"
        tmp = out / "detectability.partial.png"
        plot_map(dmap, tmp)
        tmp.replace(png)
        paths["plot"] = png
    return paths
