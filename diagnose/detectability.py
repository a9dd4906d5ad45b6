r"""The detectability map: where a detector can see the spall, and why not elsewhere.

For every run of a dataset (only its label rows are used: every run is
simulated again, :mod:`diagnose.twins`), the map measures

* **twin-run component powers** of each spalled run: the spall's component
  ``s - h`` (the run minus its noise-free healthy twin) against the signal
  (raw record), against the healthy synchronous difference signal of the
  same machine (what a fleet detector must see past: manufacturing errors),
  against what is left of the healthy twin after the machine's own healthy
  references are fitted away (what a monitored detector must see past), and
  against the sensor noise left in the TSA difference signal at 0 dB SNR;
* **true-positive rates at a stated false-alarm rate** (default 5 %) in two
  regimes, with noise added afterwards in each SNR band (``draws`` draws per
  run and band, the SNR uniform within the band):

  - *fleet*: :class:`~diagnose.baseline.PhysicsDetector`'s statistics
    (``localisation`` and ``sidebands``, order-tracked, every accelerometer),
    threshold from the healthy runs of the **other** machines in the same
    speed band and SNR band (leave one machine out);
  - *monitored*: the statistic of :mod:`diagnose.monitoring` against the
    machine's own healthy references, threshold from the **same** machine's
    healthy runs (leave-one-out scores), per SNR band.

Each threshold comes from :func:`diagnose.thresholds.calibrate` (order
statistic of the largest standardised channel score) and is refused, and its
cell left empty, with fewer healthy runs than the rate needs. The realised
false-alarm rate is measured on held-out healthy runs (a machine's own runs,
each left out of its threshold in turn) and reported beside every TPR.

Cells are size bins (the plan's spall levels, or its severity classes) ×
speed bands (the plan's speed cells, or six log-spaced bands) × SNR bands.
:func:`detectability_map` returns tidy tables; :mod:`diagnose.detectability_report`
writes them as Markdown, JSON and a heat map. Method and results:
``docs/detectability.md``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from diagnose.baseline import STATISTICS, track_shafts, tracked_scores
from diagnose.localisation import baseline_residual
from diagnose.monitoring import (
    HistoryScores,
    MachineHistory,
    calibrate_machine,
    common_orders,
    history_scores,
    monitored_score,
    reference_indices,
)
from diagnose.synchronous import Revolutions, synchronous_signals
from diagnose.thresholds import calibrate, min_healthy_runs
from diagnose.twins import clean_signals, noise_sigma, noisy_revolutions

__all__ = [
    "REGIMES",
    "SNR_BANDS",
    "Bins",
    "DetectabilityMap",
    "MapConfig",
    "RunOutcome",
    "detectability_map",
    "machine_ids",
    "size_bins",
    "speed_bands",
]

#: Default SNR bands [dB]: plant levels, then harsher, down to the protocol's -4 dB.
SNR_BANDS: tuple[tuple[float, float], ...] = (
    (20.0, 40.0),
    (10.0, 20.0),
    (0.0, 10.0),
    (-4.0, 0.0),
)

REGIMES = ("fleet", "monitored")

# Residual power (relative) below which a reference equals the healthy twin.
_IDENTICAL = 1e-12


@dataclass(frozen=True, slots=True, kw_only=True)
class MapConfig:
    """What the map computes (SI units; SNR in dB).

    Parameters
    ----------
    z_pinion, z_gear : int
        Tooth counts [-].
    snr_bands : tuple of (float, float)
        SNR bands [dB]; noise is drawn uniformly inside each.
    draws : int
        Noise draws per run and band [-].
    false_alarm : float
        Rate every threshold is set for [-].
    regimes : tuple of str
        Subset of ``("fleet", "monitored")``.
    seed : int
        Master seed of the noise: run ``r``, draw ``k`` uses
        ``default_rng([seed, r, k])``.
    n_references, speed_tolerance : int, float
        Monitored references (:func:`diagnose.monitoring.reference_indices`).
    accelerometers : int
        Rows of the stored signals that are accelerometers (the tach is the
        next one) [-].
    """

    z_pinion: int = 27
    z_gear: int = 31
    snr_bands: tuple[tuple[float, float], ...] = SNR_BANDS
    draws: int = 3
    false_alarm: float = 0.05
    regimes: tuple[str, ...] = REGIMES
    seed: int = 0
    n_references: int = 3
    speed_tolerance: float = 0.1
    accelerometers: int = 4

    def __post_init__(self) -> None:
        bad = [r for r in self.regimes if r not in REGIMES]
        if bad or not self.regimes:
            raise ValueError(
                f"regimes must be a non-empty subset of {REGIMES}, got {self.regimes}"
            )
        if not (isinstance(self.draws, int) and self.draws >= 1):
            raise ValueError(f"draws must be an integer >= 1, got {self.draws!r}")
        for lo, hi in self.snr_bands:
            if not lo < hi:
                raise ValueError(
                    f"an SNR band must be (low, high) with low < high, got ({lo}, {hi})"
                )
        min_healthy_runs(self.false_alarm)  # validates the rate


@dataclass(slots=True)
class RunOutcome:
    """Everything the map needs of one run (computed in a worker).

    Attributes
    ----------
    run_id : int
    rpm : float
        Mean pinion speed from the tach [rpm].
    scores : dict of str to ndarray, shape (draws, bands, n_channels, 2)
        Fleet statistics (:data:`diagnose.baseline.STATISTICS`) of each noise
        draw in each band [dB].
    difference : ndarray or None, shape (draws, bands, n_channels, spr), float32
        Noisy pinion TSA difference signals (monitored regime; None when not
        needed).
    clean_difference : ndarray, shape (n_channels, spr)
        Noise-free pinion TSA difference signal [unit].
    twin_difference : ndarray or None
        That of the healthy twin (spalled runs).
    powers : dict of str to float
        Twin component powers [dB] (spalled runs).
    noise_power_0db : ndarray, shape (n_channels,)
        Mean square of the noise in the TSA difference signal at 0 dB SNR
        [unit^2] (mean over draws).
    """

    run_id: int
    rpm: float
    scores: dict[str, NDArray[np.float64]]
    difference: NDArray[np.float32] | None
    clean_difference: NDArray[np.float64]
    twin_difference: NDArray[np.float64] | None
    powers: dict[str, float] = field(default_factory=dict)
    noise_power_0db: NDArray[np.float64] | None = None


def _db(x: float | NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(10.0 * np.log10(np.maximum(x, 1e-300)))


def _median_db(num: NDArray[np.float64], den: NDArray[np.float64]) -> float:
    """Median over channels of 10 log10(num / den)."""
    return float(np.median(_db(num / np.maximum(den, 1e-300))))


def _difference(revs: Revolutions, z: int) -> NDArray[np.float64]:
    return synchronous_signals(revs.revs, n_teeth=z).difference


def run_outcome(
    row: Mapping[str, Any], config: MapConfig, *, keep_difference: bool
) -> RunOutcome:
    """Simulate one run noise-free (and its healthy twin), add noise, score it.

    Parameters
    ----------
    row : mapping
        The run's label row.
    config : MapConfig
    keep_difference : bool
        Keep the noisy difference signals (for the monitored regime).

    Returns
    -------
    RunOutcome
    """
    zp, zg, n_acc = config.z_pinion, config.z_gear, config.accelerometers
    sig = clean_signals(row)
    acc, tach = sig[:n_acc], sig[n_acc]
    need_loc = "fleet" in config.regimes
    pin, gear = track_shafts(
        acc, tach, float(row["fs"]), z_pinion=zp, z_gear=zg, gear=need_loc
    )
    d_clean = _difference(pin, zp)
    run_id = int(row["run_id"])
    stats = STATISTICS if need_loc else ()
    n_b = len(config.snr_bands)
    scores = {s: np.empty((config.draws, n_b, n_acc, 2)) for s in stats}
    diff = (
        np.empty((config.draws, n_b, n_acc, d_clean.shape[-1]), dtype=np.float32)
        if keep_difference
        else None
    )
    noise0 = np.zeros(n_acc)
    sigma0 = noise_sigma(acc, 0.0)
    for k in range(config.draws):
        rng = np.random.default_rng([config.seed, run_id, k])
        unit = rng.standard_normal(acc.shape)
        u_pin, u_gear = track_shafts(
            unit, tach, float(row["fs"]), z_pinion=zp, z_gear=zg, gear=need_loc
        )
        d_unit = _difference(u_pin, zp)
        noise0 += sigma0**2 * np.mean(d_unit**2, axis=-1) / config.draws
        for b, (lo, hi) in enumerate(config.snr_bands):
            sigma = noise_sigma(acc, rng.uniform(lo, hi))
            if diff is not None:
                diff[k, b] = d_clean + sigma[:, None] * d_unit
            if not stats:
                continue
            p = noisy_revolutions(pin, u_pin, sigma)
            g = noisy_revolutions(gear, u_gear, sigma) if gear is not None else None
            for s in stats:
                scores[s][k, b] = tracked_scores(
                    p, g, statistic=s, z_pinion=zp, z_gear=zg
                )
    out = RunOutcome(
        run_id, pin.rpm, scores, diff, d_clean, None, noise_power_0db=noise0
    )
    if bool(row["spalled"]):
        twin = clean_signals(row, spall=False)
        t_pin, _ = track_shafts(
            twin[:n_acc],
            twin[n_acc],
            float(row["fs"]),
            z_pinion=zp,
            z_gear=zg,
            gear=False,
        )
        d_twin = _difference(t_pin, zp)
        comp = d_clean - d_twin
        raw = acc - twin[:n_acc]
        out.twin_difference = d_twin
        out.powers = {
            "spall_vs_signal_db": _median_db(
                np.mean(raw**2, -1), np.mean(twin[:n_acc] ** 2, -1)
            ),
            "spall_vs_healthy_d_db": _median_db(
                np.mean(comp**2, -1), np.mean(d_twin**2, -1)
            ),
            "spall_vs_noise_0db_db": _median_db(np.mean(comp**2, -1), noise0),
        }
    return out


# --------------------------------------------------------------------------- #
# What each run is: its machine, size bin and speed band
# --------------------------------------------------------------------------- #
def machine_ids(labels: pd.DataFrame) -> NDArray[np.int64]:
    """Machine of each run: ``machine_id`` if the labels have it, else the progression.

    Independent runs (``machine_id`` or ``progression`` -1) are each their own
    machine and get a unique negative id ``-(run_id + 1)``.
    """
    col = "machine_id" if "machine_id" in labels else "progression"
    ids = labels[col].to_numpy(dtype=np.int64).copy()
    own = ids < 0
    ids[own] = -(labels["run_id"].to_numpy(dtype=np.int64)[own] + 1)
    return ids


@dataclass(frozen=True, slots=True)
class Bins:
    """Labels of a binning and each run's bin (-1: healthy / none)."""

    names: tuple[str, ...]
    index: NDArray[np.int64]
    values: tuple[float, ...] = ()


