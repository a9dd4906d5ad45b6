r"""The lines of a text recording: line ends, a cut last line, file lines of data rows.

* :func:`check_line_ends` refuses a carriage return that does not end a line
  (``\r`` inside a line, from a byte flip or a binary file, or a file whose
  lines end in ``\r`` alone): the CSV parser would split the row there and
  shift every row after it.
* :func:`cut_last_line` finds the classic sign of a truncated export: a last
  line without its line end that has fewer cells than the columns read, or a
  number with fewer digits than the same column prints in the rows before it
  (fixed-format exports print every value with the same decimals or
  significant digits; a cut leaves fewer). Such a line is dropped with a
  :class:`~diagnose.io.recording.RecordingWarning` that says so: the rows
  before it are complete, and a complete line that merely looks short (a value
  with trailing zeros stripped) costs one sample, not the recording.
* :class:`LineIndex` maps parsed data rows to 1-based file lines for messages.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from diagnose.io.files import Body
from diagnose.io.recording import RecordingWarning, fail
from diagnose.io.text_cells import is_comment, split_cells

__all__ = ["LineIndex", "check_line_ends", "cut_last_line"]

_TAIL_BYTES = 1 << 16  # bytes before the last line searched for earlier rows
_TAIL_ROWS = 20  # earlier rows a cut last line is compared with
_MIN_TAIL_ROWS = 3  # fewer earlier rows: digits are not compared
_NUMBER_SHAPE = {
    dec: re.compile(
        rf"[+-]?(?P<int>\d*)(?:{re.escape(dec)}(?P<frac>\d*))?"
        r"(?:(?P<e>[eE])(?P<esign>[+-]?)(?P<exp>\d*))?"
    )
    for dec in ".,"
}


def _line_and_char(body: Body, pos: int) -> tuple[int, int]:
    """1-based line and character of byte ``pos`` of ``body``."""
    start = body.rfind(b"\n", 0, pos) + 1
    arr = np.frombuffer(body, dtype=np.uint8, count=start) if start else None
    line = 1 + (int(np.count_nonzero(arr == 10)) if arr is not None else 0)
    prefix = bytes(body[start:pos]).decode("utf-8", errors="replace")
    return line, len(prefix) + 1


def check_line_ends(path: Path, body: Body) -> None:
    r"""Refuse a carriage return that is not part of a ``\r\n`` line end.

    A ``\r`` as the very last byte (a ``\r\n`` cut before its ``\n``) ends
    the last line.
    """
    first = body.find(b"\r")
    if first < 0:
        return
    arr = np.frombuffer(body, dtype=np.uint8)
    cr = np.flatnonzero(arr[first:] == 13) + first
    cr = cr[cr < arr.size - 1]  # a final \r ends the last line
    lone = cr[arr[cr + 1] != 10]
    if lone.size == 0:
        return
    line, char = _line_and_char(body, int(lone[0]))
    if body.find(b"\n") < 0:
        fail(
            path,
            f"line 1, character {char}",
            "the lines end in \\r alone (old Mac OS line ends); save the file "
            "with \\n or \\r\\n line ends",
        )
    fail(
        path,
        f"line {line}, character {char}",
        "a carriage return (\\r) inside a line; the file is damaged or mixes "
        f"line ends ({lone.size} such \\r in the file)",
    )


def _shape(cell: str, decimal: str) -> tuple[int, int, int | None] | None:
    """(fraction digits, significant digits, exponent digits or None) of a number."""
    m = _NUMBER_SHAPE[decimal].fullmatch(cell.strip())
    if m is None or not (m["int"] or m["frac"]):
        return None
    digits = (m["int"] + (m["frac"] or "")).lstrip("0")
    exp = len(m["exp"]) if m["e"] else None
    return len(m["frac"] or ""), len(digits), exp


def _short_cell(cell: str, before: list[str], decimal: str) -> str | None:
    """Why ``cell`` looks cut compared with the same column's ``before``; or None."""
    c = cell.strip()
    if not c:
        return "an empty last cell"
    if c[-1] in "eE+-" or (
        c[-1] == decimal and not any(b.strip().endswith(decimal) for b in before)
    ):
        return f"the number {c!r} ends early"
    shape = _shape(c, decimal)
    shapes = [_shape(b, decimal) for b in before]
    if shape is None or any(s is None for s in shapes):
        return None  # not numbers: the parser judges
    frac, sig, exp = shape
    fracs = [s[0] for s in shapes if s is not None]
    sigs = [s[1] for s in shapes if s is not None]
    exps = [s[2] for s in shapes if s is not None and s[2] is not None]
    if min(fracs) == max(fracs) > frac:
        return f"{c!r} has {frac} decimals where the rows before have {fracs[0]}"
    if sig < min(sigs):
        return (
            f"{c!r} has {sig} significant digits where the rows before have "
            f">= {min(sigs)}"
        )
    if exp is not None and exp < (min(exps) if exps else 2):
        return f"the exponent of {c!r} is cut"
    return None


