"""``run_bench``: the benchmark's whole job, from a dataset directory to RESULTS.

The results are written only when everything has run: ``results.json`` and
``results.md`` first to temporary names, then renamed, so an interrupted run
never leaves a table that looks complete. Models and caches under
``RESULTS/models`` and ``RESULTS/cache`` are kept and reused by a rerun (a
model directory is complete or absent: :func:`diagnose.models.train_model`
writes it atomically).
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from diagnose.bench.goals import extra_goals, goals
from diagnose.bench.leakage import LeakageError, check_leakage
from diagnose.bench.protocol import AXES, BenchConfig, run_protocol
from diagnose.bench.results import figures, markdown, summarise

__all__ = ["QUICK", "run_bench"]

QUICK: dict[str, Any] = {
    "seeds": 2,
    "epochs": 2,
    "trees": 50,
    "cnn_options": {"windows_per_run": 4, "patience": 2, "batch_size": 32},
    "perturbed_runs": 24,
    "snr_levels": (-4.0, 0.0, 10.0),
    "false_alarm": 0.1,
    "models": ("rf", "cnn"),
}
"""What ``--quick`` changes (CI size): seeds (unless given), epochs, trees, sizes."""


def _json(v: Any) -> Any:
    if isinstance(v, dict):
        return {str(k): _json(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_json(x) for x in v]
    if isinstance(v, np.ndarray):
        return _json(v.tolist())
    if isinstance(v, float | np.floating):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, np.integer | np.bool_):
        return v.item()
    return v


def _write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def _ranges(labels: Any) -> dict[str, float]:
    from diagnose.models.tasks import size_from_model, size_target

    t = size_from_model(size_target(labels))
    t = t[np.isfinite(t).all(axis=1)]
    names = ("width", "length", "depth", "volume")
    if not t.size:
        return dict.fromkeys(names, math.nan)
    return {n: float(np.ptp(t[:, j])) for j, n in enumerate(names)}


def _volume_points(ds: Any, out: Path, axis: str, seed: int) -> Any:
    from diagnose.bench.evidence import compute_evidence
    from diagnose.models import load_model
    from diagnose.models.tasks import size_from_model, size_target
    from diagnose.models.train import dataset_layout

    d = out / "models" / axis / f"rf-seed{seed}"
    if not (d / "config.json").exists():
        return None
    model = load_model(d)
    ids = np.asarray(model.config["split"]["test"], np.int64)
    lab = ds.labels.loc[ids]
    keep = lab["spalled"].to_numpy(bool)
    ids = ids[keep]
    if not ids.size:
        return None
    ev = compute_evidence(ds, ids, dataset_layout(ds), out / "cache", workers=1)
    pred = model.predict_features(ev.take(ids)[0])
    true = size_from_model(size_target(ds.labels.loc[ids]))[:, 3]
    return true, pred.size[:, 3]


def _perturbed_set(
    ds: Any, res: Path, n_runs: int, cfg: BenchConfig, progress: bool
) -> tuple[Any, str]:
    """Return the perturbed-simulator test set (or None) and its note."""
    from diagnose.bench.perturbed import perturbed_dataset

    pert = perturbed_dataset(
        ds,
        res / "perturbed_data",
        n_runs=n_runs,
        seed=int(ds.manifest.get("seed") or 0) + 10_007,
        workers=cfg.workers,
        progress=progress,
    )
    note = (
        "Not evaluated: the dataset was not made by the physics simulator."
        if pert is None
        else f"{len(pert.usable())} runs of the training plan with supports, "
        "transfer path and flank surface drawn outside the training ranges "
        "(`diagnose/bench/perturbed.py`), scored by the "
        f"{cfg.snr_axis}-axis methods, thresholds and models as trained."
    )
    return pert, note


def _provenance(ds: Any, cfg: BenchConfig, quick: bool, command: str) -> dict:
    """Return what results.json records of the run: command, config, data, versions."""
    from diagnose.models.config import manifest_hash, package_versions

    return {
        "command": command,
        "config": {
            "seeds": list(cfg.seeds),
            "quick": quick,
            "axes": list(cfg.axes),
            "models": list(cfg.models),
            "snr_levels": list(cfg.snr_levels),
            "snr_axis": cfg.snr_axis,
            "false_alarm": cfg.false_alarm,
            "epochs": cfg.epochs,
            "trees": cfg.trees,
            "noise_seed": cfg.noise_seed,
        },
        "dataset": {
            "url": str(ds.url),
            "manifest_sha256": manifest_hash(ds.manifest),
            "n_runs": len(ds),
            "n_usable": len(ds.usable()),
            "seed": ds.manifest.get("seed"),
        },
        "versions": package_versions(
            ("numpy", "scipy", "scikit-learn", "pandas", "zarr", "torch", "gearspall")
        ),
    }


def run_bench(
    data: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    seeds: int | Sequence[int] | None = None,
    quick: bool = False,
    axes: Sequence[str] = AXES,
    models: Sequence[str] | None = None,
    workers: int = 2,
    perturbed: bool = True,
    real: str | os.PathLike[str] | None = None,
    command: str = "",
    progress: bool = False,
) -> dict[str, Any]:
    """Run the benchmark on a dataset and write RESULTS.

    Parameters
    ----------
    data : path
        Dataset directory (``gearspall dataset``).
    out : path
        Results directory (created).
    seeds : int or sequence of int, optional
        Number of seeds (0, 1, ...) or the seeds; default 5 (2 with ``quick``).
        The protocol asks for at least 5.
    quick : bool, default False
        CI size (:data:`QUICK`).
    axes : sequence of str
        Held-out axes (:data:`~diagnose.bench.protocol.AXES`).
    models : sequence of str, optional
        Models trained (``rf``, ``hgb``, ``svm``, ``cnn``); default all four
        (``rf`` and ``cnn`` with ``quick``).
    workers : int, default 2
        Worker processes [-].
    perturbed : bool, default True
        Generate and score the perturbed-simulator set.
    real : path, optional
        Directory of the SpectraQuest recordings (``data/spectraquest``).
    command : str
        The command line, recorded in the results.
    progress : bool, default False
        Progress bars.

    Returns
    -------
    dict
        What ``results.json`` holds.

    Raises
    ------
    LeakageError
        A method was scored on runs or machines it read while fitting (the
        results are written first, marked).
    """
    from synth.dataset import open_dataset

    started = time.perf_counter()
    if seeds is None:
        seeds = QUICK["seeds"] if quick else 5
    seed_list = tuple(range(seeds)) if isinstance(seeds, int) else tuple(seeds)
    if not seed_list or any(int(s) < 0 for s in seed_list):
        raise ValueError(f"--seeds must be >= 1, got {seeds!r}")
    bad = [a for a in axes if a not in AXES]
    if bad:
        raise ValueError(f"unknown axis {bad[0]!r}; choose from {', '.join(AXES)}")
    if real is not None:  # before any work: a wrong folder would be found at the end
        from diagnose.bench.real import check_directory

        check_directory(Path(real))
    if not Path(data).exists():
        raise OSError(f"--data {data}: no such dataset directory")
    ds = open_dataset(data)
    res = Path(out)
    res.mkdir(parents=True, exist_ok=True)
    q = QUICK if quick else {}
    if models is None:
        models = q.get("models", ("rf", "hgb", "svm", "cnn"))
    cfg = BenchConfig(
        seeds=seed_list,
        axes=tuple(axes),
        models=tuple(models),
        epochs=q.get("epochs"),
        trees=q.get("trees", 200),
        cnn_options=q.get("cnn_options", {}),
        workers=workers,
        **({k: q[k] for k in ("snr_levels", "false_alarm")} if quick else {}),
    )
    if len(seed_list) < 5:
        print(
            f"bench: {len(seed_list)} seed(s); the protocol asks for >= 5",
            file=sys.stderr,
        )
    notes: dict[str, Any] = {}
    pert = None
    if perturbed:
        pert, notes["perturbed"] = _perturbed_set(
            ds, res, q.get("perturbed_runs", 96), cfg, progress
        )
    rows, fits, pnotes = run_protocol(ds, cfg, res, perturbed=pert, progress=progress)
    notes |= pnotes
    leakage = check_leakage(fits, ds.labels)
    summary = summarise(rows)
    result = _provenance(ds, cfg, quick, command) | {
        "notes": notes,
        "leakage": leakage,
    }
    if "machine" in cfg.axes:
        from diagnose.bench.monitored import monitored_rows, monitored_section

        print("bench: monitored machines against their own history", file=sys.stderr)
        mon = monitored_rows(ds, seed_list, cfg.false_alarm)
        result["monitored"] = monitored_section(mon, cfg.false_alarm)
    if real is not None:
        from diagnose.bench.real import real_recordings

        result["real"] = real_recordings(Path(real), res, cfg)
    result["goals"] = goals(summary, cfg.snr_axis, _ranges(ds.usable()))
    result["goals"] += extra_goals(result)
    result["rows"] = rows
    result["summary"] = summary.to_dict(orient="records")
    vol = None
    if "rf" in cfg.models and cfg.snr_axis in cfg.axes:
        vol = _volume_points(ds, res, cfg.snr_axis, seed_list[0])
    result["figures"] = figures(result, summary, res, vol)
    result["elapsed_s"] = time.perf_counter() - started
    result["machine"] = {"cpus": os.cpu_count(), "load_average": os.getloadavg()}
    _write(res / "results.json", json.dumps(_json(result), indent=1) + "\n")
    _write(res / "results.md", markdown(result, summary))
    if not all(r["ok"] for r in leakage):
        raise LeakageError(
            f"leakage: {sum(not r['ok'] for r in leakage)} fit(s) read runs or "
            f"machines they were scored on (see {res / 'results.md'})"
        )
    return result
