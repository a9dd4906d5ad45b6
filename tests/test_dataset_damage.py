"""Damaged datasets: detected, named, and repaired bit-identically (issue 12).

Every kind of damage the issue lists is done to a copy of one undamaged
dataset (ToySimulator, 10 runs in blocks of 3: blocks 0-3 hold runs 0-2, 3-5,
6-8, 9). ``gearspall dataset-info DIR --verify`` must exit 1 naming the
damaged file and run indices; ``--resume`` must then give a dataset whose
chunk files, labels and block outcomes are byte for byte the undamaged
ones (the manifest differs only in its time stamps and timings).
"""

import json
import os
import shutil

import numpy as np
import pytest
from toy import ToySimulator, small_plan

from synth import cli
from synth.dataset import generate_dataset, open_dataset, verify_dataset

TOY = ToySimulator()
CHUNK = "signals.zarr/signals/c/{}/0/0"
VOLATILE_MANIFEST = ("created", "updated")
VOLATILE_COUNTS = ("compute_seconds",)


def _snapshot(path):
    """Every file's bytes, with the manifest and block records minus timings."""
    out = {}
    for root, _, files in os.walk(path):
        for name in files:
            full = os.path.join(root, name)
            rel = os.path.relpath(full, path).replace(os.sep, "/")
            with open(full, "rb") as f:
                data = f.read()
            if rel == "manifest.json":
                m = json.loads(data)
                for k in VOLATILE_MANIFEST:
                    m.pop(k)
                for k in VOLATILE_COUNTS:
                    m["counts"].pop(k)
                data = m
            elif rel.startswith("blocks/"):
                rec = json.loads(data)
                rec.pop("seconds")
                data = rec
            out[rel] = data
    return out


@pytest.fixture(scope="module")
def datasets(tmp_path_factory):
    base = tmp_path_factory.mktemp("damage")
    ref, other = base / "ref", base / "other"
    generate_dataset(ref, small_plan(), seed=7, workers=1, simulator=TOY)
    generate_dataset(other, small_plan(), seed=8, workers=1, simulator=TOY)
    return ref, other


def _flip(path, at=0.5):
    data = bytearray(path.read_bytes())
    data[int(len(data) * at)] ^= 0xFF
    path.write_bytes(bytes(data))


def _truncate(path):
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


DAMAGE = {
    "deleted chunk": (lambda d, o: (d / CHUNK.format(1)).unlink(), "3-5"),
    "chunk from another dataset": (
        lambda d, o: shutil.copyfile(o / CHUNK.format(2), d / CHUNK.format(2)),
        "6-8",
    ),
    "byte-flipped chunk": (lambda d, o: _flip(d / CHUNK.format(2)), "6-8"),
    "truncated chunk": (lambda d, o: _truncate(d / CHUNK.format(0)), "0-2"),
    "labels from another seed": (
        lambda d, o: shutil.copyfile(o / "labels.parquet", d / "labels.parquet"),
        "labels.parquet",
    ),
    "deleted labels": (lambda d, o: (d / "labels.parquet").unlink(), "labels.parquet"),
    "deleted signals.zarr": (lambda d, o: shutil.rmtree(d / "signals.zarr"), "0-9"),
    "corrupt manifest": (lambda d, o: _truncate(d / "manifest.json"), "manifest.json"),
    "deleted block record": (lambda d, o: (d / "blocks/000003.json").unlink(), "9"),
}


@pytest.mark.parametrize("kind", list(DAMAGE))
def test_damage_is_detected_by_verify_and_repaired_by_resume(
    kind, datasets, tmp_path, capsys
):
    ref, other = datasets
    want = _snapshot(ref)
    d = tmp_path / "ds"
    shutil.copytree(ref, d)
    damage, named = DAMAGE[kind]
    damage(d, other)

    status = cli.main(["dataset-info", str(d), "--verify"])
    out, err = capsys.readouterr()
    assert status == 1, (out, err)
    assert "Traceback" not in out + err
    assert named in out, out

    with pytest.warns(UserWarning, match="repairing 1 damaged file"):
        report = generate_dataset(d, resume=True, workers=1, simulator=TOY)
    assert report.status == "complete" and report.n_ok == 10
    assert _snapshot(d) == want

    status = cli.main(["dataset-info", str(d), "--verify"])
    out, err = capsys.readouterr()
    assert status == 0, (out, err)
    assert "verified" in out


def test_an_undamaged_dataset_verifies(datasets, capsys):
    ref, _ = datasets
    v = verify_dataset(ref)
    assert v.ok and v.damaged_runs == () and v.checksummed
    status = cli.main(["dataset-info", str(ref), "--verify"])
    out, _ = capsys.readouterr()
    assert status == 0 and "4 blocks and the labels verified" in out


