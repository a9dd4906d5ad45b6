"""Analytic and Gaussian-reference tests of diagnose.indicators."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from diagnose.indicators import (
    GAUSSIAN_MOMENT_RATIOS,
    baseline_variance,
    crest_factor,
    energy_operator,
    energy_operator_kurtosis,
    energy_ratio,
    fm0,
    fm4,
    fm4_star,
    gear_indicators,
    kurtosis,
    m6a,
    m6a_star,
    m8a,
    na4,
    na4_star,
    nb4,
    rms,
    sideband_energy_ratio,
    sideband_index,
    sideband_level_factor,
)
from diagnose.tsa import difference_signal, mesh_band_signal, regular_signal

SPR = 4096
THETA = 2 * np.pi * np.arange(SPR) / SPR

# Asymptotic variance of the sample moment ratio m_k / m_2^(k/2) of a
# Gaussian, by the delta method with the mean estimated:
#   var = mu_2k - mu_k^2 + (k mu_k / 2)^2 (mu_4 - 1) - k mu_k (mu_(k+2) - mu_k)
# = 24, 6120 and 1663200 for k = 4, 6, 8.
MOMENT_RATIO_VARIANCE = {4: 24.0, 6: 6120.0, 8: 1_663_200.0}


@pytest.fixture
def rng():
    return np.random.default_rng(seed=8080)


def _tsa(*, z=32, mesh=1.0, sb=(0.0, 0.0), extra=None):
    """TSA with a mesh line at order z, first sidebands ``sb`` and extras."""
    x = (
        mesh * np.cos(z * THETA)
        + sb[0] * np.cos((z - 1) * THETA)
        + sb[1] * np.cos((z + 1) * THETA)
    )
    for order, amp in (extra or {}).items():
        x = x + amp * np.cos(order * THETA + 0.3)
    return x


# --------------------------------------------------------------------------
# Gaussian references
# --------------------------------------------------------------------------
def test_gaussian_variance_constants():
    # the delta-method numbers above, from the Gaussian moments (2j - 1)!!
    def mu(p):
        return 0.0 if p % 2 else float(math.prod(range(p - 1, 0, -2)))

    for k, var in MOMENT_RATIO_VARIANCE.items():
        mk = mu(k)
        a = k * mk / 2
        v = mu(2 * k) - mk**2 + a**2 * (mu(4) - 1) - 2 * a * (mu(k + 2) - mk)
        assert_allclose(v, var)
        assert GAUSSIAN_MOMENT_RATIOS[k] == mk


@pytest.mark.parametrize(("func", "k"), [(kurtosis, 4), (fm4, 4), (m6a, 6), (m8a, 8)])
def test_moment_ratios_of_gaussian_noise(rng, func, k):
    n_rec, n = 64, 65_536
    x = rng.standard_normal((n_rec, n))
    values = func(x)
    assert values.shape == (n_rec,)
    # 5 standard errors of the mean of 64 records of 65536 samples each:
    # kurtosis +-0.012, M6A +-0.19, M8A +-3.1
    tol = 5 * math.sqrt(MOMENT_RATIO_VARIANCE[k] / (n_rec * n))
    assert_allclose(np.mean(values), GAUSSIAN_MOMENT_RATIOS[k], atol=tol)
    assert_allclose(np.mean(func(x, excess=True)), 0.0, atol=tol)


def test_difference_signal_of_gaussian_tsa_is_gaussian(rng):
    # removing orders keeps a Gaussian Gaussian: FM4, M6A, M8A of d
    x = rng.standard_normal((32, 2**15))
    d = difference_signal(x, n_teeth=40)
    n_eff = d.size
    for func, k in ((fm4, 4), (m6a, 6), (m8a, 8)):
        tol = 5 * math.sqrt(MOMENT_RATIO_VARIANCE[k] / n_eff)
        assert_allclose(np.mean(func(d)), GAUSSIAN_MOMENT_RATIOS[k], atol=tol)


def test_gear_indicators_on_gaussian_tsa(rng):
    x = rng.standard_normal(2**16)
    ind = gear_indicators(x, n_teeth=32)
    n = x.size
    for key, k in (("kurtosis", 4), ("fm4", 4), ("m6a", 6), ("m8a", 8), ("na4", 4)):
        tol = 5 * math.sqrt(MOMENT_RATIO_VARIANCE[k] / n)
        assert_allclose(ind[key], GAUSSIAN_MOMENT_RATIOS[k], atol=tol)


def test_nb4_of_gaussian_band_is_rayleigh_kurtosis(rng):
    # the envelope of a narrow-band Gaussian is Rayleigh: Pearson kurtosis
    # (32 - 3 pi^2) / (4 - pi)^2 = 3.245
    rayleigh = (32 - 3 * np.pi**2) / (4 - np.pi) ** 2
    x = rng.standard_normal((64, 2**14))
    b = mesh_band_signal(x, n_teeth=2000, harmonic=1, half_width=999)
    values = nb4(b)  # history-normalised over 64 stationary records
    assert values.shape == (64,)
    # 1998 independent complex bins a record, 64 records: the mean is known to
    # well under 1 %; 2 % leaves room for the history normalisation's bias
    assert_allclose(np.mean(values), rayleigh, rtol=0.02)


# --------------------------------------------------------------------------
# analytic values
# --------------------------------------------------------------------------
def test_sine_statistics():
    x = 2.0 * np.sin(THETA * 5)
    assert_allclose(rms(x), 2.0 / math.sqrt(2), rtol=1e-12)
    assert_allclose(crest_factor(x), math.sqrt(2), rtol=1e-12)
    assert_allclose(kurtosis(x), 1.5, rtol=1e-12)
    assert_allclose(kurtosis(x, excess=True), -1.5, rtol=1e-12)


def test_fm0_of_mesh_harmonics():
    x = _tsa(mesh=1.0)
    assert_allclose(fm0(x, n_teeth=32), 2.0, rtol=1e-12)  # ptp 2 / amplitude 1
    x2 = x + 0.5 * np.cos(64 * THETA)
    assert_allclose(fm0(x2, n_teeth=32), np.ptp(x2) / 1.5, rtol=1e-12)
    assert_allclose(fm0(x2, n_teeth=32, n_harmonics=1), np.ptp(x2) / 1.0, rtol=1e-12)


def test_sideband_index_and_level_factor():
    a, b = 0.2, 0.05
    x = _tsa(mesh=1.0, sb=(a, b))
    assert_allclose(sideband_index(x, n_teeth=32), (a + b) / 2, rtol=1e-12)
    sigma = math.sqrt((1 + a**2 + b**2) / 2)
    assert_allclose(sideband_level_factor(x, n_teeth=32), (a + b) / sigma, rtol=1e-12)


def test_sideband_energy_ratio_per_harmonic():
    sb1 = {32 + n: 0.01 * abs(n) for n in range(-6, 7) if n}  # sum 0.42
    sb2 = {64 + n: 0.02 for n in (-2, 1)}  # sum 0.04
    x = _tsa(mesh=1.0, extra={64: 0.5, **sb1, **sb2})
    ser = sideband_energy_ratio(x, n_teeth=32, harmonics=(1, 2))
    assert ser.shape == (2,)
    assert_allclose(ser, [0.42 / 1.0, 0.04 / 0.5], rtol=1e-10)
    ser3 = sideband_energy_ratio(x, n_teeth=32, harmonics=(1,), n_sidebands=3)
    assert_allclose(ser3, [0.01 * (1 + 2 + 3) * 2], rtol=1e-10)


def test_energy_ratio_and_energy_operator():
    x = _tsa(mesh=1.0, sb=(0.1, 0.1), extra={7: 0.05})
    d = difference_signal(x, n_teeth=32)
    r = regular_signal(x, n_teeth=32, n_sidebands=1)
    expected = (0.05 / math.sqrt(2)) / math.sqrt((1 + 0.01 + 0.01) / 2)
    assert_allclose(energy_ratio(d, r), expected, rtol=1e-10)
    # Teager-Kaiser of A cos(w n + p) is exactly A^2 sin^2(w)
    w = 2 * np.pi * 32 / SPR
    y = energy_operator(3.0 * np.cos(32 * THETA + 0.4), periodic=True)
    assert_allclose(y, 9.0 * np.sin(w) ** 2, rtol=1e-9)
    assert energy_operator(np.arange(10.0)).shape == (8,)
    # an impulse on a tone makes the energy operator impulsive
    spiky = 3.0 * np.cos(32 * THETA)
    spiky[100] += 1.0
    assert energy_operator_kurtosis(spiky, periodic=True) > 100


def test_na4_rises_with_growing_variance_and_star_uses_baseline(rng):
    g = rng.standard_normal(SPR)
    scales = np.array([1.0, 1.0, 1.0, 1.5, 2.0, 3.0])
    records = scales[:, None] * g  # identical shape, growing level
    k = kurtosis(g)
    expected = k * scales**4 / (np.cumsum(scales**2) / np.arange(1, 7)) ** 2
    assert_allclose(na4(records), expected, rtol=1e-10)
    assert np.all(np.diff(na4(records)[2:]) > 0)
    var0 = baseline_variance(records[:3])
    assert_allclose(var0, np.var(g), rtol=1e-12)
    assert_allclose(
        na4_star(records, baseline_variance=var0), k * scales**4, rtol=1e-10
    )
    assert_allclose(
        fm4_star(records, baseline_variance=var0), k * scales**4, rtol=1e-10
    )
    m6 = np.mean((g - g.mean()) ** 6) / np.var(g) ** 3
    assert_allclose(
        m6a_star(records, baseline_variance=var0), m6 * scales**6, rtol=1e-10
    )
    # a single record: NA4 is the kurtosis of the residual
    assert_allclose(na4(g), [k], rtol=1e-12)


def test_nb4_of_an_amplitude_modulated_band():
    # b = (1 + m cos theta) cos(32 theta): envelope 1 + m cos theta, kurtosis 1.5
    m = 0.4
    b = (1 + m * np.cos(THETA)) * np.cos(32 * THETA)
    assert_allclose(nb4(b), [1.5], rtol=1e-9)
    assert_allclose(mesh_band_signal(b, n_teeth=32), b - np.cos(32 * THETA), atol=1e-12)


def test_gear_indicators_keys_and_a_spalled_tooth(rng):
    healthy = _tsa(mesh=1.0, extra={64: 0.3}) + 0.02 * rng.standard_normal(SPR)
    ind = gear_indicators(healthy, n_teeth=32)
    assert list(ind) == [
        "rms",
        "kurtosis",
        "crest_factor",
        "fm0",
        "fm4",
        "m6a",
        "m8a",
        "na4",
        "nb4",
        "er",
        "eo",
        "si",
        "slf",
        "ser",
    ]
    assert all(isinstance(v, float) for v in ind.values())
    # a once-per-revolution impact on one tooth: localized, impulsive
    spall = healthy.copy()
    spall[1000:1040] += (
        0.5 * np.hanning(40) * np.cos(2 * np.pi * 5 * np.arange(40) / 40)
    )
    ind_s = gear_indicators(spall, n_teeth=32)
    for key in ("fm4", "m6a", "m8a", "na4", "crest_factor", "er", "si", "ser"):
        assert ind_s[key] > ind[key], key
    assert ind["fm4"] < 4 and ind_s["fm4"] > 10


def test_gear_indicators_conventions_are_parameters():
    x = _tsa(mesh=1.0, sb=(0.1, 0.1), extra={64: 0.5, 62: 0.05, 7: 0.05, 40: 0.05})
    base = gear_indicators(x, n_teeth=32)
    # FM0 over the first harmonic only: ptp / A(32) instead of ptp / (A(32) + A(64))
    one = gear_indicators(x, n_teeth=32, fm0_harmonics=1)
    assert_allclose(one["fm0"], base["fm0"] * 1.5, rtol=1e-10)
    # with no sidebands removed, d keeps orders 31 and 33 (and 7, 40, 62): ER rises
    keep = gear_indicators(x, n_teeth=32, n_sidebands=0)
    rms_d = np.sqrt((0.1**2 + 0.1**2 + 3 * 0.05**2) / 2)
    rms_r = np.sqrt((1 + 0.5**2) / 2)
    assert_allclose(keep["er"], rms_d / rms_r, rtol=1e-10)
    assert keep["er"] > base["er"]
    # NB4 band around the dominant harmonic (32), by default 32 +- 15 (so
    # with order 40), narrowed to +-1 order:
    # b = 0.1 cos 31t + 0.1 cos 33t = 0.2 cos 32t cos t, envelope 0.2 |cos t|
    narrow = gear_indicators(x, n_teeth=32, nb4_half_width=1)
    assert_allclose(narrow["nb4"], kurtosis(np.abs(np.cos(THETA))), rtol=1e-9)
    assert abs(narrow["nb4"] - base["nb4"]) > 5e-3  # the default band sees order 40


# --------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------
def test_rejects_bad_input():
    with pytest.raises(ValueError, match="NaN or infinite"):
        kurtosis([1.0, np.nan, 2.0, 3.0])
    with pytest.raises(ValueError, match="at least 4 samples"):
        fm4([1.0, 2.0])
    with pytest.raises(ValueError, match="above the TSA's Nyquist order"):
        fm0(np.zeros(64), n_teeth=40)
    with pytest.raises(ValueError, match="baseline_variance must be"):
        na4_star(np.zeros(64), baseline_variance=0.0)
    with pytest.raises(ValueError, match="one TSA of shape"):
        gear_indicators(np.zeros((2, 64)), n_teeth=8)
    with pytest.raises(ValueError, match="do not fit"):
        sideband_energy_ratio(np.zeros(64), n_teeth=30, n_sidebands=6)


def test_constant_signal_gives_nan_not_an_exception():
    assert math.isnan(kurtosis(np.ones(16)))
    assert math.isnan(crest_factor(np.zeros(16)))


def test_fm0_sums_mesh_harmonics_below_nyquist_only():
    # n = 16 samples per revolution, z = 4: order 8 is exactly Nyquist and is
    # not a mesh harmonic FM0 may count (the spec: harmonics below Nyquist)
    from diagnose.indicators import fm0

    i = np.arange(16)
    x = np.cos(2 * np.pi * 4 * i / 16) + 0.5 * np.cos(np.pi * i)
    assert_allclose(fm0(x, n_teeth=4), np.ptp(x) / 1.0, rtol=1e-12)
    assert_allclose(fm0(x, n_teeth=4), fm0(x, n_teeth=4, n_harmonics=1), rtol=1e-12)
    # odd n: order 8 of 17 is below Nyquist (8.5) and is summed
    i = np.arange(17)
    y = np.cos(2 * np.pi * 4 * i / 17) + 0.5 * np.cos(2 * np.pi * 8 * i / 17)
    assert_allclose(fm0(y, n_teeth=4), np.ptp(y) / 1.5, rtol=1e-12)
