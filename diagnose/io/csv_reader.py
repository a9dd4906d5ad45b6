"""The CSV reader: recorded accelerometer CSVs in, a ``Recording`` out.

:func:`read_recording` reads the recording format that ``gearspall simulate``
writes (``docs/conventions.md``) bit-exactly, and the habits of real
data-acquisition exports: comma, semicolon or tab delimiters, decimal commas,
``#``/``%``/``//`` preambles, ``key: value`` and ``key,value`` metadata lines,
LabVIEW-style headers, ``name (unit)`` / ``name [unit]`` headers, extra unit
rows, time columns in s, ms, ISO 8601 or epoch seconds, tach/rpm channels and
gzip.

The first lines of the file are sniffed in Python (:mod:`diagnose.io.csv_layout`);
the numeric body is parsed by ``pyarrow.csv`` (multithreaded, correctly rounded
float parsing), then checked with NumPy (:mod:`diagnose.io.checks`). Malformed
input raises :class:`~diagnose.io.RecordingError` with one line naming the file
line (1-based) and the column; suspicious but usable input (clipping, timing
jitter) gives a :class:`~diagnose.io.RecordingWarning`. The sampling rate is
never guessed.
"""

from __future__ import annotations

import io
import math
import re
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Literal, NoReturn

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv
from numpy.typing import NDArray

from diagnose.io.checks import (
    JITTER_WARN,
    check_clipping,
    check_finite,
    check_fs_argument,
    check_sampling,
    check_time_like,
    resolve_fs,
)
from diagnose.io.csv_columns import (
    select_columns,
    stated_units,
    tach_kind,
    time_column,
    time_unit,
    unique_names,
)
from diagnose.io.csv_layout import Column, Layout, sniff, where
from diagnose.io.csv_lines import LineIndex, check_line_ends, cut_last_line
from diagnose.io.files import Body, load_bytes
from diagnose.io.metadata import (
    metadata_counts,
    metadata_fs,
    metadata_sensitivity,
    stated_decimal,
)
from diagnose.io.recording import Recording, RecordingWarning, fail
from diagnose.io.text_cells import NULLS, NUMBER, SPECIALS, TIMESTAMP, split_cells
from diagnose.io.units import TIME_SCALE, convert_units, target_units

__all__ = ["read_csv_recording"]

_EPOCH_MS_MIN = 1e11  # unitless times above this look like epoch milliseconds [s]
# A unitless time column is read as seconds only if its mean step lies in
# [_UNITLESS_STEP_MIN_S, _UNITLESS_STEP_MAX_S] (fs 1 Hz .. 10 MHz).
_UNITLESS_STEP_MIN_S = 1e-7
_UNITLESS_STEP_MAX_S = 1.0


