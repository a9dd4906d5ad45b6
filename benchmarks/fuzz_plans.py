"""Fuzz run of plan files through ``gearspall dataset --dry-run``, benchmark-sized.

The cases of ``tests/helpers/plan_fuzz.py`` (the CI test
``tests/test_fuzz_plans.py`` runs as many as fit in ~40 s): seeded mutations
of the bundled plans and of small format-1 and format-2 plans, each through
``gearspall dataset --out DIR --plan FILE --dry-run`` in this process under a
time limit (every ``--subprocess-every``-th in a subprocess), judged: exit 0
and one estimate line, or exit 2 and one error line naming the file; no
traceback, nothing written, no hang. Prints the counts by outcome and by
mutation, and every failure with the index that reproduces it
(``python tests/helpers/plan_fuzz.py SEED INDEX`` prints the case); exits 1
on any.

Run: ``python benchmarks/fuzz_plans.py --cases 10000 [--seed 1]``
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "helpers"))

from plan_fuzz import run_fuzz


def _progress(index: int, result) -> None:
    if result.failures and result.failures[-1][0] == index:  # as it happens
        _, base, mutation, why = result.failures[-1]
        print(f"  FAIL case {index} ({base}, {mutation}): {why}", file=sys.stderr)
    if index % 1000 == 0:
        print(
            f"  {index} cases, {len(result.failures)} failures",
            file=sys.stderr,
            flush=True,
        )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--limit", type=float, default=10.0, help="seconds per case")
    parser.add_argument("--subprocess-every", type=int, default=500)
    parser.add_argument(
        "--budget", type=float, default=float("inf"), help="stop after this [s]"
    )
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        result = run_fuzz(
            args.seed,
            args.cases,
            Path(tmp),
            budget_s=args.budget,
            limit_s=args.limit,
            subprocess_every=args.subprocess_every,
            progress=_progress,
        )
    print(
        f"python benchmarks/fuzz_plans.py --cases {args.cases} --seed {args.seed}: "
        f"{result.cases} cases in {result.seconds:.0f} s"
    )
    print(
        "outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(result.outcomes.items()))
    )
    table: dict[str, dict[str, int]] = defaultdict(dict)
    for (mutation, outcome), n in result.by_mutation.items():
        table[mutation][outcome] = n
    for mutation in sorted(table):
        row = ", ".join(f"{k} {v}" for k, v in sorted(table[mutation].items()))
        print(f"  {mutation:<12} {row}")
    for index, base, mutation, why in result.failures:
        print(f"FAIL case {index} ({base}, {mutation}): {why}")
    print(f"{len(result.failures)} failures")
    return 1 if result.failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