def size_bins(labels: pd.DataFrame) -> Bins:
    """Size bin of each spalled run: the plan's spall levels, else its severity classes.

    With spall levels (``spall_level >= 0`` on some runs), each level's volume
    is the median removed volume of its runs, and every spalled run falls in
    the level nearest in log volume (runs between levels too); bins are named
    ``L{k} w x l x h mm (V mm^3)``. Without levels, the severity classes.
    """
    spalled = labels["spalled"].to_numpy(dtype=bool)
    vol = labels["removed_volume"].to_numpy(dtype=np.float64)
    index = np.full(len(labels), -1, dtype=np.int64)
    levels = labels["spall_level"].to_numpy(dtype=np.int64)
    if np.any(levels >= 0):
        ks = sorted(set(levels[levels >= 0].tolist()))
        lv = np.array([np.median(vol[levels == k]) for k in ks])
        names = []
        for k, v in zip(ks, lv, strict=True):
            r = labels[levels == k].iloc[0]
            names.append(
                f"L{k + 1} {r.spall_width * 1e3:g}x{r.spall_length * 1e3:g}x"
                f"{r.spall_depth * 1e3:g} mm ({v * 1e9:.3g} mm3)"
            )
        near = np.argmin(
            np.abs(np.log(vol[spalled, None]) - np.log(lv[None, :])), axis=1
        )
        index[spalled] = near
        return Bins(tuple(names), index, tuple(float(v) for v in lv))
    sev = labels["severity"].to_numpy(dtype=np.int64)
    names_by = dict(zip(sev, labels["severity_name"], strict=True))
    ks = sorted(k for k in names_by if k > 0)
    for j, k in enumerate(ks):
        index[sev == k] = j
    return Bins(tuple(str(names_by[k]) for k in ks), index)


