"""MATLAB ``.mat`` recordings: v4/v5/v7 (``scipy.io``), v7.3 (HDF5 inside, h5py).

MAT files have no standard for vibration data; what is read from them:

* **signals**: every real numeric variable with more than one element. A
  vector (1 x N or N x 1) is one channel named after its variable; a matrix
  is several channels along its short axis when that axis has at most 64
  entries (named from a ``labels``/``channels``/``channel_names`` cell array,
  else ``var[k]``; the orientation is stated in the metadata), and refused
  when both axes are longer. Fields of a 1 x 1 struct read as ``struct.field``.
* **fs**: a scalar variable from a fixed list of names (``fs``, ``Fs``,
  ``sr``, ``srate``, ``sample_rate``, ``SampleRate``, ``sampling_frequency``,
  ...), or an interval (``dt``, ``Ts``, ``isi`` with ``isi_units``,
  ``sample_interval``, ...), or a strictly increasing time vector (``t``,
  ``time``, ``tt``, ``time_s``, ``x_values``: exact names only, CWRU's
  ``X097_DE_time`` is a signal). Never guessed: without any, the file is
  refused unless the caller gives fs.
* **units**: a ``units``/``unit`` variable (one for all or one per channel).

Before scipy's compiled v5 reader sees a file, its element tags are checked
(:mod:`diagnose.io.mat_structure`): a damaged tag crashed the process.
Traps handled: a variable stored twice (a writer reserved it full of zeros
and appended the real one; ``loadmat`` keeps the last copy): all copies are
read, all-zero copies are dropped with a RecordingWarning naming them, and two
different non-zero copies are refused. v7.3 arrays come back transposed from
HDF5 (MATLAB is column-major) and are turned back; ``char`` variables are
UTF-16 code units; cell arrays are references into ``#refs#``.
"""

from __future__ import annotations

import io
import math
import mmap
import os
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from diagnose.io.binary import Signal, assemble, library, library_errors, rounded_rate
from diagnose.io.checks import check_sampling
from diagnose.io.files import regular_file
from diagnose.io.mat_structure import check_mat5
from diagnose.io.rates import RateError, parse_interval, parse_rate
from diagnose.io.recording import Recording, RecordingWarning, fail

__all__ = ["read_mat_recording"]

_FS_NAMES = frozenset(
    {
        "fs",
        "sr",
        "srate",
        "samplerate",
        "sample_rate",
        "sample_rate_hz",
        "samplingrate",
        "sampling_rate",
        "samplingfrequency",
        "sampling_frequency",
        "fsamp",
        "samplefreq",
        "fs_hz",
    }
)
_INTERVAL_NAMES = frozenset(
    {
        "dt",
        "ts",
        "isi",
        "delta_x",
        "sample_interval",
        "sampling_interval",
        "x_increment",
    }
)
_TIME_NAMES = frozenset({"t", "time", "tt", "time_s", "x_values"})
_UNIT_NAMES = frozenset({"units", "unit"})
_LABEL_NAMES = frozenset({"labels", "channels", "channel_names", "names"})
_ISI_UNITS = {"s": 1.0, "sec": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6}
_MAX_CHANNELS = 64  # a matrix axis this short holds channels, not samples
_NUMERIC_CLASSES = frozenset(
    {"double", "single", "int8", "int16", "int32", "int64"}
    | {"uint8", "uint16", "uint32", "uint64"}
)


def read_mat_recording(
    path: str | Path,
    *,
    fs: float | None = None,
    channels: str | int | Sequence[str | int] | None = None,
    tach: str | int | None = None,
    units: str | Sequence[str] | Mapping[str, str] | None = None,
) -> Recording:
    """Read a MATLAB .mat file (v4 to v7.3) into a Recording.

    Parameters and result as :func:`diagnose.io.read_recording`.
    """
    from scipy.io.matlab import matfile_version

    path = Path(path)
    regular_file(path)
    with library_errors(path, "MAT"), open(path, "rb") as fh:
        major, _ = matfile_version(fh)
    variables = _read_v73(path) if major == 2 else _read_v5(path, major)
    return _recording(path, variables, fs=fs, channels=channels, tach=tach, units=units)


# --------------------------------------------------------------------------
# reading the variables


def _flatten(variables: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, value in variables.items():
        if name.startswith("__"):
            continue
        if isinstance(value, dict):
            for field, v in value.items():
                if not isinstance(v, dict):
                    out[f"{name}.{field}"] = v
        else:
            out[name] = value
    return out


def _read_v5(path: Path, major: int) -> dict[str, Any]:
    from scipy.io import loadmat
    from scipy.io.matlab import MatReadWarning

    if major == 1:  # v5/v7: scipy's compiled reader trusts the element tags
        with open(path, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size < 128:
                fail(path, "", f"a MAT v5 header is 128 bytes, the file has {size}")
            with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
                check_mat5(path, data)
    with library_errors(path, "MAT"), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MatReadWarning)
        variables = loadmat(path, simplify_cells=True)
    if any("Duplicate variable name" in str(w.message) for w in caught):
        return _flatten(_every_copy(path))
    return _flatten(variables)


def _is_zero(value: Any) -> bool:
    try:
        arr = np.asarray(value)
        return arr.dtype.kind in "iuf" and arr.size > 0 and not arr.any()
    except (TypeError, ValueError):
        return False


def _same(a: Any, b: Any) -> bool:
    try:
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))
    except (TypeError, ValueError):
        return a == b


