"""The benchmark protocol: every method on the same held-out runs, seed by seed.

For each held-out axis (:data:`AXES`) and seed, the split is
:func:`diagnose.models.runsplit.model_split` (the one ``gearspall train``
uses, so a model trained by the benchmark and a detector calibrated by it see
the same runs). Every method is fitted on the training side only:

* threshold detectors (:mod:`diagnose.bench.detectors`) on the *healthy
  training runs* (:func:`healthy_fit_ids`);
* models by :func:`diagnose.models.train_model` (training runs; validation
  runs for early stopping and calibration).

The test runs are then scored once per noise condition: as stored, re-noised
to each SNR level (:mod:`diagnose.bench.noise`; axis :attr:`BenchConfig.snr_axis`
only), and, for the perturbed-simulator set (:mod:`diagnose.bench.perturbed`),
every run of that other dataset. Each fit is recorded with the run ids it
read, for the leakage check (:mod:`diagnose.bench.leakage`).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from diagnose.bench.detectors import INDICATORS, ThresholdDetector, indicator_columns
from diagnose.bench.evidence import Evidence, compute_evidence
from diagnose.bench.noise import SNR_LEVELS, NoisyDataset
from diagnose.bench.scoring import detection_figures, sizing_figures

__all__ = ["AXES", "BenchConfig", "Fit", "healthy_fit_ids", "run_protocol"]

AXES = ("speed", "cell", "spall_size", "machine")
"""Held-out axes of the benchmark, each reported on its own."""


@dataclass(frozen=True, slots=True, kw_only=True)
class BenchConfig:
    """What the benchmark runs (``gearspall bench`` flags).

    Parameters
    ----------
    seeds : tuple of int
        Seeds of the splits' random parts and of every model's training.
    axes : tuple of str
        Held-out axes (:data:`AXES`).
    models : tuple of str
        Trained models (``rf``, ``hgb``, ``svm``, ``cnn``).
    snr_levels : tuple of float
        The SNR sweep [dB].
    snr_axis : str
        Axis whose test runs are re-noised (and whose models score the
        perturbed set).
    false_alarm : float
        False-alarm rate of the threshold detectors [-].
    epochs : int, optional
        Most CNN epochs.
    trees : int
        Random-forest trees.
    cnn_options, window : dict
        CNN settings (:func:`diagnose.models.train_model`).
    workers : int
        Worker processes for features [-].
    noise_seed : int
        Seed of the re-noising.
    """

    seeds: tuple[int, ...]
    axes: tuple[str, ...] = AXES
    models: tuple[str, ...] = ("rf", "hgb", "svm", "cnn")
    snr_levels: tuple[float, ...] = SNR_LEVELS
    snr_axis: str = "speed"
    false_alarm: float = 0.05
    epochs: int | None = None
    trees: int = 200
    cnn_options: dict[str, Any] = field(default_factory=dict)
    window: dict[str, Any] = field(default_factory=dict)
    workers: int = 2
    noise_seed: int = 0


@dataclass(frozen=True, slots=True)
class Fit:
    """One fitted method: the runs it read while fitting, and those it scored."""

    axis: str
    seed: int
    method: str
    fit_ids: NDArray[np.int64]
    test_ids: NDArray[np.int64]


def healthy_fit_ids(
    sets: dict[str, NDArray[np.int64]], labels: pd.DataFrame
) -> NDArray[np.int64]:
    """Return the runs a threshold detector is calibrated on: healthy training runs."""
    train = sets["train"]
    return train[~labels.loc[train, "spalled"].to_numpy(bool)]


def eval_sets(
    axis: str, sets: dict[str, NDArray[np.int64]], labels: pd.DataFrame
) -> dict[str, NDArray[np.int64]]:
    """Return the test runs reported, by group (``all``, interpolation, extrapolation).

    On held-out speeds and cells ``all`` is the runs on held-out cells (the
    held-out machines' records on training cells, ``machine_context``, are
    not a held-out condition and are left out); on held-out sizes each group
    is its spalled runs plus the healthy test runs.
    """
    test = sets["test"]
    interp = sets.get("test_interpolation", np.zeros(0, np.int64))
    extrap = sets.get("test_extrapolation", np.zeros(0, np.int64))
    if axis in ("speed", "cell"):
        out = {"all": np.union1d(interp, extrap)}
    else:
        out = {"all": test}
    if axis == "spall_size":
        healthy = test[~labels.loc[test, "spalled"].to_numpy(bool)]
        interp, extrap = np.union1d(interp, healthy), np.union1d(extrap, healthy)
    if axis in ("speed", "cell", "spall_size"):
        out |= {"interpolation": interp, "extrapolation": extrap}
    return {k: np.sort(v).astype(np.int64) for k, v in out.items() if v.size}


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


_Component = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]


class _Methods:
    """The methods fitted on one split: threshold detectors and trained models."""

    def __init__(
        self,
        ds: Any,
        ev: Evidence,
        sets: dict[str, NDArray[np.int64]],
        axis: str,
        seed: int,
        cfg: BenchConfig,
        models_dir: Path,
        progress: bool,
    ) -> None:
        lab = ds.labels
        self.fits: list[Fit] = []
        self.detectors: dict[str, tuple[ThresholdDetector, Callable[..., Any]]] = {}
        healthy = healthy_fit_ids(sets, lab)
        F, phys = ev.take(healthy)
        comps: dict[str, _Component] = {
            "physics": lambda F, P: P,
        }
        for ind in INDICATORS:
            cols = indicator_columns(ev.names, ind)
            comps[f"indicator:{ind}"] = lambda F, P, c=cols: F[:, c]
        # the rate the healthy training runs can calibrate: the stated one, or
        # 1/(n+1) when there are fewer than min_healthy_runs (recorded)
        self.false_alarm = max(cfg.false_alarm, 1.0 / (healthy.size + 1))
        if healthy.size < 2:
            raise ValueError(
                f"the {axis} split (seed {seed}) leaves {healthy.size} healthy "
                "training run(s); the threshold detectors need at least 2"
            )
        for name, comp in comps.items():
            det = ThresholdDetector(self.false_alarm).fit(comp(F, phys))
            self.detectors[name] = (det, comp)
            self.fits.append(Fit(axis, seed, name, healthy, sets["test"]))
        self.models: dict[str, Any] = {}
        from diagnose.models import load_model, train_model

        for m in cfg.models:
            d = models_dir / axis / f"{m}-seed{seed}"
            if not (d / "config.json").exists():
                _log(f"bench: training {m} on the {axis} split, seed {seed}")
                d.parent.mkdir(parents=True, exist_ok=True)
                kw: dict[str, Any] = {}
                if m == "cnn":
                    kw = {
                        "epochs": cfg.epochs,
                        "cnn_options": cfg.cnn_options,
                        "window": cfg.window,
                    }
                elif m == "rf":
                    kw = {"trees": cfg.trees}
                # one BLAS/OpenMP thread for the classical models: on a shared
                # 2-core machine histogram boosting ran 10x slower on two
                # (the CNN sets its own torch threads)
                with threadpool_limits(1 if m != "cnn" else None):
                    train_model(
                        ds.url,
                        model=m,
                        task="all",
                        out=d,
                        seed=seed,
                        split=axis,
                        progress=progress,
                        **kw,
                    )
            model = load_model(d)
            split = model.config["split"]
            if not np.array_equal(np.asarray(split["test"], np.int64), sets["test"]):
                raise ValueError(
                    f"{d}: the model was trained on another split than the "
                    f"benchmark's ({axis}, seed {seed}); delete it and rerun"
                )
            fit = np.union1d(
                np.asarray(split["train"]), np.asarray(split["validation"])
            )
            self.fits.append(Fit(axis, seed, m, fit.astype(np.int64), sets["test"]))
            self.models[m] = model

    def score(
        self, ds: Any, ids: NDArray[np.int64], ev: Evidence | None, source: Any = None
    ) -> dict[str, dict[str, Any]]:
        """Return every method's figures on runs ``ids`` of ``ds``."""
        lab = ds.labels.loc[ids]
        out: dict[str, dict[str, Any]] = {}
        assert ev is not None
        F, phys = ev.take(ids)
        for name, (det, comp) in self.detectors.items():
            c = comp(F, phys)
            stat = det.statistic(c)
            out[name] = detection_figures(lab, stat, stat > det.threshold)
        for m, model in self.models.items():
            if m == "cnn":
                pred = model.predict_dataset(source if source is not None else ds, ids)
            else:
                pred = model.predict_features(F)
            assert (
                pred.spall_probability is not None and pred.spall_detected is not None
            )
            row = detection_figures(
                lab, pred.spall_probability, pred.spall_detected, pred.spall_probability
            )
            size = sizing_figures(lab, pred)
            if size is not None:
                row["size"] = size
            out[m] = row
        return out


