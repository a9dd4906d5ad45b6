r"""Calibrated probabilities and calibrated size intervals, fitted on validation runs.

Both are a few numbers stored in the model's JSON config (nothing to
unpickle), fitted on the *validation* runs, which the model did not train on
and the test never touches:

* **Platt scaling** of the detection score :math:`z` (a logit, or an SVM
  margin): :math:`p = \sigma(a z + b)`, with :math:`a, b` maximising the
  validation log-likelihood [1]_; **temperature scaling** of multi-class
  logits: :math:`p = \mathrm{softmax}(z / T)` [2]_.
* **Split-conformal intervals** of each size target: with the absolute
  validation residuals :math:`r_1 \le \dots \le r_n`, the half-width
  :math:`q = r_{(k)}`, :math:`k = \lceil (n + 1)(1 - \alpha) \rceil`, covers a
  new exchangeable run with probability at least :math:`1 - \alpha` [3]_
  (infinite when :math:`k > n`: too few validation runs for that level).
* **Expected calibration error** over equal-width confidence bins [2]_.

References
----------
.. [1] Platt, J. (1999). Probabilistic outputs for support vector machines.
   Advances in Large Margin Classifiers, 61-74.
.. [2] Guo, C., Pleiss, G., Sun, Y. and Weinberger, K. Q. (2017). On
   calibration of modern neural networks. ICML, 1321-1330.
.. [3] Lei, J., G'Sell, M., Rinaldo, A., Tibshirani, R. J. and Wasserman, L.
   (2018). Distribution-free predictive inference for regression. JASA,
   113(523), 1094-1111.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "conformal_halfwidth",
    "expected_calibration_error",
    "fit_platt",
    "fit_temperature",
    "platt",
    "softmax",
]


def _sigmoid(z: NDArray[np.float64]) -> NDArray[np.float64]:
    return 0.5 * (1.0 + np.tanh(0.5 * z))


def platt(z: ArrayLike, a: float, b: float) -> NDArray[np.float64]:
    r"""Calibrated probability :math:`\sigma(a z + b)` of scores ``z``."""
    return _sigmoid(a * np.asarray(z, dtype=np.float64) + b)


def fit_platt(z: ArrayLike, y: ArrayLike) -> tuple[float, float]:
    r"""Fit Platt's :math:`(a, b)` by maximum likelihood on validation scores.

    Parameters
    ----------
    z : array_like, shape (n,)
        Detection scores (logits or margins) of the validation runs.
    y : array_like, shape (n,)
        Their labels, 0 or 1.

    Returns
    -------
    a, b : float
        Slope and offset. Platt's smoothed targets
        :math:`(N_+ + 1)/(N_+ + 2)` and :math:`1/(N_- + 2)` keep them finite
        when the validation runs are perfectly separated. The slope is kept
        :math:`a \ge 0`: calibration may flatten the model's ranking of the
        runs (a useless score gives a constant probability) but never
        reverses it, which would be learning the detector on the validation
        runs.
    """
    from scipy.optimize import minimize

    z = np.asarray(z, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    n_pos, n_neg = y.sum(), (1 - y).sum()
    t = np.where(y > 0.5, (n_pos + 1) / (n_pos + 2), 1 / (n_neg + 2))
    scale = float(np.std(z)) or 1.0

    def nll(ab: NDArray[np.float64]) -> float:
        s = ab[0] * z / scale + ab[1]
        # log(1 + e^s) - t s, stably
        return float(np.sum(np.logaddexp(0.0, s) - t * s))

    res = minimize(
        nll, np.array([1.0, 0.0]), method="L-BFGS-B", bounds=[(0.0, None), (None, None)]
    )
    return float(res.x[0] / scale), float(res.x[1])


def softmax(z: ArrayLike, temperature: float = 1.0) -> NDArray[np.float64]:
    """Softmax of logits ``z`` (..., n_classes) at a temperature."""
    s = np.asarray(z, dtype=np.float64) / temperature
    s = s - s.max(axis=-1, keepdims=True)
    e = np.exp(s)
    out: NDArray[np.float64] = e / e.sum(axis=-1, keepdims=True)
    return out


def fit_temperature(z: ArrayLike, y: ArrayLike) -> float:
    """Temperature :math:`T` minimising the validation NLL of ``softmax(z / T)``.

    Parameters
    ----------
    z : array_like, shape (n, n_classes)
        Validation logits.
    y : array_like of int, shape (n,)
        Their classes.

    Returns
    -------
    float
        :math:`T` in [0.05, 20].
    """
    from scipy.optimize import minimize_scalar

    z = np.asarray(z, dtype=np.float64)
    y = np.asarray(y, dtype=np.int64)

    def nll(log_t: float) -> float:
        p = softmax(z, math.exp(log_t))[np.arange(len(y)), y]
        return float(-np.sum(np.log(np.clip(p, 1e-12, 1.0))))

    res = minimize_scalar(
        nll, bounds=(math.log(0.05), math.log(20.0)), method="bounded"
    )
    return float(math.exp(res.x))


def conformal_halfwidth(residuals: ArrayLike, alpha: float = 0.1) -> float:
    r"""Split-conformal half-width at miscoverage ``alpha`` from validation residuals.

    Parameters
    ----------
    residuals : array_like, shape (n,)
        Absolute validation residuals (NaN ignored).
    alpha : float, default 0.1
        Allowed miscoverage [-] (0.1: 90 % intervals).

    Returns
    -------
    float
        :math:`r_{(k)}`, :math:`k = \lceil (n+1)(1-\alpha) \rceil`; ``inf`` if
        :math:`k > n`.

    Examples
    --------
    >>> conformal_halfwidth(np.arange(1.0, 20.0), alpha=0.1)  # k = 18 of 19
    18.0
    """
    from diagnose.thresholds import conformal_threshold, min_healthy_runs

    r = np.abs(np.asarray(residuals, dtype=np.float64)).ravel()
    r = r[np.isfinite(r)]
    if not 0 < alpha < 1:
        raise ValueError(f"alpha must be in (0, 1), got {alpha!r}")
    if r.size < min_healthy_runs(alpha):  # k > n: no finite order statistic
        return math.inf
    return conformal_threshold(r, alpha)  # the same order-statistic rule


def expected_calibration_error(
    prob: ArrayLike, y: ArrayLike, n_bins: int = 10
) -> float:
    r"""Return the expected calibration error of binary or top-class probabilities.

    Parameters
    ----------
    prob : array_like, shape (n,) or (n, n_classes)
        Probability of class 1, or class probabilities (then the confidence
        is the largest and the prediction its class).
    y : array_like of int, shape (n,)
        True labels.
    n_bins : int, default 10
        Equal-width confidence bins on [0, 1].

    Returns
    -------
    float
        :math:`\sum_b (n_b / n) |\mathrm{acc}_b - \mathrm{conf}_b|`.

    Examples
    --------
    >>> round(expected_calibration_error([0.9, 0.9, 0.1, 0.1], [1, 0, 0, 0]), 6)
    0.15
    """
    p = np.asarray(prob, dtype=np.float64)
    y = np.asarray(y, dtype=np.int64)
    if p.ndim == 1:
        p = np.column_stack([1 - p, p])
    conf = p.max(axis=1)
    correct = (p.argmax(axis=1) == y).astype(np.float64)
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    which = np.clip(np.digitize(conf, edges[1:-1], right=True), 0, n_bins - 1)
    ece = 0.0
    for b in range(n_bins):
        m = which == b
        if m.any():
            ece += m.mean() * abs(correct[m].mean() - conf[m].mean())
    return float(ece)
