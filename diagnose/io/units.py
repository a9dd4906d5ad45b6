"""Units of recorded channels: their spellings, ``name [unit]`` headers, conversion.

Acceleration is converted between g and m/s^2 with the standard acceleration
of gravity, and from a voltage (mV or V) with the sensor sensitivity in mV/g.
Spellings are normalised to one form each (``m/s2`` and ``m/s²`` read as
``m/s^2``); a header cell ``acc (g)`` or ``acc [g]`` names channel ``acc`` in
``g``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from diagnose.io.recording import fail

__all__ = [
    "STANDARD_GRAVITY",
    "TIME_SCALE",
    "UNIT_ALIASES",
    "UNIT_WORDS",
    "acceleration_scale",
    "convert_units",
    "is_unit_cell",
    "normalise_unit",
    "split_name_unit",
    "target_units",
]

STANDARD_GRAVITY = 9.80665
"""Standard acceleration of gravity g_n [m/s^2] (CGPM 1901), used for g <-> m/s^2."""

_HEADER_UNIT = re.compile(
    r"(?P<name>.*?)\s*(?:\[(?P<u1>[^\]]*)\]|\((?P<u2>[^)]*)\))\s*"
)

#: Spellings of a unit (lower case) -> its normal form.
UNIT_ALIASES = {
    "g": "g",
    "gn": "g",
    "g0": "g",
    "m/s^2": "m/s^2",
    "m/s2": "m/s^2",
    "m/s²": "m/s^2",
    "m/s/s": "m/s^2",
    "m/s**2": "m/s^2",
    "m s^-2": "m/s^2",
    "m*s^-2": "m/s^2",
    "m·s^-2": "m/s^2",
    "m/sec^2": "m/s^2",
    "m/sec2": "m/s^2",
    "mv": "mV",
    "v": "V",
    "s": "s",
    "sec": "s",
    "secs": "s",
    "second": "s",
    "seconds": "s",
    # seconds in the languages of DAQ software (Cyrillic "с" is not Latin "c")
    "sek": "s",
    "sek.": "s",
    "sekunde": "s",
    "sekunden": "s",
    "seconde": "s",
    "secondes": "s",
    "seg": "s",
    "segundo": "s",
    "segundos": "s",
    "secondo": "s",
    "secondi": "s",
    "sekunda": "s",
    "sekundy": "s",
    "sekund": "s",
    "sekunder": "s",
    "sn": "s",
    "saniye": "s",
    "с": "s",
    "сек": "s",
    "секунда": "s",
    "秒": "s",
    "초": "s",
    "ms": "ms",
    "msec": "ms",
    "us": "us",
    "µs": "us",
    "μs": "us",
    "ns": "ns",
    "rpm": "rpm",
    "r/min": "rpm",
    "rev/min": "rpm",
    "1/min": "rpm",
    "hz": "Hz",
    "rev/s": "Hz",
    "rad/s": "rad/s",
    "khz": "kHz",
    "n": "N",
    "m": "m",
    "mm": "mm",
}
#: Short tokens that may fill an extra unit row under the header.
UNIT_WORDS = frozenset(UNIT_ALIASES) | {
    "-",
    "1",
    "%",
    "mm/s",
    "m/s",
    "in/s",
    "ips",
    "um",
    "µm",
    "μm",
    "pa",
    "kpa",
    "n·m",
    "nm",
    "n*m",
    "°c",
    "degc",
    "deg",
    "rad",
    "counts",
    "v/v",
}
#: Seconds per time unit.
TIME_SCALE = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}


def normalise_unit(unit: str) -> str:
    """Return the normal spelling of a unit (``"m/s2"`` -> ``"m/s^2"``) or it as is."""
    u = unit.strip()
    return UNIT_ALIASES.get(u.lower().replace(" ", ""), UNIT_ALIASES.get(u.lower(), u))


def split_name_unit(cell: str) -> tuple[str, str | None]:
    """Split ``"acc (g)"`` or ``"acc [g]"`` into the name and the normalised unit."""
    cell = cell.strip().strip('"').strip()
    m = _HEADER_UNIT.fullmatch(cell)
    if m and (m["name"] or cell.startswith(("[", "("))):
        unit = m["u1"] if m["u1"] is not None else m["u2"]
        return m["name"].strip(), normalise_unit(unit or "") or None
    return cell, None


def is_unit_cell(cell: str) -> bool:
    """Whether a cell could sit in a unit row under a header (``[g]``, ``m/s^2``)."""
    c = cell.strip()
    if not c:
        return True
    if (c[0], c[-1]) in {("[", "]"), ("(", ")")}:
        return True
    return c.lower() in UNIT_WORDS or c.lower().replace(" ", "") in UNIT_WORDS


def acceleration_scale(unit: str, sensitivity: float | None) -> float | None:
    """Value of one ``unit`` in m/s^2; None if it is not an acceleration unit."""
    if unit == "m/s^2":
        return 1.0
    if unit == "g":
        return STANDARD_GRAVITY
    if unit in ("mV", "V") and sensitivity is not None:
        return (1e3 if unit == "V" else 1.0) * STANDARD_GRAVITY / sensitivity
    return None


def target_units(
    units: str | Sequence[str] | Mapping[str, str] | None, names: Sequence[str]
) -> list[str | None]:
    """Expand the caller's ``units`` (one, one per channel, or by name) per channel."""
    if units is None:
        return [None] * len(names)
    if isinstance(units, str):
        return [units] * len(names)
    if isinstance(units, Mapping):
        unknown = set(units) - set(names)
        if unknown:
            raise ValueError(
                f"units given for unknown channels {sorted(unknown)}; "
                f"channels are {', '.join(names)}"
            )
        return [units.get(n) for n in names]
    listed: list[str | None] = list(units)
    if len(listed) != len(names):
        raise ValueError(
            f"units has {len(listed)} entries for {len(names)} channels "
            f"({', '.join(names)})"
        )
    return listed


