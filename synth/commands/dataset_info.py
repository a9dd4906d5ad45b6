"""``gearspall dataset-info``: counts, parameter ranges and class balance."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
import pandas as pd

from synth.dataset import PARAMETERS, Dataset, open_dataset

__all__ = ["HELP", "add_arguments", "coverage_plot", "run", "summary"]

HELP = "summarise a dataset: counts, parameter ranges, class balance, coverage plot"

_PLOT_FIELDS = (
    "speed_rpm",
    "load_torque",
    "spall_width",
    "spall_length",
    "spall_depth",
    "snr_db",
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall dataset-info``."""
    parser.add_argument(
        "dir", metavar="DIR", help="dataset directory (path or fsspec URL)"
    )
    parser.add_argument(
        "--plot",
        metavar="coverage.png",
        help="save a scatter matrix of the drawn speed [rpm], load [N m], spall size "
        "[mm] and SNR [dB], coloured by severity class",
    )


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def summary(ds: Dataset) -> str:
    """Human-readable summary of a dataset (counts, ranges, class balance).

    Parameters
    ----------
    ds : Dataset
        An open dataset.

    Returns
    -------
    str
        Several lines; parameter ranges in the plan file's units.
    """
    m, lab = ds.manifest, ds.labels
    c = m["counts"]
    status = lab["status"].value_counts()
    lines = [
        f"{ds.url}: {m['status']} (format {m['format_version']}, gearspall "
        f"{m['gearspall_version']}, seed {m['seed']}, simulator {m['simulator']})",
        f"runs: {len(lab)} = {int(status.get('ok', 0))} ok + "
        f"{int(status.get('failed', 0))} failed + {int(status.get('pending', 0))} "
        f"pending; {c.get('healthy', int((~lab['spalled']).sum()))} healthy, "
        f"{c.get('spalled', int(lab['spalled'].sum()))} spalled",
        f"signals: {len(ds)} x {len(ds.channels)} x {ds.n_samples} float32 at "
        f"{ds.fs:g} Hz ({ds.n_samples / ds.fs:g} s), blocks of {m['block_size']} runs",
        "channels: "
        + ", ".join(f"{n} [{u}]" for n, u in zip(ds.channels, ds.units, strict=True)),
    ]
    order = ["healthy", *m["plan"].get("severity", {}).get("names", [])]
    counts = lab["severity_name"].value_counts()
    names = [n for n in order if n in counts] + [
        n for n in counts.index if n not in order
    ]
    lines.append("class balance: " + ", ".join(f"{n} {int(counts[n])}" for n in names))
    lines.append("parameters (plan units; spall over spalled runs):")
    width = max(len(p.key) for p in PARAMETERS.values())
    for name, p in PARAMETERS.items():
        if name not in lab:
            continue
        col = lab.loc[lab["spalled"], name] if name.startswith("spall_") else lab[name]
        if col.empty:
            continue
        if p.choices is not None:
            vc = col.value_counts()
            text = ", ".join(f"{k} {int(v)}" for k, v in vc.items())
        else:
            vals = col.to_numpy(np.float64) / p.scale
            if np.all(np.isnan(vals)):
                continue  # not drawn in this plan (e.g. spall.x_position)
            lo, hi = np.nanmin(vals), np.nanmax(vals)
            text = _fmt(lo) if lo == hi else f"{_fmt(lo)} .. {_fmt(hi)}"
        lines.append(f"  {p.key:<{width}}  {text}")
    for col, what in (
        ("speed_cell", "speed cells"),
        ("load_cell", "load cells"),
        ("spall_level", "spall levels"),
        ("spall_between", "sizes between levels k, k+1"),
        ("progression", "progressions"),
    ):
        if col not in lab:
            continue
        on = lab[lab[col] >= 0]
        if not on.empty:
            vc = on[col].value_counts().sort_index()
            lines.append(
                f"{what}: " + ", ".join(f"#{k}: {int(v)}" for k, v in vc.items())
            )
    if "machine_kind" in lab:
        kinds = lab.groupby("machine_kind")["machine_id"].nunique()
        lines.append(
            "machines: "
            + ", ".join(
                f"{int(kinds[k])} {k} ({int((lab['machine_kind'] == k).sum())} runs)"
                for k in kinds.index
            )
        )
    failed = lab[lab["status"] == "failed"]
    for rid, reason in zip(
        failed["run_id"][:10], failed["failure_reason"][:10], strict=True
    ):
        lines.append(f"failed run {rid}: {reason}")
    if len(failed) > 10:
        lines.append(f"... {len(failed) - 10} more failed runs")
    return "\n".join(lines)


def coverage_plot(labels: pd.DataFrame, path: str) -> None:
    """Save a scatter matrix of the drawn parameters, coloured by severity.

    Parameters
    ----------
    labels : pandas.DataFrame
        ``Dataset.labels``.
    path : str
        Output image (PNG, SVG, ...).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols: list[tuple[str, Any]] = []
    for name in _PLOT_FIELDS:
        p = PARAMETERS[name]
        v = labels[name].to_numpy(np.float64) / p.scale
        if np.nanmax(v) > np.nanmin(v):
            cols.append((p.key.split(".")[1], v))
    if not cols:
        raise ValueError("no drawn parameter varies in this dataset: nothing to plot")
    sev = labels["severity"].to_numpy()
    k = len(cols)
    fig, axes = plt.subplots(k, k, figsize=(2.1 * k + 1, 2.1 * k), squeeze=False)
    for i, (yname, y) in enumerate(cols):
        for j, (xname, x) in enumerate(cols):
            ax = axes[i, j]
            if i == j:
                ax.hist(x[np.isfinite(x)], bins=20, color="0.5")
            else:
                sc = ax.scatter(
                    x, y, c=sev, s=6, cmap="viridis", vmin=0, vmax=max(1, sev.max())
                )
            if i == k - 1:
                ax.set_xlabel(xname)
            if j == 0:
                ax.set_ylabel(yname)
    if k > 1:
        fig.colorbar(sc, ax=axes, label="severity class (0 = healthy)", shrink=0.6)
    fig.suptitle(f"parameter coverage, {len(labels)} runs")
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    """Print the summary; save the coverage plot if asked."""
    ds = open_dataset(args.dir)
    print(summary(ds))
    if args.plot:
        coverage_plot(ds.labels, args.plot)
        print(f"coverage plot: {args.plot}")
    return 0
