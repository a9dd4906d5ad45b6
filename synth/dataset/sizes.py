"""Discrete spall sizes of a plan: spall levels and growing-spall progressions.

A :class:`SpallSize` is a spall without a place (width, length, depth, SI);
a plan's ``spall_levels`` and the start and end of its
:class:`Progressions` (and monitored machines) are sizes, written in
millimetres in plan files. :data:`GROWTH_LAWS` says how a size grows between
two sizes: ``"linear"`` in width, length and depth (format 1), or
``"geometric"``, each dimension by the same ratio per step, so the volume
grows by a nearly constant ratio and a growth from incipient to severe
spends as many records in every decade of volume.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from synth.dataset.distributions import (
    did_you_mean,
    from_file,
    is_number,
    is_quantity,
    plan_error,
    to_file,
)
from synth.dataset.parameters import MM
from synth.params import spall_depth_fits, spall_removed_volume

__all__ = ["GROWTH_LAWS", "Progressions", "SpallSize"]

GROWTH_LAWS = ("linear", "geometric")
"""How a spall grows between two sizes (see the module docstring)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class SpallSize:
    """One spall size: width, length along the face, depth (SI units) [m]."""

    width: float
    length: float
    depth: float

    def __post_init__(self) -> None:
        for name in ("width", "length", "depth"):
            v = getattr(self, name)
            if not (is_number(v) and math.isfinite(v) and v > 0):
                raise plan_error(f"spall size {name} must be a number > 0, got {v!r}")
        if not spall_depth_fits(self.width, self.depth):
            raise plan_error(
                f"spall size {self.width / MM:.6g} x {self.length / MM:.6g} x "
                f"{self.depth / MM:.6g} mm cannot be described: depth exceeds half "
                f"the width (h_s <= w_s/2)"
            )

    @classmethod
    def from_toml(cls, value: Any, where: str) -> SpallSize:
        """Read ``{width_mm, length_mm, depth_mm}`` (``where`` names it in errors)."""
        if not isinstance(value, Mapping):
            raise plan_error(
                f"{where} must be a table {{width_mm, length_mm, depth_mm}}"
            )
        keys = ("width_mm", "length_mm", "depth_mm")
        for k in value:
            if k not in keys:
                raise plan_error(f"unknown key {where}.{k}{did_you_mean(k, keys)}")
        for k in keys:
            if k not in value:
                raise plan_error(f"{where} needs {k}")
            if not is_quantity(value[k]):
                raise plan_error(f"{where}.{k} must be a number, got {value[k]!r}")
        return cls(
            width=from_file(value["width_mm"], MM),
            length=from_file(value["length_mm"], MM),
            depth=from_file(value["depth_mm"], MM),
        )

    def to_toml(self) -> dict[str, Any]:
        """Return the TOML form in mm (exact: :meth:`from_toml` reads it back)."""
        return {
            "width_mm": to_file(self.width, MM),
            "length_mm": to_file(self.length, MM),
            "depth_mm": to_file(self.depth, MM),
        }

    @property
    def removed_volume(self) -> float:
        """Size measure, :func:`synth.params.spall_removed_volume` [m^3]."""
        return spall_removed_volume(self.width, self.length, self.depth)

    def toward(self, end: SpallSize, f: float, law: str = "linear") -> SpallSize:
        """Return the size a fraction ``f`` in [0, 1] of the way to ``end``.

        ``law="linear"``: w + f (w_end - w), the same for length and depth;
        ``"geometric"``: w (w_end / w)^f, each dimension. Both keep the depth
        within half the width when the two ends do (the ratio h/w moves
        monotonically between its end values).
        """
        if law == "linear":
            return SpallSize(
                width=self.width + f * (end.width - self.width),
                length=self.length + f * (end.length - self.length),
                depth=self.depth + f * (end.depth - self.depth),
            )
        if law == "geometric":
            return SpallSize(
                width=self.width * (end.width / self.width) ** f,
                length=self.length * (end.length / self.length) ** f,
                depth=self.depth * (end.depth / self.depth) ** f,
            )
        raise plan_error(f"growth must be one of {', '.join(GROWTH_LAWS)}, got {law!r}")


