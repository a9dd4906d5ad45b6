"""Dataset generator and store, driven by the ToySimulator test double.

ToySimulator (tests/helpers/toy.py) stands in for the physics here: a cheap
synthetic signal through the real sensor model, deterministic from the run's
label row. The tests with the real physics are in tests/test_dataset_physics.py;
the splits of the evaluation protocol in tests/test_splits.py.
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd
import pytest
import zarr
from numpy.testing import assert_array_equal
from pandas.testing import assert_frame_equal
from toy import ToySimulator, small_plan

from diagnose.splits import split as split_runs
from synth.dataset import (
    DatasetError,
    Plan,
    Uniform,
    generate_dataset,
    open_dataset,
    resimulate,
)

TOY = ToySimulator()
HELPERS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "helpers")


def read_all(path):
    arr = zarr.open_array(os.path.join(path, "signals.zarr"), path="signals", mode="r")
    return arr[:], pd.read_parquet(os.path.join(path, "labels.parquet"))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """One uninterrupted, single-process dataset to compare the others with."""
    out = tmp_path_factory.mktemp("ref") / "ds"
    report = generate_dataset(out, small_plan(), seed=7, workers=1, simulator=TOY)
    assert report.status == "complete"
    return out, *read_all(out)


# --------------------------------------------------------------------------- #
# layout
# --------------------------------------------------------------------------- #
def test_layout_opens_with_plain_zarr_and_pandas(reference):
    out, signals, labels = reference
    arr = zarr.open_array(os.path.join(out, "signals.zarr"), path="signals", mode="r")
    assert arr.metadata.zarr_format == 3
    assert arr.shape == (10, 5, 500) and arr.dtype == np.float32
    assert arr.chunks == (3, 5, 500)  # one chunk per block of runs
    assert arr.metadata.dimension_names == ("run", "channel", "sample")
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["format_version"] == 1 and manifest["status"] == "complete"
    assert manifest["seed"] == 7 and manifest["gearspall_version"]
    assert manifest["plan"] == small_plan().to_dict()
    assert manifest["counts"]["runs"] == 10 and manifest["counts"]["ok"] == 10
    assert manifest["counts"]["healthy"] + manifest["counts"]["spalled"] == 10
    names = [c["name"] for c in manifest["channels"]]
    assert names == ["acc_pinion_x", "acc_pinion_y", "acc_gear_x", "acc_gear_y", "tach"]
    assert all(c["unit"] and c["orientation"] for c in manifest["channels"])
    assert list(labels["run_id"]) == list(range(10))
    assert (labels["status"] == "ok").all()
    assert set(labels["channel_names"]) == {",".join(names)}
    # SI units in the labels: metres, N m, Hz
    sp = labels[labels["spalled"]]
    assert sp["spall_width"].between(1e-3, 4e-3).all()
    assert (sp["spall_depth"] <= sp["spall_width"] / 2 + 1e-15).all()
    assert np.allclose(labels["mesh_frequency_hz"], labels["speed_rpm"] / 60 * 27)
    assert np.allclose(labels["fault_frequency_hz"], labels["speed_rpm"] / 60)
    assert set(labels["severity"]) <= {0, 1, 2, 3}
    assert (labels.loc[~labels["spalled"], "severity"] == 0).all()
    assert np.isfinite(signals).all()


def test_open_dataset_is_a_lazy_view_with_the_labels(reference):
    out, signals, labels = reference
    ds = open_dataset(out)
    assert len(ds) == 10 and ds.fs == 5000.0 and ds.status == "complete"
    assert ds.channels[-1] == "tach" and ds.units[0] == "m/s^2"
    assert_array_equal(ds.signal(4), signals[4])
    assert_array_equal(ds.load([9, 0, 4]), signals[[9, 0, 4]])
    assert_array_equal(ds.load([2], channels=["tach"]), signals[[2]][:, [4]])
    _, batch = next(ds.batches(batch_size=4))
    assert_array_equal(batch, signals[:4])
    assert_array_equal(ds.to_dask()[5:7].compute(), signals[5:7])
    assert_frame_equal(ds.labels.reset_index(drop=True), labels)


def test_reading_a_run_reads_only_its_block(reference, tmp_path):
    out, signals, _ = reference
    copy = tmp_path / "copy"
    import shutil

    shutil.copytree(out, copy)
    chunk_dir = copy / "signals.zarr" / "signals" / "c"
    for block in ("1", "2", "3"):  # corrupt every chunk but block 0's
        (chunk_dir / block / "0" / "0").write_bytes(b"not a zstd frame")
    with pytest.raises(DatasetError, match="c/1/0/0"):  # the cheap check on open
        open_dataset(copy)
    ds = open_dataset(copy, check=False)
    assert len(ds.labels) == 10
    assert_array_equal(ds.load([0, 2]), signals[[0, 2]])
    with pytest.raises(DatasetError, match=r"c/1/0/0 cannot be decoded.*runs 3-5"):
        ds.signal(3)


# --------------------------------------------------------------------------- #
# determinism
# --------------------------------------------------------------------------- #
def test_worker_count_does_not_change_the_dataset(reference, tmp_path):
    _, signals, labels = reference
    out = tmp_path / "two"
    generate_dataset(out, small_plan(), seed=7, workers=2, simulator=TOY)
    s2, l2 = read_all(out)
    assert_array_equal(s2, signals)
    assert_frame_equal(l2, labels)
    other = tmp_path / "seed8"
    generate_dataset(other, small_plan(), seed=8, workers=1, simulator=TOY)
    assert not np.array_equal(read_all(other)[0], signals)


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_dataset(reference, tmp_path):
    from distributed import LocalCluster

    _, signals, labels = reference
    out = tmp_path / "dask"
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        report = generate_dataset(
            out,
            small_plan(),
            seed=7,
            simulator=TOY,
            scheduler=cluster.scheduler_address,
        )
    assert report.status == "complete" and report.blocks_written == 4
    s2, l2 = read_all(out)
    assert_array_equal(s2, signals)
    assert_frame_equal(l2, labels)


_KILLABLE = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[2])  # tests/helpers, for the toy simulator
    from synth.dataset import Plan, Uniform, generate_dataset
    from toy import ToySimulator
    plan = Plan(n_runs=10, block_size=3, duration=0.1, fs=5000.0, healthy_fraction=0.3,
                parameters={"speed_rpm": Uniform(low=600.0, high=3000.0),
                            "snr_db": Uniform(low=0.0, high=20.0),
                            "spall_width": Uniform(low=1e-3, high=4e-3),
                            "spall_depth_ratio": Uniform(low=0.2, high=1.0)})
    generate_dataset(sys.argv[1], plan, seed=7, workers=2,
                     simulator=ToySimulator(delay=0.4))
""")


