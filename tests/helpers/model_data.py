"""Tiny datasets and fast settings for the model tests (ToySimulator, seconds to make).

The toy signals are not a gear model (tests/helpers/toy.py): they carry a burst
per revolution whose size grows with the removed volume, so that a model can
learn something, and the real sensor chain with a tach.
"""

from __future__ import annotations

from pathlib import Path

from toy import ToySimulator

from synth.dataset import Plan, SpallSize, generate_dataset

__all__ = ["FAST_CNN", "SMALL_WINDOW", "make_dataset", "model_plan", "write_run_csv"]

SMALL_WINDOW = {"length": 512, "samples_per_rev": 128, "stride": 256}
"""CNN windows for 0.6 s toy runs (a quarter of the defaults)."""

FAST_CNN = {"windows_per_run": 4, "patience": 2, "batch_size": 32, "threads": 1}
"""CNN settings that keep a test epoch under a second."""


def model_plan(**kw: object) -> Plan:
    """A 48-run plan on a 4 x 2 speed-load grid with three spall levels."""
    base: dict[str, object] = dict(
        n_runs=48,
        block_size=8,
        duration=0.6,
        fs=5000.0,
        healthy_fraction=0.25,
        speed_cells=(600.0, 1200.0, 1800.0, 2400.0),
        load_cells=(100.0, 300.0),
        spall_levels=(
            SpallSize(width=1e-3, length=4e-3, depth=0.2e-3),
            SpallSize(width=2e-3, length=8e-3, depth=0.5e-3),
            SpallSize(width=4e-3, length=16e-3, depth=2e-3),
        ),
    )
    base.update(kw)
    return Plan(**base)  # type: ignore[arg-type]


def make_dataset(path: Path, plan: Plan | None = None, seed: int = 1) -> Path:
    """Generate a toy dataset at ``path`` and return the path."""
    generate_dataset(
        path, plan or model_plan(), seed=seed, workers=1, simulator=ToySimulator()
    )
    return path


def write_run_csv(dataset: object, run_id: int, path: Path) -> Path:
    """Write one dataset run as a CSV recording (time, channels, tach) for analyze."""
    import numpy as np

    names = list(dataset.channels)  # type: ignore[attr-defined]
    units = list(dataset.units)  # type: ignore[attr-defined]
    fs = float(dataset.fs)  # type: ignore[attr-defined]
    x = dataset.load([run_id], names)[0]  # type: ignore[attr-defined]
    t = np.arange(x.shape[1]) / fs
    header = ["time [s]", *(f"{n} [{u}]" for n, u in zip(names, units, strict=True))]
    with open(path, "w") as fh:
        fh.write(f"# sample_rate_hz: {fs:g}\n" + ",".join(header) + "\n")
        np.savetxt(fh, np.column_stack([t, x.T]), delimiter=",", fmt="%.9g")
    return path
