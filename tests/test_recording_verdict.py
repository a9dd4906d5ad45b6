"""The band-scan verdict on recordings: the 23-tooth rig case, the command line, and
SpectraQuest leave-one-load-out (on the full recordings: skipped without ../shared).

:mod:`diagnose.recording_verdict`, :mod:`diagnose.commands.baseline`,
:mod:`diagnose.mesh_fit`, ``gearspall analyze --baseline``.
"""

import json
import warnings

import numpy as np
import pytest
import scipy.io.wavfile
from real_data import full_spectraquest_dir, needs_full_spectraquest
from rig import F_RES, RPM, Z_PINION, rig_signal
from rig import FS as RIG_FS

from diagnose.band_baseline import BaselineWarning
from diagnose.io import Recording, RecordingWarning, read_recording
from diagnose.mesh_fit import check_mesh_fit
from diagnose.recording_verdict import (
    band_verdict,
    baseline_from_recordings,
    channel_of,
    refined_pinion_hz,
)
from diagnose.report import analyze_recording
from diagnose.report_text import format_summary
from synth.cli import main


def _rec(x, fs, source=""):
    return Recording(
        data=x[np.newaxis], fs=fs, channels=("acc",), units=("m/s^2",), source=source
    )


# ------------------------------------------------------------------ the 23-tooth rig


