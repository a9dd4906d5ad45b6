"""Training, saving, loading and applying the models, end to end, on toy datasets.

Toy datasets (tests/helpers/model_data.py: ToySimulator, a burst per
revolution whose size grows with the removed volume, through the real sensor
chain with a tach) make the tests run in seconds. Each model is trained once
per module (``trained``) with task ``all``; the quality floors are checked on
a second toy dataset drawn with another seed, every run of which is unseen.
"""

from __future__ import annotations

import json
import pickle
import subprocess
import sys

import numpy as np
import pytest
from model_data import (
    FAST_CNN,
    SMALL_WINDOW,
    make_dataset,
    model_plan,
    write_run_csv,
)
from threadpoolctl import threadpool_limits

from diagnose.models import evaluate_model, load_model, train_model
from diagnose.models.persist import ModelFileError
from diagnose.models.runsplit import SPLIT_AXES, check_disjoint, model_split
from synth.cli import main
from synth.dataset import open_dataset

OPTIONS = {
    "rf": {"trees": 30},
    "hgb": {},
    "svm": {},
    "cnn": {"epochs": 2, "cnn_options": FAST_CNN, "window": SMALL_WINDOW},
}


@pytest.fixture(scope="module", autouse=True)
def _feature_memo(tmp_path_factory):
    """Keep the feature memo of these tests out of the user's cache."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GEARSPALL_CACHE", str(tmp_path_factory.mktemp("cache")))
        yield


@pytest.fixture(scope="module")
def toy(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("toy") / "ds", seed=1)


@pytest.fixture(scope="module")
def other(tmp_path_factory):
    """The same plan drawn with another seed: unseen runs for the quality floors."""
    return make_dataset(tmp_path_factory.mktemp("other") / "ds", seed=2)


def _train(data, out, model, task="all", seed=0, **kw):
    with threadpool_limits(1):
        return train_model(
            data, model=model, task=task, out=out, seed=seed, split="run",
            **(OPTIONS[model] | kw),
        )  # fmt: skip


@pytest.fixture(scope="module")
def trained(toy, tmp_path_factory):
    root = tmp_path_factory.mktemp("models")
    out = {}
    for model in OPTIONS:
        _train(toy, root / model, model)
        out[model] = root / model
    return out


def test_no_run_or_machine_is_shared_across_the_sets(toy):
    ds = open_dataset(toy)
    machine = ds.labels["machine_id"]
    for by in SPLIT_AXES:
        sets = model_split(ds, by, seed=3)
        parts = [set(sets[k].tolist()) for k in ("train", "validation", "test")]
        assert all(parts), by
        assert not (parts[0] & parts[1] or parts[0] & parts[2] or parts[1] & parts[2])
        ms = [set(machine.loc[sorted(p)]) for p in parts]
        assert not (ms[0] & ms[1] or ms[0] & ms[2] or ms[1] & ms[2]), by
    bad = dict(sets, validation=np.append(sets["validation"], sets["test"][0]))
    with pytest.raises(ValueError, match="validation and test share run ids"):
        check_disjoint(ds, bad, machines=False)


@pytest.mark.parametrize("model", list(OPTIONS))
def test_every_model_detects_grades_and_sizes_unseen_runs(trained, other, model):
    res = evaluate_model(trained[model], other)
    assert res["runs"] == "all usable runs (not the training dataset)"
    m = res["metrics"]["test"]
    det, sev, size = m["detect"], m["severity"], m["size"]
    assert det["n"] == res["n_runs"] == 48
    pred = res["_predictions"]
    assert np.all((pred.spall_probability >= 0) & (pred.spall_probability <= 1))
    np.testing.assert_allclose(pred.severity_probability.sum(axis=1), 1.0, rtol=1e-6)
    assert np.all(pred.size_lower <= pred.size) and np.all(pred.size <= pred.size_upper)
    assert 0.0 <= det["ece"] <= 1.0 and 0.0 <= sev["ece"] <= 1.0
    assert np.isfinite([det["auroc"], sev["balanced_accuracy"]]).all()
    if model != "rf":
        # cnn: two epochs, trained but not yet good; hgb: about 30 training
        # runs cannot fill its 20-sample leaves (it predicts a constant);
        # svm: RBF on 168 features from 30 runs; their quality is measured on
        # benchmark datasets (docs/models.md), not on the toy
        return
    # the toy burst grows with the removed volume: easy for gear features
    assert det["auroc"] >= 0.8
    assert sev["balanced_accuracy"] >= 0.4  # chance: 0.25 over 4 classes
    assert size["volume"]["spearman"] >= 0.6
    assert size["depth"]["mae"] < 0.5  # mm; the depths are 0.2, 0.5 and 2 mm


@pytest.mark.parametrize("model", ["rf", "cnn"])
def test_the_same_seed_gives_the_same_bytes_and_metrics(toy, tmp_path, model):
    a, b, c = (tmp_path / n for n in "abc")
    ma = _train(toy, a, model, task="detect", epochs=1) if model == "cnn" else None
    if model == "cnn":
        mb = _train(toy, b, model, task="detect", epochs=1)
        mc = _train(toy, c, model, task="detect", epochs=1, seed=1)
        weights = "weights.safetensors"
    else:
        ma = _train(toy, a, model, task="detect")
        mb = _train(toy, b, model, task="detect")
        mc = _train(toy, c, model, task="detect", seed=1)
        weights = "detect.skops"
    assert ma == mb
    for name in ("config.json", weights, "metrics.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert (a / weights).read_bytes() != (c / weights).read_bytes()
    assert ma != mc


@pytest.mark.parametrize("model", list(OPTIONS))
def test_a_loaded_model_predicts_what_training_scored(trained, toy, model):
    saved = json.loads((trained[model] / "metrics.json").read_text())
    res = evaluate_model(trained[model], toy)  # the training dataset: test runs only
    assert res["runs"].startswith("test runs of the training split")
    cfg = load_model(trained[model]).config
    assert res["n_runs"] == len(cfg["split"]["test"])
    for task in ("detect", "severity"):
        for k in ("balanced_accuracy", "auroc", "ece"):
            assert res["metrics"]["test"][task][k] == pytest.approx(
                saved["test"][task][k], nan_ok=True
            )
    assert res["metrics"]["test"]["size"]["width"]["mae"] == pytest.approx(
        saved["test"]["size"]["width"]["mae"]
    )


def test_the_config_says_what_the_model_needs(trained, toy):
    cfg = load_model(trained["cnn"]).config
    ds = open_dataset(toy)
    assert cfg["gear_pair"] == {"name": "paper", "teeth": [27, 31]}
    assert cfg["fs_hz"] == ds.fs == 5000.0
    assert cfg["channels"] == [c for c in ds.channels if c != "tach"]
    assert cfg["tach"] == "tach" and cfg["seed"] == 0
    assert len(cfg["dataset"]["manifest_sha256"]) == 64
    assert {"torch", "safetensors", "scikit-learn"} <= set(cfg["versions"])
    assert cfg["window"]["length"] == SMALL_WINDOW["length"]
    files = sorted(p.name for p in trained["rf"].iterdir())
    assert {"config.json", "detect.skops", "size.skops", "report.md"} <= set(files)


class _Probe:
    """Unpickling this runs code: it writes a marker file."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _replace_with(model_dir, name, data):
    """Put ``data`` in place of a model file and record its hash, as an attacker would."""
    import hashlib

    (model_dir / name).write_bytes(data)
    cfg_path = model_dir / "config.json"
    cfg = json.loads(cfg_path.read_text())
    entries = cfg["files"].values() if "files" in cfg else [cfg["weights"]]
    for f in entries:
        if f["path"] == name:
            f["sha256"] = hashlib.sha256(data).hexdigest()
    cfg_path.write_text(json.dumps(cfg))


