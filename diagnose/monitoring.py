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
    "HistoryScores",
    "MachineCalibration",
    "MachineHistory",
    "MonitoredDetector",
    "calibrate_machine",
    "calibrate_pooled",
    "common_orders",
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


def common_orders(
    arrays: Sequence[NDArray[np.float64]],
) -> list[NDArray[np.float64]]:
    """Bring one-revolution signals to one length, keeping their common orders.

    Parameters
    ----------
    arrays : sequence of ndarray, each shape (..., n_i)
        Periodic signals over one revolution, of possibly different lengths.

    Returns
    -------
    list of ndarray, each shape (..., min n_i)
        Unchanged if all lengths agree; else each keeps its orders below the
        shortest one's Nyquist order (exact resampling of a band-limited
        periodic signal).
    """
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
    arrays = common_orders([d, *(history.differences[i] for i in idx)])
    peak = monitored_peak(
        arrays[0], np.stack(arrays[1:]), n_teeth=n_teeth, window_teeth=window_teeth
    )
    return peak.ratio_db


@dataclass(frozen=True, slots=True)
class HistoryScores:
    """Leave-one-out scores of a machine's healthy runs (:func:`history_scores`).

    Attributes
    ----------
    scores : ndarray, shape (n_scores, n_channels)
        Monitored scores [dB].
    run : ndarray of int, shape (n_scores,)
        The healthy run each score belongs to (its index in the history, or
        any id that groups the scores of one run, e.g. several noise draws).
    rpm : ndarray, shape (n_scores,)
        That run's speed [rpm].
    """

    scores: NDArray[np.float64]
    run: NDArray[np.int64]
    rpm: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.run.size)

    def without(self, run: int) -> HistoryScores:
        """Return the scores of every run but ``run``."""
        keep = self.run != run
        return HistoryScores(self.scores[keep], self.run[keep], self.rpm[keep])

    @classmethod
    def concatenate(cls, parts: Sequence[HistoryScores]) -> HistoryScores:
        """Join several (e.g. one per noise draw, with the same run ids)."""
        n_ch = max((p.scores.shape[1] for p in parts), default=0)
        return cls(
            np.concatenate([p.scores for p in parts]).reshape(-1, n_ch),
            np.concatenate([p.run for p in parts]).astype(np.int64),
            np.concatenate([p.rpm for p in parts]),
        )


def history_scores(
    history: MachineHistory,
    *,
    n_teeth: int,
    n_references: int = 3,
    speed_tolerance: float = 0.1,
    window_teeth: float = WINDOW_TEETH,
) -> HistoryScores:
    """Leave-one-out scores of a machine's healthy runs.

    Each healthy run is scored against the machine's *other* healthy runs
    (:func:`monitored_score` with ``exclude``); runs with no other run
    within ``speed_tolerance`` give no score. These are the null scores the
    monitored threshold is calibrated on.
    """
    rows, runs = [], []
    for j, d in enumerate(history.differences):
        s = monitored_score(
            d, float(history.rpm[j]), history, n_teeth=n_teeth,
            n_references=n_references, speed_tolerance=speed_tolerance,
            window_teeth=window_teeth, exclude=j,
        )  # fmt: skip
        if s is not None:
            rows.append(s)
            runs.append(j)
    n_ch = history.differences[0].shape[0] if len(history) else 0
    idx = np.asarray(runs, dtype=np.int64)
    return HistoryScores(
        np.asarray(rows, dtype=np.float64).reshape(len(rows), n_ch),
        idx,
        np.asarray(history.rpm, dtype=np.float64)[idx],
    )


@dataclass(frozen=True, slots=True)
class MachineCalibration:
    """One machine's monitored threshold (:func:`calibrate_machine`).

    Attributes
    ----------
    calibration : Calibration
        The threshold on the largest standardised channel score.
    null : HistoryScores
        The leave-one-out scores it was set on.
    speed_tolerance : float
        Which null scores count as "at the same speed" [-].
    normalise_speed : bool
        Whether each score is first taken relative to the median null score
        at its speed.
    """

    calibration: Calibration
    null: HistoryScores
    speed_tolerance: float
    normalise_speed: bool

    def offset(self, rpm: float) -> NDArray[np.float64] | None:
        """Median null score per channel at speed ``rpm`` [dB] (0 if not normalised).

        None when no null score lies within ``speed_tolerance`` of ``rpm``.
        """
        return _offset(self.null, rpm, self.speed_tolerance, self.normalise_speed)

    def exceedance(self, scores: ArrayLike, rpm: ArrayLike) -> NDArray[np.float64]:
        """Statistic minus threshold of scores (n, n_channels) at speeds (n,).

        > 0 flags a spall [healthy std]; NaN where no offset exists.
        """
        s = np.atleast_2d(np.asarray(scores, dtype=np.float64))
        v = np.broadcast_to(np.asarray(rpm, dtype=np.float64), (s.shape[0],))
        out = np.full(s.shape[0], np.nan)
        for i in range(s.shape[0]):
            off = self.offset(float(v[i]))
            if off is not None and np.all(np.isfinite(s[i])):
                out[i] = self.calibration.exceedance((s[i] - off)[None])[0]
        return out


def _offset(
    null: HistoryScores, rpm: float, tolerance: float, normalise: bool
) -> NDArray[np.float64] | None:
    if not normalise:
        return np.zeros(null.scores.shape[1])
    near = np.abs(np.log(null.rpm / rpm)) <= np.log1p(tolerance) + 1e-12
    if not np.any(near):
        return None
    out: NDArray[np.float64] = np.median(null.scores[near], axis=0)
    return out


