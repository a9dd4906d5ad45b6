"""``gearspall analyze``: gear diagnostics of one recorded (or simulated) CSV.

Reads the recording (:func:`diagnose.read_recording`), runs
:func:`diagnose.report.analyze_recording` on one channel and prints the
summary; optionally writes the JSON report and the four-panel plot.

The verdict's threshold comes from ``--baseline`` (healthy recordings of the
same machine: mean + n·std of the physics-derived score of their segments) or
``--threshold`` (dB); with neither, the score is printed uncalibrated and
``spall_detected`` is null (see :mod:`diagnose.report`).
"""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

from diagnose.io import RecordingWarning, read_recording
from diagnose.report import analyze_recording, format_summary, plot_analysis

__all__ = ["HELP", "add_arguments", "run"]

HELP = "gear diagnostics of a recorded CSV: mesh, sidebands, indicators, verdict"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall analyze``."""
    parser.add_argument("recording", type=Path, metavar="REC.csv",
                        help="recording CSV (.gz allowed)")
    parser.add_argument(
        "--teeth", nargs=2, type=int, required=True, metavar=("Z_PINION", "Z_GEAR"),
        help="tooth counts of the pinion (the shaft of --rpm / the tach) and the gear",
    )
    speed = parser.add_mutually_exclusive_group()
    speed.add_argument(
        "--rpm", type=float,
        help="nominal pinion speed [rev/min], refined on the mesh line (default: "
        "the file's speed_rpm metadata)",
    )
    speed.add_argument(
        "--tach-channel", metavar="NAME",
        help="column holding the pinion tach (once-per-revolution pulses, or rpm "
        "if named like rpm/speed)",
    )
    parser.add_argument(
        "--fs", type=float, metavar="HZ",
        help="sampling rate [Hz] for files with neither a time column nor a "
        "sample-rate line (never guessed)",
    )
    parser.add_argument(
        "--channel", metavar="NAME",
        help="channel to analyse (default: the first channel in m/s^2 or g, else "
        "the first data channel)",
    )
    parser.add_argument(
        "--baseline", type=Path, nargs="+", metavar="HEALTHY.csv",
        help="healthy recordings of the same machine and sensor; the verdict "
        "threshold is mean + N_STD std of their segments' physics scores",
    )
    parser.add_argument(
        "--threshold", type=float, metavar="DB",
        help="explicit threshold on the physics-derived score [dB] (ignored "
        "with --baseline)",
    )
    parser.add_argument("--n-std", type=float, default=3.0,
                        help="healthy standard deviations above the mean for "
                        "--baseline [-] (default 3)")
    parser.add_argument("--json", type=Path, metavar="OUT.json",
                        help="write the full report as JSON")
    parser.add_argument("--plot", type=Path, metavar="REPORT.png",
                        help="write the four-panel report figure")


def _one_line_warning(message, category, filename, lineno, line=None):
    """``warnings.formatwarning`` for the CLI: one line, no source excerpt."""
    return f"warning: {message}\n"


def _check_output_dir(path: Path | None, flag: str) -> None:
    if path is not None and not path.parent.is_dir():
        raise OSError(f"{flag} {path}: no such directory {path.parent}")


def run(args: argparse.Namespace) -> int:
    """Run the analysis; user errors raise ValueError/OSError (one line, exit 2)."""
    if not args.recording.exists():
        raise OSError(f"no such file: {args.recording}")
    # fail before a long analysis, not after it
    _check_output_dir(args.json, "--json")
    _check_output_dir(args.plot, "--plot")
    previous = warnings.formatwarning
    warnings.formatwarning = _one_line_warning
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default", RecordingWarning)
            return _run(args)
    finally:
        warnings.formatwarning = previous


def _run(args: argparse.Namespace) -> int:
    rec = read_recording(args.recording, fs=args.fs, tach=args.tach_channel)
    baseline = None
    if args.baseline:
        baseline = [read_recording(p, fs=args.fs) for p in args.baseline]
    # the reader strips units from names ("tach (V)" -> "tach"): use its name.
    # A tach it recognised by name is used when no speed is given at all.
    auto_tach = args.rpm is None and args.tach_channel is None and rec.tach is not None
    use_tach = args.tach_channel is not None or auto_tach
    result = analyze_recording(
        rec,
        teeth=(args.teeth[0], args.teeth[1]),
        rpm=args.rpm,
        tach_channel=rec.tach_name if use_tach else None,
        channel=args.channel,
        baseline=baseline,
        threshold_db=args.threshold,
        n_std=args.n_std,
    )
    if auto_tach:
        result["rpm_source"] += (
            " - tach column recognised by name (no --rpm or --tach-channel given)"
        )
    print(format_summary(result))
    if args.json is not None:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(result, fh, indent=2, allow_nan=False)
            fh.write("\n")
    if args.plot is not None:
        import matplotlib.pyplot as plt

        fig = plot_analysis(rec, result, args.plot)
        plt.close(fig)
    return 0