@pytest.mark.parametrize(("model", "name"), [("rf", "detect.skops"), ("cnn", "weights.safetensors")])  # fmt: skip
def test_a_pickle_in_place_of_the_weights_is_refused_unrun(
    trained, tmp_path, model, name
):
    import shutil

    d = tmp_path / "m"
    shutil.copytree(trained[model], d)
    marker = tmp_path / "ran"
    payload = pickle.dumps(_Probe(marker))
    (d / name).write_bytes(payload)  # hash not updated: refused by the hash
    with pytest.raises(ModelFileError, match="SHA-256 differs"):
        load_model(d)
    _replace_with(d, name, payload)  # hash updated: refused by the format
    with pytest.raises(ModelFileError, match=r"is not a (skops|safetensors) file"):
        load_model(d)
    assert not marker.exists()
    pickle.loads(payload)  # the probe is real: unpickling it does run code
    assert marker.exists()


def test_a_skops_file_naming_an_untrusted_type_is_refused(trained, tmp_path):
    import shutil

    import skops.io as sio
    from sklearn.preprocessing import FunctionTransformer

    d = tmp_path / "m"
    shutil.copytree(trained["rf"], d)
    _replace_with(d, "detect.skops", sio.dumps(FunctionTransformer(func=eval)))
    with pytest.raises(ModelFileError, match=r"does not trust: builtins\.eval"):
        load_model(d)