@pytest.mark.slow
def test_sigkill_mid_run_then_resume_gives_the_uninterrupted_dataset(
    reference, tmp_path
):
    _, signals, labels = reference
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-c", _KILLABLE, str(out), str(HELPERS)],
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            blocks = out / "blocks"
            if blocks.exists() and len(list(blocks.glob("*.json"))) >= 1:
                break
            time.sleep(0.05)
        else:
            pytest.fail("the generator wrote no block within 60 s")
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and its workers
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    ds = open_dataset(out)
    assert ds.status == "partial"
    assert Plan.from_dict(ds.manifest["plan"]) == small_plan()  # the same plan
    done = (ds.labels["status"] == "ok").sum()
    assert 0 < done < 10
    assert (ds.labels["status"] == "pending").sum() == 10 - done
    # resume twice: the second has nothing left to do
    report = generate_dataset(out, resume=True, workers=2, simulator=TOY)
    assert report.status == "complete" and 0 < report.blocks_written < 4
    again = generate_dataset(out, resume=True, workers=1, simulator=TOY)
    assert again.blocks_written == 0
    s2, l2 = read_all(out)
    assert_array_equal(s2, signals)
    assert_frame_equal(l2, labels)


# --------------------------------------------------------------------------- #
# failures and refusals
# --------------------------------------------------------------------------- #
def test_failed_runs_are_recorded_with_reason_and_nan(reference, tmp_path):
    _, signals, _ = reference
    out = tmp_path / "fail"
    report = generate_dataset(
        out,
        small_plan(),
        seed=7,
        workers=1,
        simulator=ToySimulator(fail_runs=frozenset({1, 6})),
    )
    assert report.status == "complete" and report.n_failed == 2 and report.n_ok == 8
    assert [r for r, _ in report.failures] == [1, 6]
    assert "injected failure of run 1" in report.failures[0][1]
    s2, l2 = read_all(out)
    assert np.isnan(s2[[1, 6]]).all()
    keep = [0, 2, 3, 4, 5, 7, 8, 9]
    assert_array_equal(s2[keep], signals[keep])
    assert list(l2.loc[l2["status"] == "failed", "run_id"]) == [1, 6]
    assert l2.loc[1, "failure_reason"].startswith("toy simulator")
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["counts"]["failed"] == 2
    assert [f["run_id"] for f in manifest["failures"]] == [1, 6]
    # failed runs never enter a split
    split = split_runs(open_dataset(out), "run", seed=0)
    assert not {1, 6} & set(np.concatenate([split.train, split.validation, split.test]))