def read_csv_recording(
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
    ...     rec = read_csv_recording(path, units="m/s^2")
    >>> rec.fs, rec.channels, rec.units, rec.data.tolist()
    (1000.0, ('ax',), ('m/s^2',), [[4.903325, -2.4516625]])
    """
    path = Path(path)
    fs = check_fs_argument(fs)
    with load_bytes(path) as body:
        check_line_ends(path, body)
        layout = sniff(path, body)
        return _read(layout, body, fs, channels, tach, units)


def _read(
    layout: Layout,
    body: Body,
    fs: float | None,
    channels: str | int | Sequence[str | int] | None,
    tach: str | int | None,
    units: str | Sequence[str] | Mapping[str, str] | None,
) -> Recording:
    """Parse and check the data rows of a sniffed CSV; build the Recording."""
    path = layout.path
    lines = LineIndex(body, layout.data_offset, layout.data_line)
    time, time_kind = time_column(layout)
    wanted, tach_col = select_columns(layout, time, channels, tach)
    names = unique_names(wanted)
    targets = target_units(units, names)  # bad arguments fail before the parse
    seen = layout.decimal_seen or layout.delimiter == ","
    meta_fs = metadata_fs(
        layout.metadata_entries,
        decimal=stated_decimal(layout.metadata_entries)
        or (layout.decimal if seen else None),
        source=path,
        allow_coarse=time is not None or fs is not None,
    )

    include = [c for c in (time, *wanted, tach_col) if c is not None]
    end = cut_last_line(
        path,
        body,
        data_offset=layout.data_offset,
        delimiter=layout.delimiter,
        decimal=layout.decimal,
        columns=[c.index for c in include],
        data_line=layout.data_line,
    )
    table = _parse_body(layout, body, end, include, time, time_kind)
    if table.num_rows < 2:
        fail(
            layout.path,
            where(layout.data_line),
            "only one data row; a recording needs at least 2 samples"
            if table.num_rows
            else "no data rows",
        )
    for count, entry in metadata_counts(layout.metadata_entries):
        if count != table.num_rows:
            fail(
                path,
                entry.where,
                f"metadata {entry.key!r} announces {count} samples, the file has "
                f"{table.num_rows} data rows"
                + (" (truncated?)" if count > table.num_rows else ""),
            )
    fs_time, jitter = _time_base(layout, table, time, time_kind, lines)
    rate, fs_source = resolve_fs(
        fs,
        meta_fs,
        fs_time,
        source=path,
        time_name=None if time is None else (time.header or time.name),
    )
    data, out_units = _channels(layout, table, wanted, names, targets, time, lines)
    check_time_like(data, rate, names=names, source=path, stacklevel=3)
    tach_data, kind = _tach(layout, table, tach_col, lines)
    return Recording(
        data=data,
        fs=rate,
        channels=names,
        units=out_units,
        tach=tach_data,
        tach_name=None if tach_col is None else tach_col.name,
        tach_kind=kind,
        metadata=dict(layout.metadata),
        source=str(path),
        time_jitter=jitter,
        fs_source=fs_source,
    )


def _time_base(
    layout: Layout,
    table: pa.Table,
    time: Column | None,
    time_kind: str,
    lines: LineIndex,
) -> tuple[float | None, float | None]:
    """Return fs [Hz] and the jitter [-] of the time column (None without one)."""
    if time is None:
        return None, None
    t = _time_seconds(layout, table, time, time_kind, lines)
    fs_time, jitter = check_sampling(
        t,
        source=layout.path,
        cell=lambda row: where(lines(row), time),
        row=lambda row: f"line {lines(row)}",
    )
    if jitter > JITTER_WARN:
        warnings.warn(
            f"{layout.path.name}: time stamps jitter by {100 * jitter:.2g} % of "
            f"the sampling interval (std/mean); fs = {fs_time:.6g} Hz from their "
            "span",
            RecordingWarning,
            stacklevel=3,
        )
    return fs_time, jitter


def _channels(
    layout: Layout,
    table: pa.Table,
    wanted: Sequence[Column],
    names: Sequence[str],
    targets: Sequence[str | None],
    time: Column | None,
    lines: LineIndex,
) -> tuple[NDArray[np.float64], tuple[str, ...]]:
    """Return the data channels, checked, in the target units, and those units."""
    data = np.empty((len(wanted), table.num_rows), dtype=np.float64)
    for k, c in enumerate(wanted):
        _fill(data[k], table.column(f"c{c.index}"))

    def cell(row: int, k: int) -> str:
        return where(lines(row), wanted[k])

    check_finite(data, source=layout.path, cell=cell)
    stated = stated_units(layout, wanted, time)
    sensitivity = metadata_sensitivity(
        layout.metadata, decimal=layout.decimal, source=layout.path
    )
    out_units = convert_units(
        data, names, stated, targets, sensitivity=sensitivity, source=layout.path
    )
    check_clipping(data, source=layout.path, cell=cell, stacklevel=3)
    return data, out_units


def _tach(
    layout: Layout, table: pa.Table, tach_col: Column | None, lines: LineIndex
) -> tuple[NDArray[np.float64] | None, Literal["pulse", "rpm"] | None]:
    """Return the tach and its kind; an rpm channel in Hz or rad/s becomes rev/min."""
    if tach_col is None:
        return None, None
    tach_data = _column_array(table, tach_col)
    check_finite(
        tach_data[np.newaxis],
        source=layout.path,
        cell=lambda row, k: where(lines(row), tach_col),
    )
    kind = tach_kind(tach_col)
    if kind == "rpm" and tach_col.unit == "Hz":
        tach_data *= 60.0
    elif kind == "rpm" and tach_col.unit == "rad/s":
        tach_data *= 60.0 / (2.0 * math.pi)
    return tach_data, kind


def _parse_body(
    layout: Layout,
    body: Body,
    end: int,
    include: Sequence[Column],
    time: Column | None,
    time_kind: str,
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
    rows = pa.py_buffer(body).slice(layout.data_offset, end - layout.data_offset)
    try:
        return _arrow_csv(rows, layout, types)
    except (pa.ArrowException, OSError) as exc:
        first = exc
    del rows
    cleaned = _without_blank_lines(body[layout.data_offset : end])
    if cleaned is not None:  # lines of spaces only: blank lines, not rows
        try:
            return _arrow_csv(pa.py_buffer(cleaned), layout, types)
        except (pa.ArrowException, OSError) as exc:
            first = exc
    _name_the_bad_line(layout, body, end, include, time, time_kind, first)


def _arrow_csv(
    rows: pa.Buffer, layout: Layout, types: dict[str, pa.DataType]
) -> pa.Table:
    with pa.BufferReader(rows) as source:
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


_BLANK_LINE = re.compile(rb"(?m)^[ \t]+\r?$\n?")


def _without_blank_lines(rows: bytes) -> bytes | None:
    """Drop lines of spaces and tabs from the rows; None if there are none."""
    cleaned, n = _BLANK_LINE.subn(b"", rows)
    return cleaned if n else None


def _name_the_bad_line(
    layout: Layout,
    body: Body,
    end: int,
    include: Sequence[Column],
    time: Column | None,
    time_kind: str,
    exc: Exception,
) -> NoReturn:
    """Find the first bad line after pyarrow refused the body; raise about it."""
    message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    if not isinstance(exc, pa.ArrowInvalid):
        fail(layout.path, "", f"cannot read the data rows ({message})")
    m = re.search(r"column #(\d+)", message)
    check = [c for c in include if m is None or c.index == int(m[1])]
    number = NUMBER[layout.decimal]
    raw = io.BytesIO(body[layout.data_offset : end])
    with io.TextIOWrapper(raw, encoding="utf-8", errors="replace", newline="") as fh:
        for line, text in enumerate(fh, layout.data_line):
            cells = split_cells(text.rstrip("\r\n"), layout.delimiter)
            if not cells or not text.strip():
                continue
            if len(cells) != layout.n_cells:
                fail(
                    layout.path,
                    where(line),
                    f"expected {layout.n_cells} cells as in line {layout.data_line}, "
                    f"found {len(cells)}",
                )
            for c in check:
                cell = cells[c.index].strip()
                if cell in NULLS:
                    continue
                if c is time and time_kind in ("ts", "tsz"):
                    ts = TIMESTAMP.fullmatch(cell)
                    if ts is None:
                        fail(
                            layout.path,
                            where(line, c),
                            f"not an ISO timestamp: {cell!r}",
                        )
                    if bool(ts["zone"]) != (time_kind == "tsz"):
                        fail(
                            layout.path,
                            where(line, c),
                            f"timestamp {cell!r} "
                            + ("lacks" if time_kind == "tsz" else "has")
                            + f" a zone offset, unlike line {layout.data_line}",
                        )
                elif not (number.fullmatch(cell) or cell.lower() in SPECIALS):
                    fail(layout.path, where(line, c), f"non-numeric value {cell!r}")
    fail(
        layout.path,
        "",
        f"cannot parse the data rows from line {layout.data_line} on ({message})",
    )


def _column_array(table: pa.Table, column: Column) -> NDArray[np.float64]:
    out: NDArray[np.float64] = np.empty(table.num_rows, dtype=np.float64)
    _fill(out, table.column(f"c{column.index}"))
    return out


def _fill(out: NDArray[np.float64], chunked: pa.ChunkedArray) -> None:
    pos = 0
    for chunk in chunked.chunks:
        n = len(chunk)
        out[pos : pos + n] = chunk.to_numpy(zero_copy_only=False)
        pos += n


def _time_seconds(
    layout: Layout, table: pa.Table, time: Column, time_kind: str, lines: LineIndex
) -> NDArray[np.float64]:
    """Time stamps [s]; ISO ones from the first, numeric ones as written."""
    chunked = table.column(f"c{time.index}")
    if chunked.null_count:
        row = int(np.argmax(chunked.is_null().to_numpy(zero_copy_only=False)))
        fail(layout.path, where(lines(row), time), "missing time stamp")
    if time_kind in ("ts", "tsz"):
        ns = np.concatenate(
            [c.cast(pa.int64()).to_numpy(zero_copy_only=False) for c in chunked.chunks]
        )
        t: NDArray[np.float64] = np.asarray((ns - ns[0]) * 1e-9, dtype=np.float64)
        return t
    raw = _column_array(table, time)
    check_finite(
        raw[np.newaxis], source=layout.path, cell=lambda row, k: where(lines(row), time)
    )
    unit = time_unit(time)
    if unit is None:
        if abs(raw[0]) >= _EPOCH_MS_MIN:
            fail(
                layout.path,
                where(layout.data_line, time),
                f"time {raw[0]:.17g} without a unit looks like epoch milliseconds; "
                f"state the unit in the header, e.g. '{time.name} [ms]'",
            )
        step = (raw[-1] - raw[0]) / max(raw.size - 1, 1)
        if step > _UNITLESS_STEP_MAX_S or 0 < step < _UNITLESS_STEP_MIN_S:
            fail(
                layout.path,
                f"column {time.index} {time.header!r}",
                f"time without a unit steps {step:.6g} per sample, implausible "
                f"for seconds (fs {1 / step:.6g} Hz); state the unit in the "
                f"header, e.g. '{time.name} [ms]', or give the sampling rate "
                "(fs= / --fs)",
            )
        unit = "s"
    if unit not in TIME_SCALE:
        fail(
            layout.path,
            f"column {time.index} {time.header!r}",
            f"unknown time unit {unit!r}; use s, ms, us or ns",
        )
    if unit != "s":
        raw *= TIME_SCALE[unit]
    return raw