@dataclass(frozen=True, slots=True, kw_only=True)
class Progressions:
    """Gear pairs recorded repeatedly while their spall grows in steps.

    Every progression is one drawn pair and operating condition (all
    parameters drawn once, the spall position too); only the spall size and
    the noise realisation change between its records. The size grows from
    ``start`` to ``end`` over ``steps`` records (plus a healthy record first
    if ``include_healthy``), by ``growth`` (:data:`GROWTH_LAWS`).

    Parameters
    ----------
    count : int
        Number of progressions [-].
    steps : int
        Spalled records per progression, >= 2 [-].
    start, end : SpallSize
        Smallest and largest spall; ``end`` >= ``start`` in every dimension.
    include_healthy : bool, default True
        Record the pair once more before the spall appears (step 0).
    growth : {"linear", "geometric"}, default "linear"
        Linear in width, length and depth (format 1), or geometric (format 2).
    """

    count: int
    steps: int
    start: SpallSize
    end: SpallSize
    include_healthy: bool = True
    growth: str = "linear"

    def __post_init__(self) -> None:
        for name, least in (("count", 1), ("steps", 2)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < least:
                raise plan_error(
                    f"progressions.{name} must be an integer >= {least}, got {v!r}"
                )
        if not isinstance(self.include_healthy, bool):
            raise plan_error(
                f"progressions.include_healthy must be true or false, got "
                f"{self.include_healthy!r}"
            )
        check_growth("progressions", self.start, self.end, self.growth)

    @classmethod
    def from_toml(cls, value: Any) -> Progressions:
        """Read the ``[progressions]`` table of a plan file."""
        if not isinstance(value, Mapping):
            raise plan_error("[progressions] must be a table")
        keys = ("count", "steps", "start", "end", "include_healthy", "growth")
        for k in value:
            if k not in keys:
                raise plan_error(f"unknown key progressions.{k}{did_you_mean(k, keys)}")
        for k in ("count", "steps", "start", "end"):
            if k not in value:
                raise plan_error(f"progressions needs {k}")
        return cls(
            count=value["count"],
            steps=value["steps"],
            start=SpallSize.from_toml(value["start"], "progressions.start"),
            end=SpallSize.from_toml(value["end"], "progressions.end"),
            include_healthy=value.get("include_healthy", True),
            growth=value.get("growth", "linear"),
        )

    def to_toml(self) -> dict[str, Any]:
        """Return the ``[progressions]`` table."""
        out = {
            "count": self.count,
            "steps": self.steps,
            "include_healthy": self.include_healthy,
            "start": self.start.to_toml(),
            "end": self.end.to_toml(),
        }
        if self.growth != "linear":
            out["growth"] = self.growth
        return out

    @property
    def records(self) -> int:
        """Records per progression [-]."""
        return self.steps + int(self.include_healthy)

    def size(self, step: int) -> SpallSize | None:
        """Spall size at record ``step`` (None for the healthy record)."""
        k = step - int(self.include_healthy)
        if k < 0:
            return None
        return self.start.toward(self.end, k / (self.steps - 1), self.growth)


def check_growth(where: str, start: SpallSize, end: SpallSize, growth: Any) -> None:
    """Refuse a growth law that is not one, or an end smaller than the start."""
    if growth not in GROWTH_LAWS:
        raise plan_error(
            f"{where}.growth must be one of {', '.join(GROWTH_LAWS)}, got {growth!r}"
        )
    for name in ("width", "length", "depth"):
        if getattr(end, name) < getattr(start, name):
            raise plan_error(
                f"{where}: end {name} is smaller than start {name}: a spall grows"
            )
