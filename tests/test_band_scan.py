"""Demodulation bands, envelope-line scores and the healthy-only band scan.

:mod:`diagnose.demod_bands`, :mod:`diagnose.band_scores`,
:mod:`diagnose.band_baseline`.
"""

import dataclasses
import itertools
import json
import warnings

import numpy as np
import pytest

from diagnose.band_baseline import BandBaseline, BaselineWarning
from diagnose.band_scores import (
    BandScores,
    comb_harmonics,
    cut_segments,
    default_segment_s,
    score_bands,
)
from diagnose.demod_bands import (
    Band,
    band_tree,
    candidate_bands,
    squared_envelope_spectra,
)


def test_band_tree_counts_the_one_third_binary_levels():
    # widths fs/2 / {1, 2, 3, 4}: 1 + 2 + 3 + 4 bands at 12.8 kHz above 1.5 mesh spacings
    bands = candidate_bands(12_800.0, mesh_hz=952.0, shaft_hz=29.75)
    assert len(bands) == 10
    assert sorted({round(b.width) for b in bands}) == [1600, 2133, 3200, 6400]
    # 25.6 kHz, mesh 766.7 Hz: widths 12800/{1,2,3,4,6,8} -> 24 bands (docs)
    assert len(candidate_bands(25_600.0, mesh_hz=766.7, shaft_hz=33.3)) == 24
    # every level tiles [0, fs/2] exactly
    tree = band_tree(1000.0, min_width_hz=10.0)
    for width in {round(b.width, 6) for b in tree}:
        tiles = [b for b in tree if round(b.width, 6) == width]
        assert tiles[0].lo == 0 and tiles[-1].hi == pytest.approx(500.0)
        assert sum(b.width for b in tiles) == pytest.approx(500.0)
        assert all(a.hi == pytest.approx(b.lo) for a, b in itertools.pairwise(tiles))


def test_comb_leaves_out_harmonics_shared_with_the_mate():
    # 32/80: pinion harmonic k equals gear harmonic 5k/2, so even k are shared
    assert comb_harmonics(32, 80) == (1, 3, 5)
    assert comb_harmonics(80, 32) == (1, 2, 3)  # gear harmonics 5, 10, ... shared
    assert comb_harmonics(27, 31) == (1, 2, 3)  # coprime: nothing shared
    assert comb_harmonics(16, 32) == (1, 2, 3)  # every pinion harmonic shared
    assert comb_harmonics(23, None) == (1, 2, 3)


def test_default_segment_resolves_the_nearest_kinematic_line():
    # 32/80 at 29.7 Hz: lines on a 5.94 Hz grid, 6 / 5.94 Hz = 30 revolutions
    assert default_segment_s(29.7, 32, 80) == pytest.approx(30 / 29.7)
    # 27/31 at 10 Hz: pinion line 10 Hz vs gear line 8.71 Hz, 1.29 Hz apart
    gap = 10.0 - 10.0 * 27 / 31
    assert default_segment_s(10.0, 27, 31) == pytest.approx(6 / gap)
    assert default_segment_s(33.3, 23, None) == pytest.approx(30 / 33.3)


def test_squared_envelope_line_of_an_am_carrier_is_exact():
    # |c|^2 = A^2 (1 + m cos wt)^2 -> line of amplitude 2 m A^2 at f (on a bin)
    fs, n, f_env, a, m = 10_000.0, 10_000, 25.0, 1.5, 0.2
    t = np.arange(n) / fs
    x = a * (1 + m * np.cos(2 * np.pi * f_env * t)) * np.cos(2 * np.pi * 2000.0 * t)
    freq, amp = squared_envelope_spectra(
        x[np.newaxis], fs, [Band(1000.0, 3000.0), Band(3500.0, 5000.0)], f_max_hz=100.0
    )
    i = int(np.argmin(np.abs(freq - f_env)))
    assert amp[0, 0, i] == pytest.approx(2 * m * a**2, rel=1e-3)
    assert amp[0, 0, 2 * i] == pytest.approx(m**2 * a**2 / 2, rel=1e-3)
    assert amp[0, 1, i] < 1e-3 * amp[0, 0, i]  # carrier outside that band


