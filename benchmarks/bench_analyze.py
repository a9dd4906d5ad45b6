"""Benchmark: read and analyse a 60 s, 4-channel, 25.6 kHz recording.

Writes a gear-like recording CSV (gearspall format: ``# sample_rate_hz`` and
``# speed_rpm`` lines, a ``time [s]`` column, four channels in g with six
decimals) into a temporary directory: a 27/31 gear pair at 1500 rpm, mesh
harmonics with pinion- and gear-rate sidebands, a once-per-revolution impact
on the pinion, and noise. It then times, alternating and repeated,

* ``read``: :func:`diagnose.read_recording` of the whole file;
* ``analyze``: :func:`diagnose.report.analyze_recording` of one channel
  (speed refined from the nominal rpm, spectra, tables, fault frequency,
  both shafts' TSA and indicators, physics-derived score);
* ``read + analyze``: the two together, the figure issue 5 sets (<= 3 s);

and prints the median times. The plot is not timed.

Run: ``python benchmarks/bench_analyze.py [--repeat 5]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv

from diagnose.io import read_recording
from diagnose.report import analyze_recording

FS = 25_600.0  # [Hz]
DURATION = 60.0  # [s]
N_CHANNELS = 4
Z_PINION, Z_GEAR = 27, 31
RPM = 1500.0  # pinion [rev/min]
TARGET_S = 3.0


def gear_signal(n: int, rng: np.random.Generator) -> np.ndarray:
    """Four channels of a modulated mesh signal with a pinion impact [g]."""
    t = np.arange(n) / FS
    fp = RPM / 60.0
    fg = fp * Z_PINION / Z_GEAR
    fm = Z_PINION * fp
    phase_m = 2 * np.pi * fm * t
    am = 1 + 0.1 * np.cos(2 * np.pi * fp * t) + 0.05 * np.cos(2 * np.pi * fg * t)
    mesh = am * (np.cos(phase_m) + 0.4 * np.cos(2 * phase_m + 0.3))
    impact = np.zeros(n)
    starts = (np.arange(0.0, DURATION, 1 / fp) * FS).astype(int)
    ring = np.exp(-800 * t[:200]) * np.sin(2 * np.pi * 6000 * t[:200])
    for s in starts[starts < n - 200]:
        impact[s : s + 200] += ring
    out = np.empty((N_CHANNELS, n))
    for c in range(N_CHANNELS):
        out[c] = (0.5 + 0.2 * c) * mesh + 0.3 * impact + 0.5 * rng.normal(size=n)
    return out


def write_recording(path: Path, seed: int = 0) -> int:
    """Write the benchmark CSV; return its size [bytes]."""
    n = int(DURATION * FS)
    rng = np.random.default_rng(seed)
    x = np.round(gear_signal(n, rng), 6)
    t = np.arange(n) / FS
    names = ["time [s]", *(f"a{k + 1} [g]" for k in range(N_CHANNELS))]
    table = pa.table([t, *x], names=[f"c{k}" for k in range(len(names))])
    with open(path, "wb") as fh:
        fh.write(
            f"# sample_rate_hz: {FS:g}\n# speed_rpm: {RPM:g}\n"
            f"# z_pinion: {Z_PINION}\n# z_gear: {Z_GEAR}\n{','.join(names)}\n".encode()
        )
        pa_csv.write_csv(table, fh, pa_csv.WriteOptions(include_header=False))
    return path.stat().st_size


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; exit status 1 if the median exceeds the target."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timed repetitions")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.csv"
        size = write_recording(path)
        print(
            f"file: {size / 1e6:.1f} MB, {DURATION:g} s x {N_CHANNELS} channels at "
            f"{FS:g} Hz ({int(DURATION * FS)} rows)"
        )
        rec = read_recording(path)  # warm-up (imports, caches)
        analyze_recording(rec, teeth=(Z_PINION, Z_GEAR), rpm=RPM)
        reads, analyses, totals = [], [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            rec = read_recording(path)
            t1 = time.perf_counter()
            result = analyze_recording(rec, teeth=(Z_PINION, Z_GEAR), rpm=RPM)
            t2 = time.perf_counter()
            reads.append(t1 - t0)
            analyses.append(t2 - t1)
            totals.append(t2 - t0)
    med = statistics.median
    print(f"read            median {med(reads):.3f} s  (min {min(reads):.3f})")
    print(f"analyze         median {med(analyses):.3f} s  (min {min(analyses):.3f})")
    print(
        f"read + analyze  median {med(totals):.3f} s  (min {min(totals):.3f}); "
        f"target <= {TARGET_S:g} s: {'met' if med(totals) <= TARGET_S else 'MISSED'}"
    )
    print(
        f"check: refined {result['rpm_refined']:.3f} rpm (true {RPM:g}), fault "
        f"frequency {result['fault_frequency_hz']:.3f} Hz (pinion {RPM / 60:g} Hz)"
    )
    return 0 if med(totals) <= TARGET_S else 1


if __name__ == "__main__":
    sys.exit(main())
