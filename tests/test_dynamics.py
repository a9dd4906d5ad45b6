"""The 6-DOF model: the paper's rig spectra, linear limits, conservation, bad input.

Literature: Cheng et al. 2022 (Machines 10:154) Section 5 / Table 3 (600 rpm rig:
f_p = 10 Hz, f_m = 270 Hz, fault frequency 10 Hz). Analytic: static deflection,
eigenvalues of the linearised Eq. 33, torque balance, friction dissipation.
"""

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synth.dynamics import (
    Backlash,
    Friction,
    Integration,
    Load,
    ManufacturingErrors,
    MeshModel,
    SpeedControl,
    SpeedProfile,
    Support,
    TransmissionError,
    build_model,
    linearised_matrices,
    natural_frequencies,
    omega_from_rpm,
    rpm_from_omega,
    run_model,
    simulate,
)
from synth.params import GearPair, Spall
from synth.stiffness import rectangular_stiffness

PAIR = GearPair.paper()
LINEAR = dict(
    backlash=Backlash(enabled=False),
    friction=Friction(enabled=False),
    transmission_error=TransmissionError(amplitude=0.0),
    mesh=MeshModel(constant_stiffness=True),
)


def spectrum(x, fs):
    x = x - x.mean()
    w = np.hanning(x.size)
    return np.fft.rfftfreq(x.size, 1 / fs), 2 * np.abs(np.fft.rfft(x * w)) / w.sum()


def line(freq, amp, f0):
    i = int(np.argmin(np.abs(freq - f0)))
    return amp[i - 1 : i + 2].max()


def sideband_db(freq, amp, f_mesh, f_shaft, n):
    """Mean of the ±f_shaft sidebands around harmonic n, dB re the harmonic."""
    sb = 0.5 * (
        line(freq, amp, n * f_mesh - f_shaft) + line(freq, amp, n * f_mesh + f_shaft)
    )
    return 20 * np.log10(sb / line(freq, amp, n * f_mesh))


@pytest.fixture(scope="module")
def rig():
    """The paper's rig: 600 rpm, 10 kHz, 2 s; healthy, spalled, and with errors."""
    errors = ManufacturingErrors.random(
        np.random.default_rng(7), PAIR, eccentricity=10e-6, pitch_error_rms=5e-6
    )
    kw = dict(speed_rpm=600, duration=2.0, fs=10_000)
    return {
        "healthy": simulate(PAIR, **kw),
        "spall": simulate(PAIR, Spall.paper(), **kw),
        "healthy_err": simulate(PAIR, errors=errors, **kw),
        "spall_err": simulate(PAIR, Spall.paper(), errors=errors, **kw),
    }


def test_rig_spectrum_peaks_at_mesh_harmonics(rig):
    # Section 5: "Peaks appear in the frequency spectrum at n * f_m"
    r = rig["healthy"]
    assert_allclose(PAIR.mesh_frequency(600), 270.0)
    for channel in ("y_p", "ay_p", "x_p"):
        freq, amp = spectrum(getattr(r, channel), r.fs)
        keep = freq > 20
        top = freq[keep][np.argsort(amp[keep])[::-1][:5]]
        orders = top / 270.0
        assert_allclose(orders, np.round(orders), atol=0.01), (channel, top)
        assert line(freq, amp, 270.0) > 100 * np.median(amp)  # > 40 dB above the floor


@pytest.mark.parametrize("channel", ["y_p", "ay_p"])
def test_spall_gives_10hz_sidebands_healthy_does_not(rig, channel):
    # y_p: the paper's horizontal displacement of Fig. 17; ay_p its acceleration
    f, fm = 10.0, 270.0
    fr, ah = spectrum(getattr(rig["healthy"], channel), 10_000)
    _, asp = spectrum(getattr(rig["spall"], channel), 10_000)
    for n in (1, 2, 3):
        healthy = sideband_db(fr, ah, fm, f, n)
        spalled = sideband_db(fr, asp, fm, f, n)
        band = (np.abs(fr - n * fm) < 60) & (np.abs(fr - n * fm) > 2)
        floor = 20 * np.log10(np.percentile(ah[band], 90) / line(fr, ah, n * fm))
        assert healthy < floor + 6, (n, healthy, floor)  # nothing above the floor
        assert spalled > -45, (n, spalled)
        assert spalled > floor + 15


def shaft_order_residual(x, fs, f_shaft=10.0, z=27):
    """Keep only the pinion-synchronous, non-mesh orders (a TSA residual in frequency)."""
    spec = np.fft.rfft(x - x.mean())
    orders = np.fft.rfftfreq(x.size, 1 / fs) / f_shaft
    keep = (np.abs(orders - np.round(orders)) < 1e-6) & (np.round(orders) % z != 0)
    spec[~keep] = 0
    return np.fft.irfft(spec, x.size)


