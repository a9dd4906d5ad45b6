"""``gearspall bifurcation``: Poincaré bifurcation diagram over Ω or the backlash."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

import numpy as np

from synth.cli import UserError
from synth.commands._common import (
    add_point_arguments,
    check_point_arguments,
    check_point_budget,
    say_estimate,
)
from synth.nonlinear import plot_bifurcation, plot_waterfall, sweep
from synth.params import GearPair, parse_spall

__all__ = ["HELP", "add_arguments", "run"]

HELP = "bifurcation diagram (Poincaré x_p per mesh period) over Omega or the backlash"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall bifurcation``."""
    parser.add_argument(
        "--param",
        choices=("omega", "backlash"),
        required=True,
        help="swept parameter: Omega = z_p w_p / w_n [-] or b = b0 / 1 um [-]",
    )
    parser.add_argument(
        "--from", dest="start", type=float, required=True, help="first value [-]"
    )
    parser.add_argument(
        "--to", dest="stop", type=float, required=True, help="last value [-]"
    )
    parser.add_argument("--steps", type=int, default=41, help="number of sweep points")
    parser.add_argument("--out", type=Path, required=True, help="bifurcation PNG")
    parser.add_argument(
        "--csv", type=Path, help="optional CSV: one row per point with regime"
    )
    parser.add_argument(
        "--waterfall", type=Path, help="optional PNG: 3-D waterfall of spectra"
    )
    parser.add_argument(
        "--continuation",
        action="store_true",
        help="start each point from the previous state, sweep up then down",
    )
    parser.add_argument(
        "--omega",
        type=float,
        default=1.2,
        help="Omega held during a backlash sweep [-] (default 1.2)",
    )
    parser.add_argument(
        "--backlash",
        type=float,
        default=20.0,
        help="b0 / 1 um held during an Omega sweep [-] (default 20)",
    )
    add_point_arguments(parser)
    parser.add_argument("--workers", type=int, help="processes (default: all cores)")


def run(args: argparse.Namespace) -> int:
    """Run the sweep and write the outputs."""
    if args.steps < 1:
        raise UserError(f"--steps must be >= 1, got {args.steps}")
    for name in ("start", "stop", "omega", "backlash"):
        v = getattr(args, name)
        if not (math.isfinite(v) and v > 0):
            raise UserError(
                f"--{'from' if name == 'start' else 'to' if name == 'stop' else name} "
                f"must be a number > 0, got {v}"
            )
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers must be an integer >= 1, got {args.workers}")
    check_point_arguments(args)
    workers = args.workers or os.cpu_count() or 1
    points = args.steps * (2 if args.continuation else 1)
    seconds = check_point_budget(
        args,
        points,
        1 if args.continuation else workers,
        hint="fewer --steps, a shorter --transient-seconds or --record",
    )
    say_estimate(
        "bifurcation",
        seconds / (1 if args.continuation else min(points, workers)),
        f" ({points} points)",
    )
    values = np.linspace(args.start, args.stop, args.steps)
    result = sweep(
        GearPair.paper(),
        parse_spall(args.spall),
        param=args.param,
        values=values,
        omega=args.omega,
        backlash=args.backlash,
        continuation=args.continuation,
        workers=args.workers,
        n_transient=args.transient,
        n_record=args.record,
        transient_seconds=args.transient_seconds,
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    plot_bifurcation(result, args.out)
    if args.csv is not None:
        result.to_frame().to_csv(args.csv, index=False, float_format="%.10g")
    if args.waterfall is not None:
        plot_waterfall(result, args.waterfall)
    counts = result.to_frame()["regime"].value_counts().to_dict()
    print(f"wrote {args.out}; regimes: {counts}")
    return 0
