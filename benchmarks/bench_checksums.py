"""Benchmark: the cost of the dataset checksums against the block write.

A block of the benchmark plan (8 runs x 5 channels x 22 000 samples, float32,
noise-like values so that zstd cannot shrink them much) is written with
:func:`synth.dataset.store.write_block` into a fresh dataset array, which
since issue 12 hashes the block (BLAKE2b-256 of its float32 bytes) and stats
its chunk. Measured, per block, median of ``--repeats``:

* ``digest``: :func:`synth.dataset.integrity.signals_digest` alone;
* ``write``: ``write_block`` (Zarr encode + atomic chunk write + record,
  digest included);
* ``verify``: reading the block back, decoding and hashing it (what
  ``gearspall dataset-info --verify`` does per block).

The ratio digest / write is the overhead the checksums add to writing.
Run: ``python benchmarks/bench_checksums.py [--repeats 30] [--block 8]``.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

import numpy as np
import zarr

from synth.dataset import store
from synth.dataset.integrity import signals_digest


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--block", type=int, default=8, help="runs per block")
    parser.add_argument("--samples", type=int, default=22_000)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    shape = (args.block, 5, args.samples)
    with tempfile.TemporaryDirectory() as tmp:
        loc = store.Location(tmp + "/ds")
        store.create_signals(
            loc,
            shape=(args.block * args.repeats, *shape[1:]),
            block_size=args.block,
            attributes={},
            manifest={"kind": store.MARKER},
        )
        t_digest, t_write, t_verify = [], [], []
        for b in range(args.repeats):
            data = rng.standard_normal(shape).astype(np.float32)
            t0 = time.perf_counter()
            signals_digest(data)
            t_digest.append(time.perf_counter() - t0)
            rec = {"run_id": list(range(b * args.block, (b + 1) * args.block))}
            t0 = time.perf_counter()
            store.write_block(loc, b, b * args.block, data, rec)
            t_write.append(time.perf_counter() - t0)
        array = zarr.open_array(loc.zarr_store(read_only=True), path=store.ARRAY)
        for b in range(args.repeats):
            t0 = time.perf_counter()
            signals_digest(np.asarray(array[b * args.block : (b + 1) * args.block]))
            t_verify.append(time.perf_counter() - t0)
    mb = np.prod(shape) * 4 / 1e6
    d, w, v = (statistics.median(t) for t in (t_digest, t_write, t_verify))
    print(f"block {shape} float32 = {mb:.2f} MB, median of {args.repeats}:")
    print(f"  digest  {d * 1e3:7.2f} ms  ({mb / d:6.0f} MB/s)")
    print(f"  write   {w * 1e3:7.2f} ms  (write_block, digest included)")
    print(f"  verify  {v * 1e3:7.2f} ms  (read + decode + digest)")
    print(f"  digest / write = {d / w:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