def crest(x):
    return np.abs(x).max() / x.std()


def test_spall_impulse_once_per_revolution(rig):
    # Table 3: fault frequency 10 Hz; Fig. 17b: "a clear periodic impact" every z_p T_m
    from scipy.signal import find_peaks

    diff = rig["spall"].y_p - rig["healthy"].y_p  # what the spall adds
    pk, _ = find_peaks(np.abs(diff), height=0.5 * np.abs(diff).max(), distance=500)
    assert_allclose(np.diff(pk) / 10_000, 0.1, atol=2e-4)  # P2 - P1 = P3 - P2 = 0.1 s
    assert pk.size >= 19
    res = shaft_order_residual(rig["spall"].y_p, 10_000)
    healthy = shaft_order_residual(rig["healthy"].y_p, 10_000)
    assert crest(res) > 2 * crest(healthy)
    # one impulse per revolution, where the spalled tooth 0 meets x_start (the
    # stiffness table's first spalled sample), within a mesh period
    from synth.stiffness import mesh_stiffness

    k_h = mesh_stiffness(PAIR, None, samples_per_mesh=100).stiffness
    k_s = mesh_stiffness(PAIR, Spall.paper(), samples_per_mesh=100).stiffness
    first = np.flatnonzero(k_s < k_h * (1 - 1e-6))[0] / k_h.size  # revolution fraction
    rev = np.abs(res[:20_000]).reshape(20, 1000)
    at = np.argmax(rev, axis=1) / 1000
    assert np.ptp(at) < 0.005
    assert abs(at[0] - first) < 1 / 27


def test_manufacturing_errors_show_sidebands_and_spall_still_stands_out(rig):
    fr, ah = spectrum(rig["healthy_err"].y_p, 10_000)
    _, asp = spectrum(rig["spall_err"].y_p, 10_000)
    _, a0 = spectrum(rig["healthy"].y_p, 10_000)
    healthy_err = np.array([sideband_db(fr, ah, 270, 10, n) for n in (1, 2, 3)])
    spall_err = np.array([sideband_db(fr, asp, 270, 10, n) for n in (1, 2, 3)])
    perfect = np.array([sideband_db(fr, a0, 270, 10, n) for n in (1, 2, 3)])
    assert np.all(healthy_err > perfect + 30)  # errors give shaft-rate sidebands
    assert np.all(healthy_err > -60)
    # the spall still adds sideband energy on top of the errors' (first harmonic)
    gain = spall_err - healthy_err
    print(
        "spalled+errors minus healthy+errors, +-10 Hz sidebands at 1-3 x 270 Hz: "
        + ", ".join(f"{g:+.1f} dB" for g in gain)
    )
    assert gain[0] > 3
    # and its impulse still stands out of the synchronous residual
    c_err = crest(shaft_order_residual(rig["healthy_err"].y_p, 10_000))
    c_spall = crest(shaft_order_residual(rig["spall_err"].y_p, 10_000))
    assert c_spall > 1.4 * c_err


def test_mean_speed_held_within_0p1_percent():
    r = simulate(PAIR, Spall.paper(), speed_rpm=600, duration=2.0, fs=5_000)
    last = r.time >= r.time[-1] - 1.0
    t, th = r.time[last], r.theta_p[last]
    mean_speed = (th[-1] - th[0]) / (t[-1] - t[0])
    assert abs(mean_speed / (600 * 2 * np.pi / 60) - 1) < 1e-3
    # without the speed control, friction losses unbalance the fixed torques
    free = simulate(
        PAIR, speed_rpm=600, duration=2.0, fs=5_000, drive=SpeedControl(bandwidth_hz=0)
    )
    tf, thf = free.time[last], free.theta_p[last]
    drift = (thf[-1] - thf[0]) / (tf[-1] - tf[0]) / (600 * 2 * np.pi / 60) - 1
    assert abs(drift) > abs(mean_speed / (600 * 2 * np.pi / 60) - 1)


