"""A small physics-simulator dataset for the benchmark tests (about a minute to make).

The benchmark plan (synth/plans/benchmark.toml) shrunk: 40 independent runs
of 1 s at 10 kHz on a 4 x 2 speed-load grid, half of them healthy so that the
healthy training runs calibrate a 5 % false-alarm threshold, three spall
levels (Table 1's among them), and three monitored machines of 8 healthy and
3 spalled records.
"""

from __future__ import annotations

import copy
from pathlib import Path

from synth.dataset import Plan, generate_dataset

__all__ = ["bench_plan", "make_bench_dataset"]


def bench_plan() -> Plan:
    """Return the small benchmark plan."""
    d = copy.deepcopy(Plan.default().to_dict())
    d.update(n_runs=40, duration_s=1.0, healthy_fraction=0.5, block_size=8)
    d["cells"] = {"speed_rpm": [600, 1200, 1800, 2400], "load_torque_nm": [120, 400]}
    d["spall_levels"] = [
        {"width_mm": 2.0, "length_mm": 6.0, "depth_mm": 0.7},
        {"width_mm": 4.0, "length_mm": 16.0, "depth_mm": 2.0},
        {"width_mm": 8.0, "length_mm": 19.0, "depth_mm": 3.0},
    ]
    d["spall_sizes"] = {"between": 0.0, "weights": [1.0, 1.0, 1.0]}
    d["machines"] = dict(d["machines"], count=3, healthy_records=8, spalled_records=3)
    d.pop("severity", None)
    return Plan.from_dict(d)


def make_bench_dataset(path: Path, seed: int = 3) -> Path:
    """Generate the small benchmark dataset at ``path`` and return the path."""
    generate_dataset(path, bench_plan(), seed=seed, workers=2)
    return path
