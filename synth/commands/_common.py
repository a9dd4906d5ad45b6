"""Flags shared by the nonlinear-analysis commands (``bifurcation``, ``response``)."""

from __future__ import annotations

import argparse

__all__ = ["add_point_arguments"]


def add_point_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare --spall, --transient, --transient-seconds and --record."""
    parser.add_argument(
        "--spall",
        default="none",
        help="none, paper or W,L,H,ANGLE_DEG,X_START (mm, deg)",
    )
    parser.add_argument(
        "--transient", type=int, default=200, help="mesh periods discarded"
    )
    parser.add_argument(
        "--transient-seconds",
        type=float,
        default=None,
        help="discarded time [s]; the transient is max(--transient mesh periods, "
        "this) (default 0.91 s, the drive's settling)",
    )
    parser.add_argument(
        "--record",
        type=int,
        default=1024,
        help="mesh periods recorded (the 0-1 test needs >= 1000; default 1024)",
    )
