"""The real recordings: SpectraQuest healthy vs broken tooth, per load.

The SpectraQuest gearbox recordings (``data/README.md``: 32/80 teeth, four
accelerometers ``a1..a4``, fs 12.8 kHz and a 1785 rpm pinion speed, both
*inferred* from the spectrum, no tach) are another gear pair than the
simulated one. Three tables, every one leave-one-load-out:

(a) **healthy-only calibration.** The physics verdict of ``gearspall analyze
    --baseline`` (the band scan of :mod:`diagnose.recording_verdict`, pinion
    shaft, whole files) with the other loads' healthy files as baseline; and
    the threshold detectors of :mod:`diagnose.bench.detectors` (physics score
    and single indicators of the segments' TSA) calibrated on the other loads'
    healthy segments.
(b) **classical pipelines on the recordings' own segments**, trained on the
    other loads' healthy and broken segments (labels used), tested on the
    held-out load.
(c) **sim-to-real**: the random forest trained by the benchmark on simulated
    runs only, applied to the recordings' segments through the same
    order-domain features (TSA on the refined shaft rates, with the
    recordings' own teeth); no real label is used. The four accelerometers
    fill the model's four channel slots in file order.

Segments are :data:`SEGMENT` samples (1.28 s, about 38 pinion revolutions).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["FS", "RPM", "SEGMENT", "TEETH", "real_recordings"]

FS = 12_800.0
"""Sampling rate of the recordings [Hz], inferred (not documented by the source)."""
TEETH = (32, 80)
"""Pinion and gear teeth, inferred from the spectrum."""
RPM = 1785.0
"""Nominal pinion speed [rpm], refined on each segment's mesh line."""
SEGMENT = 2**14
"""Samples per segment [-]."""
CHANNELS = ("a1", "a2", "a3", "a4")


def _files(directory: Path) -> dict[tuple[str, int], Path]:
    out = {}
    for p in sorted(directory.glob("*30hz*.csv*")):
        kind = p.name[0]
        load = p.name.split("30hz")[1].split(".")[0]
        if kind in "hb" and load.isdigit():
            out[kind, int(load)] = p
    return out


def check_directory(directory: Path) -> None:
    """Refuse a ``--real`` folder without the recordings the tables need (one line).

    Raises
    ------
    ValueError
        Fewer than two loads with both a healthy and a broken recording.
    """
    files = _files(Path(directory))
    loads = {ld for k, ld in files if ("h", ld) in files and ("b", ld) in files}
    if len(loads) < 2:
        raise ValueError(
            f"--real {directory}: no SpectraQuest recordings to compare "
            "(h30hzL.csv[.gz] and b30hzL.csv[.gz] at two or more loads L); give "
            "the folder that holds them, or leave --real out"
        )


def _by_load(
    rows: list[dict[str, Any]], loads: list[int], cell: Callable[[dict], str]
) -> list[str]:
    """Markdown table: one row per method, one column per held-out load."""
    from diagnose.bench.results import _table

    body = [
        [m]
        + [
            cell(next(r for r in rows if r["method"] == m and r["load"] == ld))
            for ld in loads
        ]
        for m in dict.fromkeys(r["method"] for r in rows)
    ]
    return _table(["method", *(f"{ld} %" for ld in loads)], body)


