"""``gearspall baseline build``: score healthy recordings once, save them for reuse.

``gearspall baseline build H1.csv H2.mat ... --teeth 32 80 --rpm 1785 --out
base.json`` scores each healthy recording (segment by segment, in every
candidate demodulation band, :mod:`diagnose.recording_verdict`) and writes the
scores, never the signals, to ``base.json``; ``gearspall analyze REC --baseline
base.json`` then tests a record against them without reading the healthy
files again. Prints how many segments and records the baseline holds.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from diagnose.commands.analyze import (
    add_segment_argument,
    add_statistic_argument,
    add_teeth_argument,
    teeth_of,
    user_warnings,
)

__all__ = ["HELP", "add_arguments", "run"]

HELP = "build a healthy baseline (band scores of healthy recordings) for analyze"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare ``gearspall baseline build``."""
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    build = sub.add_parser(
        "build", help="score healthy recordings into a baseline file"
    )
    build.add_argument(
        "recordings", type=Path, nargs="+", metavar="HEALTHY", help="healthy recordings"
    )
    add_teeth_argument(build)
    build.add_argument(
        "--rpm", type=float, required=True, help="nominal pinion speed [rev/min]"
    )
    build.add_argument(
        "--fs",
        type=float,
        metavar="HZ",
        help="sampling rate [Hz] for files stating none",
    )
    build.add_argument(
        "--channel",
        metavar="NAME",
        help="channel (default: the first channel in m/s^2 or g, else the first)",
    )
    add_segment_argument(build)
    add_statistic_argument(build, "line-db")
    build.add_argument(
        "--out", type=Path, required=True, metavar="BASE.json", help="baseline file"
    )


def run(args: argparse.Namespace) -> int:
    """Build and save the baseline; user errors raise ValueError/OSError (exit 2)."""
    from diagnose.io import read_recording
    from diagnose.recording_verdict import baseline_from_recordings
    from diagnose.report import pick_channel

    if not args.out.parent.is_dir():
        raise OSError(f"--out {args.out}: no such directory {args.out.parent}")
    for p in args.recordings:
        if not p.exists():
            raise OSError(f"no such file: {p}")
    with user_warnings():
        recs = [read_recording(p, fs=args.fs) for p in args.recordings]
        name = pick_channel(recs[0], args.channel)
        base = baseline_from_recordings(
            recs,
            teeth=teeth_of(args),
            rpm=args.rpm,
            channel=name,
            channel_index=recs[0].channels.index(name),
            segment_s=args.segment,
            statistic=args.statistic,
        )
    base.save(args.out)
    print(
        f"baseline {args.out}: channel {name}, {base.n_segments} segments of "
        f"{base.segment_s:.4g} s from {base.n_records} record(s), "
        f"{len(base.bands)} candidate bands, statistic {base.statistic}, fs "
        f"{base.fs:g} Hz, pinion "
        f"{60 * base.pinion_hz:.6g} rpm"
    )
    return 0
