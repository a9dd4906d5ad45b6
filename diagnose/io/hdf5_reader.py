"""HDF5 recordings (h5py, optional: ``pip install 'gearspall[formats]'``).

HDF5 has no standard layout for vibration data; the layouts read:

* one 2-D dataset, channels along its short axis (at most 64 entries; both
  axes longer is refused), names from an attribute ``channel_names`` /
  ``channels`` / ``names`` / ``labels``, units from ``units`` (one per channel
  or one for all);
* one 1-D dataset per channel (in a group or at the root), units from each
  dataset's ``units`` / ``unit`` / ``unit_string``. **Channel order**: an
  attribute on the group listing the names decides; else the group's
  creation order when the file tracks it, else (HDF5's default) the names
  sorted: the metadata says which.

fs comes from the first attribute of a fixed list, on the dataset and then
on each group up to the root: rates ``sample_rate_hz``, ``sample_rate``,
``sampling_rate``, ``samplerate``, ``fs``, ``sampling_frequency``, ...;
intervals ``dt``, ``wf_increment``, ``sample_interval``, ``delta_t``,
``time_increment`` [s]; numbers, or text read strictly
(:mod:`diagnose.io.rates`). Else from a time dimension scale attached to the
samples axis (netCDF/CF style, ``units`` ``s`` or ``ms``). Else the file
states no rate and is refused unless the caller gives fs. Dimension scales
are never channels. More than one 2-D dataset, or 2-D and 1-D ones mixed:
pick with ``channels=`` (dataset paths, e.g. ``"/raw/acc"``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from diagnose.io.binary import Signal, assemble, library, library_errors, rounded_rate
from diagnose.io.checks import check_sampling
from diagnose.io.files import regular_file
from diagnose.io.rates import RateError, parse_interval, parse_rate
from diagnose.io.recording import Recording, fail

__all__ = ["read_hdf5_recording"]

_RATE_ATTRS = (
    "sample_rate_hz",
    "sample_rate",
    "sampling_rate",
    "samplerate",
    "fs",
    "fs_hz",
    "sampling_frequency",
    "sample_frequency",
)
_INTERVAL_ATTRS = ("dt", "wf_increment", "sample_interval", "delta_t", "time_increment")
_NAME_ATTRS = ("channel_names", "channels", "names", "labels")
_UNIT_ATTRS = ("units", "unit", "unit_string")
_TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6}
_MAX_CHANNELS = 64


def _text(value: Any) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.dtype.kind in "OSU":
        return ", ".join(_text(v) for v in value.ravel())
    return str(value)


def _texts(value: Any) -> list[str] | None:
    if isinstance(value, str | bytes):
        return [_text(value)]
    if isinstance(value, np.ndarray | list | tuple):
        flat = np.asarray(value, dtype=object).ravel()
        if all(isinstance(v, str | bytes) for v in flat):
            return [_text(v) for v in flat]
    return None


def _attr(obj: Any, names: Sequence[str]) -> tuple[str, Any] | None:
    lower = {k.lower(): k for k in obj.attrs}
    for n in names:
        if n in lower:
            return lower[n], obj.attrs[lower[n]]
    return None


def _attr_fs(path: Path, ds: Any) -> tuple[float, str] | None:
    """Return fs [Hz] from an attribute of the dataset or, nearest first, its groups."""
    obj = ds
    while True:
        for names, kind in ((_RATE_ATTRS, "rate"), (_INTERVAL_ATTRS, "interval")):
            hit = _attr(obj, names)
            if hit is None:
                continue
            key, value = hit
            where = f"HDF5 {obj.name}@{key}"
            try:
                if isinstance(value, str | bytes):
                    parse = parse_rate if kind == "rate" else parse_interval
                    return parse(_text(value), decimal=".").hz, where
                v = float(np.asarray(value).ravel()[0])
            except (RateError, ValueError, TypeError, IndexError) as exc:
                fail(path, f"attribute {obj.name}@{key}", f"not a rate: {exc}")
            if not v > 0:
                fail(path, f"attribute {obj.name}@{key}", f"{value!r} is not > 0")
            return (v if kind == "rate" else rounded_rate(1.0 / v)), where
        if obj.name == "/":
            return None
        obj = obj.parent


def _scale_fs(path: Path, ds: Any, axis: int) -> tuple[float, str] | None:
    """Return fs [Hz] from a time dimension scale attached to the samples axis."""
    for scale in ds.dims[axis].values():
        unit = _text(scale.attrs.get("units", "s")).strip()
        if scale.ndim != 1 or unit not in _TIME_UNITS or scale.size < 2:
            continue
        t = np.asarray(scale[()], dtype=np.float64) * _TIME_UNITS[unit]
        rate, _ = check_sampling(
            t,
            source=path,
            cell=lambda i, name=scale.name: f"dimension scale {name} element {i}",
            row=lambda i: f"element {i}",
        )
        return rate, f"HDF5 dimension scale {scale.name}"
    return None


def read_hdf5_recording(
    path: str | Path,
    *,
    fs: float | None = None,
    channels: str | int | Sequence[str | int] | None = None,
    tach: str | int | None = None,
    units: str | Sequence[str] | Mapping[str, str] | None = None,
) -> Recording:
    """Read an HDF5 file into a Recording (fs from attributes or a time scale).

    Parameters and result as :func:`diagnose.io.read_recording`; ``channels``
    may also name datasets by path.
    """
    path = Path(path)
    regular_file(path)
    h5py = library(path, "h5py", "HDF5", "h5py")
    with library_errors(path, "HDF5"), h5py.File(path, "r") as f:
        meta = {f"/@{k}": _text(v) for k, v in f.attrs.items()}
        datasets = _numeric_datasets(f, h5py)
        wanted = _wanted(path, datasets, channels)
        signals: list[Signal] = []
        time_fs = None
        for ds in wanted:
            for k, v in ds.attrs.items():
                if not k.startswith(("DIMENSION_LIST", "REFERENCE_LIST", "CLASS")):
                    meta[f"{ds.name}@{k}"] = _text(v)
            new, time_fs = _signals_of(path, ds, time_fs)
            signals.extend(new)
        if len(wanted) > 1:
            meta["channel_order"] = _order(wanted[0].parent, h5py)
    by_path = channels is not None and any(
        isinstance(c, str) and c.startswith("/")
        for c in ([channels] if isinstance(channels, str | int) else channels)
    )
    return assemble(
        path,
        signals,
        fs=fs,
        channels=None if by_path else channels,
        tach=tach,
        units=units,
        metadata=meta,
        no_fs="no fs/dt attribute on the dataset or its groups and no time scale",
        time_fs=time_fs,
    )


def _numeric_datasets(f: Any, h5py: Any) -> list[Any]:
    found: list[Any] = []

    def visit(name: str, obj: Any) -> None:
        if (
            isinstance(obj, h5py.Dataset)
            and obj.dtype.kind in "iuf"
            and obj.ndim in (1, 2)
            and obj.size > 1
            and not obj.is_scale
        ):
            found.append(obj)

    f.visititems(visit)
    return found


def _wanted(
    path: Path, datasets: list[Any], channels: str | int | Sequence[str | int] | None
) -> list[Any]:
    """Return the datasets to read: those named by path, else the one layout."""
    keys = (
        []
        if channels is None
        else ([channels] if isinstance(channels, str | int) else list(channels))
    )
    by_path = [k for k in keys if isinstance(k, str) and k.startswith("/")]
    listing = ", ".join(d.name for d in datasets) or "none"
    if by_path:
        named = {d.name: d for d in datasets}
        missing = [k for k in by_path if k not in named]
        if missing:
            fail(path, "", f"no numeric dataset {missing[0]!r}; datasets are {listing}")
        return [named[k] for k in by_path]
    if not datasets:
        fail(path, "", "no numeric 1-D or 2-D datasets in the file")
    matrices = [d for d in datasets if d.ndim == 2]
    if len(matrices) > 1 or (matrices and len(matrices) < len(datasets)):
        fail(
            path,
            "",
            f"several layouts of data ({listing}); pick datasets by path with "
            "channels=['/group/name', ...]",
        )
    if matrices:
        return matrices
    groups = {d.parent.name for d in datasets}
    if len(groups) > 1:
        fail(
            path,
            "",
            f"channels in several groups ({', '.join(sorted(groups))}); pick "
            "datasets by path with channels=",
        )
    return _ordered(datasets)


def _ordered(datasets: list[Any]) -> list[Any]:
    parent = datasets[0].parent
    hit = _attr(parent, _NAME_ATTRS)
    order = _texts(hit[1]) if hit is not None else None
    names = [d.name.rsplit("/", 1)[-1] for d in datasets]
    if order is None or sorted(order) != sorted(names):
        order = list(parent.keys())  # creation order if tracked, else by name
    rank = {n: k for k, n in enumerate(order)}
    return sorted(datasets, key=lambda d: rank[d.name.rsplit("/", 1)[-1]])


def _order(group: Any, h5py: Any) -> str:
    if _attr(group, _NAME_ATTRS) is not None:
        return f"as listed by the attribute of {group.name}"
    tracked = group.id.get_create_plist().get_link_creation_order()
    return (
        "creation order" if tracked else "sorted by name (creation order not tracked)"
    )


def _signals_of(
    path: Path, ds: Any, time_fs: tuple[float, str] | None
) -> tuple[list[Signal], tuple[float, str] | None]:
    arr = np.asarray(ds[()])
    if arr.ndim == 2:
        rows, cols = arr.shape
        if min(rows, cols) > _MAX_CHANNELS or rows == cols:
            fail(
                path,
                f"dataset {ds.name}",
                f"a {rows} x {cols} array: cannot tell its channels from its samples",
            )
        axis = 1 if rows < cols else 0  # the samples axis
        chans = arr if axis == 1 else arr.T
    else:
        axis, chans = 0, arr[np.newaxis]
    stated = _attr_fs(path, ds)
    scale = _scale_fs(path, ds, axis)
    if scale is not None:
        time_fs = scale
    hit = _attr(ds, _NAME_ATTRS)
    names = _texts(hit[1]) if hit is not None and arr.ndim == 2 else None
    hit = _attr(ds, _UNIT_ATTRS)
    unit_list = _texts(hit[1]) if hit is not None else None
    n = chans.shape[0]
    if unit_list is not None and len(unit_list) == 1:
        unit_list = unit_list * n
    base = ds.name.rsplit("/", 1)[-1]
    out = []
    for k in range(n):
        name = (
            names[k]
            if names is not None and len(names) == n
            else (base if n == 1 else f"{base}[{k}]")
        )
        out.append(
            Signal(
                name,
                np.ascontiguousarray(chans[k], dtype=np.float64),
                unit_list[k] if unit_list is not None and len(unit_list) == n else None,
                fs=None if stated is None else stated[0],
                fs_source="" if stated is None else stated[1],
                aliases=(ds.name if n == 1 else f"{ds.name}[{k}]", f"{base}[{k}]"),
                place=f"dataset {ds.name}" + ("" if n == 1 else f" channel {k}"),
            )
        )
    return out, time_fs