def _segments(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cut (n_channels, n) into (n_seg, n_channels, SEGMENT)."""
    k = x.shape[1] // SEGMENT
    return x[:, : k * SEGMENT].reshape(x.shape[0], k, SEGMENT).transpose(1, 0, 2)


def _features(X: NDArray[np.float64]) -> tuple[NDArray[np.float64], tuple[str, ...]]:
    from diagnose.features import GearFeatures

    g = GearFeatures(
        fs=FS, z_pinion=TEETH[0], z_gear=TEETH[1], rpm=RPM, channels=CHANNELS
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        F = g.fit_transform(X)
    return F, tuple(g.get_feature_names_out())


def _auc(y: NDArray[np.int64], s: NDArray[np.float64]) -> float:
    from sklearn.metrics import roc_auc_score

    if y.min() == y.max():
        return math.nan
    s = np.where(np.isfinite(s), s, np.nanmin(s[np.isfinite(s)], initial=0) - 1)
    return float(roc_auc_score(y, s))


def _verdicts(recs: dict[tuple[str, int], Any], loads: list[int]) -> list[dict]:
    from diagnose.recording_verdict import (
        band_verdict,
        baseline_from_recordings,
        channel_of,
        refined_pinion_hz,
    )

    rows = []
    for held in loads:
        others = [recs["h", o] for o in loads if o != held]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            base = baseline_from_recordings(others, teeth=TEETH, rpm=RPM, channel="a1")
            v = {}
            for kind in "hb":
                x = channel_of(recs[kind, held], "a1", 0)
                fp = refined_pinion_hz(x, FS, TEETH[0], RPM)
                v[kind] = band_verdict(x, FS, pinion_hz=fp, baseline=base)
        p = {k: v[k]["shafts"]["pinion"] for k in "hb"}
        rows.append(
            {
                "load": held,
                "baseline_segments": base.n_segments,
                "healthy_u": p["h"]["u"],
                "healthy_threshold": p["h"]["threshold_u"],
                "healthy_flagged": bool(p["h"]["fault"]),
                "broken_u": p["b"]["u"],
                "broken_threshold": p["b"]["threshold_u"],
                "broken_flagged": bool(p["b"]["fault"]),
                "band": p["b"]["band"],
            }
        )
    return rows


def real_recordings(directory: Path, results: Path, cfg: Any) -> dict[str, Any] | None:
    """Tables (a), (b), (c) on the recordings in ``directory`` (None if absent)."""
    from diagnose.bench.detectors import (
        INDICATORS,
        ThresholdDetector,
        indicator_columns,
    )
    from diagnose.io import read_recording

    files = _files(Path(directory))
    loads = sorted({ld for k, ld in files if ("h", ld) in files and ("b", ld) in files})
    if len(loads) < 2:
        return None
    recs = {k: read_recording(files[k], fs=FS) for k in files if k[1] in loads}
    seg, feats, names = {}, {}, ()
    for k, r in recs.items():
        x = np.stack([r.channel(c) for c in CHANNELS]).astype(np.float64)
        seg[k] = _segments(x)
        feats[k], names = _features(seg[k])
    phys_cols = np.array(
        [i for i, n in enumerate(names) if n.endswith("physics_score_db")]
    )
    comps = {"physics score (segments)": phys_cols}
    comps |= {f"indicator:{i}": indicator_columns(names, i) for i in INDICATORS}
    rows_a, rows_b = [], []
    for held in loads:
        train = [o for o in loads if o != held]
        Fh = np.concatenate([feats["h", o] for o in train])
        Fb = np.concatenate([feats["b", o] for o in train])
        Th, Tb = feats["h", held], feats["b", held]
        y_test = np.r_[np.zeros(len(Th)), np.ones(len(Tb))].astype(np.int64)
        for name, cols in comps.items():
            det = ThresholdDetector(max(cfg.false_alarm, 1 / (len(Fh) + 1))).fit(
                Fh[:, cols]
            )
            s = det.statistic(np.concatenate([Th, Tb])[:, cols])
            d = s > det.threshold
            rows_a.append(
                {
                    "load": held,
                    "method": name,
                    "auroc": _auc(y_test, s),
                    "false_alarm": float(d[y_test == 0].mean()),
                    "detected": float(d[y_test == 1].mean()),
                }
            )
        from sklearn.ensemble import (
            HistGradientBoostingClassifier,
            RandomForestClassifier,
        )
        from sklearn.impute import SimpleImputer
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler
        from sklearn.svm import SVC

        Xtr = np.concatenate([Fh, Fb])
        ytr = np.r_[np.zeros(len(Fh)), np.ones(len(Fb))].astype(np.int64)
        Xte = np.concatenate([Th, Tb])
        for m, est in (
            ("rf", RandomForestClassifier(n_estimators=200, random_state=0)),
            ("hgb", HistGradientBoostingClassifier(random_state=0)),
            (
                "svm",
                make_pipeline(StandardScaler(), SVC(random_state=0)),
            ),
        ):
            pipe = make_pipeline(SimpleImputer(keep_empty_features=True), est)
            pipe.fit(Xtr, ytr)
            # the score thresholded at its decision point: P = 0.5, SVM margin 0
            if m == "svm":
                p, cut = pipe.decision_function(Xte), 0.0
            else:
                p, cut = pipe.predict_proba(Xte)[:, 1], 0.5
            from sklearn.metrics import balanced_accuracy_score

            rows_b.append(
                {
                    "load": held,
                    "method": m,
                    "auroc": _auc(y_test, p),
                    "balanced_accuracy": float(
                        balanced_accuracy_score(y_test, p > cut)
                    ),
                    "n_train": len(Xtr),
                    "n_test": len(Xte),
                }
            )
    rows_c = _sim_to_real(results, cfg, feats, loads)
    try:
        verdicts = _verdicts(recs, loads)
    except ValueError as e:  # excerpts too short for the band scan's baseline
        verdicts = [{"load": ld, "error": str(e)} for ld in loads]
    md = _markdown(
        verdicts, rows_a, rows_b, rows_c, {k: len(v) for k, v in seg.items()}
    )
    return {
        "verdicts": verdicts,
        "healthy_only": rows_a,
        "own_segments": rows_b,
        "sim_to_real": rows_c,
        "markdown": md,
    }


def _sim_to_real(results: Path, cfg: Any, feats: dict, loads: list[int]) -> list[dict]:
    from diagnose.models import load_model

    d = results / "models" / cfg.snr_axis / f"rf-seed{cfg.seeds[0]}"
    if not (d / "config.json").exists():
        return []
    model = load_model(d)
    rows = []
    for ld in loads:
        Fh, Fb = feats["h", ld], feats["b", ld]
        try:
            ph = model.predict_features(Fh).spall_probability
            pb = model.predict_features(Fb).spall_probability
        except ValueError as e:
            return [{"load": ld, "error": str(e)}]
        y = np.r_[np.zeros(len(ph)), np.ones(len(pb))].astype(np.int64)
        rows.append(
            {
                "load": ld,
                "auroc": _auc(y, np.r_[ph, pb]),
                "p_healthy": float(np.mean(ph)),
                "p_broken": float(np.mean(pb)),
                "detected_healthy": float(np.mean(ph >= 0.5)),
                "detected_broken": float(np.mean(pb >= 0.5)),
            }
        )
    return rows


def _markdown(verdicts, rows_a, rows_b, rows_c, nseg) -> list[str]:
    from diagnose.bench.results import _table

    n = ", ".join(f"{k[0]}{k[1]}: {v}" for k, v in sorted(nseg.items()))
    out = [
        f"SpectraQuest recordings, segments of {SEGMENT} samples ({n}). "
        "Leave-one-load-out throughout.",
        "",
        "(a) Physics verdict (band scan, channel a1, pinion shaft, whole files; "
        "baseline: the other loads' healthy files):",
        "",
    ]
    if verdicts and "error" in verdicts[0]:
        out += [f"Not evaluated: {verdicts[0]['error']}"]
        verdicts = []
    out += _table(
        [
            "held-out load",
            "healthy: u (threshold)",
            "broken: u (threshold)",
            "verdict healthy / broken",
        ],
        [
            [
                f"{v['load']} %",
                f"{v['healthy_u']:.2f} ({v['healthy_threshold']:.2f})",
                f"{v['broken_u']:.2f} ({v['broken_threshold']:.2f})",
                f"{'FAULT' if v['healthy_flagged'] else 'ok'} / "
                f"{'FAULT' if v['broken_flagged'] else 'ok'}",
            ]
            for v in verdicts
        ],
    )
    loads = sorted({r["load"] for r in rows_a})
    out += [
        "",
        "(a) Threshold detectors on the segments, calibrated on the other loads' "
        "healthy segments: AUROC / detected / false alarms per held-out load:",
        "",
    ]
    out += _by_load(
        rows_a,
        loads,
        lambda r: f"{r['auroc']:.2f} / {r['detected']:.0%} / {r['false_alarm']:.0%}",
    )
    out += [
        "",
        "(b) Classical pipelines trained on the other loads' segments (healthy "
        "and broken): AUROC / balanced accuracy per held-out load:",
        "",
    ]
    out += _by_load(
        rows_b, loads, lambda r: f"{r['auroc']:.2f} / {r['balanced_accuracy']:.0%}"
    )
    out += [
        "",
        "(c) Sim-to-real: the random forest trained on simulated runs only; "
        "healthy vs broken separation per load (zero real labels):",
        "",
    ]
    if not rows_c:
        out += ["Not evaluated (no rf model of the benchmark)."]
    elif "error" in rows_c[0]:
        out += [f"Not evaluated: {rows_c[0]['error']}"]
    else:
        out += _table(
            [
                "load",
                "AUROC",
                "mean P(spall) healthy",
                "mean P(spall) broken",
                "flagged healthy",
                "flagged broken",
            ],
            [
                [
                    f"{r['load']} %",
                    f"{r['auroc']:.2f}",
                    f"{r['p_healthy']:.2f}",
                    f"{r['p_broken']:.2f}",
                    f"{r['detected_healthy']:.0%}",
                    f"{r['detected_broken']:.0%}",
                ]
                for r in rows_c
            ],
        )
    return out
