"""``gearspall response``: waveform, phase portrait, Poincaré map and spectrum."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from synth.cli import UserError
from synth.commands._common import (
    add_point_arguments,
    check_point_arguments,
    check_point_budget,
    say_estimate,
)
from synth.nonlinear import plot_response_panel, run_point
from synth.params import GearPair, parse_spall

__all__ = ["HELP", "add_arguments", "run"]

HELP = "response panel at one operating point (the paper's Figs. 12 and 15)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall response``."""
    parser.add_argument(
        "--omega", type=float, required=True, help="Omega = z_p w_p / w_n [-]"
    )
    parser.add_argument(
        "--backlash", type=float, default=20.0, help="b0 / 1 um [-] (default 20)"
    )
    parser.add_argument("--out", type=Path, required=True, help="output PNG")
    add_point_arguments(parser)


def run(args: argparse.Namespace) -> int:
    """Integrate the point and draw the panel."""
    for name in ("omega", "backlash"):
        v = getattr(args, name)
        if not (math.isfinite(v) and v > 0):
            raise UserError(f"--{name} must be a number > 0, got {v}")
    check_point_arguments(args)
    say_estimate("response", check_point_budget(args, 1, 1))
    point = run_point(
        GearPair.paper(),
        parse_spall(args.spall),
        omega=args.omega,
        backlash=args.backlash,
        n_transient=args.transient,
        n_record=args.record,
        transient_seconds=args.transient_seconds,
        keep_waveform=True,
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    plot_response_panel(point, args.out)
    print(
        f"wrote {args.out}: Omega = {point.omega:.4g} ({point.speed_rpm:.0f} rpm), "
        f"{point.regime}"
    )
    return 0