@pytest.fixture(scope="module")
def rig():
    """Analyses of a healthy and a faulty 10 s record against a 30 s healthy baseline."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BaselineWarning)
        base = baseline_from_recordings(
            [_rec(rig_signal(30.0, seed=0), RIG_FS)], teeth=(Z_PINION, None),
            rpm=RPM, channel="acc",
        )  # fmt: skip
        return {
            name: analyze_recording(
                _rec(rig_signal(10.0, impact=impact, seed=seed), RIG_FS, name),
                teeth=(Z_PINION,),
                rpm=RPM,
                baseline=base,
            )
            for name, impact, seed in (("healthy", 0.0, 1), ("faulty", 0.6, 2))
        }


def test_rig_mesh_speed_and_sidebands_without_the_gear_count(rig):
    r = rig["faulty"]
    assert r["teeth"] == {"pinion": 23, "gear": None}
    assert r["rpm_refined"] == pytest.approx(2000.0, abs=0.2)
    assert r["mesh_frequency_hz"] == pytest.approx(23 * 2000 / 60, abs=0.05)
    assert r["shaft_frequency_hz"] == pytest.approx(2000 / 60, abs=0.005)
    assert r["gear_shaft_frequency_hz"] is None
    first = r["harmonics"][0]
    assert first["frequency_hz"] == pytest.approx(766.67, abs=0.05)
    assert first["db_above_floor"] > 40
    # pinion sidebands (AM 8 %: -28 dB re mesh), and no gear lines marked
    sb = {(s["shaft"], s["harmonic"], s["order_n"]): s for s in r["sidebands"]}
    assert {k[0] for k in sb} == {"pinion"}
    for n in (-1, 1):
        row = sb["pinion", 1, n]
        assert row["frequency_hz"] == pytest.approx(766.67 + n * 33.333, abs=0.05)
        assert row["db_re_mesh"] == pytest.approx(-28.0, abs=1.5)
    assert r["physics"] is None and r["indicators"]["gear"] == {}


def test_rig_envelope_verdict_agrees_with_the_panel_and_the_estimator(rig):
    faulty, healthy = rig["faulty"]["verdict"], rig["healthy"]["verdict"]
    assert set(faulty["shafts"]) == {"pinion"}  # gear count unknown: no gear verdict
    p = faulty["shafts"]["pinion"]
    assert faulty["spall_detected"] is True and p["fault"] is True
    lo, hi = p["band_hz"]
    assert lo <= F_RES <= hi  # the band holds the ringing mode
    assert p["score_db"] > p["healthy_db"] + 6  # dB
    assert healthy["spall_detected"] is False
    # the impulse-rate estimator sees the same periodicity (pinion, 1x) and the
    # summary names the band of each number: no "no significant periodicity"
    # beside a flagged envelope line
    assert rig["faulty"]["fault_frequency"]["nearest_shaft"] == "pinion"
    assert rig["faulty"]["fault_frequency_hz"] == pytest.approx(2000 / 60, rel=0.01)
    text = format_summary(rig["faulty"])
    assert "no significant periodicity" not in text
    assert f"pinion: LOCALIZED FAULT; band {lo:.0f}-{hi:.0f} Hz" in text
    assert "teeth 23/?" in text and "gear unknown (no gear count)" in text


def test_rig_figure_draws_the_verdicts_band(rig, tmp_path):
    from diagnose.report_plot import header_line, plot_analysis

    r = rig["faulty"]
    lo, hi = r["verdict"]["shafts"]["pinion"]["band_hz"]
    head = header_line(r)
    assert f"pinion: FAULT (band {lo:.0f}-{hi:.0f} Hz" in head
    assert "fs 25600 Hz" in head and "teeth 23/?" in head
    x = rig_signal(10.0, impact=0.6, seed=2)
    fig = plot_analysis(_rec(x, RIG_FS, "faulty"), r, tmp_path / "r.png")
    titles = [ax.get_title() for ax in fig.axes]
    assert any(
        f"band {lo:.0f}-{hi:.0f} Hz (pinion verdict's band)" in t for t in titles
    )
    assert any(t.startswith("zoom: mesh harmonic 1") for t in titles)
    assert (tmp_path / "r.png").stat().st_size > 10_000


# ------------------------------------------------------------------ command line


def _wav(path, x, fs):
    scipy.io.wavfile.write(path, int(fs), (x / 20).astype(np.float32))
    return path


@pytest.fixture(scope="module")
def wavs(tmp_path_factory):
    d = tmp_path_factory.mktemp("wav")
    return {
        "h1": _wav(d / "h1.wav", rig_signal(12.0, seed=10), RIG_FS),
        "h2": _wav(d / "h2.wav", rig_signal(12.0, seed=11), RIG_FS),
        "h3": _wav(d / "h3.wav", rig_signal(12.0, seed=14), RIG_FS),
        "short": _wav(d / "short.wav", rig_signal(3.0, seed=12), RIG_FS),
        "f": _wav(d / "f.wav", rig_signal(12.0, impact=0.6, seed=13), RIG_FS),
    }


def test_baseline_build_then_reuse(wavs, tmp_path, capsys):
    base = tmp_path / "base.json"
    argv = [
        "baseline",
        "build",
        wavs["h1"],
        wavs["h2"],
        "--teeth",
        "23",
        "--rpm",
        "2000",
    ]
    assert main([*map(str, argv), "--out", str(base)]) == 0
    out = capsys.readouterr().out
    assert "26 segments of 0.9113 s from 2 record(s), 24 candidate bands" in out
    saved = json.loads(base.read_text())
    assert saved["teeth"] == [23, None] and len(saved["records"]) == 2
    report = tmp_path / "r.json"
    args = [wavs["f"], "--teeth", "23", "--rpm", "2000", "--baseline", base]
    # the middle 6 s of the faulty record: 6 segments of 0.9 s
    args += ["--start", "3", "--duration", "6", "--json", report]
    assert main(["analyze", *map(str, args)]) == 0
    r = json.loads(report.read_text())
    assert r["span_s"] == [3.0, 9.0] and r["duration_s"] == pytest.approx(6.0)
    v = r["verdict"]
    assert v["baseline_segments"] == 26 and v["shafts"]["pinion"]["n_segments"] == 6
    assert v["spall_detected"] is True
    assert "pinion: LOCALIZED FAULT; band" in capsys.readouterr().out


def test_phase_locked_baseline_build_then_reuse(wavs, tmp_path, capsys):
    base = tmp_path / "locked.json"
    argv = ["baseline", "build", wavs["h1"], wavs["h2"], "--teeth", "23"]
    argv += ["--rpm", "2000", "--statistic", "phase-locked", "--out", base]
    assert main(list(map(str, argv))) == 0
    assert "statistic phase-locked" in capsys.readouterr().out
    assert json.loads(base.read_text())["statistic"] == "phase-locked"
    verdicts = {}
    for name in ("f", "h3"):
        report = tmp_path / f"{name}.json"
        args = [wavs[name], "--teeth", "23", "--rpm", "2000", "--baseline", base]
        assert main(["analyze", *map(str, [*args, "--json", report])]) == 0
        verdicts[name] = json.loads(report.read_text())["verdict"]
    text = capsys.readouterr().out
    assert "floor units, phase-locked" in text and "statistic phase-locked" in text
    # the once-per-revolution impacts keep their phase: flagged; a healthy record not
    f = verdicts["f"]["shafts"]["pinion"]
    assert verdicts["f"]["spall_detected"] is True and f["harmonics"] == [1]
    assert f["score"] > f["healthy_score"] and f["statistic"] == "phase-locked"
    assert verdicts["h3"]["spall_detected"] is False
    # a saved baseline's statistic is not overridden
    args = [wavs["f"], "--teeth", "23", "--rpm", "2000", "--baseline", base]
    assert main(["analyze", *map(str, [*args, "--statistic", "line-db"])]) == 2
    err = capsys.readouterr().err.strip()
    assert "built with statistic 'phase-locked', not 'line-db'" in err
    assert "\n" not in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--baseline", "{short}"], "the baseline gives 3 healthy segment(s) of 0.9"),
        (["--start", "20"], "--start 20 s is outside the record"),
        (["--start", "10", "--duration", "5"], "runs past the record's end"),
        (["--teeth", "23", "37", "5"], "--teeth takes 1 or 2 counts"),
        (["--baseline", "{missing}"], "no such baseline file"),
        (["--threshold", "-20"], "--threshold applies to the physics score"),
        (["--statistic", "phase-locked"], "it needs a healthy baseline"),
    ],
)
def test_user_errors_are_one_line_exit_2(wavs, tmp_path, capsys, argv, message):
    argv = [a.format(short=wavs["short"], missing=tmp_path / "nope.json") for a in argv]
    teeth = [] if "--teeth" in argv else ["--teeth", "23"]
    assert main(["analyze", str(wavs["f"]), *teeth, "--rpm", "2000", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err


def test_swapped_teeth_warn_that_the_spectrum_does_not_fit():
    # a 32-tooth pinion at 30 Hz (mesh 960 Hz) and a structural line at 2410 Hz:
    # "--teeth 80 32 --rpm 1800" puts the mesh at 2400 Hz and refines onto 2410 Hz
    fs = 12_800.0
    t = np.arange(int(4 * fs)) / fs
    x = np.cos(2 * np.pi * 960 * t) + 0.6 * np.cos(2 * np.pi * 1920 * t)
    x += 0.1 * np.cos(2 * np.pi * 2410 * t)
    x += 0.01 * np.random.default_rng(0).standard_normal(t.size)
    with pytest.warns(RecordingWarning, match=r"do not fit the spectrum.*at 1920 Hz"):
        r = analyze_recording(_rec(x, fs), teeth=(80, 32), rpm=1800.0)
    assert r["mesh_frequency_hz"] == pytest.approx(2410, abs=1)  # refined onto it
    with warnings.catch_warnings():
        warnings.simplefilter("error", RecordingWarning)
        analyze_recording(_rec(x, fs), teeth=(32, 80), rpm=1800.0)
        assert check_mesh_fit(x, fs, mesh_hz=960.0, shaft_hz=30.0, z_pinion=32)


# ------------------------------------------------------------------ SpectraQuest

# the verdict's baseline needs >= 14 one-second segments from two whole healthy files:
# more than the 3 s excerpts in data/ (tests/helpers/real_data.py)
DATA = full_spectraquest_dir()
SQ_FS, SQ_TEETH, SQ_RPM = 12_800.0, (32, 80), 1785.0  # fs and teeth inferred
LOADS = (0, 50, 90)


@needs_full_spectraquest
def test_spectraquest_leave_one_load_out_channel_a1():
    # baseline = the two other loads' healthy files (whole); healthy-only calibration
    recs = {
        (c, load): read_recording(DATA / f"{c}30hz{load}.csv.gz", fs=SQ_FS)
        for c in "hb"
        for load in LOADS
    }
    u = {}
    for held in LOADS:
        others = [recs["h", o] for o in LOADS if o != held]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", BaselineWarning)
            base = baseline_from_recordings(
                others, teeth=SQ_TEETH, rpm=SQ_RPM, channel="a1"
            )
            for cond in "hb":
                x = channel_of(recs[cond, held], "a1", 0)
                fp = refined_pinion_hz(x, SQ_FS, 32, SQ_RPM)
                v = band_verdict(x, SQ_FS, pinion_hz=fp, baseline=base)
                p = v["shafts"]["pinion"]
                u[cond, held] = p["u"]
                assert v["baseline_segments"] >= 14 and p["band"].endswith("Hz")
                assert p["fault"] is (cond == "b"), (cond, held, p)
    # docs/recording_verdict.md: the 90 % call passes its threshold by a hair
    # (u 3.02 vs 3.00); the separation itself is wider: every broken u exceeds
    # every healthy u
    assert min(u["b", L] for L in LOADS) > max(u["h", L] for L in LOADS)
