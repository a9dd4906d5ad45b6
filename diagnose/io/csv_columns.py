"""The columns of a recording CSV: time, tach and data channels, by name or index.

:func:`time_column` finds the time column (by name, or ISO timestamps in the
first data row); :func:`select_columns` resolves the caller's ``channels`` and
``tach`` (a tach is recognised by name when not given); :func:`stated_units`
gives each channel's unit from its header, a unit row or the metadata.
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Sequence
from typing import Literal

import numpy as np

from diagnose.io.csv_layout import Column, Layout, where
from diagnose.io.metadata import metadata_units
from diagnose.io.recording import fail
from diagnose.io.text_cells import TIMESTAMP, cell_kind

__all__ = [
    "is_tach_name",
    "is_time_name",
    "pick_column",
    "select_columns",
    "stated_units",
    "tach_kind",
    "time_column",
    "time_unit",
    "unique_names",
]

_TIME_NAMES = {
    "time": None,
    "t": None,
    "x_value": None,
    "timestamp": None,
    "time_stamp": None,
    "datetime": None,
    "date_time": None,
    "elapsed_time": None,
    "relative_time": None,
    "time_s": "s",
    "t_s": "s",
    "time_ms": "ms",
    "t_ms": "ms",
    "time_us": "us",
    "seconds": "s",
    # other time headers of DAQ exports (docs/recording_formats.md)
    "abs_time": None,
    "absolute_time": None,
    "zeitstempel": None,
    "relativzeit": None,
    "absolutzeit": None,
    "messzeit": None,
    "horodatage": None,
    "marca_de_tiempo": None,
    "marca_temporale": None,
    "tijdstempel": None,
    "znacznik_czasu": None,
    "časová_značka": None,
    "tidsstämpel": None,
    "метка_времени": None,
    "zaman_damgası": None,
    "时间戳": None,
    "時間戳記": None,
    "経過時間": None,
    "タイムスタンプ": None,
    "경과_시간": None,
    "타임스탬프": None,
}
#: Words for "time" in the languages DAQ software ships; a header whose first
#: word is one of them (``Zeit  1 - Standardmessrate``, ``Temps écoulé``) is
#: the time column. English ``time`` counts as a first word only before a
#: number (HBM catman's ``Time  1 - default sample rate``), so that a channel
#: ``time_domain_acc`` stays data.
_TIME_FIRST_WORDS = frozenset(
    {
        "zeit",
        "temps",
        "tiempo",
        "tempo",
        "tijd",
        "czas",
        "čas",
        "tid",
        "время",
        "zaman",
        "时间",
        "時間",
        "時刻",
        "시간",
    }
)
_TACH_TOKENS = frozenset(
    {"tach", "tacho", "tachometer", "keyphasor", "kph", "rpm", "speed", "opr"}
)
_RPM_TOKENS = frozenset({"rpm", "speed"})


def _norm_name(name: str) -> str:
    """Normalise a name: NFKC, case-folded, non-word runs as ``_``."""
    folded = unicodedata.normalize("NFKC", name).casefold()
    return re.sub(r"[\W_]+", "_", folded).strip("_")


def is_time_name(name: str) -> bool:
    """Whether a column name (without its unit) names the time column."""
    norm = _norm_name(name)
    if norm in _TIME_NAMES:
        return True
    words = norm.split("_")
    if words[0] in _TIME_FIRST_WORDS:
        return True
    return words[0] == "time" and len(words) > 1 and words[1].isdigit()


def time_column(layout: Layout) -> tuple[Column | None, str]:
    """Find the time column and its kind: 'num', 'ts' (ISO) or 'tsz' (zoned ISO)."""
    by_name = [c for c in layout.columns if is_time_name(c.name)]
    iso = [
        c
        for c in layout.columns
        if c.index < len(layout.first_row)
        and cell_kind(layout.first_row[c.index], layout.decimal) == "ts"
    ]
    if len(iso) > 1 or (iso and by_name and iso[0] != by_name[0]):
        names = ", ".join(repr(c.header) for c in [*by_name[:1], *iso])
        fail(
            layout.path,
            where(layout.data_line),
            f"several time columns ({names}); only one is supported",
        )
    if iso:
        m = TIMESTAMP.fullmatch(layout.first_row[iso[0].index].strip())
        return iso[0], "tsz" if m and m["zone"] else "ts"
    return (by_name[0], "num") if by_name else (None, "")


def pick_column(layout: Layout, key: str | int, what: str) -> Column:
    """Find a column by header, bare name (exact, then any case) or file index."""
    cols = layout.columns
    listing = ", ".join(c.header or c.name for c in cols)
    if isinstance(key, bool) or not isinstance(key, str | int | np.integer):
        raise TypeError(f"{what} must be a column name or index, got {key!r}")
    if not isinstance(key, str):
        index = int(key) + (layout.n_cells if int(key) < 0 else 0)
        hit = next((c for c in cols if c.index == index), None)
        if hit is None:
            fail(
                layout.path,
                "",
                f"{what} index {key} is out of range: the file has columns "
                f"0...{cols[-1].index} ({listing})",
            )
        return hit
    lower = key.lower()
    for hits in (
        [c for c in cols if c.header == key],
        [c for c in cols if c.name == key],
        [c for c in cols if lower in (c.name.lower(), c.header.lower())],
    ):
        if len(hits) > 1:
            fail(
                layout.path,
                "",
                f"{what} {key!r} is ambiguous: columns "
                f"{', '.join(str(c.index) for c in hits)} match; pass an index",
            )
        if hits:
            return hits[0]
    fail(layout.path, "", f"no column {key!r} for {what}; columns are {listing}")


def tach_kind(column: Column) -> Literal["pulse", "rpm"]:
    """``"rpm"`` for a speed column (by name or unit), else ``"pulse"``."""
    tokens = set(_norm_name(column.name).split("_"))
    if tokens & _RPM_TOKENS or column.unit in ("rpm", "Hz", "rad/s"):
        return "rpm"
    return "pulse"


def is_tach_name(column: Column) -> bool:
    """Whether a column is named like a tach (tach, keyphasor, rpm, speed, ...)."""
    norm = _norm_name(column.name)
    return bool(set(norm.split("_")) & _TACH_TOKENS) or "keyphasor" in norm


def unique_names(columns: Sequence[Column]) -> tuple[str, ...]:
    """Channel names: bare names, else headers if those clash, numbered if still."""
    names = [c.name for c in columns]
    if len(set(names)) != len(names):
        names = [c.header or c.name for c in columns]
    seen: dict[str, int] = {}
    out = []
    for n in names:
        seen[n] = seen.get(n, 0) + 1
        out.append(n if seen[n] == 1 else f"{n}.{seen[n] - 1}")
    return tuple(out)


def select_columns(
    layout: Layout,
    time: Column | None,
    channels: str | int | Sequence[str | int] | None,
    tach: str | int | None,
) -> tuple[list[Column], Column | None]:
    """Resolve ``channels`` and ``tach`` to columns (tach autodetected by name)."""
    wanted: list[Column] | None = None
    if channels is not None:
        keys = [channels] if isinstance(channels, str | int) else list(channels)
        if not keys:
            raise ValueError("channels is empty; pass None for all channels")
        wanted = [pick_column(layout, key, "channel") for key in keys]
        if len(set(wanted)) != len(wanted):
            raise ValueError(f"channels lists a column twice: {channels!r}")
    tach_col: Column | None = None
    if tach is not None:
        tach_col = pick_column(layout, tach, "tach")
    else:
        tach_col = next(
            (
                c
                for c in layout.columns
                if c is not time
                and is_tach_name(c)
                and (wanted is None or c not in wanted)
            ),
            None,
        )
    if wanted is None:
        wanted = [c for c in layout.columns if c is not time and c is not tach_col]
    for c, role in [*((c, "a channel") for c in wanted), (tach_col, "the tach")]:
        if c is not None and c is time:
            fail(
                layout.path,
                "",
                f"column {c.index} {c.header!r} is the time column, not {role}",
            )
    if tach_col is not None and tach_col in wanted:
        fail(
            layout.path,
            "",
            f"column {tach_col.index} {tach_col.header!r} is the tach, not a "
            "channel as well",
        )
    if not wanted:
        fail(layout.path, "", "no data channels besides the time/tach columns")
    return wanted, tach_col


def time_unit(column: Column) -> str | None:
    """Return a time column's unit: from its header or unit row, else its name."""
    return column.unit or _TIME_NAMES.get(_norm_name(column.name))


def stated_units(
    layout: Layout, wanted: Sequence[Column], time: Column | None
) -> list[str | None]:
    """Each channel's unit: from its header or unit row, else from the metadata."""
    data_cols = [c for c in layout.columns if c is not time]
    meta_units = metadata_units(layout.metadata, len(data_cols))
    return [
        c.unit
        if c.unit is not None or meta_units is None
        else meta_units[data_cols.index(c)]
        for c in wanted
    ]
