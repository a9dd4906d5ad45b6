"""``gearspall bench``: re-noising, the leakage check, and the command end to end.

The end-to-end test runs ``gearspall bench --quick`` on a small physics
dataset (tests/helpers/bench_data.py) and the SpectraQuest excerpts of data/,
and checks the output's structure and its leakage check, not its scores (the
scores are the benchmark's findings, docs/benchmark.md). A second run injects
a leaky threshold detector (calibrated on training *and test* healthy runs)
and must fail the check.
"""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pandas as pd
import pytest
from bench_data import make_bench_dataset
from real_data import EXCERPTS

from diagnose.bench.leakage import LeakageError, check_leakage
from diagnose.bench.noise import SNR_LEVELS, NoisyDataset, noise_rng, renoise
from diagnose.bench.protocol import Fit
from diagnose.bench.scoring import TABLE1_VOLUME, detection_figures
from synth.cli import main
from synth.dataset import open_dataset
from synth.sensor import add_noise


def _snr(clean, noisy):
    return 10 * np.log10(
        np.mean(clean**2, axis=-1) / np.mean((noisy - clean) ** 2, axis=-1)
    )


@pytest.mark.parametrize("stored", [12.0, 25.0, 40.0])
def test_renoising_hits_every_level_within_0p2_db(stored):
    rng = np.random.default_rng(4)
    t = np.arange(22_000) / 10_000
    clean = np.vstack(
        [
            np.sin(2 * np.pi * 270 * t) + 0.3 * np.sin(2 * np.pi * 10 * t),
            0.01 * rng.standard_normal(t.size) + 0.02,
        ]
    )
    x = add_noise(clean, stored, rng)
    for level in SNR_LEVELS:
        if level > stored:
            continue
        y = renoise(x, stored, level, noise_rng(0, 7, level))
        np.testing.assert_array_less(np.abs(_snr(clean, y) - level), 0.2)


def test_renoising_is_deterministic_and_cannot_raise_the_snr():
    x = np.random.default_rng(1).standard_normal((2, 5000))
    a = renoise(x, 20.0, 0.0, noise_rng(3, 11, 0.0))
    b = renoise(x, 20.0, 0.0, noise_rng(3, 11, 0.0))
    c = renoise(x, 20.0, 0.0, noise_rng(3, 12, 0.0))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    with pytest.raises(ValueError, match="cannot be re-noised to the higher SNR"):
        renoise(x, 5.0, 10.0, noise_rng(0, 0, 10.0))


def test_detection_figures_match_sklearn_and_split_off_table1():
    from sklearn.metrics import balanced_accuracy_score, roc_auc_score

    vol = np.array([0, 0, 0, 0, 1e-9, 1e-9, TABLE1_VOLUME, 2 * TABLE1_VOLUME])
    lab = pd.DataFrame(
        {
            "spalled": vol > 0,
            "removed_volume": vol,
            "spall_level": [-1, -1, -1, -1, 0, 0, 1, 2],
        }
    )
    score = np.array([0.1, 0.5, 0.2, 0.9, 0.3, 0.8, 0.7, 1.0])
    d = score > 0.6
    f = detection_figures(lab, score, d)
    y = lab["spalled"].to_numpy(int)
    assert f["balanced_accuracy"] == pytest.approx(balanced_accuracy_score(y, d))
    assert f["auroc"] == pytest.approx(roc_auc_score(y, score))
    # healthy + the two spalls at or above Table 1's volume: both detected,
    # one false alarm in four healthy runs
    assert f["balanced_accuracy_table1"] == pytest.approx((1.0 + 0.75) / 2)
    assert f["by_level"] == {"L1": 0.5, "L2": 1.0, "L3": 1.0}
    assert f["false_alarm"] == 0.25 and math.isnan(f["ece"])


def test_leakage_check_flags_shared_runs_and_shared_machines():
    lab = pd.DataFrame({"machine_id": [0, 0, 1, 2, 3]})
    ids = np.array
    rows = check_leakage(
        [
            Fit("speed", 0, "clean", ids([0, 1, 2]), ids([3, 4])),
            Fit("speed", 0, "same run", ids([0, 1, 3]), ids([3, 4])),
            Fit("speed", 0, "same machine", ids([0, 2]), ids([1, 4])),
        ],
        lab,
    )
    assert [r["ok"] for r in rows] == [True, False, False]
    assert rows[1]["shared_runs"] == 1 and rows[2]["shared_machines"] == 1
    assert rows[2]["shared_runs"] == 0


def test_a_real_folder_without_recordings_is_refused_before_any_work(tmp_path):
    from diagnose.bench import run_bench

    (tmp_path / "h30hz0.csv").write_text("a1,a2,a3,a4\n0,0,0,0\n")  # one file only
    with pytest.raises(ValueError, match="no SpectraQuest recordings"):
        run_bench(tmp_path / "no_dataset", tmp_path / "out", real=tmp_path)
    assert not (tmp_path / "out").exists()


