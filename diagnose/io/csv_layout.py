"""The layout of a recording CSV, found from its first lines (sniffing).

:func:`sniff` looks at the first megabyte (decompressed) and finds the
delimiter and decimal separator, the first data row, the metadata lines above
it, the header and any unit rows, and the columns with their names and units.
The result, a :class:`Layout`, tells :mod:`diagnose.io.csv_reader` what to
parse. Line numbers are 1-based lines of the file as written. A text line
right above the data that reads like a header but is not as wide as the data
rows is refused, not demoted to metadata (which would name the columns
``ch0`` ... and analyse the time ramp as a channel).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from diagnose.io.files import Body
from diagnose.io.metadata import KEY_VALUE, MetaEntry, parse_metadata_entries
from diagnose.io.recording import fail
from diagnose.io.text_cells import cell_kind, is_comment, split_cells
from diagnose.io.units import is_unit_cell, normalise_unit, split_name_unit

__all__ = ["Column", "Layout", "sniff", "where"]

_HEAD_BYTES = 1 << 20  # bytes read for sniffing
_HEAD_LINES = 2000  # lines searched for the start of the data
_CONFIRM_ROWS = 20  # rows after the first data row that must agree on the layout
_DELIMITERS = ("\t", ";", ",", "|")  # preference order when several fit


@dataclass(frozen=True, slots=True)
class Column:
    """A column of the file: its position, header cell, name and unit."""

    index: int  # position in the file's rows (0-based)
    header: str  # header cell as written ("" when absent)
    name: str  # name without the unit
    unit: str | None  # unit from the header or a unit row, normalised


@dataclass(frozen=True, slots=True)
class Layout:
    """How a CSV file is laid out, as :func:`sniff` found it."""

    path: Path
    delimiter: str
    decimal: str
    decimal_seen: bool  # the data rows show the decimal mark (else it is a default)
    n_cells: int  # cells per data row, trailing empty ones included
    data_line: int  # 1-based file line of the first data row
    data_offset: int  # byte offset of that line in the (decompressed) file
    columns: tuple[Column, ...]  # the used columns (not empty trailing ones)
    metadata: dict[str, str]
    metadata_entries: tuple[MetaEntry, ...]  # every entry, with its line
    first_row: tuple[str, ...]  # cells of the first data row, for sniffing types


def where(line: int, column: Column | None = None) -> str:
    """Name a file line, and a column in it, for messages."""
    if column is None:
        return f"line {line}"
    return f"line {line}, column {column.index} {column.header or column.name!r}"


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


def _is_data_row(cells: list[str], decimal: str) -> bool:
    kinds = [cell_kind(c, decimal) for c in cells]
    return "text" not in kinds and ("num" in kinds or "ts" in kinds)


def _last_filled(cells: Sequence[str]) -> int:
    """Count the cells up to and including the last non-empty one."""
    n = len(cells)
    while n and not cells[n - 1].strip():
        n -= 1
    return n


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
                cell_kind(c, decimal) == "num" for c in first_bad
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
            None if s else split_cells(text, delimiter)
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


def sniff(path: Path, body: Body) -> Layout:
    """Find delimiter, decimal separator, metadata, header, units and data start.

    ``body`` holds the file's bytes (decompressed); the first megabyte is read.

    Raises
    ------
    RecordingError
        An empty file, no numeric data rows, a row between the header and the
        data that fits neither, or a header wider or narrower than the data.
    """
    head = bytes(body[:_HEAD_BYTES])
    lines = _head_lines(head, len(body) <= _HEAD_BYTES)
    eof = len(body) <= _HEAD_BYTES
    if not any(text.strip() for _, text in lines):
        fail(path, "", "the file is empty (no header, no data rows)")
    first = next(i for i, (_, text) in enumerate(lines) if text.strip())
    m = re.fullmatch(r"\s*\"?sep=(.)\"?\s*", lines[first][1])
    forced = m[1] if m else None  # Excel's delimiter hint
    skip = [
        not text.strip() or is_comment(text) or (forced is not None and i == first)
        for i, (_, text) in enumerate(lines)
    ]
    delimiter, decimal, start, n_cells = _dialect(path, lines, skip, forced, eof)

    # the lines before the data: comments, metadata, header, unit rows
    pre = [
        i
        for i in range(start)
        if lines[i][1].strip()
        and not is_comment(lines[i][1])
        and not (forced and i == first)
    ]
    samples = [
        split_cells(lines[i][1], delimiter)
        for i in range(start, min(len(lines), start + _CONFIRM_ROWS))
        if lines[i][1].strip()
    ]
    shape = _RowShape(
        delimiter, decimal, n_cells, max(_last_filled(r) for r in samples)
    )
    confirmed = start
    header_line, unit_rows, start = _header_and_unit_rows(
        path, lines, pre, start, shape
    )
    if header_line is None and pre:
        _refuse_misfit_header(path, lines, pre[-1], start, shape)
    meta_lines = [i for i in range(start) if header_line is None or i < header_line]
    entries = parse_metadata_entries(
        [(i + 1, lines[i][1]) for i in meta_lines], delimiter
    )
    header_cells = (
        [] if header_line is None else split_cells(lines[header_line][1], delimiter)
    )
    extra = [c for c in header_cells[n_cells:] if c.strip()]
    if extra and not (len(extra) == 1 and extra[0].strip().lower() == "comment"):
        fail(
            path,
            f"line {header_line + 1 if header_line is not None else 1}",
            f"the header has {len(header_cells)} names but data rows have "
            f"{n_cells} cells (line {start + 1})",
        )
    unit_cells = [split_cells(lines[i][1], delimiter) for i in unit_rows]
    return Layout(
        path=path,
        delimiter=delimiter,
        decimal=decimal,
        decimal_seen=any(decimal in c for r in samples for c in r),
        n_cells=n_cells,
        data_line=start + 1,
        data_offset=lines[start][0],
        columns=_columns(header_cells, unit_cells, shape),
        metadata={e.key: e.value for e in entries},
        metadata_entries=tuple(entries),
        first_row=tuple(split_cells(lines[confirmed][1], delimiter)),
    )


def _dialect(
    path: Path,
    lines: list[tuple[int, str]],
    skip: list[bool],
    forced: str | None,
    eof: bool,
) -> tuple[str, str, int, int]:
    """Return (delimiter, decimal separator, first data line index, cells per row).

    Short windows are tried first: most files show their data within a few
    lines.
    """
    best: tuple[tuple[int, int, int, int], str, str, int, int] | None = None
    for limit in (64, 512, _HEAD_LINES):
        best = _best_dialect(lines[:limit], skip[:limit], forced)
        if limit >= len(lines) or (best and best[3] + _CONFIRM_ROWS < limit):
            break
    if best is None:
        if not eof and len(lines) >= _HEAD_LINES:
            fail(path, "", f"no numeric data rows in the first {_HEAD_LINES} lines")
        fail(path, "", "no numeric data rows found (a header alone is not a recording)")
    _, delimiter, decimal, start, n_cells = best
    return delimiter, decimal, start, n_cells


_TIME_WORD = re.compile(r"(?i)\s*(time|t|zeit|temps|tiempo|tempo|x_value)\b")


def _refuse_misfit_header(
    path: Path, lines: list[tuple[int, str]], i: int, start: int, shape: _RowShape
) -> None:
    """Refuse a header-like line above headerless data that is not as wide.

    A ``key<delimiter>value`` line (two cells, no unit, not a time word) stays
    metadata; text lines with units, a time word or three and more names are
    a header whose width does not match the data rows.
    """
    text = lines[i][1]
    if KEY_VALUE.fullmatch(text.strip()) and ": " in text:
        return
    cells = split_cells(text, shape.delimiter)
    filled = [c.strip() for c in cells if c.strip()]
    kinds = {cell_kind(c, shape.decimal) for c in filled}
    if len(filled) < 2 or "num" in kinds or "ts" in kinds or shape.fits(cells):
        return
    if len(filled) == 2 and not any(
        split_name_unit(c)[1] is not None
        or _TIME_WORD.match(c)
        or c.lower() == "comment"  # LabVIEW's header ends in 'Comment'
        for c in filled
    ):
        return  # 'Date,2019/05/07': metadata
    fail(
        path,
        f"line {i + 1}",
        f"the header has {len(filled)} names but the data rows have "
        f"{shape.width} cells (line {start + 1}); fix the header or the rows",
    )


@dataclass(frozen=True, slots=True)
class _RowShape:
    """What a row must look like to belong to the table found by :func:`_dialect`."""

    delimiter: str
    decimal: str
    n_cells: int  # cells per data row
    width: int  # cells up to the last filled one, over the first data rows

    def fits(self, cells: list[str]) -> bool:
        """Whether a row of cells is as wide as the data rows."""
        filled = cells[: _last_filled(cells)]
        if filled and filled[-1].strip().lower() == "comment":
            return len(filled) - 1 == self.width  # LabVIEW's trailing 'Comment'
        return len(cells) == self.n_cells or len(filled) == self.width

    def header_like(self, text: str) -> bool:
        """Whether a line could be the header: text cells, no numbers, fits."""
        if KEY_VALUE.fullmatch(text.strip()) and ": " in text:
            return False
        cells = split_cells(text, self.delimiter)
        kinds = [cell_kind(c, self.decimal) for c in cells]
        return self.fits(cells) and "num" not in kinds and "text" in kinds

    def unit_row(self, text: str) -> bool:
        """Whether a line could be a row of units under the header."""
        cells = split_cells(text, self.delimiter)
        return self.fits(cells) and all(is_unit_cell(c) for c in cells)


def _header_and_unit_rows(
    path: Path,
    lines: list[tuple[int, str]],
    pre: list[int],
    start: int,
    shape: _RowShape,
) -> tuple[int | None, list[int], int]:
    """Return (header line, unit-row lines, data start) among the lines ``pre``.

    The header is the nearest header-like line above the data; between the
    two only unit rows, extra text rows, or (malformed) data rows may stand.
    A malformed first data row moves the data start up to it, so that the
    parser names it.
    """
    header_at: int | None = None
    for j in range(len(pre) - 1, -1, -1):
        if shape.header_like(lines[pre[j]][1]) and not shape.unit_row(lines[pre[j]][1]):
            header_at = j
            break
    if header_at is None:  # a header made of unit-like words only ("s,g")
        j = len(pre)
        while (
            j > 0
            and shape.unit_row(lines[pre[j - 1]][1])
            and shape.header_like(lines[pre[j - 1]][1])
        ):
            j -= 1
        header_at = j if j < len(pre) else None
    if header_at is None:
        return None, [], start
    unit_rows: list[int] = []
    for i in pre[header_at + 1 :]:
        cells = split_cells(lines[i][1], shape.delimiter)
        if any(cell_kind(c, shape.decimal) == "num" for c in cells):
            start = i  # a malformed first data row: let the parser name it
            break
        if not shape.fits(cells):
            fail(
                path,
                f"line {i + 1}",
                f"unexpected row between the header (line {pre[header_at] + 1}) "
                f"and the data (line {start + 1})",
            )
        if shape.unit_row(lines[i][1]):
            unit_rows.append(i)
    return pre[header_at], unit_rows, start


def _columns(
    header_cells: list[str], unit_cells: list[list[str]], shape: _RowShape
) -> tuple[Column, ...]:
    """Return the used columns, named and with units from the header or unit rows."""
    n_cells = shape.n_cells
    units_from_rows: list[str | None] = [None] * n_cells
    for cells in unit_cells:
        for j, cell in enumerate(cells[:n_cells]):
            c = cell.strip().strip("[]()").strip()
            if c and units_from_rows[j] is None:
                units_from_rows[j] = normalise_unit(c)
    columns: list[Column] = []
    for j in range(n_cells):
        header = header_cells[j].strip() if j < len(header_cells) else ""
        name, unit = split_name_unit(header)
        if j >= shape.width and header.lower() in ("", "comment"):
            continue  # an empty trailing column (trailing delimiter, LabVIEW comment)
        columns.append(Column(j, header, name or f"ch{j}", unit or units_from_rows[j]))
    return tuple(columns)
