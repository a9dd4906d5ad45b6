"""Throughput where users feel it: ``simulate`` and dataset runs, end to end (issue 13).

Run: ``python benchmarks/throughput.py [--repeat 5] [--sizes 48 192] [--workers 2]``.

Prints, measured in this one run (the machine may be shared: medians, and
ratios of numbers taken in the same run):

* **simulate**: ``simulate(GearPair.paper(), Spall.paper(), speed_rpm=600,
  duration=5, fs=10_000)`` with its defaults, simulated seconds per second of
  this process's CPU time (one core: numba runs on one thread), median of
  ``--repeat``; and as a ratio to the reference below;
* **solve_ivp reference**: ``scipy.integrate.solve_ivp`` RK45 (rtol 1e-6, atol
  1e-6 × the state's scale) on ``DynamicModel.rhs`` (the same equations as a
  Python function) over ``--ivp-duration`` simulated seconds of the same case;
* **dataset run**: one run of the bundled ``incipient`` plan (1 s at 10 kHz,
  the same draws every time) through the dataset's binding
  :func:`synth.dataset.simulate_physics`, CPU ms a run (median over
  ``--per-run`` draws): *as a worker*, the first call of each draw with the
  spall tables the draw built in this process forgotten (what a dataset worker
  pays: the draw ran in the driver, so the run's own tables, e.g. its spall's
  sections and stiffness, are built), and *warm*, the same draw again (those
  tables cached: the kernel and the sensor);
* **10 000 runs on 2 workers**: :func:`synth.dataset.generate_dataset` of the
  ``incipient`` plan at two sizes (``--sizes``) on ``--workers`` processes,
  wall time of each; the marginal wall time per run (difference of the two
  over the difference of the sizes: process start-up, imports, kernel loading
  and the manifest cancel) and the projection 10 000 × marginal; the same
  from CPU time (this process and its workers, ``getrusage``), which a loaded
  machine inflates much less: 10 000 × marginal CPU / workers is the wall
  time on that many idle cores.

Goals (issue 13): simulate >= 50 simulated s per s and >= 1 000x the
solve_ivp reference; 10 000 one-second runs in <= 3 minutes on 2 workers.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np
from scipy.integrate import solve_ivp

from synth import compliance
from synth.dataset import Plan, draw_runs, generate_dataset, simulate_physics
from synth.dynamics import build_model, simulate
from synth.params import GearPair, Spall

GOAL_SIM_RATE = 50.0
GOAL_IVP_RATIO = 1_000.0
GOAL_10K_S = 180.0
SIM_CASE = dict(speed_rpm=600.0, duration=5.0, fs=10_000.0)


def _load() -> str:
    """The 1, 5 and 15 minute load averages (as ``uptime`` prints them)."""
    return ", ".join(f"{x:.2f}" for x in os.getloadavg())


def median_cpu(fn, repeat: int) -> float:
    """Median CPU seconds of this process over ``repeat`` calls of ``fn``."""
    times = []
    for _ in range(repeat):
        t = time.process_time()
        fn()
        times.append(time.process_time() - t)
    return statistics.median(times)


def simulate_rate(repeat: int) -> float:
    """Simulated seconds per CPU second of the user's ``simulate`` call."""
    pair, spall = GearPair.paper(), Spall.paper()
    simulate(pair, spall, **SIM_CASE)  # compiled kernels loaded, caches warm
    t = median_cpu(lambda: simulate(pair, spall, **SIM_CASE), repeat)
    return SIM_CASE["duration"] / t


def ivp_rate(duration: float) -> tuple[float, int]:
    """Simulated seconds per CPU second of solve_ivp RK45 on the Python rhs."""
    m = build_model(
        GearPair.paper(), Spall.paper(), speed_rpm=600.0, duration=duration, fs=1e4
    )
    scale = np.r_[1e-4, 1e-4, np.full(4, 1e-5), 1e-1, 1e-1, np.full(4, 1e-2)]
    t = time.process_time()
    sol = solve_ivp(
        m.rhs, (0.0, duration), m.y0, method="RK45", rtol=1e-6, atol=1e-6 * scale
    )
    elapsed = time.process_time() - t
    if not sol.success:
        raise RuntimeError(f"solve_ivp reference failed: {sol.message}")
    return duration / elapsed, sol.nfev


def _forget_spall_tables() -> None:
    """Empty the per-spall caches that the plan's draw fills in this process.

    A dataset's draw runs in the driver, so a worker's caches never hold the
    sections of the spalls it simulates (private caches of synth.compliance;
    ``_spall_sections`` exists from perf3 on, ``_spall_tables`` before too).
    """
    for name in ("_spall_sections", "_spall_tables"):
        cache = getattr(compliance, name, None)
        if cache is not None:
            cache.cache_clear()


