"""Calibration of the models' outputs: analytic checks of Platt, temperature, conformal, ECE."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from diagnose.models.calibration import (
    conformal_halfwidth,
    expected_calibration_error,
    fit_platt,
    fit_temperature,
    platt,
    softmax,
)


@pytest.fixture
def rng():
    return np.random.default_rng(20240917)


def test_platt_recovers_the_logistic_model_that_made_the_labels(rng):
    z = rng.normal(scale=2.0, size=20_000)
    y = rng.random(z.size) < platt(z, 1.7, -0.4)
    a, b = fit_platt(z, y.astype(int))
    assert_allclose([a, b], [1.7, -0.4], atol=0.08)


def test_temperature_recovers_the_softmax_temperature(rng):
    z = rng.normal(scale=3.0, size=(20_000, 4))
    p = softmax(z, 2.5)
    y = np.array([rng.choice(4, p=row) for row in p])
    assert_allclose(fit_temperature(z, y), 2.5, rtol=0.05)


def test_conformal_halfwidth_is_the_ceil_n_plus_1_order_statistic():
    r = np.arange(1.0, 20.0)  # n = 19: k = ceil(20 * 0.9) = 18
    assert conformal_halfwidth(r, 0.1) == 18.0
    assert conformal_halfwidth(r[:8], 0.1) == math.inf  # k = 9 > n = 8


def test_conformal_intervals_cover_exchangeable_residuals(rng):
    # split conformal: P(|r_new| <= q) >= 1 - alpha, and < 1 - alpha + 1/(n+1)
    n, alpha, trials = 49, 0.1, 4000
    cover = []
    for _ in range(trials):
        r = rng.standard_normal(n + 1)
        cover.append(abs(r[-1]) <= conformal_halfwidth(r[:-1], alpha))
    rate = np.mean(cover)
    assert 1 - alpha - 0.015 <= rate <= 1 - alpha + 1 / (n + 1) + 0.015


def test_ece_is_zero_for_calibrated_and_large_for_overconfident(rng):
    p = rng.random(200_000)
    y = (rng.random(p.size) < p).astype(int)
    assert expected_calibration_error(p, y) < 0.01
    over = np.where(p > 0.5, 0.99, 0.01)  # same decisions, overconfident
    assert expected_calibration_error(over, y) > 0.2


def test_ece_of_an_exact_case():
    # one bin at confidence 0.9 holding 4 runs, 3 right: |0.75 - 0.9| = 0.15
    assert_allclose(
        expected_calibration_error([0.9, 0.9, 0.1, 0.1], [1, 0, 0, 0]), 0.15
    )
