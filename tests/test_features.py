"""GearFeatures: named features, analytic values, speed handling, sklearn contract."""

import math
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose
from sklearn.base import clone
from sklearn.ensemble import RandomForestClassifier
from sklearn.impute import SimpleImputer
from sklearn.model_selection import GroupKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.utils.estimator_checks import parametrize_with_checks

from diagnose.features import FEATURE_NAMES, TSA_INDICATORS, GearFeatures, gear_features

FS = 10_000.0
ZP, ZG = 27, 31


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def mesh(rpm, *, m=0.0, n=20_000, phase=0.0):
    """Mesh sinusoid at z_p * rpm/60, amplitude-modulated by m at the pinion rate."""
    t = np.arange(n) / FS
    fp = rpm / 60.0
    return np.cos(2 * np.pi * ZP * fp * t + phase) * (
        1 + m * np.cos(2 * np.pi * fp * t)
    )


def col(name):
    return FEATURE_NAMES.index(name)


def test_names_are_unique_and_match_the_output(rng):
    gf = GearFeatures(fs=FS, z_pinion=ZP, z_gear=ZG, rpm=600.0)
    out = gf.fit_transform(rng.normal(size=(3, 20_000)))
    names = gf.get_feature_names_out()
    assert out.shape == (3, len(names))
    assert len(set(names)) == len(names) == len(FEATURE_NAMES)
    assert list(names[-len(TSA_INDICATORS) :]) == [
        f"gear_tsa_{k}" for k in TSA_INDICATORS
    ]


def test_pure_mesh_sine_analytic_values():
    out = GearFeatures(fs=FS, z_pinion=ZP, z_gear=ZG, rpm=600.0).fit_transform(
        mesh(600.0)[None]
    )[0]
    # a sinusoid: RMS 1/sqrt(2), kurtosis 3/2, crest factor sqrt(2)
    assert_allclose(out[col("rms")], 1 / math.sqrt(2), rtol=1e-9)
    assert_allclose(out[col("kurtosis")], 1.5, rtol=1e-6)
    assert_allclose(out[col("crest_factor")], math.sqrt(2), rtol=1e-6)
    assert_allclose(out[col("mesh_power_fraction")], 1.0, rtol=1e-6)
    assert out[col("pinion_sideband_fraction")] < 1e-12
    # its pinion TSA is the same sinusoid: FM0 = 2 for a pure mesh sinusoid
    assert_allclose(out[col("pinion_tsa_fm0")], 2.0, rtol=1e-3)
    assert_allclose(out[col("pinion_tsa_rms")], 1 / math.sqrt(2), rtol=1e-3)


@pytest.mark.parametrize("m", [0.1, 0.4])
def test_am_mesh_sidebands(m):
    out = GearFeatures(fs=FS, z_pinion=ZP, z_gear=ZG, rpm=600.0).fit_transform(
        mesh(600.0, m=m)[None]
    )[0]
    assert_allclose(
        out[col("pinion_sideband_fraction")], (m**2 / 4) / (0.5 + m**2 / 4), rtol=1e-6
    )
    # SI: mean of the two first-order sideband amplitudes, m/2 each
    assert_allclose(out[col("pinion_tsa_si")], m / 2, rtol=2e-3)
    # SER with 6 sidebands: (m/2 + m/2) / 1
    assert_allclose(out[col("pinion_tsa_ser")], m, rtol=2e-3)


def test_speed_column_gives_each_row_its_own_speed():
    # two runs at different speeds in one matrix, each with its speed attached
    x_slow, x_fast = mesh(600.0, m=0.3), mesh(900.0, m=0.3)
    X = np.column_stack([np.stack([x_slow, x_fast]), [600.0, 900.0]])
    both = GearFeatures(fs=FS, z_pinion=ZP, z_gear=ZG, rpm="column").fit_transform(X)
    for row, (x, rpm) in enumerate([(x_slow, 600.0), (x_fast, 900.0)]):
        one = GearFeatures(fs=FS, z_pinion=ZP, z_gear=ZG, rpm=rpm).fit_transform(
            x[None]
        )
        assert_allclose(both[row], one[0], rtol=1e-10, equal_nan=True)
    assert_allclose(
        both[:, col("pinion_sideband_fraction")], 0.0225 / 0.5225, rtol=1e-6
    )


