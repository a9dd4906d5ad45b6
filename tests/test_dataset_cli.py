"""``gearspall dataset`` and ``gearspall dataset-info`` (real physics, small runs)."""

import json

import pandas as pd
import pytest

from synth import cli

FLAGS = [
    "--out",
    "--plan",
    "--n",
    "--seed",
    "--workers",
    "--scheduler",
    "--resume",
    "--overwrite",
]


def _run(capsys, *argv):
    status = cli.main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_help_lists_every_flag_with_units(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["dataset", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for flag in FLAGS:
        assert flag in out
    assert "mm, deg" in out  # plan units are stated
    with pytest.raises(SystemExit):
        cli.main(["dataset-info", "--help"])
    assert "--plot" in capsys.readouterr().out


@pytest.mark.parametrize(
    "text, match",
    [
        ("[operating]\nsped_rpm = 600\n", "unknown key 'operating.sped_rpm'"),
        ("[operating]\nspeed_rpm = { uniform = [3000, 300] }\n", "empty range"),
        ("[spall]\nwidth_mm = 1\ndepth_mm = 0.8\n", "cannot be described"),
        ("[spall]\nx_start_mm = 73\n", "cannot fit the active flank"),
        ('[sensor]\nsnr_db = "10 dB"\n', "sensor.snr_db must be a number"),
    ],
)
def test_bad_plan_is_one_line_exit_2_before_any_work(tmp_path, capsys, text, match):
    plan = tmp_path / "bad.toml"
    plan.write_text(text)
    out = tmp_path / "ds"
    status, _, err = _run(capsys, "dataset", "--out", str(out), "--plan", str(plan))
    assert status == 2
    assert len(err.strip().splitlines()) == 1
    assert err.startswith("gearspall dataset: error: plan: ") and match in err
    assert not out.exists()


def test_missing_plan_file_is_one_line(tmp_path, capsys):
    status, _, err = _run(
        capsys,
        "dataset",
        "--out",
        str(tmp_path / "ds"),
        "--plan",
        str(tmp_path / "nope.toml"),
    )
    assert status == 2 and len(err.strip().splitlines()) == 1


def test_resume_and_overwrite_exclude_each_other(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["dataset", "--out", str(tmp_path), "--resume", "--overwrite"])
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_incipient_plan_end_to_end_then_info(tmp_path, capsys):
    # a bundled plan by name (the default until issue 15; the default now is
    # the benchmark plan, whose machines alone are 224 runs of 2.2 s)
    out = tmp_path / "ds"
    status, stdout, err = _run(
        capsys,
        "dataset",
        "--plan",
        "incipient",
        "--out",
        str(out),
        "--n",
        "3",
        "--workers",
        "1",
        "--seed",
        "5",
    )
    assert status == 0, err
    assert "complete, 3 runs (3 ok, 0 failed, 0 pending)" in stdout
    assert "3/3" in err  # the progress bar
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["seed"] == 5 and manifest["plan"]["n_runs"] == 3
    assert manifest["simulator"] == "synth.dataset.PhysicsSimulator"
    labels = pd.read_parquet(out / "labels.parquet")
    assert labels["speed_rpm"].between(300, 3000).all()
    assert labels["snr_db"].between(0, 20).all()

    # an existing dataset is never overwritten without a flag
    status, _, err = _run(
        capsys, "dataset", "--plan", "incipient", "--out", str(out), "--n", "3"
    )
    assert status == 2 and "--resume" in err and len(err.strip().splitlines()) == 1
    # a complete dataset resumes to itself
    status, stdout, _ = _run(capsys, "dataset", "--out", str(out), "--resume")
    assert status == 0 and "0 blocks written" in stdout
    # resuming with another seed is refused
    status, _, err = _run(
        capsys, "dataset", "--out", str(out), "--resume", "--seed", "6"
    )
    assert status == 2 and "seed differs" in err

    png = tmp_path / "coverage.png"
    status, stdout, _ = _run(capsys, "dataset-info", str(out), "--plot", str(png))
    assert status == 0
    assert "runs: 3 = 3 ok + 0 failed + 0 pending" in stdout
    assert "class balance:" in stdout and "operating.speed_rpm" in stdout
    assert "acc_pinion_y [m/s^2]" in stdout
    assert png.stat().st_size > 10_000


def test_dataset_info_on_a_missing_dataset_is_one_line(tmp_path, capsys):
    status, _, err = _run(capsys, "dataset-info", str(tmp_path / "none"))
    assert status == 2 and "not a gearspall dataset" in err


def test_overwrite_with_a_bad_seed_keeps_the_dataset(tmp_path, capsys):
    out = tmp_path / "ds"
    args = ["dataset", "--out", str(out), "--n", "2", "--workers", "1"]
    status, _, err = _run(capsys, *args, "--plan", str(_tiny_plan(tmp_path)))
    assert status == 0, err
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    status, _, err = _run(capsys, *args, "--overwrite", "--seed", "-1")
    assert status == 2 and "seed must be an integer >= 0" in err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    status, _, err = _run(capsys, "dataset", "--out", str(tmp_path / "no"), "--resume")
    assert status == 2 and "nothing to resume at" in err
    assert not (tmp_path / "no").exists()


def _tiny_plan(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(
        "duration_s = 0.02\nfs_hz = 5000\nblock_size = 1\nhealthy_fraction = 1.0\n"
    )
    return path
