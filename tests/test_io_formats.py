"""diagnose.io: the binary formats of the field, each written by its own library.

MAT v5/v7 (scipy.io), MAT v7.3 (an HDF5 file laid out as MATLAB writes it, by
h5py), NI TDMS (npTDMS), WAV (scipy.io.wavfile), HDF5 (h5py), UFF58 ASCII
and 58b (pyuff). For each: fs, units and channel names read back exactly
(UFF: fs to the precision of its six printed digits, said so in
``fs_source``), data bit-exact (UFF ASCII: to its 12 printed digits), a file
without a sampling rate refused in one line, and the traps of each format
(MAT variables stored twice, orientation, v7.3 transposition; TDMS
1/wf_increment rounding and truncation; WAV integer scaling and rate 0;
HDF5 channel order and dimension scales).
"""

from __future__ import annotations

import io
import subprocess
import sys
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
import pyuff
from nptdms import ChannelObject, RootObject, TdmsWriter
from numpy.testing import assert_allclose, assert_array_equal
from scipy.io import savemat, wavfile

from diagnose import RecordingError, RecordingWarning, read_recording
from diagnose.io import binary
from diagnose.io.dispatch import detect_format
from synth.cli import main as cli_main

FS = 25_600
N = 2_560
NAMES = ("acc_pinion", "acc_gear")
UNITS = ("m/s^2", "g")


@pytest.fixture
def x() -> np.ndarray:
    return np.random.default_rng(11).normal(size=(2, N)) * 3.0


def refused(path: Path, match: str, **kwargs: object) -> str:
    with pytest.raises(RecordingError, match=match) as err:
        read_recording(path, **kwargs)  # type: ignore[arg-type]
    message = str(err.value)
    assert message.startswith(f"{path.name}: ") and len(message.splitlines()) == 1
    return message


def read_quiet(path: Path, **kwargs: object):
    with warnings.catch_warnings():
        warnings.simplefilter("error", RecordingWarning)
        return read_recording(path, **kwargs)  # type: ignore[arg-type]


NO_FS = r"no sampling rate \(.*\); give it in Hz \(fs= in Python, --fs on the command"


# --------------------------------------------------------------------------
# MATLAB v5/v7


def test_mat_v5_round_trip(tmp_path, x):
    path = tmp_path / "rig.mat"
    savemat(
        path,
        {
            NAMES[0]: x[0],  # 1 x N (savemat's default for 1-D)
            NAMES[1]: x[1][:, np.newaxis],  # N x 1, as MATLAB users save
            "fs": float(FS),
            "units": np.array(UNITS, dtype=object),
        },
    )
    rec = read_quiet(path)
    assert rec.fs == FS and rec.fs_source == "MAT variable 'fs'"
    assert rec.channels == NAMES and rec.units == UNITS
    assert rec.data.view(np.uint64).tolist() == x.view(np.uint64).tolist()
    assert detect_format(path) == "mat"


@pytest.mark.parametrize("orient", ["samples x channels", "channels x samples"])
def test_mat_matrix_orientation(tmp_path, x, orient):
    data = x.T if orient == "samples x channels" else x
    path = tmp_path / "m.mat"
    labels = np.array(NAMES, dtype=object)
    savemat(path, {"data": data, "Fs": FS, "labels": labels, "units": "g"})
    rec = read_quiet(path)
    assert rec.channels == NAMES and rec.units == ("g", "g") and rec.fs == FS
    assert_array_equal(rec.data, x)
    assert rec.metadata["data.layout"].endswith(
        "along columns" if orient == "samples x channels" else "along rows"
    )


def test_mat_square_matrix_is_refused(tmp_path):
    path = tmp_path / "sq.mat"
    savemat(path, {"data": np.ones((100, 100)), "fs": 1000.0})
    refused(path, r"variable 'data': a 100 x 100 matrix: cannot tell its channels")


def concatenated(tmp_path: Path, *parts: dict) -> Path:
    """A v5 file holding several elements of the same name (one header)."""
    streams = []
    for part in parts:
        buf = io.BytesIO()
        savemat(buf, part)
        streams.append(buf.getvalue())
    path = tmp_path / "twice.mat"
    path.write_bytes(streams[0] + b"".join(s[128:] for s in streams[1:]))
    return path