def test_existing_dataset_is_never_overwritten_without_a_flag(reference, tmp_path):
    out = reference[0]
    before = (out / "labels.parquet").read_bytes()
    with pytest.raises(ValueError, match=r"--resume .* or --overwrite"):
        generate_dataset(out, small_plan(), seed=7, simulator=TOY)
    with pytest.raises(ValueError, match="seed differs"):
        generate_dataset(out, small_plan(), seed=8, resume=True, simulator=TOY)
    with pytest.raises(ValueError, match="plan differs"):
        generate_dataset(out, small_plan(n_runs=11), seed=7, resume=True, simulator=TOY)
    assert (out / "labels.parquet").read_bytes() == before
    stranger = tmp_path / "stranger"
    stranger.mkdir()
    (stranger / "thesis.tex").write_text("precious")
    for flags in ({}, {"overwrite": True}, {"resume": True}):
        with pytest.raises(ValueError, match="not a gearspall dataset"):
            generate_dataset(stranger, small_plan(), simulator=TOY, **flags)
    assert (stranger / "thesis.tex").read_text() == "precious"


def test_resume_after_a_kill_during_layout(reference, tmp_path):
    import shutil

    out = tmp_path / "half"
    generate_dataset(out, small_plan(), seed=7, workers=1, simulator=TOY)
    for name in ("signals.zarr", "blocks"):  # as if killed right after the manifest
        shutil.rmtree(out / name)
    (out / "labels.parquet").unlink()
    report = generate_dataset(out, resume=True, workers=1, simulator=TOY)
    assert report.status == "complete" and report.blocks_written == 4
    assert_array_equal(read_all(out)[0], reference[1])
    assert_frame_equal(read_all(out)[1], reference[2])


def test_overwrite_replaces_a_dataset(reference, tmp_path):
    out = tmp_path / "ow"
    generate_dataset(out, small_plan(n_runs=4), seed=1, workers=1, simulator=TOY)
    generate_dataset(
        out, small_plan(), seed=7, workers=1, overwrite=True, simulator=TOY
    )
    assert_array_equal(read_all(out)[0], reference[1])
    assert sorted(p.name for p in (out / "blocks").iterdir()) == [
        f"{b:06d}.json" for b in range(4)
    ]


def test_simulator_warnings_are_one_line_per_kind_not_one_per_run(reference, tmp_path):
    _, signals, _ = reference
    out = tmp_path / "warn"
    with pytest.warns(UserWarning) as caught:
        generate_dataset(
            out,
            small_plan(),
            seed=7,
            workers=1,
            simulator=ToySimulator(warn_runs=frozenset({2, 3, 5})),
        )
    lines = [str(w.message) for w in caught if "light load" in str(w.message)]
    assert lines == [
        "3 of 10 runs: toy simulator: light load (0.12 GPa) "
        "(the run's own numbers in its block record)"
    ]
    records = [json.loads(p.read_text()) for p in sorted(out.glob("**/blocks/*.json"))]
    per_run = {
        r: w
        for rec in records
        for r, w in zip(rec["run_id"], rec["warnings"], strict=True)
    }
    assert per_run[5] == ["toy simulator: light load (0.15 GPa)"] and per_run[4] == []
    s2, _ = read_all(out)
    assert_array_equal(s2, signals)  # a warning changes no data


