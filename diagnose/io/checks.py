"""Checks on what a reader parsed: gaps, clipping, uniform sampling, the sampling rate.

These do not depend on the file format. A reader passes the parsed arrays and
two small functions that name a place in its file for the messages:
``cell(row, k)`` (data row ``row``, 0-based, of column ``k`` of the array
checked, e.g. ``"line 12, column 3 'ax'"``) and ``row(i)`` (``"line 12"``).
Malformed input raises :class:`~diagnose.io.recording.RecordingError`;
suspicious but usable input warns with
:class:`~diagnose.io.recording.RecordingWarning`. The sampling rate is never
guessed (:func:`resolve_fs`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from diagnose.io.rates import RateError, check_rate_range
from diagnose.io.recording import RecordingWarning, fail

__all__ = [
    "FS_TOLERANCE",
    "JITTER_WARN",
    "check_clipping",
    "check_finite",
    "check_fs_argument",
    "check_sampling",
    "check_time_like",
    "resolve_fs",
]

#: Relative disagreement allowed between two sources of the sampling rate [-].
FS_TOLERANCE = 0.01
#: std(dt) / mean(dt) of time stamps above which jitter is reported [-].
JITTER_WARN = 0.01
_NONUNIFORM = 0.5  # max |dt_i - mean dt| / mean dt above which we refuse [-]
_CLIP_MIN_RUN = 4  # consecutive samples at the max/min that count as clipping
_RAMP_MIN_SAMPLES = 32  # shorter channels are not judged as time ramps
_TIME_STEPS = (("s", 1.0),)  # ms counts look like sample counters at 1 kHz


def check_finite(
    data: NDArray[np.float64],
    *,
    source: str | Path,
    cell: Callable[[int, int], str],
) -> None:
    """Raise at the first empty, NaN or infinite value of ``data`` (n_columns, n)."""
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
    fail(
        source,
        cell(row, k),
        f"{what} ({n_bad} in this column); the recording has gaps - fill or cut it",
    )


def check_sampling(
    t: NDArray[np.float64],
    *,
    source: str | Path,
    cell: Callable[[int], str],
    row: Callable[[int], str],
) -> tuple[float, float]:
    """Check uniform, increasing time stamps [s]; return (fs [Hz], jitter [-]).

    ``cell(i)`` names row ``i`` of the time column, ``row(i)`` row ``i``.
    """
    d = np.diff(t)
    if d.min() <= 0:
        bad = np.flatnonzero(d <= 0)
        i = int(bad[0])
        how = "repeats" if d[i] == 0 else "goes back from"
        fail(
            source,
            cell(i + 1),
            f"time stamp {how} the previous one ({row(i)}); "
            f"time must increase ({bad.size} of {d.size} intervals are not > 0)",
        )
    span = float(t[-1] - t[0])
    dt = span / d.size
    if max(d.max() - dt, dt - d.min()) > _NONUNIFORM * dt:
        worst = int(np.argmax(np.abs(d - dt)))
        fail(
            source,
            cell(worst + 1),
            f"sampling is not uniform: interval {d[worst]:.6g} s against a mean of "
            f"{dt:.6g} s (missing samples or a gap?)",
        )
    d -= dt
    jitter = math.sqrt(float(np.dot(d, d)) / d.size) / dt
    return d.size / span, jitter


def check_clipping(
    data: NDArray[np.float64],
    *,
    source: str | Path,
    cell: Callable[[int, int], str],
    stacklevel: int = 2,
) -> None:
    """Warn about flat runs at a channel's maximum or minimum (clipping)."""
    highs, lows = data.max(axis=1), data.min(axis=1)
    for k in range(data.shape[0]):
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
                    f"{Path(source).name}: {cell(first, k)}: "
                    f"{int(lengths[runs].sum())} samples flat at the {side} "
                    f"{level:.6g} in {runs.size} run(s) of >= {_CLIP_MIN_RUN}; "
                    "the signal looks clipped",
                    RecordingWarning,
                    stacklevel=stacklevel + 1,
                )


