"""``read_recording``: one entry point, the format found from the file's first bytes.

The format is taken from the file's magic bytes where it has them (MAT v5/v7
and v7.3, HDF5, TDMS, WAV, gzip), else from the suffix (MAT v4 has no magic,
UFF is text), else the file is read as CSV, the reference format. Every
reader returns the same :class:`~diagnose.io.recording.Recording` and takes
fs, units and channel names from the file, never guessing them; a file that
states no sampling rate is refused unless the caller gives ``fs``. Paths that
are not regular files (missing, a directory, a FIFO) are refused before any
library opens them (:func:`diagnose.io.files.regular_file`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from importlib import import_module
from pathlib import Path

from diagnose.io.checks import check_fs_argument
from diagnose.io.files import regular_file
from diagnose.io.recording import Recording, fail

__all__ = ["FORMATS", "detect_format", "read_recording"]

#: Format name -> (reader module, its function, what the reader needs).
FORMATS: dict[str, tuple[str, str]] = {
    "csv": ("diagnose.io.csv_reader", "read_csv_recording"),
    "mat": ("diagnose.io.mat_reader", "read_mat_recording"),
    "tdms": ("diagnose.io.tdms_reader", "read_tdms_recording"),
    "wav": ("diagnose.io.wav_reader", "read_wav_recording"),
    "hdf5": ("diagnose.io.hdf5_reader", "read_hdf5_recording"),
    "uff": ("diagnose.io.uff_reader", "read_uff_recording"),
}
_SUFFIXES = {
    ".mat": "mat",
    ".tdms": "tdms",
    ".wav": "wav",
    ".wave": "wav",
    ".h5": "hdf5",
    ".hdf5": "hdf5",
    ".hdf": "hdf5",
    ".he5": "hdf5",
    ".uff": "uff",
    ".unv": "uff",
    ".uf": "uff",
}
_HDF5 = b"\x89HDF\r\n\x1a\n"
_MAGIC_BYTES = 2048 + len(_HDF5)


def _magic(head: bytes) -> str | None:
    """Return the format the first bytes prove, or None."""
    if head.startswith(b"MATLAB 7.3 MAT-file") or head.startswith(
        b"MATLAB 5.0 MAT-file"
    ):
        return "mat"
    if any(head[k : k + len(_HDF5)] == _HDF5 for k in (0, 512, 1024, 2048)):
        return "hdf5"
    if head.startswith(b"TDSm"):
        return "tdms"
    if head[:4] in (b"RIFF", b"RIFX", b"RF64") and head[8:12] == b"WAVE":
        return "wav"
    if head.startswith(b"\x1f\x8b"):
        return "csv"
    first = head.lstrip(b" \t\r\n")
    if first.startswith(b"-1") and first[2:3] in (b"\r", b"\n"):
        return "uff"
    return None


def detect_format(path: str | Path) -> str:
    """Return the format of a recording file: ``"csv"``, ``"mat"``, ``"tdms"``, ...

    The file must be a regular file (a RecordingError otherwise).
    """
    path = Path(path)
    regular_file(path)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
        try:
            head = os.read(fd, _MAGIC_BYTES)
        finally:
            os.close(fd)
    except OSError as exc:
        fail(path, "", f"cannot read the file ({exc.strerror or type(exc).__name__})")
    by_magic = _magic(head)
    by_suffix = _SUFFIXES.get(path.suffix.lower())
    if by_magic is not None:
        return by_magic
    if by_suffix in ("wav", "tdms", "hdf5"):
        kind = {"wav": "WAV (RIFF)", "tdms": "TDMS", "hdf5": "HDF5"}[by_suffix]
        fail(
            path,
            "",
            f"not a {kind} file (its first bytes are {head[:8]!r}); rename it if it "
            "is another format",
        )
    return by_suffix or "csv"


def read_recording(
    path: str | Path,
    *,
    fs: float | None = None,
    channels: str | int | Sequence[str | int] | None = None,
    tach: str | int | None = None,
    units: str | Sequence[str] | Mapping[str, str] | None = None,
) -> Recording:
    r"""Read a recording file (CSV, MAT, TDMS, WAV, HDF5, UFF58) into a Recording.

    Parameters
    ----------
    path : str or Path
        The recording. Its format comes from its first bytes, else its suffix
        (``.mat``, ``.tdms``, ``.wav``, ``.h5``/``.hdf5``, ``.uff``/``.unv``),
        else it is read as CSV (gzip allowed), the reference format
        (``docs/conventions.md``); ``docs/recording_formats.md`` says what
        each reader takes from its file.
    fs : float, optional
        Sampling rate [Hz]. Needed when the file states none (CSV without a
        time column or a sample-rate line, MAT without an ``fs`` variable or
        time vector, HDF5 without an fs attribute, ...); it is never guessed.
        When the file states one too, the two must agree within 1 %.
    channels : str, int or sequence of them, optional
        Data channels to return, by name (with or without its unit) or by
        0-based index. Default: every data channel (not time, not tach).
    tach : str or int, optional
        Tachometer or speed channel, by name or index. Default: one named like
        ``tach``, ``keyphasor``, ``rpm`` or ``speed`` (CSV), if any.
    units : str, sequence of str or mapping of channel name to str, optional
        Units to return the channels in (one for all, one per channel, or
        some by name): g <-> m/s^2 with g_n = 9.80665 m/s^2, mV or V with the
        metadata ``sensitivity`` [mV/g]; a channel without a stated unit is
        labelled with it unchanged.

    Returns
    -------
    Recording
        ``data`` (n_channels, n_samples) [in ``units``], ``fs`` [Hz] with
        ``fs_source`` naming where it came from, channel names and units from
        the file, its metadata as text.

    Raises
    ------
    RecordingError
        In one line that starts with the file name and names the line and
        column (CSV) or the variable / channel / dataset (binary formats):
        a path that is not a regular file, malformed or truncated content, no
        or disagreeing sampling rates, a rate outside 1 Hz ... 10 MHz, a
        format whose optional library is not installed (``pip install
        'gearspall[formats]'``).
    ValueError
        Bad arguments (``fs`` not a finite number > 0, ``units`` of the wrong
        length).

    Warns
    -----
    RecordingWarning
        Clipping, time-stamp jitter, a cut last line dropped (CSV), an
        all-zero duplicate variable dropped (MAT).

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
    fs = check_fs_argument(fs)
    module, function = FORMATS[detect_format(path)]
    reader = getattr(import_module(module), function)
    rec: Recording = reader(path, fs=fs, channels=channels, tach=tach, units=units)
    return rec
