"""``gearspall analyze`` and the report behind it.

:mod:`diagnose.report` (``analyze_recording``, ``analyze_file``),
:mod:`diagnose.verdict`, :mod:`diagnose.report_text` and :mod:`diagnose.report_plot`.
"""

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

import diagnose.report
import diagnose.report_plot
from diagnose.io import Recording, RecordingWarning, read_recording
from diagnose.report import REPORT_KEYS, analyze_file, analyze_recording
from diagnose.report_text import format_summary
from synth.cli import main

FS = 10_000.0
ZP, ZG = 27, 31
TRUE_RPM = 606.0  # the "nominal" 600 rpm is off by 1 %: refined on the mesh line


def gear_signal(rng, *, n, fault=0.0, rpm=TRUE_RPM, noise=0.2):
    """Mesh harmonics with gear/pinion sidebands; ``fault`` > 0 adds a pinion tooth fault.

    The fault removes part of the mesh amplitude while one pinion tooth is in
    mesh and rings a 3 kHz resonance at that instant, once per revolution.
    """
    t = np.arange(n) / FS
    fp = rpm / 60.0
    fg = fp * ZP / ZG
    fm = ZP * fp
    am = 1 + 0.05 * np.cos(2 * np.pi * fg * t + 0.3)
    x = am * (np.cos(2 * np.pi * fm * t) + 0.4 * np.cos(4 * np.pi * fm * t + 0.5))
    if fault:
        frac = (t * fp) % 1.0
        x = x * np.where(frac < 1.0 / ZP, 1 - fault, 1.0)
        ring = np.exp(-600 * t[:150]) * np.sin(2 * np.pi * 3000 * t[:150])
        for s in (np.arange(0, t[-1], 1 / fp) * FS).astype(int)[:-1]:
            x[s : s + 150] += 2 * fault * ring
    return x + noise * rng.normal(size=n)


def write_csv(path, x, *, fs_line=True, speed_line=True, tach=None, rpm=TRUE_RPM):
    n = x.size
    t = np.arange(n) / FS
    cols = [t, x]
    header = ["time [s]", "acc [m/s^2]"]
    if tach is not None:
        cols.append(tach)
        header.append("tach [V]")
    lines = ["# source: tests/test_analyze.py"]
    if fs_line:
        lines.append(f"# sample_rate_hz: {FS:g}")
    if speed_line:
        lines.append("# speed_rpm: 600")
    if not fs_line:  # no time column either: the caller must give --fs
        cols, header = cols[1:], header[1:]
    lines.append(",".join(header))
    body = np.column_stack(cols)
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
        np.savetxt(fh, body, delimiter=",", fmt="%.17g")
    return path


def tach_pulses(n, rpm=TRUE_RPM):
    t = np.arange(n) / FS
    return np.where((t * rpm / 60.0) % 1.0 < 0.05, 5.0, 0.0)


@pytest.fixture
def rng():
    return np.random.default_rng(11)


@pytest.fixture
def faulty_csv(tmp_path, rng):
    return write_csv(tmp_path / "faulty.csv", gear_signal(rng, n=40_000, fault=0.5))


@pytest.fixture
def healthy_csv(tmp_path, rng):
    return write_csv(tmp_path / "healthy.csv", gear_signal(rng, n=40_000))


def run_cli(*argv):
    return main(["analyze", *map(str, argv)])