def speed_bands(labels: pd.DataFrame) -> Bins:
    """Speed band of each run: the plan's speed cells, else six log-spaced bands."""
    rpm = labels["speed_rpm"].to_numpy(dtype=np.float64)
    cells = labels["speed_cell"].to_numpy(dtype=np.int64)
    if np.all(cells >= 0):
        values = sorted(set(rpm.tolist()))
        index = np.searchsorted(values, rpm)
        return Bins(
            tuple(f"{v:g}" for v in values), index.astype(np.int64), tuple(values)
        )
    edges = np.geomspace(rpm.min(), rpm.max() * (1 + 1e-9), 7)
    index = np.clip(np.searchsorted(edges, rpm, side="right") - 1, 0, 5)
    names = tuple(f"{edges[j]:.0f}-{edges[j + 1]:.0f}" for j in range(6))
    return Bins(names, index.astype(np.int64), tuple(np.sqrt(edges[:-1] * edges[1:])))


# --------------------------------------------------------------------------- #
# The regimes
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, slots=True)
class DetectabilityMap:
    """Result of :func:`detectability_map`.

    Attributes
    ----------
    rates : pandas.DataFrame
        One row per regime/statistic × SNR band × speed band × size bin (-1:
        healthy): ``hits``, ``n`` (run-draws), ``n_runs``, ``rate``.
    powers : pandas.DataFrame
        One row per spalled run: its bins and twin component powers [dB].
    sizes, speeds : Bins
    config : MapConfig
    notes : list of str
        Cells left empty and why.
    """

    rates: pd.DataFrame
    powers: pd.DataFrame
    sizes: Bins
    speeds: Bins
    config: MapConfig
    notes: list[str]