def cut_last_line(
    path: Path,
    body: Body,
    *,
    data_offset: int,
    delimiter: str,
    decimal: str,
    columns: Sequence[int],
    data_line: int,
) -> int:
    """Return where the data rows end: ``len(body)``, or the start of a cut last line.

    ``columns`` are the 0-based cells parsed as numbers. A cut line is dropped
    with a RecordingWarning naming its line and why it looks cut.
    """
    n = len(body)
    if n == 0 or body[n - 1 : n] in (b"\n", b"\r"):
        return n
    start = body.rfind(b"\n") + 1
    if start <= data_offset:
        return n  # the only data line: the parser judges it alone
    last = bytes(body[start:]).decode("utf-8", errors="replace").rstrip("\r")
    if not last.strip() or is_comment(last):
        return n
    cells = split_cells(last, delimiter)
    why = None
    if columns and len(cells) <= max(columns):
        why = (
            f"it has {len(cells)} cells where the rows have {max(columns) + 1} or more"
        )
    else:
        lo = max(data_offset, start - _TAIL_BYTES)
        tail = bytes(body[lo:start]).decode("utf-8", errors="replace").split("\n")
        if lo > data_offset:
            tail = tail[1:]  # the window starts inside a line
        rows = [
            split_cells(t.rstrip("\r"), delimiter)
            for t in tail
            if t.strip() and not is_comment(t)
        ][-_TAIL_ROWS:]
        rows = [r for r in rows if len(r) == len(cells)]
        if len(rows) >= _MIN_TAIL_ROWS:
            for k in columns:
                why = _short_cell(cells[k], [r[k] for r in rows], decimal)
                if why:
                    break
    if why is None:
        return n
    line = data_line + _count_lines(body, data_offset, start)
    warnings.warn(
        f"{path.name}: line {line} has no line end and {why}: the export looks "
        "truncated; that line is dropped and the rows before it are read",
        RecordingWarning,
        stacklevel=3,
    )
    return start


def _count_lines(body: Body, lo: int, hi: int) -> int:
    arr = np.frombuffer(body, dtype=np.uint8, count=hi - lo, offset=lo)
    return int(np.count_nonzero(arr == 10))


class LineIndex:
    """Map data rows (0-based, as parsed) to 1-based file lines, on demand."""

    def __init__(self, body: Body, data_offset: int, data_line: int) -> None:
        self._body = body
        self._offset = data_offset
        self._data_line = data_line
        self._rows: NDArray[np.intp] | None = None

    def __call__(self, row: int) -> int:
        """Return the 1-based file line of data row ``row`` (0-based)."""
        if self._rows is None:
            body = np.frombuffer(self._body, dtype=np.uint8, offset=self._offset)
            newline = np.flatnonzero(body == 10)
            starts = np.concatenate(([0], newline + 1))
            # a row has a byte other than space, tab, CR: blank lines are not rows
            filled = ~np.isin(body, (9, 10, 13, 32))
            count = np.concatenate(([0], np.cumsum(filled)))
            ends = np.concatenate((newline, [body.size]))
            self._rows = np.flatnonzero(count[ends] - count[starts] > 0)
            self._body = b""  # the index no longer needs the bytes
        if row >= self._rows.size:
            return (
                self._data_line + int(self._rows[-1]) + 1
                if self._rows.size
                else self._data_line
            )
        return self._data_line + int(self._rows[row])
