r"""Healthy-only calibration of envelope-line scores and the band-scan verdict.

A :class:`BandBaseline` keeps the segment scores
(:func:`diagnose.band_scores.score_bands`, or
:func:`diagnose.phase_locked.phase_locked_scores`: its ``statistic``) of one or
more healthy records of the same machine and channel. For each shaft and band
:math:`b` it models the mean score :math:`\bar s_b` of a new healthy record of
:math:`m` segments:

* one healthy record of :math:`n` segments: location :math:`\hat\mu_b` = its
  mean, :math:`\mathrm{Var}(\bar s_b - \hat\mu_b) = s_b^2 (1/m + 1/n)`,
  Student-t with :math:`n - 1` degrees of freedom;
* :math:`K \ge 2` records (other loads, other days): one-way random effects.
  A record's offset :math:`b_r \sim N(0, \sigma_b^2)` (its load, run or
  mounting) adds to the segment scatter :math:`N(0, \sigma_w^2)`. With
  :math:`s_w^2` the pooled within-record variance (:math:`\nu_w = \sum(n_r -
  1)` df), :math:`S^2` the variance of the :math:`K` record means and
  :math:`h = \overline{1/n_r}`:
  :math:`\hat\sigma_b^2 = \max(0, S^2 - s_w^2 h)`,
  :math:`\hat\mu_b` = mean of the record means and

  .. math:: \mathrm{Var}(\bar s_b - \hat\mu_b) = \hat\sigma_b^2 (1 + 1/K)
            + s_w^2 (1/m + h/K),

  with Satterthwaite degrees of freedom from :math:`(K - 1, \nu_w)`.

:meth:`BandBaseline.test` standardises the record's exceedance per band,
:math:`z_b = (\bar s_b - \hat\mu_b)/\mathrm{sd}_b`, maps it to a normal score
:math:`u_b = \Phi^{-1}(T_{\nu_b}(z_b))` so that bands with different degrees
of freedom share one scale, and takes the band of largest :math:`u_b`. The
record is flagged when :math:`\max_b u_b` exceeds the :math:`1 - \alpha`
quantile of :math:`\max_b G_b`, :math:`G \sim N(0, R)` with :math:`R` the
correlation of the healthy within-record scores between the (overlapping)
bands (max-t, by simulation with a fixed seed, never above the Bonferroni
value :math:`\Phi^{-1}(1 - \alpha/B)`). Under the model the false-alarm rate
per record and shaft is :math:`\alpha`, on average over baselines
(docs/recording_verdict.md).

Minimum data: a baseline with fewer than :data:`MIN_SEGMENTS` segments is
refused; below :data:`WARN_SEGMENTS`, or with 2-4 records (the between-record
spread then rests on at most 3 degrees of freedom), a
:class:`BaselineWarning` is issued; a record of fewer than 4 segments gets a
warning too (its mean is noisy, so only large rises are detected).
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.special
import scipy.stats
from numpy.typing import NDArray

from diagnose.band_scores import STATISTIC_UNITS, BandScores, check_statistic
from diagnose.demod_bands import Band

__all__ = [
    "MIN_SEGMENTS",
    "WARN_SEGMENTS",
    "BandBaseline",
    "BaselineWarning",
]

#: A baseline with fewer healthy segments is refused.
MIN_SEGMENTS = 5
#: Below this many healthy segments the threshold's own error is large: warn.
WARN_SEGMENTS = 10
# Records below which the between-record spread is poorly known (warn).
_WARN_RECORDS = 5
# Segments of the tested record below which a warning is issued.
_WARN_RECORD_SEGMENTS = 4
# Draws and seed of the max-t threshold simulation.
_N_DRAWS = 200_000
_SEED = 0
# Relative difference in sampling rate, segment or speed tolerated between
# a stored baseline and a record.
_SPEED_TOLERANCE = 0.05
_FORMAT = "gearspall band baseline 1"


class BaselineWarning(UserWarning):
    """The baseline is usable but thin: its threshold's false-alarm control is loose."""