def test_mat_variable_stored_twice_first_all_zeros(tmp_path, x):
    # the field's files: each variable twice, the first copy all zeros
    path = concatenated(
        tmp_path,
        {"acc": np.zeros(N), "fs": 0.0},
        {"acc": x[0], "fs": float(FS)},
    )
    with pytest.warns(RecordingWarning) as record:
        rec = read_recording(path)
    messages = sorted(str(w.message) for w in record)
    assert messages == [
        "twice.mat: variable 'acc' is stored 2 times; 1 all-zero copy(ies) dropped",
        "twice.mat: variable 'fs' is stored 2 times; 1 all-zero copy(ies) dropped",
    ]
    assert rec.fs == FS and rec.channels == ("acc",)
    assert_array_equal(rec.data[0], x[0])


def test_mat_zero_copy_last_is_not_taken(tmp_path, x):
    # loadmat alone keeps the last copy: zeros here
    path = concatenated(tmp_path, {"acc": x[0], "fs": float(FS)}, {"acc": np.zeros(N)})
    with pytest.warns(RecordingWarning, match="all-zero copy"):
        rec = read_recording(path)
    assert_array_equal(rec.data[0], x[0])


def test_mat_two_different_copies_are_refused(tmp_path, x):
    path = concatenated(tmp_path, {"acc": x[0], "fs": 1.0 * FS}, {"acc": x[1]})
    refused(path, r"variable 'acc': stored 2 times with different contents")


@pytest.mark.parametrize(
    ("extra", "fs", "source"),
    [
        ({"dt": 1 / FS}, FS, "MAT variable 'dt'"),
        ({"isi": 1000 / FS, "isi_units": "ms"}, FS, "MAT variable 'isi'"),
        ({"t": np.arange(N) / FS}, FS, "MAT time vector 't'"),
        ({"SampleRate": "25.6 kHz"}, FS, "MAT variable 'SampleRate'"),
    ],
)
def test_mat_other_rate_sources(tmp_path, x, extra, fs, source):
    path = tmp_path / "r.mat"
    savemat(path, {"acc": x[0], **extra})
    rec = read_quiet(path)
    assert_allclose(rec.fs, fs, rtol=1e-12)
    assert rec.fs_source == source and rec.channels == ("acc",)


def test_mat_without_fs_is_refused(tmp_path, x):
    path = tmp_path / "nofs.mat"
    savemat(path, {"X097_DE_time": x[0][:, np.newaxis]})  # CWRU-style: no fs
    refused(path, NO_FS)
    rec = read_quiet(path, fs=12_000)
    assert rec.channels == ("X097_DE_time",) and rec.fs_source == "caller"


def test_mat_disagreeing_rates_are_refused(tmp_path, x):
    path = tmp_path / "two.mat"
    savemat(path, {"acc": x[0], "fs": 1.0 * FS, "t": np.arange(N) / 1000.0})
    refused(
        path, r"MAT variable 'fs' gives 25600 Hz but MAT time vector 't' gives 1000"
    )


# --------------------------------------------------------------------------
# MATLAB v7.3 (HDF5 inside), written as MATLAB lays it out


def write_v73(path: Path, variables: dict) -> None:
    """MATLAB v7.3: 512-byte user block, column-major arrays, MATLAB_class attrs."""
    with h5py.File(path, "w", userblock_size=512) as f:
        for name, value in variables.items():
            if isinstance(value, str):
                codes = np.array([[ord(c)] for c in value], dtype=np.uint16)
                ds = f.create_dataset(name, data=codes.T)
                ds.attrs["MATLAB_class"] = np.bytes_("char")
                continue
            arr = np.atleast_2d(np.asarray(value, dtype=np.float64))
            ds = f.create_dataset(name, data=arr.T)  # MATLAB stores column-major
            ds.attrs["MATLAB_class"] = np.bytes_("double")
    header = (
        b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: test HDF5 schema 1.00 ."
    )
    with open(path, "r+b") as fh:
        fh.write(header.ljust(116) + b"\x00" * 8 + b"\x00\x02IM")


def test_mat_v73_round_trip_and_transposition(tmp_path, x):
    path = tmp_path / "v73.mat"
    # a 2 x N matrix in MATLAB is (N, 2) in the HDF5 file: read back as 2 x N
    write_v73(path, {"data": x, "fs": float(FS), "units": "g"})
    with h5py.File(path, "r") as f:
        assert f["data"].shape == (N, 2)
    rec = read_quiet(path)
    assert rec.fs == FS and rec.fs_source == "MAT variable 'fs'"
    assert rec.channels == ("data[0]", "data[1]") and rec.units == ("g", "g")
    assert rec.data.view(np.uint64).tolist() == x.view(np.uint64).tolist()
    assert detect_format(path) == "mat"


