"""Benchmark: ``diagnose.read_recording`` against ``pandas.read_csv(engine="pyarrow")``.

Writes a 60 s, 4-channel, 25.6 kHz recording CSV (gearspall format: a
``# sample_rate_hz`` line, a ``time [s]`` column, channels in g with six
decimals, as data-acquisition exports write them) into a temporary directory,
then times both readers on it, alternating, and prints the medians and their
ratio. The target (issue 5) is a ratio <= 1.5.

Run: ``python benchmarks/bench_io.py [--repeat 9] [--full-precision]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.csv as pa_csv

from diagnose import Recording, read_recording

FS = 25_600.0  # [Hz]
DURATION = 60.0  # [s]
N_CHANNELS = 4
TARGET_RATIO = 1.5


def write_recording(path: Path, *, full_precision: bool, seed: int = 0) -> int:
    """Write the benchmark CSV; return its size [bytes]."""
    n = int(DURATION * FS)
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS
    x = rng.normal(size=(N_CHANNELS, n))
    if not full_precision:
        x = np.round(x, 6)
    names = ["time [s]", *(f"a{k + 1} [g]" for k in range(N_CHANNELS))]
    table = pa.table([t, *x], names=[f"c{k}" for k in range(len(names))])
    with open(path, "wb") as fh:
        fh.write(f"# sample_rate_hz: {FS:g}\n{','.join(names)}\n".encode())
        pa_csv.write_csv(table, fh, pa_csv.WriteOptions(include_header=False))
    return path.stat().st_size


def wall_time(fn: Callable[[], object]) -> float:
    """Wall time [s] of one call of ``fn``."""
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=9, help="timed runs (>= 5)")
    parser.add_argument(
        "--full-precision",
        action="store_true",
        help="write shortest round-trip floats (17 digits) instead of 6 decimals",
    )
    args = parser.parse_args(argv)
    if args.repeat < 5:
        parser.error("--repeat must be >= 5")

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench_60s_4ch_25k6.csv"
        size = write_recording(path, full_precision=args.full_precision)
        print(
            f"file: {DURATION:g} s x {N_CHANNELS} ch x {FS / 1e3:g} kHz = "
            f"{int(DURATION * FS)} rows, {size / 1e6:.1f} MB"
        )

        def ours() -> Recording:
            return read_recording(path)

        def theirs() -> pd.DataFrame:
            return pd.read_csv(path, engine="pyarrow", skiprows=1)

        rec, df = ours(), theirs()  # warm the page cache and imports
        assert rec.data.shape == (N_CHANNELS, len(df))
        np.testing.assert_array_equal(rec.data, df.iloc[:, 1:].to_numpy().T)

        t_ours: list[float] = []
        t_pandas: list[float] = []
        for _ in range(args.repeat):  # alternate, so drifts hit both alike
            t_ours.append(wall_time(ours))
            t_pandas.append(wall_time(theirs))

    m_ours, m_pandas = statistics.median(t_ours), statistics.median(t_pandas)
    ratio = m_ours / m_pandas
    print(
        f"read_recording                    median {m_ours:.3f} s  "
        f"(min {min(t_ours):.3f}, max {max(t_ours):.3f}, n={len(t_ours)})"
    )
    print(
        f"pandas.read_csv(engine='pyarrow') median {m_pandas:.3f} s  "
        f"(min {min(t_pandas):.3f}, max {max(t_pandas):.3f}, n={len(t_pandas)})"
    )
    verdict = "ok" if ratio <= TARGET_RATIO else "TOO SLOW"
    print(f"ratio {ratio:.2f} (target <= {TARGET_RATIO}): {verdict}")
    return 0 if ratio <= TARGET_RATIO else 1


if __name__ == "__main__":
    sys.exit(main())
