"""Opening a recording file: regular files only, errors in the library's own words.

Every reader goes through :func:`regular_file` before a library opens the
path, so that a missing file, a directory, a FIFO or a device gives a one-line
:class:`~diagnose.io.recording.RecordingError` instead of an ``OSError`` or a
read that blocks forever (a FIFO without a writer). :func:`load_bytes` maps a
text recording into memory (decompressing gzip, re-encoding UTF-16 as UTF-8),
opening it non-blocking so that a FIFO swapped in after the check cannot hang
the reader either.
"""

from __future__ import annotations

import contextlib
import gzip
import mmap
import os
import stat
import zlib
from collections.abc import Iterator
from pathlib import Path

from diagnose.io.recording import fail

__all__ = ["Body", "load_bytes", "regular_file"]

#: The bytes of a recording: a read-only memory map, or bytes in memory.
Body = mmap.mmap | bytes

_KINDS = (
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _refuse_kind(path: Path, mode: int) -> None:
    if stat.S_ISREG(mode):
        return
    if stat.S_ISDIR(mode):
        fail(path, "", "is a directory, not a recording file")
    kind = next((name for test, name in _KINDS if test(mode)), "a special file")
    fail(path, "", f"is {kind}, not a regular file; save the data to a file first")


def _os_error(path: Path, exc: OSError) -> None:
    if isinstance(exc, FileNotFoundError | NotADirectoryError):
        fail(path, "", f"no such file (in {Path(path).parent})")
    if isinstance(exc, IsADirectoryError):
        fail(path, "", "is a directory, not a recording file")
    fail(path, "", f"cannot open the file ({exc.strerror or type(exc).__name__})")


def regular_file(path: str | Path) -> os.stat_result:
    """Return the file's status; a RecordingError unless it is a regular file.

    Nothing is opened: a FIFO or a device is refused before any read could
    block on it.
    """
    path = Path(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        _os_error(path, exc)
    _refuse_kind(path, st.st_mode)
    return st


@contextlib.contextmanager
def load_bytes(path: Path) -> Iterator[Body]:
    """Yield the bytes of a text recording: mapped, or decompressed / re-encoded.

    A gzip file (magic ``1f 8b``) is decompressed into memory; a file with a
    UTF-16 byte-order mark is re-encoded as UTF-8 (line numbers are kept).
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        _os_error(path, exc)
    try:
        st = os.fstat(fd)
        _refuse_kind(path, st.st_mode)
        if st.st_size == 0:
            body: Body = b""
        else:
            body = mmap.mmap(fd, 0, access=mmap.ACCESS_READ)
    except OSError as exc:
        _os_error(path, exc)
    finally:
        os.close(fd)
    try:
        if body[:2] == b"\x1f\x8b":
            body = _gunzip(path, body)
        if body[:2] in (b"\xff\xfe", b"\xfe\xff"):
            body = _from_utf16(path, body)
        yield body
    finally:
        if isinstance(body, mmap.mmap):
            with contextlib.suppress(BufferError):  # views still alive: GC closes
                body.close()


def _gunzip(path: Path, raw: Body) -> bytes:
    try:
        return gzip.decompress(raw)
    except (gzip.BadGzipFile, EOFError, zlib.error) as exc:
        fail(path, "", f"not a readable gzip file ({exc})")
    except MemoryError:
        fail(path, "", "the decompressed file does not fit in memory")
    finally:
        if isinstance(raw, mmap.mmap):
            with contextlib.suppress(BufferError):
                raw.close()


def _from_utf16(path: Path, raw: Body) -> bytes:
    try:
        return bytes(raw).decode("utf-16").encode("utf-8")
    except UnicodeError as exc:
        fail(
            path, "", f"starts with a UTF-16 byte-order mark but is not UTF-16 ({exc})"
        )