def _normalised(
    null: HistoryScores, tolerance: float, normalise: bool
) -> NDArray[np.float64]:
    """Null scores relative to the median of the *other* runs' scores at their speed.

    Leaving the run's own scores out of its offset keeps the calibration
    scores as spread as a fresh run's would be. Rows with no other run at
    their speed are NaN.
    """
    if not normalise:
        return null.scores
    out = np.full_like(null.scores, np.nan)
    for j in np.unique(null.run):
        rows = null.run == j
        off = _offset(null.without(int(j)), float(null.rpm[rows][0]), tolerance, True)
        if off is not None:
            out[rows] = null.scores[rows] - off
    return out


def calibrate_machine(
    null: HistoryScores,
    *,
    false_alarm: float,
    speed_tolerance: float = 0.1,
    normalise_speed: bool = True,
) -> MachineCalibration:
    """Set one machine's monitored threshold on its leave-one-out scores.

    Parameters
    ----------
    null : HistoryScores
        :func:`history_scores` of the machine (several noise draws may be
        joined: each run counts once, :func:`diagnose.thresholds.calibrate`
        with ``groups``).
    false_alarm : float
        Rate to set the threshold for [-]; needs at least
        :func:`~diagnose.thresholds.min_healthy_runs` scored runs.
    speed_tolerance : float, default 0.1
        Which scores count as "at the same speed" [-].
    normalise_speed : bool, default True
        Take every score relative to the median of the machine's other
        healthy scores at its speed first, so that one threshold holds at
        every speed (the score's healthy level grows with speed).

    Returns
    -------
    MachineCalibration
    """
    z = _normalised(null, speed_tolerance, normalise_speed)
    ok = np.all(np.isfinite(z), axis=1)
    cal = calibrate(z[ok], false_alarm=false_alarm, groups=null.run[ok])
    return MachineCalibration(cal, null, speed_tolerance, normalise_speed)


def calibrate_pooled(
    nulls: Sequence[HistoryScores],
    *,
    false_alarm: float,
    speed_tolerance: float = 0.1,
    normalise_speed: bool = True,
) -> list[MachineCalibration]:
    """One threshold from the leave-one-out scores of several machines.

    Each machine keeps its own speed offsets; the threshold is set on all
    machines' normalised scores together, each run counting once.
    """
    z, groups = [], []
    for m, null in enumerate(nulls):
        zm = _normalised(null, speed_tolerance, normalise_speed)
        ok = np.all(np.isfinite(zm), axis=1)
        z.append(zm[ok])
        groups.append(m * 10**9 + null.run[ok])
    cal = calibrate(
        np.concatenate(z), false_alarm=false_alarm, groups=np.concatenate(groups)
    )
    return [
        MachineCalibration(cal, null, speed_tolerance, normalise_speed)
        for null in nulls
    ]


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
    normalise_speed : bool, default True
        Take each score relative to the machine's median healthy score at
        that speed before thresholding (:func:`calibrate_machine`), so one
        threshold per machine holds at every speed; needs two or more
        healthy runs at each speed monitored.

    Attributes
    ----------
    histories_ : dict
        Machine id -> :class:`MachineHistory`.
    calibrations_ : dict
        Machine id -> :class:`MachineCalibration` (sharing one
        :class:`~diagnose.thresholds.Calibration` with
        ``threshold_scope="pooled"``).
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
        normalise_speed: bool = True,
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
        self.normalise_speed = normalise_speed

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
        ids = self._machines(machines, np.shape(X)[0])
        return self._scores_rpm(X, ids)[0]

    def _scores_rpm(
        self, X: ArrayLike, ids: NDArray[np.generic]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False, allow_nd=True)
        lay = self._layout(X)
        if lay.names != self.channel_names_:
            raise ValueError(
                f"X has channels {lay.names}, fitted on {self.channel_names_}"
            )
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
                stacklevel=3,
            )
        return out, rpm

    def decision_function(
        self, X: ArrayLike, *, machines: ArrayLike
    ) -> NDArray[np.float64]:
        """Largest standardised channel score minus the machine's threshold.

        > 0 flags a spall [healthy std]; NaN where there is no reference
        (or, with ``normalise_speed``, no healthy score at the run's speed).
        """
        ids = self._machines(machines, np.shape(X)[0])
        s, rpm = self._scores_rpm(X, ids)
        out = np.full(s.shape[0], np.nan)
        for m in dict.fromkeys(ids.tolist()):
            sel = ids == m
            out[sel] = self.calibrations_[m].exceedance(s[sel], rpm[sel])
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
        self, null: dict[object, HistoryScores]
    ) -> dict[object, MachineCalibration]:
        if self.threshold_scope not in SCOPES:
            raise ValueError(
                f"threshold_scope must be one of {SCOPES}, got {self.threshold_scope!r}"
            )
        fa, tol = float(self.false_alarm), float(self.speed_tolerance)
        norm = bool(self.normalise_speed)
        if self.threshold_scope == "pooled":
            cals = calibrate_pooled(
                list(null.values()), false_alarm=fa, speed_tolerance=tol,
                normalise_speed=norm,
            )  # fmt: skip
            return dict(zip(null, cals, strict=True))
        out = {}
        for m, scores in null.items():
            try:
                out[m] = calibrate_machine(
                    scores, false_alarm=fa, speed_tolerance=tol, normalise_speed=norm
                )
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