@pytest.mark.parametrize("kind", ["ramp", "fluctuation"])
def test_speed_profiles_follow_the_prescribed_speed(kind):
    prof = (
        SpeedProfile(kind="ramp", end_rpm=900)
        if kind == "ramp"
        else SpeedProfile(kind="fluctuation", fluctuation=0.05, fluctuation_hz=2.0)
    )
    r = simulate(PAIR, speed_rpm=600, duration=1.0, fs=5_000, profile=prof)
    w = 600 * 2 * np.pi / 60
    expect = (
        w + (900 - 600) * 2 * np.pi / 60 * r.time
        if kind == "ramp"
        else w * (1 + 0.05 * np.sin(2 * np.pi * 2.0 * r.time))
    )
    # the rotation follows the prescribed angle: the vibration u_p stays small
    t = r.time
    if kind == "ramp":
        big = w * t + 0.5 * (900 - 600) * 2 * np.pi / 60 * t**2
    else:
        wf = 2 * np.pi * 2.0
        big = w * t + w * 0.05 * (1 - np.cos(wf * t)) / wf
    assert np.max(np.abs(r.theta_p - big)) < 0.1  # rad, vs 63-79 rad turned
    smooth = np.convolve(r.omega_p, np.ones(185) / 185, mode="same")  # 10 mesh periods
    assert_allclose(smooth[200:-200], expect[200:-200], rtol=1e-2)
    # the mesh stays locked to the pinion angle: stiffness is a function of θ_p only
    # (at the integrator's rate: the anti-aliasing FIR band-limits the resampled
    # stiffness's jumps, the table lookup is not)
    raw = simulate(
        PAIR, speed_rpm=600, duration=0.3, fs=5_000, profile=prof, resample=False
    )
    k_expect = np.interp(np.mod(raw.theta_p, 2 * np.pi), *_table_xy(raw))
    assert np.corrcoef(k_expect, raw.stiffness)[0, 1] > 0.99


def _table_xy(r):
    from synth.stiffness import mesh_stiffness

    k = mesh_stiffness(PAIR, None, samples_per_mesh=100)
    return np.r_[k.angle, 2 * np.pi], np.r_[k.stiffness, k.stiffness[0]]


def test_static_deflection_and_torque_balance_linear_limit():
    load = Load(torque=300.0)
    r = simulate(PAIR, speed_rpm=600, duration=0.5, fs=5_000, load=load, **LINEAR)
    k = r.stiffness[0]
    f = 300.0 / PAIR.pinion.base_radius
    assert_allclose(r.mesh_force.mean() * PAIR.pinion.base_radius, 300.0, rtol=1e-6)
    assert_allclose(r.delta.mean(), f / k, rtol=1e-6)  # δ = load / stiffness
    phi = PAIR.working_pressure_angle
    assert_allclose(r.x_p.mean(), -f * math.cos(phi) / 1e8, rtol=1e-6)
    assert_allclose(r.y_g.mean(), f * math.sin(phi) / 1e8, rtol=1e-6)
    assert np.std(r.mesh_force) < 1e-6 * f  # time-invariant: stays at equilibrium


def test_mean_mesh_force_times_base_radius_is_input_torque():
    # with the time-varying stiffness and backlash (no friction) the mean still balances
    r = simulate(
        PAIR,
        Spall.paper(),
        speed_rpm=600,
        duration=1.0,
        fs=10_000,
        friction=Friction(enabled=False),
    )
    assert_allclose(
        r.mesh_force.mean() * PAIR.pinion.base_radius, r.input_torque, rtol=2e-3
    )
    assert_allclose(r.drive_torque.mean(), r.input_torque, rtol=2e-3)


def test_friction_dissipates_and_loss_is_small():
    m = build_model(PAIR, speed_rpm=600, duration=0.1, fs=10_000)
    from synth import _kernels as K

    fmp, fmg = m.ptab[:-1, K.T_FMP], m.ptab[:-1, K.T_FMG]
    loss_per_load = fmp - fmg * PAIR.pinion.base_radius / PAIR.gear.base_radius
    assert np.all(loss_per_load >= -1e-15)  # pointwise: friction never supplies power
    r = simulate(PAIR, speed_rpm=600, duration=1.0, fs=10_000)
    p_in = np.mean(r.drive_torque * r.omega_p)
    p_out = (
        r.input_torque
        * PAIR.gear.base_radius
        / PAIR.pinion.base_radius
        * np.mean(r.omega_g)
    )
    efficiency = p_out / p_in
    assert 0.97 < efficiency < 0.9999  # EHL spur-gear mesh losses are ~0.5-2 %


def test_linearised_matrices_one_rigid_mode():
    m, _, k = linearised_matrices(PAIR, mesh_stiffness=3e8)
    w = natural_frequencies(m, k)
    assert w[0] < 1e-3 * w[1]
    assert np.all(w[1:] > 100)
    assert_allclose(k, k.T)