def test_import_diagnose_and_a_classical_model_do_not_import_torch(trained):
    code = (
        "import sys, diagnose, diagnose.models\n"
        "from diagnose.models import load_model\n"
        f"load_model({str(trained['rf'])!r})\n"
        "assert 'torch' not in sys.modules, 'torch imported'\n"
        f"load_model({str(trained['cnn'])!r})\n"
        "assert 'torch' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def _cli(capsys, *argv):
    rc = main([str(a) for a in argv])
    return rc, capsys.readouterr()


def test_analyze_puts_the_model_beside_the_physics_verdict(
    trained, toy, tmp_path, capsys
):
    ds = open_dataset(toy)
    run = int(ds.labels.index[ds.labels["spalled"]][0])
    csv = write_run_csv(ds, run, tmp_path / "run.csv")
    out = tmp_path / "r.json"
    rc, cap = _cli(
        capsys, "analyze", csv, "--teeth", 27, 31, "--model", trained["rf"],
        "--json", out,
    )  # fmt: skip
    assert rc == 0, cap.err
    report = json.loads(out.read_text())
    assert "verdict" in json.dumps(report) and report["model"]["model"] == "rf"
    m = report["model"]
    assert (
        0 <= m["spall_probability"] <= 1
        and m["severity"] in load_model(trained["rf"]).config["severity_names"]
    )
    w = m["size"]["width"]
    assert w["unit"] == "mm" and w["value"] > 0
    # fewer than 9 spalled validation runs: no finite 90 % interval (JSON null)
    assert w["upper"] is None or w["lower"] <= w["value"] <= w["upper"]
    rc, cap = _cli(capsys, "analyze", csv, "--teeth", 20, 31, "--model", trained["rf"])
    assert rc == 2 and "27/31-tooth pair" in cap.err
    assert len(cap.err.strip().splitlines()) == 1 and "Traceback" not in cap.err


def test_a_recording_of_another_fs_or_channel_set_is_refused(trained, toy, tmp_path):
    model = load_model(trained["cnn"])

    class Rec:
        fs = 5000.0
        channels = ("acc_pinion_x", "acc_pinion_y", "acc_gear_x", "acc_gear_y")

    model.check_recording(Rec(), teeth=(27, 31))
    Rec.fs = 10_000.0
    with pytest.raises(ValueError, match="trained at fs 5000 Hz; the recording is sampled at 10000 Hz"):  # fmt: skip
        model.check_recording(Rec(), teeth=(27, 31))
    Rec.fs, Rec.channels = 5000.0, ("acc_pinion_x",)
    with pytest.raises(ValueError, match="lacks acc_pinion_y, acc_gear_x, acc_gear_y"):
        model.check_recording(Rec(), teeth=(27, 31))


def test_evaluate_writes_json_and_plot(trained, other, tmp_path, capsys):
    js, png = tmp_path / "e.json", tmp_path / "e.png"
    rc, cap = _cli(
        capsys, "evaluate", "--model", trained["rf"], "--data", other,
        "--json", js, "--plot", png,
    )  # fmt: skip
    assert rc == 0, cap.err
    body = json.loads(js.read_text())
    assert body["metrics"]["test"]["detect"]["auroc"] >= 0.8
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "balanced" in cap.out.lower()


def test_bad_arguments_get_one_line(trained, toy, tmp_path, capsys):
    import shutil

    healthy = make_dataset(
        tmp_path / "healthy", model_plan(n_runs=16, healthy_fraction=1.0)
    )
    old = tmp_path / "old"
    shutil.copytree(trained["svm"], old)
    cfg = json.loads((old / "config.json").read_text())
    (old / "config.json").write_text(json.dumps(cfg | {"format_version": 0}))
    o = tmp_path / "o"
    cases = [
        (f"train --data {tmp_path / 'absent'} --model rf --out {o}", "no such dataset directory"),
        (f"train --data {healthy} --model rf --task size --out {o}", "task 'size' needs spall sizes"),
        (f"train --data {toy} --model rf --epochs 3 --out {o}", "--epochs applies to the cnn only"),
        (f"evaluate --model {old} --data {toy}", "holds a model of format 0"),
        (f"evaluate --model {tmp_path / 'none'} --data {toy}", "no such model directory"),
    ]  # fmt: skip
    for argv, message in cases:
        rc, cap = _cli(capsys, *argv.split())
        assert rc == 2, (argv, cap.err)
        assert message in cap.err, cap.err
        assert len(cap.err.strip().splitlines()) == 1 and "Traceback" not in cap.err
    assert not o.exists()


def test_train_command_writes_the_model_and_its_report(toy, tmp_path, capsys):
    out = tmp_path / "svm"
    with threadpool_limits(1):
        rc, cap = _cli(
            capsys, "train", "--data", toy, "--model", "svm", "--task", "detect",
            "--out", out, "--seed", 2, "--split", "speed",
        )  # fmt: skip
    assert rc == 0, cap.err
    assert f"model saved to {out}" in cap.out
    report = (out / "report.md").read_text()
    assert "confusion" in report.lower()
    assert any(p.suffix == ".png" for p in out.iterdir())
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["split"]["by"] == "speed" and cfg["seed"] == 2