def test_mat_v73_without_fs_is_refused(tmp_path, x):
    path = tmp_path / "v73nofs.mat"
    write_v73(path, {"acc": x[0]})
    refused(path, NO_FS)


# --------------------------------------------------------------------------
# NI TDMS


def write_tdms(path: Path, x: np.ndarray, props: list[dict], segments: int = 1) -> None:
    step = x.shape[1] // segments
    with TdmsWriter(path) as w:
        for k in range(segments):
            part = slice(k * step, (k + 1) * step if k < segments - 1 else None)
            w.write_segment(
                [RootObject(properties={"name": "gear rig"})]
                + [
                    ChannelObject(
                        "Vibration", NAMES[i], x[i, part], properties=props[i]
                    )
                    for i in range(len(props))
                ]
            )


def test_tdms_round_trip(tmp_path, x):
    path = tmp_path / "rig.tdms"
    props = [{"wf_increment": 1.0 / FS, "unit_string": u} for u in UNITS]
    write_tdms(path, x, props, segments=2)
    rec = read_quiet(path)
    assert rec.fs == FS and rec.channels == NAMES and rec.units == UNITS
    assert rec.fs_source == "TDMS 'Vibration/acc_pinion' wf_increment 3.90625e-05 s"
    assert rec.data.view(np.uint64).tolist() == x.view(np.uint64).tolist()
    assert rec.metadata["name"] == "gear rig"
    assert rec.metadata["Vibration/acc_gear.unit_string"] == "g"


@pytest.mark.parametrize("inc", [1.0 / 50_000, 1.9999999999999998e-05])
def test_tdms_increment_float_noise_is_rounded(tmp_path, x, inc):
    assert 1.0 / inc != 50_000.0  # the trap: 1/(1/50000) = 49999.99999999999
    path = tmp_path / "r.tdms"
    write_tdms(path, x, [{"wf_increment": inc, "unit_string": "g"}] * 2)
    assert read_quiet(path).fs == 50_000.0


def test_tdms_true_fractional_rate_is_kept(tmp_path, x):
    path = tmp_path / "r.tdms"
    write_tdms(path, x, [{"wf_increment": 3.0 / 51_200}] * 2)
    assert_allclose(read_quiet(path).fs, 51_200 / 3, rtol=1e-15)


def test_tdms_without_timing_is_refused(tmp_path, x):
    path = tmp_path / "nofs.tdms"
    write_tdms(path, x, [{"unit_string": "g"}] * 2)
    refused(path, NO_FS)
    assert read_quiet(path, fs=FS).units == ("g", "g")


def test_tdms_time_channel_gives_fs(tmp_path, x):
    path = tmp_path / "log.tdms"
    with TdmsWriter(path) as w:
        w.write_segment(
            [
                ChannelObject("Log", "Time", np.arange(N) / 1000.0, properties={}),
                ChannelObject("Log", "acc", x[0], properties={"unit_string": "g"}),
            ]
        )
    rec = read_quiet(path)
    assert_allclose(rec.fs, 1000.0, rtol=1e-12)
    assert rec.channels == ("acc",) and rec.fs_source == "TDMS time channel 'Log/Time'"


def test_tdms_truncated_file_is_refused(tmp_path, x):
    path = tmp_path / "cut.tdms"
    write_tdms(path, x, [{"wf_increment": 1.0 / FS}] * 2)
    path.write_bytes(path.read_bytes()[:-5000])
    with pytest.warns(RecordingWarning, match="npTDMS: .*truncated"):
        refused(
            path, r"channels of different lengths \('acc_pinion' 2560, 'acc_gear' 1935"
        )


def test_tdms_channels_at_different_rates_are_refused(tmp_path, x):
    path = tmp_path / "two_rates.tdms"
    write_tdms(path, x, [{"wf_increment": 1.0 / FS}, {"wf_increment": 40.0 / FS}])
    refused(path, r"channels at different rates: channel 'Vibration/acc_pinion' 25600")
    assert read_quiet(path, channels="acc_gear").fs == FS / 40


# --------------------------------------------------------------------------
# WAV