def test_floor_excludes_the_other_shafts_lines():
    # a pinion-rate modulation plus a strong gear-rate one on another source:
    # the gear harmonics must not enter the pinion line's floor (intermodulation
    # products m f_p + n f_g of one source would: a known limit, not tested)
    fs, fp, zp, zg = 12_800.0, 30.0, 32, 80
    fg = fp * zp / zg
    rng = np.random.default_rng(3)
    n = int(8 * fs)
    t = np.arange(n) / fs
    carrier = rng.standard_normal(n)
    other = rng.standard_normal(n)
    bands = [Band(0.0, 6400.0)]
    scores = []
    for gear_am in (0.0, 0.9):
        x = (1 + 0.5 * np.cos(2 * np.pi * fp * t)) * carrier
        x += (1 + gear_am * np.cos(2 * np.pi * fg * t)) * other
        s = score_bands(
            x, fs, pinion_hz=fp, z_pinion=zp, z_gear=zg, bands=bands, segment_s=1.0
        )
        scores.append(s.scores["pinion"].mean())
    assert abs(scores[1] - scores[0]) < 1.0  # dB: the floor ignores the gear comb
    assert scores[0] > 8.0  # the pinion modulation stands out


def test_segments_are_common_length_and_refuse_a_short_record():
    x = np.arange(25.0)
    assert cut_segments(x, 10.0, 1.0).shape == (2, 10)
    with pytest.raises(ValueError, match="holds no 3 s segment"):
        cut_segments(x, 10.0, 3.0)


# ------------------------------------------------------------------ baseline model


def _scores(values, bands):
    values = np.asarray(values, float)
    return BandScores(
        bands, {"pinion": values}, {"pinion": (1, 2, 3)}, {"pinion": 30.0}, 1.0
    )


def _base(records, bands):
    return BandBaseline.from_scores(
        [_scores(r, bands) for r in records], fs=1000.0, teeth=(20, None), channel="a"
    )


BANDS3 = [Band(0.0, 500.0), Band(0.0, 250.0), Band(250.0, 500.0)]


