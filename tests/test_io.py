"""diagnose.io: reading recorded accelerometer CSVs.

A zoo of the habits of real data-acquisition exports (listed in the
docstring of diagnose.io.csv_reader), each malformed case refused with a
message naming line and column, the bit-exact round trip of the gearspall
format (docs/conventions.md), the golden file, and the SpectraQuest recordings.

Regenerate the golden file (after review) with ``python tests/test_io.py``.
"""

from __future__ import annotations

import gzip
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from real_data import (
    EXCERPT_ROWS,
    EXCERPTS,
    full_spectraquest_dir,
    needs_full_spectraquest,
    spectraquest_dir,
)

from diagnose import Recording, RecordingError, RecordingWarning, read_recording
from diagnose.io import STANDARD_GRAVITY

HERE = Path(__file__).resolve().parent
GOLDEN = HERE / "data" / "golden_recording.csv"

# --------------------------------------------------------------------------
# the golden file: 10 rows of the gearspall format, values pinned here

GOLDEN_METADATA = {
    "source": "gearspall.synth.simulate",
    "sample_rate_hz": "10000",
    "speed_rpm": "600",
    "z_pinion": "27",
    "z_gear": "31",
}
GOLDEN_COLUMNS = (
    ("x_p", "m"),
    ("y_p", "m"),
    ("x_g", "m"),
    ("y_g", "m"),
    ("ax_p", "m/s^2"),
    ("ay_p", "m/s^2"),
    ("ax_g", "m/s^2"),
    ("ay_g", "m/s^2"),
    ("mesh_force", "N"),
)
# fmt: off
GOLDEN_VALUES = np.array([
    (-2.3954934452900213e-08, 1.1384146204381704e-07, -1.5674952058066803e-08,
     1.1523421868919242e-08, -43.25433883848438, 33.81317621707218,
     17.379194784258694, 86.06997640472086, 1872.6208229277222),
    (-9.693030172647161e-09, 2.3449843459356236e-07, -1.45054554129944e-08,
     -6.717692760235256e-08, 48.06723984504291, -32.052091235608856,
     -52.00281244068739, -3.891379018510375, 1872.4521612752546),
    (-7.995162319973782e-09, 1.3632066943675855e-07, -1.147161400782082e-07,
     -6.082476531320142e-08, -33.15895398380586, 143.36650151047948,
     -30.069254490467877, -133.9734955689301, 1819.0518992413552),
    (1.0897767457578221e-07, 2.555334820211553e-07, 9.058425788018826e-09,
     -2.3612313160453127e-08, 12.808021991015101, -32.904363945119435,
     -1.602705944607252, -182.00949152932156, 1795.6237516568713),
    (1.3389907016539974e-09, -1.4186880114094332e-07, 2.1348001816782536e-08,
     2.247884090359943e-08, -33.010356215203025, -208.39589692508213,
     3.803634434146733, -130.77425981894507, 1802.3451699673521),
    (1.2911655483629305e-07, 1.6539341932215793e-07, -2.6500026333792322e-08,
     -1.325454895006448e-08, -5.760355550601565, -27.808740514267722,
     7.087873443395142, 17.599524700514095, 1833.8889012423726),
    (-6.88520048937733e-08, -1.750938214300526e-07, -7.643933587168481e-08,
     -1.9554947737037427e-07, 67.13698867060616, 138.73081703332898,
     -29.45924594752516, 41.436511876136734, 1834.5764858831535),
    (2.6753875751736634e-08, -1.954353904664485e-07, -6.679311730220965e-08,
     -6.33220454874086e-08, 5.822949493759737, -4.986154761007689,
     21.782312733911805, -92.47475729854884, 1851.4858033084054),
    (-5.232723294724999e-08, -3.156261337225088e-07, -1.8630083236169527e-07,
     1.7103923253170976e-07, -38.878374737533285, 39.28339801005943,
     11.810809383393678, 74.89631127666784, 1854.3266993482875),
    (2.007299807323675e-07, -9.562231634786462e-08, -5.7388834116717804e-08,
     1.4572783132111145e-07, 41.6387026323527, -211.4299972060148,
     58.38922975380869, 51.33684032757901, 1816.7914162937373),
]).T
# fmt: on
GOLDEN_FS = 10_000


def golden_text() -> str:
    """The golden file exactly as docs/conventions.md specifies it."""
    lines = [f"# {key}: {value}" for key, value in GOLDEN_METADATA.items()]
    header = ["time [s]", *(f"{name} [{unit}]" for name, unit in GOLDEN_COLUMNS)]
    lines.append(",".join(header))
    for i in range(GOLDEN_VALUES.shape[1]):
        row = [i / GOLDEN_FS, *GOLDEN_VALUES[:, i]]
        lines.append(",".join(f"{v:.17g}" for v in row))
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# helpers