@dataclass(frozen=True)
class _ShaftModel:
    """Healthy model of one shaft's scores, per band."""

    mu: NDArray[np.float64]
    sw2: NDArray[np.float64]
    sb2: NDArray[np.float64]
    n_records: int
    hbar: float
    dfw: float
    corr: NDArray[np.float64]

    def variance_df(self, m: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Variance of (record mean - location) and its degrees of freedom."""
        if self.n_records < 2:
            var = self.sw2 * (1.0 / m + self.hbar)
            return var, np.full(var.shape, self.dfw)
        a = self.sb2 * (1 + 1 / self.n_records)
        b = self.sw2 * (1.0 / m + self.hbar / self.n_records)
        var = a + b
        with np.errstate(divide="ignore", invalid="ignore"):
            df = var**2 / (a**2 / (self.n_records - 1) + b**2 / self.dfw)
        return var, np.nan_to_num(df, nan=self.dfw, posinf=self.dfw)


def _fit_shaft(records: Sequence[NDArray[np.float64]]) -> _ShaftModel:
    """Fit :class:`_ShaftModel` to per-record score arrays (n_r, n_bands)."""
    n_r = np.array([r.shape[0] for r in records], dtype=float)
    means = np.array([r.mean(axis=0) for r in records])
    resid = np.concatenate([r - r.mean(axis=0) for r in records])
    dfw = float(np.sum(n_r - 1))
    if len(records) == 1:
        s = records[0]
        return _ShaftModel(
            mu=means[0],
            sw2=s.var(axis=0, ddof=1),
            sb2=np.zeros(s.shape[1]),
            n_records=1,
            hbar=1.0 / n_r[0],
            dfw=dfw,
            corr=_correlation(resid),
        )
    if dfw < 1:
        raise ValueError(
            "every baseline record holds a single segment: the within-record "
            "spread is unknown; give longer healthy records or a shorter --segment"
        )
    sw2 = (resid**2).sum(axis=0) / dfw
    hbar = float(np.mean(1.0 / n_r))
    sb2 = np.maximum(0.0, means.var(axis=0, ddof=1) - sw2 * hbar)
    return _ShaftModel(
        mu=means.mean(axis=0),
        sw2=sw2,
        sb2=sb2,
        n_records=len(records),
        hbar=hbar,
        dfw=dfw,
        corr=_correlation(resid),
    )


def _correlation(resid: NDArray[np.float64]) -> NDArray[np.float64]:
    """Correlation between bands of the within-record residual scores."""
    if resid.shape[1] == 1:
        return np.ones((1, 1))
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.corrcoef(resid, rowvar=False)
    c = np.nan_to_num(np.atleast_2d(c), nan=0.0)
    np.fill_diagonal(c, 1.0)
    return c


def _max_t_threshold(corr: NDArray[np.float64], alpha: float) -> float:
    r"""Return the (1 - alpha) quantile of max_b G_b, G ~ N(0, R) (max-t)."""
    nb = corr.shape[0]
    bonferroni = float(scipy.stats.norm.isf(alpha / nb))
    if nb == 1:
        return bonferroni
    w, v = np.linalg.eigh(corr)
    root = v * np.sqrt(np.clip(w, 0.0, None))
    draws = np.random.default_rng(_SEED).standard_normal((_N_DRAWS, nb)) @ root.T
    return min(float(np.quantile(draws.max(axis=1), 1 - alpha)), bonferroni)


@dataclass(frozen=True)
class BandBaseline:
    """Healthy segment scores of one machine and channel, and the model fitted on them.

    Build it with :meth:`from_scores` (or :meth:`load` a saved one); test a
    record with :meth:`test`.

    Attributes
    ----------
    fs : float
        Sampling rate [Hz].
    bands : list of Band
        Candidate bands (a tested record is scored in the same bands).
    segment_s : float
        Segment length [s].
    teeth : (int, int or None)
        Tooth counts ``(z_pinion, z_gear)``.
    pinion_hz : float
        Mean pinion rate of the healthy records [Hz].
    channel : str
        Channel name.
    records : list of dict
        Per healthy record: ``source`` and ``scores`` (shaft -> list of
        per-segment lists, one value per band, in the statistic's unit).
    statistic : str
        The segment statistic (:data:`diagnose.band_scores.STATISTICS`);
        records are tested with the same one.
    """

    fs: float
    bands: list[Band]
    segment_s: float
    teeth: tuple[int, int | None]
    pinion_hz: float
    channel: str
    records: list[dict[str, Any]]
    statistic: str = "line-db"

    @classmethod
    def from_scores(
        cls,
        scores: Sequence[BandScores],
        *,
        fs: float,
        teeth: tuple[int, int | None],
        channel: str,
    ) -> BandBaseline:
        """Baseline from the scores of healthy records (one :class:`BandScores` each).

        Raises
        ------
        ValueError
            No records, or records scored in different bands, segment lengths
            or statistics.
        """
        if not scores:
            raise ValueError("the baseline holds no healthy record")
        first = scores[0]
        for s in scores[1:]:
            if s.bands != first.bands or not math.isclose(s.segment_s, first.segment_s):
                raise ValueError("baseline records scored in different bands/segments")
            if s.statistic != first.statistic:
                raise ValueError("baseline records scored with different statistics")
        records = [
            {
                "source": s.source,
                "pinion_hz": s.shaft_hz["pinion"],
                "scores": {k: v.tolist() for k, v in s.scores.items()},
            }
            for s in scores
        ]
        base = cls(
            fs=float(fs),
            bands=list(first.bands),
            segment_s=float(first.segment_s),
            teeth=(int(teeth[0]), None if teeth[1] is None else int(teeth[1])),
            pinion_hz=float(np.mean([s.shaft_hz["pinion"] for s in scores])),
            channel=channel,
            records=records,
            statistic=first.statistic,
        )
        base.check_size()
        return base

    # ------------------------------------------------------------------ size

    @property
    def n_segments(self) -> int:
        """Healthy segments behind the threshold."""
        return sum(len(r["scores"]["pinion"]) for r in self.records)

    @property
    def n_records(self) -> int:
        """Healthy records."""
        return len(self.records)

    @property
    def shafts(self) -> tuple[str, ...]:
        """Shafts scored (``"pinion"``, and ``"gear"`` when its count is known)."""
        return tuple(self.records[0]["scores"])

    def check_size(self) -> None:
        """Refuse fewer than :data:`MIN_SEGMENTS` segments; warn when thin."""
        n = self.n_segments
        if n < MIN_SEGMENTS:
            raise ValueError(
                f"the baseline gives {n} healthy segment(s) of {self.segment_s:.3g} s, "
                f"at least {MIN_SEGMENTS} are needed: give longer or more healthy "
                "recordings, or a shorter --segment"
            )
        if n < WARN_SEGMENTS:
            warnings.warn(
                f"the threshold rests on {n} healthy segments (< {WARN_SEGMENTS}): "
                "its false-alarm control is loose",
                BaselineWarning,
                stacklevel=3,
            )
        if 2 <= self.n_records < _WARN_RECORDS:
            warnings.warn(
                f"{self.n_records} healthy records: their between-record spread "
                f"rests on {self.n_records - 1} degree(s) of freedom (< "
                f"{_WARN_RECORDS} records), so thresholds are wide where records "
                "differ",
                BaselineWarning,
                stacklevel=3,
            )

    # ------------------------------------------------------------------ test

    def _model(self, shaft: str) -> _ShaftModel:
        return _fit_shaft([np.asarray(r["scores"][shaft], float) for r in self.records])

    def check_compatible(self, fs: float, pinion_hz: float) -> None:
        """Raise a ValueError if a record's fs or speed does not match."""
        if not math.isclose(fs, self.fs, rel_tol=1e-9):
            raise ValueError(
                f"the baseline was built at fs {self.fs:g} Hz, the record has {fs:g} Hz"
            )
        if abs(pinion_hz / self.pinion_hz - 1) > _SPEED_TOLERANCE:
            raise ValueError(
                f"the record's pinion speed {60 * pinion_hz:.5g} rpm is more than "
                f"{100 * _SPEED_TOLERANCE:g} % from the baseline's "
                f"{60 * self.pinion_hz:.5g} rpm: build a baseline at this speed"
            )

    def test(self, record: BandScores, alpha: float = 0.01) -> dict[str, Any]:
        """Band-scan verdict of a record, per shaft.

        Parameters
        ----------
        record : BandScores
            The record's scores, in this baseline's bands and segment length.
        alpha : float, default 0.01
            False-alarm rate per record and shaft under the model [-].

        Returns
        -------
        dict
            Shaft -> ``fault`` (bool), ``band_hz`` [lo, hi] and ``band`` (its
            label), ``u`` and ``threshold_u`` (normal scores), ``score_db``
            (the record's mean line height in that band), ``healthy_db`` (the
            baseline's location there), ``z`` and ``df``, ``segment_scores_db``
            (the record's segments in that band), ``harmonics`` (the comb),
            ``n_segments``; ``bands_u`` lists every band's ``u``.
        """
        if record.bands != self.bands or not math.isclose(
            record.segment_s, self.segment_s
        ):
            raise ValueError(
                "the record is not scored in the baseline's bands/segments"
            )
        if record.statistic != self.statistic:
            raise ValueError(
                f"the record is scored with statistic {record.statistic!r}, the "
                f"baseline with {self.statistic!r}"
            )
        if not 0 < alpha < 1:
            raise ValueError(f"alpha must be in (0, 1), got {alpha}")
        m = record.n_segments
        if m < _WARN_RECORD_SEGMENTS:
            warnings.warn(
                f"the record gives {m} segment(s) of {self.segment_s:.3g} s (< "
                f"{_WARN_RECORD_SEGMENTS}): only large rises can be detected",
                BaselineWarning,
                stacklevel=2,
            )
        out: dict[str, Any] = {}
        db = self.statistic == "line-db"
        for shaft in self.shafts:
            model = self._model(shaft)
            s = record.scores[shaft]
            var, df = model.variance_df(m)
            z = (s.mean(axis=0) - model.mu) / np.sqrt(np.maximum(var, 1e-18))
            u = -scipy.special.ndtri_exp(scipy.stats.t.logsf(z, df))
            j = int(np.argmax(u))
            threshold = _max_t_threshold(model.corr, alpha)
            band = self.bands[j]
            out[shaft] = {
                "fault": bool(u[j] > threshold),
                "band": band.label(),
                "band_hz": [band.lo, band.hi],
                "u": float(u[j]),
                "threshold_u": threshold,
                "z": float(z[j]),
                "df": float(df[j]),
                "statistic": self.statistic,
                "unit": STATISTIC_UNITS[self.statistic],
                "score": float(s[:, j].mean()),
                "healthy_score": float(model.mu[j]),
                "segment_scores": s[:, j].tolist(),
                "score_db": float(s[:, j].mean()) if db else None,
                "healthy_db": float(model.mu[j]) if db else None,
                "segment_scores_db": s[:, j].tolist() if db else None,
                "harmonics": list(record.harmonics[shaft]),
                "n_segments": m,
                "bands_u": u.tolist(),
            }
        return out

    # ------------------------------------------------------------------ files

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (scores only, never signals)."""
        return {
            "format": _FORMAT,
            "fs_hz": self.fs,
            "segment_s": self.segment_s,
            "teeth": list(self.teeth),
            "pinion_hz": self.pinion_hz,
            "channel": self.channel,
            "bands_hz": [[b.lo, b.hi] for b in self.bands],
            "statistic": self.statistic,
            "records": self.records,
        }

    def save(self, path: str | Path) -> None:
        """Write the baseline as JSON (to a temporary name, then renamed)."""
        path = Path(path)
        tmp = path.with_name(path.name + ".part")
        tmp.write_text(json.dumps(self.to_dict(), indent=1, allow_nan=False) + "\n")
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path) -> BandBaseline:
        """Read a baseline written by :meth:`save` (a ValueError if it is not one)."""
        path = Path(path)
        try:
            d = json.loads(path.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ValueError(f"{path}: not a baseline JSON file ({exc})") from None
        if not isinstance(d, dict) or d.get("format") != _FORMAT:
            raise ValueError(
                f"{path}: not a baseline file (build one with 'gearspall baseline "
                "build')"
            )
        try:
            base = cls(
                fs=float(d["fs_hz"]),
                bands=[Band(float(lo), float(hi)) for lo, hi in d["bands_hz"]],
                segment_s=float(d["segment_s"]),
                teeth=(
                    int(d["teeth"][0]),
                    None if d["teeth"][1] is None else int(d["teeth"][1]),
                ),
                pinion_hz=float(d["pinion_hz"]),
                channel=str(d["channel"]),
                records=list(d["records"]),
                statistic=str(d.get("statistic", "line-db")),
            )
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise ValueError(f"{path}: damaged baseline file ({exc!r})") from None
        try:
            check_statistic(base.statistic)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None
        base.check_size()
        return base
