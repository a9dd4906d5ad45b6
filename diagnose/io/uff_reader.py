"""UFF / UNV dataset 58 recordings (pyuff; ``pip install 'gearspall[formats]'``).

Each time-response set (dataset 58 or 58b, function type 1) is one channel:
its samples, its name (Record 1 ``id1``, else ``node<rsp_node>:<rsp_dir>``),
its unit (Record 9 ``ordinate_axis_units_lab``; ``NONE`` is no unit). Its
sampling interval is Record 7's ``abscissa_inc`` when the abscissa is evenly
spaced (``abscissa_spacing`` 1) and is time (``abscissa_spec_data_type`` 17,
or axis unit ``s``/``ms``); a set without that states no rate.

**Precision**: Record 7 prints the increment as ``E13.5``, six significant
digits: 25 600 Hz survives (``3.90625E-05``), 51 200 Hz does not
(``1.95313E-05`` s is 51 199.87 Hz). The increment is compared with a
tolerance of half its last printed digit: an exact integer 1/dt is taken as
written, else the one integer rate the six digits allow (51 200, 48 000),
else 1/dt; ``fs_source`` says which. ASCII (58) data are printed with 11-12
significant digits, so they read back to about 1e-11 relative; 58b data are
binary and exact. Sets that disagree in increment or length are not stacked.
"""

from __future__ import annotations

import contextlib
import io
import math
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from diagnose.io.binary import Signal, assemble, library, library_errors
from diagnose.io.files import regular_file
from diagnose.io.rates import rate_from_interval
from diagnose.io.recording import Recording, fail

__all__ = ["read_uff_recording"]

_TIME_TYPE = 17  # abscissa_spec_data_type: time
_TIME_UNITS = {"s": 1.0, "sec": 1.0, "ms": 1e-3}


def _label(value: Any) -> str:
    text = str(value).strip() if value is not None else ""
    return "" if text.upper() == "NONE" else text


def _set_fs(s: Mapping[str, Any], where: str) -> tuple[float | None, str]:
    """Return fs [Hz] from Record 7's increment, to the precision it is printed with."""
    inc = float(s.get("abscissa_inc", 0.0) or 0.0)
    unit = _label(s.get("abscissa_axis_units_lab", "")).lower()
    is_time = s.get("abscissa_spec_data_type") == _TIME_TYPE or unit in _TIME_UNITS
    if s.get("abscissa_spacing") != 1 or not (inc > 0 and math.isfinite(inc)):
        return None, ""
    if not is_time:
        return None, ""
    scale = _TIME_UNITS.get(unit, 1.0)
    printed = f"{inc:.5e}"  # E13.5: six significant digits
    exponent = int(printed.split("e")[1])
    half = 0.5 * 10.0 ** (exponent - 5) * scale
    rate = rate_from_interval(inc * scale, half, printed)
    note = f" ({rate.note})" if rate.note else ""
    return rate.hz, f"UFF {where} abscissa_inc {printed} {unit or 's'}{note}"


def read_uff_recording(
    path: str | Path,
    *,
    fs: float | None = None,
    channels: str | int | Sequence[str | int] | None = None,
    tach: str | int | None = None,
    units: str | Sequence[str] | Mapping[str, str] | None = None,
) -> Recording:
    """Read the dataset-58 time responses of a UFF/UNV file into a Recording.

    Parameters and result as :func:`diagnose.io.read_recording`.
    """
    path = Path(path)
    regular_file(path)
    pyuff = library(path, "pyuff", "UFF", "pyuff")
    with (
        library_errors(path, "UFF"),
        warnings.catch_warnings(),
        contextlib.redirect_stdout(io.StringIO()),  # pyuff prints as it reads
    ):
        warnings.simplefilter("ignore")
        sets = pyuff.UFF(str(path)).read_sets()
    if isinstance(sets, dict):
        sets = [sets]
    times = [
        (k, s)
        for k, s in enumerate(sets, 1)
        if s.get("type") == 58 and s.get("func_type") == 1
    ]
    if not times:
        kinds = sorted({str(s.get("type")) for s in sets}) or ["none"]
        fail(
            path,
            "",
            "no time-response sets (dataset 58, function type 1); sets: "
            + ", ".join(kinds),
        )
    labels = [_label(s.get("id1")) for _, s in times]
    meta: dict[str, str] = {}
    signals: list[Signal] = []
    for (k, s), label in zip(times, labels, strict=True):
        node = f"node{s.get('rsp_node', '?')}:{s.get('rsp_dir', '?')}"
        name = label if label and labels.count(label) == 1 else node
        if name in (sig.name for sig in signals):
            name = f"set{k}"
        data = np.asarray(s.get("data"))
        if data.ndim != 1 or data.dtype.kind not in "iuf":
            fail(
                path,
                f"set {k} {name!r}",
                f"data of type {data.dtype} is not a real time signal",
            )
        rate, where = _set_fs(s, f"set {k} {name!r}")
        for key in ("id1", "id2", "id3", "id4", "id5"):
            if _label(s.get(key)):
                meta[f"set{k}.{key}"] = _label(s.get(key))
        signals.append(
            Signal(
                name,
                data.astype(np.float64),
                _label(s.get("ordinate_axis_units_lab")) or None,
                fs=rate,
                fs_source=where,
                aliases=(node, f"set{k}"),
                place=f"set {k} {name!r}",
            )
        )
    return assemble(
        path,
        signals,
        fs=fs,
        channels=channels,
        tach=tach,
        units=units,
        metadata=meta,
        no_fs="no set has an evenly spaced time abscissa with an increment > 0",
    )
