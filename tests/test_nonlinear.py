"""Poincaré classification, the 0-1 test, and small sweeps."""

import numpy as np
import pytest

from synth.nonlinear import classify, count_distinct, run_point, sweep, zero_one_test
from synth.params import GearPair

PAIR = GearPair.paper()


def test_zero_one_test_regular_vs_chaotic():
    n = np.arange(1000)
    assert zero_one_test(np.cos(0.3 * n) + 0.5 * np.cos(0.3 * np.sqrt(2) * n)) < 0.2
    x = np.empty(1000)
    x[0] = 0.3
    for i in range(999):  # logistic map at r = 4: chaotic
        x[i + 1] = 4 * x[i] * (1 - x[i])
    assert zero_one_test(x) > 0.8


def test_classify_period_n():
    x = np.tile([1.0, 2.0, 3.0], 40) + 1e-6 * np.random.default_rng(0).normal(size=120)
    regime, n, k = classify(x, scale=1.0)
    assert regime == "period-3" and n == 3 and np.isnan(k)
    assert count_distinct([0, 0.001, 1, 1.002, 5], tol=0.01) == 3
    with pytest.raises(ValueError, match="more than"):
        classify(np.ones(10), scale=1.0)


def test_linear_point_is_period_one():
    # no roughness, small TE: the response is locked to the mesh (stiffness) forcing
    from synth.dynamics import _mesh_stiffness_cached, rpm_from_omega

    p = run_point(
        PAIR,
        None,
        omega=0.5,
        backlash=20.0,
        n_transient=300,
        n_record=64,
        roughness=(0.0, 0.0),
        te_amplitude=0.0,
    )
    assert p.regime == "period-1"
    k = _mesh_stiffness_cached(PAIR, None, 100).mean
    assert p.speed_rpm == pytest.approx(rpm_from_omega(PAIR, 0.5, k))
    # the full excitation (W-M ripple, 10 um TE) at Omega = 1.2: not period-1
    q = run_point(PAIR, None, omega=1.2, backlash=20.0, n_transient=150, n_record=128)
    assert q.regime != "period-1"


def test_sweep_parallel_equals_serial_and_continuation_runs_both_ways():
    vals = [0.6, 1.2]
    par = sweep(
        PAIR,
        None,
        param="omega",
        values=vals,
        workers=2,
        progress=False,
        n_transient=50,
        n_record=64,
    )
    ser = sweep(
        PAIR,
        None,
        param="omega",
        values=vals,
        workers=1,
        progress=False,
        n_transient=50,
        n_record=64,
    )
    for a, b in zip(par.points, ser.points, strict=True):
        np.testing.assert_allclose(a.poincare, b.poincare, rtol=0, atol=0)
    cont = sweep(
        PAIR,
        None,
        param="backlash",
        values=[20.0, 40.0],
        continuation=True,
        progress=False,
        n_transient=50,
        n_record=64,
    )
    assert [p.direction for p in cont.points] == ["up", "up", "down", "down"]
    df = cont.to_frame()
    assert list(df["value"]) == [20.0, 40.0, 40.0, 20.0]
    assert set(df.columns) >= {"regime", "n_distinct", "k01", "omega", "backlash"}
