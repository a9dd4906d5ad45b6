"""The multi-channel input contract of the ``diagnose`` estimators.

:class:`~diagnose.features.GearFeatures`, :class:`~diagnose.baseline.PhysicsDetector`
and :class:`~diagnose.monitoring.MonitoredDetector` take either

* ``X`` of shape ``(n_runs, n_samples)`` (one accelerometer channel per run,
  no tach; the form they always took), or
* ``X`` of shape ``(n_runs, n_channels, n_samples)``: several channels of each
  run, as a dataset stores them (``Dataset.signals``, channels
  ``acc_pinion_x, acc_pinion_y, acc_gear_x, acc_gear_y, tach``) or a
  :class:`~diagnose.io.Recording` holds them (``data``, plus its ``tach``
  stacked as a row).

With 3-D input the estimator parameters ``channels`` (names of the rows,
default ``ch0, ch1, ...``) and ``tach`` (the index or name of the tach row,
or None) say what each row is; every row but the tach is an accelerometer.
:func:`channel_layout` applies that rule once for all of them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["ChannelLayout", "channel_layout", "run_layout"]


@dataclass(frozen=True, slots=True)
class ChannelLayout:
    """Which rows of 3-D input are accelerometers and which is the tach.

    Attributes
    ----------
    names : tuple of str
        Names of the accelerometer rows, in order.
    accelerometers : tuple of int
        Their row indices.
    tach : int or None
        Row index of the tach, or None.
    """

    names: tuple[str, ...]
    accelerometers: tuple[int, ...]
    tach: int | None


def channel_layout(
    n_channels: int, channels: Sequence[str] | None, tach: int | str | None
) -> ChannelLayout:
    """Resolve the ``channels`` and ``tach`` parameters against 3-D input.

    Parameters
    ----------
    n_channels : int
        Rows per run in ``X`` (its axis 1) [-].
    channels : sequence of str, optional
        Names of the rows; default ``ch0, ch1, ...``.
    tach : int, str or None
        Row index (negative counts from the end) or name of the tach row.

    Returns
    -------
    ChannelLayout

    Raises
    ------
    ValueError
        One line naming the mismatch (wrong number of names, duplicate
        names, unknown tach, no accelerometer left).

    Examples
    --------
    >>> lay = channel_layout(3, ("acc_x", "acc_y", "tach"), "tach")
    >>> lay.names, lay.accelerometers, lay.tach
    (('acc_x', 'acc_y'), (0, 1), 2)
    """
    if channels is None:
        names = tuple(f"ch{k}" for k in range(n_channels))
    else:
        if isinstance(channels, str) or not all(isinstance(c, str) for c in channels):
            raise ValueError(f"channels must be a sequence of names, got {channels!r}")
        names = tuple(channels)
        if len(names) != n_channels:
            raise ValueError(
                f"channels names {len(names)} row(s) but X has {n_channels} channel(s)"
                f" per run (axis 1)"
            )
        if len(set(names)) != len(names):
            raise ValueError(f"channels must be distinct, got {names!r}")
    index: int | None
    if tach is None:
        index = None
    elif isinstance(tach, str):
        if tach not in names:
            raise ValueError(f"tach {tach!r} is not one of the channels {names!r}")
        index = names.index(tach)
    elif isinstance(tach, int | np.integer) and not isinstance(tach, bool):
        if not -n_channels <= tach < n_channels:
            raise ValueError(
                f"tach index {tach} is outside the {n_channels} channel(s) of X"
            )
        index = int(tach) % n_channels
    else:
        raise ValueError(f"tach must be a channel index, a name or None, got {tach!r}")
    acc = tuple(k for k in range(n_channels) if k != index)
    if not acc:
        raise ValueError("X holds no accelerometer channel besides the tach")
    return ChannelLayout(tuple(names[k] for k in acc), acc, index)


def run_layout(
    shape: tuple[int, ...],
    channels: Sequence[str] | None,
    tach: str | int | None,
    rpm: object,
    *,
    two_d: str,
) -> ChannelLayout:
    """Return the layout of 3-D input ``(n_runs, n_channels, n_samples)``.

    The shared check of the estimators that take several channels a run
    (``GearFeatures``, ``PhysicsDetector``): 3-D input, and a tach when the
    speed is to come from each run (``rpm`` given as a string mode).
    ``two_d`` names the estimator's 2-D form in the error message.
    """
    if len(shape) != 3:
        raise ValueError(
            f"X must have shape {two_d} or (n_runs, n_channels, n_samples), got {shape}"
        )
    lay = channel_layout(shape[1], channels, tach)
    if lay.tach is None and isinstance(rpm, str):
        raise ValueError(
            "with 3-D X each run's speed comes from its tach: give tach= (or "
            "one nominal rpm for every run)"
        )
    return lay