def _fleet_rates(
    outcomes: Sequence[RunOutcome],
    machines: NDArray[np.int64],
    spalled: NDArray[np.bool_],
    size: NDArray[np.int64],
    speed: NDArray[np.int64],
    config: MapConfig,
    notes: list[str],
) -> list[dict[str, Any]]:
    """Rates with thresholds from the other machines' healthy runs, per cell.

    The null scores of each threshold are every draw of every healthy run of
    the other machines in the speed band; each machine counts once
    (``groups``), since a fresh machine, not a fresh run, is what the fleet
    threshold must hold for.
    """
    rows: list[dict[str, Any]] = []
    need = min_healthy_runs(config.false_alarm)
    for stat in STATISTICS:
        for b in range(len(config.snr_bands)):
            for g in np.unique(speed):
                in_g = np.flatnonzero(speed == g)
                healthy = in_g[~spalled[in_g]]
                by_machine: dict[int, Any] = {}
                for i in in_g:
                    m = int(machines[i])
                    if m not in by_machine:
                        null_runs = healthy[machines[healthy] != m]
                        if np.unique(machines[null_runs]).size < need:
                            by_machine[m] = None
                            continue
                        null = np.concatenate(
                            [outcomes[j].scores[stat][:, b] for j in null_runs]
                        )
                        groups = np.repeat(machines[null_runs], config.draws)
                        by_machine[m] = calibrate(
                            null, false_alarm=config.false_alarm, groups=groups
                        )
                    cal = by_machine[m]
                    if cal is None:
                        continue
                    hits = cal.exceedance(outcomes[i].scores[stat][:, b]) > 0
                    rows.append(_rate_row(f"fleet:{stat}", b, g, size[i], i, hits))
                if b == 0 and any(v is None for v in by_machine.values()):
                    notes.append(
                        f"fleet:{stat}, speed band {g}: fewer than {need} other "
                        f"machines with healthy runs for some runs; those left out"
                    )
    return rows


def _rate_row(
    regime: str, band: int, speed: int, size: int, run: int, hits: NDArray[np.bool_]
) -> dict[str, Any]:
    return {
        "regime": regime,
        "band": int(band),
        "speed": int(speed),
        "size": int(size),
        "run": int(run),
        "hits": int(np.sum(hits)),
        "n": int(np.size(hits)),
    }


def _noisy_d(o: RunOutcome, k: int, b: int) -> NDArray[np.float64]:
    """Noisy pinion difference signals of draw ``k`` in band ``b``."""
    if o.difference is None:
        raise ValueError(f"run {o.run_id} kept no difference signals")
    return np.asarray(o.difference[k, b], dtype=np.float64)


