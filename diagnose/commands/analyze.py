"""``gearspall analyze``: gear diagnostics of one recorded (or simulated) CSV.

Parses the flags, runs :func:`diagnose.report.analyze_file` (read the
recording, analyse one channel, optionally write the JSON report and the
four-panel plot) and prints the summary
(:func:`diagnose.report_text.format_summary`).

The verdict comes from ``--baseline`` (healthy recordings of the same machine,
or a ``.json`` baseline of ``gearspall baseline build``: the band scan of
:mod:`diagnose.recording_verdict`, at false-alarm rate ``--alpha`` per shaft,
naming the demodulation band it used) or ``--threshold`` (dB, on the
physics-derived score); with neither, the score is printed uncalibrated and
``spall_detected`` is null (see :mod:`diagnose.verdict`).

The library is imported when the command runs, not when ``gearspall`` builds
its argument parser, so other subcommands do not pay for it.
"""

from __future__ import annotations

import argparse
import contextlib
import warnings
from collections.abc import Iterator
from pathlib import Path

from synth.commands._common import one_line_warning

__all__ = ["HELP", "add_arguments", "run"]

HELP = "gear diagnostics of a recorded CSV: mesh, sidebands, indicators, verdict"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall analyze``."""
    parser.add_argument(
        "recording", type=Path, metavar="REC.csv", help="recording CSV (.gz allowed)"
    )
    add_teeth_argument(parser)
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
        metavar="HEALTHY",
        help="healthy recordings of the same machine and sensor (any length), or "
        "one base.json of 'gearspall baseline build': band-scan verdict per shaft",
    )
    parser.add_argument(
        "--threshold",
        type=float,
        metavar="DB",
        help="explicit threshold on the physics-derived score [dB] (ignored "
        "with --baseline)",
    )
    parser.add_argument(
        "--alpha",
        type=float,
        default=0.01,
        help="false-alarm rate per record and shaft of the --baseline verdict [-] "
        "(default 0.01)",
    )
    add_segment_argument(parser)
    add_statistic_argument(parser, None)
    parser.add_argument(
        "--start",
        type=float,
        default=0.0,
        metavar="S",
        help="analyse the record from this time [s] (default 0)",
    )
    parser.add_argument(
        "--duration",
        type=float,
        metavar="S",
        help="analyse this many seconds from --start [s] (default: to the end)",
    )
    parser.add_argument(
        "--json", type=Path, metavar="OUT.json", help="write the full report as JSON"
    )
    parser.add_argument(
        "--model",
        type=Path,
        metavar="MODELDIR",
        help="a model from gearspall train: adds its spall probability, severity "
        "and size with its interval (JSON key 'model') beside the physics verdict",
    )
    parser.add_argument(
        "--plot",
        type=Path,
        metavar="REPORT.png",
        help="write the four-panel report figure",
    )


def add_teeth_argument(parser: argparse.ArgumentParser) -> None:
    """Declare ``--teeth Z_PINION [Z_GEAR]``."""
    parser.add_argument(
        "--teeth",
        nargs="+",
        type=int,
        required=True,
        metavar="Z",
        help="tooth counts: the pinion (the shaft of --rpm / the tach), then the "
        "gear if known (with the pinion's alone the gear lines are not marked)",
    )


def add_segment_argument(parser: argparse.ArgumentParser) -> None:
    """Declare ``--segment``."""
    parser.add_argument(
        "--segment",
        type=float,
        metavar="S",
        help="segment length of the band scan, common to record and baseline [s] "
        "(default: 30 revolutions of the faster shaft, longer when shaft "
        "harmonics lie close)",
    )


def add_statistic_argument(
    parser: argparse.ArgumentParser, default: str | None
) -> None:
    """Declare ``--statistic`` (the band scan's segment statistic)."""
    parser.add_argument(
        "--statistic",
        choices=("line-db", "phase-locked"),
        default=default,
        help="band-scan segment statistic: line-db, the comb's envelope lines in "
        "dB above their floor; phase-locked, each shaft's first envelope line "
        "as far as it keeps its phase over the record (wants a baseline over the "
        "operating range, docs/recording_verdict.md); default "
        + (default or "line-db, or a saved baseline's own"),
    )


def teeth_of(args: argparse.Namespace) -> tuple[int, int | None]:
    """Return the ``--teeth`` counts as ``(z_pinion, z_gear or None)``."""
    if len(args.teeth) > 2:
        raise ValueError(
            f"--teeth takes 1 or 2 counts (pinion, then gear), got {len(args.teeth)}"
        )
    return args.teeth[0], (args.teeth[1] if len(args.teeth) == 2 else None)


@contextlib.contextmanager
def user_warnings() -> Iterator[None]:
    """Show recording and baseline warnings once each, as one line ``warning: ...``."""
    from diagnose.band_baseline import BaselineWarning
    from diagnose.io import RecordingWarning

    previous = warnings.formatwarning
    warnings.formatwarning = one_line_warning
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default", RecordingWarning)
            warnings.simplefilter("default", BaselineWarning)
            yield
    finally:
        warnings.formatwarning = previous


def _check_output_dir(path: Path | None, flag: str) -> None:
    if path is not None and not path.parent.is_dir():
        raise OSError(f"{flag} {path}: no such directory {path.parent}")


def run(args: argparse.Namespace) -> int:
    """Run the analysis; user errors raise ValueError/OSError (one line, exit 2)."""
    from diagnose.report import analyze_file
    from diagnose.report_text import format_summary

    # fail before a long analysis, not after it
    if not 0.0 < args.alpha < 1.0:  # nan fails too
        raise ValueError(
            f"--alpha must be a false-alarm rate in (0, 1), got {args.alpha}"
        )
    _check_output_dir(args.json, "--json")
    _check_output_dir(args.plot, "--plot")
    model = None
    if args.model is not None:  # a bad model directory fails before the analysis
        from diagnose.models.predictor import load_model

        model = load_model(args.model)
    with user_warnings():
        result = analyze_file(
            args.recording,
            teeth=teeth_of(args),
            rpm=args.rpm,
            tach_channel=args.tach_channel,
            fs=args.fs,
            channel=args.channel,
            baseline=args.baseline or (),
            threshold_db=args.threshold,
            alpha=args.alpha,
            segment_s=args.segment,
            start_s=args.start,
            duration_s=args.duration,
            json_path=args.json,
            plot_path=args.plot,
            model=model,
            statistic=args.statistic,
        )
    print(format_summary(result))
    return 0