def test_bad_plan_fails_before_anything_is_written(tmp_path):
    out = tmp_path / "never"
    with pytest.raises(ValueError, match="empty range"):
        generate_dataset(
            out,
            Plan(parameters={"speed_rpm": Uniform(low=9.0, high=1.0)}),
            simulator=TOY,
        )
    with pytest.raises(ValueError, match="seed must be"):
        generate_dataset(out, small_plan(), seed=-1, simulator=TOY)
    assert not out.exists()


def test_fsspec_url_store(tmp_path):
    url = "memory://gearspall-test/ds"
    generate_dataset(url, small_plan(n_runs=4), seed=7, workers=1, simulator=TOY)
    ds = open_dataset(url)
    assert ds.status == "complete"
    local = tmp_path / "local"
    generate_dataset(local, small_plan(n_runs=4), seed=7, workers=1, simulator=TOY)
    assert_array_equal(ds.load(range(4)), read_all(local)[0])


# --------------------------------------------------------------------------- #
# labels are true
# --------------------------------------------------------------------------- #
def test_resimulating_a_label_row_gives_the_stored_signal(reference):
    _, signals, labels = reference
    for run_id in (0, 5, 9):
        again = resimulate(labels.loc[run_id], TOY)
        assert_array_equal(again, signals[run_id])


# --------------------------------------------------------------------------- #
# review fixes: nothing is removed before every argument is checked, etc.
# --------------------------------------------------------------------------- #
def _snapshot(path):
    return {
        p.relative_to(path): p.read_bytes()
        for p in sorted(path.rglob("*"))
        if p.is_file()
    }


@pytest.mark.parametrize(
    "bad, match",
    [
        ({"seed": -1}, "seed must be"),
        ({"workers": 0}, "workers must be"),
        ({"n": -1}, "n must be"),
        ({"n": 0}, "no runs"),
        ("draw", "cannot be simulated"),  # the plan's draws are refused
    ],
)
def test_overwrite_with_a_bad_argument_keeps_the_dataset(
    reference, tmp_path, monkeypatch, bad, match
):
    import shutil

    import synth.dataset.draw as draw_module

    out = tmp_path / "keep"
    shutil.copytree(reference[0], out)
    before = _snapshot(out)
    kw = {"plan": small_plan(), "seed": 7, "workers": 1}
    if bad == "draw":
        monkeypatch.setattr(draw_module, "spall_refusal", lambda *a: "refused")
    else:
        kw |= bad
    with pytest.raises(ValueError, match=match):
        generate_dataset(out, overwrite=True, simulator=TOY, **kw)
    assert _snapshot(out) == before


def test_overwrite_deletes_only_the_datasets_own_entries(reference, tmp_path):
    out = tmp_path / "mine"
    generate_dataset(out, small_plan(n_runs=4), seed=1, workers=1, simulator=TOY)
    (out / "notes.txt").write_text("keep me")
    (out / "blocks" / "README").write_text("inside blocks/")  # the dataset's own dir
    generate_dataset(
        out, small_plan(), seed=7, workers=1, overwrite=True, simulator=TOY
    )
    assert (out / "notes.txt").read_text() == "keep me"
    assert not (out / "blocks" / "README").exists()
    assert_array_equal(read_all(out)[0], reference[1])


def test_resume_on_a_missing_path_is_an_error(tmp_path):
    with pytest.raises(ValueError, match="nothing to resume at"):
        generate_dataset(tmp_path / "absent", resume=True, simulator=TOY)
    assert not (tmp_path / "absent").exists()