def _monitored_rates(
    outcomes: Sequence[RunOutcome],
    machines: NDArray[np.int64],
    spalled: NDArray[np.bool_],
    size: NDArray[np.int64],
    speed: NDArray[np.int64],
    config: MapConfig,
    notes: list[str],
) -> list[dict[str, Any]]:
    """Rates with each machine's own references and threshold.

    Per SNR band and noise draw, the machine's healthy runs (each with its
    own noise) form its history; their leave-one-out scores over all draws
    set its threshold (each run counting once). Spalled runs are scored
    against the history of the same draw; the false-alarm rate is that of
    each healthy run against the threshold of the *other* runs.
    """
    rows: list[dict[str, Any]] = []
    need = min_healthy_runs(config.false_alarm)
    opts = {
        "n_teeth": config.z_pinion,
        "n_references": config.n_references,
        "speed_tolerance": config.speed_tolerance,
    }
    for m in np.unique(machines[machines >= 0]):
        own = np.flatnonzero(machines == m)
        healthy, faulty = own[~spalled[own]], own[spalled[own]]
        rpm = np.array([outcomes[j].rpm for j in healthy])
        for b in range(len(config.snr_bands)):
            hist = [
                MachineHistory(
                    tuple(_noisy_d(outcomes[j], k, b) for j in healthy),
                    rpm,
                )
                for k in range(config.draws)
            ]
            null = HistoryScores.concatenate([history_scores(h, **opts) for h in hist])
            try:
                cal = calibrate_machine(
                    null, false_alarm=config.false_alarm,
                    speed_tolerance=config.speed_tolerance,
                )  # fmt: skip
            except ValueError:
                if b == 0:
                    notes.append(
                        f"monitored: machine {m} has {np.unique(null.run).size} "
                        f"healthy runs with a same-speed reference, fewer than "
                        f"{need}; not evaluated"
                    )
                continue
            for i in faulty:
                hits = []
                for k in range(config.draws):
                    d = _noisy_d(outcomes[i], k, b)
                    s = monitored_score(d, outcomes[i].rpm, hist[k], **opts)
                    e = (
                        cal.exceedance(s, outcomes[i].rpm)
                        if s is not None
                        else [np.nan]
                    )
                    if np.isfinite(e[0]):
                        hits.append(bool(e[0] > 0))
                if hits:
                    rows.append(
                        _rate_row(
                            "monitored:peak", b, speed[i], size[i], i, np.array(hits)
                        )
                    )
            for jj in np.unique(null.run):  # each healthy run left out in turn
                try:
                    cal_j = calibrate_machine(
                        null.without(int(jj)), false_alarm=config.false_alarm,
                        speed_tolerance=config.speed_tolerance,
                    )  # fmt: skip
                except ValueError:
                    continue
                mine = null.run == jj
                e = cal_j.exceedance(null.scores[mine], null.rpm[mine])
                e = e[np.isfinite(e)]
                if e.size:
                    j = healthy[jj]
                    rows.append(_rate_row("monitored:peak", b, speed[j], -1, j, e > 0))
    return rows


def _monitored_mismatch(
    outcomes: Sequence[RunOutcome],
    machines: NDArray[np.int64],
    spalled: NDArray[np.bool_],
    config: MapConfig,
) -> dict[int, float]:
    """Spall component vs the healthy twin's residual after the machine's references."""
    out: dict[int, float] = {}
    for i in np.flatnonzero(spalled & (machines >= 0)):
        own = np.flatnonzero((machines == machines[i]) & ~spalled)
        if own.size == 0:
            continue
        o = outcomes[i]
        idx = reference_indices(
            [outcomes[j].rpm for j in own], o.rpm, n_references=config.n_references,
            speed_tolerance=config.speed_tolerance,
        )  # fmt: skip
        if idx.size == 0 or o.twin_difference is None:
            continue
        arrays = common_orders(
            [
                o.clean_difference,
                o.twin_difference,
                *(outcomes[own[j]].clean_difference for j in idx),
            ]
        )
        r, _ = baseline_residual(arrays[1], np.stack(arrays[2:]))
        comp = arrays[0] - arrays[1]
        left = np.mean(r**2, -1)
        # a reference identical to the healthy twin (the same cell: the
        # simulator is deterministic without noise) leaves only round-off
        if np.all(left <= _IDENTICAL * np.mean(arrays[1] ** 2, -1)):
            out[i] = math.inf
        else:
            out[i] = _median_db(np.mean(comp**2, -1), left)
    return out


