r"""The CNN's input: a run's accelerometer channels in time or in shaft angle; windows.

Two representations of a run (``WindowSpec.representation``):

``"raw"``
    the accelerometer samples as recorded, ``fs`` samples per second;
``"angle"``
    the same channels resampled to ``samples_per_rev`` samples per pinion
    revolution from the tach's once-per-revolution pulses, by
    :func:`diagnose.tsa.angular_resample` (computed order tracking [1]_: a
    spline of time versus angle through the pulses, the signal read there by
    B-spline interpolation, low-pass filtered first where the angular rate
    falls below ``fs``): the spalled tooth then passes at the same place in
    every revolution whatever the speed, and a window of ``length`` samples
    always spans ``length / samples_per_rev`` revolutions. Without a tach, a
    constant ``rpm`` gives the angle.

Windows are cut from a run's input after the run-level split
(:mod:`diagnose.models.runsplit`): a window never mixes runs, and all windows
of a run belong to the set of that run.

References
----------
.. [1] Fyfe, K. R. and Munck, E. D. S. (1997). Analysis of computed order
   tracking. Mechanical Systems and Signal Processing, 11(2), 187-205.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["REPRESENTATIONS", "WindowSpec", "model_input", "window_starts"]

REPRESENTATIONS = ("raw", "angle")


@dataclass(frozen=True, slots=True, kw_only=True)
class WindowSpec:
    """How windows are cut from a run.

    Parameters
    ----------
    representation : {"raw", "angle"}
        Time samples or pinion-angle samples (see the module docstring).
    length : int, default 2048
        Samples per window [-].
    samples_per_rev : int, default 512
        Angle samples per pinion revolution (``"angle"`` only) [-].
    stride : int, default 1024
        Samples between the starts of the windows cut for prediction [-].
    """

    representation: str
    length: int = 2048
    samples_per_rev: int = 512
    stride: int = 1024

    def __post_init__(self) -> None:
        if self.representation not in REPRESENTATIONS:
            raise ValueError(
                f"representation must be 'raw' or 'angle', got {self.representation!r}"
            )
        for name in ("length", "samples_per_rev", "stride"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 16):
                raise ValueError(f"{name} must be an integer >= 16, got {v!r}")

    def to_dict(self) -> dict[str, Any]:
        """Return the spec as a JSON-able dict."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> WindowSpec:
        """Rebuild a spec from :meth:`to_dict`."""
        return cls(**d)


def model_input(
    acc: NDArray[np.floating],
    fs: float,
    spec: WindowSpec,
    *,
    tach: NDArray[np.floating] | None = None,
    rpm: float | None = None,
) -> NDArray[np.float32]:
    """Return one run's input in the spec's representation.

    Parameters
    ----------
    acc : ndarray, shape (n_channels, n_samples)
        Accelerometer channels [m/s^2].
    fs : float
        Sampling rate [Hz].
    spec : WindowSpec
        The representation.
    tach : ndarray, shape (n_samples,), optional
        Once-per-revolution pinion tach (``"angle"``).
    rpm : float, optional
        Constant pinion speed [rev/min], used by ``"angle"`` without a tach.

    Returns
    -------
    ndarray of float32, shape (n_channels, n_out)
        ``n_out = n_samples`` for ``"raw"``; complete revolutions times
        ``samples_per_rev`` for ``"angle"``.
    """
    x = np.asarray(acc, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError(f"acc must have shape (n_channels, n_samples), got {x.shape}")
    if spec.representation == "raw":
        return x.astype(np.float32)
    from diagnose.tach import tach_pulse_times
    from diagnose.tsa import angular_resample

    if tach is not None:
        clock: dict[str, Any] = {
            "pulse_times": tach_pulse_times(np.asarray(tach, np.float64), fs)
        }
        if clock["pulse_times"].size < 2:
            raise ValueError(
                "the record holds less than one complete pinion revolution "
                "between tach pulses"
            )
    elif rpm is not None and rpm > 0:
        clock = {"rpm": rpm}
    else:
        raise ValueError(
            "the angle representation needs a pinion tach or a speed (rpm > 0)"
        )
    revs, _, _ = angular_resample(x, fs, samples_per_rev=spec.samples_per_rev, **clock)
    return revs.reshape(x.shape[0], -1).astype(np.float32)


def window_starts(n: int, length: int, stride: int) -> NDArray[np.int64]:
    """Start indices of the windows of ``length`` samples, ``stride`` apart.

    The last window ends at the last sample, so the whole input is covered;
    an input shorter than one window gives no window.

    Examples
    --------
    >>> window_starts(10, 4, 3).tolist()
    [0, 3, 6]
    >>> window_starts(11, 4, 3).tolist()
    [0, 3, 6, 7]
    """
    if n < length:
        return np.zeros(0, dtype=np.int64)
    starts = np.arange(0, n - length + 1, stride, dtype=np.int64)
    if starts[-1] != n - length:
        starts = np.append(starts, n - length)
    return starts


def n_revolutions(spec: WindowSpec) -> float:
    """Pinion revolutions per window (``"angle"``), or NaN for raw windows."""
    return (
        spec.length / spec.samples_per_rev
        if spec.representation == "angle"
        else math.nan
    )