def test_impulse_response_peaks_match_eigenvalues():
    pair = dataclasses.replace(PAIR, mesh_damping_ratio=0.002)
    support = Support(damping_ratio=0.0005)
    model = build_model(
        pair,
        speed_rpm=600,
        duration=4.0,
        fs=20_000,
        load=Load(torque=0.0),
        support=support,
        drive=SpeedControl(bandwidth_hz=0),
        integration=Integration(settle_time=0.0),
        **LINEAR,
    )
    rng = np.random.default_rng(1)
    y0 = np.zeros(12)
    y0[:6] = rng.normal(size=6) * np.array([1e-5, 1e-5, 1e-6, 1e-6, 1e-6, 1e-6])
    y0[6:] = rng.normal(size=6) * 1e-3  # an impulse: velocities and displacements
    out = run_model(dataclasses.replace(model, y0=y0))[:: model.decimation]
    fs = 20_000
    m, _, k = linearised_matrices(
        pair, mesh_stiffness=float(model.ptab[0, 0]), support=support
    )
    w = natural_frequencies(m, k)
    assert w[0] < 1e-6 * w[-1]  # one rigid-body mode at zero
    f_modes = w[1:] / (2 * np.pi)
    # the rigid-body mode: constant momentum, the vibration angle grows linearly
    j = pair.inertias
    momentum = (
        j[0] * out[:, 6] * pair.gear.base_radius
        + j[1] * out[:, 7] * pair.pinion.base_radius
    )
    assert_allclose(momentum, momentum[0], rtol=1e-6, atol=1e-12)
    found = []
    for c in (2, 3, 4, 5, 20):  # x_p, x_g, y_p, y_g, δ
        freq, amp = spectrum(out[:, c], fs)
        keep = freq > 100
        fk, ak = freq[keep], amp[keep]
        from scipy.signal import find_peaks

        idx, _ = find_peaks(ak, height=ak.max() * 1e-4, prominence=ak.max() * 1e-4)
        found.extend(fk[idx])
    found = np.array(found)
    for f in f_modes:
        assert np.min(np.abs(found - f)) / f < 2e-3, (f, np.sort(found))


def test_omega_conversions_round_trip():
    k = 3.0e8
    om = omega_from_rpm(PAIR, 600, k)
    assert_allclose(om, 27 * 20 * np.pi / np.sqrt(k / PAIR.equivalent_mass))
    assert_allclose(rpm_from_omega(PAIR, om, k), 600)
    r = simulate(PAIR, speed_rpm=600, duration=0.05, fs=10_000)
    assert_allclose(r.omega_n, np.sqrt(r.k_mean / PAIR.equivalent_mass))
    assert 0.07 < r.omega < 0.1  # docs/physics.md §7.5: the rig is at Ω ≈ 0.083


def test_rectangular_table_matches_contact_ratio():
    t = rectangular_stiffness(PAIR, pair_stiffness=1e8)
    assert_allclose(t.mean, 1e8 * PAIR.contact_ratio, rtol=2e-2)
    assert set(np.unique(t.pairs_in_contact)) == {2, 3}


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(speed_rpm=-600), "speed_rpm must be > 0"),
        (dict(speed_rpm=float("nan")), "speed_rpm must be a finite"),
        (dict(duration=0.0), "duration must be > 0"),
        (dict(fs=0.0), "fs must be > 0"),
        (dict(fs=1000.0, max_frequency=800.0), "below twice"),
        (dict(load=None), None),
    ],
)
def test_bad_input_is_one_line_value_error(kwargs, match):
    base = dict(speed_rpm=600, duration=0.05, fs=10_000)
    if "load" in kwargs:
        with pytest.raises(ValueError, match="power must be a finite"):
            Load(power=float("nan"))
        return
    base.update(kwargs)
    with pytest.raises(ValueError, match=match) as exc:
        simulate(PAIR, **base)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize(
    "make",
    [
        lambda: Backlash(half_gap=float("nan")),
        lambda: Backlash(fractal_dimension=(2.5, 1.1)),
        lambda: Support(stiffness=-1.0),
        lambda: Friction(viscosity=float("inf")),
        lambda: TransmissionError(amplitude=float("nan")),
        lambda: SpeedProfile(kind="ramp"),
        lambda: Integration(step=0.0),
        lambda: ManufacturingErrors(eccentricity_pinion=float("nan")),
    ],
)
def test_bad_parameters_rejected(make):
    with pytest.raises(ValueError):
        make()


def test_unstable_step_rejected_before_integrating():
    with pytest.raises(ValueError, match="unstable"):
        simulate(
            PAIR,
            speed_rpm=600,
            duration=0.05,
            fs=10_000,
            integration=Integration(step=1e-4, omega_step=2.5),
        )


