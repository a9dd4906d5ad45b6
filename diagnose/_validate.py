"""Argument checks shared by the ``diagnose`` modules (private)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["positive_number", "signal_array"]


def positive_number(value: object, name: str) -> float:
    """Return ``value`` as a float; a one-line ``ValueError`` unless finite and > 0."""
    if isinstance(value, bool) or np.ndim(value) != 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def signal_array(
    x: ArrayLike, *, name: str = "x", min_len: int = 2
) -> NDArray[np.float64]:
    """Return ``x`` as float64 with >= ``min_len`` finite samples on the last axis."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 0:
        raise ValueError(f"{name} must be an array with samples along the last axis")
    if arr.shape[-1] < min_len:
        raise ValueError(
            f"{name} needs at least {min_len} samples along the last axis, "
            f"got {arr.shape[-1]}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr
