"""The monitored detector: per-machine references and thresholds, against the fleet."""

import numpy as np
import pytest
from machines import FS, ZG, ZP, machine, runs
from numpy.testing import assert_allclose
from scipy.stats import betabinom
from sklearn.base import clone

from diagnose.baseline import PhysicsDetector
from diagnose.monitoring import (
    MachineHistory,
    MonitoredDetector,
    history_scores,
    reference_indices,
)

CHANNELS = ("ax", "ay", "tach")
SPEEDS = (600.0, 900.0)


@pytest.fixture
def rng():
    return np.random.default_rng(2024)


def healthy_specs(m, n, rng):
    return [
        {"m": m, "rpm": SPEEDS[k % 2], "load": rng.uniform(0.8, 1.2), "snr_db": 10.0}
        for k in range(n)
    ]


def _detector(**kw):
    return MonitoredDetector(
        **{"fs": FS, "z_pinion": ZP, "z_gear": ZG, "channels": CHANNELS,
           "tach": "tach", **kw}
    )  # fmt: skip


@pytest.fixture(scope="module")
def fleet():
    """4 machines x 24 healthy training runs, 24 fresh healthy and 12 spalled each."""
    rng = np.random.default_rng(99)
    ms = [machine(k) for k in range(4)]
    train, fresh, spalled = [], [], []
    for m in ms:
        train.append(runs(healthy_specs(m, 24, rng), rng))
        fresh.append(runs(healthy_specs(m, 24, rng), rng))
        spec = [{**s, "spall": 0.25} for s in healthy_specs(m, 12, rng)]
        spalled.append(runs(spec, rng))
    ids = lambda n: np.repeat(np.arange(4), n)  # noqa: E731
    return {
        "train": (np.concatenate(train), ids(24)),
        "fresh": (np.concatenate(fresh), ids(24)),
        "spalled": (np.concatenate(spalled), ids(12)),
    }


def test_reference_indices_nearest_speed_within_tolerance():
    v = np.array([600.0, 900.0, 610.0, 700.0, 595.0])
    assert list(reference_indices(v, 600.0, n_references=2)) == [0, 4]
    assert list(reference_indices(v, 600.0, n_references=3, exclude=0)) == [4, 2]
    assert list(reference_indices(v, 1200.0)) == []
    assert list(reference_indices(v, 650.0, speed_tolerance=0.1)) == [2, 3, 0]


def test_false_alarms_on_fresh_healthy_runs_within_interval_and_spalls_found(fleet):
    X, ids = fleet["train"]
    det = _detector(false_alarm=0.05).fit(X, machines=ids)
    assert set(det.histories_) == {0, 1, 2, 3}
    Xf, idf = fleet["fresh"]
    fa_hits = det.predict(Xf, machines=idf)
    # each machine's threshold from its 24 leave-one-out scores, 24 fresh runs
    # each: the count per machine is BetaBin(24; 1, 24) (mean 4 %), the total
    # the sum of four independent ones
    k = 24  # ceil(0.95 * 25)
    pmf = betabinom.pmf(np.arange(25), 24, 25 - k, k)
    total = np.convolve(np.convolve(pmf, pmf), np.convolve(pmf, pmf))
    cdf = np.cumsum(total)
    hi = int(np.searchsorted(cdf, 0.9995))
    assert fa_hits.sum() <= hi
    Xs, ids_s = fleet["spalled"]
    assert det.predict(Xs, machines=ids_s).mean() >= 0.9


def test_the_fleet_threshold_misses_what_the_monitored_one_finds(fleet):
    # the machines' own marks are as localised as the spall: one threshold
    # for all of them cannot separate the spall from the worst-marked machine
    X, ids = fleet["train"]
    fleet_det = PhysicsDetector(
        fs=FS, z_pinion=ZP, z_gear=ZG, channels=CHANNELS, tach="tach",
        statistic="localisation", false_alarm=0.05,
    ).fit(X)  # fmt: skip
    mon = _detector(false_alarm=0.05).fit(X, machines=ids)
    Xs, ids_s = fleet["spalled"]
    tpr_fleet = fleet_det.predict(Xs).mean()
    tpr_mon = mon.predict(Xs, machines=ids_s).mean()
    assert tpr_mon > tpr_fleet + 0.3


def test_refuses_machines_with_too_few_healthy_runs(rng):
    m = machine(0)
    X = runs(healthy_specs(m, 12, rng), rng)
    ids = np.zeros(12, dtype=int)
    with pytest.raises(ValueError, match=r"machine 0: .* need at least 19"):
        _detector(false_alarm=0.05).fit(X, machines=ids)
    # ten runs calibrate a 10 % rate; and pooling machines is the other way out
    _detector(false_alarm=0.1).fit(X, machines=ids)
    X2 = runs(healthy_specs(machine(1), 12, rng), rng)
    pooled = _detector(false_alarm=0.05, threshold_scope="pooled").fit(
        np.concatenate([X, X2]), machines=np.repeat([0, 1], 12)
    )
    cal0, cal1 = pooled.calibrations_[0], pooled.calibrations_[1]
    assert cal0.calibration is cal1.calibration
    assert cal0.calibration.n_healthy == 24


def test_unknown_machine_and_missing_reference(rng, fleet):
    X, ids = fleet["train"]
    det = _detector(false_alarm=0.05).fit(X, machines=ids)
    with pytest.raises(ValueError, match=r"machine\(s\) \[7\] have no healthy history"):
        det.decision_function(X[:2], machines=np.array([7, 7]))
    far = runs([{"m": machine(0), "rpm": 2000.0}], rng)
    with pytest.warns(UserWarning, match="no healthy reference"):
        out = det.decision_function(far, machines=np.array([0]))
    assert np.isnan(out[0])
    with pytest.warns(UserWarning, match="no healthy reference"):
        assert det.predict(far, machines=np.array([0]))[0] == 0


def test_needs_a_tach_and_3d_input(fleet):
    X, ids = fleet["train"]
    with pytest.raises(ValueError, match="needs a tach"):
        _detector(tach=None).fit(X, machines=ids)
    with pytest.raises(ValueError, match=r"shape \(n_runs, n_channels, n_samples\)"):
        _detector().fit(X[:, 0, :], machines=ids)
    with pytest.raises(ValueError, match="machines must have shape"):
        _detector().fit(X, machines=ids[:3])


def test_history_scores_leave_each_run_out(fleet):
    X, ids = fleet["train"]
    det = _detector(false_alarm=0.05).fit(X, machines=ids)
    h = det.histories_[0]
    null = history_scores(h, n_teeth=ZP)
    assert null.scores.shape == (24, 2)
    assert list(null.run) == list(range(24))
    assert_allclose(null.rpm, h.rpm)
    # two runs at one speed score each other; a run alone at its speed has
    # no reference and no score
    two = MachineHistory(h.differences[:3], np.array([600.0, 600.0, 900.0]))
    s = history_scores(two, n_teeth=ZP)
    assert list(s.run) == [0, 1]
    assert det.calibrations_[0].null is not None


def test_clone_round_trips_parameters():
    det = _detector(false_alarm=0.01, n_references=2)
    assert clone(det).get_params() == det.get_params()