def test_nominal_speed_is_refined_on_the_mesh_line():
    # the run turns at 612 rpm while 600 is given: refinement finds the lines
    x = mesh(612.0, m=0.3)
    out = GearFeatures(fs=FS, z_pinion=ZP, z_gear=ZG, rpm=600.0).fit_transform(x[None])
    # off-bin lines lose a little to Hann leakage outside the +-2-bin windows
    assert_allclose(out[0, col("pinion_sideband_fraction")], 0.0225 / 0.5225, rtol=1e-2)
    raw = GearFeatures(fs=FS, z_pinion=ZP, z_gear=ZG, rpm=600.0, speed_tolerance=0.0)
    assert raw.fit_transform(x[None])[0, col("pinion_sideband_fraction")] < 0.01


def test_short_signals_give_nan_tsa_features_with_a_warning(rng):
    gf = GearFeatures(fs=FS, z_pinion=ZP, z_gear=ZG, rpm=600.0)  # 1 rev = 1000 samples
    with pytest.warns(UserWarning, match="less than one revolution"):
        out = gf.fit_transform(rng.normal(size=(2, 500)))
    tsa_cols = [i for i, name in enumerate(FEATURE_NAMES) if "_tsa_" in name]
    assert np.all(np.isnan(out[:, tsa_cols]))
    other = [i for i in range(len(FEATURE_NAMES)) if i not in tsa_cols]
    assert np.all(np.isfinite(out[:, other]))


def test_gear_features_function_matches_transformer():
    x = np.stack([mesh(600.0, m=0.2), mesh(600.0, m=0.1, phase=1.0)])
    direct = gear_features(x, FS, pinion_hz=10.0, z_pinion=ZP, z_gear=ZG)
    via = GearFeatures(
        fs=FS, z_pinion=ZP, z_gear=ZG, rpm=600.0, speed_tolerance=0.0
    ).fit_transform(x)
    assert_allclose(via, direct, rtol=1e-12)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"fs": -1.0}, "fs must be a finite number > 0"),
        ({"z_pinion": 0}, "z_pinion must be an integer >= 3"),
        ({"rpm": "tach"}, "rpm must be a positive number or 'column'"),
        ({"speed_tolerance": 1.5}, r"speed_tolerance must be in \[0, 1\)"),
    ],
)
def test_bad_parameters_raise_at_fit(params, match, rng):
    gf = GearFeatures(**{"fs": FS, "z_pinion": ZP, "z_gear": ZG, **params})
    with pytest.raises(ValueError, match=match):
        gf.fit(rng.normal(size=(2, 2000)))


def test_bad_speed_column_names_the_row(rng):
    X = np.column_stack([rng.normal(size=(3, 2000)), [600.0, 600.0, -5.0]])
    with pytest.raises(ValueError, match="row 2"):
        GearFeatures(fs=FS, z_pinion=ZP, z_gear=ZG, rpm="column").fit(X)


def test_in_a_pipeline_split_by_run(rng):
    # healthy vs sideband-modulated runs at mixed speeds; splits never share a run
    X, y, groups = [], [], []
    for run in range(12):
        rpm = [540.0, 600.0, 660.0][run % 3]
        m = 0.3 if run % 2 else 0.0
        x = mesh(rpm, m=m, n=10_000, phase=rng.uniform(0, 6)) + 0.3 * rng.normal(
            size=10_000
        )
        X.append(np.append(x, rpm))
        y.append(run % 2)
        groups.append(run)
    pipe = make_pipeline(
        GearFeatures(fs=FS, z_pinion=ZP, z_gear=ZG, rpm="column"),
        SimpleImputer(),
        RandomForestClassifier(n_estimators=20, random_state=0),
    )
    clone(pipe)  # parameters round-trip
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no NaN warnings: every run is long enough
        scores = cross_val_score(
            pipe, np.array(X), np.array(y), groups=groups, cv=GroupKFold(n_splits=3)
        )
    assert scores.mean() > 0.9


