"""Leave-one-load-out on the SpectraQuest recordings with healthy-only calibration.

    python benchmarks/spectraquest_lolo.py [--data DIR] [--channels a1 a2 a3 a4]
        [--loads 0 50 90] [--alpha 0.01] [--segment S] [--statistic line-db|phase-locked]
        [--write FILE]
    python benchmarks/spectraquest_lolo.py --segments 0.95 1.0 1.0125 1.05 1.1 1.2

For each held-out load L and channel: the baseline is the healthy recordings of
the *other* loads (whole files, one record each, random-effects model); the
healthy and the broken-tooth recordings of load L are tested against it with
the band scan of :mod:`diagnose.recording_verdict` (pinion shaft, 32/80
teeth, 1785 rpm nominal refined on the mesh line, fs 12.8 kHz as inferred in
tests/test_spectraquest.py). Prints one Markdown table row per (channel, load):
the band each verdict used, its normal score u against the threshold, the
baseline's size and the verdict. Nothing here is tuned to the outcome: the
settings are the defaults of ``gearspall analyze --baseline``.

With ``--segments`` the whole protocol is repeated at each segment length and
one row per length is printed instead (the broken records' u per load, the
largest healthy u, the verdicts correct): how much the verdict depends on a
choice that has nothing to do with the fault (docs/recording_verdict.md).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

from diagnose.io import read_recording
from diagnose.recording_verdict import (
    band_verdict,
    baseline_from_recordings,
    channel_of,
    refined_pinion_hz,
)

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "spectraquest"
FS = 12_800.0  # inferred, not documented by the source
TEETH = (32, 80)  # inferred from the spectrum
RPM = 1785.0  # nominal pinion speed


def lolo(
    data: Path,
    channels,
    loads,
    alpha: float,
    segment_s: float | None,
    statistic: str = "line-db",
):
    """Rows (channel, load, healthy verdict, broken verdict, baseline)."""
    recs = {
        (c, load): read_recording(data / f"{c}30hz{load}.csv.gz", fs=FS)
        for c in "hb"
        for load in loads
    }
    rows = []
    for ch in channels:
        idx = recs["h", loads[0]].channels.index(ch)
        for held in loads:
            others = [recs["h", o] for o in loads if o != held]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                base = baseline_from_recordings(
                    others, teeth=TEETH, rpm=RPM, channel=ch, channel_index=idx,
                    segment_s=segment_s, statistic=statistic,
                )  # fmt: skip
                out = []
                for cond in "hb":
                    x = channel_of(recs[cond, held], ch, idx)
                    fp = refined_pinion_hz(x, FS, TEETH[0], RPM)
                    out.append(
                        band_verdict(x, FS, pinion_hz=fp, baseline=base, alpha=alpha)
                    )
            rows.append((ch, held, out[0], out[1], base))
    return rows


def table(rows) -> str:
    head = (
        "| channel | held-out load | baseline (segments / records) | healthy: band, u (threshold) "
        "| broken: band, u (threshold) | verdict healthy / broken |\n"
        "|---|---|---|---|---|---|\n"
    )
    lines = []
    for ch, load, h, b, base in rows:
        ph, pb = h["shafts"]["pinion"], b["shafts"]["pinion"]

        def cell(v):
            return f"{v['band']}, {v['u']:.2f} ({v['threshold_u']:.2f})"

        word = {True: "FAULT", False: "ok"}
        lines.append(
            f"| {ch} | {load} % | {base.n_segments} / {base.n_records} | {cell(ph)} | "
            f"{cell(pb)} | {word[ph['fault']]} / {word[pb['fault']]} |"
        )
    return head + "\n".join(lines) + "\n"


def sweep_table(
    data: Path, channels, loads, alpha: float, segments, statistic: str = "line-db"
) -> str:
    """One row per segment length: broken u per load, largest healthy u, correct."""
    head = (
        "| channel | segment [s] | "
        + " | ".join(f"{load} % broken u" for load in loads)
        + " | largest healthy u | thresholds | verdicts correct |\n"
        + "|---" * (len(loads) + 5)
        + "|\n"
    )
    lines = []
    for seg in segments:
        rows = lolo(data, channels, loads, alpha, seg, statistic)
        for ch in channels:
            mine = [r for r in rows if r[0] == ch]
            ph = [r[2]["shafts"]["pinion"] for r in mine]
            pb = [r[3]["shafts"]["pinion"] for r in mine]
            worst = max(range(len(ph)), key=lambda i: ph[i]["u"])
            thr = [v["threshold_u"] for v in ph + pb]
            correct = sum(not v["fault"] for v in ph) + sum(v["fault"] for v in pb)
            lines.append(
                f"| {ch} | {mine[0][4].segment_s:.5g} | "
                + " | ".join(f"{v['u']:.2f}" for v in pb)
                + f" | {ph[worst]['u']:.2f} ({mine[worst][1]} %) | "
                f"{min(thr):.2f}-{max(thr):.2f} | {correct}/{2 * len(mine)} |"
            )
    return head + "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", type=Path, default=DATA)
    p.add_argument("--channels", nargs="+", default=["a1"])
    p.add_argument("--loads", nargs="+", type=int, default=[0, 50, 90])
    p.add_argument("--alpha", type=float, default=0.01)
    p.add_argument("--segment", type=float, default=None, help="segment length [s]")
    p.add_argument(
        "--segments", type=float, nargs="+", help="sweep these segment lengths [s]"
    )
    p.add_argument(
        "--statistic",
        choices=("line-db", "phase-locked"),
        default="line-db",
        help="band-scan segment statistic (docs/recording_verdict.md)",
    )
    p.add_argument("--write", type=Path, help="also write the table to this file")
    a = p.parse_args(argv)
    if not a.data.is_dir():
        print(f"no SpectraQuest data at {a.data}: give --data DIR", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    if a.segments:
        text = sweep_table(
            a.data, a.channels, a.loads, a.alpha, a.segments, a.statistic
        )
        text += f"\nalpha {a.alpha:g} per record; {time.perf_counter() - t0:.0f} s\n"
        print(text)
        if a.write:
            a.write.write_text(text)
        return 0
    rows = lolo(a.data, a.channels, a.loads, a.alpha, a.segment, a.statistic)
    text = table(rows)
    correct = sum(
        (not h["shafts"]["pinion"]["fault"]) + b["shafts"]["pinion"]["fault"]
        for _, _, h, b, _ in rows
    )
    text += (
        f"\n{correct} of {2 * len(rows)} verdicts correct (pinion shaft, alpha "
        f"{a.alpha:g} per record); statistic {a.statistic}; segment "
        f"{rows[0][4].segment_s:.4g} s; "
        f"{time.perf_counter() - t0:.0f} s\n"
    )
    print(text)
    if a.write:
        a.write.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
