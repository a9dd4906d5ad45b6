"""``gearspall dataset``: generate a labelled dataset of simulated vibration signals."""

from __future__ import annotations

import argparse
import sys

from synth.dataset import Plan, generate_dataset

__all__ = ["HELP", "add_arguments", "run"]

HELP = (
    "generate a labelled dataset of simulated vibration signals "
    "(Zarr + Parquet + manifest), resumable, parallel"
)

_SHOWN_FAILURES = 10


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall dataset``."""
    parser.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="dataset directory (local path or fsspec URL); an existing dataset is "
        "never replaced without --resume or --overwrite",
    )
    parser.add_argument(
        "--plan",
        metavar="PLAN",
        help="sampling plan: a bundled plan by name (benchmark: 608 runs of 2.2 s, "
        "cells, spall levels, monitored machines; incipient: the former default, "
        "96 one-second runs of small spalls, a null check) or a TOML file (units in "
        "its keys: mm, deg, um, rpm, N m, Hz, dB; docs/plan_format.md); default: "
        "benchmark, or the dataset's own plan with --resume",
    )
    parser.add_argument(
        "--n",
        type=int,
        metavar="N",
        help="number of independently drawn runs, overriding the plan's n_runs "
        "(progressions and monitored machines add their records)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        metavar="S",
        help="master seed, an integer >= 0 (default: the plan's seed, else 0); "
        "run i uses SeedSequence(S).spawn(...)[i]",
    )
    parser.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="local worker processes (default: all cores); the result does not "
        "depend on it",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="Dask distributed scheduler address (e.g. tcp://host:8786); its workers "
        "write their blocks to --out directly, so it must be reachable from them",
    )
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument(
        "--resume",
        action="store_true",
        help="complete an interrupted (partial) dataset in DIR; its plan, --n and "
        "--seed are used (if given, they must match)",
    )
    mode.add_argument(
        "--overwrite", action="store_true", help="replace an existing dataset in DIR"
    )


def run(args: argparse.Namespace) -> int:
    """Generate the dataset; exit status 0 when it is complete."""
    plan = Plan.resolve(args.plan) if args.plan else None
    report = generate_dataset(
        args.out,
        plan,
        n=args.n,
        seed=args.seed,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        overwrite=args.overwrite,
        progress=True,
    )
    print(
        f"{report.url}: {report.status}, {report.n_runs} runs ({report.n_ok} ok, "
        f"{report.n_failed} failed, {report.n_pending} pending); "
        f"{report.blocks_written} blocks written in {report.seconds:.1f} s"
    )
    for run_id, reason in report.failures[:_SHOWN_FAILURES]:
        print(f"  run {run_id} failed: {reason}", file=sys.stderr)
    if len(report.failures) > _SHOWN_FAILURES:
        print(
            f"  ... and {len(report.failures) - _SHOWN_FAILURES} more failed runs "
            f"(labels.parquet: status, failure_reason)",
            file=sys.stderr,
        )
    return 0 if report.status == "complete" else 1
