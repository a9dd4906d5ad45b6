"""Distributions of the drawn parameters, and numbers at the plan file's edge.

A plan gives each drawn parameter one of :class:`Fixed`, :class:`Uniform`,
:class:`LogUniform`, :class:`Choice` or :class:`Mixture` (of ranges), with
values in SI units. Plan files
(TOML) write the same numbers in the unit their key names (mm, deg, µm, ...):
:func:`to_file` and :func:`from_file` convert between the two exactly, so a
plan read back from its own file is bit-for-bit the same plan. The message
helpers (:func:`plan_error`, :func:`did_you_mean`, :func:`show`) give every
problem with a plan the same one-line form.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "SI_KEY",
    "Choice",
    "Distribution",
    "Fixed",
    "LogUniform",
    "Mixture",
    "Uniform",
    "did_you_mean",
    "from_file",
    "is_number",
    "is_quantity",
    "is_si",
    "plan_error",
    "show",
    "to_file",
    "unscale",
]


def plan_error(msg: str) -> ValueError:
    """Return the one-line ``ValueError`` of a bad plan (``"plan: msg"``)."""
    return ValueError(f"plan: {msg}")


def show(value: Any) -> str:
    """Format a value for a message (floats to 6 significant digits)."""
    if isinstance(value, float):
        return f"{value:.6g}"
    return repr(value)


def is_number(value: Any) -> bool:
    """Whether ``value`` is an int or float (not a bool)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def did_you_mean(key: str, known: Sequence[str]) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest known key, or ``""``."""
    close = difflib.get_close_matches(key, list(known), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


@dataclass(frozen=True, slots=True, kw_only=True)
class Fixed:
    """A parameter held at one value (SI units, or a category name)."""

    value: float | int | str

    def support(self) -> tuple[Any, Any]:
        """Smallest and largest value that can be drawn."""
        return self.value, self.value

    def to_toml(self, scale: float) -> Any:
        """Return the TOML form, in the plan file's unit (SI value / ``scale``)."""
        return to_file(self.value, scale)


@dataclass(frozen=True, slots=True, kw_only=True)
class _Range:
    """A continuous distribution on [low, high) (SI units)."""

    low: float
    high: float
    key: ClassVar[str] = ""

    def support(self) -> tuple[float, float]:
        """Smallest and largest value that can be drawn."""
        return self.low, self.high

    def to_toml(self, scale: float) -> dict[str, list[float]]:
        """Return the TOML form, in the plan file's unit."""
        return {self.key: [to_file(self.low, scale), to_file(self.high, scale)]}