def detectability_map(
    labels: pd.DataFrame,
    config: MapConfig,
    *,
    workers: int = 1,
    progress: Callable[[int], None] | None = None,
) -> DetectabilityMap:
    """Compute the detectability map of a dataset's runs (module docstring).

    Parameters
    ----------
    labels : pandas.DataFrame
        Label rows of the runs (a dataset's ``labels``; runs whose status is
        not ``ok`` are left out). Only these rows are used: every run is
        simulated again, noise-free, with the physics simulator.
    config : MapConfig
    workers : int, default 1
        Processes for the simulations and scores; the result does not
        depend on it.
    progress : callable, optional
        Called with the number of runs finished after each one.

    Returns
    -------
    DetectabilityMap
    """
    lab = labels[labels["status"] == "ok"] if "status" in labels else labels
    lab = lab.reset_index(drop=True)
    if lab.empty:
        raise ValueError("the dataset holds no usable run (status ok)")
    machines = machine_ids(lab)
    spalled = lab["spalled"].to_numpy(dtype=bool)
    if not np.any(spalled) or np.all(spalled):
        raise ValueError("the map needs both healthy and spalled runs")
    sizes, speeds = size_bins(lab), speed_bands(lab)
    monitored = "monitored" in config.regimes
    keep = monitored & (machines >= 0)
    rows = [dict(r) for r in lab.to_dict(orient="records")]
    tasks = list(zip(rows, [config] * len(rows), keep.tolist(), strict=True))
    outcomes = _run_all(tasks, workers, progress)
    notes: list[str] = []
    rates: list[dict[str, Any]] = []
    if "fleet" in config.regimes:
        rates += _fleet_rates(
            outcomes, machines, spalled, sizes.index, speeds.index, config, notes
        )
    if monitored:
        if not np.any(machines >= 0):
            notes.append(
                "monitored: the dataset has no machine with several runs; not evaluated"
            )
        rates += _monitored_rates(
            outcomes, machines, spalled, sizes.index, speeds.index, config, notes
        )
    mismatch = (
        _monitored_mismatch(outcomes, machines, spalled, config) if monitored else {}
    )
    power_rows = []
    for i in np.flatnonzero(spalled):
        o = outcomes[i]
        power_rows.append(
            {
                "run_id": o.run_id,
                "machine": int(machines[i]),
                "size": int(sizes.index[i]),
                "speed": int(speeds.index[i]),
                "rpm": o.rpm,
                "removed_volume_mm3": float(lab.loc[i, "removed_volume"]) * 1e9,
                **o.powers,
                "spall_vs_own_mismatch_db": mismatch.get(int(i), math.nan),
            }
        )
    table = pd.DataFrame(
        rates, columns=["regime", "band", "speed", "size", "run", "hits", "n"]
    )
    return DetectabilityMap(
        _aggregate(table), pd.DataFrame(power_rows), sizes, speeds, config, notes
    )


def _aggregate(table: pd.DataFrame) -> pd.DataFrame:
    g = table.groupby(["regime", "band", "speed", "size"], as_index=False)
    out = g.agg(hits=("hits", "sum"), n=("n", "sum"), n_runs=("run", "nunique"))
    out["rate"] = out["hits"] / out["n"]
    return out


def _one(task: tuple[dict[str, Any], MapConfig, bool]) -> RunOutcome:
    row, config, keep = task
    return run_outcome(row, config, keep_difference=keep)


def _run_all(
    tasks: list[tuple[dict[str, Any], MapConfig, bool]],
    workers: int,
    progress: Callable[[int], None] | None,
) -> list[RunOutcome]:
    if workers <= 1:
        out = []
        for t in tasks:
            out.append(_one(t))
            if progress:
                progress(len(out))
        return out
    with ProcessPoolExecutor(min(workers, os.cpu_count() or 1)) as ex:
        out = []
        for o in ex.map(_one, tasks, chunksize=2):
            out.append(o)
            if progress:
                progress(len(out))
    return out