@pytest.mark.parametrize(
    ("dtype", "full_scale"),
    [(np.int16, 32768.0), (np.int32, 2.0**31), (np.float32, 1.0), (np.float64, 1.0)],
)
def test_wav_round_trip_and_scaling(tmp_path, dtype, full_scale):
    rng = np.random.default_rng(3)
    if np.dtype(dtype).kind == "i":
        info = np.iinfo(dtype)
        raw = rng.integers(info.min, info.max, size=(N, 2), endpoint=True, dtype=dtype)
    else:
        raw = rng.uniform(-1, 1, size=(N, 2)).astype(dtype)
    path = tmp_path / "rec.wav"
    wavfile.write(path, FS, raw)
    rec = read_quiet(path)
    assert rec.fs == FS and rec.fs_source == "WAV header (25600 Hz)"
    assert rec.channels == ("ch0", "ch1") and rec.units == ("", "")
    assert_array_equal(rec.data, raw.T.astype(np.float64) / full_scale)  # exact
    assert rec.metadata["wav_scaling"] == "fraction of full scale"


def test_wav_uint8(tmp_path):
    raw = np.array([0, 64, 128, 192, 255] * 10, dtype=np.uint8)
    path = tmp_path / "u8.wav"
    wavfile.write(path, 8000, raw)
    assert_array_equal(read_quiet(path).data[0], (raw - 128.0) / 128.0)


def test_wav_rate_zero_is_refused(tmp_path, x):
    path = tmp_path / "zero.wav"
    wavfile.write(path, 0, x.T.astype(np.float32))
    refused(path, r"no sampling rate \(the WAV header states 0 Hz\)")
    assert read_quiet(path, fs=FS).fs == FS


# --------------------------------------------------------------------------
# HDF5


def test_hdf5_matrix_with_attributes(tmp_path, x):
    path = tmp_path / "rig.h5"
    with h5py.File(path, "w") as f:
        ds = f.create_dataset("signals", data=x, compression="gzip")
        ds.attrs["sample_rate_hz"] = float(FS)
        ds.attrs["channel_names"] = list(NAMES)
        ds.attrs["units"] = list(UNITS)
    rec = read_quiet(path)
    assert rec.fs == FS and rec.fs_source == "HDF5 /signals@sample_rate_hz"
    assert rec.channels == NAMES and rec.units == UNITS
    assert rec.data.view(np.uint64).tolist() == x.view(np.uint64).tolist()
    assert detect_format(path) == "hdf5"


@pytest.mark.parametrize(
    ("track_order", "listed", "expected", "order"),
    [
        (True, None, ("z_pinion", "a_gear"), "creation order"),
        (False, None, ("a_gear", "z_pinion"), "sorted by name"),
        (False, ["z_pinion", "a_gear"], ("z_pinion", "a_gear"), "as listed"),
    ],
)
def test_hdf5_channel_order(tmp_path, x, track_order, listed, expected, order):
    path = tmp_path / "per_channel.h5"
    with h5py.File(path, "w", track_order=track_order) as f:
        g = f.create_group("Vibration", track_order=track_order)
        g.attrs["wf_increment"] = 1.0 / FS
        if listed:
            g.attrs["channels"] = listed
        for name, row in (("z_pinion", x[0]), ("a_gear", x[1])):
            g.create_dataset(name, data=row).attrs["unit_string"] = "g"
    rec = read_quiet(path)
    assert rec.channels == expected and rec.fs == FS
    assert_array_equal(rec.data, x if expected[0] == "z_pinion" else x[::-1])
    assert rec.metadata["channel_order"].startswith(order)


def test_hdf5_time_dimension_scale(tmp_path, x):
    path = tmp_path / "cf.h5"
    with h5py.File(path, "w") as f:
        t = f.create_dataset("time", data=np.arange(N) * (1000.0 / FS))
        t.attrs["units"] = "ms"
        t.make_scale("time")
        acc = f.create_dataset("acc", data=x[0])
        acc.dims[0].attach_scale(t)
        acc.attrs["units"] = "m/s^2"
    rec = read_quiet(path)
    assert_allclose(rec.fs, FS, rtol=1e-12)
    assert rec.channels == ("acc",) and rec.units == ("m/s^2",)
    assert rec.fs_source == "HDF5 dimension scale /time"


def test_hdf5_without_fs_and_ambiguous_layouts(tmp_path, x):
    path = tmp_path / "nofs.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("acc", data=x[0])
    refused(path, NO_FS)
    two = tmp_path / "two.h5"
    with h5py.File(two, "w") as f:
        f.attrs["fs"] = float(FS)
        f.create_dataset("raw", data=x)
        f.create_dataset("filtered", data=x)
    refused(two, r"several layouts of data \(/filtered, /raw\); pick datasets by path")
    rec = read_quiet(two, channels=["/raw"])
    assert rec.channels == ("raw[0]", "raw[1]") and rec.fs_source == "HDF5 /@fs"


