"""Helpers the command modules share: warnings, and the nonlinear-analysis flags.

:func:`one_line_warning` is the ``warnings.formatwarning`` of the CLI (any
package's commands may use it); :func:`add_point_arguments` and
:func:`check_point_arguments` declare and check the flags that ``bifurcation``
and ``response`` share.
"""

from __future__ import annotations

import argparse
import math
import sys

from synth import budget

__all__ = [
    "add_point_arguments",
    "check_point_arguments",
    "check_point_budget",
    "one_line_warning",
    "say_estimate",
]

DRIVE_SETTLE_SECONDS = 0.91
"""The default --transient-seconds (synth.nonlinear.DRIVE_SETTLE_TIME) [s]."""

STEPS_PER_MESH = 48
"""Fewest integrator steps per mesh period of a nonlinear point [-]."""


def one_line_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    line: str | None = None,
) -> str:
    """Format a warning for the user: one line, no source file or excerpt.

    The signature of :func:`warnings.formatwarning`, for which it stands in
    while a command runs.
    """
    return f"gearspall: warning: {message}\n"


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


def check_point_arguments(args: argparse.Namespace) -> None:
    """Raise a one-line ``ValueError`` for bad --record, --transient(-seconds)."""
    if args.record <= 40 or args.transient < 0:
        raise ValueError("--record must be > 40 and --transient >= 0 mesh periods")
    ts = args.transient_seconds
    if ts is not None and not (math.isfinite(ts) and ts >= 0):
        raise ValueError(f"--transient-seconds must be a number >= 0, got {ts}")


def check_point_budget(
    args: argparse.Namespace,
    points: int,
    workers: int,
    hint: str = "a shorter --transient-seconds or --record",
) -> float:
    """Refuse points that cannot fit here; return their CPU time, at least [s].

    A point integrates max(--transient mesh periods, --transient-seconds)
    and then --record mesh periods, with at least :data:`STEPS_PER_MESH`
    steps per mesh period and a step of at most
    :data:`synth.budget.MAX_STEP`; it keeps its Poincaré points (8 B per
    recorded mesh period).
    """
    ts = (
        DRIVE_SETTLE_SECONDS
        if args.transient_seconds is None
        else args.transient_seconds
    )
    periods = args.transient + args.record
    steps = max(STEPS_PER_MESH * periods, budget.integrator_steps(ts))
    memory = points * 8.0 * args.record
    seconds = points * steps / budget.STEPS_PER_SECOND
    what = (
        f"{points} point{'s' if points > 1 else ''} of max(--transient "
        f"{args.transient} mesh periods, --transient-seconds {ts:g}) + --record "
        f"{args.record} mesh periods"
    )
    budget.check_fits(
        what,
        memory=memory,
        seconds=seconds,
        workers=min(points, workers),
        hint=hint,
    )
    return seconds


def say_estimate(command: str, seconds: float, detail: str = "") -> None:
    """Print, before a long job starts, how long it is estimated to take."""
    if seconds >= 3:
        print(
            f"gearspall {command}: estimated at least {budget.format_seconds(seconds)}"
            f"{detail}",
            file=sys.stderr,
            flush=True,
        )
