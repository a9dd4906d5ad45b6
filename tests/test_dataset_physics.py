"""The dataset generator with the real physics (synth.dynamics.simulate + sensor)."""

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from synth.dataset import (
    Choice,
    Fixed,
    PhysicsSimulator,
    Plan,
    RunFailed,
    RunSpec,
    Uniform,
    draw_runs,
    generate_dataset,
    open_dataset,
    physics_response,
    resimulate,
    simulate_physics,
)
from synth.sensor import sample


def physics_plan(**kw):
    base = dict(
        n_runs=4,
        block_size=2,
        duration=0.25,
        fs=10_000.0,
        healthy_fraction=0.5,
        design="lhs",
        parameters={
            "speed_rpm": Uniform(low=600.0, high=2400.0),
            "load_torque": Uniform(low=100.0, high=300.0),
            "speed_profile": Choice(values=("constant", "ramp_up", "fluctuation")),
            "speed_variation": Fixed(value=0.05),
            "spall_width": Uniform(low=2e-3, high=4e-3),
            "spall_depth_ratio": Uniform(low=0.5, high=1.0),
            "eccentricity_pinion": Uniform(low=5e-6, high=15e-6),
            "pitch_error": Fixed(value=4e-6),
            "snr_db": Uniform(low=5.0, high=20.0),
            "resonance_frequency": Uniform(low=2500.0, high=4000.0),
        },
    )
    base.update(kw)
    return Plan(**base)


@pytest.fixture(scope="module")
def physics_ds(tmp_path_factory):
    out = tmp_path_factory.mktemp("phys") / "ds"
    report = generate_dataset(out, physics_plan(), seed=11, workers=2)
    assert report.status == "complete" and report.n_failed == 0
    return open_dataset(out)


def test_labels_are_true_resimulating_a_row_gives_the_stored_signal(physics_ds):
    lab = physics_ds.labels
    assert set(lab["spalled"]) == {True, False}
    for run_id in lab.index:
        again = resimulate(lab.loc[run_id])  # the default simulator: the physics
        assert_array_equal(again, physics_ds.signal(run_id))


def test_stored_physics_signals_show_mesh_line_and_tach(physics_ds):
    fs = physics_ds.fs
    for run_id, row in physics_ds.labels.iterrows():
        x = physics_ds.signal(run_id)
        assert np.isfinite(x).all()
        if row["speed_profile"] == "constant":
            ay = x[1] - x[1].mean()  # the paper's horizontal channel, y_p
            spec = np.abs(np.fft.rfft(ay * np.hanning(ay.size)))
            f = np.fft.rfftfreq(ay.size, 1 / fs)
            k = np.argmin(abs(f - row["mesh_frequency_hz"]))
            assert spec[k - 2 : k + 3].max() > 10 * np.median(spec)


def test_tach_edges_sit_where_the_simulated_pinion_angle_is_zero(physics_ds):
    # the stored tach against the pinion angle of the simulation itself
    for run_id, row in physics_ds.labels.iterrows():
        spec = RunSpec.from_row(row)
        response, sensor = physics_response(spec)
        skip = round(sensor.settle_samples * response.fs / spec.fs)
        theta = sample(
            response.theta_p[np.newaxis],
            response.fs,
            spec.fs,
            spec.n_samples,
            start=skip,
        )[0]
        turns = theta / (2 * np.pi)
        k = np.flatnonzero(np.floor(turns[1:]) > np.floor(turns[:-1]))
        whole = np.floor(turns[k + 1])
        expected = k + (whole - turns[k]) / (turns[k + 1] - turns[k])
        tach = physics_ds.signal(run_id)[4]
        j = np.flatnonzero((tach[:-1] < 2.5) & (tach[1:] >= 2.5))
        edges = j + (2.5 - tach[j]) / (tach[j + 1] - tach[j])
        assert edges.size == expected.size >= 2
        assert_allclose(edges, expected, atol=0.01)  # output samples


def test_a_spall_the_physics_refuses_is_a_failed_run_not_a_crash():
    spec = draw_runs(
        physics_plan(n_runs=1, duration=0.05, healthy_fraction=0.0), seed=0
    )[0]
    bad = dataclasses.replace(spec, spall_length=19.9e-3)  # opens the whole face
    with pytest.raises(RunFailed, match=r"physics refused the run: .*face width"):
        simulate_physics(bad, rng=np.random.default_rng(0))


def test_a_diverging_integration_is_recorded_as_a_failed_run(tmp_path):
    # support 1000 x softer than the default: |x| exceeds the divergence limit
    plan = physics_plan(
        n_runs=2,
        duration=0.05,
        healthy_fraction=0.0,
        parameters={"support_stiffness_factor": Choice(values=(1.0, 1e-3))},
    )
    runs = draw_runs(plan, seed=0)
    bad = [r.run_id for r in runs if r.support_stiffness_factor < 0.01]
    assert len(bad) == 1  # a Latin hypercube takes each choice once
    report = generate_dataset(tmp_path / "div", plan, seed=0, workers=1)
    assert report.status == "complete" and report.n_ok == 1
    assert [r for r, _ in report.failures] == bad
    assert "integration diverged" in report.failures[0][1]
    ds = open_dataset(tmp_path / "div")
    assert np.isnan(ds.load(bad)).all()
    assert np.isfinite(ds.load([1 - bad[0]])).all()


