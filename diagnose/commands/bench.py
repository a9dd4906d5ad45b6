"""``gearspall bench``: the benchmark of every detector on held-out runs.

Parses the flags and calls :func:`diagnose.bench.run_bench`, which writes
``RESULTS/results.md``, ``results.json`` and the plots (``docs/benchmark.md``).
A leakage found by the check is an error (exit status 1) after the results,
marked, are written.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

__all__ = ["HELP", "add_arguments", "run"]

HELP = "benchmark every detector on held-out speeds, sizes, noise, machines, real data"

_AXES = ("speed", "cell", "spall_size", "machine")
_MODELS = ("rf", "hgb", "svm", "cnn")


def _list(choices: tuple[str, ...]):
    def parse(text: str) -> list[str]:
        items = [t.strip() for t in text.split(",") if t.strip()]
        bad = [t for t in items if t not in choices]
        if bad or not items:
            raise argparse.ArgumentTypeError(
                f"expected a comma-separated subset of {','.join(choices)}, "
                f"got {text!r}"
            )
        return items

    return parse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the flags of ``gearspall bench``."""
    parser.add_argument(
        "--data",
        type=Path,
        required=True,
        metavar="DIR",
        help="dataset directory (gearspall dataset --out DIR)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="RESULTS",
        help="results directory: results.md, results.json, plots "
        "(models and caches kept under it for reruns)",
    )
    parser.add_argument(
        "--seeds",
        type=int,
        metavar="N",
        help="seeds 0..N-1 of the splits and of training (default 5; "
        "2 with --quick); the protocol asks for >= 5",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="CI size: 2 seeds, rf and cnn, 2 CNN epochs, 50 trees, SNR -4/0/10 dB, "
        "10 %% false alarms, a 24-run perturbed set",
    )
    parser.add_argument(
        "--axes",
        type=_list(_AXES),
        default=list(_AXES),
        metavar="A,B",
        help=f"held-out axes (default {','.join(_AXES)})",
    )
    parser.add_argument(
        "--models",
        type=_list(_MODELS),
        default=None,
        metavar="M,N",
        help=f"models trained (default {','.join(_MODELS)}; rf,cnn with --quick)",
    )
    parser.add_argument(
        "--real",
        type=Path,
        metavar="DIR",
        help="SpectraQuest recordings (h30hz*.csv.gz, b30hz*.csv.gz); "
        "default data/spectraquest when present",
    )
    parser.add_argument(
        "--no-perturbed",
        action="store_true",
        help="skip the perturbed-simulator test set",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=2,
        metavar="N",
        help="worker processes (default 2)",
    )


def _command(args: argparse.Namespace, real: Path | None) -> str:
    """Return the command line that reproduces this run (every option as parsed)."""
    words = ["gearspall", "bench", "--data", str(args.data), "--out", str(args.out)]
    if args.seeds is not None:
        words += ["--seeds", str(args.seeds)]
    if args.quick:
        words.append("--quick")
    if args.axes is not None:
        words += ["--axes", ",".join(args.axes)]
    if args.models is not None:
        words += ["--models", ",".join(args.models)]
    if real is not None:
        words += ["--real", str(real)]
    if args.no_perturbed:
        words.append("--no-perturbed")
    words += ["--workers", str(args.workers)]
    return shlex.join(words)


def run(args: argparse.Namespace) -> int:
    """Run the benchmark; user errors raise ValueError/OSError (one line, exit 2)."""
    if args.seeds is not None and args.seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {args.seeds}")
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.models is None or "cnn" in args.models:
        import importlib.util

        if importlib.util.find_spec("torch") is None:
            raise ValueError(
                "the cnn needs torch: pip install 'gearspall[ml]', "
                "or --models rf,hgb,svm"
            )
    real = args.real
    if real is None and Path("data/spectraquest").is_dir():
        real = Path("data/spectraquest")
    from diagnose.bench import run_bench
    from diagnose.bench.leakage import LeakageError

    command = _command(args, real)
    try:
        run_bench(
            args.data,
            args.out,
            seeds=args.seeds,
            quick=args.quick,
            axes=args.axes,
            models=args.models,
            workers=args.workers,
            perturbed=not args.no_perturbed,
            real=real,
            command=command,
            progress=True,
        )
    except LeakageError as e:
        print(f"gearspall bench: {e}", file=sys.stderr)
        return 1
    print((args.out / "results.md").read_text())
    print(f"results written to {args.out} (results.md, results.json, plots)")
    return 0
