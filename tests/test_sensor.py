"""Sensor model: transfer path, anti-aliasing and sampling, noise at SNR, tach."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy import signal

from synth.dataset import plan as plan_module
from synth.sensor import (
    CHANNELS,
    STANDARD_GRAVITY,
    UNITS,
    SensorModel,
    add_noise,
    anti_alias,
    anti_alias_sos,
    channels_for,
    measure,
    sample,
    tach_signal,
    transfer_path_sos,
)


@pytest.fixture
def rng():
    return np.random.default_rng(20240501)


def _analog_transmissibility(f, fn, zeta):
    r = f / fn
    return np.sqrt((1 + (2 * zeta * r) ** 2) / ((1 - r**2) ** 2 + (2 * zeta * r) ** 2))


@pytest.mark.parametrize("fn, zeta", [(3000.0, 0.05), (1200.0, 0.02), (8000.0, 0.1)])
def test_transfer_path_is_the_base_excitation_transmissibility(fn, zeta):
    fs = 120_000.0
    sos = transfer_path_sos(fn, zeta, fs)
    f = np.array([0.0, 0.2 * fn, 0.7 * fn, fn])
    _, h = signal.sosfreqz(sos, worN=f, fs=fs)
    # analytic SDOF transmissibility; exact at DC and at fn (pre-warped bilinear),
    # close elsewhere well below fs/2
    assert_allclose(abs(h[0]), 1.0, rtol=1e-9)
    assert_allclose(abs(h[3]), math.sqrt(1 + 4 * zeta**2) / (2 * zeta), rtol=1e-6)
    assert_allclose(np.abs(h), _analog_transmissibility(f, fn, zeta), rtol=0.02)
    # the peak is at fn
    grid = np.linspace(0.5 * fn, 1.5 * fn, 2001)
    _, hg = signal.sosfreqz(sos, worN=grid, fs=fs)
    assert abs(grid[np.argmax(np.abs(hg))] - fn) < 0.03 * fn


def test_each_anti_alias_pass_meets_half_the_specification():
    # anti_alias runs the design forward and backward, so each pass needs half the
    # ripple and half the attenuation (the applied response is tested below)
    for fs_in in (40_000.0, 120_000.0):
        fs = 10_000.0
        sos = anti_alias_sos(fs_in, fs)
        _, h = signal.sosfreqz(
            sos,
            worN=[100.0, 0.2 * fs, 0.4 * fs, 0.5 * fs, 0.6 * fs, fs, 1.9 * fs],
            fs=fs_in,
        )
        db = 20 * np.log10(np.abs(h))
        assert np.all(np.abs(db[:3]) <= 0.05 + 1e-6)  # flat to 0.4 fs
        assert np.all(db[3:] <= -40 + 1e-6)  # each pass: half of the 80 dB


def test_applied_anti_alias_response_is_flat_and_stops_what_would_fold():
    # what anti_alias applies (forward and backward): |H|^2, zero phase
    for fs_in in (40_000.0, 120_000.0):
        fs = 10_000.0
        sos = anti_alias_sos(fs_in, fs)
        band = np.linspace(0.0, 0.4 * fs, 401)
        stop = np.linspace(0.5 * fs, 0.5 * fs_in, 2001)
        _, hb = signal.sosfreqz(sos, worN=band, fs=fs_in)
        _, hs = signal.sosfreqz(sos, worN=stop, fs=fs_in)
        assert np.all(np.abs(20 * np.log10(np.abs(hb) ** 2)) <= 0.1 + 1e-6)
        assert np.all(20 * np.log10(np.abs(hs) ** 2) <= -80.0)


@pytest.mark.parametrize("offset", [0, 3, 5])
def test_anti_alias_adds_no_delay_between_accelerometer_and_tach(offset):
    # an impulse at pinion angle 0 (3000 rpm) through the anti-alias filter alone
    # peaks where the tach's rising edge is, within one output sample
    fs_in, fs, k = 80_000.0, 10_000.0, 8
    n_in = 4_000 * k
    i0 = 2_000 * k + offset  # input sample where the pinion angle is 0 (mod 2 pi)
    theta = 2 * np.pi * 50.0 * (np.arange(n_in) - i0) / fs_in
    x = np.zeros(n_in)
    x[i0] = 1.0
    y = sample(anti_alias(x[np.newaxis], fs_in, fs), fs_in, fs, n_in // k)[0]
    tach = tach_signal(sample(theta[np.newaxis], fs_in, fs, n_in // k)[0])
    j = np.flatnonzero((tach[:-1] < 2.5) & (tach[1:] >= 2.5))
    edges = j + (2.5 - tach[j]) / (tach[j + 1] - tach[j])
    edge = edges[np.argmin(abs(edges - i0 / k))]
    assert abs(np.argmax(y) - edge) <= 1.0
    assert abs(edge - i0 / k) < 0.5  # the tach edge is at angle 0


def test_accelerometer_units_are_defined_once():
    assert plan_module.SENSOR_UNITS is UNITS
    assert [c.unit for c in channels_for("g")] == ["g"] * 4 + ["V"]
    for bad in (
        lambda: channels_for("mm/s"),
        lambda: SensorModel(fs=1e4, unit="mm/s"),
        lambda: measure(
            np.zeros((4, 80)),
            np.zeros(80),
            fs_in=8e4,
            fs=1e4,
            n_samples=10,
            resonance_frequency=3e3,
            resonance_damping=0.05,
            snr_db=math.inf,
            rng=np.random.default_rng(0),
            unit="mm/s",
        ),
    ):
        with pytest.raises(ValueError, match=r"unit must be one of 'm/s\^2', 'g'"):
            bad()


def test_sample_takes_every_kth_sample_or_interpolates():
    x = np.arange(100.0)[np.newaxis]
    assert_array_equal(sample(x, 40.0, 10.0, 5, start=3), [[3, 7, 11, 15, 19]])
    assert_allclose(sample(x, 25.0, 10.0, 4), [[0.0, 2.5, 5.0, 7.5]])
    with pytest.raises(ValueError, match="too few"):
        sample(x, 40.0, 10.0, 30)


def test_noise_meets_the_snr_per_channel_relative_to_its_own_power(rng):
    n = 200_000
    t = np.arange(n) / 10_000.0
    x = np.stack([np.sin(2 * np.pi * 270 * t), 30.0 * np.sin(2 * np.pi * 50 * t)])
    for snr in (-4.0, 0.0, 10.0):
        noisy = add_noise(x, snr, rng)
        noise = noisy - x
        measured = 10 * np.log10(np.mean(x**2, axis=1) / np.mean(noise**2, axis=1))
        assert_allclose(measured, snr, atol=0.05)
        assert abs(np.mean(noise[0])) < 0.01  # zero-mean white noise
    assert_array_equal(add_noise(x, math.inf, rng), x)


def test_tach_rises_through_half_amplitude_at_pinion_angle_zero():
    fs, f_r, phase = 10_000.0, 37.3, 0.4  # rev/s; the angle starts at 0.4 rad
    t = np.arange(10_000) / fs
    theta = phase + 2 * np.pi * f_r * t
    tach = tach_signal(theta)
    assert tach.min() == 0.0 and tach.max() == 5.0
    up = np.flatnonzero((tach[:-1] < 2.5) & (tach[1:] >= 2.5))
    frac = (2.5 - tach[up]) / (tach[up + 1] - tach[up])
    crossings = (up + frac) / fs
    expected = (2 * np.pi * np.arange(1, 38) - phase) / (2 * np.pi * f_r)
    assert crossings.size == expected.size  # one pulse per revolution
    assert_allclose(crossings, expected, atol=1e-9)
    high = np.mean(tach > 2.5)
    assert_allclose(high, 0.05, atol=0.002)  # 5 % duty


def test_measure_shapes_units_and_order(rng):
    fs_in, fs, n = 80_000.0, 10_000.0, 2_000
    skip = 1_600
    t = np.arange(skip + n * 8 + skip) / fs_in  # settled margins at both ends
    amp = np.array([1.0, 2.0, 3.0, 4.0])[:, np.newaxis]
    acc = amp * np.sin(2 * np.pi * 100.0 * t)  # far below the resonance: gain ~1
    theta = 2 * np.pi * 10.0 * t
    kw = dict(
        fs_in=fs_in,
        fs=fs,
        n_samples=n,
        resonance_frequency=3000.0,
        resonance_damping=0.05,
        snr_db=math.inf,
        rng=rng,
        skip=skip,
    )
    out = measure(acc, theta, **kw)
    assert out.shape == (len(CHANNELS), n) and out.dtype == np.float32
    assert [c.name for c in CHANNELS] == [
        "acc_pinion_x",
        "acc_pinion_y",
        "acc_gear_x",
        "acc_gear_y",
        "tach",
    ]
    peak = np.abs(out[:4]).max(axis=1)
    assert_allclose(
        peak, amp[:, 0] * _analog_transmissibility(100.0, 3000.0, 0.05), rtol=0.01
    )
    in_g = measure(acc, theta, unit="g", **kw)
    assert_allclose(in_g[:4] * STANDARD_GRAVITY, out[:4], rtol=1e-6)
    assert_array_equal(in_g[4], out[4])  # the tach stays in volts


def test_measure_shows_the_housing_resonance(rng):
    fs_in, fs, n = 120_000.0, 10_000.0, 20_000
    white = rng.standard_normal((4, (n + 200) * 12))
    theta = np.linspace(0, 100, white.shape[1])
    out = measure(
        white,
        theta,
        fs_in=fs_in,
        fs=fs,
        n_samples=n,
        resonance_frequency=3200.0,
        resonance_damping=0.05,
        snr_db=math.inf,
        rng=rng,
        skip=200 * 12,
    )
    f, p = signal.welch(out[0], fs=fs, nperseg=1024)
    assert abs(f[np.argmax(p)] - 3200.0) < 100.0
    assert p[np.argmin(abs(f - 3200))] / p[np.argmin(abs(f - 500))] > 50  # ~ (1/2ζ)^2


def test_sensor_model_drops_its_settling_prefix(rng):
    sm = SensorModel(fs=10_000.0, snr_db=10.0, settle_time=0.02)
    assert sm.settle_samples == 200
    assert SensorModel(fs=10_000.0, settle_time=0.02001).settle_samples == 201
    fs_in = 40_000.0
    t = np.arange((200 + 500 + 200) * 4) / fs_in
    acc = np.sin(2 * np.pi * 300 * t) * np.ones((4, 1))
    out = sm.measure(
        acc, 2 * np.pi * t, fs_in=fs_in, n_samples=500, rng=np.random.default_rng(1)
    )
    direct = measure(
        acc,
        2 * np.pi * t,
        fs_in=fs_in,
        fs=10_000.0,
        n_samples=500,
        resonance_frequency=3000.0,
        resonance_damping=0.05,
        snr_db=10.0,
        rng=np.random.default_rng(1),
        skip=800,
    )
    assert_array_equal(out, direct)
    # the record starts at t = 0.02 s: the tach sees the pinion angle there
    assert_allclose(out[4, 0], tach_signal(2 * np.pi * t[800::4][:500])[0])


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: transfer_path_sos(60_000.0, 0.05, 120_000.0), "resonance_frequency"),
        (lambda: transfer_path_sos(3000.0, 1.5, 120_000.0), "damping_ratio"),
        (lambda: anti_alias_sos(10_000.0, 20_000.0), "fs_out"),
        (lambda: SensorModel(fs=10_000.0, unit="mm/s"), "unit"),
        (
            lambda: add_noise(np.ones((1, 4)), math.nan, np.random.default_rng()),
            "snr_db",
        ),
    ],
)
def test_bad_sensor_input_is_refused(call, match):
    with pytest.raises(ValueError, match=match):
        call()


@pytest.mark.parametrize("n_ch", [4, 3])
def test_compiled_sensor_filter_is_scipy_sosfilt_then_sosfiltfilt(n_ch, rng):
    # the compiled pass that measure uses gives scipy's values bit for bit
    from synth import _kernels as K

    fs_in, fs = 90_000.0, 10_000.0
    x = rng.normal(size=(n_ch, 20_000)) * 1e3 + 50.0
    path = transfer_path_sos(3123.4, 0.05, fs_in)
    aa = anti_alias_sos(fs_in, fs)
    ref = signal.sosfiltfilt(aa, signal.sosfilt(path, x, axis=-1), axis=-1)
    ntaps = 2 * aa.shape[0] + 1 - min((aa[:, 2] == 0).sum(), (aa[:, 5] == 0).sum())
    edge = 3 * int(ntaps)
    ext = K.sensor_filter(x, path, aa, signal.sosfilt_zi(aa), edge)
    assert_array_equal(ext[:, edge : edge + x.shape[1]], ref)
    assert_array_equal(anti_alias(signal.sosfilt(path, x, axis=-1), fs_in, fs), ref)
