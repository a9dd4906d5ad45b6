"""Computed order tracking: a ramped run's tach-resampled TSA recovers the constant-speed one."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from diagnose.baseline import track_shafts
from diagnose.synchronous import shaft_revolutions, synchronous_signals
from diagnose.tach import tach_pulse_times
from diagnose.tsa import tsa
from diagnose.tsa_signals import difference_signal
from synth.sensor import tach_signal

FS = 10_000.0
ZP, ZG = 27, 31


def pattern(theta):
    """A shaft-periodic signature: two mesh harmonics, a shaft order, a local dip."""
    bump = np.exp(-0.5 * ((np.mod(theta, 2 * np.pi) - 1.0) / 0.08) ** 2)
    return (
        np.cos(ZP * theta)
        + 0.4 * np.cos(2 * ZP * theta + 0.3)
        + 0.2 * np.cos(theta + 1.1)
        - 0.3 * bump * np.cos(ZP * theta)
    )


def ramp_angle(t, f0, f1, duration):
    """Shaft angle [rad] of a linear speed ramp from f0 to f1 [Hz] over duration."""
    return 2 * np.pi * (f0 * t + 0.5 * (f1 - f0) / duration * t**2)


def rel(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2) / np.mean(b**2)))


def test_ramped_tsa_recovers_the_constant_speed_one_synthetic():
    n = 30_000
    t = np.arange(n) / FS
    theta_c = 2 * np.pi * 10.0 * t  # 600 rpm
    theta_r = ramp_angle(t, 9.0, 11.0, t[-1])  # 540 -> 660 rpm, +-10 %
    x = np.stack([pattern(theta_c), pattern(theta_r)])
    sync = []
    for theta, sig in zip((theta_c, theta_r), x, strict=True):
        tp = tach_pulse_times(tach_signal(theta), FS)
        revs = shaft_revolutions(sig, FS, pulse_times=tp, samples_per_rev=1024)
        sync.append(synchronous_signals(revs.revs, n_teeth=ZP))
    truth = pattern(2 * np.pi * np.arange(1024) / 1024)
    truth -= truth.mean()
    # both equal the pattern itself: the sub-sample tach edges and the
    # time-of-angle spline leave a few 1e-4 of error
    assert rel(sync[0].tsa, truth) < 1e-3
    assert rel(sync[1].tsa, truth) < 2e-3
    assert rel(sync[1].difference, sync[0].difference) < 2e-2
    # the nominal-speed average of the ramped record is not the pattern
    nominal = tsa(x[1], FS, rpm=600.0, samples_per_rev=1024).signal
    assert rel(nominal - nominal.mean(), truth) > 0.5


def test_noise_scatter_follows_one_over_r(rng):
    # white noise: the TSA difference signal's mean square equals the scatter
    # estimate, and both fall as 1/R with the revolutions averaged (McFadden)
    n = 100_000
    x = rng.normal(size=(3, n))
    t = np.arange(n) / FS
    tp = tach_pulse_times(tach_signal(2 * np.pi * 25.0 * t), FS)
    revs = shaft_revolutions(x, FS, pulse_times=tp, samples_per_rev=400)
    r = revs.n_revolutions
    assert r >= 240
    full = synchronous_signals(revs.revs, n_teeth=ZP)
    quarter = synchronous_signals(revs.revs[:, : r // 4], n_teeth=ZP)
    for s in (full, quarter):
        assert_allclose(np.mean(s.difference**2, axis=-1), s.difference_noise, rtol=0.2)
    assert_allclose(
        quarter.difference_noise / full.difference_noise, r / (r // 4), rtol=0.1
    )


@pytest.fixture
def rng():
    return np.random.default_rng(3)


def test_revolutions_report_the_mean_speed():
    n = 20_000
    t = np.arange(n) / FS
    theta = ramp_angle(t, 9.0, 11.0, t[-1])
    tp = tach_pulse_times(tach_signal(theta), FS)
    revs = shaft_revolutions(np.cos(ZP * theta), FS, pulse_times=tp)
    # complete revolutions 0..R-1 of the pinion: R over their duration
    t0, t1 = tp[0], tp[revs.n_revolutions]
    assert_allclose(revs.rpm, 60.0 * revs.n_revolutions / (t1 - t0), rtol=1e-9)
    gear = shaft_revolutions(
        np.cos(ZP * theta), FS, pulse_times=tp, speed_ratio=ZP / ZG
    )
    assert_allclose(gear.rpm, revs.rpm * ZP / ZG, rtol=0.02)
    assert revs.angle_signal().shape == (revs.n_revolutions * revs.samples_per_rev,)


def test_synchronous_signals_rejects_bad_input():
    with pytest.raises(ValueError, match="n_teeth must be an integer >= 3"):
        synchronous_signals(np.zeros((2, 64)), n_teeth=2)
    with pytest.raises(ValueError, match="revs must have shape"):
        synchronous_signals(np.zeros(64), n_teeth=ZP)


def _spec(profile, variation):
    from synth.dataset import RunSpec

    return RunSpec(
        run_id=0, seed=0, pair_seed=7, duration=1.0, fs=FS, spalled=False,
        speed_rpm=1000.0, speed_profile=profile, speed_variation=variation,
        speed_fluctuation_frequency=1.5, load_torque=165.0, roughness=0.8e-6,
        fractal_dimension=1.3, backlash=40e-6, te_amplitude=10e-6,
        support_stiffness_factor=1.0, support_damping_factor=1.0,
        eccentricity_pinion=10e-6, eccentricity_gear=10e-6, pitch_error=5e-6,
        snr_db=math.inf, resonance_frequency=3000.0, resonance_damping=0.05,
    )  # fmt: skip


@pytest.mark.slow
def test_ramped_tsa_recovers_the_constant_speed_one_simulated():
    # The same machine at a constant 1000 rpm and on a +-5 % ramp about it,
    # noise-free. Order-tracked from the tach, the ramped run's pinion TSA is
    # the constant-speed one up to the dynamics (the response does change
    # with the instantaneous speed: about -8 dB here); averaged at the
    # nominal speed instead, it has nothing in common with it.
    from synth.dataset import simulate_physics

    sig = {
        p: simulate_physics(_spec(p, v), rng=np.random.default_rng(0)).signals.astype(
            np.float64
        )
        for p, v in (("constant", 0.0), ("ramp_up", 0.05))
    }
    out = {}
    for p, s in sig.items():
        pin, _ = track_shafts(s[:4], s[4], FS, z_pinion=ZP, z_gear=ZG, gear=False)
        out[p] = synchronous_signals(pin.revs, n_teeth=ZP)
    spr = out["constant"].tsa.shape[-1]
    nominal = tsa(sig["ramp_up"][:4], FS, rpm=1000.0, samples_per_rev=spr).signal
    nominal -= nominal.mean(axis=-1, keepdims=True)
    for c in range(4):
        ref = out["constant"].tsa[c]
        assert rel(out["ramp_up"].tsa[c], ref) < 0.5
        assert rel(nominal[c], ref) > 0.9
        d_ref = out["constant"].difference[c]
        assert rel(out["ramp_up"].difference[c], d_ref) < 0.5
        assert rel(difference_signal(nominal[c], n_teeth=ZP), d_ref) > 1.0
