"""Regenerate the example files of data/ (data/README.md says what each one is).

    python data/regenerate.py [--spectraquest DIR]

1. ``simulated_spall_600rpm.csv.gz``: GearPair.paper() with Spall.paper() (Table 1)
   at 600 rpm and 20 kW, 2 s at 10 kHz, written in the gearspall recording format
   (docs/conventions.md) with the channels time, y_p, ax_p, ay_p at 10 significant
   digits.
2. ``spectraquest/*.csv.gz``: the header and the first 38 400 rows of each of the six
   SpectraQuest recordings, byte for byte (only when ``--spectraquest`` names a
   directory holding the originals; default ``../shared/data/spectraquest``).
"""

from __future__ import annotations

import argparse
import gzip
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
EXCERPT_ROWS = 38_400
NAMES = [f"{c}30hz{load}.csv.gz" for c in "hb" for load in (0, 50, 90)]


def simulated(out: Path) -> None:
    """Write the simulated spalled recording."""
    from synth import GearPair, Spall, simulate

    r = simulate(
        GearPair.paper(), Spall.paper(), speed_rpm=600, duration=2.0, fs=10_000
    )
    lines = [f"# {k}: {v}" for k, v in r.csv_metadata().items()]
    lines.append("time [s],y_p [m],ax_p [m/s^2],ay_p [m/s^2]")
    data = np.column_stack([r.time, r.y_p, r.ax_p, r.ay_p])
    with gzip.GzipFile(out, "wb", mtime=0) as raw:
        raw.write(("\n".join(lines) + "\n").encode())
        np.savetxt(raw, data, fmt="%.10g", delimiter=",")
    print(f"wrote {out} ({out.stat().st_size // 1024} KiB)")


def excerpts(source: Path, out: Path) -> None:
    """Copy the header and the first EXCERPT_ROWS rows of each recording."""
    out.mkdir(exist_ok=True)
    for name in NAMES:
        with gzip.open(source / name, "rb") as fh:
            head = b"".join(fh.readline() for _ in range(EXCERPT_ROWS + 1))
        with gzip.GzipFile(out / name, "wb", compresslevel=9, mtime=0) as fh:
            fh.write(head)
        print(f"wrote {out / name} ({(out / name).stat().st_size // 1024} KiB)")


def main(argv: list[str] | None = None) -> int:
    """Write the files; return the exit status."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--spectraquest",
        type=Path,
        default=HERE.parents[1] / "shared" / "data" / "spectraquest",
        help="directory of the original SpectraQuest files",
    )
    a = p.parse_args(argv)
    simulated(HERE / "simulated_spall_600rpm.csv.gz")
    if all((a.spectraquest / n).is_file() for n in NAMES):
        excerpts(a.spectraquest, HERE / "spectraquest")
    else:
        print(f"originals not in {a.spectraquest}: the excerpts are left as they are")
    return 0


if __name__ == "__main__":
    sys.exit(main())
