"""Fuzz run of the recording readers and ``gearspall analyze``, benchmark-sized.

The cases of ``tests/helpers/recording_fuzz.py`` (the CI test
``tests/test_fuzz_recordings.py`` runs ~1 500 of them in ~40 s): seeded
mutations of valid CSV, LabVIEW, gzip, MAT, WAV, TDMS, HDF5 and UFF58 files,
each read by :func:`diagnose.read_recording` under a time limit and judged
(the library's own one-line ``RecordingError``, or a correct result); every
``--cli-every``-th case also through ``gearspall analyze FILE --teeth 27 31
--rpm 600`` in this process, every ``--cli-subprocess-every``-th in a
subprocess (exit 0, or exit 2 with one error line; no traceback, no hang).
Prints the counts by outcome and by mutation, and every failure with the
index that reproduces it (``make_case(seed, index)``); exits 1 on any.

Run: ``python benchmarks/fuzz_recordings.py --cases 10000 [--seed 1]``
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "helpers"))

from recording_fuzz import run_fuzz


def _progress(index: int, result) -> None:
    if index % 500 == 0:
        print(
            f"  {index} cases, {len(result.failures)} failures, {result.seconds:.0f} s",
            file=sys.stderr,
            flush=True,
        )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--limit", type=float, default=20.0, help="s per read")
    parser.add_argument("--cli-every", type=int, default=20)
    parser.add_argument("--cli-subprocess-every", type=int, default=1000)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        result = run_fuzz(
            args.seed,
            args.cases,
            Path(tmp),
            limit_s=args.limit,
            cli_every=args.cli_every,
            cli_subprocess_every=args.cli_subprocess_every,
            progress=_progress,
        )
    print(
        f"seed {args.seed}: {result.cases} library cases, {result.cli_cases} CLI "
        f"cases in {result.seconds:.0f} s"
    )
    print(
        "outcomes:", ", ".join(f"{k} {v}" for k, v in sorted(result.outcomes.items()))
    )
    table: dict[str, dict[str, int]] = defaultdict(dict)
    for (mutation, outcome), n in result.by_mutation.items():
        table[mutation][outcome] = n
    print(f"{'mutation':22} {'read':>6} {'refused':>8} {'other':>6}")
    for mutation in sorted(table):
        row = table[mutation]
        other = sum(v for k, v in row.items() if k not in ("read", "refused"))
        print(
            f"{mutation:22} {row.get('read', 0):6d} {row.get('refused', 0):8d} {other:6d}"
        )
    print(f"failures: {len(result.failures)}")
    for index, base, mutation, why in result.failures:
        print(f"  case {index} ({base}, {mutation}): {why}")
    return 1 if result.failures else 0


if __name__ == "__main__":
    sys.exit(main())
