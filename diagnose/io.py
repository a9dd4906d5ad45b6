"""Recorded accelerometer CSVs in: sniffing, fast parsing and validation.

:func:`read_recording` reads the recording format that ``gearspall simulate``
writes (``docs/conventions.md``) bit-exactly, and the habits of real
data-acquisition exports (``../shared/condition_monitoring.md``): comma,
semicolon or tab delimiters, decimal commas, ``#``/``%``/``//`` preambles,
``key: value`` and ``key,value`` metadata lines, LabVIEW-style headers,
``name (unit)`` / ``name [unit]`` headers, extra unit rows, time columns in
s, ms, ISO 8601 or epoch seconds, tach/rpm channels and gzip.

The first lines of the file are sniffed in Python; the numeric body is parsed
by ``pyarrow.csv`` (multithreaded, correctly rounded float parsing), then
checked with NumPy. Malformed input raises :class:`RecordingError` with one
line naming the file line (1-based) and the column; suspicious but usable
input (clipping, timing jitter) gives a :class:`RecordingWarning`.
The sampling rate is never guessed.
"""

from __future__ import annotations

import csv
import gzip
import math
import re
import warnings
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Literal, NoReturn

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv
from numpy.typing import NDArray

__all__ = [
    "STANDARD_GRAVITY",
    "Recording",
    "RecordingError",
    "RecordingWarning",
    "read_recording",
]

STANDARD_GRAVITY = 9.80665
"""Standard acceleration of gravity g_n [m/s^2] (CGPM 1901), used for g <-> m/s^2."""

_FS_TOLERANCE = 0.01  # relative disagreement allowed between two fs sources [-]
_JITTER_WARN = 0.01  # std(dt) / mean(dt) above which jitter is reported [-]
_NONUNIFORM = 0.5  # max |dt_i - mean dt| / mean dt above which we refuse [-]
_CLIP_MIN_RUN = 4  # consecutive samples at the max/min that count as clipping
_EPOCH_MS_MIN = 1e11  # unitless times above this look like epoch milliseconds [s]
_HEAD_BYTES = 1 << 20  # bytes read for sniffing
_HEAD_LINES = 2000  # lines searched for the start of the data
_CONFIRM_ROWS = 20  # rows after the first data row that must agree on the layout

_COMMENT_PREFIXES = ("#", "%", "//")
_DELIMITERS = ("\t", ";", ",", "|")  # preference order when several fit
# pyarrow's default null spellings: these cells become gaps, not parse errors
_NULLS = frozenset(pa_csv.ConvertOptions().null_values)
_SPECIALS = frozenset(s + w for s in ("", "+", "-") for w in ("inf", "infinity", "nan"))
_NUMBER = {
    ".": re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"),
    ",": re.compile(r"[+-]?(?:\d+(?:,\d*)?|,\d+)(?:[eE][+-]?\d+)?"),
}
_TIMESTAMP = re.compile(
    r"\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}:\d{2}(?:\.\d+)?(?P<zone>Z|[+-]\d{2}:?\d{2})?"
)
_KEY_VALUE = re.compile(r"(?P<key>[A-Za-z_][^:=]*?)\s*[:=]\s*(?P<value>.*)")
_HEADER_UNIT = re.compile(
    r"(?P<name>.*?)\s*(?:\[(?P<u1>[^\]]*)\]|\((?P<u2>[^)]*)\))\s*"
)
_VALUE_UNIT = {
    dec: re.compile(rf"(?P<num>{num.pattern})\s*(?P<unit>.*)")
    for dec, num in _NUMBER.items()
}

_UNIT_ALIASES = {
    "g": "g",
    "gn": "g",
    "g0": "g",
    "m/s^2": "m/s^2",
    "m/s2": "m/s^2",
    "m/s²": "m/s^2",
    "m/s/s": "m/s^2",
    "m/s**2": "m/s^2",
    "m s^-2": "m/s^2",
    "m*s^-2": "m/s^2",
    "m·s^-2": "m/s^2",
    "m/sec^2": "m/s^2",
    "m/sec2": "m/s^2",
    "mv": "mV",
    "v": "V",
    "s": "s",
    "sec": "s",
    "ms": "ms",
    "msec": "ms",
    "us": "us",
    "µs": "us",
    "μs": "us",
    "ns": "ns",
    "rpm": "rpm",
    "r/min": "rpm",
    "rev/min": "rpm",
    "1/min": "rpm",
    "hz": "Hz",
    "rev/s": "Hz",
    "rad/s": "rad/s",
    "khz": "kHz",
    "n": "N",
    "m": "m",
    "mm": "mm",
}
# short tokens that may fill an extra unit row under the header
_UNIT_WORDS = frozenset(_UNIT_ALIASES) | {
    "-",
    "1",
    "%",
    "mm/s",
    "m/s",
    "in/s",
    "ips",
    "um",
    "µm",
    "μm",
    "pa",
    "kpa",
    "n·m",
    "nm",
    "n*m",
    "°c",
    "degc",
    "deg",
    "rad",
    "counts",
    "v/v",
}
_TIME_SCALE = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
# A unitless time column is read as seconds only if its mean step lies in
# [_UNITLESS_STEP_MIN_S, _UNITLESS_STEP_MAX_S] (fs 1 Hz .. 10 MHz).
_UNITLESS_STEP_MIN_S = 1e-7
_UNITLESS_STEP_MAX_S = 1.0
_TIME_NAMES = {
    "time": None,
    "t": None,
    "x_value": None,
    "timestamp": None,
    "time_stamp": None,
    "datetime": None,
    "date_time": None,
    "elapsed_time": None,
    "relative_time": None,
    "time_s": "s",
    "t_s": "s",
    "time_ms": "ms",
    "t_ms": "ms",
    "time_us": "us",
    "seconds": "s",
}
_TACH_TOKENS = frozenset(
    {"tach", "tacho", "tachometer", "keyphasor", "kph", "rpm", "speed", "opr"}
)
_RPM_TOKENS = frozenset({"rpm", "speed"})
_FS_KEYS = frozenset(
    {
        "sample_rate_hz",
        "sample_rate",
        "samplerate",
        "sampling_rate",
        "sampling_rate_hz",
        "sampling_frequency",
        "sampling_frequency_hz",
        "sample_frequency",
        "sampling_freq",
        "sample_freq",
        "scan_rate",
        "fs",
        "fs_hz",
    }
)
_INTERVAL_KEYS = frozenset(
    {
        "delta_x",
        "dt",
        "sample_interval",
        "sampling_interval",
        "sample_period",
        "sampling_period",
        "time_step",
        "time_increment",
    }
)
_UNITS_KEYS = frozenset({"units", "unit", "y_unit_label", "unit_y"})
_RATE_UNITS = {"": 1.0, "hz": 1.0, "s/s": 1.0, "sps": 1.0, "samples/s": 1.0}
_RATE_UNITS |= {"khz": 1e3, "ks/s": 1e3, "ksps": 1e3, "mhz": 1e6}