# --------------------------------------------------------------------------
# UFF / UNV dataset 58


def uff_set(i: int, data: np.ndarray, fs: float, binary: int, **changes) -> dict:
    d = pyuff.prepare_58(
        binary=binary,
        id1=NAMES[i],
        func_type=1,
        rsp_node=i + 1,
        rsp_dir=3,
        ref_node=0,
        ref_dir=0,
        abscissa_spacing=1,
        abscissa_spec_data_type=17,
        abscissa_axis_units_lab="s",
        ordinate_spec_data_type=12,
        ordinate_axis_units_lab=UNITS[i],
        orddenom_spec_data_type=13,
        z_axis_spec_data_type=0,
        data=data,
        x=np.arange(data.size) / fs,
    )
    d.update(changes)
    return d


def write_uff(path: Path, sets: list[dict]) -> None:
    # pyuff 2.5.8: write 58b sets one at a time with mode="add" (its "overwrite"
    # mode leaves a 7-byte file for 58b)
    u = pyuff.UFF(str(path))
    for s in sets:
        u.write_sets(s, mode="add")


@pytest.mark.parametrize("binary", [0, 1])
def test_uff_round_trip(tmp_path, x, binary):
    path = tmp_path / "rig.uff"
    write_uff(path, [uff_set(i, x[i], FS, binary) for i in range(2)])
    rec = read_quiet(path)
    assert rec.fs == FS  # 3.90625e-05 s: exact in six digits
    assert rec.fs_source == "UFF set 1 'acc_pinion' abscissa_inc 3.90625e-05 s"
    assert rec.channels == NAMES and rec.units == UNITS
    if binary:
        assert rec.data.view(np.uint64).tolist() == x.view(np.uint64).tolist()
    else:  # ASCII 58 prints 12 significant digits
        assert_allclose(rec.data, x, rtol=1e-11, atol=0)
    assert detect_format(path) == "uff"


@pytest.mark.parametrize(
    ("fs", "read", "note"),
    [
        (51_200, 51_200.0, "51200 Hz, the one integer rate 1.95313e-05 allows"),
        (48_000, 48_000.0, "48000 Hz, the one integer rate 2.08333e-05 allows"),
        # a true 51200/3 Hz: 1/dt of the six printed digits, not forced to an integer
        (51_200 / 3, None, ""),
    ],
)
def test_uff_increment_six_significant_digits(tmp_path, x, fs, read, note):
    path = tmp_path / "r.uff"
    write_uff(path, [uff_set(0, x[0], fs, 1)])
    rec = read_quiet(path)
    printed = rec.fs_source.split("abscissa_inc ")[1].split(" ")[0]
    assert rec.fs == (read if read is not None else 1.0 / float(printed))
    assert (note in rec.fs_source) if note else ("(" not in rec.fs_source)
    assert abs(rec.fs / fs - 1) < 1e-6  # six digits: within a ppm of the true rate


def test_uff_without_time_abscissa_is_refused(tmp_path, x):
    path = tmp_path / "nofs.uff"
    s = uff_set(0, x[0], FS, 0, abscissa_spec_data_type=0)
    s["abscissa_axis_units_lab"] = "NONE"
    s["x"] = np.zeros(N)  # increment 0
    write_uff(path, [s])
    refused(path, NO_FS)


# --------------------------------------------------------------------------
# dispatch, damaged files, the optional extra, the command line


def test_text_file_named_like_a_binary_format_is_refused(tmp_path):
    path = tmp_path / "notes.wav"
    path.write_text("# fs: 10\nax\n1\n2\n")
    refused(path, r"not a WAV \(RIFF\) file \(its first bytes are b'# fs: 10'\)")


def test_binary_format_found_by_content_not_suffix(tmp_path, x):
    path = tmp_path / "export.dat"
    write_tdms(path, x, [{"wf_increment": 1.0 / FS}] * 2)
    assert detect_format(path) == "tdms" and read_quiet(path).fs == FS


