"""Where the time of ``simulate`` and of one dataset run goes (cProfile, issue 13).

Run: ``python benchmarks/profile_throughput.py [--top 12]``.

Profiles, after one warm-up call each (compiled kernels loaded, per-process
caches filled): ``simulate(GearPair.paper(), Spall.paper(), speed_rpm=600,
duration=5, fs=10_000)``, and one run of the bundled ``incipient`` plan (1 s at
10 kHz) through :func:`synth.dataset.simulate_physics`. Prints each profile's
total and the functions with the most own time (a compiled kernel is one
entry). The dataset's process start-up and Zarr writes are outside a run; the
marginal timing of benchmarks/throughput.py covers them.
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import os
import pstats

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from synth.dataset import Plan, draw_runs, simulate_physics
from synth.dynamics import simulate
from synth.params import GearPair, Spall


def show(title: str, fn, top: int) -> None:
    """Profile one call of ``fn`` and print its heaviest functions by own time."""
    fn()
    prof = cProfile.Profile()
    prof.enable()
    fn()
    prof.disable()
    stats = pstats.Stats(prof)
    total = stats.total_tt
    print(f"\n## {title}: {total * 1e3:.1f} ms in total (profiled)\n")
    print("| own ms | share | calls | function |")
    print("|---|---|---|---|")
    rows = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)
    for (path, line, name), (_, calls, own, _cum, _) in rows[:top]:
        where = f"{os.path.basename(path)}:{line}" if line else path
        print(f"| {own * 1e3:.1f} | {own / total:.0%} | {calls} | `{name}` ({where}) |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=12)
    args = ap.parse_args(argv)
    pair, spall = GearPair.paper(), Spall.paper()
    show(
        "simulate, 600 rpm, 5 s, fs 10 kHz",
        lambda: simulate(pair, spall, speed_rpm=600.0, duration=5.0, fs=10_000.0),
        args.top,
    )
    plan = dataclasses.replace(Plan.bundled("incipient"), n_runs=4)
    spec = draw_runs(plan, seed=2)[1]
    show(
        f"dataset run (incipient plan, {spec.speed_rpm:.0f} rpm, "
        f"{spec.speed_profile} profile)",
        lambda: simulate_physics(spec, rng=np.random.default_rng(spec.seed)),
        args.top,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
