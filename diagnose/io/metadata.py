"""Metadata of a recording: ``key: value`` lines, and what they say about sampling.

Exports put metadata in preamble lines (``# sample_rate_hz: 25600``,
``Delta_X<TAB>3.9e-05``, ``Sample Rate (Hz) = 25.6 kHz``).
:func:`parse_metadata_entries` reads such lines into entries that keep their
line; :func:`parse_metadata_lines` into a dict of strings as written.
:func:`metadata_fs`, :func:`metadata_counts`, :func:`metadata_sensitivity` and
:func:`metadata_units` read the sampling rate (directly or as an interval,
strictly: :mod:`diagnose.io.rates`), the announced sample count, the sensor
sensitivity and the channel units from entries or any mapping, so readers of
other formats can pass their own key/value attributes.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from diagnose.io.checks import FS_TOLERANCE
from diagnose.io.rates import (
    Rate,
    RateError,
    parse_count,
    parse_interval,
    parse_rate,
)
from diagnose.io.recording import fail
from diagnose.io.text_cells import COMMENT_PREFIXES, VALUE_UNIT, split_cells
from diagnose.io.units import (
    STANDARD_GRAVITY,
    normalise_unit,
    split_name_unit,
)

__all__ = [
    "MetaEntry",
    "key_norm",
    "leading_number",
    "metadata_counts",
    "metadata_fs",
    "metadata_sensitivity",
    "metadata_units",
    "parse_metadata_entries",
    "parse_metadata_lines",
    "stated_decimal",
]

#: A ``key: value`` or ``key = value`` line.
KEY_VALUE = re.compile(r"(?P<key>[A-Za-z_][^:=]*?)\s*[:=]\s*(?P<value>.*)")
_FS_KEYS = frozenset(
    {
        "sample_rate_hz",
        "sample_rate",
        "samplerate",
        "sampling_rate",
        "sampling_rate_hz",
        "sampling_frequency",
        "sampling_frequency_hz",
        "sample_frequency",
        "sampling_freq",
        "sample_freq",
        "scan_rate",
        "fs",
        "fs_hz",
        "samples_per_second",
        "samples_s",
    }
)
_INTERVAL_KEYS = frozenset(
    {
        "delta_x",
        "dt",
        "delta_t",
        "sample_interval",
        "sampling_interval",
        "sample_period",
        "sampling_period",
        "time_step",
        "time_increment",
        "x_increment",
    }
)
#: Keys that announce the number of samples (per channel): checks, not sources.
_COUNT_KEYS = frozenset(
    {
        "samples",
        "num_samples",
        "number_of_samples",
        "n_samples",
        "num_pts",
        "num_samps",
        "sample_count",
        "samples_per_channel",
    }
)
_UNITS_KEYS = frozenset({"units", "unit", "y_unit_label", "unit_y"})
_DECIMAL_KEYS = frozenset({"decimal_separator", "decimal_mark", "decimal_point"})


@dataclass(frozen=True, slots=True)
class MetaEntry:
    """One metadata entry as written: key, value, where it stands, value separator.

    ``sep`` separates several values of one key (LabVIEW writes one per
    channel: ``Delta_X<TAB>3.9e-05<TAB>3.9e-05``); None for a single value.
    """

    key: str
    value: str
    where: str = ""  # "line 12", or "" for attributes of a binary file
    sep: str | None = None


def key_norm(key: str) -> tuple[str, str]:
    """Normalise a metadata key: ('sample_rate', 'Hz') from 'Sample Rate (Hz)'.

    The unit keeps its case (``mHz`` is not ``MHz``); a ``_hz`` suffix of the
    name (``sample_rate_hz``) stays in the name.
    """
    name, unit = split_name_unit(key)
    norm = re.sub(r"[^0-9a-z]+", "_", name.lower()).strip("_")
    raw = re.search(r"[\[(]\s*([^\])]*?)\s*[\])]\s*$", key)
    return norm, (raw[1] if raw else unit or "")


def parse_metadata_entries(
    lines: Sequence[tuple[int, str]], delimiter: str
) -> list[MetaEntry]:
    """``key: value``, ``key = value`` and ``key<delimiter>value...`` lines.

    ``lines`` are (1-based file line, text) pairs; free text is skipped.
    """
    entries: list[MetaEntry] = []
    for number, text in lines:
        t = text.strip()
        for prefix in COMMENT_PREFIXES:
            if t.startswith(prefix):
                t = t[len(prefix) :].strip()
                break
        if not t:
            continue
        m = KEY_VALUE.fullmatch(t)
        if m and m["key"].strip() and delimiter not in m["key"]:
            entries.append(
                MetaEntry(m["key"].strip(), m["value"].strip(), f"line {number}")
            )
            continue
        sep = delimiter if delimiter in t else ("\t" if "\t" in t else None)
        if sep is None:
            continue  # free text
        cells = [c.strip() for c in split_cells(t, sep)]
        values = [c for c in cells[1:] if c]
        if cells[0] and values:
            multi = sep if len(values) > 1 else None
            entries.append(
                MetaEntry(cells[0], sep.join(values), f"line {number}", multi)
            )
    return entries


def parse_metadata_lines(texts: list[str], delimiter: str) -> dict[str, str]:
    """``key: value``, ``key = value`` and ``key<delimiter>value...`` lines.

    A key written twice keeps its last value here; :func:`metadata_fs` and
    :func:`metadata_counts` look at every entry (:func:`parse_metadata_entries`).
    """
    entries = parse_metadata_entries(list(enumerate(texts, 1)), delimiter)
    return {e.key: e.value for e in entries}


def _entries(metadata: Mapping[str, str] | Iterable[MetaEntry]) -> list[MetaEntry]:
    if isinstance(metadata, Mapping):
        return [MetaEntry(str(k), str(v)) for k, v in metadata.items()]
    return list(metadata)


def _place(entry: MetaEntry) -> str:
    return entry.where


def leading_number(
    key: str, value: str, *, decimal: str, source: str | Path
) -> tuple[float, str]:
    """First number of a metadata value and the unit after it: '25.6 kHz'."""
    fields = r"[\t;|]" if decimal == "," else r"[\t;|,]"
    first = re.split(fields, value.strip())[0].strip()
    m = VALUE_UNIT[decimal].fullmatch(first)
    if m is None:
        fail(source, "", f"metadata {key!r}: cannot read a number from {value!r}")
    return float(m["num"].replace(",", ".")), m["unit"].strip().lower()


def stated_decimal(metadata: Mapping[str, str] | Iterable[MetaEntry]) -> str | None:
    """Return the decimal mark a file declares (LabVIEW ``Decimal_Separator``)."""
    for e in _entries(metadata):
        if key_norm(e.key)[0] in _DECIMAL_KEYS and e.value.strip() in (".", ","):
            return e.value.strip()
    return None


def _entry_rate(
    e: MetaEntry, kind: str, key_unit: str, decimal: str | None, source: str | Path
) -> Rate:
    parts = [p for p in e.value.split(e.sep)] if e.sep else [e.value]
    parse = parse_rate if kind == "rate" else parse_interval
    rates: list[Rate] = []
    for part in (p for p in parts if p.strip()):
        try:
            rates.append(parse(part, key_unit=key_unit, decimal=decimal))
        except RateError as exc:
            fail(source, _place(e), f"metadata {e.key!r}: {exc}")
    if not rates:
        fail(
            source,
            _place(e),
            f"metadata {e.key!r}: cannot read a number from {e.value!r}",
        )
    if any(abs(r.hz / rates[0].hz - 1.0) > FS_TOLERANCE for r in rates):
        fail(
            source,
            _place(e),
            f"metadata {e.key!r}: the channels' values {e.value!r} disagree",
        )
    return rates[0]


def metadata_fs(
    metadata: Mapping[str, str] | Iterable[MetaEntry],
    *,
    decimal: str | None,
    source: str | Path,
    allow_coarse: bool = False,
) -> tuple[float, str] | tuple[float, str, str] | None:
    """Return the sampling rate [Hz] the metadata states, and its key.

    Parameters
    ----------
    metadata : mapping of str to str, or iterable of MetaEntry
        The metadata; entries name their line, so repeated keys are seen.
    decimal : {".", ","} or None
        The file's decimal mark; None when the file shows none (then
        ``10,000`` is ambiguous and refused, see :mod:`diagnose.io.rates`).
    source : str or Path
        The file, for messages.
    allow_coarse : bool
        Skip an interval printed with too few digits to give fs (a time column
        or the caller's fs settles the rate) instead of refusing it.

    Returns
    -------
    tuple or None
        ``(fs, key)``, or ``(fs, key, note)`` when the rate was settled from a
        rounded interval (``note`` says how); None if no key states a rate. A
        RecordingError names the line of an unreadable, implausible (outside
        1 Hz ... 10 MHz) or contradicted rate.
    """
    found: list[tuple[Rate, MetaEntry]] = []
    seen: dict[str, tuple[Rate, MetaEntry]] = {}
    for e in _entries(metadata):
        norm, key_unit = key_norm(e.key)
        if norm in _FS_KEYS:
            rate = _entry_rate(e, "rate", key_unit, decimal, source)
        elif norm in _INTERVAL_KEYS:
            rate = _entry_rate(e, "interval", key_unit, decimal, source)
        else:
            continue
        if norm in seen and abs(rate.hz / seen[norm][0].hz - 1.0) > FS_TOLERANCE:
            first = seen[norm][1]
            fail(
                source,
                _place(e),
                f"metadata {e.key!r} = {e.value!r} contradicts "
                f"{first.where or 'an earlier entry'} ({first.value!r}); keep one",
            )
        seen.setdefault(norm, (rate, e))
        if rate.coarse:
            if allow_coarse:
                continue
            fail(
                source,
                _place(e),
                f"metadata {e.key!r}: {e.value.strip()!r} has too few digits to give "
                f"fs (anything from {rate.low:.6g} to {rate.high:.6g} Hz); give the "
                "sampling rate (fs= / --fs) or keep the time column",
            )
        found.append((rate, e))
    if not found:
        return None
    rate, e = found[0]
    for other, other_e in found[1:]:
        if abs(other.hz / rate.hz - 1.0) > FS_TOLERANCE:
            fail(
                source,
                _place(other_e),
                f"metadata disagrees on the sampling rate: {e.key!r} gives "
                f"{rate.hz:g} Hz, {other_e.key!r} gives {other.hz:g} Hz",
            )
    if rate.note:
        return rate.hz, e.key, f"{e.value.strip()}: {rate.note}"
    return rate.hz, e.key


def metadata_counts(
    metadata: Mapping[str, str] | Iterable[MetaEntry],
) -> list[tuple[int, MetaEntry]]:
    """Return the sample counts the metadata announces (LabVIEW ``Samples``).

    Counts are checks on the rows a file holds, never a source of fs; a value
    that is not a plain integer is ignored (kept in the metadata only).
    """
    out: list[tuple[int, MetaEntry]] = []
    for e in _entries(metadata):
        if key_norm(e.key)[0] not in _COUNT_KEYS:
            continue
        parts = e.value.split(e.sep) if e.sep else [e.value]
        for part in parts:
            n = parse_count(part)
            if n is not None:
                out.append((n, e))
    return out


def metadata_sensitivity(
    metadata: Mapping[str, str], *, decimal: str, source: str | Path
) -> float | None:
    """Sensor sensitivity [mV/g] from a ``sensitivity`` metadata key."""
    for key, value in metadata.items():
        norm, key_unit = key_norm(key)
        if not norm.startswith("sensitivity"):
            continue
        num, unit = leading_number(key, value, decimal=decimal, source=source)
        unit = (unit or key_unit or norm.removeprefix("sensitivity").strip("_")).lower()
        unit = unit.replace("_", "/").replace(" ", "")
        scale = {"": 1.0, "mv/g": 1.0, "v/g": 1e3, "mv/(m/s^2)": STANDARD_GRAVITY}
        scale |= {"mv/m/s^2": STANDARD_GRAVITY, "mv/(m/s2)": STANDARD_GRAVITY}
        if unit not in scale or num <= 0:
            fail(source, "", f"metadata {key!r}: cannot use {value!r} as mV/g")
        return num * scale[unit]
    return None


def metadata_units(metadata: Mapping[str, str], n: int) -> list[str | None] | None:
    """Units stated in the metadata: one for all channels, or one per channel."""
    for key, value in metadata.items():
        if key_norm(key)[0] in _UNITS_KEYS:
            parts = [p.strip() for p in re.split(r"[\t;,]", value) if p.strip()]
            if len(parts) == 1:
                return [normalise_unit(parts[0])] * n
            if len(parts) == n:
                return [normalise_unit(p) for p in parts]
    return None