# The estimator contract. No expected-failure marks are needed: every check
# applies (signals shorter than a revolution, as the checks' small random
# inputs are, give NaN TSA features by design, which the checks accept).
@parametrize_with_checks([GearFeatures()])
def test_sklearn_contract(estimator, check):
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", ".*signal-shaft pair", UserWarning)
        check(estimator)


# --- several channels and a tach (3-D input) ------------------------------------

import machines  # noqa: E402

from diagnose.features import (  # noqa: E402
    CHANNEL_FEATURES,
    LOCALISATION_FEATURES,
    tracked_gear_features,
)
from synth.sensor import tach_signal  # noqa: E402

NAMES3 = ("ax", "ay", "tach")


def ramp_run(f0, f1, n=30_000, m=0.3):
    """Two channels of an AM mesh signal locked to the pinion angle, and its tach."""
    t = np.arange(n) / FS
    theta = 2 * np.pi * (f0 * t + 0.5 * (f1 - f0) / t[-1] * t**2)
    x = np.cos(ZP * theta) * (1 + m * np.cos(theta))
    return np.stack([x, 0.5 * x, tach_signal(theta)])


def test_3d_feature_names_per_channel_without_the_tach():
    X = ramp_run(10.0, 10.0)[None]
    gf = GearFeatures(fs=FS, channels=NAMES3, tach="tach").fit(X)
    names = list(gf.get_feature_names_out())
    assert len(names) == 2 * len(CHANNEL_FEATURES) == gf.transform(X).shape[1]
    assert names[0] == "ax__rms"
    assert "ay__pinion_tsa_fm4" in names
    assert "ay__gear_tsa_loc" in names
    assert not any(n.startswith("tach__") for n in names)
    assert gf.channel_names_ == ("ax", "ay")
    assert CHANNEL_FEATURES[-2:] == LOCALISATION_FEATURES


def test_tach_features_of_a_ramped_run_equal_the_constant_speed_ones():
    # the same pinion-locked signal at 600 rpm and on a 540 -> 660 rpm ramp:
    # order-tracked, its TSA and its order-domain sideband fractions agree
    const, ramp = ramp_run(10.0, 10.0), ramp_run(9.0, 11.0)
    gf = GearFeatures(fs=FS, channels=NAMES3, tach="tach")
    both = gf.fit_transform(np.stack([const, ramp]))
    names = list(gf.get_feature_names_out())
    for name in ("ax__pinion_tsa_rms", "ax__pinion_tsa_si", "ay__pinion_tsa_fm0",
                 "ax__pinion_sideband_fraction", "ax__mesh_power_fraction"):  # fmt: skip
        j = names.index(name)
        assert_allclose(both[1, j], both[0, j], rtol=5e-3, err_msg=name)
    # AM sidebands m/2 each: SI = m/2, sideband power (m^2/4)/(1/2 + m^2/4)
    assert_allclose(both[0, names.index("ax__pinion_tsa_si")], 0.15, rtol=2e-3)
    assert_allclose(
        both[:, names.index("ax__pinion_sideband_fraction")], 0.0225 / 0.5225, rtol=1e-3
    )
    # at a constant nominal speed (no tach) the ramp smears the lines: the
    # same features are off by more than half their value
    flat = GearFeatures(fs=FS, rpm=600.0).fit_transform(ramp[:1])[0]
    sb = 0.0225 / 0.5225
    assert abs(flat[col("pinion_sideband_fraction")] - sb) > 0.5 * sb
    assert abs(flat[col("pinion_tsa_si")] - 0.15) > 0.3 * 0.15


