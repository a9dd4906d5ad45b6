r"""Detection thresholds set for a stated false-alarm rate on healthy runs.

A detector's threshold means something only if it says how often a healthy
machine will cross it. :func:`conformal_threshold` sets it at an order
statistic of the scores of ``n`` healthy calibration runs: with
:math:`k = \lceil (1 - \alpha)(n + 1) \rceil`, the threshold is the
:math:`k`-th smallest score. For a fresh healthy run exchangeable with the
calibration runs (the same population: same machine or fleet, same speed band
and noise level), whatever the scores' distribution,

.. math::
    \alpha - \frac{1}{n + 1} \;<\; P(\text{fresh score} > t) \;=\;
    \frac{n + 1 - k}{n + 1} \;\le\; \alpha

(the lower bound for continuous scores; ties only lower the rate). This is the
split-conformal rule of Vovk et al. [1]_ (see also Lei et al. [2]_). It needs
:math:`k \le n`, i.e. at least :math:`\lceil 1/\alpha \rceil - 1` healthy
runs: 19 for 5 %, 99 for 1 % (:func:`min_healthy_runs`); with fewer, the
highest healthy score is not high enough, and :func:`conformal_threshold`
refuses rather than extrapolate.

Why an order statistic and not a fitted tail (a Gaussian's mean + 3σ, or a
generalised Pareto tail): the guarantee above holds for any distribution,
and the scores here are not Gaussian (log-ratios of powers with a floor,
peak statistics, maxima over channels). A fitted tail would reach rates below
:math:`1/n` only by trusting its shape where there are no data to check it;
the refusal says honestly that more healthy runs are needed.

Conditionally on one calibration set the realised rate varies: it is
:math:`\mathrm{Beta}(n + 1 - k, k)` distributed, so the count of false alarms
among ``m`` fresh runs is beta-binomial (:func:`false_alarm_interval`; a
binomial when every fresh run has its own calibration).

Several scores per run (channels, shafts) are combined by
:class:`Calibration`: each component is standardised by its healthy mean and
standard deviation, and the largest standardised value is the run's
statistic, thresholded as above, so that the stated rate is that of the whole
detector, not of each component. (The standardisation is fitted on the same
runs; its effect on the guarantee is of order :math:`1/n`, and the tests
measure the realised rate.)

References
----------
.. [1] Vovk, V., Gammerman, A. and Shafer, G. (2005). Algorithmic Learning in a
   Random World. Springer, New York. Ch. 2 (conformal prediction).
.. [2] Lei, J., G'Sell, M., Rinaldo, A., Tibshirani, R. J. and Wasserman, L.
   (2018). Distribution-free predictive inference for regression. J. Am.
   Stat. Assoc., 113(523), 1094-1111. https://doi.org/10.1080/01621459.2017.1307116
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Calibration",
    "calibrate",
    "conformal_threshold",
    "false_alarm_interval",
    "guaranteed_false_alarm",
    "min_healthy_runs",
]

# (1 - alpha)(n + 1) is an integer for round rates; keep float rounding from
# pushing it one order statistic higher.
_EPS = 1e-9


def _rate(false_alarm: object) -> float:
    """Return a false-alarm rate in (0, 1) as a float, or raise a one-line error."""
    if isinstance(false_alarm, bool) or not isinstance(
        false_alarm, int | float | np.floating
    ):
        raise ValueError(f"false_alarm must be a number in (0, 1), got {false_alarm!r}")
    fa = float(false_alarm)
    if not (0.0 < fa < 1.0):
        raise ValueError(f"false_alarm must be a number in (0, 1), got {false_alarm!r}")
    return fa


def min_healthy_runs(false_alarm: float) -> int:
    r"""Fewest healthy runs that can calibrate ``false_alarm`` [-].

    Parameters
    ----------
    false_alarm : float
        Wanted false-alarm rate :math:`\alpha` in (0, 1) [-].

    Returns
    -------
    int
        :math:`\lceil 1/\alpha \rceil - 1` (19 for 0.05, 99 for 0.01).

    Examples
    --------
    >>> min_healthy_runs(0.05), min_healthy_runs(0.01)
    (19, 99)
    """
    fa = _rate(false_alarm)
    return max(1, math.ceil(1.0 / fa - _EPS) - 1)


def _rank(n: int, fa: float) -> int:
    """Return the 1-based rank ceil((1 - fa)(n + 1)) of the threshold."""
    return math.ceil((1.0 - fa) * (n + 1) - _EPS)


def guaranteed_false_alarm(n_healthy: int, false_alarm: float) -> float:
    r"""Return the false-alarm rate :func:`conformal_threshold` guarantees on n runs.

    Parameters
    ----------
    n_healthy : int
        Calibration runs [-] (at least :func:`min_healthy_runs`).
    false_alarm : float
        Rate asked [-].

    Returns
    -------
    float
        :math:`(n + 1 - k)/(n + 1) \le \alpha`, the probability that a fresh
        healthy score exceeds the threshold (continuous scores).

    Examples
    --------
    >>> [round(guaranteed_false_alarm(n, 0.05), 6) for n in (19, 30)]
    [0.05, 0.032258]
    """
    fa = _rate(false_alarm)
    k = _rank(int(n_healthy), fa)
    return (n_healthy + 1 - k) / (n_healthy + 1)


def _group_weights(n: int, groups: ArrayLike | None) -> tuple[NDArray[np.float64], int]:
    """Weight of each score (1 / size of its group) and the number of groups."""
    if groups is None:
        return np.ones(n), n
    g = np.asarray(groups).ravel()
    if g.shape != (n,):
        raise ValueError(f"groups must have one entry per score ({n}), got {g.shape}")
    _, inverse, counts = np.unique(g, return_inverse=True, return_counts=True)
    return 1.0 / counts[inverse], int(counts.size)


def conformal_threshold(
    healthy_scores: ArrayLike, false_alarm: float, *, groups: ArrayLike | None = None
) -> float:
    r"""Return a threshold a fresh healthy score exceeds with probability <= rate.

    Parameters
    ----------
    healthy_scores : array_like, shape (n,)
        Scores of ``n`` healthy calibration runs, larger meaning more
        suspicious [any unit]. Must be finite.
    false_alarm : float
        Wanted false-alarm rate :math:`\alpha` in (0, 1) [-].
    groups : array_like, shape (n,), optional
        The unit each score belongs to, when scores come in groups that are
        not exchangeable with a fresh one *individually*: several runs of
        one machine (for a fresh machine), several noise draws of one run
        (for a fresh run). Each group then counts once: its scores share a
        weight of 1, and the rule below is applied to the weighted scores
        with :math:`n` the number of groups.

    Returns
    -------
    float
        The :math:`\lceil (1-\alpha)(n+1) \rceil`-th smallest score (with
        groups: the smallest score whose cumulative weight reaches
        :math:`(1-\alpha)(n+1)`); flag a run when its score is strictly
        greater.

    Raises
    ------
    ValueError
        With fewer than :func:`min_healthy_runs` scores (or groups; one
        line, saying how many are needed), or non-finite scores.

    Notes
    -----
    The split-conformal guarantee (module docstring) [1]_: for a fresh score
    exchangeable with the calibration scores, the exceedance probability
    is :func:`guaranteed_false_alarm`, within :math:`1/(n+1)` below
    :math:`\alpha`. With groups the guarantee is that of drawing one score
    per group, in expectation over which.

    Examples
    --------
    >>> conformal_threshold(np.arange(1.0, 20.0), 0.05)  # 19 runs: the highest
    19.0
    >>> conformal_threshold(np.arange(1.0, 40.0), 0.05)  # k = ceil(0.95 * 40) = 38
    38.0
    """
    fa = _rate(false_alarm)
    s = np.asarray(healthy_scores, dtype=np.float64).ravel()
    if not np.all(np.isfinite(s)):
        raise ValueError("healthy scores must be finite (drop runs whose score is NaN)")
    w, n = _group_weights(s.size, groups)
    need = min_healthy_runs(fa)
    if n < need:
        what = "healthy runs" if groups is None else "healthy groups (machines or runs)"
        raise ValueError(
            f"{n} {what} cannot calibrate a false-alarm rate of {fa:g}: "
            f"need at least {need} (order-statistic rule n >= 1/rate - 1)"
        )
    if groups is None:
        k = _rank(n, fa)
        return float(np.partition(s, k - 1)[k - 1])
    order = np.argsort(s, kind="stable")
    cum = np.cumsum(w[order])
    target = (1.0 - fa) * (n + 1) - _EPS
    j = int(np.searchsorted(cum, target - 1e-9 * n))
    return float(s[order[min(j, s.size - 1)]])


def false_alarm_interval(
    n_healthy: int, n_fresh: int, false_alarm: float, *, confidence: float = 0.99
) -> tuple[int, int]:
    r"""Range of false-alarm counts on fresh runs for one calibrated threshold.

    Parameters
    ----------
    n_healthy : int
        Calibration runs of the threshold [-].
    n_fresh : int
        Fresh healthy runs it is applied to [-].
    false_alarm : float
        Rate asked [-].
    confidence : float, default 0.99
        Probability the interval holds [-].

    Returns
    -------
    (int, int)
        Central interval of the beta-binomial count
        :math:`\mathrm{BetaBin}(m;\, n + 1 - k,\, k)`: the realised rate of
        one calibration is :math:`\mathrm{Beta}(n + 1 - k, k)` (module
        docstring).
    """
    from scipy.stats import betabinom

    fa = _rate(false_alarm)
    k = _rank(int(n_healthy), fa)
    lo, hi = betabinom.interval(confidence, int(n_fresh), n_healthy + 1 - k, k)
    return int(lo), int(hi)


@dataclass(frozen=True, slots=True)
class Calibration:
    """A healthy calibration of several scores per run (see :func:`calibrate`).

    Attributes
    ----------
    mean, std : ndarray, shape (*components)
        Healthy mean and sample standard deviation (ddof=1) of each score
        component [unit of the scores]; a zero spread (identical healthy
        runs) is floored at 1e-9 when standardising.
    z_threshold : float
        Threshold on the run statistic, the largest standardised component
        [healthy std].
    false_alarm : float or None
        The rate it was set for, or None for a fixed ``n_std``.
    n_healthy : int
        Calibration runs (or groups of runs, :func:`calibrate`).
    """

    mean: NDArray[np.float64]
    std: NDArray[np.float64]
    z_threshold: float
    false_alarm: float | None
    n_healthy: int

    @property
    def threshold(self) -> NDArray[np.float64]:
        """Per-component score thresholds, ``mean + z_threshold * std``."""
        t: NDArray[np.float64] = self.mean + self.z_threshold * self.std
        return t

    def standard(self, scores: ArrayLike) -> NDArray[np.float64]:
        """``(scores - mean) / std`` per component, shape (..., *components)."""
        z: NDArray[np.float64] = (
            np.asarray(scores, dtype=np.float64) - self.mean
        ) / np.maximum(self.std, 1e-9)
        return z

    def statistic(self, scores: ArrayLike) -> NDArray[np.float64]:
        """Largest standardised component of each run, shape (n_runs,)."""
        z = self.standard(scores)
        n_comp = self.mean.ndim
        stat: NDArray[np.float64] = (
            z.reshape(*z.shape[: z.ndim - n_comp], -1).max(axis=-1) if n_comp else z
        )
        return stat

    def exceedance(self, scores: ArrayLike) -> NDArray[np.float64]:
        """Run statistic minus the threshold; > 0 flags the run [healthy std]."""
        e: NDArray[np.float64] = self.statistic(scores) - self.z_threshold
        return e


def calibrate(
    healthy_scores: ArrayLike,
    *,
    false_alarm: float | None = None,
    n_std: float = 3.0,
    groups: ArrayLike | None = None,
) -> Calibration:
    r"""Calibrate a threshold on the scores of healthy runs.

    Parameters
    ----------
    healthy_scores : array_like, shape (n_runs, *components)
        Scores of healthy runs; each component (channel, shaft) larger
        meaning more suspicious [any unit].
    false_alarm : float, optional
        Rate to set the threshold for: the run statistic (largest
        standardised component) is thresholded by
        :func:`conformal_threshold`. Refused with fewer than
        :func:`min_healthy_runs` runs (or groups).
    n_std : float, default 3.0
        Used only without ``false_alarm``: the threshold is ``mean + n_std
        * std`` on every component (a rule with no stated false-alarm rate,
        kept for the detectors' earlier behaviour).
    groups : array_like, shape (n_runs,), optional
        Unit of each row (:func:`conformal_threshold`); the standardisation
        weighs each group once too.

    Returns
    -------
    Calibration
    """
    s = np.asarray(healthy_scores, dtype=np.float64)
    if s.ndim < 1 or s.shape[0] < 2:
        raise ValueError(
            f"the healthy baseline needs at least 2 signals, got "
            f"{s.shape[0] if s.ndim else 0} sample(s); n_samples=1 gives no spread"
        )
    if groups is None:
        mean = s.mean(axis=0)
        std = s.std(axis=0, ddof=1)
        n_units = int(s.shape[0])
    else:
        w, n_units = _group_weights(s.shape[0], groups)
        if n_units < 2:
            raise ValueError("the healthy baseline needs at least 2 groups")
        wb = w.reshape(-1, *([1] * (s.ndim - 1)))
        total = w.sum()
        mean = (wb * s).sum(axis=0) / total
        # weighted variance with the small-sample correction (ddof = 1 when
        # every group holds one run)
        var = (wb * (s - mean) ** 2).sum(axis=0) / (total - (w**2).sum() / total)
        std = np.sqrt(var)
    if false_alarm is None:
        if not (np.isfinite(n_std) and n_std >= 0):
            raise ValueError(f"n_std must be >= 0, got {n_std!r}")
        return Calibration(mean, std, float(n_std), None, n_units)
    fa = _rate(false_alarm)
    partial = Calibration(mean, std, 0.0, fa, n_units)
    z = conformal_threshold(partial.statistic(s), fa, groups=groups)
    return Calibration(mean, std, z, fa, n_units)
