"""diagnose.io: the failure classes of issue 12, each reproduced, then refused or read.

A hostile user's recordings: stray carriage returns and giant cells (once a
``_csv.Error``), a header whose width differs from the data (once silently
demoted to metadata), a file cut inside its last number (once accepted),
sample-rate metadata that is repeated, ambiguous, mis-cased or absurd, a
LabVIEW ``Samples`` count the rows do not reach, localised time headers, and
paths that are no regular file (a FIFO once hung the reader forever). Every
refusal is a :class:`~diagnose.io.RecordingError` (a ``ValueError``) in one
line that starts with the file name and names the line (and column) where it
applies; the command line turns it into exit status 2 and one line on stderr.
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from diagnose import RecordingError, RecordingWarning, read_recording
from synth.cli import main as cli_main


def write(tmp_path: Path, text: str | bytes, name: str = "x.csv") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8", newline="")
    return path


def refused(path: Path, match: str, **kwargs: object) -> str:
    """Assert a one-line RecordingError naming the file; return its message."""
    with pytest.raises(RecordingError, match=match) as err:
        read_recording(path, **kwargs)  # type: ignore[arg-type]
    message = str(err.value)
    assert message.startswith(f"{path.name}: "), message
    assert len(message.splitlines()) == 1, message
    return message


def read_quiet(path: Path, **kwargs: object):
    with warnings.catch_warnings():
        warnings.simplefilter("error", RecordingWarning)
        return read_recording(path, **kwargs)  # type: ignore[arg-type]


def analyze(path: Path, capsys: pytest.CaptureFixture[str], *extra: str) -> str:
    """Run ``gearspall analyze`` in-process; assert exit 2 and one stderr line."""
    status = cli_main(
        ["analyze", str(path), "--teeth", "27", "31", "--rpm", "600", *extra]
    )
    err = capsys.readouterr().err
    assert status == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    return err


# --------------------------------------------------------------------------
# stray carriage returns, giant cells: once a _csv.Error (not a ValueError)


def test_stray_carriage_return_in_the_header(tmp_path, capsys):
    path = write(tmp_path, "a\rb\n1\n2\n")
    refused(path, r"^x\.csv: line 1, character 2: a carriage return \(\\r\) inside")
    assert "carriage return" in analyze(path, capsys)


def test_stray_carriage_return_in_the_data(tmp_path, capsys):
    text = "time,ax\n0,1\n0.1,2\n0.2,3\r7\n0.3,4\n"
    path = write(tmp_path, text)
    refused(path, r"^x\.csv: line 4, character 6: a carriage return")
    # through --baseline as well
    good = write(tmp_path, "# fs: 1000\nax\n" + "1\n2\n" * 600, "good.csv")
    err = analyze(good, capsys, "--baseline", str(path))
    assert "x.csv: line 4, character 6" in err


def test_crlf_line_ends_still_read(tmp_path):
    rec = read_quiet(write(tmp_path, "time,ax\r\n0,1\r\n0.5,2\r\n1,3\r\n"))
    assert_array_equal(rec.data, [[1, 2, 3]])
    assert rec.fs == 2


def test_classic_mac_line_ends_are_named(tmp_path):
    path = write(tmp_path, "time,ax\r0,1\r0.5,2\r1,3\r")
    refused(path, r"line 1, character 8: .*lines end in \\r alone")


@pytest.mark.parametrize("quoted", [False, True])
def test_header_cell_over_the_csv_field_limit(tmp_path, quoted):
    cell = "x" * 200_000
    head = f'"{cell}"' if quoted else cell
    path = write(tmp_path, f"{head},ay\n1,2\n3,4\n5,6\n")
    rec = read_quiet(path, fs=10)  # an odd name, but what the file says
    assert rec.channels == (cell, "ay")
    assert_array_equal(rec.data, [[1, 3, 5], [2, 4, 6]])
    refused(path, r"^x\.csv: no time column")


def test_long_quoted_cell_in_the_data_is_named(tmp_path):
    cell = '"' + "7" * 140_000 + '"'
    path = write(tmp_path, f"# fs: 10\nax,ay\n1,2\n3,4\n5,{cell}\n7,8\n")
    refused(path, r"line 5(, column 1 'ay')?: ")


def test_nul_bytes_are_named_in_one_line(tmp_path):
    path = write(tmp_path, b"# fs: 10\nax,ay\n1,2\n3,4\x00\n5,6\n")
    message = refused(path, r"line 4, column 1 'ay': non-numeric value '4\\x00'")
    assert "\x00" not in message


# --------------------------------------------------------------------------
# a header whose width differs from the data: once demoted to metadata


def test_header_narrower_than_the_data_is_refused(tmp_path, capsys):
    body = "".join(f"{k / 10!r},{k},{5 * k}\n" for k in range(40))
    path = write(tmp_path, "# sample_rate_hz: 10\ntime [s],a [g]\n" + body)
    refused(path, r"^x\.csv: line 2: the header has 2 names but the data rows have 3")
    analyze(path, capsys)


def test_header_wider_than_the_data_is_refused(tmp_path):
    path = write(tmp_path, "x,y,z\n1.5,2.5\n3.5,4.5\n5.5,6.5\n")
    refused(path, r"line 1: the header has 3 names but the data rows have 2", fs=10)


def test_key_value_line_above_headerless_data_stays_metadata(tmp_path):
    rec = read_quiet(write(tmp_path, "Date,2019/05/07\n1,2,3\n4,5,6\n"), fs=10)
    assert rec.channels == ("ch0", "ch1", "ch2")
    assert rec.metadata == {"Date": "2019/05/07"}


# --------------------------------------------------------------------------
# a file cut inside its last line: the cut line is dropped, with a warning


def fixed_rows(n: int, fmt: str = "%.6f") -> tuple[str, np.ndarray]:
    rng = np.random.default_rng(3)
    x = rng.normal(size=(2, n)) * 1000
    t = np.arange(n) / 100
    text = "".join(f"{t[i]:.2f},{fmt % x[0, i]},{fmt % x[1, i]}\n" for i in range(n))
    return text, np.array([[float(fmt % v) for v in row] for row in x])


@pytest.mark.parametrize("cut", [2, 4, 9, 13, 25])
def test_last_line_cut_inside_a_number_is_dropped(tmp_path, cut):
    text, x = fixed_rows(50)
    path = write(tmp_path, "time [s],a [g],b [g]\n" + text[: len(text) - cut])
    with pytest.warns(RecordingWarning, match=r"line 51 .*truncated.*dropped") as rec_w:
        rec = read_recording(path)
    assert len(rec_w) == 1 and len(str(rec_w[0].message).splitlines()) == 1
    assert rec.n_samples == 49
    assert_array_equal(rec.data, x[:, :49])


def test_cut_exponent_of_17_digit_floats_is_dropped(tmp_path):
    text, x = fixed_rows(30, fmt="%.17g")
    lines = text.splitlines(keepends=True)
    lines[-1] = "0.29,1.2345678901234567e-05,9.8765432109876543e-0"  # 'e-05' cut
    path = write(tmp_path, "time [s],a [g],b [g]\n" + "".join(lines))
    with pytest.warns(RecordingWarning, match=r"line 31 .*truncated"):
        rec = read_recording(path)
    assert_array_equal(rec.data, x[:, :29])


def test_complete_last_line_without_newline_is_kept(tmp_path):
    text, x = fixed_rows(50)
    rec = read_quiet(write(tmp_path, "time [s],a [g],b [g]\n" + text.rstrip("\n")))
    assert rec.n_samples == 50
    assert_array_equal(rec.data, x)


def test_cut_that_leaves_one_row_is_refused(tmp_path):
    path = write(tmp_path, "time [s],a [g]\n0.00,1.000000\n0.01")
    with pytest.warns(RecordingWarning, match="truncated"):
        refused(path, r"only one data row")


# --------------------------------------------------------------------------
# sample-rate metadata: strict


def one_column(meta: str, n: int = 4) -> str:
    return meta + "\nax\n" + "".join(f"{k % 3}\n" for k in range(n))


def test_repeated_sample_rate_lines_that_disagree(tmp_path):
    path = write(tmp_path, one_column("# sample_rate_hz: 10\n# sample_rate_hz: 20"))
    refused(
        path,
        r"^x\.csv: line 2: metadata 'sample_rate_hz' = '20' contradicts line 1 "
        r"\('10'\)",
    )
    same = write(tmp_path, one_column("# sample_rate_hz: 10\n# sample_rate_hz: 10"))
    assert read_quiet(same).fs == 10


@pytest.mark.parametrize(
    ("meta", "body", "outcome"),
    [
        # an all-integer body shows no decimal mark: 10 or 10 000 cannot be told
        (
            "# sample_rate_hz: 10,000",
            "ax\n1\n2\n",
            r"'10,000' is ambiguous: 10 or 10000",
        ),
        ("# sample_rate_hz: 10.000", "ax\n1\n2\n", r"'10.000' is ambiguous"),
        ("# sample_rate_hz: 10,000", "ax\n1.5\n2.5\n", 10_000.0),
        ("# sample_rate_hz: 10,000", "ax\n1,5\n2,5\n", 10.0),
        ("# sample_rate_hz: 10.000", "ax\n1,5\n2,5\n", 10_000.0),
        ("Decimal_Separator\t,\n# sample_rate_hz: 10,000", "ax\n1\n2\n", 10.0),
        ("# sample_rate_hz: 10 000", "ax\n1\n2\n", 10_000.0),
        ("# sample_rate_hz: 25,6", "ax\n1.5\n2.5\n", r"'25,6': .*groups of 3 digits"),
        ("# fs: 25.6 kHz", "ax\n1\n2\n", 25_600.0),
        ("# fs: 1,234,567 Hz", "ax\n1\n2\n", 1_234_567.0),
        ("# fs: 10000 mHz", "ax\n1\n2\n", 10.0),
        ("# fs: 10000 mhz", "ax\n1\n2\n", r"'mhz' is ambiguous: write mHz .* or MHz"),
        ("# fs: 10000 MHz", "ax\n1\n2\n", r"outside 1 Hz \.\.\. 10 MHz"),
        ("# fs: 51.2 kS/s", "ax\n1\n2\n", 51_200.0),
        ("# fs: 1e308", "ax\n1\n2\n", r"'1e308' gives 1e\+308 Hz, outside 1 Hz"),
        ("# fs: 1e-308", "ax\n1\n2\n", r"outside 1 Hz \.\.\. 10 MHz"),
        ("# fs: 1e-9", "ax\n1\n2\n", r"outside 1 Hz"),
        (
            "# fs: True",
            "ax\n1\n2\n",
            r"metadata 'fs': cannot read a number from 'True'",
        ),
        (
            "# fs: 25600 Hz extra",
            "ax\n1\n2\n",
            r"cannot read a number from '25600 Hz extra'",
        ),
        (
            "# Sample Rate (kHz): 25.6 Hz",
            "ax\n1\n2\n",
            r"the key says kHz, the value Hz",
        ),
        ("# dt: 5 ms", "ax\n1\n2\n", 200.0),
        ("# Delta_X: 1.95313e-05", "ax\n1\n2\n", 51_200.0),
        ("# Delta_X: 0.000039", "ax\n1\n2\n", r"'0\.000039' has too few digits"),
    ],
)
def test_sample_rate_metadata(tmp_path, meta, body, outcome):
    path = write(tmp_path, meta + "\n" + body)
    if isinstance(outcome, float):
        rec = read_recording(path)
        assert rec.fs == outcome
    else:
        refused(path, outcome)


def test_coarse_interval_is_settled_by_the_time_column(tmp_path):
    t = np.arange(200) / 25_600
    body = "".join(f"{float(v)!r},{k % 5}\n" for k, v in enumerate(t))
    rec = read_quiet(write(tmp_path, "# Delta_X: 0.000039\ntime [s],ax\n" + body))
    assert_allclose(rec.fs, 25_600, rtol=1e-9)


def test_interval_rounded_to_the_one_integer_rate_says_so(tmp_path):
    rec = read_quiet(write(tmp_path, one_column("# Delta_X: 2.08333e-05")))
    assert rec.fs == 48_000
    assert "2.08333e-05" in rec.fs_source and "48000" in rec.fs_source


@pytest.mark.parametrize("fs", [True, False])
def test_caller_fs_bool_is_refused(tmp_path, fs):
    with pytest.raises(ValueError, match=r"fs must be a finite number > 0"):
        read_recording(write(tmp_path, "ax\n1\n2\n"), fs=fs)


def test_absurd_rate_from_a_time_column_is_refused(tmp_path):
    path = write(tmp_path, "time [s],ax\n0,1\n1000,2\n2000,3\n")
    refused(path, r"time column 'time \[s\]' gives 0\.001 Hz, outside 1 Hz")


@pytest.mark.parametrize(
    ("header", "rows", "outcome"),
    [
        (
            "Samples\t5000\nDelta_X\t0.001\n",
            2000,
            r"announces 5000 samples, the file has 2000 data rows \(truncated\?\)",
        ),
        ("Samples\t2000\t2000\t\nDelta_X\t0.001\n", 2000, 1000.0),
        ("# num_samples: 1999\n# fs: 1000\n", 2000, r"announces 1999 samples"),
    ],
)
def test_sample_counts_are_checks(tmp_path, header, rows, outcome):
    path = write(tmp_path, header + "ax\n" + "".join(f"{k % 3}\n" for k in range(rows)))
    if isinstance(outcome, float):
        assert read_quiet(path).fs == outcome
    else:
        refused(path, outcome)


# --------------------------------------------------------------------------
# localised time headers (the words DAQ software writes, in its languages)


@pytest.mark.parametrize(
    "header",
    [
        "Zeit [s]",
        "Zeit  1 - Standardmessrate [s]",
        "Zeit  1 - Standardmessrate",
        "Time  1 - default sample rate",
        "Temps (s)",
        "Temps écoulé (s)",
        "Tiempo [s]",
        "Tempo [s]",
        "Tijd [s]",
        "Czas [s]",
        "Čas [s]",
        "Tid [s]",
        "Время [с]",
        "Время [сек]",
        "Zaman [sn]",
        "时间 [秒]",
        "時間 [秒]",
        "시간 [초]",
        "abs time (s)",
        "Zeitstempel",
        "X_Value",
    ],
)
def test_localised_time_headers(tmp_path, header):
    t = np.arange(40) / 2000
    body = "".join(f"{float(v)!r};{k % 7}\n" for k, v in enumerate(t))
    rec = read_quiet(write(tmp_path, f"{header};Beschleunigung [g]\n" + body))
    assert rec.channels == ("Beschleunigung",)
    assert_allclose(rec.fs, 2000, rtol=1e-9)
    assert rec.fs_source == f"time column {header!r}"


def test_localised_time_in_milliseconds(tmp_path):
    body = "".join(f"{k * 0.5!r};{k % 7}\n" for k in range(40))
    rec = read_quiet(write(tmp_path, "Zeit [ms];a [g]\n" + body))
    assert_allclose(rec.fs, 2000, rtol=1e-9)


def test_localised_time_column_must_increase(tmp_path):
    path = write(tmp_path, "Zeit [s];a\n0;1\n0,1;2\n0,1;3\n0,3;4\n")
    refused(path, r"line 4, column 0 'Zeit \[s\]': time stamp repeats")


def test_a_channel_that_merely_starts_with_time_is_data(tmp_path):
    rec = read_quiet(write(tmp_path, "time_domain_acc,b\n3,1\n1,2\n"), fs=10)
    assert rec.channels == ("time_domain_acc", "b")


# --------------------------------------------------------------------------
# paths: no FileNotFoundError / IsADirectoryError, and a FIFO does not hang


def test_missing_file(tmp_path, capsys):
    path = tmp_path / "nope.csv"
    message = refused(path, r"^nope\.csv: no such file")
    assert str(tmp_path) in message
    analyze(path, capsys)


def test_directory(tmp_path, capsys):
    path = tmp_path / "dir.csv"
    path.mkdir()
    refused(path, r"^dir\.csv: is a directory")
    analyze(path, capsys)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_fifo_is_refused_without_hanging(tmp_path):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    code = (
        "import sys\nfrom diagnose import read_recording, RecordingError\n"
        "try:\n    read_recording(sys.argv[1])\n"
        "except RecordingError as e:\n    print(e)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, str(fifo)],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    assert (
        out.stdout.strip()
        == "pipe.csv: is a FIFO (named pipe), not a regular file; save the data to a file first"
    )
    cli = subprocess.run(
        [
            sys.executable,
            "-m",
            "synth.cli",
            "analyze",
            str(fifo),
            "--teeth",
            "27",
            "31",
            "--rpm",
            "600",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert cli.returncode == 2 and "is a FIFO" in cli.stderr
    assert len(cli.stderr.strip().splitlines()) == 1


def test_unreadable_gzip_stream_is_named(tmp_path):
    import gzip

    raw = gzip.compress(b"# fs: 10\nax\n" + b"1\n2\n" * 1000)
    path = write(tmp_path, raw[: len(raw) // 2], "cut.csv.gz")
    refused(path, r"^cut\.csv\.gz: not a readable gzip file")


def test_utf16_export_reads(tmp_path):
    text = "Zeit [s];Beschleunigung [m/s²]\n0;1,5\n0,5;2,5\n1;3,5\n"
    path = write(tmp_path, text.encode("utf-16"))
    rec = read_quiet(path)
    assert rec.units == ("m/s^2",) and rec.fs == 2
    assert_array_equal(rec.data, [[1.5, 2.5, 3.5]])


def test_time_ramp_under_a_damaged_header_is_named(tmp_path):
    # 'time' with a flipped byte is no time word: the ramp would be analysed
    # as a channel; the reader says what it looks like
    body = "".join(f"{k / 10!r},{(7 * k) % 5}\n" for k in range(50))
    path = write(tmp_path, "# sample_rate_hz: 10\nt1me [s],a [g]\n" + body)
    with pytest.warns(RecordingWarning, match=r"'t1me' rises by 1/fs every sample"):
        rec = read_recording(path)
    assert rec.channels == ("t1me", "a")