class RecordingError(ValueError):
    """A recording file that cannot be read as asked; the message names line/column."""


class RecordingWarning(UserWarning):
    """A recording that was read but looks suspicious (clipping, timing jitter)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Recording:
    """A recorded (or simulated) multichannel signal at a constant sampling rate.

    Parameters
    ----------
    data : ndarray, shape (n_channels, n_samples)
        Samples, one row per channel, float64, in :attr:`units`.
    fs : float
        Sampling rate [Hz].
    channels : tuple of str
        Channel names, one per row of ``data``, unique.
    units : tuple of str
        Unit of each channel (``"m/s^2"``, ``"g"``, ``"mV"``, ...; ``""`` when
        unknown).
    tach : ndarray, shape (n_samples,), optional
        Tachometer signal: pulses (``tach_kind="pulse"``, as recorded) or
        shaft speed (``tach_kind="rpm"``, [rev/min]).
    tach_name : str, optional
        Column the tach came from.
    tach_kind : {"pulse", "rpm"}, optional
        What ``tach`` holds; required when ``tach`` is given.
    metadata : dict of str to str
        The file's metadata lines, keys and values as written.
    source : str
        Where the data came from (the file path for :func:`read_recording`).
    time_jitter : float, optional
        Standard deviation of the time-stamp intervals over their mean [-];
        None when the file had no time column.
    fs_source : str
        Where ``fs`` came from (``"caller"``, ``"metadata 'sample_rate_hz'"``,
        ``"time column 'time'"``), so that a sampling rate is never anonymous.

    Examples
    --------
    >>> rec = Recording(data=np.zeros((2, 100)), fs=1000.0, channels=("ax", "ay"),
    ...                 units=("g", "g"))
    >>> rec.n_samples, rec.duration, rec.channel("ay").shape
    (100, 0.1, (100,))
    """

    data: NDArray[np.float64]
    fs: float
    channels: tuple[str, ...]
    units: tuple[str, ...]
    tach: NDArray[np.float64] | None = None
    tach_name: str | None = None
    tach_kind: Literal["pulse", "rpm"] | None = None
    metadata: dict[str, str] = field(default_factory=dict)
    source: str = ""
    time_jitter: float | None = None
    fs_source: str = "caller"

    def __post_init__(self) -> None:
        data = np.asarray(self.data, dtype=np.float64)
        if data.ndim != 2:
            raise ValueError(
                f"data must have shape (n_channels, n_samples), got {data.shape}"
            )
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "channels", tuple(self.channels))
        object.__setattr__(self, "units", tuple(self.units))
        if not (math.isfinite(self.fs) and self.fs > 0):
            raise ValueError(f"fs must be a finite number > 0 Hz, got {self.fs}")
        if len(self.channels) != data.shape[0] or len(self.units) != data.shape[0]:
            raise ValueError(
                f"{data.shape[0]} data rows need as many channels and units, got "
                f"{len(self.channels)} channels and {len(self.units)} units"
            )
        if len(set(self.channels)) != len(self.channels):
            raise ValueError(f"channel names must be unique, got {self.channels}")
        if self.tach is not None:
            tach = np.asarray(self.tach, dtype=np.float64)
            if tach.shape != (data.shape[1],):
                raise ValueError(
                    f"tach must have shape ({data.shape[1]},), got {tach.shape}"
                )
            object.__setattr__(self, "tach", tach)
            if self.tach_kind not in ("pulse", "rpm"):
                raise ValueError(
                    f"tach_kind must be 'pulse' or 'rpm', got {self.tach_kind!r}"
                )
        elif self.tach_kind is not None or self.tach_name is not None:
            raise ValueError("tach_kind and tach_name need a tach signal")

    @property
    def n_samples(self) -> int:
        """Number of samples per channel [-]."""
        return int(self.data.shape[1])

    @property
    def duration(self) -> float:
        """Length of the record, ``n_samples / fs`` [s]."""
        return self.n_samples / self.fs

    @property
    def time(self) -> NDArray[np.float64]:
        """Sample times from the first sample, ``arange(n_samples) / fs`` [s]."""
        t: NDArray[np.float64] = np.arange(self.n_samples) / self.fs
        return t

    def channel(self, name: str) -> NDArray[np.float64]:
        """Return the samples of channel ``name``, shape (n_samples,), in its unit.

        Raises
        ------
        KeyError
            If there is no such channel; the message lists the channels.
        """
        try:
            row = self.channels.index(name)
        except ValueError:
            raise KeyError(
                f"no channel {name!r}; channels are {', '.join(self.channels)}"
            ) from None
        out: NDArray[np.float64] = self.data[row]
        return out


# --------------------------------------------------------------------------
# the file's layout, found from its first lines


@dataclass(frozen=True, slots=True)
class _Column:
    index: int  # position in the file's rows (0-based)
    header: str  # header cell as written ("" when absent)
    name: str  # name without the unit
    unit: str | None  # unit from the header or a unit row, normalised


@dataclass(frozen=True, slots=True)
class _Layout:
    path: Path
    gzipped: bool
    delimiter: str
    decimal: str
    n_cells: int  # cells per data row, trailing empty ones included
    data_line: int  # 1-based file line of the first data row
    data_offset: int  # byte offset of that line in the (decompressed) file
    columns: tuple[_Column, ...]  # the used columns (not empty trailing ones)
    metadata: dict[str, str]
    first_row: tuple[str, ...]  # cells of the first data row, for sniffing types


def _fail(path: Path, where: str, message: str) -> NoReturn:
    prefix = f"{path.name}: {where}: " if where else f"{path.name}: "
    raise RecordingError(prefix + message)


def _where(line: int, column: _Column | None = None) -> str:
    if column is None:
        return f"line {line}"
    return f"line {line}, column {column.index} {column.header or column.name!r}"


def _is_gzip(path: Path) -> bool:
    with open(path, "rb") as fh:
        return fh.read(2) == b"\x1f\x8b"


def _read_head(path: Path, gzipped: bool) -> tuple[bytes, bool]:
    """Read the first ``_HEAD_BYTES`` (decompressed); also say if that was all."""
    opener = gzip.open if gzipped else open
    try:
        with opener(path, "rb") as fh:
            head = fh.read(_HEAD_BYTES)
            eof = len(head) < _HEAD_BYTES or not fh.read(1)
    except (gzip.BadGzipFile, EOFError, zlib.error) as exc:
        _fail(path, "", f"not a readable gzip file ({exc})")
    return head, eof


def _head_lines(head: bytes, eof: bool) -> list[tuple[int, str]]:
    """Split the head into (byte offset, text) per line, dropping a cut last line."""
    lines: list[tuple[int, str]] = []
    offset = 0
    pieces = head.split(b"\n")
    if not eof:
        pieces = pieces[:-1]  # the chunk may end inside a line
    elif pieces and pieces[-1] == b"":
        pieces = pieces[:-1]
    for raw in pieces[:_HEAD_LINES]:
        text_raw = raw[3:] if offset == 0 and raw.startswith(b"\xef\xbb\xbf") else raw
        try:
            text = text_raw.decode("utf-8")
        except UnicodeDecodeError:
            text = text_raw.decode("latin-1")
        lines.append((offset, text.rstrip("\r")))
        offset += len(raw) + 1
    return lines


def _is_comment(text: str) -> bool:
    return text.lstrip().startswith(_COMMENT_PREFIXES)


def _split(text: str, delimiter: str) -> list[str]:
    return next(csv.reader([text], delimiter=delimiter))


def _cell_kind(cell: str, decimal: str) -> str:
    """Classify a data cell: 'num', 'null', 'ts' (ISO timestamp) or 'text'."""
    c = cell.strip()
    if c in _NULLS:
        return "null"
    if _NUMBER[decimal].fullmatch(c) or c.lower() in _SPECIALS:
        return "num"
    if _TIMESTAMP.fullmatch(c):
        return "ts"
    return "text"


def _is_data_row(cells: list[str], decimal: str) -> bool:
    kinds = [_cell_kind(c, decimal) for c in cells]
    return "text" not in kinds and ("num" in kinds or "ts" in kinds)


def _last_filled(cells: Sequence[str]) -> int:
    """Count the cells up to and including the last non-empty one."""
    n = len(cells)
    while n and not cells[n - 1].strip():
        n -= 1
    return n


def _normalise_unit(unit: str) -> str:
    u = unit.strip()
    return _UNIT_ALIASES.get(
        u.lower().replace(" ", ""), _UNIT_ALIASES.get(u.lower(), u)
    )


def _split_header_cell(cell: str) -> tuple[str, str | None]:
    cell = cell.strip().strip('"').strip()
    m = _HEADER_UNIT.fullmatch(cell)
    if m and (m["name"] or cell.startswith(("[", "("))):
        unit = m["u1"] if m["u1"] is not None else m["u2"]
        return m["name"].strip(), _normalise_unit(unit or "") or None
    return cell, None


def _is_unit_cell(cell: str) -> bool:
    c = cell.strip()
    if not c:
        return True
    if (c[0], c[-1]) in {("[", "]"), ("(", ")")}:
        return True
    return c.lower() in _UNIT_WORDS or c.lower().replace(" ", "") in _UNIT_WORDS


def _key_norm(key: str) -> tuple[str, str]:
    """Normalise a metadata key: ('sample_rate', 'hz') from 'Sample Rate (Hz)'."""
    name, unit = _split_header_cell(key)
    norm = re.sub(r"[^0-9a-z]+", "_", name.lower()).strip("_")
    return norm, (unit or "").lower()


def _find_data_start(
    rows: list[list[str] | None], decimal: str
) -> tuple[int, int, int] | None:
    """Find the first row that starts the data: (row, n_cells, n_data_rows).

    A data row needs its successors (up to ``_CONFIRM_ROWS``) to be data rows
    of the same width too, except that a row with some numbers in it is taken
    as malformed data (the parser names it later), not as the end of a preamble.
    """
    for i, cells in enumerate(rows):
        if cells is None or not _is_data_row(cells, decimal):
            continue
        n_cells = len(cells)
        later = [r for r in rows[i + 1 : i + 1 + _CONFIRM_ROWS] if r is not None]
        good = [len(r) == n_cells and _is_data_row(r, decimal) for r in later]
        if False in good:
            first_bad = later[good.index(False)]
            if good.index(False) < 2 and not any(
                _cell_kind(c, decimal) == "num" for c in first_bad
            ):
                continue  # numbers followed by text: still in the preamble
        return i, n_cells, 1 + sum(good)
    return None


def _best_dialect(
    lines: list[tuple[int, str]], skip: list[bool], forced: str | None
) -> tuple[tuple[int, int, int, int], str, str, int, int] | None:
    """Best (score, delimiter, decimal, data start, n_cells) over the candidates."""
    best: tuple[tuple[int, int, int, int], str, str, int, int] | None = None
    delimiters = (forced,) if forced else _DELIMITERS
    for pref, delimiter in enumerate(delimiters):
        rows: list[list[str] | None] = [
            None if s else _split(text, delimiter)
            for s, (_, text) in zip(skip, lines, strict=True)
        ]
        for decimal in (".", ","):
            if decimal == delimiter:
                continue
            found = _find_data_start(rows, decimal)
            if found is None:
                continue
            start, n_cells, agree = found
            before = [r for r in rows[:start] if r is not None]
            header_fits = int(bool(before) and len(before[-1]) == n_cells)
            # a header as wide as the data, then more columns, then more data rows
            score = (header_fits, n_cells, agree, -2 * pref - (decimal == ","))
            if best is None or score > best[0]:
                best = (score, delimiter, decimal, start, n_cells)
    return best


def _sniff(path: Path) -> _Layout:
    """Find delimiter, decimal separator, metadata, header, units and data start."""
    gzipped = _is_gzip(path)
    head, eof = _read_head(path, gzipped)
    lines = _head_lines(head, eof)
    if not any(text.strip() for _, text in lines):
        _fail(path, "", "the file is empty (no header, no data rows)")

    forced: str | None = None
    first = next(i for i, (_, text) in enumerate(lines) if text.strip())
    m = re.fullmatch(r"\s*\"?sep=(.)\"?\s*", lines[first][1])
    if m:  # Excel's delimiter hint
        forced = m[1]
    skip = [
        not text.strip() or _is_comment(text) or (forced is not None and i == first)
        for i, (_, text) in enumerate(lines)
    ]

    # try short windows first: most files show their data within a few lines
    best: tuple[tuple[int, int, int, int], str, str, int, int] | None = None
    for limit in (64, 512, _HEAD_LINES):
        best = _best_dialect(lines[:limit], skip[:limit], forced)
        if limit >= len(lines) or (best and best[3] + _CONFIRM_ROWS < limit):
            break
    if best is None:
        if not eof and len(lines) >= _HEAD_LINES:
            _fail(path, "", f"no numeric data rows in the first {_HEAD_LINES} lines")
        _fail(
            path, "", "no numeric data rows found (a header alone is not a recording)"
        )
    _, delimiter, decimal, start, n_cells = best

    # classify the lines before the data: comments, metadata, header, unit rows
    pre = [
        i
        for i in range(start)
        if lines[i][1].strip()
        and not _is_comment(lines[i][1])
        and not (forced and i == first)
    ]
    samples = [
        _split(lines[i][1], delimiter)
        for i in range(start, min(len(lines), start + _CONFIRM_ROWS))
        if lines[i][1].strip()
    ]
    width = max(_last_filled(r) for r in samples)

    def fits(cells: list[str]) -> bool:
        filled = cells[: _last_filled(cells)]
        if filled and filled[-1].strip().lower() == "comment" and len(filled) > width:
            filled = filled[:-1]  # LabVIEW's trailing 'Comment' column
        return len(cells) == n_cells or len(filled) == width

    def header_like(text: str) -> bool:
        if _KEY_VALUE.fullmatch(text.strip()) and ": " in text:
            return False
        cells = _split(text, delimiter)
        kinds = [_cell_kind(c, decimal) for c in cells]
        return fits(cells) and "num" not in kinds and "text" in kinds

    def unit_row(text: str) -> bool:
        cells = _split(text, delimiter)
        return fits(cells) and all(_is_unit_cell(c) for c in cells)

    # the header is the nearest header-like line above the data; between the two
    # only unit rows, extra text rows, or (malformed) data rows may stand
    header_at: int | None = None
    for j in range(len(pre) - 1, -1, -1):
        if header_like(lines[pre[j]][1]) and not unit_row(lines[pre[j]][1]):
            header_at = j
            break
    if header_at is None:  # a header made of unit-like words only ("s,g")
        j = len(pre)
        while (
            j > 0
            and unit_row(lines[pre[j - 1]][1])
            and header_like(lines[pre[j - 1]][1])
        ):
            j -= 1
        header_at = j if j < len(pre) else None
    confirmed = start
    unit_rows: list[int] = []
    if header_at is not None:
        for i in pre[header_at + 1 :]:
            cells = _split(lines[i][1], delimiter)
            if any(_cell_kind(c, decimal) == "num" for c in cells):
                start = i  # a malformed first data row: let the parser name it
                break
            if not fits(cells):
                _fail(
                    path,
                    f"line {i + 1}",
                    f"unexpected row between the header (line {pre[header_at] + 1}) "
                    f"and the data (line {start + 1})",
                )
            if unit_row(lines[i][1]):
                unit_rows.append(i)
    header_line = None if header_at is None else pre[header_at]
    meta_lines = [i for i in range(start) if header_line is None or i < header_line]

    metadata = _parse_metadata([lines[i][1] for i in meta_lines], delimiter)
    header_cells = (
        [] if header_line is None else _split(lines[header_line][1], delimiter)
    )
    units_from_rows: list[str | None] = [None] * n_cells
    for i in unit_rows:
        for j, cell in enumerate(_split(lines[i][1], delimiter)[:n_cells]):
            c = cell.strip().strip("[]()").strip()
            if c and units_from_rows[j] is None:
                units_from_rows[j] = _normalise_unit(c)

    extra = [c for c in header_cells[n_cells:] if c.strip()]
    if extra and not (len(extra) == 1 and extra[0].strip().lower() == "comment"):
        _fail(
            path,
            f"line {header_line + 1 if header_line is not None else 1}",
            f"the header has {len(header_cells)} names but data rows have "
            f"{n_cells} cells (line {start + 1})",
        )
    columns: list[_Column] = []
    for j in range(n_cells):
        header = header_cells[j].strip() if j < len(header_cells) else ""
        name, unit = _split_header_cell(header)
        if j >= width and header.lower() in ("", "comment"):
            continue  # an empty trailing column (trailing delimiter, LabVIEW comment)
        columns.append(_Column(j, header, name or f"ch{j}", unit or units_from_rows[j]))
    return _Layout(
        path=path,
        gzipped=gzipped,
        delimiter=delimiter,
        decimal=decimal,
        n_cells=n_cells,
        data_line=start + 1,
        data_offset=lines[start][0],
        columns=tuple(columns),
        metadata=metadata,
        first_row=tuple(_split(lines[confirmed][1], delimiter)),
    )


def _parse_metadata(texts: list[str], delimiter: str) -> dict[str, str]:
    """``key: value``, ``key = value`` and ``key<delimiter>value...`` lines."""
    meta: dict[str, str] = {}
    for text in texts:
        t = text.strip()
        for prefix in _COMMENT_PREFIXES:
            if t.startswith(prefix):
                t = t[len(prefix) :].strip()
                break
        if not t:
            continue
        m = _KEY_VALUE.fullmatch(t)
        if m and m["key"].strip() and delimiter not in m["key"]:
            meta[m["key"].strip()] = m["value"].strip()
            continue
        sep = delimiter if delimiter in t else ("\t" if "\t" in t else None)
        if sep is None:
            continue  # free text
        cells = [c.strip() for c in _split(t, sep)]
        values = [c for c in cells[1:] if c]
        if cells[0] and values:
            meta[cells[0]] = sep.join(values)
    return meta


def _leading_number(layout: _Layout, key: str, value: str) -> tuple[float, str]:
    """First number of a metadata value and the unit after it: '25.6 kHz'."""
    fields = r"[\t;|]" if layout.decimal == "," else r"[\t;|,]"
    first = re.split(fields, value.strip())[0].strip()
    m = _VALUE_UNIT[layout.decimal].fullmatch(first)
    if m is None:
        _fail(layout.path, "", f"metadata {key!r}: cannot read a number from {value!r}")
    return float(m["num"].replace(",", ".")), m["unit"].strip().lower()


def _metadata_fs(layout: _Layout) -> tuple[float, str] | None:
    """Return the sampling rate [Hz] the metadata states, and its key."""
    path = layout.path
    found: list[tuple[float, str]] = []
    for key, value in layout.metadata.items():
        norm, key_unit = _key_norm(key)
        if norm in _FS_KEYS:
            num, unit = _leading_number(layout, key, value)
            unit = unit or key_unit
            if unit not in _RATE_UNITS:
                _fail(path, "", f"metadata {key!r}: unknown rate unit {unit!r}")
            rate = num * _RATE_UNITS[unit]
        elif norm in _INTERVAL_KEYS:
            num, unit = _leading_number(layout, key, value)
            unit = _normalise_unit(unit or key_unit or "s")
            if unit not in _TIME_SCALE or num <= 0:
                _fail(
                    path, "", f"metadata {key!r}: cannot use {value!r} as an interval"
                )
            rate = 1.0 / (num * _TIME_SCALE[unit])
        else:
            continue
        if not (math.isfinite(rate) and rate > 0):
            _fail(
                path, "", f"metadata {key!r}: sampling rate must be > 0, got {value!r}"
            )
        found.append((rate, key))
    if not found:
        return None
    rate, key = found[0]
    for other, other_key in found[1:]:
        if abs(other / rate - 1.0) > _FS_TOLERANCE:
            _fail(
                path,
                "",
                f"metadata disagrees on the sampling rate: {key!r} gives {rate:g} Hz, "
                f"{other_key!r} gives {other:g} Hz",
            )
    return rate, key


def _metadata_sensitivity(layout: _Layout) -> float | None:
    """Sensor sensitivity [mV/g] from a ``sensitivity`` metadata key."""
    for key, value in layout.metadata.items():
        norm, key_unit = _key_norm(key)
        if not norm.startswith("sensitivity"):
            continue
        num, unit = _leading_number(layout, key, value)
        unit = (unit or key_unit or norm.removeprefix("sensitivity").strip("_")).lower()
        unit = unit.replace("_", "/").replace(" ", "")
        scale = {"": 1.0, "mv/g": 1.0, "v/g": 1e3, "mv/(m/s^2)": STANDARD_GRAVITY}
        scale |= {"mv/m/s^2": STANDARD_GRAVITY, "mv/(m/s2)": STANDARD_GRAVITY}
        if unit not in scale or num <= 0:
            _fail(layout.path, "", f"metadata {key!r}: cannot use {value!r} as mV/g")
        return num * scale[unit]
    return None


def _metadata_units(metadata: Mapping[str, str], n: int) -> list[str | None] | None:
    """Units stated in the metadata: one for all channels, or one per channel."""
    for key, value in metadata.items():
        if _key_norm(key)[0] in _UNITS_KEYS:
            parts = [p.strip() for p in re.split(r"[\t;,]", value) if p.strip()]
            if len(parts) == 1:
                return [_normalise_unit(parts[0])] * n
            if len(parts) == n:
                return [_normalise_unit(p) for p in parts]
    return None


# --------------------------------------------------------------------------
# choosing columns


def _norm_name(name: str) -> str:
    return re.sub(r"[^0-9a-z]+", "_", name.lower()).strip("_")


def _time_column(layout: _Layout) -> tuple[_Column | None, str]:
    """Find the time column and its kind: 'num', 'ts' (ISO) or 'tsz' (zoned ISO)."""
    by_name = [c for c in layout.columns if _norm_name(c.name) in _TIME_NAMES]
    iso = [
        c
        for c in layout.columns
        if c.index < len(layout.first_row)
        and _cell_kind(layout.first_row[c.index], layout.decimal) == "ts"
    ]
    if len(iso) > 1 or (iso and by_name and iso[0] != by_name[0]):
        names = ", ".join(repr(c.header) for c in [*by_name[:1], *iso])
        _fail(
            layout.path,
            _where(layout.data_line),
            f"several time columns ({names}); only one is supported",
        )
    if iso:
        m = _TIMESTAMP.fullmatch(layout.first_row[iso[0].index].strip())
        return iso[0], "tsz" if m and m["zone"] else "ts"
    return (by_name[0], "num") if by_name else (None, "")


def _pick(layout: _Layout, key: str | int, what: str) -> _Column:
    """Find a column by header, bare name (exact, then any case) or file index."""
    cols = layout.columns
    listing = ", ".join(c.header or c.name for c in cols)
    if isinstance(key, bool) or not isinstance(key, str | int | np.integer):
        raise TypeError(f"{what} must be a column name or index, got {key!r}")
    if not isinstance(key, str):
        index = int(key) + (layout.n_cells if int(key) < 0 else 0)
        hit = next((c for c in cols if c.index == index), None)
        if hit is None:
            _fail(
                layout.path,
                "",
                f"{what} index {key} is out of range: the file has columns "
                f"0...{cols[-1].index} ({listing})",
            )
        return hit
    lower = key.lower()
    for hits in (
        [c for c in cols if c.header == key],
        [c for c in cols if c.name == key],
        [c for c in cols if lower in (c.name.lower(), c.header.lower())],
    ):
        if len(hits) > 1:
            _fail(
                layout.path,
                "",
                f"{what} {key!r} is ambiguous: columns "
                f"{', '.join(str(c.index) for c in hits)} match; pass an index",
            )
        if hits:
            return hits[0]
    _fail(layout.path, "", f"no column {key!r} for {what}; columns are {listing}")


def _tach_kind(column: _Column) -> Literal["pulse", "rpm"]:
    tokens = set(_norm_name(column.name).split("_"))
    if tokens & _RPM_TOKENS or column.unit in ("rpm", "Hz", "rad/s"):
        return "rpm"
    return "pulse"


def _is_tach_name(column: _Column) -> bool:
    norm = _norm_name(column.name)
    return bool(set(norm.split("_")) & _TACH_TOKENS) or "keyphasor" in norm


def _unique_names(columns: Sequence[_Column]) -> tuple[str, ...]:
    names = [c.name for c in columns]
    if len(set(names)) != len(names):
        names = [c.header or c.name for c in columns]
    seen: dict[str, int] = {}
    out = []
    for n in names:
        seen[n] = seen.get(n, 0) + 1
        out.append(n if seen[n] == 1 else f"{n}.{seen[n] - 1}")
    return tuple(out)


# --------------------------------------------------------------------------
# parsing the body


def _open_body(layout: _Layout) -> pa.NativeFile:
    if layout.gzipped:
        stream = pa.input_stream(str(layout.path), compression="gzip")
        stream.read(layout.data_offset)
        return stream
    mapped = pa.memory_map(str(layout.path))
    mapped.seek(layout.data_offset)
    return mapped


def _open_text(layout: _Layout) -> IO[str]:
    if layout.gzipped:
        return gzip.open(
            layout.path, "rt", encoding="utf-8", errors="replace", newline=""
        )
    return open(layout.path, encoding="utf-8", errors="replace", newline="")


def _parse_body(
    layout: _Layout, include: Sequence[_Column], time: _Column | None, time_kind: str
) -> pa.Table:
    """Parse the ``include`` columns of the data rows with pyarrow (c<index> names)."""
    types: dict[str, pa.DataType] = {}
    for c in include:
        if c is time and time_kind in ("ts", "tsz"):
            types[f"c{c.index}"] = pa.timestamp(
                "ns", "UTC" if time_kind == "tsz" else None
            )
        else:
            types[f"c{c.index}"] = pa.float64()
    try:
        with _open_body(layout) as source:
            return pa_csv.read_csv(
                source,
                read_options=pa_csv.ReadOptions(
                    column_names=[f"c{j}" for j in range(layout.n_cells)]
                ),
                parse_options=pa_csv.ParseOptions(delimiter=layout.delimiter),
                convert_options=pa_csv.ConvertOptions(
                    column_types=types,
                    include_columns=list(types),
                    decimal_point=layout.decimal,
                ),
            )
    except (pa.ArrowInvalid, OSError, EOFError, zlib.error) as exc:
        _diagnose(layout, include, time, time_kind, exc)


def _diagnose(
    layout: _Layout,
    include: Sequence[_Column],
    time: _Column | None,
    time_kind: str,
    exc: Exception,
) -> NoReturn:
    """Find the first bad line after pyarrow refused the body; raise about it."""
    message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    if not isinstance(exc, pa.ArrowInvalid):
        _fail(layout.path, "", f"cannot read the data rows ({message})")
    m = re.search(r"column #(\d+)", message)
    check = [c for c in include if m is None or c.index == int(m[1])]
    number = _NUMBER[layout.decimal]
    with _open_text(layout) as fh:
        for _ in range(layout.data_line - 1):
            fh.readline()
        reader = csv.reader(fh, delimiter=layout.delimiter)
        for cells in reader:
            if not cells:
                continue
            line = layout.data_line - 1 + reader.line_num
            if len(cells) != layout.n_cells:
                _fail(
                    layout.path,
                    _where(line),
                    f"expected {layout.n_cells} cells as in line {layout.data_line}, "
                    f"found {len(cells)}",
                )
            for c in check:
                cell = cells[c.index].strip()
                if cell in _NULLS:
                    continue
                if c is time and time_kind in ("ts", "tsz"):
                    ts = _TIMESTAMP.fullmatch(cell)
                    if ts is None:
                        _fail(
                            layout.path,
                            _where(line, c),
                            f"not an ISO timestamp: {cell!r}",
                        )
                    if bool(ts["zone"]) != (time_kind == "tsz"):
                        _fail(
                            layout.path,
                            _where(line, c),
                            f"timestamp {cell!r} "
                            + ("lacks" if time_kind == "tsz" else "has")
                            + f" a zone offset, unlike line {layout.data_line}",
                        )
                elif not (number.fullmatch(cell) or cell.lower() in _SPECIALS):
                    _fail(layout.path, _where(line, c), f"non-numeric value {cell!r}")
    _fail(
        layout.path,
        "",
        f"cannot parse the data rows from line {layout.data_line} on ({message})",
    )


class _Lines:
    """Map data rows (0-based, as parsed) to 1-based file lines, on demand."""

    def __init__(self, layout: _Layout) -> None:
        self._layout = layout
        self._rows: NDArray[np.intp] | None = None

    def __call__(self, row: int) -> int:
        if self._rows is None:
            with _open_body(self._layout) as source:
                body = np.frombuffer(source.read(), dtype=np.uint8)
            newline = np.flatnonzero(body == 10)
            starts = np.concatenate(([0], newline + 1))
            ends = np.concatenate((newline, [body.size]))
            length = ends - starts
            cr_only = (length == 1) & (body[np.minimum(starts, body.size - 1)] == 13)
            self._rows = np.flatnonzero((length > 0) & ~cr_only)
        return self._layout.data_line + int(self._rows[row])


def _column_array(table: pa.Table, column: _Column) -> NDArray[np.float64]:
    out: NDArray[np.float64] = np.empty(table.num_rows, dtype=np.float64)
    _fill(out, table.column(f"c{column.index}"))
    return out


def _fill(out: NDArray[np.float64], chunked: pa.ChunkedArray) -> None:
    pos = 0
    for chunk in chunked.chunks:
        n = len(chunk)
        out[pos : pos + n] = chunk.to_numpy(zero_copy_only=False)
        pos += n


# --------------------------------------------------------------------------
# checks on the parsed arrays


def _check_finite(
    layout: _Layout,
    data: NDArray[np.float64],
    columns: Sequence[_Column],
    lines: _Lines,
) -> None:
    with np.errstate(over="ignore", invalid="ignore"):
        if np.isfinite(data.sum(axis=1)).all():
            return  # one pass without a mask; an overflowing sum falls through
    finite = np.isfinite(data)
    if finite.all():
        return
    bad_rows = [(int(np.argmin(f)), k) for k, f in enumerate(finite) if not f.all()]
    row, k = min(bad_rows)
    n_bad = int(data.shape[1] - np.count_nonzero(finite[k]))
    what = "empty or NaN cell" if np.isnan(data[k, row]) else "infinite value"
    _fail(
        layout.path,
        _where(lines(row), columns[k]),
        f"{what} ({n_bad} in this column); the recording has gaps - fill or cut it",
    )


def _time_seconds(
    layout: _Layout, table: pa.Table, time: _Column, time_kind: str, lines: _Lines
) -> NDArray[np.float64]:
    """Time stamps [s]; ISO ones from the first, numeric ones as written."""
    chunked = table.column(f"c{time.index}")
    if chunked.null_count:
        row = int(np.argmax(chunked.is_null().to_numpy(zero_copy_only=False)))
        _fail(layout.path, _where(lines(row), time), "missing time stamp")
    if time_kind in ("ts", "tsz"):
        ns = np.concatenate(
            [c.cast(pa.int64()).to_numpy(zero_copy_only=False) for c in chunked.chunks]
        )
        t: NDArray[np.float64] = np.asarray((ns - ns[0]) * 1e-9, dtype=np.float64)
        return t
    raw = _column_array(table, time)
    _check_finite(layout, raw[np.newaxis], [time], lines)
    unit = time.unit or _TIME_NAMES.get(_norm_name(time.name))
    if unit is None:
        if abs(raw[0]) >= _EPOCH_MS_MIN:
            _fail(
                layout.path,
                _where(layout.data_line, time),
                f"time {raw[0]:.17g} without a unit looks like epoch milliseconds; "
                f"state the unit in the header, e.g. '{time.name} [ms]'",
            )
        step = (raw[-1] - raw[0]) / max(raw.size - 1, 1)
        if step > _UNITLESS_STEP_MAX_S or 0 < step < _UNITLESS_STEP_MIN_S:
            _fail(
                layout.path,
                f"column {time.index} {time.header!r}",
                f"time without a unit steps {step:.6g} per sample, implausible "
                f"for seconds (fs {1 / step:.6g} Hz); state the unit in the "
                f"header, e.g. '{time.name} [ms]', or give the sampling rate "
                "(fs= / --fs)",
            )
        unit = "s"
    if unit not in _TIME_SCALE:
        _fail(
            layout.path,
            f"column {time.index} {time.header!r}",
            f"unknown time unit {unit!r}; use s, ms, us or ns",
        )
    if unit != "s":
        raw *= _TIME_SCALE[unit]
    return raw


def _check_sampling(
    layout: _Layout, t: NDArray[np.float64], time: _Column, lines: _Lines
) -> tuple[float, float]:
    """Check uniform, increasing time stamps; return (fs [Hz], jitter [-])."""
    d = np.diff(t)
    if d.min() <= 0:
        bad = np.flatnonzero(d <= 0)
        i = int(bad[0])
        how = "repeats" if d[i] == 0 else "goes back from"
        _fail(
            layout.path,
            _where(lines(i + 1), time),
            f"time stamp {how} the previous one (line {lines(i)}); "
            f"time must increase ({bad.size} of {d.size} intervals are not > 0)",
        )
    span = float(t[-1] - t[0])
    dt = span / d.size
    if max(d.max() - dt, dt - d.min()) > _NONUNIFORM * dt:
        worst = int(np.argmax(np.abs(d - dt)))
        _fail(
            layout.path,
            _where(lines(worst + 1), time),
            f"sampling is not uniform: interval {d[worst]:.6g} s against a mean of "
            f"{dt:.6g} s (missing samples or a gap?)",
        )
    d -= dt
    jitter = math.sqrt(float(np.dot(d, d)) / d.size) / dt
    return d.size / span, jitter


def _check_clipping(
    layout: _Layout,
    data: NDArray[np.float64],
    columns: Sequence[_Column],
    lines: _Lines,
) -> None:
    highs, lows = data.max(axis=1), data.min(axis=1)
    for k, column in enumerate(columns):
        if highs[k] == lows[k]:
            continue  # a constant channel is not clipped
        for level, side in ((highs[k], "maximum"), (lows[k], "minimum")):
            at = np.flatnonzero(data[k] == level)
            if at.size < _CLIP_MIN_RUN:
                continue
            breaks = np.flatnonzero(np.diff(at) != 1)
            starts = np.concatenate(([0], breaks + 1))
            lengths = np.diff(np.concatenate((starts, [at.size])))
            runs = np.flatnonzero(lengths >= _CLIP_MIN_RUN)
            if runs.size:
                first = int(at[starts[runs[0]]])
                warnings.warn(
                    f"{layout.path.name}: {_where(lines(first), column)}: "
                    f"{int(lengths[runs].sum())} samples flat at the {side} "
                    f"{level:.6g} in {runs.size} run(s) of >= {_CLIP_MIN_RUN}; "
                    "the signal looks clipped",
                    RecordingWarning,
                    stacklevel=3,
                )


# --------------------------------------------------------------------------
# units


def _in_si(unit: str, sensitivity: float | None) -> float | None:
    """Value of one ``unit`` in m/s^2; None if it is not an acceleration unit."""
    if unit == "m/s^2":
        return 1.0
    if unit == "g":
        return STANDARD_GRAVITY
    if unit in ("mV", "V") and sensitivity is not None:
        return (1e3 if unit == "V" else 1.0) * STANDARD_GRAVITY / sensitivity
    return None


def _target_units(
    units: str | Sequence[str] | Mapping[str, str] | None, names: Sequence[str]
) -> list[str | None]:
    if units is None:
        return [None] * len(names)
    if isinstance(units, str):
        return [units] * len(names)
    if isinstance(units, Mapping):
        unknown = set(units) - set(names)
        if unknown:
            raise ValueError(
                f"units given for unknown channels {sorted(unknown)}; "
                f"channels are {', '.join(names)}"
            )
        return [units.get(n) for n in names]
    listed: list[str | None] = list(units)
    if len(listed) != len(names):
        raise ValueError(
            f"units has {len(listed)} entries for {len(names)} channels "
            f"({', '.join(names)})"
        )
    return listed


def _convert_units(
    layout: _Layout,
    data: NDArray[np.float64],
    names: Sequence[str],
    stated: Sequence[str | None],
    targets: Sequence[str | None],
) -> tuple[str, ...]:
    sensitivity = _metadata_sensitivity(layout)
    out: list[str] = []
    for k, (name, src, dst) in enumerate(zip(names, stated, targets, strict=True)):
        if dst is None or src is None:
            out.append(_normalise_unit(dst) if dst is not None else (src or ""))
            continue  # nothing to convert: keep, or label an unstated unit
        dst = _normalise_unit(dst)
        if dst == src:
            out.append(dst)
            continue
        if (src in ("mV", "V") or dst in ("mV", "V")) and sensitivity is None:
            _fail(
                layout.path,
                "",
                f"channel {name!r}: converting {src} to {dst} needs the sensor "
                "sensitivity; add a metadata line like '# sensitivity: 100 mV/g'",
            )
        a, b = _in_si(src, sensitivity), _in_si(dst, sensitivity)
        if a is None or b is None:
            _fail(layout.path, "", f"channel {name!r}: cannot convert {src} to {dst}")
        if b == 1.0:
            data[k] *= a
        elif a == 1.0:
            data[k] /= b  # m/s^2 -> g divides by g_n exactly
        else:
            data[k] *= a / b
        out.append(dst)
    return tuple(out)


def _select_columns(
    layout: _Layout,
    time: _Column | None,
    channels: str | int | Sequence[str | int] | None,
    tach: str | int | None,
) -> tuple[list[_Column], _Column | None]:
    """Resolve ``channels`` and ``tach`` to columns (tach autodetected by name)."""
    wanted: list[_Column] | None = None
    if channels is not None:
        keys = [channels] if isinstance(channels, str | int) else list(channels)
        if not keys:
            raise ValueError("channels is empty; pass None for all channels")
        wanted = [_pick(layout, key, "channel") for key in keys]
        if len(set(wanted)) != len(wanted):
            raise ValueError(f"channels lists a column twice: {channels!r}")
    tach_col: _Column | None = None
    if tach is not None:
        tach_col = _pick(layout, tach, "tach")
    else:
        tach_col = next(
            (
                c
                for c in layout.columns
                if c is not time
                and _is_tach_name(c)
                and (wanted is None or c not in wanted)
            ),
            None,
        )
    if wanted is None:
        wanted = [c for c in layout.columns if c is not time and c is not tach_col]
    for c, role in [*((c, "a channel") for c in wanted), (tach_col, "the tach")]:
        if c is not None and c is time:
            _fail(
                layout.path,
                "",
                f"column {c.index} {c.header!r} is the time column, not {role}",
            )
    if tach_col is not None and tach_col in wanted:
        _fail(
            layout.path,
            "",
            f"column {tach_col.index} {tach_col.header!r} is the tach, not a "
            "channel as well",
        )
    if not wanted:
        _fail(layout.path, "", "no data channels besides the time/tach columns")
    return wanted, tach_col


def _resolve_fs(
    layout: _Layout,
    fs: float | None,
    meta_fs: tuple[float, str] | None,
    fs_time: float | None,
    time: _Column | None,
) -> tuple[float, str]:
    """Choose fs [Hz]: caller, else metadata, else time column; check agreement."""
    where_time = f"time column {time.header or time.name!r}" if time else ""
    if fs is not None:
        if fs_time is not None and abs(fs_time / fs - 1.0) > _FS_TOLERANCE:
            _fail(
                layout.path,
                "",
                f"fs={fs:g} Hz disagrees with the {where_time} ({fs_time:.6g} Hz) "
                "by more than 1 %",
            )
        if meta_fs is not None and abs(meta_fs[0] / fs - 1.0) > _FS_TOLERANCE:
            _fail(
                layout.path,
                "",
                f"fs={fs:g} Hz disagrees with metadata {meta_fs[1]!r} = "
                f"{meta_fs[0]:g} Hz by more than 1 %",
            )
        return float(fs), "caller"
    if meta_fs is not None:
        if fs_time is not None and abs(fs_time / meta_fs[0] - 1.0) > _FS_TOLERANCE:
            _fail(
                layout.path,
                "",
                f"metadata {meta_fs[1]!r} says {meta_fs[0]:g} Hz but the {where_time} "
                f"gives {fs_time:.6g} Hz",
            )
        return meta_fs[0], f"metadata {meta_fs[1]!r}"
    if fs_time is not None:
        return fs_time, where_time
    _fail(
        layout.path,
        "",
        "no time column and no sampling rate in the metadata; give the "
        "sampling rate in Hz (fs= in Python, --fs on the command line) - it "
        "is never guessed",
    )


def _stated_units(
    layout: _Layout, wanted: Sequence[_Column], time: _Column | None
) -> list[str | None]:
    """Each channel's unit: from its header or unit row, else from the metadata."""
    data_cols = [c for c in layout.columns if c is not time]
    meta_units = _metadata_units(layout.metadata, len(data_cols))
    return [
        c.unit
        if c.unit is not None or meta_units is None
        else meta_units[data_cols.index(c)]
        for c in wanted
    ]