def test_baseline_refuses_fewer_than_five_segments_and_warns_below_ten():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="4 healthy segment"):
        _base([rng.normal(size=(4, 3))], BANDS3)
    with pytest.warns(BaselineWarning, match="7 healthy segments"):
        _base([rng.normal(size=(7, 3))], BANDS3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _base([rng.normal(size=(12, 3))], BANDS3)


def test_single_record_model_is_the_two_sample_t():
    rng = np.random.default_rng(1)
    healthy = rng.normal(5.0, 2.0, size=(12, 3))
    rec = rng.normal(9.0, 2.0, size=(6, 3))
    base = _base([healthy], BANDS3)
    v = base.test(_scores(rec, BANDS3))["pinion"]
    j = [b.label() for b in BANDS3].index(v["band"])
    sd = healthy[:, j].std(ddof=1) * np.sqrt(1 / 6 + 1 / 12)
    assert v["z"] == pytest.approx((rec[:, j].mean() - healthy[:, j].mean()) / sd)
    assert v["df"] == 11
    assert v["u"] == pytest.approx(max(v["bands_u"]))


def test_random_effects_widen_the_spread_when_records_differ():
    rng = np.random.default_rng(2)
    # three healthy records whose levels differ by far more than their scatter
    recs = [rng.normal(mu, 1.0, size=(8, 1)) for mu in (0.0, 6.0, 12.0)]
    band = [Band(0.0, 500.0)]
    with pytest.warns(BaselineWarning, match="3 healthy records"):
        base = _base(recs, band)
    new = _scores(rng.normal(14.0, 1.0, size=(8, 1)), band)  # within the load spread
    v = base.test(new)["pinion"]
    means = np.array([r.mean() for r in recs])
    sw2 = np.mean([r.var(ddof=1) for r in recs])
    sb2 = means.var(ddof=1) - sw2 / 8
    var = sb2 * (1 + 1 / 3) + sw2 * (1 / 8 + 1 / 8 / 3)
    assert v["z"] == pytest.approx(
        (new.scores["pinion"].mean() - means.mean()) / np.sqrt(var)
    )
    assert v["fault"] is False


def test_false_alarm_rate_is_near_alpha_under_the_model():
    # correlated Gaussian band scores, healthy records only: the scan's
    # rate averaged over baselines is alpha (docs/recording_verdict.md)
    rng = np.random.default_rng(4)
    bands = [Band(0.0, 500.0), Band(0.0, 250.0), Band(250.0, 500.0), Band(0.0, 166.0)]
    cov = 0.5 * np.ones((4, 4)) + 0.5 * np.eye(4)
    flags = 0
    trials = 100
    for _ in range(trials):
        base = _base([rng.multivariate_normal(np.zeros(4), cov, size=20)], bands)
        rec = _scores(rng.multivariate_normal(np.zeros(4), cov, size=8), bands)
        flags += base.test(rec, alpha=0.1)["pinion"]["fault"]
    # 0.1 * 100 = 10 expected; binomial 99.9 % range 2..21 (a scan without the
    # max-t correction would flag about 2.5 times as many)
    assert 2 <= flags <= 21


def test_a_rise_in_one_band_is_found_in_that_band():
    rng = np.random.default_rng(5)
    base = _base([rng.normal(0, 1, size=(20, 3))], BANDS3)
    rec = rng.normal(0, 1, size=(8, 3))
    rec[:, 2] += 3.0
    v = base.test(_scores(rec, BANDS3))["pinion"]
    assert v["fault"] is True
    assert v["band"] == "250-500 Hz" and v["band_hz"] == [250.0, 500.0]


def test_saved_baseline_gives_the_same_verdict(tmp_path):
    rng = np.random.default_rng(6)
    base = _base(
        [rng.normal(0, 1, size=(12, 3)), rng.normal(0.5, 1, size=(9, 3))], BANDS3
    )
    rec = _scores(rng.normal(2.0, 1, size=(8, 3)), BANDS3)
    path = tmp_path / "base.json"
    base.save(path)
    again = BandBaseline.load(path)
    assert again.test(rec) == base.test(rec)
    assert again.n_segments == 21 and again.n_records == 2
    d = json.loads(path.read_text())
    assert "records" in d and "data" not in d  # scores, never signals
    (tmp_path / "bad.json").write_text('{"format": "something else"}')
    with pytest.raises(ValueError, match="not a baseline file"):
        BandBaseline.load(tmp_path / "bad.json")


def test_a_record_at_another_rate_or_speed_is_refused():
    rng = np.random.default_rng(7)
    base = _base([rng.normal(0, 1, size=(12, 3))], BANDS3)  # fs 1000 Hz, 30 Hz pinion
    base.check_compatible(1000.0, 31.0)  # 3 % off: accepted
    with pytest.raises(ValueError, match="built at fs 1000 Hz, the record has 2000 Hz"):
        base.check_compatible(2000.0, 30.0)
    with pytest.raises(ValueError, match="more than 5 % from the baseline's"):
        base.check_compatible(1000.0, 32.0)
    other = _scores(rng.normal(size=(6, 2)), BANDS3[:2])
    with pytest.raises(ValueError, match="not scored in the baseline's bands"):
        base.test(other)


def test_the_statistic_is_saved_and_a_record_of_another_is_refused(tmp_path):
    rng = np.random.default_rng(8)
    locked = [
        dataclasses.replace(_scores(rng.normal(size=(12, 3)), BANDS3), statistic=s)
        for s in ("phase-locked", "phase-locked")
    ]
    base = BandBaseline.from_scores(locked, fs=1000.0, teeth=(20, None), channel="a")
    assert base.statistic == "phase-locked"
    path = tmp_path / "base.json"
    base.save(path)
    again = BandBaseline.load(path)
    assert again.statistic == "phase-locked"
    rec = _scores(rng.normal(size=(8, 3)), BANDS3)
    with pytest.raises(ValueError, match="statistic 'line-db', the baseline with"):
        again.test(rec)
    v = again.test(dataclasses.replace(rec, statistic="phase-locked"))["pinion"]
    assert v["unit"] == "floor units, phase-locked" and v["score_db"] is None
    j = [b.label() for b in BANDS3].index(v["band"])
    assert v["score"] == pytest.approx(rec.scores["pinion"][:, j].mean())
    with pytest.raises(ValueError, match="different statistics"):
        BandBaseline.from_scores(
            [locked[0], _scores(rng.normal(size=(12, 3)), BANDS3)],
            fs=1000.0, teeth=(20, None), channel="a",
        )  # fmt: skip
    d = json.loads(path.read_text())
    d["statistic"] = "kurtosis"
    path.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="unknown statistic 'kurtosis'"):
        BandBaseline.load(path)
    del d["statistic"]  # a file from before the statistic was stored: line-db
    path.write_text(json.dumps(d))
    assert BandBaseline.load(path).statistic == "line-db"
