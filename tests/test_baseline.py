"""The physics-derived baseline: analytic signals with known sidebands and faults.

Covers :mod:`diagnose.fault_score` (the score) and :mod:`diagnose.baseline` (the
detector calibrated on it) together: both are tested on the same signals.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from sklearn.utils.estimator_checks import parametrize_with_checks

import diagnose.baseline
from diagnose.baseline import PhysicsDetector, split_speed_column
from diagnose.fault_score import SHAFTS, PhysicsScore, gear_frequencies, physics_score

FS = 10_000.0
ZP, ZG = 27, 31
FP = 10.0  # pinion [Hz] (600 rpm): mesh 270 Hz
N = 50_000  # 5 s: every line below falls on a bin (df = 0.2 Hz)


@pytest.fixture
def rng():
    return np.random.default_rng(20240605)


def _t(n=N):
    return np.arange(n) / FS


def am_mesh(m, *, shaft_hz=FP, n=N):
    """cos(w_m t) (1 + m cos(w_s t)): sidebands of amplitude m/2 at f_m +- f_s."""
    t = _t(n)
    return np.cos(2 * np.pi * ZP * FP * t) * (1 + m * np.cos(2 * np.pi * shaft_hz * t))


def localized_fault(rng, *, shaft, depth, n=N, noise=0.3):
    """Mesh harmonics whose amplitude dips for one tooth once per shaft revolution."""
    t = _t(n)
    fm = ZP * FP
    f_shaft = FP if shaft == "pinion" else FP * ZP / ZG
    z = ZP if shaft == "pinion" else ZG
    mesh = np.cos(2 * np.pi * fm * t) + 0.5 * np.cos(4 * np.pi * fm * t + 0.4)
    frac = (t * f_shaft) % 1.0
    dip = np.where(frac < 1.0 / z, 1.0 - depth, 1.0)  # one tooth of z
    return mesh * dip + noise * rng.normal(size=n)


def healthy(rng, n=N, noise=0.3):
    return localized_fault(rng, shaft="pinion", depth=0.0, n=n, noise=noise)


# --- frequencies ---------------------------------------------------------------


def test_gear_frequencies():
    f = gear_frequencies(10.0, z_pinion=27, z_gear=31)
    assert_allclose(f["mesh_hz"], 270.0)
    assert_allclose(f["gear_hz"], 270.0 / 31)
    assert_allclose(f["mesh_hz"], f["gear_hz"] * 31)  # the same mesh seen from the gear


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan])
def test_gear_frequencies_rejects_bad_speed(bad):
    with pytest.raises(ValueError, match="pinion_hz must be finite and > 0"):
        gear_frequencies(bad, z_pinion=27, z_gear=31)


@pytest.mark.parametrize("z", [0, -3, 2.5, True])
def test_rejects_bad_teeth(z):
    with pytest.raises(ValueError, match="z_pinion must be an integer >= 3"):
        gear_frequencies(10.0, z_pinion=z, z_gear=31)


# --- the score on analytic signals -----------------------------------------------


@pytest.mark.parametrize("m", [0.05, 0.2, 0.6])
def test_sideband_fraction_of_am_mesh(m):
    # power: mesh 1/2, two sidebands (m/2)^2/2 each -> fraction (m^2/4)/(1/2 + m^2/4)
    ps = physics_score(am_mesh(m), FS, pinion_hz=FP, z_pinion=ZP, z_gear=ZG)
    expected = (m**2 / 4) / (0.5 + m**2 / 4)
    assert_allclose(ps.sideband_fraction[0], expected, rtol=1e-6)
    assert_allclose(ps.mesh_fraction, 0.5 / (0.5 + m**2 / 4), rtol=1e-6)
    # the envelope of the mesh band is 1 + m cos(w_p t): all its variance at f_p
    assert_allclose(ps.envelope_fraction[0], 1.0, rtol=1e-6)
    assert_allclose(ps.score_db[0], 5 * np.log10(expected), atol=1e-5)
    # nothing is modulated at the gear rate
    assert ps.sideband_fraction[1] < 1e-9
    assert ps.envelope_fraction[1] < 1e-9


def test_sidebands_at_gear_rate_count_for_the_gear():
    m = 0.3
    ps = physics_score(
        am_mesh(m, shaft_hz=FP * ZP / ZG, n=31 * 5000),  # whole gear revolutions
        FS,
        pinion_hz=FP,
        z_pinion=ZP,
        z_gear=ZG,
    )
    assert_allclose(ps.sideband_fraction[1], (m**2 / 4) / (0.5 + m**2 / 4), rtol=1e-3)
    assert ps.sideband_fraction[0] < 1e-6


def test_score_is_independent_of_gain_and_offset(rng):
    x = localized_fault(rng, shaft="pinion", depth=0.5)
    a = physics_score(x, FS, pinion_hz=FP, z_pinion=ZP, z_gear=ZG)
    b = physics_score(1e3 * x + 7.0, FS, pinion_hz=FP, z_pinion=ZP, z_gear=ZG)
    assert_allclose(b.score_db, a.score_db, rtol=1e-9, atol=1e-9)


def test_score_broadcasts_over_leading_axes(rng):
    x = np.stack([healthy(rng, n=20_000) for _ in range(6)]).reshape(2, 3, -1)
    ps = physics_score(x, FS, pinion_hz=FP, z_pinion=ZP, z_gear=ZG)
    assert ps.score_db.shape == (2, 3, 2)
    one = physics_score(x[1, 2], FS, pinion_hz=FP, z_pinion=ZP, z_gear=ZG)
    assert_allclose(ps.score_db[1, 2], one.score_db, rtol=1e-12)


def test_white_noise_fraction_is_the_windows_share_of_the_band(rng):
    # White noise spreads evenly over the bins: the sideband fraction is the
    # share of bins inside the windows (5 bins per line, the Hann main lobe).
    # Pinion, whole comb: N = 13 per side, harmonics k <= (fs/2 - 13 f_p)/f_m = 18.
    for n in (20_000, 80_000):
        ps = physics_score(rng.normal(size=n), FS, pinion_hz=FP, z_pinion=ZP, z_gear=ZG)
        share = 18 * 26 * 5 / (n // 2 + 1)
        assert_allclose(ps.sideband_fraction[0], share, rtol=0.1)
        assert ps.envelope_fraction[0] < 5 * 10 * 5 / (n // 2 + 1)


def test_localized_fault_raises_its_own_shaft_score(rng):
    base = physics_score(healthy(rng), FS, pinion_hz=FP, z_pinion=ZP, z_gear=ZG)
    for j, shaft in enumerate(SHAFTS):
        x = localized_fault(rng, shaft=shaft, depth=0.6)
        ps = physics_score(x, FS, pinion_hz=FP, z_pinion=ZP, z_gear=ZG)
        assert ps.score_db[j] > base.score_db[j] + 6.0  # dB
        assert ps.score_db[1 - j] < base.score_db[1 - j] + 3.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"fs": 0.0}, "fs must be a finite number > 0"),
        ({"n_sidebands": 0}, "n_sidebands must be >= 1"),
        ({"n_envelope_lines": 0}, "n_envelope_lines must be >= 1"),
        ({"n_harmonics": 0}, "n_harmonics must be >= 1"),
        ({"line_tolerance": -0.1}, "line_tolerance must be >= 0"),
        ({"envelope_band": (300.0, 100.0)}, "envelope_band must satisfy"),
    ],
)
def test_physics_score_rejects_bad_arguments(kwargs, match):
    args = {"fs": FS, **kwargs}
    fs = args.pop("fs")
    with pytest.raises(ValueError, match=match):
        physics_score(
            am_mesh(0.1, n=2000), fs, pinion_hz=FP, z_pinion=ZP, z_gear=ZG, **args
        )


def test_physics_score_rejects_mesh_above_nyquist():
    with pytest.raises(ValueError, match="at or above Nyquist"):
        physics_score(am_mesh(0.1, n=2000), FS, pinion_hz=200.0, z_pinion=ZP, z_gear=ZG)


def test_physics_score_rejects_nan():
    x = am_mesh(0.1, n=1000)
    x[10] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        physics_score(x, FS, pinion_hz=FP, z_pinion=ZP, z_gear=ZG)


# --- the detector ----------------------------------------------------------------


def _detector(**kw):
    return PhysicsDetector(
        **{"fs": FS, "z_pinion": ZP, "z_gear": ZG, "rpm": 600.0, **kw}
    )


def test_threshold_is_mean_plus_k_std_of_healthy_scores(rng):
    X = np.stack([healthy(rng) for _ in range(8)])
    det = _detector(n_std=2.5).fit(X)
    scores = det.score_shafts(X)
    assert_allclose(det.healthy_mean_, scores.mean(axis=0), rtol=1e-12)
    assert_allclose(det.healthy_std_, scores.std(axis=0, ddof=1), rtol=1e-12)
    assert_allclose(det.threshold_, det.healthy_mean_ + 2.5 * det.healthy_std_)
    assert det.n_healthy_ == 8


def test_detects_and_names_the_faulty_shaft(rng):
    det = _detector().fit(np.stack([healthy(rng) for _ in range(10)]))
    held_out = np.stack([healthy(rng) for _ in range(5)])
    assert det.predict(held_out).sum() <= 1  # 3 std: rare false alarms
    for shaft in SHAFTS:
        faulty = np.stack(
            [localized_fault(rng, shaft=shaft, depth=0.3) for _ in range(3)]
        )
        assert np.all(det.predict(faulty) == 1)
        assert np.all(det.decision_function(faulty) > 0)
        assert list(det.suspect_shaft(faulty)) == [shaft] * 3


def test_speed_refinement_recovers_an_off_nominal_speed(rng):
    # the run turns 1.2 % faster than the nominal 600 rpm; refined on the mesh line
    t = _t()
    fp = FP * 1.012
    x = np.cos(2 * np.pi * ZP * fp * t) * (1 + 0.3 * np.cos(2 * np.pi * fp * t))
    ev = (
        _detector()
        .fit(np.stack([x, x + 0.01 * rng.normal(size=x.size)]))
        .evidence(x[None])
    )
    assert_allclose(ev.shaft_hz[0, 0], fp, rtol=1e-5)
    assert_allclose(ev.sideband_fraction[0, 0], 0.0225 / 0.5225, rtol=1e-3)
    # with refinement switched off the lines are missed
    ev0 = _detector(speed_tolerance=0.0).fit(np.stack([x, x])).evidence(x[None])
    assert ev0.sideband_fraction[0, 0] < 0.01


def test_speed_column_matches_a_fixed_speed(rng):
    X = np.stack([healthy(rng, n=20_000) for _ in range(4)])
    fixed = _detector().fit(X)
    col = _detector(rpm="column").fit(np.column_stack([X, np.full(4, 600.0)]))
    assert_allclose(
        col.score_shafts(np.column_stack([X, np.full(4, 600.0)])),
        fixed.score_shafts(X),
        rtol=1e-12,
    )


def test_fit_ignores_labels(rng):
    X = np.stack([healthy(rng, n=20_000) for _ in range(4)])
    a = _detector().fit(X)
    b = _detector().fit(X, y=np.array([1, 0, 1, 0]))
    assert_allclose(a.threshold_, b.threshold_)


def test_fit_needs_two_healthy_signals(rng):
    with pytest.raises(ValueError, match="at least 2 signals"):
        _detector().fit(healthy(rng, n=5000)[None])


@pytest.mark.parametrize("speed", [0.0, -600.0, np.inf])
def test_speed_column_rejects_nonphysical_speeds(speed, rng):
    X = np.column_stack([np.stack([healthy(rng, n=2000)] * 2), [600.0, speed]])
    with pytest.raises(ValueError, match="row 1"):
        split_speed_column(X, "column")


@pytest.mark.parametrize("rpm", ["fast", -1.0, 0.0])
def test_rejects_bad_rpm(rpm, rng):
    with pytest.raises(ValueError, match="rpm must be a positive number or 'column'"):
        _detector().set_params(rpm=rpm).fit(np.stack([healthy(rng, n=2000)] * 2))


# scikit-learn's estimator contract; every check applies to this detector.
@parametrize_with_checks([PhysicsDetector()])
def test_sklearn_contract(estimator, check):
    check(estimator)


def test_standard_scores_name_the_suspect_shaft(rng):
    det = _detector().fit(np.stack([healthy(rng) for _ in range(6)]))
    faulty = np.stack([localized_fault(rng, shaft="gear", depth=0.3) for _ in range(2)])
    scores = det.score_shafts(faulty)
    z = det.standard_scores(scores)
    assert_allclose(z, (scores - det.healthy_mean_) / det.healthy_std_, rtol=1e-12)
    assert list(det.suspect_shaft(faulty)) == [SHAFTS[j] for j in np.argmax(z, axis=1)]
    # one signal's score (as analyze_recording has it) gives the same answer
    assert_allclose(det.standard_scores(scores[0]), z[0], rtol=1e-12)


def test_the_score_is_still_importable_from_baseline():
    for name, obj in [
        ("SHAFTS", SHAFTS),
        ("PhysicsScore", PhysicsScore),
        ("gear_frequencies", gear_frequencies),
        ("physics_score", physics_score),
    ]:
        assert getattr(diagnose.baseline, name) is obj
        assert name in diagnose.baseline.__all__


# --- thresholds for a stated false-alarm rate; 3-D input with a tach --------------

from machines import machine, runs  # noqa: E402
from scipy.stats import betabinom  # noqa: E402

from diagnose.baseline import STATISTICS  # noqa: E402
from diagnose.thresholds import conformal_threshold  # noqa: E402


def test_false_alarm_threshold_is_the_order_statistic_of_the_combined_score(rng):
    X = np.stack([healthy(rng, n=20_000) for _ in range(19)])
    det = _detector(false_alarm=0.05).fit(X)
    scores = det.score_shafts(X)
    z = (scores - scores.mean(axis=0)) / scores.std(axis=0, ddof=1)
    assert_allclose(det.z_threshold_, conformal_threshold(z.max(axis=1), 0.05))
    assert_allclose(
        det.threshold_, det.healthy_mean_ + det.z_threshold_ * det.healthy_std_
    )
    # with 19 runs the threshold is the largest healthy statistic: none flagged
    assert det.predict(X).sum() == 0


def test_false_alarm_refuses_too_few_healthy_runs(rng):
    X = np.stack([healthy(rng, n=5000) for _ in range(18)])
    with pytest.raises(ValueError, match=r"18 healthy runs cannot calibrate .* 19"):
        _detector(false_alarm=0.05).fit(X)
    with pytest.raises(ValueError, match="false_alarm must be a number in"):
        _detector(false_alarm=5).fit(X)


def test_false_alarms_on_fresh_healthy_signals_within_the_beta_binomial_interval(rng):
    # one calibration on 39 healthy signals, 300 fresh ones: the count of false
    # alarms is BetaBin(300; 2, 38) under the order-statistic guarantee (5 %)
    n_cal, m = 39, 300
    det = _detector(false_alarm=0.05).fit(
        np.stack([healthy(rng, n=10_000) for _ in range(n_cal)])
    )
    hits = det.predict(np.stack([healthy(rng, n=10_000) for _ in range(m)])).sum()
    lo, hi = betabinom.interval(0.999, m, 2, 38)
    assert lo <= hits <= hi


def test_statistic_must_be_known(rng):
    with pytest.raises(ValueError, match="statistic must be one of"):
        _detector(statistic="kurtosis").fit(np.stack([healthy(rng, n=5000)] * 2))
    assert STATISTICS == ("sidebands", "localisation")


@pytest.fixture(scope="module")
def tracked_runs():
    """Three lightly marked machines at 600/900 rpm: 30 healthy, 9 spalled runs."""
    rng = np.random.default_rng(5)
    ms = [machine(k) | {"mark_depth": 0.05} for k in range(3)]
    specs = [{"m": ms[k % 3], "rpm": (600.0, 900.0)[k % 2], "snr_db": 20.0}
             for k in range(39)]  # fmt: skip
    for s in specs[30:]:
        s["spall"] = 0.4
    X = runs(specs, rng)
    return X[:30], X[30:]


@pytest.mark.parametrize("statistic", STATISTICS)
def test_3d_input_with_a_tach_scores_every_channel_and_shaft(tracked_runs, statistic):
    H, S = tracked_runs
    det = PhysicsDetector(
        fs=FS, z_pinion=ZP, z_gear=ZG, channels=("ax", "ay", "tach"), tach="tach",
        statistic=statistic, false_alarm=0.05,
    ).fit(H)  # fmt: skip
    assert det.score_shafts(S).shape == (9, 2, 2)
    assert det.healthy_mean_.shape == (2, 2)
    assert det.channel_names_ == ("ax", "ay")
    assert det.predict(H).sum() <= 1  # the calibration runs themselves
    assert det.predict(S).mean() >= 0.8  # a deep dip on the pinion
    assert set(det.suspect_shaft(S)) == {"pinion"}


def test_3d_localisation_matches_the_constant_speed_one_at_constant_speed(rng):
    # without speed variation, the tach-resampled and the nominal-speed pinion
    # TSA agree, and so do their localisation scores (the gear's TSAs average
    # different revolutions: the tach's first edge is not at t = 0)
    t = np.arange(30_000) / FS
    theta = 2 * np.pi * 10.0 * t
    x = localized_fault(rng, shaft="pinion", depth=0.5, n=30_000, noise=0.0)
    from synth.sensor import tach_signal

    X3 = np.stack([x, tach_signal(theta)])[None]
    kw = {"fs": FS, "z_pinion": ZP, "z_gear": ZG, "statistic": "localisation"}
    tracked = PhysicsDetector(**kw, tach=1).fit(np.repeat(X3, 2, axis=0))
    flat = PhysicsDetector(**kw, rpm=600.0, speed_tolerance=0.0).fit(np.stack([x, x]))
    assert_allclose(
        tracked.score_shafts(X3)[0, 0, 0], flat.score_shafts(x[None])[0, 0], atol=0.05
    )