def _rows(
    base: dict[str, Any], figures: dict[str, dict[str, Any]]
) -> list[dict[str, Any]]:
    return [base | {"method": m} | f for m, f in figures.items()]


def run_protocol(
    ds: Any,
    cfg: BenchConfig,
    out: Path,
    *,
    perturbed: Any = None,
    progress: bool = False,
) -> tuple[list[dict[str, Any]], list[Fit], dict[str, Any]]:
    """Run every axis, seed, method and condition; return rows, fits and notes.

    Parameters
    ----------
    ds : synth.dataset.Dataset
    cfg : BenchConfig
    out : path
        Results directory (models under ``models/``, caches under ``cache/``).
    perturbed : synth.dataset.Dataset, optional
        The perturbed-simulator test set, scored by the ``snr_axis`` methods.
    """
    from diagnose.models.runsplit import model_split
    from diagnose.models.train import dataset_layout

    layout = dataset_layout(ds)
    lab = ds.labels
    usable = ds.usable().index.to_numpy(np.int64)
    cache = out / "cache"
    ev = compute_evidence(
        ds, usable, layout, cache, workers=cfg.workers, progress=progress
    )
    rows: list[dict[str, Any]] = []
    fits: list[Fit] = []
    notes: dict[str, Any] = {"skipped_axes": {}}
    pert_ev = None
    if perturbed is not None:
        pert_ids = perturbed.usable().index.to_numpy(np.int64)
        pert_ev = compute_evidence(
            perturbed, pert_ids, layout, cache, workers=cfg.workers, progress=progress
        )
    for axis in cfg.axes:
        for seed in cfg.seeds:
            try:
                sets = model_split(ds, axis, seed=seed)
            except ValueError as e:
                notes["skipped_axes"][axis] = str(e)
                _log(f"bench: axis {axis} skipped: {e}")
                break
            _log(
                f"bench: axis {axis}, seed {seed}: {sets['train'].size} train, "
                f"{sets['validation'].size} validation, {sets['test'].size} test runs"
            )
            methods = _Methods(ds, ev, sets, axis, seed, cfg, out / "models", progress)
            if methods.false_alarm > cfg.false_alarm:
                notes.setdefault("false_alarm", {})[f"{axis}, seed {seed}"] = (
                    f"{methods.false_alarm:.3f} (only "
                    f"{round(1 / methods.false_alarm) - 1} healthy training runs)"
                )
            fits += methods.fits
            groups = eval_sets(axis, sets, lab)
            for g, ids in groups.items():
                base = {"axis": axis, "seed": seed, "condition": "stored", "group": g}
                rows += _rows(base, methods.score(ds, ids, ev))
            if axis != cfg.snr_axis:
                continue
            ids = groups["all"]
            snr = lab.loc[ids, "snr_db"].to_numpy(np.float64)
            ids = ids[snr >= max(cfg.snr_levels)]
            notes["snr_runs"] = int(ids.size)
            for t in cfg.snr_levels:
                if not ids.size:
                    continue
                noisy = compute_evidence(
                    ds,
                    ids,
                    layout,
                    cache,
                    snr_db=t,
                    seed=cfg.noise_seed,
                    workers=cfg.workers,
                    progress=progress,
                )
                view = NoisyDataset(ds, t, layout["tach"], cfg.noise_seed)
                base = {
                    "axis": axis,
                    "seed": seed,
                    "condition": f"snr={t:g}",
                    "group": "all",
                }
                rows += _rows(base, methods.score(ds, ids, noisy, view))
            if perturbed is not None and pert_ev is not None:
                base = {
                    "axis": axis,
                    "seed": seed,
                    "condition": "perturbed",
                    "group": "all",
                }
                rows += _rows(base, methods.score(perturbed, pert_ev.run_ids, pert_ev))
    return rows, fits, notes
