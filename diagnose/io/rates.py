"""Sampling rates, intervals and sample counts written as text: strict parsing.

A rate in a file's metadata is trusted only if its whole value reads as
``<number> [<unit>]``. The rules (``docs/recording_formats.md``):

* **Decimal mark from the file.** The file's own mark (its data rows, or a
  ``Decimal_Separator`` line) is the decimal mark; the other mark, a space,
  a no-break space or ``'`` may only group thousands (1-3 digits, then groups
  of exactly 3). When the file shows no mark (an all-integer body), ``10,000``
  and ``10.000`` are ambiguous (10 or 10 000) and refused.
* **Units with their case.** ``m`` is milli, ``M`` mega, ``k``/``K`` kilo;
  ``mhz``/``MHZ`` hide which and are refused. ``S/s``, ``Sa/s``, ``sps``,
  ``samples/s``, ``1/s`` count as Hz. A unit in the key (``Sample Rate
  (kHz)``) and one in the value must agree.
* **Plausible range.** A rate from a file lies in 1 Hz ... 10 MHz.
* **Printed intervals carry their precision.** An interval written with *d*
  decimals lies within +-0.5e-d of its value. If 1/dt is an integer it is
  exact as written; if the rounding exceeds 1e-4 of the value the interval
  is too coarse to give fs (unless a time column or the caller settles it);
  if exactly one integer rate lies in the rounding interval it is taken, and
  said so (UFF's ``1.95313e-05`` s is 51 200 Hz); else 1/dt.
* **Counts are checks**, never sources of fs.

:class:`RateError` carries a message without the file name; readers turn it
into their one-line :class:`~diagnose.io.recording.RecordingError`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

__all__ = [
    "COARSE_INTERVAL",
    "FS_MAX",
    "FS_MIN",
    "Rate",
    "RateError",
    "check_rate_range",
    "parse_count",
    "parse_interval",
    "parse_number",
    "parse_rate",
    "rate_from_interval",
]

FS_MIN = 1.0
"""Lowest sampling rate accepted from a file [Hz] (below: process data)."""
FS_MAX = 10e6
"""Highest sampling rate accepted from a file [Hz] (acoustic emission cards)."""
COARSE_INTERVAL = 1e-4
"""Relative rounding of a printed interval above which it cannot give fs [-]."""

_GROUPERS = "' \u00a0\u202f"  # besides the other decimal mark
_BOOLEAN_WORDS = frozenset({"true", "false", "yes", "no", "on", "off", "none", "nan"})
_VALUE = re.compile(
    r"\s*(?P<num>[+-]?[0-9.,'\u00a0\u202f ]*[0-9](?:[eE][+-]?[0-9]+)?)"
    r"\s*(?P<unit>[^\s\d][^\s]*)?\s*"
)
_RATE_UNITS = {
    "hz": 1.0,
    "s/s": 1.0,
    "sa/s": 1.0,
    "sps": 1.0,
    "samples/s": 1.0,
    "sample/s": 1.0,
    "samples/sec": 1.0,
    "1/s": 1.0,
    "s^-1": 1.0,
}
_PREFIXES = {"k": 1e3, "K": 1e3, "M": 1e6, "G": 1e9, "m": 1e-3}
_INTERVAL_UNITS = {
    "s": 1.0,
    "sec": 1.0,
    "secs": 1.0,
    "second": 1.0,
    "seconds": 1.0,
    "ms": 1e-3,
    "msec": 1e-3,
    "us": 1e-6,
    "µs": 1e-6,
    "μs": 1e-6,
    "usec": 1e-6,
    "ns": 1e-9,
    "nsec": 1e-9,
}


class RateError(ValueError):
    """A metadata value that cannot be used as a rate, interval or count."""


@dataclass(frozen=True, slots=True)
class Rate:
    """A sampling rate read from text: its value and how it was settled."""

    hz: float  # [Hz]
    note: str = ""  # e.g. "the one integer rate 2.08333e-05 s allows"
    coarse: bool = False  # too few digits to give fs on its own
    low: float = math.nan  # [Hz] the range the printed digits allow
    high: float = math.nan


def _ambiguous(mant: str, mark: str) -> bool:
    return (
        re.fullmatch(r"[+-]?[1-9]\d{0,2}" + re.escape(mark) + r"\d{3}", mant)
        is not None
    )


def parse_number(text: str, decimal: str | None) -> tuple[float, float]:
    """Return (value, half a unit of the last written digit) of a number.

    ``decimal`` is the file's decimal mark (``"."``, ``","``) or None when
    the file shows none. Thousands groups must have 3 digits.

    Examples
    --------
    >>> parse_number("10,000", ".")
    (10000.0, 0.5)
    >>> parse_number("25,6", ",")
    (25.6, 0.05)
    >>> parse_number("3,906250E-5", ",")[0]
    3.90625e-05
    """
    s = text.strip()
    m = re.fullmatch(r"(?P<mant>[^eE]*)(?:[eE](?P<exp>[+-]?\d+))?", s)
    if m is None or not any(c.isdigit() for c in m["mant"]):
        raise RateError(f"{text!r} is not a number")
    mant, exp = m["mant"], int(m["exp"] or 0)
    marks = {c for c in mant if c in ".,"}
    dec = decimal
    groupers = _GROUPERS + {".": ",", ",": ".", None: ""}[decimal]
    if decimal is None and len(marks) == 2:  # '1,234.5': the last one is decimal
        dec = "." if mant.rfind(".") > mant.rfind(",") else ","
        groupers = _GROUPERS + ("," if dec == "." else ".")
    elif decimal is None and len(marks) == 1:
        c = next(iter(marks))
        if mant.count(c) > 1:  # '1,234,567': grouping only
            groupers += c
        elif _ambiguous(mant, c):
            a, b = float(mant.replace(c, ".")), float(mant.replace(c, ""))
            raise RateError(
                f"{text!r} is ambiguous: {a:g} or {b:g} (the file shows no "
                "decimal mark to decide; write it without a separator)"
            )
        else:
            dec = c
    whole, _, frac = mant.partition(dec) if dec and dec in mant else (mant, "", "")
    sign = "-" if whole.strip().startswith("-") else ""
    whole = whole.strip().lstrip("+-")
    if not frac.isdigit() and frac:
        raise RateError(f"{text!r}: separators after the decimal mark {dec!r}")
    used = {c for c in whole if not c.isdigit()}
    if used and m["exp"] is not None:
        raise RateError(f"{text!r}: thousands separators in a number with an exponent")
    if used:
        g = next(iter(used))
        if len(used) > 1 or g not in groupers:
            raise RateError(
                f"{text!r}: {''.join(sorted(used))!r} cannot group thousands "
                f"when the decimal mark is {dec!r}"
            )
        if not re.fullmatch(r"[1-9]\d{0,2}(?:" + re.escape(g) + r"\d{3})+", whole):
            raise RateError(f"{text!r}: thousands need groups of 3 digits")
        whole = whole.replace(g, "")
    value = float(f"{sign}{whole or '0'}.{frac or '0'}e{exp}")
    return value, 0.5 * 10.0 ** (exp - len(frac))


def _split_value(value: str) -> tuple[str, str]:
    if value.strip().lower() in _BOOLEAN_WORDS:
        raise RateError(f"cannot read a number from {value!r} (a word, not a number)")
    m = _VALUE.fullmatch(value)
    if m is None:
        raise RateError(f"cannot read a number from {value!r}: write <number> [unit]")
    return m["num"], m["unit"] or ""


def _rate_factor(unit: str) -> float:
    if not unit:
        return 1.0  # a unitless rate is in Hz
    low = unit.lower()
    if low in _RATE_UNITS:
        return _RATE_UNITS[low]
    prefix, rest = unit[:1], unit[1:]
    if rest.lower() in _RATE_UNITS and prefix in _PREFIXES:
        if prefix in "mM" and unit in (unit.lower(), unit.upper()):
            raise RateError(
                f"unit {unit!r} is ambiguous: write mHz (milli) or MHz (mega)"
            )
        if prefix == "m" and rest.lower() != "hz":
            raise RateError(f"unit {unit!r}: milli-samples per second?")
        return _PREFIXES[prefix] * _RATE_UNITS[rest.lower()]
    raise RateError(f"unknown rate unit {unit!r} (use Hz, kHz, MHz, S/s, kS/s)")


def _units_agree(key_unit: str, unit: str) -> str:
    if key_unit and unit and key_unit != unit:
        same_letters = key_unit.lower() == unit.lower()
        if not same_letters or key_unit[0] in "mM":  # mHz is not MHz
            raise RateError(f"the key says {key_unit}, the value {unit}")
    return unit or key_unit


def check_rate_range(hz: float, what: str) -> float:
    """Return ``hz`` if it lies in FS_MIN ... FS_MAX; else a RateError."""
    if not (math.isfinite(hz) and FS_MIN <= hz <= FS_MAX):
        raise RateError(
            f"{what} gives {hz:g} Hz, outside {FS_MIN:g} Hz ... "
            f"{FS_MAX / 1e6:g} MHz: check the unit or give the sampling rate "
            "(fs= / --fs)"
        )
    return hz


def parse_rate(value: str, *, key_unit: str = "", decimal: str | None) -> Rate:
    """Read a sampling rate [Hz] from ``'25.6 kHz'``, ``'51,2 kS/s'``, ``'10000'``."""
    num, unit = _split_value(value)
    hz = parse_number(num, decimal)[0] * _rate_factor(_units_agree(key_unit, unit))
    if not hz > 0:
        raise RateError(f"{value!r} must be > 0")
    return Rate(check_rate_range(hz, repr(value.strip())))


def parse_interval(value: str, *, key_unit: str = "", decimal: str | None) -> Rate:
    """Read a sampling rate [Hz] from an interval ``'0.000039062500'``, ``'5 ms'``."""
    num, unit = _split_value(value)
    unit = _units_agree(key_unit, unit) or "s"
    scale = _INTERVAL_UNITS.get(unit, _INTERVAL_UNITS.get(unit.lower()))
    if scale is None:
        raise RateError(f"unknown interval unit {unit!r} (use s, ms, us, ns)")
    dt, half = parse_number(num, decimal)
    if not dt > 0:
        raise RateError(f"{value!r} must be > 0")
    return rate_from_interval(dt * scale, half * scale, repr(value.strip()))


def rate_from_interval(dt: float, half: float, what: str) -> Rate:
    """Settle fs [Hz] from an interval ``dt`` [s] printed to +-``half`` [s].

    Examples
    --------
    >>> rate_from_interval(1.95313e-05, 0.5e-10, "1.95313e-05").hz
    51200.0
    >>> rate_from_interval(3.90625e-05, 0.5e-10, "3.90625e-05").hz
    25600.0
    """
    fs = 1.0 / dt
    check_rate_range(fs, what)
    low, high = 1.0 / (dt + half), 1.0 / max(dt - half, dt * 1e-300)
    if abs(fs - round(fs)) <= 1e-9 * fs:
        return Rate(float(round(fs)), low=low, high=high)  # exact as written
    if half / dt > COARSE_INTERVAL:
        return Rate(fs, coarse=True, low=low, high=high)
    integers = range(math.ceil(low * (1 - 1e-12)), math.floor(high * (1 + 1e-12)) + 1)
    if len(integers) == 1:
        hz = float(integers[0])
        return Rate(
            hz,
            note=f"{hz:g} Hz, the one integer rate {what} allows",
            low=low,
            high=high,
        )
    return Rate(fs, low=low, high=high)


def parse_count(value: str) -> int | None:
    """Read a sample count (``'5000'``); None if the value is no plain integer."""
    v = value.strip()
    return int(v) if re.fullmatch(r"\+?\d{1,15}", v) else None
