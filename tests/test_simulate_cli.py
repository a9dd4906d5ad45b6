"""``gearspall simulate``/``bifurcation``/``response`` and the recording format."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from synth import cli
from synth.dynamics import simulate
from synth.params import GearPair
from synth.stiffness import rectangular_stiffness

GOLDEN = Path(__file__).parent / "data" / "golden_recording.csv"


def _head(path):
    meta, header = [], None
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            meta.append(line[1:].split(":", 1)[0].strip())
        else:
            header = line
            break
    return meta, header


def test_writer_matches_golden_format(tmp_path):
    pair = GearPair.paper()
    r = simulate(
        pair,
        speed_rpm=600,
        duration=0.002,
        fs=10_000,
        stiffness=rectangular_stiffness(pair),
    )
    out = tmp_path / "tiny.csv"
    r.to_csv(out)
    assert _head(out) == _head(GOLDEN)
    lines = out.read_text().splitlines()
    assert lines[1] == "# sample_rate_hz: 10000" and lines[2] == "# speed_rpm: 600"
    data = np.loadtxt(out, delimiter=",", comments="#", skiprows=6)
    assert data.shape == (20, 10)
    np.testing.assert_array_equal(data[:, 0], r.time)  # %.17g: lossless
    np.testing.assert_array_equal(data[:, 6], r.ay_p)


def test_reader_reads_writer_output(tmp_path):
    io = pytest.importorskip("diagnose.io")
    pair = GearPair.paper()
    r = simulate(
        pair,
        speed_rpm=600,
        duration=0.01,
        fs=10_000,
        stiffness=rectangular_stiffness(pair),
    )
    r.to_csv(tmp_path / "r.csv.gz")
    rec = io.read_recording(tmp_path / "r.csv.gz")
    assert rec.fs == pytest.approx(10_000)
    np.testing.assert_array_equal(rec.channel("ay_p"), r.ay_p)


def test_simulate_cli_writes_csv_and_plot(tmp_path, capsys):
    out, png = tmp_path / "sig.csv", tmp_path / "sig.png"
    code = cli.main(
        [
            "simulate",
            "--rpm",
            "600",
            "--spall",
            "paper",
            "--duration",
            "0.2",
            "--fs",
            "10000",
            "--out",
            str(out),
            "--plot",
            str(png),
        ]
    )
    assert code == 0
    assert out.exists() and png.stat().st_size > 1000
    assert _head(out)[1] == _head(GOLDEN)[1]


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--rpm", "-600"], "--rpm must be > 0"),
        (["--rpm", "600", "--duration", "0"], "--duration must be > 0"),
        (["--rpm", "nan"], "finite"),
        (["--rpm", "600", "--fs", "1000", "--max-frequency", "800"], "below twice"),
        (["--rpm", "600", "--spall", "1,2"], "--spall must be"),
        # fs must resolve the mesh frequency even without --max-frequency
        (["--rpm", "600", "--fs", "400"], "twice the mesh frequency (270 Hz"),
        (["--rpm", "600", "--fs", "540"], "twice the mesh frequency"),
        (["--rpm", "600", "--end-rpm", "3000", "--fs", "2000"], "at 3000 rpm"),
        # 20 kW at 1 rpm is 191 kN m: the cause named, not "reduce the step"
        (["--rpm", "1"], "input torque of 1.91e+05 N m"),
        (["--rpm", "600", "--torque", "5000"], "beyond the 3e+04 N the teeth"),
        (["--rpm", "600", "--fs", "2e6"], "--fs must be <= 1e+06 Hz"),
        (["--rpm", "600", "--errors", "--seed", "-1"], "--seed must be"),
        (["--rpm", "600", "--eccentricity", "nan"], "--eccentricity must be"),
    ],
)
def test_simulate_cli_bad_input_one_line(tmp_path, capsys, argv, match):
    code = cli.main(["simulate", *argv, "--out", str(tmp_path / "x.csv")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and match in err


def test_bifurcation_and_response_cli(tmp_path):
    bif, csv, wf, panel = (tmp_path / n for n in ("b.png", "b.csv", "w.png", "p.png"))
    code = cli.main(
        [
            "bifurcation",
            "--param",
            "omega",
            "--from",
            "0.6",
            "--to",
            "1.2",
            "--steps",
            "2",
            "--out",
            str(bif),
            "--csv",
            str(csv),
            "--waterfall",
            str(wf),
            "--transient",
            "50",
            "--record",
            "64",
            "--workers",
            "1",
        ]
    )
    assert code == 0 and bif.exists() and wf.exists()
    import pandas as pd

    df = pd.read_csv(csv)
    assert len(df) == 2 and df["regime"].notna().all()
    code = cli.main(
        [
            "response",
            "--omega",
            "1.2",
            "--out",
            str(panel),
            "--transient",
            "50",
            "--record",
            "64",
        ]
    )
    assert code == 0 and panel.stat().st_size > 1000
    assert cli.main(["response", "--omega", "-1", "--out", str(panel)]) == 2


def test_help_lists_flags():
    h = subprocess.run(
        [sys.executable, "-m", "synth.cli", "simulate", "--help"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    for flag in ("--rpm", "--spall", "--duration", "--fs", "--out", "--plot"):
        assert flag in h


def test_simulate_cli_accepts_the_documented_minimum_speed(tmp_path):
    pair = GearPair.paper()
    f_cap = pair.max_mesh_force
    assert f_cap == pytest.approx(1e9 * 0.02 * 0.005 * 0.3)
    # 20 kW needs >= 99.7 rpm; just above it runs (no divergence at that torque)
    out = tmp_path / "slow.csv"
    argv = ["simulate", "--rpm", "105", "--duration", "0.05", "--out", str(out)]
    assert cli.main(argv) == 0 and out.exists()


def test_simulate_spall_contact_flag_selects_the_contact_model(tmp_path):
    from synth.dynamics import MeshModel
    from synth.params import Spall

    out = {}
    for model in ("paper", "slices"):
        path = tmp_path / f"{model}.csv"
        argv = ["simulate", "--rpm", "600", "--spall", "paper", "--duration", "0.05"]
        assert cli.main([*argv, "--spall-contact", model, "--out", str(path)]) == 0
        out[model] = np.loadtxt(path, delimiter=",", comments="#", skiprows=6)
    want = simulate(
        GearPair.paper(),
        Spall.paper(),
        speed_rpm=600,
        duration=0.05,
        fs=10_000,
        mesh=MeshModel(spall_contact="slices"),
    )
    scale = np.sqrt(np.mean(want.ay_p**2))
    np.testing.assert_allclose(
        out["slices"][:, 6], want.ay_p, rtol=0, atol=1e-9 * scale
    )
    assert not np.allclose(out["paper"][:, 6], out["slices"][:, 6])
