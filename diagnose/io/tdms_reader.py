"""NI TDMS recordings (npTDMS, optional: ``pip install 'gearspall[formats]'``).

What the file gives, per channel: the samples (scaled by npTDMS: DAQmx raw
data and ``NI_Scale`` properties applied), the sampling interval
``wf_increment`` [s] (fs = 1 / wf_increment, rounded to an integer only when
it differs from one by float noise: ``1.9999999999999998e-05`` s is 50 kHz),
the unit ``unit_string`` (or ``NI_UnitDescription``), the name. A channel
without ``wf_increment`` takes its rate from a strictly increasing time
channel of its group (``Time``, ``Zeit``, ...), else the file states no rate.
Channels are named by their TDMS name, or ``group/channel`` when two groups
hold the same name (SignalExpress writes every channel twice: all data and
decimated); either form selects them. Channels of different rates or lengths
are never stacked (a truncated file leaves the last segment short): pick them
with ``channels=``. Root, group and channel properties go to the metadata as
text.
"""

from __future__ import annotations

import contextlib
import logging
import warnings
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from diagnose.io.binary import Signal, assemble, library, library_errors, rounded_rate
from diagnose.io.checks import check_sampling
from diagnose.io.csv_columns import is_time_name
from diagnose.io.files import regular_file
from diagnose.io.recording import Recording, RecordingWarning, fail

__all__ = ["read_tdms_recording"]


class _Collect(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


@contextlib.contextmanager
def _library_log(path: Path) -> Iterator[None]:
    """Turn npTDMS's logged warnings (a truncated file) into RecordingWarnings."""
    handler = _Collect()
    loggers = [
        lg
        for name, lg in logging.root.manager.loggerDict.items()
        if name.split(".")[0] == "nptdms" and isinstance(lg, logging.Logger)
    ]  # npTDMS gives each module's logger its own console handler
    saved = [(lg, lg.handlers[:], lg.propagate) for lg in loggers]
    for lg in loggers:
        lg.handlers = [handler]
        lg.propagate = False
    try:
        yield
    finally:
        for lg, handlers, propagate in saved:
            lg.handlers = handlers
            lg.propagate = propagate
    for message in dict.fromkeys(handler.messages):
        line = " ".join(message.split())
        warnings.warn(
            f"{path.name}: npTDMS: {line} (the file looks truncated or damaged)",
            RecordingWarning,
            stacklevel=4,
        )


def _text(value: Any) -> str:
    return str(value)


def read_tdms_recording(
    path: str | Path,
    *,
    fs: float | None = None,
    channels: str | int | Sequence[str | int] | None = None,
    tach: str | int | None = None,
    units: str | Sequence[str] | Mapping[str, str] | None = None,
) -> Recording:
    """Read a TDMS file into a Recording (fs from ``wf_increment``).

    Parameters and result as :func:`diagnose.io.read_recording`.
    """
    path = Path(path)
    regular_file(path)
    nptdms = library(path, "nptdms", "TDMS", "npTDMS")
    with _library_log(path), library_errors(path, "TDMS"):
        tdms = nptdms.TdmsFile.read(path)
        meta = {str(k): _text(v) for k, v in tdms.properties.items()}
        found = [
            (g.name, c, np.asarray(c[:])) for g in tdms.groups() for c in g.channels()
        ]
    numeric = [
        (g, c, x)
        for g, c, x in found
        if x.ndim == 1 and x.size and x.dtype.kind in "iuf"
    ]
    names = [c.name for _, c, _ in numeric]
    signals: list[Signal] = []
    for group, ch, x in numeric:
        full = f"{group}/{ch.name}"
        props = ch.properties
        for key, value in props.items():
            meta[f"{full}.{key}"] = _text(value)
        if _is_time_channel(ch.name, x, props):
            continue
        inc = props.get("wf_increment")
        rate, where = None, ""
        if inc is not None:
            try:
                inc = float(inc)
            except (TypeError, ValueError):
                fail(
                    path, "", f"channel {full!r}: wf_increment {inc!r} is not a number"
                )
            if not inc > 0:
                fail(path, "", f"channel {full!r}: wf_increment {inc!r} s is not > 0")
            rate = rounded_rate(1.0 / inc)
            where = f"TDMS {full!r} wf_increment {inc!r} s"
        else:
            rate, where = _time_channel_fs(path, group, numeric, x.size)
        unit = props.get("unit_string", props.get("NI_UnitDescription"))
        signals.append(
            Signal(
                name=full if names.count(ch.name) > 1 else ch.name,
                data=x.astype(np.float64),
                unit=str(unit) if unit not in (None, "") else None,
                fs=rate,
                fs_source=where,
                aliases=(full, ch.name),
                place=f"channel {full!r}",
            )
        )
    if not signals:
        fail(path, "", "no numeric channels with data in the file")
    return assemble(
        path,
        signals,
        fs=fs,
        channels=channels,
        tach=tach,
        units=units,
        metadata=meta,
        no_fs="no channel property wf_increment and no time channel",
    )


def _is_time_channel(name: str, x: np.ndarray, props: Mapping[str, Any]) -> bool:
    return "wf_increment" not in props and is_time_name(name) and x.size > 1


def _time_channel_fs(
    path: Path, group: str, numeric: list[tuple[str, Any, np.ndarray]], n: int
) -> tuple[float | None, str]:
    """Return fs from a strictly increasing time channel of ``group`` [s], if any."""
    for g, c, t in numeric:
        if g == group and _is_time_channel(c.name, t, c.properties) and t.size == n:
            rate, _ = check_sampling(
                t.astype(np.float64),
                source=path,
                cell=lambda i, c=c, g=g: f"channel '{g}/{c.name}' sample {i}",
                row=lambda i: f"sample {i}",
            )
            return rate, f"TDMS time channel '{g}/{c.name}'"
    return None, ""
