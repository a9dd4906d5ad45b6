"""Label rows of monitored machines for the detectability tests (real physics, tiny).

Each machine is one gear pair with its own manufacturing errors, supports,
flank surface and sensor path (drawn from the default plan's ranges), run
healthy at every speed x load cell several times (fresh seeds) and then with
a spall of each size level; a few independent runs (each its own machine)
come on top. The rows are those of a dataset's ``labels`` with a
``machine_id`` column, built with the dataset generator's own
:func:`synth.dataset.label_frame`.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from synth.dataset import Plan, RunSpec, SpallSize, label_frame
from synth.sensor import channels_for

__all__ = ["LEVELS", "monitored_labels"]

LEVELS = (
    SpallSize(width=2.0e-3, length=6e-3, depth=0.7e-3),
    SpallSize(width=4.0e-3, length=16e-3, depth=2.0e-3),  # Table 1
    SpallSize(width=8.0e-3, length=19e-3, depth=3.0e-3),
)


def _machine(rng):
    return {
        "pair_seed": int(rng.integers(0, 2**62)),
        "eccentricity_pinion": rng.uniform(4, 17) * 1e-6,
        "eccentricity_gear": rng.uniform(4, 17) * 1e-6,
        "pitch_error": rng.uniform(2, 8) * 1e-6,
        "support_stiffness_factor": float(
            np.exp(rng.uniform(np.log(0.8), np.log(1.25)))
        ),
        "support_damping_factor": rng.uniform(0.7, 1.5),
        "resonance_frequency": rng.uniform(2500, 4000),
        "resonance_damping": rng.uniform(0.03, 0.08),
        "backlash": rng.uniform(20, 75) * 1e-6,
        "te_amplitude": rng.uniform(5, 15) * 1e-6,
        "roughness": rng.uniform(0.4, 1.6) * 1e-6,
        "fractal_dimension": rng.uniform(1.1, 1.5),
    }


def monitored_labels(
    *,
    n_machines=2,
    healthy_repeats=3,
    speeds=(1500.0, 3000.0),
    loads=(120.0, 220.0),
    n_independent=2,
    duration=0.4,
    seed=0,
):
    """Label rows (a DataFrame) of monitored machines plus independent runs."""
    rng = np.random.default_rng([515, seed])
    plan = Plan(
        n_runs=1,
        duration=duration,
        speed_cells=speeds,
        load_cells=loads,
        spall_levels=LEVELS,
        severity_bins=(5e-9, 100e-9),
        severity_names=("small", "moderate", "severe"),
    )
    specs, machine_ids = [], []

    def add(m, mid, *, speed, load, level):
        common = {
            "run_id": len(specs),
            "seed": int(rng.integers(0, 2**62)),
            "duration": duration,
            "fs": 10_000.0,
            "speed_rpm": speed,
            "speed_profile": "constant",
            "speed_variation": 0.0,
            "speed_fluctuation_frequency": 1.0,
            "load_torque": load,
            "snr_db": 20.0,
            "speed_cell": speeds.index(speed),
            "load_cell": loads.index(load),
            **m,
        }
        if level is None:
            specs.append(RunSpec(spalled=False, **common))
        else:
            s = LEVELS[level]
            specs.append(
                RunSpec(
                    spalled=True,
                    spall_width=s.width,
                    spall_length=s.length,
                    spall_depth=s.depth,
                    spall_angle=math.radians(18.0),
                    spall_x_start=0.0655,
                    spall_tooth=0,
                    spall_level=level,
                    **common,
                )
            )
        machine_ids.append(mid)

    for mid in range(n_machines):
        m = _machine(rng)
        for _ in range(healthy_repeats):
            for v in speeds:
                for ld in loads:
                    add(m, mid, speed=v, load=ld, level=None)
        for level in range(len(LEVELS)):
            for v in speeds:
                add(m, mid, speed=v, load=loads[0], level=level)
    for k in range(n_independent):
        add(_machine(rng), -1, speed=speeds[k % len(speeds)], load=loads[0],
            level=None if k % 2 else k % len(LEVELS))  # fmt: skip
    lab = label_frame(specs, plan, channels_for("m/s^2"))
    lab["machine_id"] = machine_ids
    lab["status"] = "ok"
    return pd.DataFrame(lab)
