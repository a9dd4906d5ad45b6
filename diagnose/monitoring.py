r"""The monitored detector: each machine compared with its own healthy past.

Field monitoring knows a machine's history. A gear pair's manufacturing
errors, supports and sensor path give its healthy vibration a pattern of its
own, and that pattern, not a fault, is most of what separates one machine's
synchronous average from another's (``docs/detectability.md``). The
monitored detector therefore takes, for each machine,

* the **reference**: the pinion TSA difference signals of the machine's own
  healthy runs (:class:`MachineHistory`); a run under test is compared with
  the ``n_references`` of them nearest in speed (within
  ``speed_tolerance``, :func:`reference_indices`), by
  :func:`diagnose.localisation.monitored_peak`: the least-squares fit by the
  references is removed (absorbing a change of load or gain), and the
  peak-to-median energy of what is left in a two-tooth window is the score,
  per channel, in dB;
* the **threshold**: from the same machine's healthy runs, each scored
  against the others (leave one out, :func:`history_scores`), set for the
  stated false-alarm rate by the order-statistic rule of
  :mod:`diagnose.thresholds` on the largest standardised channel score. A
  machine with too few healthy runs for the rate is refused, unless
  ``threshold_scope="pooled"``: one threshold from the leave-one-out scores
  of all machines (each still against its own reference).

Every run needs a tach: the references and the run under test are resampled
to the pinion angle from its edges (:func:`diagnose.baseline.track_shafts`).
Difference signals of different samples per revolution are compared on their
common orders.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted, validate_data

from diagnose._validate import integer, positive_number, tooth_count, unit_fraction
from diagnose.baseline import track_shafts
from diagnose.channels import ChannelLayout, channel_layout
from diagnose.localisation import WINDOW_TEETH, monitored_peak
from diagnose.synchronous import synchronous_signals
from diagnose.thresholds import Calibration, calibrate

__all__ = [
    "MachineHistory",
    "MonitoredDetector",
    "history_scores",
    "monitored_score",
    "reference_indices",
    "run_difference",
]

SCOPES = ("machine", "pooled")


@dataclass(frozen=True, slots=True)
class MachineHistory:
    """One machine's healthy references.

    Attributes
    ----------
    differences : tuple of ndarray, each shape (n_channels, samples_per_rev)
        Pinion TSA difference signals of its healthy runs [unit].
    rpm : ndarray, shape (n_runs,)
        Their mean pinion speeds [rpm].
    """

    differences: tuple[NDArray[np.float64], ...]
    rpm: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.differences)


def run_difference(
    x: ArrayLike,
    tach: ArrayLike,
    fs: float,
    *,
    z_pinion: int,
    z_gear: int,
    pulses_per_rev: int = 1,
) -> tuple[NDArray[np.float64], float]:
    """Pinion TSA difference signals of one run, order-tracked, and its speed.

    Parameters
    ----------
    x : array_like, shape (n_channels, n_samples)
        Accelerometer channels [unit].
    tach : array_like, shape (n_samples,)
        Tach channel [V].
    fs : float
        Sampling rate [Hz].
    z_pinion, z_gear : int
        Tooth counts [-].
    pulses_per_rev : int, default 1
        Tach pulses per pinion revolution [-].

    Returns
    -------
    difference : ndarray, shape (n_channels, samples_per_rev)
        :attr:`diagnose.synchronous.SynchronousSignals.difference` [unit].
    rpm : float
        Mean pinion speed [rpm].
    """
    pin, _ = track_shafts(
        x, tach, fs, z_pinion=z_pinion, z_gear=z_gear,
        pulses_per_rev=pulses_per_rev, gear=False,
    )  # fmt: skip
    return synchronous_signals(pin.revs, n_teeth=z_pinion).difference, pin.rpm


def reference_indices(
    rpm_refs: ArrayLike,
    rpm: float,
    *,
    n_references: int = 3,
    speed_tolerance: float = 0.1,
    exclude: int | None = None,
) -> NDArray[np.intp]:
    r"""Which healthy runs serve as the reference for a run at speed ``rpm``.

    Parameters
    ----------
    rpm_refs : array_like, shape (n_runs,)
        Speeds of the machine's healthy runs [rpm].
    rpm : float
        Speed of the run under test [rpm].
    n_references : int, default 3
        Most references to use [-].
    speed_tolerance : float, default 0.1
        Largest relative speed difference :math:`|\ln(v_r / v)|` of a
        reference [-].
    exclude : int, optional
        Index of a run to leave out (the run itself, when scoring a healthy
        run against the others).

    Returns
    -------
    ndarray of int
        Up to ``n_references`` indices, nearest speed first; empty if no run
        lies within the tolerance.
    """
    v = np.asarray(rpm_refs, dtype=np.float64)
    gap = np.abs(np.log(v / float(rpm)))
    ok = gap <= np.log1p(speed_tolerance) + 1e-12
    if exclude is not None:
        ok[exclude] = False
    idx = np.flatnonzero(ok)
    return idx[np.argsort(gap[idx], kind="stable")][:n_references]


def _common_orders(
    arrays: Sequence[NDArray[np.float64]],
) -> list[NDArray[np.float64]]:
    """Bring periodic signals to one length, keeping only their common orders."""
    n = min(a.shape[-1] for a in arrays)
    if all(a.shape[-1] == n for a in arrays):
        return list(arrays)
    k = n // 2 + 1
    out = []
    for a in arrays:
        c = np.fft.rfft(a, axis=-1, norm="forward")[..., :k].copy()
        c[..., -1] = 0.0  # an order at the new Nyquist has no phase to keep
        out.append(np.fft.irfft(c, n=n, axis=-1, norm="forward"))
    return out


def monitored_score(
    d: NDArray[np.float64],
    rpm: float,
    history: MachineHistory,
    *,
    n_teeth: int,
    n_references: int = 3,
    speed_tolerance: float = 0.1,
    window_teeth: float = WINDOW_TEETH,
    exclude: int | None = None,
) -> NDArray[np.float64] | None:
    """Score of one run against its machine's history, per channel [dB].

    Parameters
    ----------
    d : ndarray, shape (n_channels, samples_per_rev)
        The run's pinion TSA difference signals [unit].
    rpm : float
        Its mean pinion speed [rpm].
    history : MachineHistory
        The machine's healthy references.
    n_teeth : int
        Pinion teeth [-].
    n_references, speed_tolerance, exclude
        See :func:`reference_indices`.
    window_teeth : float, default 2.0
        Window of :func:`diagnose.localisation.monitored_peak` [tooth pitches].

    Returns
    -------
    ndarray, shape (n_channels,) or None
        :attr:`~diagnose.localisation.Localisation.ratio_db` of
        :func:`~diagnose.localisation.monitored_peak`; None when no healthy
        run of the machine lies within ``speed_tolerance``.
    """
    idx = reference_indices(
        history.rpm, rpm, n_references=n_references,
        speed_tolerance=speed_tolerance, exclude=exclude,
    )  # fmt: skip
    if idx.size == 0:
        return None
    arrays = _common_orders([d, *(history.differences[i] for i in idx)])
    peak = monitored_peak(
        arrays[0], np.stack(arrays[1:]), n_teeth=n_teeth, window_teeth=window_teeth
    )
    return peak.ratio_db


def history_scores(
    history: MachineHistory,
    *,
    n_teeth: int,
    n_references: int = 3,
    speed_tolerance: float = 0.1,
    window_teeth: float = WINDOW_TEETH,
) -> NDArray[np.float64]:
    """Leave-one-out scores of a machine's healthy runs, shape (n_scored, n_channels).

    Each healthy run is scored against the machine's *other* healthy runs
    (:func:`monitored_score` with ``exclude``); runs with no other run
    within ``speed_tolerance`` give no score. These are the null scores the
    monitored threshold is calibrated on.
    """
    out = []
    for j, d in enumerate(history.differences):
        s = monitored_score(
            d, float(history.rpm[j]), history, n_teeth=n_teeth,
            n_references=n_references, speed_tolerance=speed_tolerance,
            window_teeth=window_teeth, exclude=j,
        )  # fmt: skip
        if s is not None:
            out.append(s)
    n_ch = history.differences[0].shape[0] if len(history) else 0
    return np.asarray(out, dtype=np.float64).reshape(len(out), n_ch)


class MonitoredDetector(BaseEstimator):
    """Spall detector with a reference and a threshold per machine (module docstring).

    ``fit`` takes healthy runs only, with the machine each belongs to;
    ``decision_function`` and ``predict`` take runs with their machines,
    which must have been seen in ``fit``. The input is 3-D with a tach
    (:mod:`diagnose.channels`). This is not a stateless transformer: what it
    learns is each machine's history, so machines, not runs, are the unit a
    split must keep together.

    Parameters
    ----------
    fs : float, default 10000.0
        Sampling frequency [Hz].
    z_pinion, z_gear : int, default 27, 31
        Tooth counts [-].
    channels : sequence of str, optional
        Names of the rows of X.
    tach : int or str, default -1
        Row of the tach (index or name); a tach is required.
    pulses_per_rev : int, default 1
        Tach pulses per pinion revolution [-].
    false_alarm : float, default 0.05
        False-alarm rate the threshold is set for [-].
    threshold_scope : {"machine", "pooled"}, default "machine"
        Calibrate each machine on its own leave-one-out scores (needs
        :func:`~diagnose.thresholds.min_healthy_runs` scored runs per
        machine: 19 for 5 %), or all machines on their pooled scores.
    n_references : int, default 3
        Healthy references per comparison [-].
    speed_tolerance : float, default 0.1
        Largest relative speed difference of a reference [-].
    window_teeth : float, default 2.0
        Localisation window [pinion tooth pitches].

    Attributes
    ----------
    histories_ : dict
        Machine id -> :class:`MachineHistory`.
    calibrations_ : dict
        Machine id -> :class:`~diagnose.thresholds.Calibration` (the same
        object for every machine with ``threshold_scope="pooled"``).
    channel_names_ : tuple of str
        Accelerometer channels.
    n_features_in_ : int
        Channels per run.
    """

    def __init__(
        self,
        fs: float = 10_000.0,
        z_pinion: int = 27,
        z_gear: int = 31,
        channels: Sequence[str] | None = None,
        tach: int | str = -1,
        pulses_per_rev: int = 1,
        false_alarm: float = 0.05,
        threshold_scope: str = "machine",
        n_references: int = 3,
        speed_tolerance: float = 0.1,
        window_teeth: float = WINDOW_TEETH,
    ) -> None:
        self.fs = fs
        self.z_pinion = z_pinion
        self.z_gear = z_gear
        self.channels = channels
        self.tach = tach
        self.pulses_per_rev = pulses_per_rev
        self.false_alarm = false_alarm
        self.threshold_scope = threshold_scope
        self.n_references = n_references
        self.speed_tolerance = speed_tolerance
        self.window_teeth = window_teeth

    def fit(
        self, X: ArrayLike, y: object = None, *, machines: ArrayLike
    ) -> MonitoredDetector:
        """Learn each machine's reference and threshold from its healthy runs.

        Parameters
        ----------
        X : array_like, shape (n_runs, n_channels, n_samples)
            Healthy runs only.
        y : ignored
            Labels are never used: only healthy runs may be passed.
        machines : array_like, shape (n_runs,)
            Machine id of each run.

        Returns
        -------
        self
        """
        X = validate_data(self, X, dtype=np.float64, allow_nd=True)
        lay = self._layout(X)
        ids = self._machines(machines, X.shape[0])
        self.channel_names_ = lay.names
        diffs, rpm = self._differences(X, lay)
        histories: dict[object, MachineHistory] = {}
        for m in dict.fromkeys(ids.tolist()):
            sel = np.flatnonzero(ids == m)
            histories[m] = MachineHistory(tuple(diffs[i] for i in sel), rpm[sel])
        null = {
            m: history_scores(h, **self._score_options()) for m, h in histories.items()
        }
        self.histories_ = histories
        self.calibrations_ = self._calibrate(null)
        return self

    def scores(self, X: ArrayLike, *, machines: ArrayLike) -> NDArray[np.float64]:
        """Per-channel monitored scores [dB], shape (n_runs, n_channels).

        NaN rows where the machine has no healthy run within
        ``speed_tolerance`` of the run's speed.
        """
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False, allow_nd=True)
        lay = self._layout(X)
        if lay.names != self.channel_names_:
            raise ValueError(
                f"X has channels {lay.names}, fitted on {self.channel_names_}"
            )
        ids = self._machines(machines, X.shape[0])
        unknown = sorted(set(ids.tolist()) - set(self.histories_), key=str)
        if unknown:
            raise ValueError(
                f"machine(s) {unknown} have no healthy history: fit on their "
                f"healthy runs first"
            )
        diffs, rpm = self._differences(X, lay)
        out = np.full((X.shape[0], len(lay.names)), np.nan)
        for i, (d, v, m) in enumerate(zip(diffs, rpm, ids, strict=True)):
            s = monitored_score(d, v, self.histories_[m], **self._score_options())
            if s is not None:
                out[i] = s
        missing = int(np.isnan(out[:, 0]).sum())
        if missing:
            warnings.warn(
                f"{missing} run(s) have no healthy reference of their machine within "
                f"{self.speed_tolerance:g} of their speed; their decision is NaN",
                UserWarning,
                stacklevel=2,
            )
        return out

    def decision_function(
        self, X: ArrayLike, *, machines: ArrayLike
    ) -> NDArray[np.float64]:
        """Largest standardised channel score minus the machine's threshold.

        > 0 flags a spall [healthy std]; NaN where there is no reference.
        """
        ids = self._machines(machines, np.shape(X)[0])
        s = self.scores(X, machines=ids)
        out = np.full(s.shape[0], np.nan)
        for m in dict.fromkeys(ids.tolist()):
            sel = ids == m
            out[sel] = self.calibrations_[m].exceedance(s[sel])
        return out

    def predict(self, X: ArrayLike, *, machines: ArrayLike) -> NDArray[np.int64]:
        """1 where a spall is flagged, 0 otherwise (also where no reference exists)."""
        return (
            np.nan_to_num(self.decision_function(X, machines=machines), nan=-1.0) > 0
        ).astype(np.int64)

    # ------------------------------------------------------------------ #
    def _score_options(self) -> dict[str, object]:
        return {
            "n_teeth": tooth_count(self.z_pinion, "z_pinion"),
            "n_references": integer(self.n_references, "n_references", minimum=1),
            "speed_tolerance": unit_fraction(self.speed_tolerance, "speed_tolerance"),
            "window_teeth": positive_number(self.window_teeth, "window_teeth"),
        }

    def _calibrate(
        self, null: dict[object, NDArray[np.float64]]
    ) -> dict[object, Calibration]:
        if self.threshold_scope not in SCOPES:
            raise ValueError(
                f"threshold_scope must be one of {SCOPES}, got {self.threshold_scope!r}"
            )
        if self.threshold_scope == "pooled":
            pooled = calibrate(
                np.concatenate(list(null.values())), false_alarm=self.false_alarm
            )
            return dict.fromkeys(null, pooled)
        out = {}
        for m, scores in null.items():
            try:
                out[m] = calibrate(scores, false_alarm=self.false_alarm)
            except ValueError as exc:
                raise ValueError(
                    f"machine {m!r}: {exc} (healthy runs with a same-speed reference; "
                    f"or use threshold_scope='pooled')"
                ) from None
        return out

    def _layout(self, X: NDArray[np.float64]) -> ChannelLayout:
        positive_number(self.fs, "fs")
        tooth_count(self.z_gear, "z_gear")
        integer(self.pulses_per_rev, "pulses_per_rev", minimum=1)
        if X.ndim != 3:
            raise ValueError(
                f"X must have shape (n_runs, n_channels, n_samples) with a tach row, "
                f"got {X.shape}"
            )
        if self.tach is None:
            raise ValueError("the monitored detector needs a tach channel (tach=...)")
        return channel_layout(X.shape[1], self.channels, self.tach)

    @staticmethod
    def _machines(machines: ArrayLike, n: int) -> NDArray[np.generic]:
        ids = np.asarray(machines)
        if ids.shape != (n,):
            raise ValueError(f"machines must have shape ({n},), got {ids.shape}")
        return ids

    def _differences(
        self, X: NDArray[np.float64], lay: ChannelLayout
    ) -> tuple[list[NDArray[np.float64]], NDArray[np.float64]]:
        acc = list(lay.accelerometers)
        assert lay.tach is not None
        diffs, rpm = [], np.empty(X.shape[0])
        for i in range(X.shape[0]):
            d, rpm[i] = run_difference(
                X[i, acc], X[i, lay.tach], float(self.fs), z_pinion=int(self.z_pinion),
                z_gear=int(self.z_gear), pulses_per_rev=self.pulses_per_rev,
            )  # fmt: skip
            diffs.append(d)
        return diffs, rpm
