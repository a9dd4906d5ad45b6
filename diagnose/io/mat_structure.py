"""The element structure of a MAT v5/v7 file, checked before scipy's C reader sees it.

scipy's v5 reader (``scipy.io.matlab._mio5_utils``, compiled) trusts the
tags of a file's data elements: a damaged tag (an unknown data type, a size
past the end of its element, dimensions that do not match the data) crashed
the whole process with a bus error or a segmentation fault in scipy 1.17.1 —
no exception, nothing to catch. :func:`check_mat5` walks every element first
(decompressing ``miCOMPRESSED`` ones) and refuses a file whose tags do not add
up, with a one-line :class:`~diagnose.io.recording.RecordingError` naming the
byte offset and the variable.

The layout (MathWorks, "MAT-File Format", the Level 5 chapter): a 128-byte
header whose last two bytes ``IM``/``MI`` give the byte order, then data
elements of an 8-byte tag (type, size; a "small" element packs both in 4
bytes and its data in the other 4) and their data padded to 8 bytes. A
variable is an ``miMATRIX`` element of sub-elements: array flags (class and
complex flag), dimensions, name, then the data (real, imaginary), cells or
struct fields (nested ``miMATRIX``).
"""

from __future__ import annotations

import math
import struct
import zlib
from pathlib import Path

from diagnose.io.recording import fail

__all__ = ["check_mat5"]

#: Data types: item size [bytes], or 0 for an element of elements.
_ITEM = {
    1: 1,  # miINT8
    2: 1,  # miUINT8
    3: 2,  # miINT16
    4: 2,  # miUINT16
    5: 4,  # miINT32
    6: 4,  # miUINT32
    7: 4,  # miSINGLE
    9: 8,  # miDOUBLE
    12: 8,  # miINT64
    13: 8,  # miUINT64
    14: 0,  # miMATRIX
    15: 0,  # miCOMPRESSED
    16: 1,  # miUTF8
    17: 2,  # miUTF16
    18: 4,  # miUTF32
}
_NUMERIC_CLASSES = frozenset(range(6, 16))  # double, single, int8 ... uint64
_CELL, _STRUCT, _OBJECT, _CHAR, _SPARSE = 1, 2, 3, 4, 5
_COMPLEX = 0x0800
_MAX_DEPTH = 32  # cells in cells in structs ...
_MAX_DECOMPRESSED = 1 << 34  # 16 GiB: beyond, refuse rather than try


class _Bad(Exception):
    def __init__(self, offset: int, why: str) -> None:
        super().__init__(why)
        self.offset = offset
        self.why = why


