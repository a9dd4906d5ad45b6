"""Thresholds for a stated false-alarm rate: the order-statistic guarantee, refusals."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.stats import binom

from diagnose.thresholds import (
    calibrate,
    conformal_threshold,
    false_alarm_interval,
    guaranteed_false_alarm,
    min_healthy_runs,
)


@pytest.fixture
def rng():
    return np.random.default_rng(1515)


@pytest.mark.parametrize(("fa", "n"), [(0.05, 19), (0.01, 99), (0.1, 9), (0.2, 4)])
def test_min_healthy_runs(fa, n):
    assert min_healthy_runs(fa) == n
    conformal_threshold(np.arange(float(n)), fa)  # n runs suffice
    with pytest.raises(ValueError, match=f"need at least {n}"):
        conformal_threshold(np.arange(float(n - 1)), fa)


def test_refusal_is_one_line_naming_the_counts():
    with pytest.raises(ValueError) as info:
        conformal_threshold(np.arange(18.0), 0.05)
    msg = str(info.value)
    assert "\n" not in msg
    assert "18 healthy runs" in msg
    assert "0.05" in msg
    assert "19" in msg


@pytest.mark.parametrize("bad", [0.0, 1.0, -0.1, 1.5, np.nan, "5%", True])
def test_rejects_bad_rates(bad):
    with pytest.raises(ValueError, match="false_alarm must be a number in"):
        conformal_threshold(np.arange(100.0), bad)


def test_rejects_non_finite_scores():
    s = np.arange(30.0)
    s[3] = np.nan
    with pytest.raises(ValueError, match="finite"):
        conformal_threshold(s, 0.05)


def test_order_statistic_rank():
    # k = ceil(0.95 (n + 1)): n = 19 -> 19th (the largest); n = 39 -> 38th
    s = np.arange(1.0, 20.0)
    assert conformal_threshold(s, 0.05) == 19.0
    assert conformal_threshold(np.arange(1.0, 40.0), 0.05) == 38.0
    assert conformal_threshold(np.arange(1.0, 100.0), 0.01) == 99.0
    # the order of the scores does not matter
    assert conformal_threshold(s[::-1], 0.05) == 19.0


@pytest.mark.parametrize("n", [19, 20, 38, 39, 57, 200])
def test_guaranteed_rate_within_one_over_n_plus_one_below(n):
    fa = 0.05
    g = guaranteed_false_alarm(n, fa)
    assert g <= fa + 1e-12
    assert g > fa - 1.0 / (n + 1)


@pytest.mark.parametrize(("n_cal", "fa"), [(19, 0.05), (40, 0.05), (99, 0.01)])
def test_false_alarm_rate_on_fresh_healthy_runs_is_within_its_binomial_interval(
    rng, n_cal, fa
):
    # Each repetition: calibrate on n_cal healthy scores, score one fresh healthy
    # run. Exceedances are then exactly Bernoulli(guaranteed rate), whatever the
    # distribution (heavy-tailed here), so the count is binomial.
    reps = 4000
    null = rng.standard_t(df=3, size=(reps, n_cal))
    fresh = rng.standard_t(df=3, size=reps)
    thr = np.array([conformal_threshold(row, fa) for row in null])
    hits = int(np.sum(fresh > thr))
    p = guaranteed_false_alarm(n_cal, fa)
    lo, hi = binom.interval(0.999, reps, p)
    assert lo <= hits <= hi, (hits, lo, hi, p)
    # and a rule one order statistic lower would be caught: its rate is
    # 1/(n_cal + 1) higher, outside the interval
    lower = np.array([np.sort(row)[-2] for row in null]) if n_cal == 19 else None
    if lower is not None:
        assert np.sum(fresh > lower) > hi


def test_one_calibration_on_many_fresh_runs_follows_the_beta_binomial(rng):
    n_cal, m, fa = 39, 2000, 0.05
    inside = 0
    for _ in range(200):
        thr = conformal_threshold(rng.normal(size=n_cal), fa)
        hits = int(np.sum(rng.normal(size=m) > thr))
        lo, hi = false_alarm_interval(n_cal, m, fa, confidence=0.9)
        inside += lo <= hits <= hi
    # 90 % intervals: 180 of 200 expected, binomial 3-sigma ~ +-13
    assert 165 <= inside <= 195


def test_calibrate_combines_components_for_the_whole_detector(rng):
    # 4 channels x 2 shafts of independent healthy scores: thresholding each
    # at 5 % would alarm ~34 % of the time; the combined statistic at 5 %
    n_cal, reps = 59, 3000
    fa = 0.05
    hits = 0
    for _ in range(reps):
        null = rng.normal(size=(n_cal, 4, 2)) * [[1.0, 3.0]] + 10.0
        cal = calibrate(null, false_alarm=fa)
        fresh = rng.normal(size=(1, 4, 2)) * [[1.0, 3.0]] + 10.0
        hits += int(cal.exceedance(fresh)[0] > 0)
    lo, hi = binom.interval(0.999, reps, guaranteed_false_alarm(n_cal, fa))
    # the standardisation is fitted on the same runs: allow its O(1/n) effect
    assert lo - 0.01 * reps <= hits <= hi + 0.01 * reps


def test_calibrate_without_rate_is_mean_plus_n_std(rng):
    s = rng.normal(size=(8, 2))
    cal = calibrate(s, n_std=2.5)
    assert_allclose(cal.threshold, s.mean(axis=0) + 2.5 * s.std(axis=0, ddof=1))
    assert cal.false_alarm is None
    assert_allclose(
        cal.exceedance(s), ((s - cal.threshold) / s.std(axis=0, ddof=1)).max(axis=1)
    )


def test_calibrate_refuses_too_few_runs_for_the_rate(rng):
    with pytest.raises(ValueError, match="need at least 99"):
        calibrate(rng.normal(size=(60, 2)), false_alarm=0.01)
    with pytest.raises(ValueError, match="at least 2 signals"):
        calibrate(rng.normal(size=(1, 2)))


def test_groups_count_once(rng):
    s = rng.normal(size=57)
    assert conformal_threshold(s, 0.05, groups=np.arange(57)) == conformal_threshold(
        s, 0.05
    )
    # each of 19 machines repeated 5 times: the same threshold as one run each
    one = rng.normal(size=19)
    rep = np.repeat(one, 5)
    assert (
        conformal_threshold(rep, 0.05, groups=np.repeat(np.arange(19), 5)) == one.max()
    )
    with pytest.raises(ValueError, match="18 healthy groups"):
        conformal_threshold(rep[:90], 0.05, groups=np.repeat(np.arange(18), 5))
    cal = calibrate(rep[:, None], false_alarm=0.05, groups=np.repeat(np.arange(19), 5))
    plain = calibrate(one[:, None], false_alarm=0.05)
    assert_allclose(cal.mean, plain.mean)
    assert cal.n_healthy == 19


def test_groups_restore_the_rate_for_a_fresh_group(rng):
    # 30 machines, each with its own offset and 6 runs: a fresh machine's run
    # exceeds the grouped threshold at the rate of 30 exchangeable units
    reps, fa = 3000, 0.05
    hits = 0
    for _ in range(reps):
        offsets = rng.normal(size=30)
        runs = offsets[:, None] + 0.3 * rng.normal(size=(30, 6))
        thr = conformal_threshold(runs.ravel(), fa, groups=np.repeat(np.arange(30), 6))
        hits += int(rng.normal() + 0.3 * rng.normal() > thr)
    lo, hi = binom.interval(0.999, reps, guaranteed_false_alarm(30, fa))
    assert lo - 0.01 * reps <= hits <= hi + 0.01 * reps