def test_json_has_the_stable_keys(tmp_path, faulty_csv, capsys):
    out = tmp_path / "r.json"
    assert run_cli(faulty_csv, "--teeth", ZP, ZG, "--rpm", 600, "--json", out) == 0
    r = json.loads(out.read_text())
    assert tuple(r) == REPORT_KEYS
    for key in (
        "mesh_frequency_hz",
        "shaft_frequency_hz",
        "fault_frequency_hz",
        "harmonics",
        "sidebands",
        "indicators",
        "verdict",
        "rpm_refined",
    ):
        assert key in r
    assert set(r["verdict"]) >= {"spall_detected", "score", "suspect_shaft"}
    # the nominal 600 rpm is refined to the true 606 rpm on the mesh line
    assert r["rpm_nominal"] == 600
    assert_allclose(r["rpm_refined"], TRUE_RPM, rtol=2e-4)
    assert_allclose(r["shaft_frequency_hz"], TRUE_RPM / 60, rtol=2e-4)
    assert_allclose(r["mesh_frequency_hz"], ZP * TRUE_RPM / 60, rtol=2e-4)
    assert_allclose(r["harmonics"][0]["frequency_hz"], ZP * TRUE_RPM / 60, rtol=1e-4)
    assert {row["shaft"] for row in r["sidebands"]} == {"pinion", "gear"}
    # one impact per pinion revolution: the fault frequency is the pinion rate
    assert_allclose(r["fault_frequency_hz"], TRUE_RPM / 60, rtol=0.01)
    assert r["fault_frequency"]["nearest_shaft"] == "pinion"
    assert set(r["indicators"]) == {"signal", "pinion", "gear"}
    assert "fm4" in r["indicators"]["pinion"] and "na4" in r["indicators"]["gear"]
    # no baseline and no threshold: the score is reported, not judged
    assert r["verdict"]["spall_detected"] is None
    assert r["verdict"]["suspect_shaft"] is None
    text = capsys.readouterr().out
    for phrase in (
        "mesh frequency",
        "mesh harmonics",
        "sidebands",
        "fault frequency",
        "pinion TSA",
        "verdict",
    ):
        assert phrase in text


def test_speed_from_the_recordings_metadata(faulty_csv):
    rec = read_recording(faulty_csv)
    r = analyze_recording(rec, teeth=(ZP, ZG))  # speed_rpm: 600 in the file
    assert r["rpm_nominal"] == 600
    assert_allclose(r["rpm_refined"], TRUE_RPM, rtol=2e-4)


def test_tach_channel(tmp_path, rng):
    x = gear_signal(rng, n=40_000, fault=0.5)
    path = write_csv(
        tmp_path / "tach.csv", x, tach=tach_pulses(x.size), speed_line=False
    )
    out = tmp_path / "r.json"
    assert (
        run_cli(path, "--teeth", ZP, ZG, "--tach-channel", "tach", "--json", out) == 0
    )
    r = json.loads(out.read_text())
    assert r["rpm_source"].startswith("tach pulses")
    assert r["rpm_nominal"] is None
    assert_allclose(r["rpm_refined"], TRUE_RPM, rtol=1e-3)
    assert r["channel"] == "acc"


def test_rpm_tach_channel(tmp_path, rng):
    # a speed channel (named like rpm/speed) is read as rpm and averaged
    x = gear_signal(rng, n=20_000)
    path = tmp_path / "speed.csv"
    t = np.arange(x.size) / FS
    with open(path, "w") as fh:
        fh.write(f"# sample_rate_hz: {FS:g}\ntime [s],acc [m/s^2],speed [rpm]\n")
        np.savetxt(
            fh,
            np.column_stack([t, x, np.full(x.size, TRUE_RPM)]),
            delimiter=",",
            fmt="%.17g",
        )
    r = analyze_recording(
        read_recording(path, tach="speed"), teeth=(ZP, ZG), tach_channel="speed"
    )
    assert r["rpm_source"].startswith("tach rpm")
    assert_allclose(r["rpm_refined"], TRUE_RPM, rtol=1e-12)