def test_3d_without_tach_is_2d_per_channel():
    x = np.stack([mesh(600.0, m=0.2), mesh(600.0, m=0.1, phase=1.0)])
    X3 = x[None]  # one run, two channels, no tach
    out3 = GearFeatures(fs=FS, channels=("a", "b"), rpm=600.0).fit_transform(X3)
    out2 = GearFeatures(fs=FS, rpm=600.0).fit_transform(x)
    n = len(CHANNEL_FEATURES)
    for c in range(2):
        assert_allclose(
            out3[0, c * n : c * n + len(FEATURE_NAMES)], out2[c], rtol=1e-12
        )


def test_tracked_function_matches_the_transformer():
    r = ramp_run(9.0, 11.0)
    direct = tracked_gear_features(r[:2], r[2], FS, z_pinion=ZP, z_gear=ZG)
    via = GearFeatures(fs=FS, z_pinion=ZP, z_gear=ZG, channels=NAMES3, tach=2)
    assert_allclose(via.fit_transform(r[None])[0], direct.ravel(), rtol=1e-12)


def test_localisation_feature_rises_with_a_local_dip(rng):
    m = machines.machine(0) | {"mark_depth": 0.0}
    healthy = machines.run(m, rpm=600.0, rng=rng, snr_db=30.0)
    spalled = machines.run(m, rpm=600.0, rng=rng, snr_db=30.0, spall=0.3)
    gf = GearFeatures(fs=FS, channels=NAMES3, tach="tach")
    out = gf.fit_transform(np.stack([healthy, spalled]))
    j = list(gf.get_feature_names_out()).index("ax__pinion_tsa_loc")
    assert out[1, j] > 2.0 * out[0, j]


@pytest.mark.parametrize(
    ("params", "X", "match"),
    [
        ({"channels": NAMES3, "tach": "tach", "rpm": "column"}, None, None),
        ({"channels": ("a", "b", "c")}, None, "rpm='column'"),
        ({"channels": ("a", "b"), "tach": "tach"}, None, "channels names 2"),
        ({"pulses_per_rev": 0}, None, "pulses_per_rev must be an integer >= 1"),
    ],
)
def test_3d_bad_parameters(params, X, match):
    X = ramp_run(10.0, 10.0, n=12_000)[None]
    gf = GearFeatures(fs=FS, **params)
    if match is None:  # rpm is unused with a tach: fine
        gf.fit_transform(X)
        return
    if match == "rpm='column'":
        gf.set_params(rpm="column")
        match = "each run's speed comes from its tach"
    with pytest.raises(ValueError, match=match):
        gf.fit(X)


def test_3d_fit_then_other_input_is_refused():
    X = ramp_run(10.0, 10.0, n=12_000)[None]
    gf = GearFeatures(fs=FS, channels=NAMES3, tach="tach").fit(X)
    with pytest.raises(ValueError, match="features"):
        gf.transform(X[:, 0, :])
    with pytest.raises(ValueError):
        gf.transform(X[:, :2, :])


def test_3d_in_a_pipeline(rng):
    # healthy vs spalled runs of three machines, order-tracked, split by run
    specs = [
        (machines.machine(k % 3) | {"mark_depth": 0.1}, 0.3 * (k % 2))
        for k in range(12)
    ]
    X = np.stack([machines.run(m, rpm=(600.0, 700.0)[(k // 2) % 2], rng=rng, spall=s)
                  for k, (m, s) in enumerate(specs)])  # fmt: skip
    y = np.array([k % 2 for k in range(12)])
    pipe = make_pipeline(
        GearFeatures(fs=FS, channels=NAMES3, tach="tach"),
        SimpleImputer(),
        RandomForestClassifier(n_estimators=20, random_state=0),
    )
    clone(pipe)
    scores = cross_val_score(pipe, X, y, groups=np.arange(12), cv=GroupKFold(3))
    assert scores.mean() > 0.8