def test_resume_of_a_complete_dataset_touches_nothing(reference, tmp_path):
    import shutil

    out = tmp_path / "done"
    shutil.copytree(reference[0], out)
    before = _snapshot(out)
    report = generate_dataset(out, resume=True, workers=1, simulator=TOY)
    assert report.status == "complete" and report.blocks_written == 0
    assert report.n_ok == 10
    assert _snapshot(out) == before


def test_resume_refuses_a_dataset_of_other_simulator_code(
    reference, tmp_path, monkeypatch
):
    import shutil

    import synth.dataset.generate as dataset_module

    out = tmp_path / "old"
    shutil.copytree(reference[0], out)
    (out / "blocks" / "000002.json").unlink()  # a partial dataset
    code = json.loads((out / "manifest.json").read_text())["code"]
    assert code == dataset_module.code_fingerprint(TOY)
    assert len(code["sources_sha256"]) == 64 and code["gearspall_version"]
    before = _snapshot(out)
    changed = dict(code, sources_sha256="0" * 64)
    monkeypatch.setattr(dataset_module, "code_fingerprint", lambda sim=None: changed)
    with pytest.raises(ValueError, match="other simulator code") as exc:
        generate_dataset(out, resume=True, workers=1, simulator=TOY)
    assert "\n" not in str(exc.value) and "--overwrite" in str(exc.value)
    assert _snapshot(out) == before


class _Refusing:
    """A simulator whose sensor model refuses run 2 (resonance above 0.45 fs_in)."""

    def channels(self, unit):
        return TOY.channels(unit)

    def __call__(self, spec, *, rng):
        from dataclasses import replace

        if spec.run_id == 2:
            spec = replace(spec, resonance_frequency=1e6)
        return TOY(spec, rng=rng)


def test_a_value_error_in_a_run_is_a_recorded_failure(reference, tmp_path):
    report = generate_dataset(
        tmp_path / "refused", small_plan(), seed=7, workers=1, simulator=_Refusing()
    )
    assert report.status == "complete" and report.n_failed == 1
    ((run_id, reason),) = report.failures
    assert run_id == 2 and "resonance_frequency" in reason and "\n" not in reason
    s2, _ = read_all(tmp_path / "refused")
    assert np.isnan(s2[2]).all()
    assert_array_equal(s2[3:], reference[1][3:])


def test_labels_and_manifest_record_orientation_and_filters(reference):
    out, _, labels = reference
    orient = labels["channel_orientations"].iloc[0].split(" | ")
    assert len(orient) == 5 and orient[1].startswith("pinion bearing housing, y")
    manifest = json.loads((out / "manifest.json").read_text())
    assert orient == [c["orientation"] for c in manifest["channels"]]
    assert "zero-phase" in manifest["sensor"]["filters"]["anti_alias"]
    assert "causal" in manifest["sensor"]["filters"]["transfer_path"]


def test_the_draws_acceptance_checks_through_a_mapper_give_the_same_runs(
    monkeypatch,
):
    # generate_dataset sends the checks of the first draws through its process
    # pool; the runs must not depend on how (here: in reverse order) or where
    import dataclasses

    import synth.dataset.draw as draw_module
    from synth.dataset import draw_runs

    real = draw_module.spall_refusal
    refused = []

    def sometimes(pair, spall):  # a third of the spalls refused: redraws happen
        if int(spall.width * 1e9) % 3 == 0:
            refused.append(spall)
            return "refused"
        return real(pair, spall)

    monkeypatch.setattr(draw_module, "spall_refusal", sometimes)
    calls = []

    def reversed_map(fn, items):
        items = list(items)
        calls.append(len(items))
        return iter([fn(x) for x in reversed(items)][::-1])

    plan = small_plan(n_runs=40)
    want = draw_runs(plan, 3)
    got = draw_runs(plan, 3, mapper=reversed_map)
    assert calls == [40] and refused
    frame = lambda runs: pd.DataFrame([dataclasses.asdict(r) for r in runs])  # noqa: E731
    assert_frame_equal(frame(got), frame(want))