def write(tmp_path: Path, text: str, name: str = "rec.csv") -> Path:
    path = tmp_path / name
    if name.endswith(".gz"):
        with gzip.open(path, "wt", encoding="utf-8", newline="") as fh:
            fh.write(text)
    else:
        path.write_text(text, encoding="utf-8", newline="")
    return path


def read_clean(path: Path, **kwargs: object) -> Recording:
    """read_recording that fails on any RecordingWarning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RecordingWarning)
        return read_recording(path, **kwargs)  # type: ignore[arg-type]


def rows(*columns: np.ndarray, fmt: str = "%.17g", delimiter: str = ",") -> str:
    return "".join(
        delimiter.join(fmt % v for v in row) + "\n" for row in np.column_stack(columns)
    )


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(5)


# --------------------------------------------------------------------------
# the gearspall format


def test_golden_file_is_the_documented_format():
    assert GOLDEN.read_text(encoding="utf-8") == golden_text()


def test_golden_file_reads_value_by_value():
    rec = read_clean(GOLDEN)
    assert rec.fs == GOLDEN_FS
    assert rec.fs_source == "metadata 'sample_rate_hz'"
    assert rec.channels == tuple(name for name, _ in GOLDEN_COLUMNS)
    assert rec.units == tuple(unit for _, unit in GOLDEN_COLUMNS)
    assert rec.metadata == GOLDEN_METADATA
    assert rec.tach is None and rec.tach_kind is None
    assert rec.source == str(GOLDEN)
    assert rec.data.shape == (9, 10) and rec.data.dtype == np.float64
    # bit-identical, value by value (float == is exact on purpose here)
    assert rec.data.view(np.uint64).tolist() == GOLDEN_VALUES.view(np.uint64).tolist()
    written_time = [
        float(line.split(",")[0]) for line in golden_text().splitlines()[6:]
    ]
    assert_array_equal(rec.time, written_time)
    assert rec.time_jitter is not None and rec.time_jitter < 1e-9
    assert_allclose(rec.duration, 1e-3, rtol=1e-12)
    assert_array_equal(rec.channel("mesh_force"), GOLDEN_VALUES[8])


@pytest.mark.parametrize("name", ["rec.csv", "rec.csv.gz"])
def test_round_trip_is_bit_identical(tmp_path, rng, name):
    # random bit patterns cover every exponent, plus the extremes
    bits = rng.integers(0, 2**64, size=(3, 5000), dtype=np.uint64, endpoint=False)
    x = bits.view(np.float64).copy()
    x[~np.isfinite(x)] = 1.0
    x[:, 0] = [5e-324, -1.7976931348623157e308, -0.0]
    x[:, 1] = [2.2250738585072014e-308, 0.1, 1 / 3]
    t = np.arange(x.shape[1]) / 20_000
    text = "# sample_rate_hz: 20000\ntime [s],a [m],b [m/s^2],c [N]\n" + rows(t, *x)
    rec = read_clean(write(tmp_path, text, name))
    assert rec.data.view(np.uint64).tolist() == x.view(np.uint64).tolist()
    assert rec.fs == 20_000 and rec.units == ("m", "m/s^2", "N")
    assert_array_equal(rec.time, t)


def test_no_time_column_uses_sample_rate_hz(tmp_path):
    path = write(tmp_path, "# sample_rate_hz: 5000\nax [m/s^2]\n1.5\n2.5\n3.5\n")
    rec = read_clean(path)
    assert rec.fs == 5000 and rec.time_jitter is None
    assert_array_equal(rec.data, [[1.5, 2.5, 3.5]])


# --------------------------------------------------------------------------
# the zoo: delimiters, decimals, preambles, metadata


@pytest.mark.parametrize("delimiter", [",", ";", "\t"])
def test_delimiters(tmp_path, delimiter):
    t = np.arange(6) / 100
    x, y = np.sin(t * 7), np.cos(t * 3)
    header = delimiter.join(["time", "x", "y"]) + "\n"
    rec = read_clean(write(tmp_path, header + rows(t, x, y, delimiter=delimiter)))
    assert rec.channels == ("x", "y")
    assert_array_equal(rec.data, [x, y])
    assert_allclose(rec.fs, 100, rtol=1e-12)


@pytest.mark.parametrize("delimiter", [";", "\t"])
def test_decimal_comma(tmp_path, delimiter):
    text = (
        f"Sample rate (Hz){delimiter}2560\n"
        f"Time (s){delimiter}acc (g){delimiter}acc2 (g)\n"
        f"0{delimiter}0,5{delimiter}-1,25e-3\n"
        f"0,000390625{delimiter}1,5{delimiter}2\n"
        f"0,00078125{delimiter}-2,75{delimiter}1e2\n"
    )
    rec = read_clean(write(tmp_path, text))
    assert rec.channels == ("acc", "acc2") and rec.units == ("g", "g")
    assert_array_equal(rec.data, [[0.5, 1.5, -2.75], [-1.25e-3, 2.0, 100.0]])
    assert rec.fs == 2560 and rec.metadata == {"Sample rate (Hz)": "2560"}


def test_excel_sep_hint_bom_crlf_and_quotes(tmp_path):
    text = '\ufeffsep=;\r\n"Time (s)";"X (g)"\r\n0;1,5\r\n0,5;2,5\r\n1;3,5\r\n'
    rec = read_clean(write(tmp_path, text))
    assert rec.channels == ("X",) and rec.units == ("g",)
    assert_array_equal(rec.data, [[1.5, 2.5, 3.5]])
    assert rec.fs == 2


@pytest.mark.parametrize(
    ("preamble", "fs"),
    [
        ("# sample_rate_hz: 2000", 2000),
        ("# Sample Rate: 2000 Hz", 2000),
        ("% fs = 2 kHz", 2000),
        ("// sampling_frequency: 2000", 2000),
        ("# Sample Rate (Hz): 2000", 2000),
        ("Sampling rate,2000", 2000),
        ("Sample Rate (kHz),2.0", 2000),
        ("# Delta_X: 0.0005", 2000),
        ("# dt [ms]: 0.5", 2000),
        ("Sample interval,500 us", 2000),
    ],
)
def test_preamble_sample_rate(tmp_path, preamble, fs):
    text = f"{preamble}\n# operator: someone\n\nax,ay\n1,2\n3,4\n5,6\n"
    rec = read_clean(write(tmp_path, text))
    assert_allclose(rec.fs, fs, rtol=1e-12)
    assert rec.channels == ("ax", "ay") and rec.metadata["operator"] == "someone"
    assert_array_equal(rec.data, [[1, 3, 5], [2, 4, 6]])


def test_metadata_sample_rates_that_disagree_are_refused(tmp_path):
    text = "# fs: 2000\n# Delta_X: 0.001\nax\n1\n2\n"
    with pytest.raises(
        RecordingError, match=r"'fs' gives 2000 Hz, 'Delta_X' gives 1000"
    ):
        read_recording(write(tmp_path, text))


def test_unreadable_sample_rate_is_refused(tmp_path):
    with pytest.raises(RecordingError, match=r"metadata 'fs': cannot read a number"):
        read_recording(write(tmp_path, "# fs: fast\nax\n1\n2\n"))


LVM_HEADER = """LabVIEW Measurement\t
Writer_Version\t2
Reader_Version\t2
Separator\tTab
Decimal_Separator\t.
Multi_Headings\tNo
X_Columns\t{x_columns}
Time_Pref\tRelative
Date\t2019/05/07
Time\t14:31:17.0385
***End_of_Header***\t
\t
Channels\t2\t
Samples\t4\t4\t
Y_Unit_Label\tg\tg\t
X_Dimension\tTime\tTime\t
X0\t0.0000000000000000E+0\t0.0000000000000000E+0\t
Delta_X\t0.000039062500\t0.000039062500\t
***End_of_Header***\t
"""


def test_labview_lvm_without_time_column(tmp_path):
    text = LVM_HEADER.format(x_columns="No") + (
        "Untitled\tUntitled 1\tComment\n0.1\t0.2\t\n0.3\t0.4\t\n0.5\t0.6\t\n0.7\t0.8\t\n"
    )
    rec = read_clean(write(tmp_path, text, "rec.lvm"))
    assert rec.fs == 25_600 and rec.fs_source == "metadata 'Delta_X'"
    assert rec.channels == ("Untitled", "Untitled 1") and rec.units == ("g", "g")
    assert_array_equal(rec.data, [[0.1, 0.3, 0.5, 0.7], [0.2, 0.4, 0.6, 0.8]])
    assert rec.metadata["Writer_Version"] == "2"


def test_labview_lvm_with_x_value_column(tmp_path):
    t = np.arange(4) * 0.0000390625
    body = "".join(
        f"{float(a)!r}\t{b}\t{b + 4}\t\n" for a, b in zip(t, [1, 2, 3, 4], strict=True)
    )
    text = (
        LVM_HEADER.format(x_columns="One") + "X_Value\tUntitled\tUntitled 1\tComment\n"
    )
    rec = read_clean(write(tmp_path, text + body, "rec.lvm"))
    assert rec.channels == ("Untitled", "Untitled 1")
    assert_array_equal(rec.data, [[1, 2, 3, 4], [5, 6, 7, 8]])
    assert rec.fs == 25_600  # Delta_X, checked against X_Value


def test_labview_second_segment_is_named(tmp_path):
    text = LVM_HEADER.format(x_columns="No") + (
        "Untitled\tUntitled 1\tComment\n0.1\t0.2\t\n0.3\t0.4\t\n"
        "***End_of_Header***\t\n0.5\t0.6\t\n"
    )
    with pytest.raises(RecordingError, match=r"line 23: expected 3 cells .* found 2"):
        read_recording(write(tmp_path, text, "rec.lvm"))


# --------------------------------------------------------------------------
# the zoo: units


@pytest.mark.parametrize(
    ("header", "unit"),
    [
        ("acc (g)", "g"),
        ("acc [g]", "g"),
        ("acc [m/s^2]", "m/s^2"),
        ("acc (m/s²)", "m/s^2"),
        ("acc [m/s2]", "m/s^2"),
        ("acc [mV]", "mV"),
        ("acc", ""),
    ],
)
def test_units_in_header(tmp_path, header, unit):
    rec = read_clean(write(tmp_path, f"time (s),{header}\n0,1\n1,2\n"))
    assert rec.channels == ("acc",) and rec.units == (unit,)


def test_extra_unit_row(tmp_path):
    text = "Time,X,Y,Z\ns,g,m/s^2,[mV]\n0,1,2,3\n0.5,4,5,6\n1.0,7,8,9\n"
    rec = read_clean(write(tmp_path, text))
    assert rec.channels == ("X", "Y", "Z") and rec.units == ("g", "m/s^2", "mV")
    assert rec.fs == 2
    assert_array_equal(rec.data[:, 0], [1, 2, 3])


def test_units_from_metadata(tmp_path):
    rec = read_clean(write(tmp_path, "# units: g\n# fs: 100\nax,ay\n1,2\n3,4\n"))
    assert rec.units == ("g", "g")


@pytest.mark.parametrize(
    ("stated", "target", "factor"),
    [
        ("g", "m/s^2", STANDARD_GRAVITY),
        ("m/s^2", "g", 1 / STANDARD_GRAVITY),
        ("g", "g", 1.0),
        ("mV", "g", 1 / 100),
        ("mV", "m/s^2", STANDARD_GRAVITY / 100),
        ("", "g", 1.0),  # no stated unit: labelled, not converted
    ],
)
def test_unit_conversion(tmp_path, stated, target, factor):
    head = f"acc [{stated}]" if stated else "acc"
    text = f"# fs: 1000\n# sensitivity: 100 mV/g\n{head}\n1.5\n-2\n250\n"
    rec = read_clean(write(tmp_path, text), units=target)
    assert rec.units == (target,)
    assert_allclose(rec.data[0], np.array([1.5, -2, 250]) * factor, rtol=1e-15)


def test_sensitivity_in_volts_per_g(tmp_path):
    text = "# fs: 1000\n# Sensitivity (V/g): 0.1\nacc [V]\n0.1\n0.2\n"
    rec = read_clean(write(tmp_path, text), units="g")
    assert_allclose(rec.data[0], [1.0, 2.0], rtol=1e-15)


def test_units_per_channel_mapping(tmp_path):
    text = "# fs: 1000\nax [g],ay [g],f [N]\n1,2,3\n4,5,6\n"
    rec = read_clean(write(tmp_path, text), units={"ay": "m/s^2"})
    assert rec.units == ("g", "m/s^2", "N")
    assert_allclose(rec.data[1], np.array([2, 5]) * STANDARD_GRAVITY, rtol=1e-15)
    assert_array_equal(rec.data[[0, 2]], [[1, 4], [3, 6]])


def test_mv_without_sensitivity_is_refused(tmp_path):
    path = write(tmp_path, "# fs: 1000\nacc [mV]\n1\n2\n")
    with pytest.raises(RecordingError, match=r"'acc': converting mV to g needs .*sens"):
        read_recording(path, units="g")


def test_incompatible_units_are_refused(tmp_path):
    path = write(tmp_path, "# fs: 1000\nforce [N]\n1\n2\n")
    with pytest.raises(RecordingError, match=r"'force': cannot convert N to g"):
        read_recording(path, units="g")


def test_units_of_the_wrong_length_are_refused(tmp_path):
    path = write(tmp_path, "# fs: 1000\nax,ay\n1,2\n3,4\n")
    with pytest.raises(ValueError, match=r"units has 3 entries for 2 channels"):
        read_recording(path, units=["g", "g", "g"])
    with pytest.raises(ValueError, match=r"unknown channels \['az'\]"):
        read_recording(path, units={"az": "g"})


# --------------------------------------------------------------------------
# the zoo: time columns


@pytest.mark.parametrize(
    ("header", "scale"),
    [
        ("time", 1.0),
        ("t", 1.0),
        ("Time (s)", 1.0),
        ("X_Value", 1.0),
        ("timestamp", 1.0),
        ("Time [ms]", 1e3),
        ("time_ms", 1e3),
        ("Elapsed Time (us)", 1e6),
    ],
)
def test_time_column_by_name(tmp_path, header, scale):
    t = np.arange(50) / 4000 * scale
    text = f"{header},ax\n" + rows(t, np.sin(np.arange(50.0)))
    rec = read_clean(write(tmp_path, text))
    assert rec.channels == ("ax",)
    assert_allclose(rec.fs, 4000, rtol=1e-9)
    assert rec.fs_source == f"time column {header!r}"


@pytest.mark.parametrize("zone", ["", "Z", "+02:00"])
@pytest.mark.parametrize("sep", ["T", " "])
def test_iso_timestamps(tmp_path, zone, sep):
    stamps = [f"2024-03-01{sep}12:00:00.{k * 125:06d}{zone}" for k in range(8)]
    text = "Date Time,ax\n" + "".join(f"{s},{k}\n" for k, s in enumerate(stamps))
    rec = read_clean(write(tmp_path, text))
    assert rec.channels == ("ax",)
    assert_allclose(rec.fs, 8000, rtol=1e-12)
    assert rec.time_jitter == 0.0


def test_epoch_seconds(tmp_path):
    t = 1_700_000_000.0 + np.arange(1000) / 1000
    text = "timestamp,ax\n" + rows(t, np.arange(1000.0), fmt="%.6f")
    rec = read_clean(write(tmp_path, text))
    assert_allclose(rec.fs, 1000, rtol=1e-6)


def test_unitless_epoch_milliseconds_are_refused(tmp_path):
    text = "timestamp,ax\n1700000000000,1\n1700000000001,2\n"
    with pytest.raises(RecordingError, match=r"line 2, .*epoch milliseconds.*\[ms\]"):
        read_recording(write(tmp_path, text))


def test_time_jitter_is_reported(tmp_path, rng):
    t = np.arange(2000) / 10_000 + rng.normal(0, 3e-6, 2000)
    path = write(tmp_path, "time,ax\n" + rows(t, np.sin(np.arange(2000.0))))
    with pytest.warns(RecordingWarning, match=r"jitter by 4.* % of the sampling"):
        rec = read_recording(path)
    assert rec.time_jitter is not None
    assert_allclose(rec.time_jitter, np.sqrt(2) * 3e-6 / 1e-4, rtol=0.1)


# --------------------------------------------------------------------------
# the sampling rate is never guessed


def test_no_time_and_no_fs_is_refused(tmp_path):
    with pytest.raises(
        RecordingError, match=r"no time column .*\(fs= in Python, --fs on the command"
    ):
        read_recording(write(tmp_path, "a1,a2\n1,2\n3,4\n"))


def test_caller_fs_without_time_column(tmp_path):
    rec = read_clean(write(tmp_path, "a1,a2\n1,2\n3,4\n"), fs=12_800)
    assert rec.fs == 12_800 and rec.fs_source == "caller"


@pytest.mark.parametrize(
    ("fs", "ok"), [(1000.0, True), (1009.0, True), (1011.0, False)]
)
def test_caller_fs_against_time_column(tmp_path, fs, ok):
    path = write(tmp_path, "time,ax\n" + rows(np.arange(10) / 1000, np.arange(10.0)))
    if ok:
        assert read_clean(path, fs=fs).fs == fs
    else:
        with pytest.raises(RecordingError, match=r"fs=1011 Hz disagrees with the time"):
            read_recording(path, fs=fs)


def test_metadata_fs_against_time_column(tmp_path):
    text = "# fs: 1000\ntime,ax\n" + rows(np.arange(10) / 500, np.arange(10.0))
    with pytest.raises(RecordingError, match=r"'fs' says 1000 Hz but the time column"):
        read_recording(write(tmp_path, text))


def test_caller_fs_disagreeing_with_metadata_is_refused(tmp_path):
    # like a caller fs against the time column: a > 1 % conflict is an error,
    # not a warning that lets the caller silently win
    path = write(tmp_path, "# fs: 1000\nax\n1\n2\n")
    with pytest.raises(
        RecordingError, match=r"fs=2000 Hz disagrees with metadata 'fs' = 1000 Hz"
    ):
        read_recording(path, fs=2000)
    with pytest.raises(RecordingError, match=r"fs=1011 Hz disagrees with metadata"):
        read_recording(path, fs=1011)
    assert read_clean(path, fs=1009).fs == 1009  # within 1 %: the caller's value


@pytest.mark.parametrize(
    ("t", "shown"),
    [
        (np.arange(10) * 2.0, r"steps 2 per sample"),  # ms at 500 Hz, say
        (np.arange(10) * 1e-8, r"steps 1e-08 per sample"),
    ],
)
def test_unitless_time_with_implausible_step_is_refused(tmp_path, t, shown):
    path = write(tmp_path, "time,ax\n" + rows(t, np.arange(10.0), fmt="%.17g"))
    with pytest.raises(
        RecordingError,
        match=shown + r".*implausible for seconds.*'time \[ms\]'.*--fs",
    ):
        read_recording(path)
    # with the unit stated the same numbers read fine
    ms = write(tmp_path, "time [ms],ax\n" + rows(np.arange(10) * 2.0, np.arange(10.0)))
    assert_allclose(read_clean(ms).fs, 500.0)


@pytest.mark.parametrize("fs", [0, -1.0, math.nan, math.inf, "1000"])
def test_bad_fs_argument(tmp_path, fs):
    with pytest.raises(ValueError, match=r"fs must be a finite number > 0"):
        read_recording(write(tmp_path, "ax\n1\n2\n"), fs=fs)


# --------------------------------------------------------------------------
# channels and tach


@pytest.fixture
def four_channels(tmp_path):
    text = "# fs: 100\nax (g),ay (g),az (g),tach (V)\n" + rows(
        *np.arange(24.0).reshape(4, 6), fmt="%g"
    )
    return write(tmp_path, text)


@pytest.mark.parametrize(
    ("channels", "expected"),
    [
        (None, ("ax", "ay", "az")),
        ("ay", ("ay",)),
        (2, ("az",)),
        (["az", 0], ("az", "ax")),
        (["ay (g)"], ("ay",)),
        (["AY"], ("ay",)),
        ([-2], ("az",)),
    ],
)
def test_channel_selection(four_channels, channels, expected):
    rec = read_clean(four_channels, channels=channels)
    assert rec.channels == expected
    column = {"ax": 0, "ay": 1, "az": 2}
    assert_array_equal(rec.data, [np.arange(6.0) + 6 * column[c] for c in expected])
    assert rec.tach_name == "tach" and rec.tach_kind == "pulse"
    assert_array_equal(rec.tach, np.arange(18.0, 24.0))


@pytest.mark.parametrize(
    ("channels", "message"),
    [
        (["aw"], r"no column 'aw' for channel; columns are ax \(g\), ay"),
        ([7], r"channel index 7 is out of range"),
        (["ax", "ax"], r"lists a column twice"),
    ],
)
def test_bad_channel_selection(four_channels, channels, message):
    with pytest.raises(ValueError, match=message):
        read_recording(four_channels, channels=channels)


def test_tach_also_as_channel_is_refused(four_channels):
    with pytest.raises(
        RecordingError, match=r"'tach \(V\)' is the tach, not a channel"
    ):
        read_recording(four_channels, channels=["ax", "tach"], tach="tach")


def test_tach_listed_as_channel_is_data(four_channels):
    rec = read_clean(four_channels, channels=["ax", "tach"])
    assert rec.channels == ("ax", "tach") and rec.tach is None


def test_time_column_as_channel_is_refused(tmp_path):
    path = write(tmp_path, "time,ax\n0,1\n1,2\n")
    with pytest.raises(RecordingError, match=r"column 0 'time' is the time column"):
        read_recording(path, channels=["time"])


@pytest.mark.parametrize(
    ("header", "kind", "factor"),
    [
        ("tacho", "pulse", 1.0),
        ("Keyphasor [V]", "pulse", 1.0),
        ("rpm", "rpm", 1.0),
        ("Speed (rpm)", "rpm", 1.0),
        ("shaft_speed [Hz]", "rpm", 60.0),
    ],
)
def test_tach_autodetect(tmp_path, header, kind, factor):
    text = f"time,ax,{header}\n0,1,10\n0.01,2,10.5\n0.02,3,11\n"
    rec = read_clean(write(tmp_path, text))
    assert rec.channels == ("ax",) and rec.tach_kind == kind
    assert_allclose(rec.tach, np.array([10, 10.5, 11]) * factor, rtol=1e-15)


def test_tach_by_index(tmp_path):
    rec = read_clean(write(tmp_path, "# fs: 10\nax,ay,pulse\n1,2,0\n3,4,5\n"), tach=2)
    assert rec.channels == ("ax", "ay") and rec.tach_name == "pulse"
    assert rec.tach_kind == "pulse"
    assert_array_equal(rec.tach, [0, 5])


def test_tach_not_found(tmp_path):
    with pytest.raises(RecordingError, match=r"no column 'encoder' for tach"):
        read_recording(write(tmp_path, "# fs: 10\nax\n1\n2\n"), tach="encoder")


def test_trailing_delimiter_and_headerless_file(tmp_path):
    rec = read_clean(write(tmp_path, "0.5,1.5,\n2.5,3.5,\n"), fs=10)
    assert rec.channels == ("ch0", "ch1")
    assert_array_equal(rec.data, [[0.5, 2.5], [1.5, 3.5]])


# --------------------------------------------------------------------------
# malformed input: one clear line naming line and column


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", r"the file is empty"),
        ("\n\n", r"the file is empty"),
        ("time,ax\n", r"no numeric data rows"),
        ("# fs: 10\nax,ay\n", r"no numeric data rows"),
        ("time,ax\n0,1\n", r"line 2: only one data row"),
        (
            "time,ax\n0,1\n1,2\n2,abc\n3,4\n",
            r"line 4, column 1 'ax': non-numeric value 'abc'",
        ),
        ("time,ax\n0,1\nzero,2\n2,3\n3,4\n", r"line 3, column 0 'time': non-numeric"),
        (
            "time,ax\n0,1\n1,\n2,3\n3,4\n",
            r"line 3, column 1 'ax': empty or NaN cell \(1 in",
        ),
        (
            "time,ax\n0,1\n1,2\n2,NaN\n3,nan\n",
            r"line 4, column 1 'ax': empty or NaN .*\(2 in",
        ),
        ("time,ax\n0,1\n1,inf\n2,3\n", r"line 3, column 1 'ax': infinite value"),
        ("time,ax\n0,\n1,2\n2,3\n", r"line 2, column 1 'ax': empty or NaN"),
        (
            "time,ax\n0,1\n1,2\n2,3,4\n3,4\n",
            r"line 4: expected 2 cells as in line 2, found 3",
        ),
        ("time,ax\n0,1\n1,2\n2\n3,4\n", r"line 4: expected 2 cells .*, found 1"),
        (
            "time,ax\n0,1\n1,2\n1,3\n2,4\n",
            r"line 4, column 0 'time': time stamp repeats",
        ),
        (
            "time,ax\n0,1\n2,2\n1,3\n3,4\n",
            r"line 4, column 0 'time': time stamp goes back",
        ),
        (
            "time,ax\n0,1\n0.1,2\n0.2,3\n0.4,4\n0.5,5\n",
            r"line 5, column 0 'time': sampling is not",
        ),
        ("time,ax\n0,1\n,2\n2,3\n", r"line 3, column 0 'time': missing time stamp"),
        ("a,b\nx,y\n1,2\n", r"line 3: only one data row"),  # header: nearest text row
        (
            "time,ax\n0,1\n1,2\n# note\n3,4\n",
            r"line 4: expected 2 cells|line 4, column 0",
        ),
    ],
)
def test_malformed_input_is_refused_in_one_line(tmp_path, text, message):
    with pytest.raises(RecordingError, match=message) as err:
        read_recording(write(tmp_path, text))
    assert "\n" not in str(err.value)
    assert str(err.value).startswith("rec.csv: ")


def test_malformed_first_data_row_is_named(tmp_path):
    with pytest.raises(RecordingError, match=r"line 2, column 1 'ax': non-numeric"):
        read_recording(write(tmp_path, "time,ax\n0,oops\n1,2\n2,3\n3,4\n"))


def test_line_numbers_count_preamble_and_blank_lines(tmp_path):
    text = "# a: 1\n\n# b: 2\ntime,ax\n\n0,1\n1,2\n\n\n2,3\n3,\n4,5\n"
    with pytest.raises(RecordingError, match=r"line 11, column 1 'ax': empty or NaN"):
        read_recording(write(tmp_path, text))


def test_bad_row_deep_in_a_gzip_file(tmp_path):
    n = 20_000
    lines = [f"{k / 1000!r},{k % 7}" for k in range(n)]
    lines[15_000] = "15.0,1O"  # letter O, not zero
    path = write(tmp_path, "time [s],ax [g]\n" + "\n".join(lines) + "\n", "rec.csv.gz")
    with pytest.raises(
        RecordingError, match=r"line 15002, column 1 'ax \[g\]': non-num"
    ):
        read_recording(path)


def test_not_gzip_data(tmp_path):
    path = tmp_path / "rec.csv.gz"
    path.write_bytes(b"\x1f\x8b" + b"\x00garbage" * 10)
    with pytest.raises(RecordingError, match=r"rec.csv.gz: not a readable gzip file"):
        read_recording(path)


def test_missing_file_is_a_recording_error(tmp_path):
    # issue 12: the library's own error (a ValueError), not FileNotFoundError
    with pytest.raises(RecordingError, match=r"^nope\.csv: no such file \(in "):
        read_recording(tmp_path / "nope.csv")


def test_clipping_warns_with_line_and_column(tmp_path):
    x = np.clip(3 * np.sin(2 * np.pi * np.arange(200) / 50), -2.5, 2.5)
    path = write(tmp_path, "# fs: 1000\nax [g]\n" + rows(x))
    with pytest.warns(RecordingWarning) as record:
        rec = read_recording(path)
    messages = [str(w.message) for w in record]
    assert len(messages) == 2
    first_max = int(np.flatnonzero(x == 2.5)[0])
    assert messages[0].startswith(f"rec.csv: line {first_max + 3}, column 0 'ax [g]': ")
    assert "flat at the maximum 2.5" in messages[0] and "clipped" in messages[0]
    assert "flat at the minimum -2.5" in messages[1]
    assert_array_equal(rec.data[0], x)


def test_no_clipping_warning_for_clean_or_constant_signals(tmp_path):
    x = 3 * np.sin(2 * np.pi * np.arange(200) / 50 + 0.1)
    text = "# fs: 1000\nax [g],dead [g]\n" + rows(x, np.zeros(200))
    read_clean(write(tmp_path, text))  # read_clean turns warnings into errors


# --------------------------------------------------------------------------
# the real recordings


# the excerpts in data/ (3 s of each file), and the full files when ../shared holds
# them (tests/helpers/real_data.py)
SPECTRAQUEST_DIRS = [d for d in (spectraquest_dir(), full_spectraquest_dir()) if d]
SPECTRAQUEST_FILES = [
    p for d in dict.fromkeys(SPECTRAQUEST_DIRS) for p in sorted(d.glob("*.csv.gz"))
]
SPECTRAQUEST_FIRST_ROW = {"h30hz0.csv.gz": [4.63671, 0.516978, -3.20594, 1.82241]}


def _sq_id(path):
    return f"{'excerpt' if path.parent == EXCERPTS else 'full'}/{path.name}"


@pytest.mark.skipif(not SPECTRAQUEST_FILES, reason="SpectraQuest recordings absent")
@pytest.mark.parametrize("path", SPECTRAQUEST_FILES, ids=_sq_id)
def test_spectraquest_with_fs(path):
    rec = read_clean(path, fs=12_800)
    with gzip.open(path, "rt") as fh:
        n_lines = sum(1 for _ in fh)
    assert rec.channels == ("a1", "a2", "a3", "a4")
    assert rec.data.shape == (4, n_lines - 1)
    if path.parent == EXCERPTS:
        assert n_lines - 1 == EXCERPT_ROWS  # data/README.md
    else:
        assert 88_000 < n_lines < 115_000
    assert rec.fs == 12_800 and rec.units == ("", "", "", "")
    assert np.all(np.abs(rec.data) < 100) and np.all(rec.data.std(axis=1) > 0.1)
    if path.name in SPECTRAQUEST_FIRST_ROW:
        assert_array_equal(rec.data[:, 0], SPECTRAQUEST_FIRST_ROW[path.name])


@needs_full_spectraquest
@pytest.mark.parametrize("name", sorted(p.name for p in EXCERPTS.glob("*.csv.gz")))
def test_spectraquest_excerpts_are_the_first_rows_of_the_originals(name):
    # data/README.md: each excerpt is the header and the first EXCERPT_ROWS lines of
    # its source file, byte for byte
    with gzip.open(EXCERPTS / name, "rt") as fh:
        excerpt = fh.read()
    with gzip.open(full_spectraquest_dir() / name, "rt") as fh:
        original = [next(fh) for _ in range(EXCERPT_ROWS + 1)]
    assert excerpt == "".join(original)


@pytest.mark.skipif(not SPECTRAQUEST_FILES, reason="SpectraQuest recordings absent")
def test_spectraquest_without_fs_is_refused():
    with pytest.raises(RecordingError, match=r"no time column and no sampling rate"):
        read_recording(SPECTRAQUEST_FILES[0])


# --------------------------------------------------------------------------
# the Recording record


def test_recording_validates():
    good = {
        "data": np.zeros((2, 5)),
        "fs": 10.0,
        "channels": ("a", "b"),
        "units": ("g", "g"),
    }
    rec = Recording(**good)
    assert rec.n_samples == 5 and rec.duration == 0.5
    assert_array_equal(rec.time, np.arange(5) / 10)
    with pytest.raises(KeyError, match=r"no channel 'c'; channels are a, b"):
        rec.channel("c")
    bad = [
        ({"data": np.zeros(5)}, r"shape \(n_channels, n_samples\)"),
        ({"fs": 0.0}, r"fs must be a finite number > 0"),
        ({"channels": ("a",)}, r"2 data rows need as many channels"),
        ({"channels": ("a", "a")}, r"channel names must be unique"),
        ({"tach": np.zeros(4), "tach_kind": "pulse"}, r"tach must have shape \(5,\)"),
        ({"tach": np.zeros(5)}, r"tach_kind must be 'pulse' or 'rpm'"),
        ({"tach_kind": "rpm"}, r"need a tach signal"),
    ]
    for change, message in bad:
        with pytest.raises(ValueError, match=message):
            Recording(**(good | change))


def test_recording_is_frozen():
    rec = Recording(data=np.zeros((1, 3)), fs=1.0, channels=("a",), units=("",))
    with pytest.raises(AttributeError):
        rec.fs = 2.0  # type: ignore[misc]


if __name__ == "__main__":  # regenerate the golden file from GOLDEN_VALUES
    GOLDEN.parent.mkdir(exist_ok=True)
    GOLDEN.write_text(golden_text(), encoding="utf-8", newline="")
    print(f"wrote {GOLDEN}")