# --------------------------------------------------------------------------
# the public reader


def read_recording(
    path: str | Path,
    *,
    fs: float | None = None,
    channels: str | int | Sequence[str | int] | None = None,
    tach: str | int | None = None,
    units: str | Sequence[str] | Mapping[str, str] | None = None,
) -> Recording:
    r"""Read a recorded (or simulated) vibration CSV into a :class:`Recording`.

    Parameters
    ----------
    path : str or Path
        CSV file, gzip-compressed or not (detected from its content).
    fs : float, optional
        Sampling rate [Hz]. Needed when the file has neither a time column nor
        a sampling rate in its metadata (``sample_rate_hz``, ``sample rate``,
        ``fs``, ``Delta_X`` = 1/fs, ...); it is never guessed. When the file
        also has a time column, the two must agree within 1 %.
    channels : str, int or sequence of them, optional
        Data channels to return, by header name (with or without its unit) or
        by 0-based column index in the file. Default: every column except the
        time and tach columns.
    tach : str or int, optional
        Tachometer or speed column, by name or index. Default: a column named
        like ``tach``, ``tacho``, ``keyphasor``, ``rpm`` or ``speed``, if any
        and not asked for in ``channels``. ``tach_kind`` is ``"rpm"`` for
        rpm/speed columns (converted to rev/min from Hz or rad/s) and
        ``"pulse"`` otherwise.
    units : str, sequence of str or mapping of channel name to str, optional
        Units to return the channels in (one for all, one per channel, or
        some by name). A channel whose file states its unit is converted
        (g <-> m/s^2 with g_n = 9.80665 m/s^2; mV or V to g or m/s^2 with the
        metadata ``sensitivity`` in mV/g); a channel without a stated unit
        is labelled with it unchanged.

    Returns
    -------
    Recording
        ``data`` of shape (n_channels, n_samples) [in ``units``]; ``fs`` [Hz]
        with ``fs_source``; ``time_jitter`` when there was a time column.

    Raises
    ------
    RecordingError
        Malformed or ambiguous input, in one line naming the file line
        (1-based) and the column: no data, a single row, non-numeric cells,
        gaps (empty/NaN cells), ragged rows, duplicate, decreasing or
        non-uniform time stamps, no sampling rate, disagreeing sampling rates.
    ValueError
        Bad arguments (``fs`` not > 0, ``units`` of the wrong length).

    Warns
    -----
    RecordingWarning
        Flat runs at a channel's maximum or minimum (clipping), time-stamp
        jitter above 1 % of the interval, ``fs`` overriding a different
        sampling rate in the metadata.

    Notes
    -----
    Numbers are parsed by ``pyarrow.csv`` with correct rounding, so the
    ``%.17g`` floats of the gearspall format (docs/conventions.md) read back
    bit-identical. Line numbers in messages are 1-based lines of the file as
    written, blank lines and preamble included. The time axis of the result
    is ``arange(n_samples) / fs`` (:attr:`Recording.time`); a time column is
    only used to find or check ``fs``. Not supported: LabVIEW files with
    several segments (the second segment header is reported as a bad line),
    one time column per channel, per-channel sensitivities.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "rec.csv"
    ...     _ = path.write_text("# sample_rate_hz: 1000\nax [g]\n0.5\n-0.25\n")
    ...     rec = read_recording(path, units="m/s^2")
    >>> rec.fs, rec.channels, rec.units, rec.data.tolist()
    (1000.0, ('ax',), ('m/s^2',), [[4.903325, -2.4516625]])
    """
    path = Path(path)
    if fs is not None and not (
        isinstance(fs, int | float | np.floating | np.integer)
        and math.isfinite(fs)
        and fs > 0
    ):
        raise ValueError(f"fs must be a finite number > 0 Hz, got {fs!r}")
    layout = _sniff(path)
    lines = _Lines(layout)
    time, time_kind = _time_column(layout)
    wanted, tach_col = _select_columns(layout, time, channels, tach)
    names = _unique_names(wanted)
    targets = _target_units(units, names)  # bad arguments fail before the parse
    meta_fs = _metadata_fs(layout)

    include = [c for c in (time, *wanted, tach_col) if c is not None]
    table = _parse_body(layout, include, time, time_kind)
    if table.num_rows < 2:
        _fail(
            layout.path,
            _where(layout.data_line),
            "only one data row; a recording needs at least 2 samples",
        )

    fs_time: float | None = None
    jitter: float | None = None
    if time is not None:
        t = _time_seconds(layout, table, time, time_kind, lines)
        fs_time, jitter = _check_sampling(layout, t, time, lines)
        if jitter > _JITTER_WARN:
            warnings.warn(
                f"{layout.path.name}: time stamps jitter by {100 * jitter:.2g} % of "
                f"the sampling interval (std/mean); fs = {fs_time:.6g} Hz from their "
                "span",
                RecordingWarning,
                stacklevel=2,
            )
    rate, fs_source = _resolve_fs(layout, fs, meta_fs, fs_time, time)

    data = np.empty((len(wanted), table.num_rows), dtype=np.float64)
    for k, c in enumerate(wanted):
        _fill(data[k], table.column(f"c{c.index}"))
    _check_finite(layout, data, wanted, lines)
    stated = _stated_units(layout, wanted, time)
    out_units = _convert_units(layout, data, names, stated, targets)
    _check_clipping(layout, data, wanted, lines)

    tach_data: NDArray[np.float64] | None = None
    tach_kind: Literal["pulse", "rpm"] | None = None
    if tach_col is not None:
        tach_data = _column_array(table, tach_col)
        _check_finite(layout, tach_data[np.newaxis], [tach_col], lines)
        tach_kind = _tach_kind(tach_col)
        if tach_kind == "rpm" and tach_col.unit == "Hz":
            tach_data *= 60.0
        elif tach_kind == "rpm" and tach_col.unit == "rad/s":
            tach_data *= 60.0 / (2.0 * math.pi)

    return Recording(
        data=data,
        fs=rate,
        channels=names,
        units=out_units,
        tach=tach_data,
        tach_name=None if tach_col is None else tach_col.name,
        tach_kind=tach_kind,
        metadata=dict(layout.metadata),
        source=str(path),
        time_jitter=jitter,
        fs_source=fs_source,
    )
