"""The perturbed-simulator test set: the training plan with its variability moved out.

Real gearboxes differ from any simulator in their supports, their transfer
path to the sensor and their flank surfaces. The benchmark stands in for that
shift with a second dataset drawn from the training dataset's own plan with
those parameters drawn **outside** the training ranges (:data:`PERTURBATIONS`:
below or above, half each), everything else unchanged: the same pair, cells,
spall sizes and noise. No run of it is seen in training, and no parameter of
any method is chosen on it.

========================  ===================  ===============================
plan key                  benchmark plan       perturbed set
========================  ===================  ===============================
support stiffness factor  0.8 ... 1.25         0.6 ... 0.8 or 1.25 ... 1.6
support damping factor    0.7 ... 1.5          0.4 ... 0.7 or 1.5 ... 2.2
sensor resonance          2.5 ... 4 kHz        1.8 ... 2.5 or 4 ... 4.8 kHz
sensor damping ratio      0.03 ... 0.08        0.015 ... 0.03 or 0.08 ... 0.12
roughness                 0.4 ... 1.6 um       1.6 ... 2.4 um
fractal dimension         1.1 ... 1.5          1.5 ... 1.7
========================  ===================  ===============================

The friction model itself is not a plan parameter: the EHL friction
coefficient follows the roughness (``docs/physics.md``), so the roughness
shift moves friction outside the training range too.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

__all__ = ["PERTURBATIONS", "perturbed_dataset", "perturbed_plan"]


def _either(lo: tuple[float, float], hi: tuple[float, float], kind: str) -> dict:
    return {"mixture": [{kind: list(lo)}, {kind: list(hi)}], "weights": [0.5, 0.5]}


PERTURBATIONS: dict[tuple[str, str], dict[str, Any]] = {
    ("support", "stiffness_factor"): _either((0.6, 0.8), (1.25, 1.6), "log_uniform"),
    ("support", "damping_factor"): _either((0.4, 0.7), (1.5, 2.2), "uniform"),
    ("sensor", "resonance_hz"): _either((1800, 2500), (4000, 4800), "uniform"),
    ("sensor", "resonance_damping"): _either((0.015, 0.03), (0.08, 0.12), "uniform"),
    ("surface", "roughness_um"): {"uniform": [1.6, 2.4]},
    ("surface", "fractal_dimension"): {"uniform": [1.5, 1.7]},
}
"""Plan entries replaced in the perturbed set (section, key) -> distribution."""


def perturbed_plan(plan: dict[str, Any], n_runs: int, seed: int) -> dict[str, Any]:
    """Return the plan dict of the perturbed set (no monitored machines)."""
    p = copy.deepcopy(plan)
    for (section, key), dist in PERTURBATIONS.items():
        p.setdefault(section, {})[key] = copy.deepcopy(dist)
    p["n_runs"] = int(n_runs)
    p["seed"] = int(seed)
    p.pop("machines", None)
    if "severity" in p:  # class-size checks meant for a training plan, not a test set
        drop = ("min_runs", "max_ratio")
        p["severity"] = {k: v for k, v in p["severity"].items() if k not in drop}
    return p


def perturbed_dataset(
    dataset: Any, out: Path, *, n_runs: int, seed: int, workers: int, progress: bool
) -> Any | None:
    """Generate (or reuse) the perturbed set beside the results; None if impossible.

    Only a dataset made by the physics simulator can be perturbed (its plan
    names the physical parameters); for any other the benchmark says so.
    """
    from synth.dataset import Plan, generate_dataset, open_dataset

    if "PhysicsSimulator" not in str(dataset.manifest.get("simulator", "")):
        return None
    plan = Plan.from_dict(perturbed_plan(dataset.manifest["plan"], n_runs, seed))
    path = Path(out)
    if (path / "manifest.json").exists() or (path / "zarr.json").exists():
        try:
            ds = open_dataset(path)
            if ds.manifest.get("status") == "complete" and len(ds) == n_runs:
                return ds
        except (OSError, ValueError):
            pass
    generate_dataset(
        path, plan, seed=seed, workers=workers, overwrite=True, progress=progress
    )
    return open_dataset(path)