def test_baseline_calibrates_the_verdict_and_names_the_band(rng):
    # 27/31 teeth: pinion and gear lines 1.3 Hz apart need 4.6 s segments;
    # two healthy records of 28 s give 12 segments, a 20 s record 4
    def rec(x, source):
        return Recording(
            data=x[np.newaxis],
            fs=FS,
            channels=("acc",),
            units=("m/s^2",),
            source=source,
        )

    base = [rec(gear_signal(rng, n=280_000), f"h{i}") for i in (1, 2)]
    results = {
        name: analyze_recording(
            rec(gear_signal(rng, n=200_000, fault=fault), name),
            teeth=(ZP, ZG),
            rpm=600.0,
            baseline=base,
        )
        for name, fault in (("faulty", 0.5), ("healthy", 0.0))
    }
    faulty, healthy = (results[k]["verdict"] for k in ("faulty", "healthy"))
    assert faulty["method"] == "band scan"
    assert faulty["spall_detected"] is True and faulty["suspect_shaft"] == "pinion"
    pinion = faulty["shafts"]["pinion"]
    assert pinion["fault"] is True and pinion["u"] > pinion["threshold_u"]
    # the fault rings a 3 kHz mode: the band used contains it
    assert pinion["band_hz"][0] <= 3000 <= pinion["band_hz"][1]
    assert healthy["spall_detected"] is False
    assert faulty["baseline_segments"] == 12 and faulty["baseline_records"] == 2
    assert pinion["n_segments"] == 4
    assert "12 segments of 4.61 s from 2 record(s)" in healthy["threshold_source"]
    lo, hi = pinion["band_hz"]
    text = format_summary(results["faulty"])
    assert f"pinion: LOCALIZED FAULT; band {lo:.0f}-{hi:.0f} Hz" in text
    assert "gear: no fault; band " in text


@pytest.mark.parametrize(("threshold", "detected"), [(-100.0, True), (100.0, False)])
def test_explicit_threshold(tmp_path, faulty_csv, threshold, detected):
    out = tmp_path / "r.json"
    assert (
        run_cli(
            faulty_csv,
            "--teeth",
            ZP,
            ZG,
            "--rpm",
            600,
            f"--threshold={threshold}",
            "--json",
            out,
        )
        == 0
    )
    v = json.loads(out.read_text())["verdict"]
    assert v["spall_detected"] is detected
    assert v["threshold"] == threshold
    assert v["suspect_shaft"] in ("pinion", "gear")


def test_plot_is_written(tmp_path, faulty_csv):
    png = tmp_path / "report.png"
    assert run_cli(faulty_csv, "--teeth", ZP, ZG, "--rpm", 600, "--plot", png) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fs_from_the_command_line(tmp_path, rng):
    path = write_csv(tmp_path / "nofs.csv", gear_signal(rng, n=20_000), fs_line=False)
    out = tmp_path / "r.json"
    assert (
        run_cli(path, "--teeth", ZP, ZG, "--rpm", 600, "--fs", FS, "--json", out) == 0
    )
    assert json.loads(out.read_text())["fs_hz"] == FS


def test_default_channel_is_the_first_accelerometer(tmp_path, rng):
    # simulated recordings start with displacement columns; analyse acceleration
    x = gear_signal(rng, n=20_000)
    t = np.arange(x.size) / FS
    path = tmp_path / "multi.csv"
    with open(path, "w") as fh:
        fh.write(
            f"# sample_rate_hz: {FS:g}\n# speed_rpm: 600\n"
            "time [s],x_p [m],ay_p [m/s^2]\n"
        )
        np.savetxt(fh, np.column_stack([t, 1e-6 * x, x]), delimiter=",", fmt="%.17g")
    assert analyze_recording(read_recording(path), teeth=(ZP, ZG))["channel"] == "ay_p"