@pytest.mark.parametrize(
    ("name", "writer"),
    [
        ("d.mat", lambda p, x: savemat(p, {"acc": x[0], "fs": 1.0 * FS})),
        ("d.tdms", lambda p, x: write_tdms(p, x, [{"wf_increment": 1 / FS}] * 2)),
        ("d.wav", lambda p, x: wavfile.write(p, FS, x.T.astype(np.float32))),
        (
            "d.h5",
            lambda p, x: h5py.File(p, "w").create_dataset("a", data=x).file.close(),
        ),
        ("d.uff", lambda p, x: write_uff(p, [uff_set(0, x[0], FS, 1)])),
    ],
)
def test_truncated_binary_files_fail_in_one_line(tmp_path, x, name, writer):
    path = tmp_path / name
    writer(path, x)
    raw = path.read_bytes()
    for cut in (len(raw) // 2, 64, 3):
        path.write_bytes(raw[:cut])
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RecordingWarning)
                rec = read_recording(path, fs=FS)
        except RecordingError as exc:
            message = str(exc)
            assert message.startswith(f"{name}: ") and len(message.splitlines()) == 1
        else:  # what is left of the file must still be a consistent recording
            assert rec.n_samples >= 2 and np.isfinite(rec.data).all()


def test_missing_extra_is_named(tmp_path, x, monkeypatch):
    path = tmp_path / "rig.tdms"
    write_tdms(path, x, [{"wf_increment": 1.0 / FS}] * 2)
    real = binary.import_module

    def no_nptdms(name: str):
        if name == "nptdms":
            raise ImportError("No module named 'nptdms'")
        return real(name)

    monkeypatch.setattr(binary, "import_module", no_nptdms)
    message = refused(path, r"reading TDMS needs npTDMS")
    assert (
        message
        == "rig.tdms: reading TDMS needs npTDMS: pip install 'gearspall[formats]'"
    )


def test_cli_reads_a_mat_file_and_refuses_one_without_fs(tmp_path, x, capsys):
    t = np.arange(3 * FS) / FS
    noise = np.random.default_rng(2).normal(scale=0.05, size=t.size)
    signal = np.sin(2 * np.pi * 270 * t) + 0.1 * np.sin(2 * np.pi * 10 * t) + noise
    good = tmp_path / "rig.mat"
    savemat(good, {"acc": signal, "fs": float(FS), "units": "m/s^2"})
    assert cli_main(["analyze", str(good), "--teeth", "27", "31", "--rpm", "600"]) == 0
    assert "acc" in capsys.readouterr().out
    bad = tmp_path / "nofs.mat"
    savemat(bad, {"acc": signal})
    assert cli_main(["analyze", str(bad), "--teeth", "27", "31", "--rpm", "600"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nofs.mat: no sampling rate" in err[0]


# --------------------------------------------------------------------------
# MAT element structure, checked before scipy's compiled reader


def damaged_mat(tmp_path: Path, x: np.ndarray) -> tuple[Path, int]:
    """The fuzz suite's case: the data tag of 'fs' damaged (type 2048)."""
    path = tmp_path / "damaged.mat"
    savemat(path, {"a": x[0], "fs": float(FS)})
    raw = bytearray(path.read_bytes())
    name = raw.index(b"\x01\x00\x02\x00fs\x00\x00")  # small element: int8 x 2 'fs'
    raw[name + 8 : name + 12] = (2048).to_bytes(4, "little")
    path.write_bytes(bytes(raw))
    return path, name + 8


def test_damaged_mat_tag_is_refused_not_a_crash(tmp_path, x):
    # scipy 1.17.1's loadmat dies with a bus error / SIGSEGV on this file;
    # run in a child so that a regression fails this test instead of pytest
    path, offset = damaged_mat(tmp_path, x)
    code = (
        "import sys\nfrom diagnose import read_recording, RecordingError\n"
        "try:\n    read_recording(sys.argv[1])\n"
        "except RecordingError as e:\n    print(e)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, (out.returncode, out.stderr[-500:])
    assert out.stdout.strip() == (
        f"damaged.mat: byte {offset}, variable 'fs': damaged MAT file: unknown data "
        "type 2048"
    )


def test_mat_structure_check_accepts_scipys_test_files():
    import scipy.io.matlab

    from diagnose.io.mat_structure import check_mat5

    folder = Path(scipy.io.matlab.__file__).parent / "tests" / "data"
    files = sorted(folder.glob("*.mat"))
    assert len(files) > 50, folder
    checked = 0
    for f in files:
        with open(f, "rb") as fh:
            try:
                major, _ = scipy.io.matlab.matfile_version(fh)
            except ValueError:
                continue
        if major != 1:
            continue
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                scipy.io.loadmat(f)
        except Exception:
            continue  # files scipy itself refuses (its tests of bad input)
        check_mat5(f, f.read_bytes())  # a valid file is never refused
        checked += 1
    assert checked >= 80