def convert_units(
    data: NDArray[np.float64],
    names: Sequence[str],
    stated: Sequence[str | None],
    targets: Sequence[str | None],
    *,
    sensitivity: float | None,
    source: str | Path,
) -> tuple[str, ...]:
    """Convert the rows of ``data`` in place from their stated to their target units.

    Parameters
    ----------
    data : ndarray, shape (n_channels, n_samples)
        Channel data in the ``stated`` units; overwritten.
    names : sequence of str
        Channel names, for messages.
    stated, targets : sequence of str or None
        Each channel's unit in the file (None: not stated) and the unit asked
        for (None: keep). A channel without a stated unit is only labelled.
    sensitivity : float or None
        Sensor sensitivity [mV/g], needed to convert to or from mV and V.
    source : str or Path
        The file, for messages.

    Returns
    -------
    tuple of str
        The unit of each channel after conversion (``""`` when unknown).
    """
    out: list[str] = []
    for k, (name, src, dst) in enumerate(zip(names, stated, targets, strict=True)):
        if dst is None or src is None:
            out.append(normalise_unit(dst) if dst is not None else (src or ""))
            continue  # nothing to convert: keep, or label an unstated unit
        dst = normalise_unit(dst)
        if dst == src:
            out.append(dst)
            continue
        if (src in ("mV", "V") or dst in ("mV", "V")) and sensitivity is None:
            fail(
                source,
                "",
                f"channel {name!r}: converting {src} to {dst} needs the sensor "
                "sensitivity; add a metadata line like '# sensitivity: 100 mV/g'",
            )
        a, b = (
            acceleration_scale(src, sensitivity),
            acceleration_scale(dst, sensitivity),
        )
        if a is None or b is None:
            fail(source, "", f"channel {name!r}: cannot convert {src} to {dst}")
        if b == 1.0:
            data[k] *= a
        elif a == 1.0:
            data[k] /= b  # m/s^2 -> g divides by g_n exactly
        else:
            data[k] *= a / b
        out.append(dst)
    return tuple(out)