def test_manifest_records_a_checksum_per_block_and_for_the_labels(datasets):
    ref, _ = datasets
    m = json.loads((ref / "manifest.json").read_text())
    sums = m["checksums"]
    assert sums["algorithm"] == "blake2b-256"
    assert sorted(sums["blocks"]) == ["0", "1", "2", "3"]
    assert all(len(b["signals"]) == 64 for b in sums["blocks"].values())
    import hashlib

    labels = (ref / "labels.parquet").read_bytes()
    assert (
        sums["labels"]["blake2b"] == hashlib.blake2b(labels, digest_size=32).hexdigest()
    )
    assert sums["labels"]["bytes"] == len(labels)
    # the block checksum is that of the decoded float32 signals of its runs
    ds = open_dataset(ref)
    x = np.ascontiguousarray(ds.load([3, 4, 5]), dtype=np.float32)
    assert (
        sums["blocks"]["1"]["signals"]
        == hashlib.blake2b(x.tobytes(), digest_size=32).hexdigest()
    )


@pytest.mark.parametrize(
    ("kind", "where"),
    [
        ("deleted chunk", "c/1/0/0"),
        ("truncated chunk", "c/0/0/0"),
        ("deleted signals.zarr", "signals.zarr"),
    ],
)
def test_open_dataset_refuses_missing_or_resized_chunks_naming_file_and_runs(
    kind, where, datasets, tmp_path
):
    ref, other = datasets
    d = tmp_path / "ds"
    shutil.copytree(ref, d)
    DAMAGE[kind][0](d, other)
    with pytest.raises(ValueError) as exc:
        open_dataset(d)
    msg = str(exc.value)
    assert "\n" not in msg and where in msg and "--resume" in msg
    assert f"runs {DAMAGE[kind][1]}" in msg


def test_reading_a_truncated_chunk_is_a_one_line_error_naming_it(datasets, tmp_path):
    ref, _ = datasets
    d = tmp_path / "ds"
    shutil.copytree(ref, d)
    _truncate(d / CHUNK.format(0))
    ds = open_dataset(d, check=False)
    with pytest.raises(ValueError, match=r"c/0/0/0.*runs 0-2") as exc:
        ds.load([1])
    assert "\n" not in str(exc.value)
    assert len(ds.load([4])) == 1  # the other blocks still read


def test_corrupt_manifest_is_one_line_naming_the_file(datasets, tmp_path, capsys):
    ref, _ = datasets
    d = tmp_path / "ds"
    shutil.copytree(ref, d)
    _truncate(d / "manifest.json")
    with pytest.raises(ValueError, match=r"manifest\.json") as exc:
        open_dataset(d)
    assert "\n" not in str(exc.value)
    status = cli.main(["dataset-info", str(d)])
    _, err = capsys.readouterr()
    assert status == 2 and "manifest.json" in err and len(err.splitlines()) == 1


def test_labels_from_another_seed_are_refused_on_open(datasets, tmp_path):
    ref, other = datasets
    d = tmp_path / "ds"
    shutil.copytree(ref, d)
    shutil.copyfile(other / "labels.parquet", d / "labels.parquet")
    with pytest.raises(ValueError, match=r"labels\.parquet.*checksum"):
        open_dataset(d)


def test_a_dataset_without_checksums_says_so_in_one_line(datasets, tmp_path, capsys):
    ref, _ = datasets
    d = tmp_path / "old"
    shutil.copytree(ref, d)
    m = json.loads((d / "manifest.json").read_text())
    del m["checksums"]
    (d / "manifest.json").write_text(json.dumps(m))
    for rec in (d / "blocks").glob("*.json"):
        r = json.loads(rec.read_text())
        for k in ("signals", "chunk_bytes"):
            r.pop(k, None)
        rec.write_text(json.dumps(r))
    assert len(open_dataset(d)) == 10  # opens as before
    status = cli.main(["dataset-info", str(d), "--verify"])
    out, err = capsys.readouterr()
    assert status == 0, err
    notes = [ln for ln in out.splitlines() if "without checksums" in ln]
    assert len(notes) == 1
    # presence is still checked: a deleted chunk of ok runs is damage
    (d / CHUNK.format(1)).unlink()
    status = cli.main(["dataset-info", str(d), "--verify"])
    out, _ = capsys.readouterr()
    assert status == 1 and "3-5" in out


def test_a_block_of_failed_runs_has_no_chunk_and_verifies(tmp_path):
    # zarr stores no chunk for a block that is all fill value (NaN): that is
    # not damage
    d = tmp_path / "ds"
    sim = ToySimulator(fail_runs=frozenset({3, 4, 5}))
    generate_dataset(d, small_plan(), seed=7, workers=1, simulator=sim)
    assert not (d / CHUNK.format(1)).exists()
    assert verify_dataset(d).ok
    open_dataset(d)


def test_a_file_where_the_directory_should_be_is_one_line_and_writes_nothing(
    tmp_path, capsys
):
    # root may write anywhere, but not below a regular file
    blocker = tmp_path / "blocker"
    blocker.write_text("not a directory")
    status = cli.main(
        ["dataset", "--out", str(blocker / "ds"), "--plan", "incipient", "--n", "2"]
    )
    _, err = capsys.readouterr()
    assert status == 2 and len(err.strip().splitlines()) == 1, err
    assert str(blocker) in err and "Traceback" not in err
    assert blocker.read_text() == "not a directory"
