"""Fuzzing recordings: seeded mutations of valid files and the oracle that judges them.

Shared by ``tests/test_fuzz_recordings.py`` (a CI-sized run) and
``benchmarks/fuzz_recordings.py`` (>= 10 000 cases). Each case takes one of a
few valid recordings (the gearspall format, a German decimal-comma DAQ export,
a LabVIEW LVM file, an exponent-format export with a tach, a one-column file,
gzip and CRLF variants), applies one mutation drawn from a seeded generator
(byte and bit flips, truncation anywhere or inside the last line, stray CR
and NUL bytes, inserted bytes, deleted or repeated lines, header edits,
sample-rate metadata edits, giant cells, re-encodings, non-regular paths),
reads it and judges the outcome:

* ``refused``: a :class:`~diagnose.io.RecordingError` (a ``ValueError``) in
  one line that starts with the file name;
* ``read``: a :class:`~diagnose.io.Recording` that is correct for what the
  mutation did: identical to the original for the meaning-preserving ones
  (CRLF, BOMs, UTF-16, trailing blank lines), the original's rows up to a cut
  for truncations, the stated rate for metadata edits with a known answer,
  and for any damage: finite data, fs within 1 % of the original unless the
  damage touched what states it, the original's channel count, no time ramp
  passed off as a channel without a warning, at most as many rows as lines;
* anything else (another exception type, a message of several lines or
  without the file name, a wrong result, a case over its time limit) is a
  failure, reported with the seed that reproduces it.

The command line is judged on a sample of the cases: ``gearspall analyze
FILE --teeth 27 31 --rpm 600`` exits 0, or exits 2 with one error line on
stderr (preceded at most by one-line ``gearspall: warning:`` lines), never a
traceback, never over its time limit.
"""

from __future__ import annotations

import contextlib
import gzip
import io
import json
import math
import os
import select
import signal
import subprocess
import sys
import time
import warnings
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from diagnose import Recording, RecordingError, read_recording

__all__ = ["BASES", "Case", "Fuzz", "make_case", "run_fuzz"]


# --------------------------------------------------------------------------
# the valid recordings


@dataclass(frozen=True)
class Base:
    """A valid recording: its bytes and what reading it must give."""

    name: str
    suffix: str
    raw: bytes  # as written (before gzip)
    fs: float
    channels: tuple[str, ...]
    units: tuple[str, ...]
    data: np.ndarray  # (n_channels, n)
    time: np.ndarray | None  # the time column [s], if any
    fs_line: int | None  # 0-based line index of the metadata line stating fs
    header_line: int | None  # 0-based line index of the header
    delimiter: str
    gz: bool = False
    binary: bool = False