class _Walker:
    def __init__(self, order: str) -> None:
        self.u32 = struct.Struct(order + "I")
        self.i32 = order + "i"
        self.name = ""

    def tag(
        self, buf: bytes, pos: int, end: int, base: int
    ) -> tuple[int, int, int, int]:
        """Return (type, size, data start, next element) of the element at ``pos``."""
        if pos + 8 > end:
            raise _Bad(base + pos, "an element tag runs past the end of its parent")
        word = self.u32.unpack_from(buf, pos)[0]
        if word >> 16:  # small element: type and size in one word, data in 4 bytes
            mdtype, nbytes = word & 0xFFFF, word >> 16
            if nbytes > 4:
                raise _Bad(base + pos, f"a small element of {nbytes} bytes (at most 4)")
            start, after = pos + 4, pos + 8
        else:
            mdtype = word
            nbytes = self.u32.unpack_from(buf, pos + 4)[0]
            start = pos + 8
            padded = nbytes if mdtype == 15 else nbytes + (-nbytes) % 8
            after = min(start + padded, end)
        if mdtype not in _ITEM:
            raise _Bad(base + pos, f"unknown data type {mdtype}")
        if start + nbytes > end:
            raise _Bad(base + pos, f"an element of {nbytes} bytes runs past its parent")
        return mdtype, nbytes, start, after

    def matrix(self, buf: bytes, start: int, end: int, base: int, depth: int) -> None:
        """Check the sub-elements of one miMATRIX element (its data ``start:end``)."""
        if start == end:
            return  # an empty matrix
        if depth > _MAX_DEPTH:
            raise _Bad(base + start, "cells nested too deep")
        t, n, s, pos = self.tag(buf, start, end, base)
        if t != 6 or n != 8:
            raise _Bad(base + start, "array flags are not 2 x uint32")
        flags = self.u32.unpack_from(buf, s)[0]
        cls = flags & 0xFF
        if cls > _SPARSE and cls not in _NUMERIC_CLASSES:
            self.tags_only(buf, pos, end, base, depth)  # function handles, opaque
            return
        t, n, s, pos = self.tag(buf, pos, end, base)
        if t not in (5, 6) or n % 4 or n < 8:
            raise _Bad(base + start, "dimensions are not int32 x >= 2")
        dims = struct.unpack_from(f"{self.i32[0]}{n // 4}i", buf, s)
        if min(dims) < 0:
            raise _Bad(base + s, f"negative dimensions {dims}")
        count = math.prod(dims)
        t, n, s, pos = self.tag(buf, pos, end, base)
        if _ITEM[t] != 1:
            raise _Bad(base + s, "the variable name is not text")
        if depth == 0:
            self.name = buf[s : s + n].decode("ascii", "replace")
        if cls in _NUMERIC_CLASSES or cls == _CHAR:
            parts = 2 if flags & _COMPLEX else 1
            for _ in range(parts):
                t, n, s, pos = self.tag(buf, pos, end, base)
                item = _ITEM[t]
                if item == 0:
                    raise _Bad(base + s, "numeric data stored as a matrix")
                if cls != _CHAR and n != count * item:
                    raise _Bad(
                        base + s,
                        f"dimensions {'x'.join(map(str, dims))} need {count * item} "
                        f"bytes of data, the element holds {n}",
                    )
        elif cls == _CELL:
            for _ in range(count):
                t, n, s, pos = self.tag(buf, pos, end, base)
                if t != 14:
                    raise _Bad(base + s, "a cell that is not a matrix")
                self.matrix(buf, s, s + n, base, depth + 1)
        elif cls in (_STRUCT, _OBJECT):
            if cls == _OBJECT:
                t, n, s, pos = self.tag(buf, pos, end, base)  # the class name
            t, n, s, pos = self.tag(buf, pos, end, base)
            if t != 5 or n != 4:
                raise _Bad(base + s, "a struct's field-name length is not one int32")
            length = struct.unpack_from(self.i32, buf, s)[0]
            t, n, s, pos = self.tag(buf, pos, end, base)
            if length <= 0 or n % length:
                raise _Bad(base + s, "a struct's field names do not fit their length")
            for _ in range(count * (n // length)):
                t, n, s, pos = self.tag(buf, pos, end, base)
                if t != 14:
                    raise _Bad(base + s, "a struct field that is not a matrix")
                self.matrix(buf, s, s + n, base, depth + 1)
        else:  # sparse: tags only
            self.tags_only(buf, pos, end, base, depth)

    def tags_only(self, buf: bytes, pos: int, end: int, base: int, depth: int) -> None:
        """Check that the elements from ``pos`` fit ``end`` (nested matrices too)."""
        while pos < end:
            if end - pos < 8 and not buf[pos:end].strip(b"\x00"):
                return
            t, n, s, pos = self.tag(buf, pos, end, base)
            if t == 14:
                self.matrix(buf, s, s + n, base, depth + 1)

    def elements(self, buf: bytes, pos: int, base: int) -> None:
        """Check a sequence of top-level elements from ``pos`` to the end."""
        end = len(buf)
        while pos < end:
            if end - pos < 8 and not buf[pos:].strip(b"\x00"):
                return  # zero padding at the end
            t, n, s, after = self.tag(buf, pos, end, base)
            if t == 15:
                inner = _inflate(buf[s : s + n], base + pos)
                self.elements(inner, 0, base + pos)
            elif t == 14:
                self.matrix(buf, s, s + n, base + 0, 0)
            else:
                raise _Bad(
                    base + pos, f"a top-level element of type {t}, not a variable"
                )
            pos = after


def _inflate(data: bytes, offset: int) -> bytes:
    d = zlib.decompressobj()
    try:
        out = d.decompress(data, _MAX_DECOMPRESSED)
    except zlib.error as exc:
        raise _Bad(
            offset, f"a compressed variable does not decompress ({exc})"
        ) from None
    if d.unconsumed_tail:
        raise _Bad(offset, "a compressed variable larger than 16 GiB")
    return out


def check_mat5(path: Path, data: bytes) -> None:
    """Refuse a MAT v5/v7 file whose element tags do not add up (see module doc)."""
    if len(data) < 128:
        fail(path, "", f"a MAT v5 header is 128 bytes, the file has {len(data)}")
    order = {b"IM": "<", b"MI": ">"}.get(data[126:128])
    if order is None:
        fail(path, "", f"no byte-order mark in the MAT header ({data[126:128]!r})")
    walker = _Walker(order)
    try:
        walker.elements(data, 128, 0)
    except _Bad as bad:
        var = f", variable {walker.name!r}" if walker.name else ""
        fail(path, f"byte {bad.offset}{var}", f"damaged MAT file: {bad.why}")