@dataclass(frozen=True, slots=True, kw_only=True)
class Uniform(_Range):
    """Uniform on [low, high) (SI units)."""

    key: ClassVar[str] = "uniform"

    def quantile(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Inverse CDF at ``u`` in [0, 1)."""
        return self.low + u * (self.high - self.low)


@dataclass(frozen=True, slots=True, kw_only=True)
class LogUniform(_Range):
    """Log-uniform on [low, high), 0 < low < high (SI units)."""

    key: ClassVar[str] = "log_uniform"

    def quantile(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Inverse CDF at ``u`` in [0, 1)."""
        return self.low * (self.high / self.low) ** u


@dataclass(frozen=True, slots=True, kw_only=True)
class Choice:
    """One of ``values`` (SI numbers or category names), optionally weighted."""

    values: tuple[Any, ...]
    weights: tuple[float, ...] | None = None

    def support(self) -> tuple[Any, Any]:
        """Smallest and largest value that can be drawn (numbers only)."""
        if all(isinstance(v, int | float) for v in self.values):
            return min(self.values), max(self.values)
        return self.values[0], self.values[-1]

    def index(self, u: NDArray[np.float64]) -> NDArray[np.intp]:
        """Index into ``values`` for ``u`` in [0, 1) (inverse CDF)."""
        w = (
            np.ones(len(self.values))
            if self.weights is None
            else np.asarray(self.weights)
        )
        cdf = np.cumsum(w) / np.sum(w)
        return np.minimum(np.searchsorted(cdf, u, side="right"), len(self.values) - 1)

    def to_toml(self, scale: float) -> dict[str, list[Any]]:
        """Return the TOML form, in the plan file's unit."""
        out: dict[str, list[Any]] = {"choice": [to_file(v, scale) for v in self.values]}
        if self.weights is not None:
            out["weights"] = list(self.weights)
        return out


@dataclass(frozen=True, slots=True, kw_only=True)
class Mixture:
    """A weighted mixture of ranges (SI units), e.g. plant SNRs and a harsh tail.

    Drawn by its inverse CDF, so a design stratifies it like any range:
    ``u`` below the first cumulative weight falls in the first component, at
    the same relative position, and so on.
    """

    components: tuple[Uniform | LogUniform, ...]
    weights: tuple[float, ...]

    def _cdf(self) -> NDArray[np.float64]:
        w = np.asarray(self.weights, dtype=np.float64)
        return np.cumsum(w) / np.sum(w)

    def support(self) -> tuple[float, float]:
        """Smallest and largest value that can be drawn."""
        return (
            min(c.low for c in self.components),
            max(c.high for c in self.components),
        )

    def quantile(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Inverse CDF at ``u`` in [0, 1)."""
        shape = np.shape(u)
        u = np.atleast_1d(np.asarray(u, dtype=np.float64))
        cdf = self._cdf()
        k = np.minimum(np.searchsorted(cdf, u, side="right"), len(cdf) - 1)
        lo = np.where(k > 0, cdf[np.maximum(k - 1, 0)], 0.0)
        width = cdf[k] - lo
        rel = np.clip((u - lo) / np.where(width > 0, width, 1.0), 0.0, 1.0)
        out = np.empty(u.shape)
        for i, comp in enumerate(self.components):
            sel = k == i
            out[sel] = comp.quantile(rel[sel])
        return out.reshape(shape)

    def to_toml(self, scale: float) -> dict[str, list[Any]]:
        """Return the TOML form, in the plan file's unit."""
        return {
            "mixture": [c.to_toml(scale) for c in self.components],
            "weights": list(self.weights),
        }


Distribution = Fixed | Uniform | LogUniform | Choice | Mixture


def unscale(value: Any, scale: float) -> Any:
    """SI value in the plan file's unit, rounded to 12 digits, for messages only."""
    if isinstance(value, str | int) or scale == 1.0:
        return value
    return float(f"{value / scale:.12g}")


SI_KEY = "si"
"""Key of the exact form ``{si = value}`` of a number (SI units) in a plan file."""


def to_file(value: Any, scale: float) -> Any:
    """SI value to the plan file's unit, exactly: :func:`from_file` gives it back.

    The shortest number ``y`` near ``value / scale`` with ``y * scale ==
    value`` (bit for bit); a few percent of floats have no such ``y`` (the
    product skips them), and those are written as ``{si = value}``.
    """
    if isinstance(value, str | int) or scale == 1.0 or not math.isfinite(value):
        return value
    y0 = value / scale
    candidates, up, down = [y0], y0, y0
    for _ in range(8):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        candidates += [up, down]
    exact = [y for y in candidates if y * scale == value]
    if not exact:
        return {SI_KEY: value}
    return min(exact, key=lambda y: (len(repr(y)), abs(y - y0)))


def is_si(value: Any) -> bool:
    """Whether ``value`` is the exact form ``{si = value}`` of a number."""
    return (
        isinstance(value, Mapping)
        and list(value) == [SI_KEY]
        and is_number(value[SI_KEY])
    )


def is_quantity(value: Any) -> bool:
    """Whether ``value`` is a number in the file's unit or the form ``{si = value}``."""
    return is_number(value) or is_si(value)


def from_file(value: Any, scale: float) -> float:
    """Convert a plan-file number (or ``{si = value}``) to SI units."""
    if is_si(value):
        return float(value[SI_KEY])
    return float(value) * scale