def dataset_run_ms(n: int) -> tuple[float, float]:
    """Median CPU ms of one incipient-plan run through simulate_physics.

    Returns (as a worker, warm): the first call of each of ``n`` draws (after
    one warm-up draw: compiled kernels loaded) with the draw's spall tables
    forgotten (:func:`_forget_spall_tables`), and the same draw called again.
    """
    plan = dataclasses.replace(Plan.bundled("incipient"), n_runs=n + 1)
    specs = draw_runs(plan, seed=2)
    simulate_physics(specs[-1], rng=np.random.default_rng(0))  # kernels loaded
    fresh, warm = [], []
    for spec in specs[:-1]:
        _forget_spall_tables()
        for times in (fresh, warm):
            t = time.process_time()
            simulate_physics(spec, rng=np.random.default_rng(spec.seed))
            times.append(time.process_time() - t)
    return 1e3 * statistics.median(fresh), 1e3 * statistics.median(warm)


def _cpu_with_children() -> float:
    """CPU seconds of this process and of its finished (reaped) child processes."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def dataset_cost(n: int, workers: int, tmp: Path) -> tuple[float, float]:
    """Wall and CPU seconds (workers included) of generate_dataset of n runs."""
    plan = dataclasses.replace(Plan.bundled("incipient"), n_runs=n, block_size=8)
    t, c = time.perf_counter(), _cpu_with_children()
    report = generate_dataset(tmp / f"ds{n}", plan, seed=1, workers=workers)
    wall, cpu = time.perf_counter() - t, _cpu_with_children() - c
    if report.n_failed:
        print(f"  ({report.n_failed} of {n} runs failed; they count in the time)")
    return wall, cpu


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="timed simulate calls")
    ap.add_argument("--ivp-duration", type=float, default=0.02, help="[s]")
    ap.add_argument("--per-run", type=int, default=12, help="dataset runs timed")
    ap.add_argument("--sizes", type=int, nargs=2, default=(48, 192))
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    small, big = sorted(args.sizes)
    if big <= small:
        ap.error("--sizes needs two different dataset sizes")
    print(f"# {' '.join(sys.argv)}")
    print(f"# {os.cpu_count()} CPUs, load averages {_load()} at start")
    r_sim = simulate_rate(args.repeat)
    r_ivp, nfev = ivp_rate(args.ivp_duration)
    run_fresh, run_warm = dataset_run_ms(args.per_run)
    with tempfile.TemporaryDirectory() as d:
        w_small, c_small = dataset_cost(small, args.workers, Path(d))
        w_big, c_big = dataset_cost(big, args.workers, Path(d))
    marginal = (w_big - w_small) / (big - small)
    proj = 10_000 * marginal
    # CPU time resists load: the workers' CPU per run, spread over idle workers
    marginal_cpu = (c_big - c_small) / (big - small)
    proj_cpu = 10_000 * marginal_cpu / args.workers
    ratio = r_sim / r_ivp

    def verdict(ok: bool) -> str:
        return "meets" if ok else "misses"

    print()
    print("| quantity | value | goal |")
    print("|---|---|---|")
    print(
        f"| simulate, paper pair + spall, 600 rpm, 5 s, fs 10 kHz (median of "
        f"{args.repeat}, CPU) | {r_sim:.1f} simulated s/s | >= {GOAL_SIM_RATE:.0f}: "
        f"{verdict(r_sim >= GOAL_SIM_RATE)} |"
    )
    print(
        f"| solve_ivp RK45 on DynamicModel.rhs, {args.ivp_duration} s slice "
        f"({nfev} rhs calls) | {r_ivp:.4f} simulated s/s | |"
    )
    print(
        f"| simulate / solve_ivp | {ratio:,.0f}x | >= {GOAL_IVP_RATIO:,.0f}x: "
        f"{verdict(ratio >= GOAL_IVP_RATIO)} |"
    )
    print(
        f"| dataset run, incipient plan, 1 s at 10 kHz, as a worker / same draw "
        f"again (median of {args.per_run}, CPU) | {run_fresh:.1f} ms / "
        f"{run_warm:.1f} ms | |"
    )
    print(
        f"| generate_dataset, {small} / {big} runs, {args.workers} workers (wall) | "
        f"{w_small:.1f} s / {w_big:.1f} s | |"
    )
    print(
        f"| marginal wall time per run, {args.workers} workers | {1e3 * marginal:.1f} ms | |"
    )
    print(
        f"| 10 000 one-second runs on {args.workers} workers, projected from the "
        f"wall time | {proj / 60:.2f} min | <= {GOAL_10K_S / 60:.0f} min: "
        f"{verdict(proj <= GOAL_10K_S)} |"
    )
    print(
        f"| generate_dataset, {small} / {big} runs, CPU of all processes | "
        f"{c_small:.1f} s / {c_big:.1f} s | |"
    )
    print(f"| marginal CPU time per run | {1e3 * marginal_cpu:.1f} ms | |")
    print(
        f"| 10 000 one-second runs on {args.workers} idle cores, projected from "
        f"the CPU time | {proj_cpu / 60:.2f} min | <= {GOAL_10K_S / 60:.0f} min: "
        f"{verdict(proj_cpu <= GOAL_10K_S)} |"
    )
    print(f"# load averages {_load()} at end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
