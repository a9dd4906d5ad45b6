"""The CNN's input: windows cover the run; angle resampling makes an order a fixed line."""

from __future__ import annotations

import numpy as np
import pytest

from diagnose.models.windows import WindowSpec, model_input, window_starts


def test_window_starts_cover_the_input_and_stay_inside():
    for n, length, stride in [(10, 4, 3), (2048, 512, 256), (5000, 2048, 1024)]:
        s = window_starts(n, length, stride)
        assert s[0] == 0 and s[-1] == n - length
        assert np.all(np.diff(s) <= stride)
    assert window_starts(100, 512, 256).size == 0


def _tach(theta):
    return np.where(np.mod(theta, 2 * np.pi) < 0.3, 5.0, 0.0)


def test_angle_input_turns_a_shaft_order_at_varying_speed_into_one_line():
    fs, order, spr = 10_000.0, 27, 512
    t = np.arange(40_000) / fs
    f_rot = 10.0 * (1 + 0.1 * t)  # speed ramps 10 -> 14 Hz
    theta = 2 * np.pi * np.cumsum(f_rot) / fs
    acc = np.sin(order * theta)[None, :]
    x = model_input(acc, fs, WindowSpec(representation="angle", samples_per_rev=spr),
                    tach=_tach(theta))  # fmt: skip
    assert x.dtype == np.float32 and x.shape[1] % spr == 0
    n_rev = x.shape[1] // spr
    spec = np.abs(np.fft.rfft(x[0]))
    peak = int(np.argmax(spec))
    assert peak == order * n_rev  # exactly on the order bin
    assert spec[peak] > 20 * np.median(spec)
    raw = np.abs(np.fft.rfft(acc[0]))  # the raw spectrum smears over the ramp
    assert raw.max() < 0.5 * spec[peak] * acc.shape[1] / x.shape[1]


def test_raw_input_is_the_signal_and_angle_needs_a_speed():
    acc = np.random.default_rng(0).normal(size=(2, 1000))
    x = model_input(acc, 1000.0, WindowSpec(representation="raw"))
    np.testing.assert_array_equal(x, acc.astype(np.float32))
    with pytest.raises(ValueError, match="needs a pinion tach or a speed"):
        model_input(acc, 1000.0, WindowSpec(representation="angle"))


def test_window_spec_refuses_bad_values():
    with pytest.raises(ValueError, match="representation must be"):
        WindowSpec(representation="wavelet")
    with pytest.raises(ValueError, match="length must be an integer"):
        WindowSpec(representation="raw", length=8)