def _signal(n: int, fs: float, seed: int, n_ch: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    mesh = 270.0  # 27 teeth at 600 rpm [Hz]
    x = np.sin(2 * np.pi * mesh * t) * (1 + 0.3 * np.sin(2 * np.pi * 10 * t))
    return np.vstack([x * (k + 1) + rng.normal(scale=0.2, size=n) for k in range(n_ch)])


def _gearspall() -> Base:
    fs, n = 2000.0, 1000
    x = _signal(n, fs, 1, 2)
    t = np.arange(n) / fs
    lines = [
        "# source: gearspall.synth.simulate",
        "# sample_rate_hz: 2000",
        "# speed_rpm: 600",
        "# z_pinion: 27",
        "# z_gear: 31",
        "time [s],ax_p [m/s^2],ay_p [m/s^2]",
    ]
    lines += [f"{t[i]:.17g},{x[0, i]:.17g},{x[1, i]:.17g}" for i in range(n)]
    data = np.array([[float(f"{v:.17g}") for v in row] for row in x])
    return Base(
        "gearspall",
        ".csv",
        ("\n".join(lines) + "\n").encode(),
        fs,
        ("ax_p", "ay_p"),
        ("m/s^2", "m/s^2"),
        data,
        t,
        1,
        5,
        ",",
    )


def _daq_de() -> Base:
    fs, n = 2500.0, 1250
    x = _signal(n, fs, 2, 2)
    t = np.arange(n) / fs
    lines = ["Zeit [s];Beschleunigung [m/s²];Kraft [N]"]
    lines += [
        f"{t[i]:.6f};{x[0, i]:.6f};{x[1, i]:.6f}".replace(".", ",") for i in range(n)
    ]
    data = np.round(x, 6)
    return Base(
        "daq_de",
        ".csv",
        ("\n".join(lines) + "\n").encode("cp1252"),
        fs,
        ("Beschleunigung", "Kraft"),
        ("m/s^2", "N"),
        data,
        np.round(t, 6),
        None,
        0,
        ";",
    )


def _lvm() -> Base:
    fs, n = 2000.0, 1000
    x = _signal(n, fs, 3, 2)
    head = [
        "LabVIEW Measurement\t",
        "Writer_Version\t2",
        "Separator\tTab",
        "Decimal_Separator\t.",
        "X_Columns\tNo",
        "***End_of_Header***\t",
        "\t",
        "Channels\t2\t",
        f"Samples\t{n}\t{n}\t",
        "Y_Unit_Label\tg\tg\t",
        "Delta_X\t0.000500\t0.000500\t",
        "***End_of_Header***\t",
        "Untitled\tUntitled 1\tComment",
    ]
    lines = head + [f"{x[0, i]:.6f}\t{x[1, i]:.6f}\t" for i in range(n)]
    return Base(
        "lvm",
        ".lvm",
        ("\n".join(lines) + "\n").encode(),
        fs,
        ("Untitled", "Untitled 1"),
        ("g", "g"),
        np.round(x, 6),
        None,
        10,
        12,
        "\t",
    )


def _exponent_tach() -> Base:
    fs, n = 2000.0, 1000
    x = _signal(n, fs, 4, 2)
    lines = ["# sample_rate_hz: 2000", "ax [g],ay [g],tach [V]"]
    pulse = (np.arange(n) % 200 == 0) * 5.0
    lines += [f"{x[0, i]:.6e},{x[1, i]:.6e},{pulse[i]:.6e}" for i in range(n)]
    data = np.array([[float(f"{v:.6e}") for v in row] for row in x])
    return Base(
        "exponent_tach",
        ".csv",
        ("\n".join(lines) + "\n").encode(),
        fs,
        ("ax", "ay"),
        ("g", "g"),
        data,
        None,
        0,
        1,
        ",",
    )


def _one_column() -> Base:
    fs, n = 2000.0, 1000
    x = _signal(n, fs, 5, 1)
    lines = ["# fs: 2 kHz", "acc"] + [f"{v:.17g}" for v in x[0]]
    data = np.array([[float(f"{v:.17g}") for v in x[0]]])
    return Base(
        "one_column",
        ".txt",
        ("\n".join(lines) + "\n").encode(),
        fs,
        ("acc",),
        ("",),
        data,
        None,
        0,
        1,
        ",",
    )


def _gz(base: Base) -> Base:
    return Base(
        **{**base.__dict__, "name": base.name + ".gz", "suffix": ".csv.gz", "gz": True}
    )


BASES: tuple[Base, ...] = (
    _gearspall(),
    _daq_de(),
    _lvm(),
    _exponent_tach(),
    _one_column(),
)
BASES = (*BASES, _gz(BASES[0]), _gz(BASES[3]))


def _binary_bases() -> tuple[Base, ...]:
    """Small MAT, WAV, TDMS, HDF5 and UFF58 files, written by their libraries."""
    import tempfile

    import h5py
    import pyuff
    from nptdms import ChannelObject, TdmsWriter
    from scipy.io import savemat, wavfile

    fs, n = 2000.0, 400
    x = _signal(n, fs, 6, 2)
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        writers = {
            ".mat": lambda p: savemat(
                p, {"a": x[0], "b": x[1], "fs": fs, "units": "g"}
            ),
            ".wav": lambda p: wavfile.write(p, int(fs), x.T.astype(np.float32)),
            ".tdms": lambda p: _tdms(p, x, fs, TdmsWriter, ChannelObject),
            ".h5": lambda p: _h5(p, x, fs, h5py),
            ".uff": lambda p: _uff(p, x, fs, pyuff),
        }
        for suffix, write in writers.items():
            path = folder / f"base{suffix}"
            write(path)
            out.append(
                Base(
                    f"bin{suffix.replace('.', '_')}",
                    suffix,
                    path.read_bytes(),
                    fs,
                    (),
                    (),
                    x,
                    None,
                    None,
                    None,
                    "",
                    binary=True,
                )
            )
    return tuple(out)


def _tdms(path, x, fs, writer, channel):
    with writer(path) as w:
        w.write_segment(
            [
                channel("V", f"c{k}", x[k], properties={"wf_increment": 1 / fs})
                for k in range(2)
            ]
        )


def _h5(path, x, fs, h5py):
    with h5py.File(path, "w") as f:
        f.create_dataset("s", data=x).attrs["fs"] = fs


def _uff(path, x, fs, pyuff):
    u = pyuff.UFF(str(path))
    for k in range(2):
        u.write_sets(
            pyuff.prepare_58(
                binary=k,
                id1=f"c{k}",
                func_type=1,
                rsp_node=k + 1,
                rsp_dir=3,
                ref_node=0,
                ref_dir=0,
                abscissa_spacing=1,
                abscissa_spec_data_type=17,
                abscissa_axis_units_lab="s",
                ordinate_spec_data_type=12,
                ordinate_axis_units_lab="g",
                orddenom_spec_data_type=13,
                z_axis_spec_data_type=0,
                data=x[k],
                x=np.arange(x.shape[1]) / fs,
            ),
            mode="add",
        )


BINARY_BASES = _binary_bases()


# --------------------------------------------------------------------------
# mutations: each returns (bytes or a special path kind, expectation, detail)

# expectations
SAME = "same"  # must read exactly as the original
REFUSE = "refuse"  # must be refused
PREFIX = "prefix"  # the original's rows up to a cut
FS = "fs"  # a stated rate with a known answer (detail: Hz, or None = refuse)
ANY = "any"  # damage: refused, or a consistent recording (see module doc)


def _lines(raw: bytes) -> list[bytes]:
    return raw.split(b"\n")


def _data_lines(base: Base) -> range:
    first = (base.header_line or 0) + 1
    return range(first, len(_lines(base.raw)) - 1)


def m_byte_flip(rng, base):
    raw = bytearray(base.raw)
    k = int(rng.integers(1, 6))
    for _ in range(k):
        raw[int(rng.integers(len(raw)))] = int(rng.integers(256))
    return bytes(raw), ANY, k


def m_bit_flip(rng, base):
    raw = bytearray(base.raw)
    pos = int(rng.integers(len(raw)))
    raw[pos] ^= 1 << int(rng.integers(8))
    return bytes(raw), ANY, 1


def m_truncate(rng, base):
    cut = int(rng.integers(0, len(base.raw)))
    return base.raw[:cut], PREFIX, cut


def m_truncate_last_line(rng, base):
    raw = base.raw.rstrip(b"\n")
    start = raw.rfind(b"\n") + 1
    cut = int(rng.integers(start + 1, len(raw) + 1))
    return raw[:cut], PREFIX, cut


def m_stray_cr(rng, base):
    raw = base.raw
    pos = int(rng.integers(1, len(raw) - 1))
    out = raw[:pos] + b"\r" + raw[pos:]
    # a \r put right before a \n makes a CRLF line end: harmless
    return out, (SAME if raw[pos : pos + 1] == b"\n" else REFUSE), pos


def m_cr_line_ends(rng, base):
    return base.raw.replace(b"\n", b"\r\n"), SAME, 0


def m_mac_line_ends(rng, base):
    return base.raw.replace(b"\n", b"\r"), REFUSE, 0


def m_nul(rng, base):
    raw = base.raw
    pos = int(rng.integers(len(raw)))
    return raw[:pos] + b"\x00" + raw[pos:], ANY, 1


def m_insert_bytes(rng, base):
    raw = base.raw
    pos = int(rng.integers(len(raw)))
    junk = bytes(rng.integers(0, 256, size=int(rng.integers(1, 16)), dtype=np.uint8))
    return raw[:pos] + junk + raw[pos:], ANY, len(junk)


def m_delete_bytes(rng, base):
    raw = base.raw
    pos = int(rng.integers(len(raw)))
    k = int(rng.integers(1, 20))
    return raw[:pos] + raw[pos + k :], ANY, k


def m_repeat_line(rng, base):
    lines = _lines(base.raw)
    i = int(rng.choice(_data_lines(base)))
    lines.insert(i, lines[i])
    return b"\n".join(lines), ANY, 1


def m_delete_line(rng, base):
    lines = _lines(base.raw)
    i = int(rng.integers(0, len(lines) - 1))
    del lines[i]
    return b"\n".join(lines), ANY, 1


def m_swap_lines(rng, base):
    lines = _lines(base.raw)
    rows = _data_lines(base)
    i, j = (int(v) for v in rng.choice(rows, size=2, replace=False))
    lines[i], lines[j] = lines[j], lines[i]
    return b"\n".join(lines), ANY, 2


def m_header_drop_cell(rng, base):
    lines = _lines(base.raw)
    h = base.header_line
    cells = lines[h].split(base.delimiter.encode())
    filled = [k for k, c in enumerate(cells) if c.strip() and c.strip() != b"Comment"]
    if len(filled) < 2:
        return base.raw, SAME, 0
    del cells[int(rng.choice(filled))]
    lines[h] = base.delimiter.encode().join(cells)
    return b"\n".join(lines), REFUSE, 0


def m_header_add_cell(rng, base):
    if base.delimiter.encode() not in _lines(base.raw)[base.header_line]:
        return m_byte_flip(rng, base)  # a one-column file: no delimiter to add
    lines = _lines(base.raw)
    h = base.header_line
    lines[h] = lines[h] + base.delimiter.encode() + b"extra [g]"
    if base.name == "lvm":  # 'Comment' stands where a name would go
        lines[h] = lines[h] + base.delimiter.encode() + b"more [g]"
    return b"\n".join(lines), REFUSE, 0


def m_header_remove(rng, base):
    lines = _lines(base.raw)
    del lines[base.header_line]
    return b"\n".join(lines), ANY, 1


# (value, what it must read as): Hz, None (refused), or "nt" = Hz only without
# a time column (with one, a rate that disagrees is refused)
_RATE_VALUES = (
    ("2000", 2000.0),
    ("2 kHz", 2000.0),
    ("2,000", 2000.0),  # the bases' bodies show '.' decimals: thousands
    ("2.000", ("nt", 2.0)),  # 2 Hz: disagrees with a time column
    ("2000 Hz extra", None),
    ("True", None),
    ("fast", None),
    ("1e308", None),
    ("1e-308", None),
    ("1e-9", None),
    ("2000000 mHz", 2000.0),
    ("2000 mhz", None),
    ("2000 MHz", None),
    ("-2000", None),
    ("0", None),
    ("nan", None),
    ("inf", None),
    ("", None),
    ("2000 S/s", 2000.0),
    ("4000", ("nt", 4000.0)),
    ("0.5", None),  # below 1 Hz
)
# intervals for LabVIEW's Delta_X (the file declares '.' decimals)
_INTERVAL_VALUES = (
    ("0.000500", 2000.0),
    ("0.0005", 2000.0),
    ("5e-4", 2000.0),
    ("500 us", 2000.0),
    ("5,000E-4", None),  # ',' in a '.' file: no thousands group
    ("0.000501", None),  # six decimals: 1994 ... 1998 Hz, too coarse alone
    ("True", None),
    ("0", None),
    ("1e-308", None),
    ("1", 1.0),
    ("2", None),
)


def m_metadata_rate(rng, base):
    if base.fs_line is None:
        return m_byte_flip(rng, base)
    lines = _lines(base.raw)
    if base.name.startswith("lvm"):
        value, expect = _INTERVAL_VALUES[int(rng.integers(len(_INTERVAL_VALUES)))]
        lines[base.fs_line] = f"Delta_X\t{value}\t{value}\t".encode()
        return b"\n".join(lines), FS, expect
    value, expect = _RATE_VALUES[int(rng.integers(len(_RATE_VALUES)))]
    if isinstance(expect, tuple):
        expect = None if base.time is not None else expect[1]
    key = lines[base.fs_line].decode().split(":")[0]
    lines[base.fs_line] = f"{key}: {value}".encode()
    return b"\n".join(lines), FS, expect


def m_metadata_repeat(rng, base):
    if base.fs_line is None or base.name.startswith("lvm"):
        return m_byte_flip(rng, base)
    lines = _lines(base.raw)
    key = lines[base.fs_line].split(b":")[0]
    other = bytes(key) + b": " + str(int(rng.integers(3000, 9000))).encode()
    lines.insert(base.fs_line + 1, other)
    return b"\n".join(lines), REFUSE, 0


def m_samples_count(rng, base):
    lines = _lines(base.raw)
    n = base.data.shape[1]
    wrong = n + int(rng.choice([-500, -1, 1, 1000]))
    at = 0 if base.header_line is None else base.header_line
    sep = base.delimiter
    lines.insert(
        at,
        f"Samples{sep}{wrong}".encode()
        if sep != ","
        else f"# Samples: {wrong}".encode(),
    )
    return b"\n".join(lines), REFUSE, 0


def m_giant_cell(rng, base):
    lines = _lines(base.raw)
    where = int(rng.choice([base.header_line, *_data_lines(base)[:5], len(lines) - 2]))
    cell = ("x" if rng.random() < 0.5 else "7") * int(rng.integers(131_000, 300_000))
    if rng.random() < 0.5:
        cell = f'"{cell}"'
    cells = lines[where].split(base.delimiter.encode())
    cells[0] = cell.encode()
    lines[where] = base.delimiter.encode().join(cells)
    return b"\n".join(lines), ANY, 1


def m_bad_number(rng, base):
    lines = _lines(base.raw)
    i = int(rng.choice(_data_lines(base)))
    cells = lines[i].split(base.delimiter.encode())
    k = int(rng.integers(len([c for c in cells if c.strip()])))
    bad = [b"1O", b"nan", b"inf", b"", b"1e999", b"--1", b"0x1F", b"1,2,3", b"\xff\xfe"]
    cells[k] = bad[int(rng.integers(len(bad)))]
    lines[i] = base.delimiter.encode().join(cells)
    return b"\n".join(lines), ANY, 1


def m_encoding(rng, base):
    text = base.raw.decode("cp1252" if base.name.startswith("daq_de") else "utf-8")
    kind = ["utf-8-sig", "utf-16", "utf-16-le-nobom", "latin-1", "utf-8"][
        int(rng.integers(5))
    ]
    if kind == "utf-16-le-nobom":
        return text.encode("utf-16-le"), REFUSE, 0
    try:
        return text.encode(kind), SAME, 0
    except UnicodeEncodeError:
        return base.raw, SAME, 0


def m_blank_lines(rng, base):
    return base.raw + b"\n\n \n", SAME, 0


def m_empty(rng, base):
    return [b"", b"\n", b"\xef\xbb\xbf", b"\x1f\x8b"][int(rng.integers(4))], REFUSE, 0


def m_special_path(rng, base):
    return ["fifo", "directory", "missing"][int(rng.integers(3))], REFUSE, 0


MUTATIONS: dict[str, Callable] = {
    "byte_flip": m_byte_flip,
    "bit_flip": m_bit_flip,
    "truncate": m_truncate,
    "truncate_last_line": m_truncate_last_line,
    "stray_cr": m_stray_cr,
    "crlf": m_cr_line_ends,
    "cr_only": m_mac_line_ends,
    "nul": m_nul,
    "insert_bytes": m_insert_bytes,
    "delete_bytes": m_delete_bytes,
    "repeat_line": m_repeat_line,
    "delete_line": m_delete_line,
    "swap_lines": m_swap_lines,
    "header_drop_cell": m_header_drop_cell,
    "header_add_cell": m_header_add_cell,
    "header_remove": m_header_remove,
    "metadata_rate": m_metadata_rate,
    "metadata_repeat": m_metadata_repeat,
    "samples_count": m_samples_count,
    "giant_cell": m_giant_cell,
    "bad_number": m_bad_number,
    "encoding": m_encoding,
    "blank_lines": m_blank_lines,
    "empty": m_empty,
    "special_path": m_special_path,
}
# gzip damage: the mutation is applied to the compressed bytes
_GZ_DAMAGE = ("byte_flip", "bit_flip", "truncate", "insert_bytes", "delete_bytes")
# what a binary file (MAT, WAV, TDMS, HDF5, UFF) is put through
_BINARY_DAMAGE = (*_GZ_DAMAGE, "nul", "empty", "special_path")


@dataclass(frozen=True)
class Case:
    """One fuzz case: which base, which mutation, the seed that makes it."""

    index: int
    seed: int
    base: Base
    mutation: str
    content: bytes | str  # bytes, or "fifo" / "directory" / "missing"
    expect: str
    detail: object
    on_compressed: bool = False


def make_case(seed: int, index: int) -> Case:
    """The ``index``-th case of the run ``seed`` (reproducible on its own)."""
    rng = np.random.default_rng([seed, index])
    bases = (*BASES, *BINARY_BASES)
    base = bases[int(rng.integers(len(bases)))]
    names = _BINARY_DAMAGE if base.binary else tuple(MUTATIONS)
    name = names[int(rng.integers(len(names)))]
    on_compressed = base.gz and name in _GZ_DAMAGE and rng.random() < 0.5
    if on_compressed:
        packed = Base(**{**base.__dict__, "raw": gzip.compress(base.raw, mtime=0)})
        content, expect, detail = MUTATIONS[name](rng, packed)
        expect = ANY
    else:
        content, expect, detail = MUTATIONS[name](rng, base)
        if base.binary and expect == PREFIX:
            expect = ANY  # a cut binary file: refused, or what is left of it
        if base.gz and isinstance(content, bytes):
            content = gzip.compress(content, mtime=0)
    return Case(index, seed, base, name, content, expect, detail, on_compressed)


# --------------------------------------------------------------------------
# running and judging


class _Timeout(Exception):
    pass


@contextlib.contextmanager
def _time_limit(seconds: float) -> Iterator[None]:
    """Raise _Timeout in the main thread after ``seconds`` (SIGALRM)."""
    if not hasattr(signal, "setitimer"):
        yield
        return

    def on_alarm(signum, frame):
        raise _Timeout

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _place(case: Case, folder: Path) -> Path:
    path = (
        folder
        / f"case{case.index}_{case.base.name.replace('.', '_')}{case.base.suffix}"
    )
    if case.content == "fifo":
        os.mkfifo(path)
    elif case.content == "directory":
        path.mkdir()
    elif case.content == "missing":
        pass
    else:
        assert isinstance(case.content, bytes)
        path.write_bytes(case.content)
    return path


def _cleanup(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        path.rmdir()
    elif path.exists() or path.is_fifo():
        path.unlink()


def _one_line(message: str, path: Path) -> str | None:
    """Why an error message is not one line naming the file (or None if it is)."""
    if len(message.splitlines()) != 1 or "\n" in message or "\r" in message:
        return f"message of {len(message.splitlines())} lines: {message[:300]!r}"
    if not message.startswith(f"{path.name}: "):
        return f"message does not start with the file name: {message[:300]!r}"
    return None


def _judge(case: Case, path: Path, rec: Recording, caught: list[str]) -> str | None:
    """Why a returned recording is not a correct result (or None if it is)."""
    base = case.base
    if not np.isfinite(rec.data).all() or rec.n_samples < 2:
        return "non-finite data or fewer than 2 samples"
    if not (1.0 <= rec.fs <= 10e6):
        return f"fs {rec.fs!r} outside 1 Hz ... 10 MHz"
    orig = base.data
    if base.binary:
        return (
            None
            if case.expect != REFUSE
            else f"read, but must be refused ({rec.channels})"
        )
    if case.expect == SAME:
        if (
            rec.channels != base.channels
            or rec.units != base.units
            or rec.fs != base.fs
            or rec.data.shape != orig.shape
            or not np.array_equal(rec.data, orig)
        ):
            return (
                f"differs from the original: channels {rec.channels}, units "
                f"{rec.units}, fs {rec.fs}, shape {rec.data.shape}"
            )
        return None
    if case.expect == REFUSE:
        return f"read, but must be refused ({rec.channels}, fs {rec.fs})"
    if case.expect == FS:
        if case.detail is None:
            return f"metadata rate edit must be refused, read fs {rec.fs}"
        if abs(rec.fs / float(case.detail) - 1) > 1e-12:
            return f"fs {rec.fs} where the edited metadata says {case.detail}"
    text_lines = _text_lines(case)
    ramp = base.time
    if ramp is not None:
        for k, name in enumerate(rec.channels):
            x = rec.data[k]
            m = min(x.size, ramp.size)
            is_ramp = m > 32 and np.allclose(x[:m], ramp[:m], rtol=0, atol=1e-9)
            if is_ramp and not any("is it a time column" in w for w in caught):
                return f"the time ramp is channel {name!r}, without a warning"
    header = (
        _lines(base.raw)[base.header_line] if base.header_line is not None else None
    )
    header_intact = text_lines is not None and header in text_lines
    if header_intact and len(rec.channels) != len(base.channels):
        return f"{len(rec.channels)} channels where the file has {len(base.channels)}"
    if text_lines is not None and rec.n_samples > len(text_lines):
        return f"{rec.n_samples} samples from a file of {len(text_lines)} lines"
    if base.time is not None and abs(rec.fs / base.fs - 1) > 0.01:
        return f"fs {rec.fs} where the time column gives {base.fs}"
    fs_line = _lines(base.raw)[base.fs_line] if base.fs_line is not None else None
    fs_intact = text_lines is not None and fs_line in text_lines
    if base.time is None and fs_intact and rec.fs != base.fs:
        return f"fs {rec.fs} where the metadata says {base.fs}"
    if case.expect == PREFIX and not case.on_compressed:
        n = rec.n_samples
        if n > orig.shape[1]:
            return f"{n} samples after a cut of a file of {orig.shape[1]}"
        if not header_intact:
            return None
        if not np.array_equal(rec.data[:, : n - 1], orig[:, : n - 1]):
            return "rows before the cut differ from the original"
        last_ok = np.array_equal(rec.data[:, n - 1], orig[:, n - 1])
        if not last_ok and _ends_with_newline(case):
            return "the last row differs from the original"
    return None


def _text_lines(case: Case) -> list[bytes] | None:
    """The mutated file's lines (decompressed), or None if it has none to show."""
    raw = case.content
    if not isinstance(raw, bytes):
        return None
    if case.base.gz:
        try:
            raw = gzip.decompress(raw)
        except Exception:
            return None
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        return None
    return raw.replace(b"\r\n", b"\n").split(b"\n")


def _ends_with_newline(case: Case) -> bool:
    raw = case.content
    assert isinstance(raw, bytes)
    if case.base.gz:
        raw = gzip.decompress(raw)
    return raw.endswith((b"\n", b"\r"))


def check_library(case: Case, folder: Path, limit_s: float) -> tuple[str, str | None]:
    """Read one case with the library; return (outcome, failure or None).

    Binary files are read in a forked child: their readers are compiled
    libraries (scipy's MAT reader, HDF5), and a crash there (a signal, not an
    exception) must be counted as a failure, not end the run.
    """
    if case.base.binary and hasattr(os, "fork"):
        return _in_child(lambda: _check_library(case, folder, limit_s), limit_s)
    return _check_library(case, folder, limit_s)


def _in_child(run: Callable[[], tuple[str, str | None]], limit_s: float):
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: judge, report one JSON line, exit at once
        os.close(read_end)
        code = 0
        try:
            outcome, failure = run()
            os.write(write_end, json.dumps([outcome, failure]).encode())
        except BaseException:
            code = 3
        finally:
            os._exit(code)
    os.close(write_end)
    deadline = time.monotonic() + 3 * limit_s
    chunks = []
    with os.fdopen(read_end, "rb") as fh:
        while True:
            ready = select.select([fh], [], [], max(0.0, deadline - time.monotonic()))[
                0
            ]
            if not ready:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                return "timeout", f"over {3 * limit_s:g} s (killed)"
            chunk = os.read(fh.fileno(), 65536)
            if not chunk:
                break
            chunks.append(chunk)
    _, status = os.waitpid(pid, 0)
    if os.WIFSIGNALED(status):
        name = signal.Signals(os.WTERMSIG(status)).name
        return "crash", f"the reader died of {name} (a crash in compiled code)"
    if not chunks:
        return "crash", f"the child exited with status {os.WEXITSTATUS(status)}"
    outcome, failure = json.loads(b"".join(chunks))
    return outcome, failure


def _check_library(case: Case, folder: Path, limit_s: float) -> tuple[str, str | None]:
    path = _place(case, folder)
    caught: list[str] = []
    try:
        with _time_limit(limit_s), warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            try:
                rec = read_recording(path)
            finally:
                caught = [str(w.message) for w in record]
        bad_warning = next((w for w in caught if len(w.splitlines()) != 1), None)
        if bad_warning is not None:
            return "read", f"warning of several lines: {bad_warning[:200]!r}"
        return "read", _judge(case, path, rec, caught)
    except RecordingError as exc:
        if case.expect == SAME:
            return "refused", f"refused a harmless change: {exc}"
        return "refused", _one_line(str(exc), path)
    except _Timeout:
        return "timeout", f"over {limit_s:g} s"
    except Exception as exc:  # the failure class: not the library's own error
        return "crash", f"{type(exc).__name__}: {str(exc)[:300]}"
    finally:
        _cleanup(path)


def check_cli(
    case: Case, folder: Path, limit_s: float, *, subprocess_run: bool = False
) -> tuple[str, str | None]:
    """Run ``gearspall analyze`` on one case; return (outcome, failure or None)."""
    path = _place(case, folder)
    argv = ["analyze", str(path), "--teeth", "27", "31", "--rpm", "600"]
    try:
        if subprocess_run:
            try:
                done = subprocess.run(
                    [sys.executable, "-m", "synth.cli", *argv],
                    capture_output=True,
                    text=True,
                    timeout=limit_s,
                    stdin=subprocess.DEVNULL,
                )
            except subprocess.TimeoutExpired:
                return "cli_timeout", f"over {limit_s:g} s"
            status, err = done.returncode, done.stderr
        else:
            status, err = _cli_in_process(argv, limit_s)
        if "Traceback" in err:
            return "cli_crash", f"traceback: {err[-400:]!r}"
        if status == 0:
            return "cli_ok", None
        lines = [ln for ln in err.splitlines() if ln.strip()]
        errors = [ln for ln in lines if not ln.startswith("gearspall: warning: ")]
        if status != 2 or len(errors) != 1 or lines[-1] != errors[0]:
            return "cli_bad", f"exit {status}, stderr {err[-400:]!r}"
        # the analysis itself may refuse a file the reader read (too short, ...)
        return (
            "cli_refused" if len(lines) == 1 else "cli_refused_after_warnings"
        ), None
    except _Timeout:
        return "cli_timeout", f"over {limit_s:g} s"
    finally:
        _cleanup(path)


def _cli_in_process(argv: list[str], limit_s: float) -> tuple[int, str]:
    from synth.cli import main

    err, out = io.StringIO(), io.StringIO()
    with (
        _time_limit(limit_s),
        contextlib.redirect_stderr(err),
        contextlib.redirect_stdout(out),
        warnings.catch_warnings(),
    ):
        try:
            status = main(argv)
        except SystemExit as exc:
            status = int(exc.code or 0)
        except _Timeout:
            raise
        except BaseException:
            import traceback

            err.write("Traceback (most recent call last):\n" + traceback.format_exc())
            status = 1
    return status, err.getvalue()


@dataclass
class Fuzz:
    """Counts of a fuzz run."""

    cases: int = 0
    cli_cases: int = 0
    outcomes: Counter = field(default_factory=Counter)
    by_mutation: Counter = field(default_factory=Counter)
    failures: list[tuple[int, str, str, str]] = field(default_factory=list)
    seconds: float = 0.0


def run_fuzz(
    seed: int,
    n_cases: int,
    folder: Path,
    *,
    budget_s: float = math.inf,
    limit_s: float = 10.0,
    cli_every: int = 0,
    cli_subprocess_every: int = 0,
    progress: Callable[[int, Fuzz], None] | None = None,
) -> Fuzz:
    """Run up to ``n_cases`` seeded cases within ``budget_s`` seconds.

    Every ``cli_every``-th case also goes through ``gearspall analyze`` in
    this process, every ``cli_subprocess_every``-th through a subprocess.
    """
    result = Fuzz()
    start = time.perf_counter()
    for index in range(n_cases):
        if time.perf_counter() - start > budget_s:
            break
        result.seconds = time.perf_counter() - start
        if progress is not None:
            progress(index, result)
        case = make_case(seed, index)
        outcome, failure = check_library(case, folder, limit_s)
        result.cases += 1
        result.outcomes[outcome] += 1
        result.by_mutation[(case.mutation, outcome)] += 1
        if failure:
            result.failures.append((index, case.base.name, case.mutation, failure))
        for every, sub in ((cli_every, False), (cli_subprocess_every, True)):
            if every and index % every == 0:
                outcome, failure = check_cli(
                    case, folder, limit_s * 6, subprocess_run=sub
                )
                result.cli_cases += 1
                result.outcomes[outcome] += 1
                if failure:
                    result.failures.append(
                        (index, case.base.name, f"cli:{case.mutation}", failure)
                    )
    result.seconds = time.perf_counter() - start
    return result