@pytest.fixture(scope="module")
def bench_data(tmp_path_factory):
    return make_bench_dataset(tmp_path_factory.mktemp("bench") / "ds")


@pytest.fixture(scope="module")
def quick(bench_data, tmp_path_factory):
    out = tmp_path_factory.mktemp("results") / "r"
    code = main(
        [
            "bench",
            "--data",
            str(bench_data),
            "--out",
            str(out),
            "--quick",
            "--axes",
            "speed,machine",
            "--real",
            str(EXCERPTS),
        ]
    )
    assert code == 0
    return out


def test_noisy_view_renoises_accelerometers_only(bench_data):
    ds = open_dataset(bench_data)
    lab = ds.usable()
    ids = lab.index[lab["snr_db"] > 5].to_numpy()[:3]
    names = list(ds.channels)
    view = NoisyDataset(ds, 0.0, "tach", seed=2)
    x, y = ds.load(ids, names), view.load(ids, names)
    assert np.array_equal(x[:, -1], y[:, -1])  # the tach is left alone
    assert np.all(np.mean((y[:, :-1] - x[:, :-1]) ** 2, axis=-1) > 0)
    assert np.array_equal(y, NoisyDataset(ds, 0.0, "tach", seed=2).load(ids, names))
    assert view.fs == ds.fs and view.manifest is ds.manifest


def test_quick_bench_writes_every_table_with_its_provenance(quick, bench_data):
    res = json.loads((quick / "results.json").read_text())
    assert res["command"].startswith("gearspall bench --data")
    assert res["config"]["seeds"] == [0, 1] and res["config"]["quick"] is True
    ds = open_dataset(bench_data)
    from diagnose.models.config import manifest_hash

    assert res["dataset"]["manifest_sha256"] == manifest_hash(ds.manifest)
    assert {"numpy", "scikit-learn", "torch", "gearspall"} <= set(res["versions"])
    rows = pd.DataFrame(res["rows"])
    assert set(rows["axis"]) == {"speed", "machine"}
    assert set(rows["seed"]) == {0, 1}
    methods = set(rows["method"])
    assert {"physics", "indicator:fm4", "indicator:na4", "rf", "cnn"} <= methods
    conditions = set(rows.loc[rows["axis"] == "speed", "condition"])
    assert {"stored", "snr=-4", "snr=0", "snr=10", "perturbed"} <= conditions
    assert {"all", "interpolation", "extrapolation"} <= set(
        rows.loc[(rows["axis"] == "speed") & (rows["condition"] == "stored"), "group"]
    )
    stored = rows[rows["condition"] == "stored"]
    assert stored["balanced_accuracy"].notna().all()
    assert rows["by_level"].map(bool).all()  # every row broken down by size level
    assert (
        stored.loc[stored["method"] == "rf", "size"].map(lambda s: "volume" in s).all()
    )
    # every split and seed recorded in the leakage rows, all disjoint
    leak = pd.DataFrame(res["leakage"])
    assert leak["ok"].all() and (leak["shared_runs"] == 0).all()
    assert set(zip(leak["axis"], leak["seed"], strict=True)) == {
        (a, s) for a in ("speed", "machine") for s in (0, 1)
    }
    assert {"monitored", "real", "goals"} <= set(res)
    assert res["real"]["sim_to_real"] and res["monitored"]["rows"]
    md = (quick / "results.md").read_text()
    for heading in (
        "## Leakage check",
        "all disjoint",
        "## Summary",
        "## Held-out speed cells",
        "## SNR sweep",
        "## Perturbed simulator",
        "## Monitored machines",
        "## Real recordings",
        "## Goals",
    ):
        assert heading in md, heading
    for png in res["figures"]:
        assert (quick / png).stat().st_size > 10_000
    assert "balanced_accuracy_vs_snr.png" in res["figures"]
    assert res["elapsed_s"] > 0
    # the tables are a function of results.json alone: rebuilt, they are the same
    from diagnose.bench.results import rewrite_markdown

    copy = quick.parent / "rewritten"
    copy.mkdir(exist_ok=True)
    shutil.copyfile(quick / "results.json", copy / "results.json")
    assert rewrite_markdown(copy).read_text() == md


def test_a_detector_fitted_on_test_runs_fails_the_leakage_check(
    quick, bench_data, tmp_path, monkeypatch
):
    import diagnose.bench.protocol as protocol
    from diagnose.bench import run_bench

    out = tmp_path / "leaky"
    shutil.copytree(quick / "cache", out / "cache")

    def leaky(sets, labels):
        ids = np.union1d(sets["train"], sets["test"])
        return ids[~labels.loc[ids, "spalled"].to_numpy(bool)]

    monkeypatch.setattr(protocol, "healthy_fit_ids", leaky)
    with pytest.raises(LeakageError, match="fit"):
        run_bench(
            bench_data, out, quick=True, axes=("speed",), models=(), perturbed=False
        )
    assert "**LEAKAGE in" in (out / "results.md").read_text()
