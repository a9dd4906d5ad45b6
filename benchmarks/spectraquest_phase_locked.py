"""Phase-locked envelope lines of the SpectraQuest recordings, healthy against broken.

    python benchmarks/spectraquest_phase_locked.py [--data DIR] [--channel a1]
        [--loads 0 50 90] [--band 2000 6000] [--segment S] [--plot PNG]

For every load, the healthy and the broken-tooth recording of one channel: the
phase-locked amplitude (:mod:`diagnose.phase_locked`, floor units, mean of the
segments ± its standard error) of each shaft's comb in one demodulation band (default 2-6 kHz, the band in which issue 11's plain
envelope analysis separated the two at all ten loads). Segments of the default
length of ``gearspall analyze --baseline``; 32/80 teeth, 1785 rpm nominal
refined on each record's mesh line, fs 12.8 kHz (tests/test_spectraquest.py).

Then, per line: the spread of the healthy amplitudes *between* loads against
their standard errors *within* a record (the ratio says how much a test that
treats the loads as replicates of one machine state underestimates the healthy
spread), and the broken record's rise over the healthy one of the same load in
standard errors. Prints Markdown (docs/recording_verdict.md, "Phase-locked
lines"). About 15 s.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from spectraquest_lolo import lolo

from diagnose.band_scores import default_segment_s
from diagnose.demod_bands import Band
from diagnose.io import read_recording
from diagnose.phase_locked import phase_locked_lines
from diagnose.recording_verdict import channel_of, refined_pinion_hz

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "spectraquest"
FS = 12_800.0  # inferred, not documented by the source
TEETH = (32, 80)  # inferred from the spectrum
RPM = 1785.0  # nominal pinion speed


def measure(data: Path, channel: str, loads, band: Band, segment_s: float | None):
    """{(condition, load): (phase-locked lines, refined pinion rate [Hz])}."""
    out = {}
    for load in loads:
        for cond in "hb":
            rec = read_recording(data / f"{cond}30hz{load}.csv.gz", fs=FS)
            x = channel_of(rec, channel, rec.channels.index(channel))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                fp = refined_pinion_hz(x, FS, TEETH[0], RPM)
            seg = segment_s or default_segment_s(RPM / 60.0, *TEETH, fs=FS)
            pl = phase_locked_lines(
                x, FS, pinion_hz=fp, z_pinion=TEETH[0], z_gear=TEETH[1],
                bands=[band], segment_s=seg,
            )  # fmt: skip
            out[cond, load] = (pl, fp)
    return out


def line_rows(res, loads) -> str:
    """One row per record: each comb line's phase-locked amplitude ± s.e."""
    pl0 = res["h", loads[0]][0]
    cols = [(s, k) for s, hs in pl0.harmonics.items() for k in hs]
    head = (
        "| record | pinion rate [Hz] | segments | "
        + " | ".join(f"{s} ×{k}" for s, k in cols)
        + " |\n"
        + "|---" * (3 + len(cols))
        + "|\n"
    )
    lines = []
    for load in loads:
        for cond, name in (("h", "healthy"), ("b", "broken")):
            pl, fp = res[cond, load]
            cells = []
            for shaft, hs in pl.harmonics.items():
                mean, se = pl.mean(shaft)[0], pl.stderr(shaft)[0]
                cells += [f"{mean[i]:.2f} ± {se[i]:.2f}" for i in range(len(hs))]
            lines.append(
                f"| {name} {load} % | {fp:.4f} | {pl.n_segments} | "
                + " | ".join(cells)
                + " |"
            )
    return head + "\n".join(lines) + "\n"


def spread_rows(res, loads) -> str:
    """Per line: healthy spread between loads / within-record s.e.; broken rise."""
    pl0 = res["h", loads[0]][0]
    head = (
        "| line | healthy amplitude per load | between-load s.d. / within s.e. | "
        + " | ".join(f"broken − healthy at {load} % [s.e.]" for load in loads)
        + " |\n"
        + "|---" * (3 + len(loads))
        + "|\n"
    )
    lines = []
    for shaft, hs in pl0.harmonics.items():
        for i, k in enumerate(hs):
            hm = np.array([res["h", L][0].mean(shaft)[0, i] for L in loads])
            hse = np.array([res["h", L][0].stderr(shaft)[0, i] for L in loads])
            bm = np.array([res["b", L][0].mean(shaft)[0, i] for L in loads])
            bse = np.array([res["b", L][0].stderr(shaft)[0, i] for L in loads])
            ratio = hm.std(ddof=1) / np.sqrt(np.mean(hse**2))
            rise = (bm - hm) / np.sqrt(hse**2 + bse**2)
            lines.append(
                f"| {shaft} ×{k} | "
                + ", ".join(f"{v:.2f}" for v in hm)
                + f" | {ratio:.1f} | "
                + " | ".join(f"{v:+.1f}" for v in rise)
                + " |"
            )
    return head + "\n".join(lines) + "\n"


