"""Phase-locked envelope lines (:mod:`diagnose.phase_locked`)."""

import numpy as np
import pytest
import scipy.fft
import scipy.signal

from diagnose.band_scores import line_and_floor, score_bands
from diagnose.demod_bands import Band, squared_envelope_spectra
from diagnose.phase_locked import line_coefficients, phase_locked_lines

FS = 12_800.0
SEG = 1.0  # s: 1 Hz bins, the 30 Hz shaft lines on bins
BAND = [Band(2000.0, 6000.0)]


def _am(phases, a=0.3, noise=0.2, seed=0):
    """AM carrier at 4 kHz, shaft 30 Hz, modulation phase ``phases[j]`` in segment j."""
    rng = np.random.default_rng(seed)
    n = round(SEG * FS)
    t = np.arange(len(phases) * n) / FS
    phi = np.repeat(np.asarray(phases, float), n)
    x = (1 + a * np.cos(2 * np.pi * 30.0 * t + phi)) * np.cos(2 * np.pi * 4000.0 * t)
    return x + noise * rng.standard_normal(t.size)


def _lines(x):
    return phase_locked_lines(
        x, FS, pinion_hz=30.0, z_pinion=23, z_gear=None, bands=BAND, segment_s=SEG
    )


def test_coefficient_on_a_bin_is_the_windowed_rfft_bin_with_the_start_phase():
    rng = np.random.default_rng(1)
    e = rng.standard_normal((3, 2, 640))
    fs, seg = 640.0, 1.0  # 1 Hz bins
    x = line_coefficients(e, fs, [7.0, 12.0], segment_s=seg)
    w = scipy.signal.get_window("hann", 640, fftbins=True)
    ref = scipy.fft.rfft(e * w, axis=-1)[..., [7, 12]] * 2 / w.sum()
    # starts at whole seconds: the start phase of an integer-Hz line is 1
    np.testing.assert_allclose(x, ref, rtol=1e-12, atol=1e-12)
    # half a second later the 7 Hz line turns by -2 pi 7 * 0.5 = -7 pi
    half = line_coefficients(e, fs, [7.0], segment_s=0.5)
    np.testing.assert_allclose(half[1, :, 0], -ref[1, :, 0], rtol=1e-12, atol=1e-12)


def test_a_phase_locked_line_reads_its_amplitude_in_floor_units():
    pl = _lines(_am(np.zeros(8)))
    y = pl.scores["pinion"][:, 0, 0]  # band 0, harmonic 1
    # every segment in phase: y_j is |X_j| / floor_j, the line over its floor
    seg = _am(np.zeros(8)).reshape(8, -1)
    freq, amp = squared_envelope_spectra(seg, FS, BAND, f_max_hz=200.0)
    line, floor = line_and_floor(freq, amp, 30.0, exclude_hz=[30.0], halfwidth_hz=15.0)
    np.testing.assert_allclose(y, line[:, 0] / floor[:, 0], rtol=0.01)
    # squared envelope (1 + a cos)^2: the 30 Hz line is 2a = 0.6 [unit^2]
    assert line[:, 0].mean() == pytest.approx(0.6, rel=0.02)
    assert pl.mean("pinion")[0, 0] > 10 * pl.stderr("pinion")[0, 0]


def test_a_line_whose_phase_wanders_is_not_phase_locked_though_its_db_is_high():
    phases = np.random.default_rng(5).uniform(0, 2 * np.pi, 12)
    x_locked, x_wander = _am(np.zeros(12)), _am(phases)
    db = [
        score_bands(
            x, FS, pinion_hz=30.0, z_pinion=23, z_gear=None, bands=BAND, segment_s=SEG
        ).scores["pinion"][:, 0]
        for x in (x_locked, x_wander)
    ]
    # the dB line heights (comb 1, 2, 3) cannot tell the two apart ...
    assert db[0].mean() == pytest.approx(db[1].mean(), abs=0.5)
    locked, wander = _lines(x_locked), _lines(x_wander)
    # ... the phase-locked amplitude can
    assert locked.mean("pinion")[0, 0] > 10 * locked.stderr("pinion")[0, 0]
    assert abs(wander.mean("pinion")[0, 0]) < 3 * wander.stderr("pinion")[0, 0]


def test_noise_alone_gives_no_phase_locked_line():
    x = np.random.default_rng(9).standard_normal(round(10 * SEG * FS))
    pl = _lines(x)
    z = pl.mean("pinion") / pl.stderr("pinion")
    assert np.all(np.abs(z) < 3.5)


def test_a_single_segment_is_refused():
    with pytest.raises(ValueError, match="at least two"):
        _lines(_am(np.zeros(1)))
