"""``gearspall detectability``: the detectability map of a dataset.

Re-simulates every usable run of the dataset noise-free (and each spalled
run's healthy twin), adds sensor noise in each SNR band as the sensor model
does, and writes ``detectability.md`` (tables), ``detectability.json`` and
``detectability.png`` (heat maps) into ``--out``: twin component powers and
true-positive rates at a stated false-alarm rate by size × speed × SNR band,
in the fleet and the monitored regime (:mod:`diagnose.detectability`).

The library is imported when the command runs, not when ``gearspall`` builds
its argument parser.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from synth.commands._common import one_line_warning

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["HELP", "add_arguments", "command_line", "parse_bands", "run"]

HELP = "detectability map of a dataset: twin component powers and TPR at a stated FA"

_SIMULATOR = "synth.dataset.PhysicsSimulator"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall detectability``."""
    parser.add_argument(
        "--data", required=True, metavar="DIR", help="dataset directory (path or URL)"
    )
    parser.add_argument(
        "--out",
        required=True,
        type=Path,
        metavar="OUTDIR",
        help="directory for detectability.md, .json and .png (created if absent)",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of the noise draws (default 0)"
    )
    parser.add_argument(
        "--regimes",
        default="fleet,monitored",
        help="comma-separated subset of fleet,monitored (default both)",
    )
    parser.add_argument(
        "--draws",
        type=int,
        default=3,
        help="noise draws per run and SNR band (default 3)",
    )
    parser.add_argument(
        "--false-alarm",
        type=float,
        default=0.05,
        metavar="RATE",
        help="false-alarm rate every threshold is set for, in (0, 1) (default 0.05; "
        "needs >= 1/RATE - 1 healthy runs per threshold)",
    )
    parser.add_argument(
        "--snr-bands",
        default="20:40,10:20,0:10,-4:0",
        metavar="LO:HI,...",
        help="SNR bands [dB], noise drawn uniformly in each (default "
        "20:40,10:20,0:10,-4:0)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes (default: all cores); the result does not depend on it",
    )
    parser.add_argument(
        "--runs",
        type=int,
        default=None,
        metavar="N",
        help="use only the first N usable runs (a quick look; default all)",
    )
    parser.add_argument(
        "--no-plot", action="store_true", help="skip the heat map (detectability.png)"
    )


def parse_bands(text: str) -> tuple[tuple[float, float], ...]:
    """Parse ``"20:40,10:20"`` into ((20, 40), (10, 20)); one-line ValueError."""
    bands = []
    for part in text.split(","):
        try:
            lo, hi = (float(v) for v in part.split(":"))
        except ValueError:
            raise ValueError(
                f"--snr-bands: {part!r} is not LO:HI in dB (e.g. 20:40,0:10)"
            ) from None
        bands.append((lo, hi))
    return tuple(bands)


def _teeth(labels: pd.DataFrame) -> tuple[int, int]:
    """Tooth counts from the labels' mesh and shaft frequencies."""
    import numpy as np

    mesh = labels["mesh_frequency_hz"].to_numpy(dtype=float)
    zp = np.rint(mesh / labels["shaft_frequency_hz"].to_numpy(dtype=float))
    zg = np.rint(mesh / labels["gear_shaft_frequency_hz"].to_numpy(dtype=float))
    if np.ptp(zp) or np.ptp(zg):
        raise ValueError("the dataset mixes gear pairs; the map needs one")
    return int(zp[0]), int(zg[0])


def command_line(args: argparse.Namespace) -> str:
    """Return the canonical command line of ``args`` (every option spelled out)."""
    parts = [
        "gearspall", "detectability", "--data", str(args.data), "--out", str(args.out),
        "--seed", str(args.seed), "--regimes", args.regimes, "--draws", str(args.draws),
        "--false-alarm", f"{args.false_alarm:g}", "--snr-bands", args.snr_bands,
    ]  # fmt: skip
    if args.runs is not None:
        parts += ["--runs", str(args.runs)]
    return shlex.join(parts)


def run(args: argparse.Namespace) -> int:
    """Compute the map and write its report; exit status 0."""
    import os

    from tqdm.auto import tqdm

    from diagnose.detectability import MapConfig, detectability_map
    from diagnose.detectability_report import write_report
    from synth.dataset import open_dataset

    regimes = tuple(r.strip() for r in args.regimes.split(",") if r.strip())
    bands = parse_bands(args.snr_bands)
    ds = open_dataset(args.data)
    sim = ds.manifest.get("simulator")
    if sim != _SIMULATOR:
        raise ValueError(
            f"{args.data} was written by {sim!r}; the map re-simulates runs with the "
            f"physics simulator ({_SIMULATOR}) only"
        )
    labels = ds.labels[ds.labels["status"] == "ok"]
    if args.runs is not None:
        if args.runs < 2:
            raise ValueError(f"--runs must be >= 2, got {args.runs}")
        labels = labels.iloc[: args.runs]
    z_pinion, z_gear = _teeth(labels)
    n_acc = sum(1 for c in ds.channels if c != "tach")
    if ds.channels[n_acc:] != ("tach",):
        raise ValueError(
            f"the map needs the accelerometers, then the tach; got {ds.channels}"
        )
    config = MapConfig(
        z_pinion=z_pinion,
        z_gear=z_gear,
        snr_bands=bands,
        draws=args.draws,
        false_alarm=args.false_alarm,
        regimes=regimes,
        seed=args.seed,
        accelerometers=n_acc,
    )
    workers = args.workers or os.cpu_count() or 1
    command = command_line(args)
    with warnings.catch_warnings():
        warnings.formatwarning = one_line_warning  # type: ignore[assignment]
        bar = tqdm(total=len(labels), desc="detectability", unit="run", file=sys.stderr)
        last = [0]

        def progress(done: int) -> None:
            bar.update(done - last[0])
            last[0] = done

        try:
            dmap = detectability_map(labels, config, workers=workers, progress=progress)
        finally:
            bar.close()
    counts = ds.manifest.get("counts", {})
    source = (
        f"`{ds.url}` ({len(labels)} usable runs of {counts.get('runs', len(ds))}; "
        f"seed {ds.manifest.get('seed')}, {ds.manifest.get('duration_s')} s at "
        f"{ds.manifest.get('fs_hz')} Hz)"
    )
    paths = write_report(
        dmap, args.out, command=command, source=source, plot=not args.no_plot
    )
    for kind, path in paths.items():
        print(f"{kind}: {path}")
    for note in dmap.notes:
        print(f"note: {note}", file=sys.stderr)
    return 0
