"""How a cell of a text recording is read: numbers, special values, timestamps, nulls.

Shared by the CSV layout sniffer, the CSV reader's error reports and the
metadata parser. Numbers may use ``.`` or ``,`` as the decimal separator (the
``decimal`` argument says which); ``nan``/``inf`` spellings are numbers; empty
cells and pyarrow's null spellings are gaps; ISO 8601 timestamps are their own
kind.
"""

from __future__ import annotations

import csv
import re

import pyarrow.csv as pa_csv

__all__ = [
    "COMMENT_PREFIXES",
    "NULLS",
    "NUMBER",
    "SPECIALS",
    "TIMESTAMP",
    "VALUE_UNIT",
    "cell_kind",
    "is_comment",
    "split_cells",
]

#: Line prefixes that mark a comment (or a commented metadata line).
COMMENT_PREFIXES = ("#", "%", "//")
#: pyarrow's default null spellings: these cells become gaps, not parse errors.
NULLS = frozenset(pa_csv.ConvertOptions().null_values)
#: Spellings of infinity and NaN, lower case, read as numbers.
SPECIALS = frozenset(s + w for s in ("", "+", "-") for w in ("inf", "infinity", "nan"))
#: A decimal number with "." or "," as the decimal separator.
NUMBER = {
    ".": re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"),
    ",": re.compile(r"[+-]?(?:\d+(?:,\d*)?|,\d+)(?:[eE][+-]?\d+)?"),
}
#: An ISO 8601 timestamp; group ``zone`` holds its offset, if any.
TIMESTAMP = re.compile(
    r"\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}:\d{2}(?:\.\d+)?(?P<zone>Z|[+-]\d{2}:?\d{2})?"
)
#: A number followed by a unit (``25.6 kHz``), per decimal separator.
VALUE_UNIT = {
    dec: re.compile(rf"(?P<num>{num.pattern})\s*(?P<unit>.*)")
    for dec, num in NUMBER.items()
}


def is_comment(text: str) -> bool:
    """Whether a line is a comment (starts with ``#``, ``%`` or ``//``)."""
    return text.lstrip().startswith(COMMENT_PREFIXES)


def split_cells(text: str, delimiter: str) -> list[str]:
    """Split one line into cells, honouring quotes (:mod:`csv` rules).

    Never raises: a cell over the :mod:`csv` field limit (131 072 characters)
    is split by :func:`_split_quoted`, the same rules in Python.
    """
    if '"' not in text:
        return text.split(delimiter) if text else []
    try:
        return next(csv.reader([text], delimiter=delimiter))
    except csv.Error:
        return _split_quoted(text, delimiter)


def _split_quoted(text: str, delimiter: str) -> list[str]:
    """Split a line with quoted cells (``""`` is a quote inside one)."""
    cells: list[str] = []
    i, n = 0, len(text)
    while True:
        head = ""
        if i < n and text[i] == '"':
            parts, j = [], i + 1
            while True:
                k = text.find('"', j)
                if k < 0:
                    parts.append(text[j:])
                    i = n
                    break
                if text.startswith('""', k):
                    parts.append(text[j : k + 1])
                    j = k + 2
                    continue
                parts.append(text[j:k])
                i = k + 1
                break
            head = "".join(parts)
        end = text.find(delimiter, i)
        end = n if end < 0 else end
        cells.append(head + text[i:end])
        if end >= n:
            return cells
        i = end + len(delimiter)


def cell_kind(cell: str, decimal: str) -> str:
    """Classify a data cell: 'num', 'null', 'ts' (ISO timestamp) or 'text'."""
    c = cell.strip()
    if c in NULLS:
        return "null"
    if NUMBER[decimal].fullmatch(c) or c.lower() in SPECIALS:
        return "num"
    if TIMESTAMP.fullmatch(c):
        return "ts"
    return "text"