def test_physics_simulator_declares_its_channels():
    names = [c.name for c in PhysicsSimulator().channels("g")]
    units = [c.unit for c in PhysicsSimulator().channels("g")]
    assert names[1] == "acc_pinion_y" and units == ["g"] * 4 + ["V"]
    spec = draw_runs(
        physics_plan(n_runs=1, duration=0.05, healthy_fraction=0.0, sensor_unit="g"),
        seed=0,
    )[0]
    out = PhysicsSimulator()(spec, rng=np.random.default_rng(spec.seed))
    assert out.units == tuple(units) and out.signals.dtype == np.float32
    assert out.signals.shape == (5, 500)
    assert math.isfinite(float(out.signals.std()))


def test_the_few_channel_path_stores_the_response_path_bit_for_bit():
    # simulate_physics records only what the sensor reads; the signals are those
    # of physics_response (the whole Response) through scipy's filters
    from scipy import signal

    from synth.sensor import (
        STANDARD_GRAVITY,
        add_noise,
        anti_alias,
        tach_signal,
        transfer_path_sos,
    )

    plan = physics_plan(n_runs=6, duration=0.1, healthy_fraction=0.0)
    for spec in draw_runs(plan, seed=5):
        got = simulate_physics(spec, rng=np.random.default_rng(spec.seed)).signals
        r, sensor = physics_response(spec)
        acc = np.stack([getattr(r, c.source) for c in sensor.channels[:-1]])
        skip = round(sensor.settle_samples * r.fs / sensor.fs)
        path = transfer_path_sos(
            sensor.resonance_frequency, sensor.resonance_damping, r.fs
        )
        filt = anti_alias(signal.sosfilt(path, acc, axis=-1), r.fs, sensor.fs)
        out = sample(filt, r.fs, sensor.fs, spec.n_samples, start=skip)
        if sensor.unit == "g":
            out = out / STANDARD_GRAVITY
        out = add_noise(out, sensor.snr_db, np.random.default_rng(spec.seed))
        theta = sample(
            r.theta_p[np.newaxis], r.fs, sensor.fs, spec.n_samples, start=skip
        )
        ref = np.vstack([out, tach_signal(theta[0])]).astype(np.float32)
        assert_array_equal(got, ref, err_msg=spec.speed_profile)


def test_a_format2_machine_with_the_slice_model_and_its_twins():
    # a monitored machine (2 healthy, 2 spalled records) at a flank-relative
    # position, the slice contact model, the largest benchmark size
    from synth.dataset import Machines, SpallSize, twin_spec

    plan = Plan(
        n_runs=0,
        duration=0.2,
        fs=10_000.0,
        block_size=2,
        speed_cells=(600.0, 1500.0),
        load_cells=(220.0,),
        machines=Machines(
            count=1,
            healthy_records=2,
            spalled_records=2,
            start=SpallSize(width=4e-3, length=16e-3, depth=2e-3),
            end=SpallSize(width=10e-3, length=19.5e-3, depth=4e-3),
        ),
        parameters={
            "spall_x_position": Fixed(value=0.5),
            "spall_contact": Fixed(value="slices"),
            "snr_db": Fixed(value=20.0),
            "eccentricity_pinion": Fixed(value=8e-6),
        },
    )
    runs = draw_runs(plan, seed=4)
    assert {r.machine_id for r in runs} == {0} and [r.spalled for r in runs] == [
        False, False, True, True,
    ]  # fmt: skip
    spec = runs[-1]
    assert spec.spall_width == 10e-3 and spec.spall_contact == "slices"
    stored = simulate_physics(spec, rng=np.random.default_rng(spec.seed)).signals
    assert_array_equal(resimulate(spec), stored)
    clean = resimulate(spec, noise=False)
    healthy = resimulate(spec, spall=False, noise=False)
    twin = twin_spec(spec, spall=False, noise=False)
    assert_array_equal(
        healthy, simulate_physics(twin, rng=np.random.default_rng(twin.seed)).signals
    )
    # the slice model's largest spall is a large share of the signal
    d = clean[:4].astype(np.float64) - healthy[:4]
    share = np.sum(d**2) / np.sum(
        (clean[:4] - clean[:4].mean(axis=1, keepdims=True)) ** 2
    )
    paper = dataclasses.replace(spec, spall_contact="paper", snr_db=math.inf)
    p = simulate_physics(paper, rng=np.random.default_rng(0)).signals[:4]
    share_paper = np.sum((p.astype(np.float64) - healthy[:4]) ** 2) / np.sum(
        (p - p.mean(axis=1, keepdims=True)) ** 2
    )
    # measured: -4.9 dB of the signal (slices) against -10.9 dB (paper model)
    assert share > 3 * share_paper
    assert 10 * math.log10(share) > -8
