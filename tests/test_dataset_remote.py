"""Datasets on an fsspec file system that is not the local disk (issue 12).

fsspec's in-memory file system (``memory://``) stands in for object storage:
the store reaches it through the same calls as S3 or GCS (``pipe_file``,
``cat_file``, ``find``, ``rm``, Zarr's FsspecStore). One worker, since the
memory file system lives in this process.
"""

import fsspec
import pytest
from toy import ToySimulator, small_plan

from synth import cli
from synth.dataset import generate_dataset, open_dataset, store, verify_dataset

TOY = ToySimulator()


@pytest.fixture
def remote():
    url = "memory://gearspall-remote/ds"
    fs = fsspec.filesystem("memory")
    fs.rm("/gearspall-remote", recursive=True) if fs.exists(
        "/gearspall-remote"
    ) else None
    yield url, fs
    if fs.exists("/gearspall-remote"):
        fs.rm("/gearspall-remote", recursive=True)


def _files(fs, root):
    return {
        p[len(root) + 1 :]: fs.cat_file(p)
        for p in fs.find(root)
        if not p.endswith(("manifest.json",)) and "/blocks/" not in p
    }


def test_write_open_info_verify_and_repair_on_a_remote_file_system(
    remote, tmp_path, capsys
):
    url, fs = remote
    generate_dataset(url, small_plan(), seed=7, workers=1, simulator=TOY)
    local = tmp_path / "local"
    generate_dataset(local, small_plan(), seed=7, workers=1, simulator=TOY)
    ds = open_dataset(url)
    assert ds.status == "complete" and len(ds) == 10
    # the same bytes as on a local disk (but the creation time in the copy
    # of the manifest that signals.zarr/zarr.json keeps)
    root = "/gearspall-remote/ds"
    want = _files(fs, root)
    here = _files(fsspec.filesystem("file"), str(local))
    group = "signals.zarr/zarr.json"
    assert {k: v for k, v in want.items() if k != group} == {
        k: v for k, v in here.items() if k != group
    }

    assert cli.main(["dataset-info", url]) == 0
    out, _ = capsys.readouterr()
    assert "runs: 10 = 10 ok" in out
    assert cli.main(["dataset-info", url, "--verify"]) == 0
    out, _ = capsys.readouterr()
    assert "4 blocks and the labels verified" in out

    fs.rm(f"{root}/{store.chunk_path(2)}")
    data = bytearray(fs.cat_file(f"{root}/{store.chunk_path(0)}"))
    data[len(data) // 2] ^= 0xFF
    fs.pipe_file(f"{root}/{store.chunk_path(0)}", bytes(data))
    with pytest.raises(ValueError, match=r"c/2/0/0: is missing \(runs 6-8\)"):
        open_dataset(url)
    check = verify_dataset(url)
    assert check.damaged_runs == (0, 1, 2, 6, 7, 8)
    assert cli.main(["dataset-info", url, "--verify"]) == 1
    capsys.readouterr()
    with pytest.warns(UserWarning, match="repairing 2 damaged files"):
        report = generate_dataset(url, resume=True, workers=1, simulator=TOY)
    assert report.blocks_written == 2 and report.status == "complete"
    assert _files(fs, root) == want
    assert verify_dataset(url).ok


def test_an_uninstalled_file_system_names_the_cloud_extra(monkeypatch, capsys):
    def missing(url, **kw):
        raise ImportError("Install s3fs to access S3")

    monkeypatch.setattr(fsspec.core, "url_to_fs", missing)
    for argv in (
        ["dataset", "--out", "s3://bucket/ds", "--plan", "incipient", "--n", "2"],
        ["dataset-info", "s3://bucket/ds"],
        ["dataset-info", "s3://bucket/ds", "--verify"],
    ):
        status = cli.main(argv)
        _, err = capsys.readouterr()
        assert status == 2 and len(err.strip().splitlines()) == 1, err
        assert "pip install 'gearspall[cloud]'" in err and "s3://" in err


def test_s3_without_the_extra_is_one_line_naming_it(capsys):
    try:
        import s3fs  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.skip("s3fs is installed (the cloud extra)")
    status = cli.main(["dataset-info", "s3://bucket/ds"])
    _, err = capsys.readouterr()
    assert status == 2 and "gearspall[cloud]" in err
    assert len(err.strip().splitlines()) == 1
