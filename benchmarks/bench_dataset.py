"""Benchmark: dataset generation end to end, with the real physics.

Measures, on one-second signals at 10 kHz drawn from the bundled
``incipient`` plan (the default until issue 15: 300-3000 rpm, healthy and
spalled, manufacturing errors, speed profiles, noise):

* **end to end**: :func:`synth.dataset.generate_dataset` of ``--runs`` runs on
  ``--workers`` local processes (spawn, numba kernels from their on-disk
  cache), from the call to the finished manifest: runs per second per core,
  and the projection for 10 000 runs on 2 cores (target <= 5 min), both
  naive (end-to-end rate) and as fixed start-up + steady-state rate;
* **per run, one core**: incipient-plan runs through the dataset's binding
  (:func:`synth.dataset.simulate_physics`), first call (cold per-process
  caches) and second call (warm), plus the sensor model and the Zarr block
  write alone;
* **default dataset** (unless ``--skip-default``): ``gearspall dataset --out
  DIR --workers 2`` with no plan, the README's main-job command: the
  benchmark plan, 608 runs of 2.2 s (target <= 5 min on 2 cores).

Run: ``python benchmarks/bench_dataset.py [--runs 64] [--workers 2]
[--json out.json] [--skip-default]``. Timings depend on machine load; the
command line and the numbers are printed together.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from synth.dataset import (
    Plan,
    draw_runs,
    generate_dataset,
    open_dataset,
    simulate_physics,
)
from synth.dataset.simulator import gear_pair, sensor_model, speed_profile

TARGET_RUNS = 10_000
TARGET_CORES = 2
TARGET_SECONDS = 300.0
DEFAULT_TARGET_SECONDS = 300.0


def _end_to_end(
    n_runs: int, workers: int, warm_s: float, tmp: Path
) -> dict[str, float]:
    plan = dataclasses.replace(Plan.bundled("incipient"), n_runs=n_runs, block_size=8)
    out = tmp / "e2e"
    t0 = time.perf_counter()
    report = generate_dataset(out, plan, seed=1, workers=workers)
    wall = time.perf_counter() - t0
    manifest = open_dataset(out).manifest
    compute = manifest["counts"]["compute_seconds"]  # summed over blocks [core s]
    fixed = max(0.0, wall - n_runs * warm_s / workers)  # start-up and cache warm-up
    rate_e2e = n_runs / wall / workers
    return {
        "runs": n_runs,
        "workers": workers,
        "failed": report.n_failed,
        "wall_s": wall,
        "runs_per_s_per_core": rate_e2e,
        "block_s_per_run": compute / n_runs,
        "fixed_s": fixed,
        "projection_naive_s": TARGET_RUNS / (rate_e2e * TARGET_CORES),
        "projection_s": fixed + TARGET_RUNS * warm_s / TARGET_CORES,
    }


def _per_run(n: int) -> dict[str, float]:
    """Per-run seconds, in this process: cold (first call) and warm, by stage.

    Each drawn run is simulated twice through the dataset's own binding
    (:func:`synth.dataset.simulate_physics`); the second call is the steady
    state (per-process caches warm: compiled kernels, the healthy stiffness
    table, R_ac(D) per fractal dimension and series length).
    """
    import zarr

    from synth.dynamics import simulate

    specs = draw_runs(dataclasses.replace(Plan.bundled("incipient"), n_runs=n), seed=2)
    cold, warm, t_dyn = [], [], []
    pair = gear_pair("paper")
    for spec in specs:
        rng = np.random.default_rng(spec.seed)
        t0 = time.perf_counter()
        simulate_physics(spec, rng=rng)
        t1 = time.perf_counter()
        simulate_physics(spec, rng=rng)
        t2 = time.perf_counter()
        cold.append(t1 - t0)
        warm.append(t2 - t1)
    # the sensor model alone, on an integrator-rate record of one run
    sensor = sensor_model(specs[0])
    pre = sensor.settle_samples
    rpm, profile = speed_profile(specs[0], pre / specs[0].fs)
    t0 = time.perf_counter()
    r = simulate(
        pair,
        specs[0].spall(),
        speed_rpm=rpm,
        duration=sensor.total_samples(10_000) / 1e4,  # margins at both ends
        fs=1e4,
        profile=profile,
        resample=False,
    )
    t_dyn = time.perf_counter() - t0
    acc = np.stack([r.ax_p, r.ay_p, r.ax_g, r.ay_g])
    t0 = time.perf_counter()
    for _ in range(5):
        sensor.measure(
            acc, r.theta_p, fs_in=r.fs, n_samples=10_000, rng=np.random.default_rng(0)
        )
    t_sens = (time.perf_counter() - t0) / 5
    with tempfile.TemporaryDirectory() as d:
        arr = zarr.create_array(
            os.path.join(d, "a.zarr"),
            shape=(64, 5, 10_000),
            chunks=(8, 5, 10_000),
            dtype="float32",
        )
        block = np.random.default_rng(0).standard_normal((8, 5, 10_000)).astype("f4")
        t0 = time.perf_counter()
        for b in range(8):
            arr[b * 8 : (b + 1) * 8] = block
        t_write = (time.perf_counter() - t0) / 64
    return {
        "cold_s": statistics.median(cold),
        "warm_s": statistics.median(warm),
        "cold_max_s": max(cold),
        "dynamics_default_params_s": t_dyn,
        "sensor_s": t_sens,
        "write_s": t_write,
        "integrator_hz": r.fs,
    }


def _default_dataset(tmp: Path) -> float:
    exe = Path(sys.executable).with_name("gearspall")
    cmd = [str(exe), "dataset", "--out", str(tmp / "default"), "--workers", "2"]
    t0 = time.perf_counter()
    subprocess.run(
        cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=64, help="runs in the end-to-end test")
    ap.add_argument("--workers", type=int, default=2, help="local worker processes")
    ap.add_argument("--per-run", type=int, default=16, help="runs timed in-process")
    ap.add_argument("--json", help="also write the numbers to this JSON file")
    ap.add_argument(
        "--skip-default",
        action="store_true",
        help="do not time the default `gearspall dataset` run",
    )
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        per = _per_run(args.per_run)
        e2e = _end_to_end(args.runs, args.workers, per["warm_s"], tmp)
        default = None if args.skip_default else _default_dataset(tmp)
    print(f"# gearspall dataset benchmark: {' '.join(sys.argv)}")
    print(f"# {os.cpu_count()} CPUs visible, load average {os.getloadavg()[0]:.2f}")
    print()
    print("| per 1 s run at 10 kHz, one core (incipient-plan draws) | seconds |")
    print("|---|---|")
    print(
        f"| whole run, warm caches (median of {args.per_run}) | {per['warm_s']:.3f} "
        f"({1 / per['warm_s']:.2f} runs/s/core) |"
    )
    print(
        f"| whole run, first call in a process (median / max) | {per['cold_s']:.3f} / "
        f"{per['cold_max_s']:.3f} |"
    )
    print(f"| of which sensor model | {per['sensor_s']:.4f} |")
    print(f"| of which Zarr block write | {per['write_s']:.4f} |")
    print(
        f"| dynamics alone, simulator defaults (RK4 at {per['integrator_hz'] / 1e3:.0f} "
        f"kHz) | {per['dynamics_default_params_s']:.3f} |"
    )
    print()
    print(f"| end to end, {e2e['runs']} runs on {e2e['workers']} workers | |")
    print("|---|---|")
    print(f"| wall time | {e2e['wall_s']:.1f} s ({e2e['failed']} failed runs) |")
    print(f"| runs per second per core | {e2e['runs_per_s_per_core']:.2f} |")
    print(
        f"| block time per run (incl. per-process warm-up) | "
        f"{e2e['block_s_per_run']:.3f} s |"
    )
    print(f"| fixed cost (spawn, imports, cache warm-up) | {e2e['fixed_s']:.1f} s |")
    ok = "meets" if e2e["projection_s"] <= TARGET_SECONDS else "misses"
    print(
        f"| 10 000 runs on 2 cores, projected: fixed + 10 000 x warm / 2 | "
        f"{e2e['projection_s'] / 60:.1f} min (naive {e2e['projection_naive_s'] / 60:.1f}"
        f" min); {ok} the 5 min target |"
    )
    if default is not None:
        ok = "meets" if default < DEFAULT_TARGET_SECONDS else "misses"
        print(
            f"| `gearspall dataset --out DIR --workers 2` (default: benchmark plan) | "
            f"{default:.1f} s; {ok} the 5 min target |"
        )
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                {"per_run": per, "end_to_end": e2e, "default_dataset_s": default},
                indent=1,
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