def check_time_like(
    data: NDArray[np.float64],
    fs: float,
    *,
    names: Sequence[str],
    source: str | Path,
    stacklevel: int = 2,
) -> None:
    """Warn about a data channel that is a time ramp: it rises by 1/fs per sample.

    A time column the reader did not recognise (a damaged or unusual header)
    would otherwise be analysed as a signal. The test is O(1) for real
    signals: only a channel whose ends already look like a ramp is diffed.
    """
    n = data.shape[1]
    if n < _RAMP_MIN_SAMPLES:
        return
    for k in range(data.shape[0]):
        x = data[k]
        step = (x[-1] - x[0]) / (n - 1)
        if not (step > 0 and x[1] - x[0] > 0 and x[-1] - x[-2] > 0):
            continue
        if (
            abs((x[1] - x[0]) / step - 1.0) > 1e-3
            or abs((x[-1] - x[-2]) / step - 1) > 1e-3
        ):
            continue
        unit = next(
            (u for u, per_s in _TIME_STEPS if abs(step * fs / per_s - 1.0) < 1e-3), None
        )
        if unit is None:
            continue  # a ramp, but not at this fs (a sample counter, a sweep)
        d = np.diff(x)
        if np.all(np.abs(d / step - 1.0) < 1e-3):
            warnings.warn(
                f"{Path(source).name}: channel {names[k]!r} rises by 1/fs every "
                f"sample (in {unit}): is it a time column? name it like "
                f"'time [{unit}]'",
                RecordingWarning,
                stacklevel=stacklevel + 1,
            )


def check_fs_argument(fs: object) -> float | None:
    """Return the caller's ``fs`` [Hz] as a float; ValueError unless finite and > 0.

    ``True`` is not 1 Hz: booleans are refused like any non-number.
    """
    if fs is None:
        return None
    if isinstance(fs, bool) or not isinstance(
        fs, int | float | np.floating | np.integer
    ):
        raise ValueError(f"fs must be a finite number > 0 Hz, got {fs!r}")
    if not (math.isfinite(fs) and fs > 0):
        raise ValueError(f"fs must be a finite number > 0 Hz, got {fs!r}")
    return float(fs)


def _in_range(hz: float, what: str, source: str | Path) -> float:
    try:
        return check_rate_range(hz, what)
    except RateError as exc:
        fail(source, "", str(exc))


def resolve_fs(
    fs: float | None,
    meta_fs: tuple[float, str] | tuple[float, str, str] | None,
    fs_time: float | None,
    *,
    source: str | Path,
    time_name: str | None,
) -> tuple[float, str]:
    """Choose fs [Hz]: caller, else metadata, else time column; check agreement.

    Parameters
    ----------
    fs : float or None
        The caller's sampling rate [Hz].
    meta_fs : (float, str) or (float, str, str) or None
        The metadata's rate [Hz], the key that gave it and, optionally, how
        it was settled (:func:`diagnose.io.metadata.metadata_fs`).
    fs_time : float or None
        The rate from the time stamps [Hz].
    source : str or Path
        The file, for messages.
    time_name : str or None
        The time column's name, for messages and ``fs_source``.

    Returns
    -------
    (float, str)
        The rate [Hz] and where it came from (``"caller"``, ``"metadata
        'fs'"``, ``"time column 'time'"``); a RecordingError if two sources
        disagree by more than :data:`FS_TOLERANCE`, if a rate from the file
        lies outside 1 Hz ... 10 MHz, or if there is none.
    """
    where_time = f"time column {time_name!r}" if time_name is not None else ""
    if fs is not None:
        if fs_time is not None and abs(fs_time / fs - 1.0) > FS_TOLERANCE:
            fail(
                source,
                "",
                f"fs={fs:g} Hz disagrees with the {where_time} ({fs_time:.6g} Hz) "
                "by more than 1 %",
            )
        if meta_fs is not None and abs(meta_fs[0] / fs - 1.0) > FS_TOLERANCE:
            fail(
                source,
                "",
                f"fs={fs:g} Hz disagrees with metadata {meta_fs[1]!r} = "
                f"{meta_fs[0]:g} Hz by more than 1 %",
            )
        return float(fs), "caller"
    if meta_fs is not None:
        if fs_time is not None and abs(fs_time / meta_fs[0] - 1.0) > FS_TOLERANCE:
            fail(
                source,
                "",
                f"metadata {meta_fs[1]!r} says {meta_fs[0]:g} Hz but the {where_time} "
                f"gives {fs_time:.6g} Hz",
            )
        note = f" ({meta_fs[2]})" if len(meta_fs) > 2 else ""
        return _in_range(meta_fs[0], f"metadata {meta_fs[1]!r}", source), (
            f"metadata {meta_fs[1]!r}{note}"
        )
    if fs_time is not None:
        return _in_range(fs_time, f"the {where_time}", source), where_time
    fail(
        source,
        "",
        "no time column and no sampling rate in the metadata; give the "
        "sampling rate in Hz (fs= in Python, --fs on the command line) - it "
        "is never guessed",
    )
