"""Monitored machines of a plan: one gear pair recorded healthy, then while it spalls.

Field monitoring compares a machine with its own past. A :class:`Machines`
table of a plan (format 2) adds ``count`` machines, each one draw of
everything that belongs to the gear pair and its mounting (manufacturing
errors and their pattern, supports, flank surface, backlash, transmission
error, transfer path, contact model, the spall's place on the flank), recorded
``healthy_records`` times healthy and then ``spalled_records`` times with a
spall that grows from ``start`` to ``end``. What changes from record to
record is what changes in service: the operating point (speed and load cell,
speed profile) and the sensor noise, :data:`RECORD_FIELDS`. The records of
machine k share ``machine_id`` in the labels.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from synth.dataset.distributions import did_you_mean, plan_error
from synth.dataset.sizes import SpallSize, check_growth

__all__ = ["MACHINE_KINDS", "RECORD_FIELDS", "Machines"]

RECORD_FIELDS = (
    "speed_rpm",
    "load_torque",
    "speed_profile",
    "speed_variation",
    "speed_fluctuation_frequency",
    "snr_db",
)
"""Drawn parameters a monitored machine draws afresh for every record."""

MACHINE_KINDS = ("run", "progression", "monitored")
"""``machine_kind`` label values: an independent run (a machine with one
record), a growing-spall progression (one operating condition), a monitored
machine (healthy records at many conditions, then a growing spall)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Machines:
    """Monitored machines: healthy records at drawn conditions, then a growing spall.

    Parameters
    ----------
    count : int
        Number of machines [-].
    healthy_records : int
        Healthy records per machine, >= 1 [-]. A machine's own false-alarm
        threshold at a rate a needs at least 1/a - 1 of them (19 for 5 %).
    spalled_records : int
        Records per machine with the spall, >= 2 [-], its size growing from
        ``start`` to ``end`` by ``growth``.
    start, end : SpallSize
        Smallest and largest spall.
    growth : {"linear", "geometric"}, default "geometric"
        See :data:`synth.dataset.sizes.GROWTH_LAWS`.

    Notes
    -----
    With speed x load cells, a machine's healthy records cover the speeds in
    turn (every speed ``healthy_records // n_speeds`` times or once more, in a
    shuffled order) at a load cell drawn per record; its spalled records do
    the same, so every held-out speed has healthy and spalled records of
    every machine.
    """

    count: int
    healthy_records: int
    spalled_records: int
    start: SpallSize
    end: SpallSize
    growth: str = "geometric"

    def __post_init__(self) -> None:
        for name, least in (
            ("count", 1),
            ("healthy_records", 1),
            ("spalled_records", 2),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < least:
                raise plan_error(
                    f"machines.{name} must be an integer >= {least}, got {v!r}"
                )
        check_growth("machines", self.start, self.end, self.growth)

    @property
    def records(self) -> int:
        """Records per machine [-]."""
        return self.healthy_records + self.spalled_records

    def size(self, record: int) -> SpallSize | None:
        """Spall size of record ``record`` of a machine (None while healthy)."""
        k = record - self.healthy_records
        if k < 0:
            return None
        return self.start.toward(self.end, k / (self.spalled_records - 1), self.growth)

    @classmethod
    def from_toml(cls, value: Any) -> Machines:
        """Read the ``[machines]`` table of a plan file."""
        if not isinstance(value, Mapping):
            raise plan_error("[machines] must be a table")
        keys = (
            "count",
            "healthy_records",
            "spalled_records",
            "start",
            "end",
            "growth",
        )
        for k in value:
            if k not in keys:
                raise plan_error(f"unknown key machines.{k}{did_you_mean(k, keys)}")
        for k in keys[:-1]:
            if k not in value:
                raise plan_error(f"machines needs {k}")
        return cls(
            count=value["count"],
            healthy_records=value["healthy_records"],
            spalled_records=value["spalled_records"],
            start=SpallSize.from_toml(value["start"], "machines.start"),
            end=SpallSize.from_toml(value["end"], "machines.end"),
            growth=value.get("growth", "geometric"),
        )

    def to_toml(self) -> dict[str, Any]:
        """Return the ``[machines]`` table."""
        return {
            "count": self.count,
            "healthy_records": self.healthy_records,
            "spalled_records": self.spalled_records,
            "growth": self.growth,
            "start": self.start.to_toml(),
            "end": self.end.to_toml(),
        }
