"""``gearspall analyze``: gear diagnostics of one recorded (or simulated) CSV.

Parses the flags, runs :func:`diagnose.report.analyze_file` (read the
recording, analyse one channel, optionally write the JSON report and the
four-panel plot) and prints the summary
(:func:`diagnose.report_text.format_summary`).

The verdict's threshold comes from ``--baseline`` (healthy recordings of the
same machine: mean + n·std of the physics-derived score of their segments) or
``--threshold`` (dB); with neither, the score is printed uncalibrated and
``spall_detected`` is null (see :mod:`diagnose.verdict`).

The library is imported when the command runs, not when ``gearspall`` builds
its argument parser, so other subcommands do not pay for it.
"""

from __future__ import annotations

import argparse
import math
import warnings
from pathlib import Path

from synth.commands._common import one_line_warning

__all__ = ["HELP", "add_arguments", "run"]

HELP = "gear diagnostics of a recorded CSV: mesh, sidebands, indicators, verdict"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall analyze``."""
    parser.add_argument(
        "recording", type=Path, metavar="REC.csv", help="recording CSV (.gz allowed)"
    )
    parser.add_argument(
        "--teeth",
        nargs=2,
        type=int,
        required=True,
        metavar=("Z_PINION", "Z_GEAR"),
        help="tooth counts of the pinion (the shaft of --rpm / the tach) and the gear",
    )
    speed = parser.add_mutually_exclusive_group()
    speed.add_argument(
        "--rpm",
        type=float,
        help="nominal pinion speed [rev/min], refined on the mesh line (default: "
        "the file's speed_rpm metadata)",
    )
    speed.add_argument(
        "--tach-channel",
        metavar="NAME",
        help="column holding the pinion tach (once-per-revolution pulses, or rpm "
        "if named like rpm/speed)",
    )
    parser.add_argument(
        "--fs",
        type=float,
        metavar="HZ",
        help="sampling rate [Hz] for files with neither a time column nor a "
        "sample-rate line (never guessed)",
    )
    parser.add_argument(
        "--channel",
        metavar="NAME",
        help="channel to analyse (default: the first channel in m/s^2 or g, else "
        "the first data channel)",
    )
    parser.add_argument(
        "--baseline",
        type=Path,
        nargs="+",
        metavar="HEALTHY.csv",
        help="healthy recordings of the same machine and sensor; the verdict "
        "threshold is mean + N_STD std of their segments' physics scores",
    )
    parser.add_argument(
        "--threshold",
        type=float,
        metavar="DB",
        help="explicit threshold on the physics-derived score [dB] (ignored "
        "with --baseline)",
    )
    parser.add_argument(
        "--n-std",
        type=float,
        default=3.0,
        help="healthy standard deviations above the mean for "
        "--baseline [-] (default 3)",
    )
    parser.add_argument(
        "--json", type=Path, metavar="OUT.json", help="write the full report as JSON"
    )
    parser.add_argument(
        "--plot",
        type=Path,
        metavar="REPORT.png",
        help="write the four-panel report figure",
    )


def _check_output_dir(path: Path | None, flag: str) -> None:
    if path is not None and not path.parent.is_dir():
        raise OSError(f"{flag} {path}: no such directory {path.parent}")


def run(args: argparse.Namespace) -> int:
    """Run the analysis; user errors raise ValueError/OSError (one line, exit 2)."""
    from diagnose.io import RecordingWarning
    from diagnose.report import analyze_file
    from diagnose.report_text import format_summary

    # fail before a long analysis, not after it
    if not (math.isfinite(args.n_std) and args.n_std >= 0):
        raise ValueError(f"--n-std must be a finite number >= 0, got {args.n_std}")
    _check_output_dir(args.json, "--json")
    _check_output_dir(args.plot, "--plot")
    previous = warnings.formatwarning
    warnings.formatwarning = one_line_warning
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default", RecordingWarning)
            result = analyze_file(
                args.recording,
                teeth=(args.teeth[0], args.teeth[1]),
                rpm=args.rpm,
                tach_channel=args.tach_channel,
                fs=args.fs,
                channel=args.channel,
                baseline=args.baseline or (),
                threshold_db=args.threshold,
                n_std=args.n_std,
                json_path=args.json,
                plot_path=args.plot,
            )
    finally:
        warnings.formatwarning = previous
    print(format_summary(result))
    return 0