def _every_copy(path: Path) -> dict[str, Any]:
    """Read every copy of every variable; keep the one non-zero copy of each."""
    from scipy.io import loadmat
    from scipy.io.matlab import varmats_from_mat

    copies: dict[str, list[Any]] = {}
    with library_errors(path, "MAT"), open(path, "rb") as fh:
        for name, stream in varmats_from_mat(fh):
            value = loadmat(io.BytesIO(stream.getvalue()), simplify_cells=True)[name]
            copies.setdefault(name, []).append(value)
    out: dict[str, Any] = {}
    for name, values in copies.items():
        if len(values) == 1:
            out[name] = values[0]
            continue
        keep = [v for v in values if not _is_zero(v)]
        dropped = len(values) - len(keep)
        if dropped and keep:
            warnings.warn(
                f"{path.name}: variable {name!r} is stored {len(values)} times; "
                f"{dropped} all-zero copy(ies) dropped",
                RecordingWarning,
                stacklevel=5,
            )
        if len(keep) > 1 and not all(_same(keep[0], v) for v in keep[1:]):
            fail(
                path,
                f"variable {name!r}",
                f"stored {len(values)} times with different contents; cannot tell "
                "which copy is the recording",
            )
        out[name] = keep[0] if keep else values[-1]
    return out


def _read_v73(path: Path) -> dict[str, Any]:
    h5py = library(path, "h5py", "MATLAB v7.3", "h5py")
    out: dict[str, Any] = {}
    with library_errors(path, "MAT v7.3"), h5py.File(path, "r") as f:
        for name, obj in f.items():
            if name.startswith("#"):
                continue
            if isinstance(obj, h5py.Group):
                for field, sub in obj.items():
                    if isinstance(sub, h5py.Dataset):
                        value = _v73_value(f, sub, h5py)
                        if value is not None:
                            out[f"{name}.{field}"] = value
            elif isinstance(obj, h5py.Dataset):
                value = _v73_value(f, obj, h5py)
                if value is not None:
                    out[name] = value
    return out


def _attr_text(value: Any) -> str:
    return value.decode("ascii", "replace") if isinstance(value, bytes) else str(value)


def _v73_value(f: Any, ds: Any, h5py: Any) -> Any:
    """Return a v7.3 dataset as loadmat would: squeezed, in MATLAB's orientation."""
    cls = _attr_text(ds.attrs.get("MATLAB_class", b""))
    if "MATLAB_empty" in ds.attrs:
        return None
    if cls == "char":
        codes = np.asarray(ds[()]).T.ravel()
        return "".join(map(chr, codes.astype(np.int64)))
    if cls == "cell":
        refs = np.asarray(ds[()]).T.ravel()
        return [_v73_value(f, f[r], h5py) for r in refs]
    if cls not in _NUMERIC_CLASSES or ds.dtype.kind not in "iuf":
        return None  # logical, complex (compound), function handles, objects
    arr = np.asarray(ds[()]).T  # HDF5 holds MATLAB's column-major array reversed
    if arr.size == 1:
        return float(arr.ravel()[0])
    return np.squeeze(arr)


# --------------------------------------------------------------------------
# from variables to a Recording


def _scalar(value: Any) -> float | None:
    if isinstance(value, bool | np.bool_):
        return None
    if isinstance(value, int | float | np.integer | np.floating):
        return float(value)
    arr = np.asarray(value) if isinstance(value, np.ndarray) else None
    if arr is not None and arr.size == 1 and arr.dtype.kind in "iuf":
        return float(arr.ravel()[0])
    return None


def _strings(value: Any) -> list[str] | None:
    if isinstance(value, str):
        return [value]
    if isinstance(value, list | tuple | np.ndarray) and all(
        isinstance(v, str) for v in np.asarray(value, dtype=object).ravel()
    ):
        return [str(v) for v in np.asarray(value, dtype=object).ravel()]
    return None