def band_scan_rows(data: Path, channel: str, loads, alpha: float, segments) -> str:
    """Leave-one-load-out band scan (spectraquest_lolo) with statistic phase-locked."""
    head = (
        "| segment [s] | "
        + " | ".join(f"{load} %: healthy / broken u, pinion; gear" for load in loads)
        + " | thresholds | pinion verdicts correct | gear false alarms |\n"
        + "|---" * (len(loads) + 4)
        + "|\n"
    )
    lines = []
    for seg_s in segments:
        rows = lolo(data, [channel], loads, alpha, seg_s or None, "phase-locked")
        cells, thr, correct, gear_fa = [], [], 0, 0
        for _, _, h, b, _ in rows:
            p = {c: v["shafts"]["pinion"] for c, v in (("h", h), ("b", b))}
            g = {c: v["shafts"]["gear"] for c, v in (("h", h), ("b", b))}
            correct += (not p["h"]["fault"]) + p["b"]["fault"]
            gear_fa += g["h"]["fault"]
            thr += [p[c]["threshold_u"] for c in "hb"]
            cells.append(
                f"{p['h']['u']:.2f} / {p['b']['u']:.2f}; "
                f"{g['h']['u']:.2f} / {g['b']['u']:.2f}"
            )
        lines.append(
            f"| {rows[0][4].segment_s:.5g} | "
            + " | ".join(cells)
            + f" | {min(thr):.2f}-{max(thr):.2f} | {correct}/{2 * len(loads)} | "
            f"{gear_fa}/{len(loads)} |"
        )
    return head + "\n".join(lines) + "\n"


def plot(res, loads, path: Path, channel: str, band: Band) -> None:
    """Grouped bars: each comb line's phase-locked amplitude, healthy and broken."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pl0 = res["h", loads[0]][0]
    cols = [(s, i, k) for s, hs in pl0.harmonics.items() for i, k in enumerate(hs)]
    fig, axes = plt.subplots(1, len(cols), figsize=(2.2 * len(cols), 3.4), sharey=False)
    x = np.arange(len(loads))
    for ax, (shaft, i, k) in zip(axes, cols, strict=True):
        for off, cond, name, colour in ((-0.18, "h", "healthy", "tab:blue"),
                                        (0.18, "b", "broken tooth", "tab:red")):  # fmt: skip
            m = [res[cond, L][0].mean(shaft)[0, i] for L in loads]
            e = [res[cond, L][0].stderr(shaft)[0, i] for L in loads]
            ax.bar(x + off, m, 0.36, yerr=e, capsize=3, color=colour, label=name)
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_xticks(x, [f"{L} %" for L in loads])
        ax.set_title(f"{shaft} ×{k}")
        ax.set_xlabel("load")
    axes[0].set_ylabel("phase-locked amplitude [floor units]")
    axes[0].legend(fontsize=8)
    fig.suptitle(
        f"SpectraQuest channel {channel}, envelope band {band.label()}: mean ± s.e. "
        "of the segments"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", type=Path, default=DATA)
    p.add_argument("--channel", default="a1")
    p.add_argument("--loads", nargs="+", type=int, default=[0, 50, 90])
    p.add_argument("--band", nargs=2, type=float, default=[2000.0, 6000.0])
    p.add_argument("--segment", type=float, default=None, help="segment length [s]")
    p.add_argument("--alpha", type=float, default=0.01)
    p.add_argument("--plot", type=Path, help="save the bar chart of the lines here")
    p.add_argument(
        "--scan-segments",
        type=float,
        nargs="*",
        default=[0.0, 0.95, 0.97, 1.0, 1.05, 1.1, 1.2, 1.5, 2.0],
        help="segment lengths of the band-scan table [s] (0: the default length)",
    )
    a = p.parse_args(argv)
    if not a.data.is_dir():
        print(f"no SpectraQuest data at {a.data}: give --data DIR", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    band = Band(*a.band)
    res = measure(a.data, a.channel, a.loads, band, a.segment)
    seg = res["h", a.loads[0]][0].segment_s
    print(
        f"Channel {a.channel}, band {band.label()}, segments of {seg:.4g} s: "
        "phase-locked amplitude [floor units], mean ± standard error\n"
    )
    print(line_rows(res, a.loads))
    print(spread_rows(res, a.loads))
    if a.plot:
        plot(res, a.loads, a.plot, a.channel, band)
        print(f"figure: {a.plot}\n")
    if a.scan_segments:
        print(
            "Leave one load out, the band scan of `gearspall analyze --baseline` on "
            "each shaft's first phase-locked line (pinion ×1, gear ×1) instead of "
            f"the dB comb, alpha {a.alpha:g}:\n"
        )
        print(band_scan_rows(a.data, a.channel, a.loads, a.alpha, a.scan_segments))
    print(f"{time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
