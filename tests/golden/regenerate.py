"""Regenerate the golden regression files (the golden test tier).

Usage, from the project root::

    python tests/golden/regenerate.py            # all files except the fixed recording
    python tests/golden/regenerate.py --recording  # also re-simulate the recording

The files pin the code against itself (ROSS style): the mesh stiffness of the
paper pair healthy and with Table 1's spall, a short 600 rpm ``Response``, the
labels and signal hashes of a 4-run dataset, and the ``analyze`` JSON of a fixed
recording. ``tests/test_golden.py`` compares the code with them. A change that
alters a golden file is reviewed as a diff and committed on its own, with the
difference stated.

``platform.json`` records the machine the files were written on
(:func:`platform_fingerprint`): the response is bit-for-bit only on the same
CPU, C library and numerical libraries (libm and BLAS pick CPU-specific code
paths whose last-ulp differences the dynamics carry along), so the test is
exact there and within a stated tolerance elsewhere.
"""

from __future__ import annotations

import argparse
import gzip
import hashlib
import json
import math
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
RECORDING = HERE / "analyze_recording.csv.gz"

# Label columns that do not describe the physics of a run (time stamps, code
# identity) are left out of the golden label table.
VOLATILE_LABELS = ("started", "finished", "elapsed_s", "worker", "host")

RESPONSE_CHANNELS = (
    "time", "theta_p", "omega_p", "x_p", "y_p", "x_g", "y_g", "ax_p", "ay_p",
    "ax_g", "ay_g", "mesh_force", "friction_force", "dte", "stiffness",
)  # fmt: skip


def stiffness_golden() -> dict[str, Any]:
    """k(θ) of GearPair.paper(), healthy and with Spall.paper(), 100 samples/mesh."""
    from synth import GearPair, Spall, mesh_stiffness

    pair = GearPair.paper()
    out: dict[str, Any] = {}
    for name, spall in (("healthy", None), ("spalled", Spall.paper())):
        k = mesh_stiffness(pair, spall, samples_per_mesh=100)
        out[name] = {
            "mean": float(k.mean),
            "angle": k.angle.tolist(),
            "stiffness": k.stiffness.tolist(),
            "pairs_in_contact": k.pairs_in_contact.tolist(),
        }
    return out


def response_golden() -> dict[str, Any]:
    """A 0.1 s ``Response`` at 600 rpm with Table 1's spall, output at 10 kHz."""
    from synth import GearPair, Spall, simulate

    r = simulate(
        GearPair.paper(), Spall.paper(), speed_rpm=600, duration=0.1, fs=10_000
    )
    out: dict[str, Any] = {
        "k_mean": r.k_mean,
        "omega_n": r.omega_n,
        "omega": r.omega,
        "step": r.step,
        "decimation": r.decimation,
        "input_torque": r.input_torque,
    }
    out["channels"] = {c: getattr(r, c).tolist() for c in RESPONSE_CHANNELS}
    return out


def _jsonable(value: Any) -> Any:
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else repr(v)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if value is None or isinstance(value, (bool, int, str)):
        return value
    return str(value)


def dataset_golden() -> dict[str, Any]:
    """Labels and per-run signal hashes of a 4-run dataset, seed 3.

    The bundled ``incipient`` plan (the default plan until issue 15), pinned by
    name so that a change of the default does not move the golden file.
    """
    from synth import Plan, generate_dataset, open_dataset

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "ds"
        generate_dataset(out, Plan.bundled("incipient"), n=4, seed=3, workers=1)
        ds = open_dataset(out)
        labels = ds.labels
        runs = []
        for run_id, row in labels.iterrows():
            x = np.ascontiguousarray(ds.signal(run_id), dtype=np.float32)
            runs.append(
                {
                    "run_id": _jsonable(run_id),
                    "labels": {
                        str(c): _jsonable(v)
                        for c, v in row.items()
                        if c not in VOLATILE_LABELS
                    },
                    "signal_sha256": hashlib.sha256(x.tobytes()).hexdigest(),
                    "signal_rms": np.sqrt(np.mean(x.astype(np.float64) ** 2, axis=-1))
                    .round(12)
                    .tolist(),
                }
            )
        return {"channels": list(ds.channels), "fs": ds.fs, "runs": runs}


def write_recording() -> None:
    """Simulate the fixed recording: 1 s at 600 rpm, Table 1's spall, 10 kHz."""
    from synth import GearPair, Spall, simulate

    r = simulate(
        GearPair.paper(), Spall.paper(), speed_rpm=600, duration=1.0, fs=10_000
    )
    lines = [f"# {k}: {v}" for k, v in r.csv_metadata().items()]
    lines.append("time [s],y_p [m],ay_p [m/s^2]")
    data = np.column_stack([r.time, r.y_p, r.ay_p])
    with gzip.open(RECORDING, "wt", encoding="utf-8", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
        np.savetxt(fh, data, fmt="%.10g", delimiter=",")


def analyze_golden() -> dict[str, Any]:
    """``analyze_recording`` of the fixed recording, channel ay_p, 27/31 teeth."""
    from diagnose import analyze_recording, read_recording

    rec = read_recording(RECORDING)
    result = analyze_recording(rec, teeth=(27, 31), rpm=600, channel="ay_p")
    result["source"] = RECORDING.name  # not the absolute path of this checkout
    return json.loads(json.dumps(result, allow_nan=False))


def platform_fingerprint() -> dict[str, str]:
    """Return what decides the last bits of the results: CPU, C library, versions."""
    import platform
    from importlib.metadata import version

    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    out = {
        "machine": platform.machine(),
        "cpu": cpu,
        "libc": " ".join(platform.libc_ver()),
        "python": platform.python_version(),
    }
    for pkg in ("numpy", "scipy", "numba"):
        out[pkg] = version(pkg)
    return out


PLATFORM = HERE / "platform.json"
"""The fingerprint of the machine that wrote the golden files."""

GOLDEN = {
    "stiffness.json": stiffness_golden,
    "response.json": response_golden,
    "dataset.json": dataset_golden,
    "analyze.json": analyze_golden,
}


def main(argv: list[str] | None = None) -> int:
    """Regenerate the golden files."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--recording",
        action="store_true",
        help="also re-simulate the fixed recording that analyze.json reads",
    )
    parser.add_argument("names", nargs="*", help=f"subset of {sorted(GOLDEN)}")
    args = parser.parse_args(argv)
    if args.recording or not RECORDING.exists():
        write_recording()
        print(f"wrote {RECORDING.relative_to(Path.cwd())}")
    for name in args.names or GOLDEN:
        data = GOLDEN[name]()
        path = HERE / name
        path.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
        print(f"wrote {path.relative_to(Path.cwd())}")
    PLATFORM.write_text(json.dumps(platform_fingerprint(), indent=1) + "\n")
    print(f"wrote {PLATFORM.relative_to(Path.cwd())}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(HERE.parents[1]))
    sys.exit(main())
