"""From recordings to a band-scan verdict: build a healthy baseline, test a record.

:func:`baseline_from_recordings` scores healthy recordings of one machine and
channel (:func:`score_record`: :func:`diagnose.band_scores.score_bands`, or
:func:`diagnose.phase_locked.phase_locked_scores`), each at its own pinion speed
refined on the mesh line (or measured with a tach upstream), and returns
a :class:`~diagnose.band_baseline.BandBaseline`; the record under test is
scored in the same bands and segment length and tested by
:func:`band_verdict`. The segment length is common to both sides: a baseline
of any length gives as many segments as it holds, and the verdict says how
many set the threshold.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from diagnose.band_baseline import BandBaseline
from diagnose.band_scores import (
    BandScores,
    check_statistic,
    default_segment_s,
    score_bands,
)
from diagnose.demod_bands import Band, candidate_bands
from diagnose.io import Recording
from diagnose.phase_locked import phase_locked_scores
from diagnose.speed import mesh_line_speed

__all__ = [
    "band_verdict",
    "baseline_from_recordings",
    "channel_of",
    "refined_pinion_hz",
    "score_record",
]

# Relative search window of the mesh line around the stated speed.
_SEARCH = 0.05
# Least height of the mesh line above its floor for refinement [dB].
_LINE_DB = 10.0


def channel_of(
    recording: Recording, channel: str, channel_index: int
) -> NDArray[np.float64]:
    """Return the channel by name, else by position, mean removed."""
    if channel in recording.channels:
        y = recording.channel(channel)
    elif channel_index < len(recording.channels):
        y = recording.data[channel_index]
    else:
        raise ValueError(
            f"baseline {recording.source or '<recording>'} has no channel {channel!r}"
        )
    out: NDArray[np.float64] = y - y.mean()
    return out


def refined_pinion_hz(
    x: NDArray[np.float64], fs: float, z_pinion: int, rpm: float
) -> float:
    """Pinion rate [Hz] refined on the mesh line within 5 % of ``rpm``, else ``rpm``."""
    line = mesh_line_speed(
        x[np.newaxis], fs, line_hz=z_pinion * rpm / 60.0, order=z_pinion,
        search=_SEARCH, min_snr_db=_LINE_DB,
    )  # fmt: skip
    return (line.rpm if line.stands_out else rpm) / 60.0


def score_record(
    x: NDArray[np.float64],
    fs: float,
    *,
    statistic: str,
    pinion_hz: float,
    z_pinion: int,
    z_gear: int | None,
    bands: Sequence[Band],
    segment_s: float,
    source: str = "",
) -> BandScores:
    """Score one record's segments in every band with the named statistic.

    ``"line-db"``: :func:`diagnose.band_scores.score_bands`; ``"phase-locked"``:
    :func:`diagnose.phase_locked.phase_locked_scores`.

    Raises
    ------
    ValueError
        An unknown statistic, or as the scoring function.
    """
    check_statistic(statistic)
    score = score_bands if statistic == "line-db" else phase_locked_scores
    return score(
        x, fs, pinion_hz=pinion_hz, z_pinion=z_pinion, z_gear=z_gear, bands=bands,
        segment_s=segment_s, source=source,
    )  # fmt: skip


def baseline_from_recordings(
    recordings: Sequence[Recording],
    *,
    teeth: tuple[int, int | None],
    rpm: float,
    channel: str,
    channel_index: int = 0,
    segment_s: float | None = None,
    statistic: str = "line-db",
) -> BandBaseline:
    """Score healthy recordings into a :class:`~diagnose.band_baseline.BandBaseline`.

    Parameters
    ----------
    recordings : sequence of Recording
        Healthy recordings of the same machine and sensor, same sampling rate.
    teeth : (int, int or None)
        ``(z_pinion, z_gear)``; ``z_gear`` None when unknown.
    rpm : float
        Nominal pinion speed [rev/min], refined on each record's mesh line.
    channel, channel_index : str, int
        The channel by name, else by position.
    segment_s : float, optional
        Segment length [s]; default
        :func:`diagnose.band_scores.default_segment_s` at ``rpm``.
    statistic : {"line-db", "phase-locked"}, default "line-db"
        Segment statistic (:func:`score_record`; docs/recording_verdict.md).

    Returns
    -------
    BandBaseline

    Raises
    ------
    ValueError
        Different sampling rates, a missing channel, too few segments.
    """
    if not recordings:
        raise ValueError("no healthy recording given for the baseline")
    check_statistic(statistic)
    fs = float(recordings[0].fs)
    z_pinion, z_gear = teeth
    scores = []
    seg = segment_s
    bands = None
    for rec in recordings:
        if not math.isclose(rec.fs, fs, rel_tol=1e-9):
            raise ValueError(
                f"baseline {rec.source or '<recording>'} has fs {rec.fs:g} Hz, "
                f"the first baseline recording {fs:g} Hz"
            )
        x = channel_of(rec, channel, channel_index)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fp = refined_pinion_hz(x, fs, z_pinion, rpm)
        if seg is None:
            seg = default_segment_s(fp, z_pinion, z_gear, fs)
        if bands is None:
            bands = candidate_bands(
                fs, mesh_hz=z_pinion * fp, shaft_hz=_fastest(fp, teeth)
            )
        scores.append(
            score_record(
                x,
                fs,
                statistic=statistic,
                pinion_hz=fp,
                z_pinion=z_pinion,
                z_gear=z_gear,
                bands=bands,
                segment_s=seg,
                source=rec.source,
            )
        )
    return BandBaseline.from_scores(scores, fs=fs, teeth=teeth, channel=channel)


def _fastest(pinion_hz: float, teeth: tuple[int, int | None]) -> float:
    z_pinion, z_gear = teeth
    return (
        pinion_hz if z_gear is None else max(pinion_hz, pinion_hz * z_pinion / z_gear)
    )


def band_verdict(
    x: NDArray[np.float64],
    fs: float,
    *,
    pinion_hz: float,
    baseline: BandBaseline,
    alpha: float = 0.01,
    source: str = "",
) -> dict[str, Any]:
    """Test one record (one channel) against a healthy baseline, per shaft.

    Parameters
    ----------
    x : ndarray, shape (n_samples,)
        The record [unit].
    fs : float
        Sampling rate [Hz].
    pinion_hz : float
        The record's pinion rate [Hz] (refined or measured).
    baseline : BandBaseline
        Healthy baseline of the same machine and channel.
    alpha : float, default 0.01
        False-alarm rate per record and shaft [-].
    source : str, optional
        Name of the record.

    Returns
    -------
    dict
        ``spall_detected`` (any shaft flagged), ``suspect_shaft`` (the flagged
        shaft of largest ``u``, else None), ``score`` and ``threshold`` (that
        shaft's, or the largest-``u`` shaft's, normal scores), ``shafts``
        (:meth:`BandBaseline.test`), ``method``, ``alpha``, ``segment_s``,
        ``baseline_segments``, ``baseline_records``, ``threshold_source``.
    """
    baseline.check_compatible(fs, pinion_hz)
    z_pinion, z_gear = baseline.teeth
    record = score_record(
        x, fs, statistic=baseline.statistic, pinion_hz=pinion_hz, z_pinion=z_pinion,
        z_gear=z_gear, bands=baseline.bands, segment_s=baseline.segment_s,
        source=source,
    )  # fmt: skip
    shafts = baseline.test(record, alpha)
    flagged = [s for s in shafts if shafts[s]["fault"]]
    pool = flagged or list(shafts)
    top = max(pool, key=lambda s: shafts[s]["u"] - shafts[s]["threshold_u"])
    n, k = baseline.n_segments, baseline.n_records
    return {
        "method": "band scan",
        "statistic": baseline.statistic,
        "spall_detected": bool(flagged),
        "suspect_shaft": top if flagged else None,
        "score": shafts[top]["u"],
        "threshold": shafts[top]["threshold_u"],
        "shafts": shafts,
        "alpha": alpha,
        "segment_s": baseline.segment_s,
        "baseline_segments": n,
        "baseline_records": k,
        "threshold_source": (
            f"healthy baseline: {n} segments of {baseline.segment_s:.3g} s from {k} "
            f"record(s), statistic {baseline.statistic}; largest exceedance over "
            f"{len(baseline.bands)} bands, "
            f"false-alarm rate {100 * alpha:g} % per shaft"
        ),
    }
