"""Regenerate the report figures shown in docs/recording_verdict.md.

    python benchmarks/report_figures.py [--data DIR] [--out docs/figures]

1. SpectraQuest broken tooth, load 0 %, channel a1 (fs 12.8 kHz and 32/80 teeth
   inferred, 1785 rpm nominal), verdict against the healthy files of loads 50
   and 90 % (the leave-one-load-out protocol of benchmarks/spectraquest_lolo.py);
   skipped when the data are absent.
2. A simulated spalled run: GearPair.paper() with Spall.paper() at 600 rpm,
   2 s at 10 kHz, channel ay_p, no baseline (so no verdict: the header says so).

Writes small PNGs (dpi 60) named report_spectraquest_b0_a1.png and
report_simulated_spall.png.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from diagnose.io import Recording, read_recording
from diagnose.report import analyze_recording
from diagnose.report_plot import plot_analysis

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "spectraquest"
DPI = 60


def _save(rec, result, path: Path) -> None:
    fig = plot_analysis(rec, result)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    print(f"wrote {path} ({path.stat().st_size // 1024} KiB)")


def spectraquest(data: Path, out: Path) -> None:
    rec = read_recording(data / "b30hz0.csv.gz", fs=12_800.0)
    base = [
        read_recording(data / f"h30hz{load}.csv.gz", fs=12_800.0) for load in (50, 90)
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = analyze_recording(
            rec, teeth=(32, 80), rpm=1785.0, channel="a1", baseline=base
        )
    result["source"] = "SpectraQuest b30hz0.csv.gz"
    _save(rec, result, out / "report_spectraquest_b0_a1.png")


def simulated(out: Path) -> None:
    from synth import GearPair, Spall, simulate

    r = simulate(
        GearPair.paper(), Spall.paper(), speed_rpm=600, duration=2.0, fs=10_000
    )
    rec = Recording(
        data=np.stack([r.ay_p]), fs=10_000.0, channels=("ay_p",), units=("m/s^2",),
        source="simulated: GearPair.paper(), Spall.paper(), 600 rpm",
    )  # fmt: skip
    result = analyze_recording(rec, teeth=(27, 31), rpm=600.0)
    _save(rec, result, out / "report_simulated_spall.png")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", type=Path, default=DATA)
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "figures")
    a = p.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    if a.data.is_dir():
        spectraquest(a.data, a.out)
    else:
        print(f"SpectraQuest data not at {a.data}: its figure is skipped")
    simulated(a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