def test_summary_of_a_report(faulty_csv):
    r = analyze_recording(
        read_recording(faulty_csv), teeth=(ZP, ZG), rpm=600.0, threshold_db=-100.0
    )
    text = format_summary(r)
    assert "verdict: LOCALIZED FAULT indicated; physics score" in text
    assert "(given threshold); higher-scoring shaft pinion" in text
    assert f"teeth {ZP}/{ZG}" in text
    # every number computed in a demodulation band names the band
    fm = r["mesh_frequency_hz"]
    assert f"(band {0.5 * fm:.0f}-5000 Hz), score" in text
    assert "fault frequency" in text and "kurtogram band " in text


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ["--teeth", "1", "31", "--rpm", "600"],
            "pinion tooth count must be an integer >= 3",
        ),
        (
            ["--teeth", "27", "31", "--rpm", "600", "--channel", "nope"],
            "no channel 'nope'",
        ),
        (["--teeth", "27", "31", "--rpm", "60000"], "above Nyquist"),
        (["--teeth", "27", "31", "--rpm", "-5"], "rpm must be a number > 0"),
        (["--teeth", "27", "31", "--tach-channel", "nope"], "nope"),
    ],
)
def test_bad_input_is_one_line_exit_2(faulty_csv, capsys, extra, message):
    assert main(["analyze", str(faulty_csv), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith("gearspall analyze: error:")
    assert message in err


def test_missing_file_and_missing_speed(tmp_path, rng, capsys):
    assert run_cli(tmp_path / "absent.csv", "--teeth", ZP, ZG, "--rpm", 600) == 2
    assert "no such file" in capsys.readouterr().err
    path = write_csv(
        tmp_path / "nospeed.csv", gear_signal(rng, n=20_000), speed_line=False
    )
    assert run_cli(path, "--teeth", ZP, ZG) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no speed" in err


def test_missing_sampling_rate_is_refused(tmp_path, rng, capsys):
    path = write_csv(tmp_path / "nofs.csv", gear_signal(rng, n=2000), fs_line=False)
    assert run_cli(path, "--teeth", ZP, ZG, "--rpm", 600) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "gearspall analyze: error:" in err


def test_rpm_and_tach_are_exclusive(faulty_csv):
    with pytest.raises(SystemExit) as exc:
        run_cli(faulty_csv, "--teeth", ZP, ZG, "--rpm", 600, "--tach-channel", "tach")
    assert exc.value.code == 2


def test_too_short_for_one_revolution(tmp_path, rng, capsys):
    path = write_csv(tmp_path / "short.csv", gear_signal(rng, n=500))
    assert run_cli(path, "--teeth", ZP, ZG, "--rpm", 600) == 2
    assert "less than one pinion revolution" in capsys.readouterr().err


def _noise_csv(tmp_path, x, name="noise.csv", header="acc [m/s^2]"):
    path = tmp_path / name
    with open(path, "w") as fh:
        fh.write(f"# sample_rate_hz: {FS:g}\n{header}\n")
        np.savetxt(fh, x, fmt="%.17g")
    return path


def test_white_noise_has_no_fault_frequency_and_keeps_the_nominal_rpm(tmp_path, capsys):
    x = np.random.default_rng(2).standard_normal(2**17)
    path = _noise_csv(tmp_path, x)
    out = tmp_path / "r.json"
    with pytest.warns(
        RecordingWarning, match=r"no mesh line .* keeping the nominal 600"
    ):
        assert run_cli(path, "--teeth", ZP, ZG, "--rpm", 600, "--json", out) == 0
    r = json.loads(out.read_text())
    assert r["fault_frequency_hz"] is None
    assert r["rpm_refined"] == 600.0
    assert r["rpm_source"].startswith("nominal rpm, not refined: no mesh line")
    text = capsys.readouterr().out
    assert "no significant periodicity" in text
    assert "fault frequency (kurtogram band " in text
    assert "not refined" in text


@pytest.mark.parametrize("value", [0.0, 3.5])
def test_constant_channel_is_refused(tmp_path, value):
    rec = read_recording(_noise_csv(tmp_path, np.full(20_000, value)))
    with pytest.raises(ValueError, match=r"channel 'acc' is constant"):
        analyze_recording(rec, teeth=(ZP, ZG), rpm=600.0)


def test_recognised_tach_is_used_without_rpm(tmp_path, rng, capsys):
    # a "tach [V]" column found by the reader: no --rpm, no --tach-channel
    x = gear_signal(rng, n=40_000, fault=0.5)
    path = write_csv(
        tmp_path / "tach.csv", x, tach=tach_pulses(x.size), speed_line=False
    )
    out = tmp_path / "r.json"
    assert run_cli(path, "--teeth", ZP, ZG, "--json", out) == 0
    r = json.loads(out.read_text())
    assert r["rpm_source"].startswith("tach pulses 'tach'")
    assert "recognised by name" in r["rpm_source"]
    assert_allclose(r["rpm_refined"], TRUE_RPM, rtol=1e-3)
    assert "recognised by name" in capsys.readouterr().out


def _speed_csv(tmp_path, x, speed):
    path = tmp_path / "speed.csv"
    t = np.arange(x.size) / FS
    with open(path, "w") as fh:
        fh.write(f"# sample_rate_hz: {FS:g}\ntime [s],acc [m/s^2],speed (rpm)\n")
        np.savetxt(fh, np.column_stack([t, x, speed]), delimiter=",", fmt="%.17g")
    return path


def test_recognised_rpm_column_is_used_without_rpm(tmp_path, rng):
    x = gear_signal(rng, n=20_000)
    path = _speed_csv(tmp_path, x, np.full(x.size, TRUE_RPM))
    out = tmp_path / "r.json"
    assert run_cli(path, "--teeth", ZP, ZG, "--json", out) == 0
    r = json.loads(out.read_text())
    assert r["rpm_source"].startswith("tach rpm")
    assert_allclose(r["rpm_refined"], TRUE_RPM, rtol=1e-12)


def test_varying_rpm_tach_is_flagged(tmp_path, rng):
    x = gear_signal(rng, n=20_000)
    speed = TRUE_RPM * (1 + 0.05 * np.sin(np.linspace(0, 6, x.size)))
    rec = read_recording(_speed_csv(tmp_path, x, speed), tach="speed")
    with pytest.warns(RecordingWarning, match=r"'speed' varies by .* % .*constant"):
        analyze_recording(rec, teeth=(ZP, ZG), tach_channel="speed")


@pytest.mark.parametrize("flag", ["--json", "--plot"])
def test_missing_output_directory_fails_before_the_analysis(
    faulty_csv, tmp_path, capsys, flag
):
    target = tmp_path / "absent" / "out.x"
    assert run_cli(faulty_csv, "--teeth", ZP, ZG, "--rpm", 600, flag, target) == 2
    err = capsys.readouterr()
    assert f"{flag} {target}: no such directory" in err.err
    assert err.out == ""  # nothing analysed


def test_cli_warnings_are_one_line(tmp_path, capsys):
    import sys
    import warnings

    x = np.random.default_rng(2).standard_normal(2**15)
    path = _noise_csv(tmp_path, x)
    with warnings.catch_warnings():
        warnings.simplefilter("always")

        def show(message, category, filename, lineno, file=None, line=None):
            sys.stderr.write(
                warnings.formatwarning(message, category, filename, lineno)
            )

        warnings.showwarning = show
        assert run_cli(path, "--teeth", ZP, ZG, "--rpm", 600) == 0
    err = capsys.readouterr().err
    line = next(e for e in err.splitlines() if "no mesh line" in e)
    assert line.startswith("gearspall: warning: no mesh line")  # as every command
    assert "warnings.warn(" not in err and "report.py" not in err


def test_analyze_file_is_read_then_analyze_and_writes_the_json(tmp_path, rng):
    n = 40_000
    path = write_csv(tmp_path / "tach.csv", gear_signal(rng, n=n), tach=tach_pulses(n))
    out = tmp_path / "r.json"
    got = analyze_file(path, teeth=(ZP, ZG), json_path=out)
    # with neither rpm nor tach_channel, the tach the reader recognised is used
    want = analyze_recording(read_recording(path), teeth=(ZP, ZG), tach_channel="tach")
    assert got["rpm_source"] == want["rpm_source"] + (
        " - tach column recognised by name (no --rpm or --tach-channel given)"
    )
    want["rpm_source"] = got["rpm_source"]
    assert got == want
    assert json.loads(out.read_text()) == got
    with pytest.raises(OSError, match="no such file"):
        analyze_file(tmp_path / "absent.csv", teeth=(ZP, ZG), rpm=600.0)


def test_plot_analysis_still_imports_from_report():
    assert diagnose.report.plot_analysis is diagnose.report_plot.plot_analysis
    assert diagnose.report.format_summary is format_summary
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        diagnose.report.nope  # noqa: B018