def test_divergence_raises_integration_error():
    from synth.dynamics import IntegrationError

    # the static deflection (~10 µm) exceeds the divergence bound: flagged, no output
    with pytest.raises(IntegrationError, match="diverged at t ="):
        simulate(
            PAIR,
            speed_rpm=600,
            duration=0.05,
            fs=10_000,
            integration=Integration(max_displacement=1e-9),
        )


# ---- review findings 1-3 (anti-aliasing, contact-driven roughness, drive balance)


def test_antialias_filter_rejects_everything_that_would_fold():
    import scipy.signal

    from synth import _kernels as K
    from synth.dynamics import DECIMATION_PASSBAND, decimation_taps

    for q in (2, 9):
        taps = decimation_taps(q).copy()
        n = 40_000
        j = np.arange(n)
        out_rate = 1.0 / q  # output fs in units of the integrator rate
        for f_out, lo, hi in (
            (0.5005, 0.0, 1e-4),  # just above fs/2: >= 80 dB down
            (0.52, 0.0, 1e-4),
            (1.3, 0.0, 1e-4),
        ):
            x = np.cos(2 * np.pi * f_out * out_rate * j)[:, None].repeat(2, 1)
            x = np.ascontiguousarray(x)
            y = K.fir_decimate(x, taps, q, 40, (n - 80 * q) // q - 2)[:, 0]
            amp = np.sqrt(2) * np.std(y)
            assert lo <= amp <= hi, (q, f_out, amp)
        # flat (< 1e-3 dB) up to 0.4 fs
        w = np.linspace(0, DECIMATION_PASSBAND, 400) * 2 * np.pi / q
        gain = np.abs(scipy.signal.freqz(taps, worN=w)[1])
        assert np.all(np.abs(20 * np.log10(gain)) < 1e-3)


def test_healthy_spectrum_has_lines_only_at_integer_mesh_orders():
    # 600 rpm, fs 10 kHz: aliases (harmonic n folds to H_(37-n) + 10 Hz) and the
    # W-M ripple at lambda^k f_mesh used to put lines between the mesh harmonics
    r = simulate(PAIR, speed_rpm=600, duration=1.0, fs=10_000)
    x = r.ay_p - r.ay_p.mean()
    w = np.hanning(x.size)
    amp = 2 * np.abs(np.fft.rfft(x * w)) / w.sum()
    f = np.fft.rfftfreq(x.size, 1 / r.fs)
    db = 20 * np.log10(amp / amp.max() + 1e-300)
    f_mesh = 270.0
    dist = np.abs(f - f_mesh * np.round(f / f_mesh))
    band = (f > 20) & (f < 0.4 * r.fs)
    floor = np.median(db[band & (dist > 5)])
    # nothing between the harmonics within 50 dB of the largest line
    assert db[band & (dist > 3)].max() < -50, f[band & (dist > 3)][
        np.argmax(db[band & (dist > 3)])
    ]
    # no fake pinion-rate (10 Hz) sidebands: at the floor
    for n in range(1, 19):
        for s in (-10.0, 10.0):
            assert db[np.argmin(np.abs(f - (n * f_mesh + s)))] < floor + 15, (n, s)


def test_mesh_angle_drive_keeps_the_previous_non_integer_ripple_lines():
    m = build_model(
        PAIR,
        speed_rpm=600,
        duration=0.5,
        fs=10_000,
        backlash=Backlash(drive="mesh_angle"),
        integration=Integration(settle_time=0.0),
    )
    c = build_model(
        PAIR,
        speed_rpm=600,
        duration=0.5,
        fs=10_000,
        integration=Integration(settle_time=0.0),
    )
    # the half-step backlash tables: 1.5 f_mesh = 405 Hz present only with
    # "mesh_angle"; the contact drive is periodic with the mesh (healthy pair)
    for model, present in ((m, True), (c, False)):
        b = model.btab - model.btab.mean()
        spec = np.abs(np.fft.rfft(b * np.hanning(b.size)))
        f = np.fft.rfftfreq(b.size, 0.5 * model.step)
        line = spec[np.argmin(np.abs(f - 405.0))] / spec.max()
        assert (line > 0.1) == present, line
    # the table = the flank profiles summed directly (interpolation error only),
    # and the contact-driven backlash repeats every mesh period
    from synth.excitation import contact_backlash

    th = c.prescribed(c.t0 + 0.5 * c.step * np.arange(c.btab.size))[0]
    share = c.info["contact_share"]
    ref = contact_backlash(th, c.backlash, share, PAIR.z_pinion, n_terms=c.wm_terms)
    # (away from the mesh boundaries themselves, where the newest pair's phase
    # z_p θ mod 2π may round to either side)
    phase = np.mod(PAIR.z_pinion * th, 2 * np.pi)
    away = np.minimum(phase, 2 * np.pi - phase) > 1e-9
    assert away.mean() > 0.999
    assert_allclose(c.btab[away], ref[away], rtol=0, atol=1e-10)
    shifted = contact_backlash(
        th + 2 * np.pi / PAIR.z_pinion,
        c.backlash,
        share,
        PAIR.z_pinion,
        n_terms=c.wm_terms,
    )
    assert_allclose(shifted[away], ref[away], rtol=0, atol=1e-12)


def test_held_speed_starts_balanced_no_drive_transient():
    # 600 rpm defaults: u_p = θ_p − Θ_p(t) neither lags (was 11 mrad) nor drifts
    # over the record (was 4 mrad over 1 s: the drive mode, τ = 0.11 s)
    r = simulate(PAIR, speed_rpm=600, duration=1.0, fs=10_000)
    up = r.theta_p - 600 * 2 * np.pi / 60 * r.time
    first, last = up[:1000].mean(), up[-1000:].mean()
    assert abs(last - first) < 2e-4
    assert np.max(np.abs(up)) < 1e-3
    # the mean drive torque balances the mean mesh force and friction
    loss = r.drive_torque.mean() - r.input_torque
    assert 0 < loss < 0.02 * r.input_torque


def _mean_lag(r):
    """Mean of u_p = θ_p − Θ_p(t) over a constant-speed record [rad]."""
    return float(np.mean(r.theta_p - r.speed_rpm * 2 * np.pi / 60 * r.time))


def test_spalled_and_healthy_twins_keep_the_same_mean_pinion_lag(rig):
    # The balanced start measures the drive torque over whole pinion revolutions.
    # Over the former window (half the 0.1 s settle: half a revolution at 600
    # rpm) the once-per-revolution load of the spall biased the feed-forward, so
    # the spalled twin ran 1.1 mrad behind its healthy twin (2.1 mrad at 300
    # rpm), shifting every mesh cycle against the backlash table (finding F1 of
    # issue 15). What is left is the twins' own difference: 16-20 µrad at 600
    # rpm, 48 µrad at 300 rpm (three error draws).
    assert abs(_mean_lag(rig["spall_err"]) - _mean_lag(rig["healthy_err"])) < 40e-6
    assert abs(_mean_lag(rig["spall"]) - _mean_lag(rig["healthy"])) < 40e-6
    kw = dict(speed_rpm=300, duration=2.0, fs=10_000)
    slow = [simulate(PAIR, spall, **kw) for spall in (None, Spall.paper())]
    assert abs(_mean_lag(slow[1]) - _mean_lag(slow[0])) < 100e-6


def test_omega_sweep_resonance_is_the_2to1_superharmonic_of_the_loa_mode():
    # linear limit with the time-varying stiffness as the only excitation (no gap,
    # no friction, no TE, no roughness): the x_p amplitude over Ω ∈ [0.5, 1.3]
    # peaks where twice the mesh frequency meets the line-of-action mode of the
    # linearised matrices (at the healthy mean stiffness), Ω = ω_mode / (2 ω_n)
    from synth.stiffness import mean_mesh_stiffness

    k_mean = mean_mesh_stiffness(PAIR)
    m, _, k = linearised_matrices(PAIR, mesh_stiffness=k_mean)
    w = natural_frequencies(m, k)
    w_n = math.sqrt(k_mean / PAIR.equivalent_mass)
    # the highest mode is the mesh (line-of-action) mode, ≈ 4.16 kHz
    assert 4.0e3 < w[-1] / (2 * np.pi) < 4.3e3
    predicted = w[-1] / (2 * w_n)
    lin = {key: v for key, v in LINEAR.items() if key != "mesh"}

    def amplitude(om):
        rpm = rpm_from_omega(PAIR, om, k_mean)
        f_mesh = PAIR.mesh_frequency(rpm)
        model = build_model(
            PAIR, speed_rpm=rpm, duration=64 / f_mesh, fs=8 * f_mesh, **lin
        )
        out = run_model(model, record_from=round(-model.t0 / model.step))
        return float(np.std(out[:-1, 2]))  # x_p over 64 whole mesh periods

    coarse = np.round(np.arange(0.5, 1.3 + 1e-9, 0.05), 4)
    a = np.array([amplitude(om) for om in coarse])
    i = int(np.argmax(a))
    assert 0 < i < coarse.size - 1  # an interior peak, not the primary one at 1.27
    d_fine = 0.0025
    fine = np.arange(coarse[i] - 0.05, coarse[i] + 0.05 + 1e-9, d_fine)
    af = np.array([amplitude(om) for om in fine])
    j = int(np.argmax(af))
    assert 0 < j < fine.size - 1
    # vertex of the parabola through the top three points
    y0, y1, y2 = af[j - 1 : j + 2]
    peak = fine[j] + 0.5 * d_fine * (y0 - y2) / (y0 - 2 * y1 + y2)
    print(
        f"resonance at Omega = {peak:.4f} (grid {fine[j]:.4f}); eigenvalue "
        f"prediction {predicted:.4f} (mode {w[-1] / (2 * np.pi):.1f} Hz = "
        f"{w[-1] / w_n:.4f} w_n); paper 0.6218"
    )
    assert abs(peak - predicted) < d_fine, (peak, predicted)
    assert af[j] > 1.5 * a[-1]  # it is the sweep's resonance, above Ω = 1.3


def test_energy_conserved_without_damping_and_drift_shrinks_like_h5():
    # no damping, no friction, constant stiffness, no gap/TE, drive off, no load:
    # E = ½ q̇ᵀMq̇ + ½ qᵀKq of the vibration (the rigid rotation's momentum is
    # conserved separately) is an invariant; RK4 loses ~ (ω h)^6 / 144 of a mode's
    # amplitude per step, so the drift over a fixed time goes like h^5
    pair = dataclasses.replace(PAIR, mesh_damping_ratio=0.0)
    support = Support(damping_ratio=0.0)
    rng = np.random.default_rng(1)
    y0 = np.zeros(12)
    y0[:6] = rng.normal(size=6) * np.array([1e-5, 1e-5, 1e-6, 1e-6, 1e-6, 1e-6])
    y0[6:] = rng.normal(size=6) * 1e-3

    def drift(step):
        model = build_model(
            pair,
            speed_rpm=600,
            duration=0.2,
            fs=10_000,
            load=Load(torque=0.0),
            support=support,
            drive=SpeedControl(bandwidth_hz=0),
            integration=Integration(settle_time=0.0, step=step),
            **LINEAR,
        )
        out = run_model(dataclasses.replace(model, y0=y0))
        m, _, k = linearised_matrices(
            pair, mesh_stiffness=float(model.ptab[0, 0]), support=support
        )
        q, v = out[:, :6], out[:, 6:12]
        e = 0.5 * np.einsum("ni,ij,nj->n", v, m, v)
        e += 0.5 * np.einsum("ni,ij,nj->n", q, k, q)
        w_h = model.step * model.natural_frequencies[-1]
        return model.step, float(np.max(np.abs(e - e[0])) / e[0]), w_h

    h, d1, w_h = drift(None)  # the default step
    _, d2, _ = drift(h / 2)
    _, d4, _ = drift(h / 4)
    print(
        f"energy drift over 0.2 s: {d1:.3g} (default h = {h:.3g} s, w h = "
        f"{w_h:.3f}), {d2:.3g} (h/2), {d4:.3g} (h/4); ratios {d1 / d2:.1f}, "
        f"{d2 / d4:.1f} (2^5 = 32)"
    )
    # the drift is RK4's numerical damping of the 4.16 kHz mode, an equivalent
    # damping ratio (ω h)^5 / 144 = 2.6e-5 at the default step, 2300 x below the
    # physical mesh damping ratio 0.06
    assert w_h**5 / 144 < 1e-4
    assert d1 < 0.25 and d2 < 1e-2 and d4 < 3e-4
    assert 20 < d1 / d2 < 40 and 25 < d2 / d4 < 40


def test_spall_enters_where_tooth_0_reaches_the_spall():
    # the spalled stiffness is looked up by the total pinion angle: in the response,
    # k departs from the healthy table exactly where mesh_stiffness puts the spall's
    # first section (10.13 deg after tooth 0 enters mesh at pinion angle 0)
    from synth.stiffness import mesh_stiffness

    spm = Integration().samples_per_mesh
    healthy = mesh_stiffness(PAIR, None, samples_per_mesh=spm)
    spalled = mesh_stiffness(PAIR, Spall.paper(), samples_per_mesh=spm)
    onset = spalled.angle[
        np.flatnonzero(spalled.stiffness < healthy.stiffness * (1 - 1e-9))[0]
    ]
    assert_allclose(math.degrees(onset), 10.13, atol=0.2)
    r = simulate(
        PAIR, Spall.paper(), speed_rpm=600, duration=0.25, fs=10_000, resample=False
    )
    theta = np.mod(r.theta_p, 2 * math.pi)
    drop = r.stiffness < healthy.lookup(r.theta_p) * (1 - 1e-9)
    starts = np.flatnonzero(drop[1:] & ~drop[:-1]) + 1
    assert starts.size >= 2  # once per revolution (2.5 revolutions recorded)
    step_angle = 2 * math.pi * 10 * r.step  # pinion rotation in one integrator step
    for i in starts:
        # onset between table nodes: within one table step plus one integrator step
        assert abs(theta[i] - onset) <= healthy.angle_step + step_angle


def test_conditions_record_equals_the_keywords():
    from synth.dynamics import Conditions

    kw = dict(
        load=Load(torque=250.0),
        backlash=Backlash(half_gap=30e-6),
        transmission_error=TransmissionError(amplitude=5e-6),
    )
    a = simulate(PAIR, speed_rpm=900, duration=0.02, fs=10_000, **kw)
    b = simulate(
        PAIR, speed_rpm=900, duration=0.02, fs=10_000, conditions=Conditions(**kw)
    )
    c = simulate(
        PAIR,
        speed_rpm=900,
        duration=0.02,
        fs=10_000,
        conditions=Conditions(
            load=Load(torque=1.0), **{k: kw[k] for k in kw if k != "load"}
        ),
        load=kw["load"],  # a keyword replaces the record of conditions
    )
    for r in (b, c):
        assert np.array_equal(r.ay_p, a.ay_p) and np.array_equal(
            r.mesh_force, a.mesh_force
        )
    with pytest.raises(TypeError, match="unexpected keyword argument 'lod'"):
        simulate(PAIR, speed_rpm=900, duration=0.02, fs=10_000, lod=Load())


def test_load_on_the_gear_and_the_teeth_capacity():
    r_bp, r_bg = PAIR.pinion.base_radius, PAIR.gear.base_radius
    w = 600 * 2 * np.pi / 60
    assert_allclose(Load(gear_torque=300.0).input_torque(w, PAIR), 300.0 * r_bp / r_bg)
    assert Load(gear_torque=300.0).overload(PAIR, w) is None
    # 20 kW needs >= 99.7 rpm on the paper's teeth (30 kN of mean mesh force)
    assert Load().overload(PAIR, 105 * 2 * np.pi / 60) is None
    why = Load().overload(PAIR, 1 * 2 * np.pi / 60)
    assert why.startswith("an input torque of 1.91e+05 N m") and "3e+04 N" in why
    with pytest.raises(ValueError, match="needs the gear pair"):
        Load(gear_torque=300.0).input_torque(w)
    with pytest.raises(ValueError, match="torque or gear_torque, not both"):
        Load(torque=10.0, gear_torque=300.0)


@pytest.mark.parametrize(
    "profile",
    [
        SpeedProfile(),
        SpeedProfile(kind="ramp", end_rpm=1300.0),
        SpeedProfile(kind="fluctuation", fluctuation=0.05, fluctuation_hz=2.0),
    ],
    ids=lambda p: p.kind,
)
def test_simulate_channels_are_the_response_channels_bit_for_bit(profile):
    from synth.dynamics import simulate_channels

    kw = dict(speed_rpm=1200.0, duration=0.05, fs=10_000.0, profile=profile)
    r = simulate(PAIR, Spall.paper(), resample=False, **kw)
    names = ("ax_p", "theta_p", "mesh_force", "y_g")
    x, rate = simulate_channels(PAIR, Spall.paper(), channels=names, **kw)
    assert rate == r.fs
    for row, name in zip(x, names, strict=True):
        assert np.array_equal(row, getattr(r, name)), name
    with pytest.raises(ValueError, match="unknown channel"):
        simulate_channels(PAIR, channels=("u_p",), **kw)


def test_resampled_response_is_the_fir_of_the_full_record_bit_for_bit():
    # simulate's fused decimation = the record of every step through fir_decimate
    from synth import _kernels as K
    from synth.dynamics import DECIMATION_MARGIN, decimation_taps

    fs, duration = 10_000.0, 0.03
    r = simulate(PAIR, Spall.paper(), speed_rpm=600, duration=duration, fs=fs)
    m = build_model(
        PAIR, Spall.paper(), speed_rpm=600, duration=duration, fs=fs,
        margin=DECIMATION_MARGIN / fs,
    )  # fmt: skip
    q = m.decimation
    n_margin = DECIMATION_MARGIN * q
    full = run_model(m, record_from=round(-m.t0 / m.step) - n_margin)
    dec = K.fir_decimate(
        full, decimation_taps(q).copy(), q, DECIMATION_MARGIN, round(duration * fs)
    )
    assert np.array_equal(r.ay_p, dec[:, K.CHANNELS.index("ay_p")])
    assert np.array_equal(r.mesh_force, dec[:, K.CHANNELS.index("mesh_force")])
