"""What the readers of binary formats share: libraries, errors, channels, the Recording.

The readers of MAT, TDMS, WAV, HDF5 and UFF58 files build a list of
:class:`Signal` (one channel each: name, samples, unit, the sampling rate its
file states and where) and hand it to :func:`assemble`, which picks the
channels and tach the caller asked for, checks that they share one length and
one rate, resolves fs (:func:`diagnose.io.checks.resolve_fs`: caller, else the
file, never guessed), converts units and returns the
:class:`~diagnose.io.recording.Recording`. :func:`library` imports an optional
library or names the extra that installs it; :func:`library_errors` turns
whatever a library raises on a damaged file into one
:class:`~diagnose.io.recording.RecordingError` line.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import import_module
from pathlib import Path
from types import ModuleType
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from diagnose.io.checks import (
    FS_TOLERANCE,
    check_clipping,
    check_finite,
    check_time_like,
)
from diagnose.io.metadata import metadata_sensitivity
from diagnose.io.rates import RateError, check_rate_range
from diagnose.io.recording import Recording, RecordingError, RecordingWarning, fail
from diagnose.io.units import convert_units, normalise_unit, target_units

__all__ = ["Signal", "assemble", "library", "library_errors", "rounded_rate"]

_EXTRA = "pip install 'gearspall[formats]'"
_TACH_WORDS = frozenset(
    {"tach", "tacho", "tachometer", "keyphasor", "kph", "rpm", "speed", "opr"}
)


@dataclass(frozen=True, slots=True)
class Signal:
    """One channel as a binary file holds it."""

    name: str
    data: NDArray[np.float64]  # (n_samples,)
    unit: str | None = None  # as the file states it (None: not stated)
    fs: float | None = None  # [Hz] the file states for this channel
    fs_source: str = ""  # where (e.g. "TDMS 'Vibration/acc' wf_increment")
    aliases: tuple[str, ...] = ()  # other names it may be asked for by
    place: str = ""  # how messages name it ("variable 'acc'")
    extra: dict[str, str] = field(default_factory=dict)


def library(path: Path, module: str, fmt: str, package: str) -> ModuleType:
    """Import an optional reader library, or refuse naming the extra that has it."""
    try:
        return import_module(module)
    except ImportError:
        fail(path, "", f"reading {fmt} needs {package}: {_EXTRA}")


@contextlib.contextmanager
def library_errors(path: Path, fmt: str) -> Iterator[None]:
    """Turn any error a library raises on a damaged file into one RecordingError."""
    try:
        yield
    except RecordingError:
        raise
    except MemoryError:
        fail(path, "", f"the {fmt} file's contents do not fit in memory")
    except Exception as exc:  # libraries raise bare Exception, KeyError, struct.error
        text = str(exc).strip().splitlines()
        detail = f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__
        fail(path, "", f"not a readable {fmt} file ({detail[:200]})")


def rounded_rate(fs: float) -> float:
    """Round fs [Hz] to an integer only when it differs from one by float noise.

    ``1 / (1 / 50000)`` is 49999.99999999999 and LabVIEW writes
    ``1.9999999999999998e-05`` s: that is 50 000 Hz, not a guess.
    """
    r = round(fs)
    return float(r) if r > 0 and abs(fs - r) <= 1e-9 * fs else fs


def _pick(signals: Sequence[Signal], key: str | int, what: str, path: Path) -> int:
    names = ", ".join(s.name for s in signals)
    if isinstance(key, bool) or not isinstance(key, str | int | np.integer):
        raise TypeError(f"{what} must be a channel name or index, got {key!r}")
    if not isinstance(key, str):
        k = int(key) + (len(signals) if int(key) < 0 else 0)
        if not 0 <= k < len(signals):
            fail(path, "", f"{what} index {key} is out of range: channels are {names}")
        return k
    for hits in (
        [k for k, s in enumerate(signals) if key in (s.name, *s.aliases)],
        [
            k
            for k, s in enumerate(signals)
            if key.lower() in (s.name.lower(), *(a.lower() for a in s.aliases))
        ],
    ):
        if len(hits) > 1:
            fail(path, "", f"{what} {key!r} is ambiguous; pass an index ({names})")
        if hits:
            return hits[0]
    fail(path, "", f"no channel {key!r} for {what}; channels are {names}")


def _is_tach(name: str) -> bool:
    words = {
        w for w in "".join(c if c.isalnum() else " " for c in name.lower()).split()
    }
    return bool(words & _TACH_WORDS)


def _select(
    signals: Sequence[Signal],
    channels: str | int | Sequence[str | int] | None,
    tach: str | int | None,
    path: Path,
) -> tuple[list[Signal], Signal | None]:
    if not signals:
        fail(path, "", "no numeric signals in the file")
    chosen: list[int] | None = None
    if channels is not None:
        keys = [channels] if isinstance(channels, str | int) else list(channels)
        if not keys:
            raise ValueError("channels is empty; pass None for all channels")
        chosen = [_pick(signals, k, "channel", path) for k in keys]
        if len(set(chosen)) != len(chosen):
            raise ValueError(f"channels lists a channel twice: {channels!r}")
    if tach is not None:
        t: int | None = _pick(signals, tach, "tach", path)
    else:
        t = next(
            (
                k
                for k, s in enumerate(signals)
                if _is_tach(s.name) and (chosen is None or k not in chosen)
            ),
            None,
        )
    if chosen is None:
        chosen = [k for k in range(len(signals)) if k != t]
    if t is not None and t in chosen:
        fail(
            path, "", f"channel {signals[t].name!r} is the tach, not a channel as well"
        )
    if not chosen:
        fail(path, "", "no data channels besides the tach")
    return [signals[k] for k in chosen], None if t is None else signals[t]


def _file_fs(used: Sequence[Signal], path: Path) -> tuple[float, str] | None:
    stated = [s for s in used if s.fs is not None]
    if not stated:
        return None
    first = stated[0]
    assert first.fs is not None
    for s in stated[1:]:
        assert s.fs is not None
        if abs(s.fs / first.fs - 1.0) > 1e-9:
            fail(
                path,
                "",
                f"channels at different rates: {first.place or first.name} "
                f"{first.fs:g} Hz, {s.place or s.name} {s.fs:g} Hz; pick channels of "
                "one rate (channels=)",
            )
    return first.fs, first.fs_source


def assemble(
    path: Path,
    signals: Sequence[Signal],
    *,
    fs: float | None,
    channels: str | int | Sequence[str | int] | None,
    tach: str | int | None,
    units: str | Sequence[str] | Mapping[str, str] | None,
    metadata: Mapping[str, str],
    no_fs: str,
    time_fs: tuple[float, str] | None = None,
) -> Recording:
    """Build the Recording from a file's signals: select, check, resolve fs, convert.

    Parameters
    ----------
    path : Path
        The file, for messages and ``Recording.source``.
    signals : sequence of Signal
        Every channel the file holds, in the file's order.
    fs, channels, tach, units
        As :func:`diagnose.io.read_recording`.
    metadata : mapping of str to str
        The file's metadata as text.
    no_fs : str
        What the file lacks when it states no rate (the refusal's message).
    time_fs : (float, str), optional
        A rate [Hz] from a time vector in the file and its name, checked
        against the stated rate (and used when the file states none).

    Returns
    -------
    Recording
    """
    used, tach_sig = _select(signals, channels, tach, path)
    every = [*used, *([tach_sig] if tach_sig is not None else [])]
    lengths = {s.data.shape[0] for s in every}
    if len(lengths) > 1:
        listing = ", ".join(f"{s.name!r} {s.data.shape[0]}" for s in every)
        fail(
            path,
            "",
            f"channels of different lengths ({listing} samples): the file looks "
            "truncated, or pick channels of one length (channels=)",
        )
    n = lengths.pop()
    if n < 2:
        fail(path, "", f"{n} sample(s); a recording needs at least 2")
    names = [s.name for s in used]
    targets = target_units(units, names)
    stated = _file_fs(every, path)
    rate, fs_source = _choose_fs(path, fs, stated, time_fs, no_fs)
    data = np.empty((len(used), n), dtype=np.float64)
    for k, s in enumerate(used):
        data[k] = s.data

    def cell(row: int, k: int) -> str:
        return f"sample {row}, channel {names[k]!r}"

    check_finite(data, source=path, cell=cell)
    out_units = convert_units(
        data,
        names,
        [normalise_unit(s.unit) if s.unit else None for s in used],
        targets,
        sensitivity=metadata_sensitivity(metadata, decimal=".", source=path),
        source=path,
    )
    for k, s in enumerate(used):
        if not data[k].any():
            warnings.warn(
                f"{path.name}: {s.place or repr(s.name)}: every sample is zero",
                RecordingWarning,
                stacklevel=4,
            )
    check_clipping(data, source=path, cell=cell, stacklevel=4)
    check_time_like(data, rate, names=names, source=path, stacklevel=4)
    tach_data, kind = _tach(path, tach_sig)
    return Recording(
        data=data,
        fs=rate,
        channels=tuple(names),
        units=out_units,
        tach=tach_data,
        tach_name=None if tach_sig is None else tach_sig.name,
        tach_kind=kind,
        metadata=dict(metadata),
        source=str(path),
        fs_source=fs_source,
    )


def _choose_fs(
    path: Path,
    fs: float | None,
    stated: tuple[float, str] | None,
    time_fs: tuple[float, str] | None,
    no_fs: str,
) -> tuple[float, str]:
    """Caller, else the stated rate, else the time vector; all must agree."""
    found = [x for x in (stated, time_fs) if x is not None]
    if len(found) == 2 and abs(found[1][0] / found[0][0] - 1.0) > FS_TOLERANCE:
        fail(
            path,
            "",
            f"{found[0][1]} gives {found[0][0]:g} Hz but {found[1][1]} gives "
            f"{found[1][0]:.6g} Hz",
        )
    if fs is not None:
        for hz, where in found:
            if abs(hz / fs - 1.0) > FS_TOLERANCE:
                fail(
                    path,
                    "",
                    f"fs={fs:g} Hz disagrees with {where} ({hz:.6g} Hz) by more "
                    "than 1 %",
                )
        return fs, "caller"
    if not found:
        fail(
            path,
            "",
            f"no sampling rate ({no_fs}); give it in Hz (fs= in Python, --fs on "
            "the command line) - it is never guessed",
        )
    hz, where = found[0]
    try:
        return check_rate_range(hz, where), where
    except RateError as exc:
        fail(path, "", str(exc))


def _tach(
    path: Path, sig: Signal | None
) -> tuple[NDArray[np.float64] | None, Literal["pulse", "rpm"] | None]:
    if sig is None:
        return None, None
    t = np.array(sig.data, dtype=np.float64)
    check_finite(
        t[np.newaxis],
        source=path,
        cell=lambda row, k: f"sample {row}, tach {sig.name!r}",
    )
    unit = normalise_unit(sig.unit) if sig.unit else None
    words = {"rpm", "speed"} & set(sig.name.lower().replace("_", " ").split())
    if words or unit in ("rpm", "Hz", "rad/s"):
        if unit == "Hz":
            t *= 60.0
        elif unit == "rad/s":
            t *= 60.0 / (2.0 * math.pi)
        return t, "rpm"
    return t, "pulse"
