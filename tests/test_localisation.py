"""Localisation statistics of the difference signal: analytic values and invariances."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from diagnose.localisation import (
    baseline_residual,
    localisation,
    monitored_peak,
    window_energy,
)

Z = 27


@pytest.fixture
def rng():
    return np.random.default_rng(11)


def test_window_energy_is_a_circular_moving_mean():
    d = np.arange(10.0)
    e = window_energy(d, n_teeth=5, window_teeth=1.0)  # 2 samples per window
    expected = [(d[j] ** 2 + d[(j + 1) % 10] ** 2) / 2 for j in range(10)]
    assert_allclose(e, expected)
    # the mean over angle is the mean square, whatever the window
    assert_allclose(e.mean(), np.mean(d**2))


@pytest.mark.parametrize("width", [1, 10, 20])
def test_localisation_of_energy_in_one_window(width):
    # n = 270, two teeth of 27 = 20 samples: energy within one window gives n/w
    d = np.zeros(270)
    d[100 : 100 + width] = 1.0
    loc = localisation(d, n_teeth=Z)
    assert_allclose(loc.ratio, 270 / 20)
    # the peak window's centre lies over the burst (a burst narrower than the
    # window leaves (20 - width) / 2 samples of play either way)
    tol = ((20 - width) / 2 + 0.5) * 2 * np.pi / 270
    assert abs(loc.angle - 2 * np.pi * (100 + (width - 1) / 2) / 270) <= tol


def test_localisation_of_spread_energy_is_one():
    theta = 2 * np.pi * np.arange(1080) / 1080
    d = np.cos(54 * theta)  # evenly spread: 4 periods in every 80-sample window
    assert_allclose(localisation(d, n_teeth=Z).ratio, 1.0, rtol=1e-9)
    assert_allclose(localisation(np.zeros(64), n_teeth=Z).ratio, 0.0)


def test_localisation_is_scale_free_and_broadcasts(rng):
    d = rng.normal(size=(3, 4, 512))
    a = localisation(d, n_teeth=Z)
    b = localisation(7.0 * d, n_teeth=Z)
    assert a.ratio.shape == (3, 4)
    assert_allclose(a.ratio, b.ratio)
    assert_allclose(localisation(d[1, 2], n_teeth=Z).ratio, a.ratio[1, 2])
    assert_allclose(a.ratio_db, 10 * np.log10(a.ratio))


def test_baseline_residual_removes_any_combination_of_references(rng):
    refs = rng.normal(size=(3, 2, 256))
    d = 0.7 * refs[0] - 1.3 * refs[2]
    r, beta = baseline_residual(d, refs)
    assert_allclose(r, 0.0, atol=1e-12)
    assert_allclose(beta, [[0.7, 0.0, -1.3]] * 2, atol=1e-12)


def test_monitored_peak_sees_a_local_change_beside_the_reference(rng):
    n = 512
    ref = rng.normal(size=(2, n))
    test = 1.2 * ref + 0.01 * rng.normal(size=(2, n))  # a load change, noise
    healthy = monitored_peak(test, ref[None], n_teeth=Z)
    bump = test.copy()
    bump[:, 200:220] += 0.5
    faulty = monitored_peak(bump, ref[None], n_teeth=Z)
    assert np.all(faulty.ratio > 10 * healthy.ratio)
    assert np.all(np.abs(faulty.angle - 2 * np.pi * 210 / n) < 2 * np.pi * 20 / n)
    # scale free: the noise level alone does not move it
    louder = monitored_peak(10 * test, 10 * ref[None], n_teeth=Z)
    assert_allclose(louder.ratio, healthy.ratio, rtol=1e-9)


@pytest.mark.parametrize(
    ("d", "refs", "match"),
    [
        (np.zeros(8), np.zeros((1, 1, 8)), "d must have shape"),
        (np.zeros((2, 8)), np.zeros((1, 3, 8)), "references must have shape"),
        (np.zeros((2, 8)), np.full((1, 2, 8), np.nan), "NaN"),
    ],
)
def test_baseline_residual_rejects_bad_shapes(d, refs, match):
    with pytest.raises(ValueError, match=match):
        baseline_residual(d, refs)


def test_window_energy_rejects_bad_window():
    with pytest.raises(ValueError, match="window_teeth must be a finite number > 0"):
        window_energy(np.zeros(64), n_teeth=Z, window_teeth=0.0)
