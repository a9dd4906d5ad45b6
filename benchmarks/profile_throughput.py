"""Where the time of ``simulate`` and of one dataset run goes (cProfile, issue 13).

Run: ``python benchmarks/profile_throughput.py [--top 12] [--worker-runs 64]``.

Profiles, after one warm-up call each (compiled kernels loaded, per-process
caches filled): ``simulate(GearPair.paper(), Spall.paper(), speed_rpm=600,
duration=5, fs=10_000)``, and one run of the bundled ``incipient`` plan (1 s at
10 kHz) through :func:`synth.dataset.simulate_physics`. Prints each profile's
total and the functions with the most own time (a compiled kernel is one
entry).

Then what a dataset worker does: the driver draws ``--worker-runs`` runs of the
``incipient`` plan (timed: the draw is serial, in the driver, before any
worker starts) and lays out their signal array; one spawned process, as
:func:`synth.dataset.blocks.run_local` starts them, runs their blocks of 8
through :func:`synth.dataset.blocks.run_block` (simulation, checks, the Zarr
chunk, the block record), the first block unprofiled (imports, compiled
kernels loaded, per-pair tables), the others under cProfile. Prints the CPU
per run by stage and the heaviest functions.
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import os
import pstats
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Any

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from synth.dataset import PhysicsSimulator, Plan, draw_runs, simulate_physics, store
from synth.dataset.blocks import Block, run_block
from synth.dynamics import simulate
from synth.params import GearPair, Spall

BLOCK = 8
STAGES = (
    ("tables: the run's spall (mesh_stiffness)", "stiffness.py", "mesh_stiffness"),
    ("tables: all of build_model", "build.py", "build_model"),
    ("tables: R_ac(D) per (lambda, K), once a process", "excitation.py", "_rac_table"),
    (
        "kernel: RK4 (rk4_channels, run and balanced start)",
        "_kernels.py",
        "rk4_channels",
    ),
    ("sensor chain (measure)", "sensor.py", "measure"),
    ("Zarr chunk and block record (write_block)", "store.py", "write_block"),
    ("block in all (run_block)", "blocks.py", "run_block"),
)
"""Stages of a worker's run: (label, file, function), by cumulative time."""


def show(title: str, fn, top: int) -> None:
    """Profile one call of ``fn`` and print its heaviest functions by own time."""
    fn()
    prof = cProfile.Profile()
    prof.enable()
    fn()
    prof.disable()
    print_top(title, pstats.Stats(prof), top)


def print_top(title: str, stats: pstats.Stats, top: int, per: int = 1) -> None:
    """Print the ``top`` functions of ``stats`` by own time (ms per ``per`` runs)."""
    total = stats.total_tt
    unit = "ms" if per == 1 else "ms a run"
    print(f"\n## {title}: {total * 1e3 / per:.1f} {unit} in total (profiled)\n")
    print(f"| own {unit} | share | calls | function |")
    print("|---|---|---|---|")
    rows = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)
    for (path, line, name), (_, calls, own, _cum, _) in rows[:top]:
        where = f"{os.path.basename(path)}:{line}" if line else path
        print(
            f"| {own * 1e3 / per:.2f} | {own / total:.0%} | {calls} | `{name}` "
            f"({where}) |"
        )


def _worker(tasks: list[Block], out: str) -> tuple[float, float]:
    """In a spawned process: run the blocks, profile all but the first.

    Writes the profile to ``out``; returns the CPU seconds of the first block
    and of the profiled ones (``time.process_time`` of this process).
    """
    t = time.process_time()
    run_block(tasks[0])
    first = time.process_time() - t
    prof = cProfile.Profile()
    t = time.process_time()
    prof.enable()
    for task in tasks[1:]:
        run_block(task)
    prof.disable()
    rest = time.process_time() - t
    prof.dump_stats(out)
    return first, rest


def worker_profile(n_runs: int, top: int) -> None:
    """Profile a dataset worker's runs in a spawned process (see the docstring)."""
    plan = dataclasses.replace(Plan.bundled("incipient"), n_runs=n_runs + BLOCK)
    t = time.process_time()
    specs = draw_runs(plan, seed=1)
    draw = (time.process_time() - t) / len(specs)
    sim = PhysicsSimulator()
    channels = sim.channels(plan.sensor_unit)
    with tempfile.TemporaryDirectory() as d:
        loc = store.Location(d)
        store.create_signals(
            loc,
            shape=(len(specs), len(channels), plan.n_samples),
            block_size=BLOCK,
            attributes={},
            manifest={"kind": store.MARKER},
        )
        tasks = [
            Block(
                url=loc.url,
                index=b,
                specs=tuple(specs[b * BLOCK : (b + 1) * BLOCK]),
                simulator=sim,
                names=tuple(c.name for c in channels),
                units=tuple(c.unit for c in channels),
            )
            for b in range(len(specs) // BLOCK)
        ]
        out = os.path.join(d, "worker.prof")
        with ProcessPoolExecutor(1, mp_context=get_context("spawn")) as pool:
            first, rest = pool.submit(_worker, tasks, out).result()
        stats: Any = pstats.Stats(out)
    n = n_runs
    print(f"\n## A dataset worker (incipient plan, {n} runs profiled)\n")
    print("| stage | CPU ms a run |")
    print("|---|---|")
    print(f"| draw, in the driver (serial; {len(specs)} runs) | {1e3 * draw:.2f} |")
    print(
        f"| worker, first block of {BLOCK} (not profiled) | {1e3 * first / BLOCK:.1f} |"
    )
    print(f"| worker, the other blocks (profiled) | {1e3 * rest / n:.1f} |")
    for label, path, name in STAGES:
        # the outermost of the functions of that name (measure calls measure)
        cum = max(
            (
                v[3]
                for (p, _, f), v in stats.stats.items()
                if f == name and os.path.basename(p) == path
            ),
            default=0.0,
        )
        print(f"| - {label} | {1e3 * cum / n:.1f} |")
    print_top("the worker's heaviest functions", stats, top, per=n)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=12)
    ap.add_argument("--worker-runs", type=int, default=64, help="profiled, >= 8")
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
    worker_profile(max(BLOCK, args.worker_runs // BLOCK * BLOCK), args.top)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
