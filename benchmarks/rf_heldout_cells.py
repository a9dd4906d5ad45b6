"""Random forest on tach-aware GearFeatures, tested on held-out speed x load cells.

    python benchmarks/rf_heldout_cells.py --data DIR --out OUTDIR [--seeds 5]
        [--cells 4] [--workers 2] [--trees 300]

For each seed s the test set is every run on ``--cells`` speed x load cells
drawn at random (seed s) from the plan's grid (``diagnose.split(by="cell")``,
labelled interpolation / extrapolation), validation a fifth of the rest; the
forest (``--trees`` trees, ``random_state=s``) is fitted on the training
runs only, with no tuning, and the test runs are scored once. Reported, as
mean and standard error over seeds (SE = std / sqrt(seeds)):

* AUROC and balanced accuracy (at 0.5) on the held-out cells, and the AUROC
  of each size bin (its spalled runs against the healthy test runs), speed
  band and stored-SNR band, so that the detectability map can say where it
  fails;
* on the same splits, two baselines: the physics detector
  (``PhysicsDetector(statistic="localisation")``, tach-aware, every
  accelerometer, fitted on the healthy training runs) and the forest on the
  features of one channel (``acc_pinion_y``) at the nominal speed without
  the tach (what ``GearFeatures`` computed before).

Features are computed once per run and cached in OUTDIR/features.npz
(keyed by the dataset's manifest); results go to OUTDIR/rf_heldout_cells.md
and .json with the exact command.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shlex
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.ensemble import RandomForestClassifier
from sklearn.impute import SimpleImputer
from sklearn.metrics import balanced_accuracy_score, roc_auc_score
from sklearn.pipeline import make_pipeline

from diagnose.baseline import PhysicsDetector
from diagnose.detectability import size_bins, speed_bands
from diagnose.features import GearFeatures
from diagnose.splits import split
from diagnose.thresholds import calibrate
from synth.dataset import open_dataset

SNR_EDGES = (-np.inf, 0.0, 10.0, 20.0, np.inf)
SNR_NAMES = ("-4 to 0 dB", "0 to 10 dB", "10 to 20 dB", "20 to 40 dB")


def _features_block(args):
    url, ids, channels, fs = args
    ds = open_dataset(url)
    X = np.asarray(ds.signals[ids[0] : ids[-1] + 1], dtype=np.float64)[ids - ids[0]]
    rows = ds.labels.loc[ids]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        tracked = GearFeatures(fs=fs, channels=channels, tach="tach").fit_transform(X)
        ay = channels.index("acc_pinion_y")
        flat = np.column_stack([X[:, ay, :], rows["speed_rpm"].to_numpy()])
        plain = GearFeatures(fs=fs, rpm="column").fit_transform(flat)
        det = PhysicsDetector(
            fs=fs, channels=channels, tach="tach", statistic="localisation"
        )
        loc = det.fit(X[:2]).score_shafts(X)
    return ids, tracked, plain, loc


def features(ds, out: Path, workers: int):
    """Tach-aware features, nominal-speed features and localisation scores, cached."""
    key = hashlib.sha256(json.dumps(ds.manifest["code"], sort_keys=True).encode())
    key.update(str(ds.manifest.get("created")).encode())
    cache = out / "features.npz"
    ids_all = ds.usable().index.to_numpy(np.int64)
    if cache.exists():
        z = np.load(cache, allow_pickle=False)
        if str(z["key"]) == key.hexdigest() and np.array_equal(z["ids"], ids_all):
            return z["tracked"], z["plain"], z["loc"], [str(n) for n in z["names"]]
    blocks = np.array_split(ids_all, max(1, len(ids_all) // 8))
    tasks = [(ds.url, b, ds.channels, ds.fs) for b in blocks]
    parts = {}
    t0 = time.perf_counter()
    with ProcessPoolExecutor(workers) as ex:
        for ids, tr, pl, lo in ex.map(_features_block, tasks):
            parts[int(ids[0])] = (tr, pl, lo)
            print(f"\rfeatures {sum(len(p[0]) for p in parts.values())}/{len(ids_all)} "
                  f"({time.perf_counter() - t0:.0f} s)", end="", file=sys.stderr)  # fmt: skip
    print(file=sys.stderr)
    order = sorted(parts)
    tracked = np.concatenate([parts[k][0] for k in order])
    plain = np.concatenate([parts[k][1] for k in order])
    loc = np.concatenate([parts[k][2] for k in order])
    names = list(
        GearFeatures(fs=ds.fs, channels=ds.channels, tach="tach")
        .fit(np.zeros((1, len(ds.channels), 8)))
        .get_feature_names_out()
    )
    np.savez(cache, key=key.hexdigest(), ids=ids_all, tracked=tracked, plain=plain,
             loc=loc, names=np.asarray(names))  # fmt: skip
    return tracked, plain, loc, names


def _auc(y, s):
    y = np.asarray(y)
    if y.min() == y.max():
        return np.nan
    return float(roc_auc_score(y, s))


def evaluate(ds, tracked, plain, loc, seeds, n_cells, trees):
    lab = ds.usable()
    ids = lab.index.to_numpy(np.int64)
    pos = {r: i for i, r in enumerate(ids)}
    y_all = lab["spalled"].to_numpy(int)
    plan = ds.manifest["plan"]
    grid = [
        (s, ld)
        for s in plan["cells"]["speed_rpm"]
        for ld in plan["cells"]["load_torque_nm"]
    ]
    sizes, speeds = (
        size_bins(lab.reset_index(drop=True)),
        speed_bands(lab.reset_index(drop=True)),
    )
    snr = np.digitize(lab["snr_db"].to_numpy(), SNR_EDGES[1:-1])
    rows = []
    for s in seeds:
        rng = np.random.default_rng([15, s])
        cells = [grid[k] for k in rng.choice(len(grid), n_cells, replace=False)]
        sp = split(ds, by="cell", test_cells=cells, seed=s)
        tr = np.array([pos[r] for r in sp.train])
        te = np.array([pos[r] for r in sp.test])
        scores = {}
        for name, X in (("rf_tach", tracked), ("rf_nominal", plain)):
            model = make_pipeline(
                SimpleImputer(keep_empty_features=True),
                RandomForestClassifier(n_estimators=trees, random_state=s, n_jobs=1),
            )
            model.fit(X[tr], y_all[tr])
            scores[name] = model.predict_proba(X[te])[:, 1]
        # the physics detector's calibration on the healthy training runs
        # (PhysicsDetector.fit does exactly this on the same scores)
        c = calibrate(loc[tr[y_all[tr] == 0]], false_alarm=0.05)
        scores["physics_loc"] = c.statistic(loc[te])
        y = y_all[te]
        for name, sc in scores.items():
            row = {"seed": s, "model": name, "cells": str(cells), "n_test": len(te),
                   "auroc": _auc(y, sc)}  # fmt: skip
            thr = 0.5 if name.startswith("rf") else c.z_threshold
            row["balanced_accuracy"] = float(balanced_accuracy_score(y, sc > thr))
            for k, nm in enumerate(sizes.names):
                sel = (y == 0) | (sizes.index[te] == k)
                row[f"size:{nm}"] = (
                    _auc(y[sel], sc[sel]) if np.any(sizes.index[te] == k) else np.nan
                )
            for g, nm in enumerate(speeds.names):
                sel = speeds.index[te] == g
                row[f"speed:{nm}"] = _auc(y[sel], sc[sel]) if sel.any() else np.nan
            for b, nm in enumerate(SNR_NAMES):
                sel = snr[te] == b
                row[f"snr:{nm}"] = _auc(y[sel], sc[sel]) if sel.any() else np.nan
            for group, members in sp.test_groups.items():
                sel = np.isin(ids[te], members)
                row[f"group:{group}"] = _auc(y[sel], sc[sel]) if sel.any() else np.nan
            rows.append(row)
    return pd.DataFrame(rows)


def summary(df):
    metrics = [c for c in df.columns if c not in ("seed", "model", "cells", "n_test")]
    out = {}
    for model, g in df.groupby("model"):
        out[model] = {
            m: (float(np.nanmean(g[m])), float(np.nanstd(g[m], ddof=1) / np.sqrt(g[m].notna().sum())),
                int(g[m].notna().sum()))
            for m in metrics
        }  # fmt: skip
    return out


def markdown(summ, command, source, df):
    models = list(summ)
    lines = ["# Random forest on tach-aware GearFeatures, held-out speed x load cells", "",
             f"Command: `{command}`", "", f"Dataset: {source}", "",
             "Mean ± standard error over seeds (seeds in parentheses where a metric is "
             "undefined for some).", "",
             "| metric | " + " | ".join(models) + " |", "|---|" + "---|" * len(models)]  # fmt: skip
    for m in summ[models[0]]:
        cells = []
        for model in models:
            mean, se, n = summ[model][m]
            cells.append(
                ""
                if np.isnan(mean)
                else f"{mean:.3f} ± {se:.3f}"
                + ("" if n == df.seed.nunique() else f" ({n})")
            )
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    lines += ["", "Held-out cells per seed:", ""]
    for s, g in df.groupby("seed"):
        lines.append(f"* seed {s}: {g.cells.iloc[0]} ({g.n_test.iloc[0]} test runs)")
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--data", required=True)
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--cells", type=int, default=4, help="held-out cells per seed")
    p.add_argument("--trees", type=int, default=300)
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args(argv)
    if a.seeds < 5:
        print("warning: the protocol asks for >= 5 seeds", file=sys.stderr)
    a.out.mkdir(parents=True, exist_ok=True)
    ds = open_dataset(a.data)
    tracked, plain, loc, _ = features(ds, a.out, a.workers)
    df = evaluate(ds, tracked, plain, loc, range(a.seeds), a.cells, a.trees)
    summ = summary(df)
    command = "python benchmarks/rf_heldout_cells.py " + shlex.join(
        argv if argv is not None else sys.argv[1:]
    )
    c = ds.manifest["counts"]
    source = f"`{ds.url}` ({c['ok']} usable runs, seed {ds.manifest['seed']})"
    (a.out / "rf_heldout_cells.md").write_text(markdown(summ, command, source, df))
    (a.out / "rf_heldout_cells.json").write_text(json.dumps(
        {"command": command, "source": source, "summary": summ,
         "per_seed": json.loads(df.to_json(orient="records"))}, indent=1))  # fmt: skip
    print((a.out / "rf_heldout_cells.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