def _stated_fs(path: Path, variables: Mapping[str, Any]) -> tuple[float, str] | None:
    """Return fs [Hz] from a rate or interval variable; all of them must agree."""
    found: list[tuple[float, str]] = []
    lower = {k.lower(): k for k in variables}
    for key, name in lower.items():
        is_rate, is_interval = key in _FS_NAMES, key in _INTERVAL_NAMES
        if not (is_rate or is_interval):
            continue
        value = variables[name]
        where = f"MAT variable {name!r}"
        try:
            if isinstance(value, str):
                parse = parse_rate if is_rate else parse_interval
                hz = parse(value, decimal=".").hz
            else:
                v = _scalar(value)
                if v is None:
                    continue  # not a scalar: not a rate
                if is_interval:
                    scale = 1.0
                    if key == "isi":
                        unit = variables.get(lower.get("isi_units", ""), "ms")
                        scale = _ISI_UNITS.get(str(unit).strip(), math.nan)
                    hz = rounded_rate(1.0 / (v * scale)) if v > 0 else math.nan
                else:
                    hz = v
        except RateError as exc:
            fail(path, where, str(exc))
        if not (math.isfinite(hz) and hz > 0):
            fail(path, where, f"{value!r} is not a sampling rate (> 0 Hz)")
        found.append((hz, where))
    if not found:
        return None
    for hz, where in found[1:]:
        if abs(hz / found[0][0] - 1.0) > 0.01:
            fail(
                path,
                "",
                f"{found[0][1]} gives {found[0][0]:g} Hz but {where} gives {hz:g} Hz",
            )
    return found[0]


def _time_fs(path: Path, variables: Mapping[str, Any]) -> tuple[float, str] | None:
    for name, value in variables.items():
        if name.lower() not in _TIME_NAMES or not isinstance(value, np.ndarray):
            continue
        if value.ndim != 1 or value.size < 2 or value.dtype.kind not in "iuf":
            continue
        rate, _ = check_sampling(
            value.astype(np.float64),
            source=path,
            cell=lambda i, name=name: f"variable {name!r}, element {i + 1}",
            row=lambda i: f"element {i + 1}",
        )
        return rate, f"MAT time vector {name!r}"
    return None


def _recording(
    path: Path,
    variables: dict[str, Any],
    *,
    fs: float | None,
    channels: str | int | Sequence[str | int] | None,
    tach: str | int | None,
    units: str | Sequence[str] | Mapping[str, str] | None,
) -> Recording:
    skip = _FS_NAMES | _INTERVAL_NAMES | _TIME_NAMES | _UNIT_NAMES | _LABEL_NAMES
    labels = next(
        (_strings(v) for k, v in variables.items() if k.lower() in _LABEL_NAMES), None
    )
    unit_list = next(
        (_strings(v) for k, v in variables.items() if k.lower() in _UNIT_NAMES), None
    )
    meta: dict[str, str] = {}
    signals: list[Signal] = []
    for name, value in variables.items():
        if name.lower() in skip or name.lower() == "isi_units":
            meta[name] = (
                str(value)
                if _scalar(value) is not None or isinstance(value, str)
                else meta.get(name, "")
            )
            continue
        if (
            not isinstance(value, np.ndarray)
            or value.dtype.kind not in "iuf"
            or value.size < 2
        ):
            if isinstance(value, str) or _scalar(value) is not None:
                meta[name] = str(value)
            continue
        signals.extend(_signals_of(path, name, value, labels, meta))
    meta = {k: v for k, v in meta.items() if v}
    if unit_list is not None and signals:
        if len(unit_list) == 1:
            unit_list = unit_list * len(signals)
        if len(unit_list) == len(signals):
            signals = [
                Signal(s.name, s.data, u or None, aliases=s.aliases, place=s.place)
                for s, u in zip(signals, unit_list, strict=True)
            ]
    stated = _stated_fs(path, variables)
    signals = [
        Signal(
            s.name,
            s.data,
            s.unit,
            fs=None if stated is None else stated[0],
            fs_source="" if stated is None else stated[1],
            aliases=s.aliases,
            place=s.place,
        )
        for s in signals
    ]
    return assemble(
        path,
        signals,
        fs=fs,
        channels=channels,
        tach=tach,
        units=units,
        metadata=meta,
        no_fs="no fs/dt variable and no time vector in the MAT file",
        time_fs=_time_fs(path, variables),
    )


def _signals_of(
    path: Path,
    name: str,
    value: np.ndarray,
    labels: list[str] | None,
    meta: dict[str, str],
) -> list[Signal]:
    """Return the channels of one numeric variable: a vector, or a matrix."""
    arr = np.squeeze(value)
    if arr.ndim == 1:
        return [Signal(name, arr.astype(np.float64), None, place=f"variable {name!r}")]
    if arr.ndim != 2:
        return []  # images, cubes: not a recording
    rows, cols = arr.shape
    if min(rows, cols) > _MAX_CHANNELS or rows == cols:
        fail(
            path,
            f"variable {name!r}",
            f"a {rows} x {cols} matrix: cannot tell its channels from its samples; "
            "save one vector per channel",
        )
    axis = 0 if rows < cols else 1
    chans = arr if axis == 0 else arr.T
    n = chans.shape[0]
    meta[f"{name}.layout"] = (
        f"{rows} x {cols}: {n} channels along {'rows' if axis == 0 else 'columns'}"
    )
    names = labels if labels is not None and len(labels) == n else None
    return [
        Signal(
            names[k] if names else f"{name}[{k}]",
            np.ascontiguousarray(chans[k], dtype=np.float64),
            None,
            aliases=(f"{name}[{k}]",),
            place=f"variable {name!r} channel {k}",
        )
        for k in range(n)
    ]
