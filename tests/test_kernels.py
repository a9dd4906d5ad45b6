"""The compiled RK4 kernel against its Python twin and against scipy's solve_ivp."""

import dataclasses
import math

import numpy as np
import pytest
from numba import njit
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from synth import _kernels as K
from synth.dynamics import (
    Backlash,
    Integration,
    ManufacturingErrors,
    SpeedProfile,
    build_model,
    run_model,
)
from synth.params import GearPair, Spall

PAIR = GearPair.paper()


def backlash_series(model):
    """b(t) = b0 - sum_k a_k sin(lambda^k z_p w0 t) (constant speed), amplitudes a_k."""
    from synth.excitation import roughness_normaliser

    bl, n = model.backlash, model.wm_terms
    if model.btab.shape[0] == 1:
        return float(model.btab[0]), np.zeros(0), np.zeros(0)
    amps = np.zeros(n)
    for ra, d in zip(bl.roughness, bl.fractal_dimension, strict=True):
        amps += (
            ra
            / roughness_normaliser(d, bl.scale, n)
            * bl.scale ** ((d - 2) * np.arange(n))
        )
    rate = bl.scale ** np.arange(n) * PAIR.z_pinion * model.par[K.P_W0]
    return bl.half_gap, amps, rate


def compiled_rhs(model):
    """solve_ivp right-hand side: the compiled rhs, the backlash series summed here."""
    assert model.par[K.P_PROF] == 0  # constant speed: Θ_p = ω0 t
    dy = np.empty(12)
    aux = np.empty(5)
    b0, amps, rate = backlash_series(model)
    contact = model.btab.shape[0] > 1 and model.backlash.drive == "contact"
    if contact:  # the flank profiles summed directly (smooth), shares interpolated
        share = model.info["contact_share"]
        share_w = np.hstack([share, share[:, :1]])
        lam = rate / (PAIR.z_pinion * model.par[K.P_W0])
        slots = 2 * np.pi * np.arange(share.shape[0])
        w0, z = float(model.par[K.P_W0]), float(PAIR.z_pinion)

    def f(t, y):
        if contact:
            b = _contact_backlash(w0 * t, z, b0, amps, lam, slots, share_w)
        else:
            b = b0 - float(np.dot(amps, np.sin(rate * t))) if amps.size else b0
        K.rhs(t, y, b, model.par, model.ptab, model.gtab, dy, aux)
        return dy.copy()

    return f


@njit
def _contact_backlash(th, z, b0, amps, lam, slots, share_w):
    """b(Θ_p): b0 - Σ_slots share(Θ_p) Σ_k a_k sin(λ_k (z Θ_p + slot)), summed directly.

    Compiled only because solve_ivp calls it ~10^5 times per reference; the
    same sums as the tables' source, not the tables.
    """
    n_sh = share_w.shape[1] - 1
    x = (th % (2 * np.pi)) * n_sh / (2 * np.pi)
    i = min(int(x), n_sh - 1)
    phi = (z * th) % (2 * np.pi)
    b = b0
    for s in range(slots.size):
        sh = share_w[s, i] + (x - i) * (share_w[s, i + 1] - share_w[s, i])
        prof = 0.0
        for k in range(lam.size):
            prof += np.sin((phi + slots[s]) * lam[k]) * amps[k]
        b -= sh * prof
    return b


def reference(model, t_eval):
    atol = np.r_[
        np.full(2, 1e-14), np.full(4, 1e-15), np.full(2, 1e-11), np.full(4, 1e-12)
    ]
    sol = solve_ivp(
        compiled_rhs(model),
        (t_eval[0], t_eval[-1]),
        model.y0,
        method="DOP853",
        rtol=1e-10,
        atol=atol,
        t_eval=t_eval,
    )
    assert sol.success, sol.message
    return sol.y.T


def relative_l2(out, ref):
    """Per displacement channel: |error| / |fluctuation of the reference| (strict)."""
    errs = []
    for c in range(6):
        r = ref[:, c]
        errs.append(np.linalg.norm(out[:, c] - r) / np.linalg.norm(r - r.mean()))
    return max(errs)


def test_backlash_series_matches_table():
    m = build_model(
        PAIR,
        speed_rpm=600,
        duration=0.01,
        fs=10_000,
        backlash=Backlash(drive="mesh_angle"),
    )
    b0, amps, rate = backlash_series(m)
    t = m.t0 + 0.5 * m.step * np.arange(m.btab.size)
    direct = b0 - np.sin(np.outer(t, rate)) @ amps
    assert_allclose(m.btab, direct, rtol=0, atol=1e-12)
    assert_allclose([m.backlash_at(float(t[7]))], [m.btab[7]], atol=1e-12)


PROFILES = [
    SpeedProfile(),
    SpeedProfile(kind="ramp", end_rpm=700.0),
    SpeedProfile(kind="ramp", end_rpm=450.0),
    SpeedProfile(kind="fluctuation", fluctuation=0.1, fluctuation_hz=3.0),
]


@pytest.mark.parametrize("profile", PROFILES, ids=lambda p: p.kind)
def test_prescribed_uniform_equals_model_prescribed(profile):
    m = build_model(PAIR, speed_rpm=600, duration=0.3, fs=10_000, profile=profile)
    n = 2 * m.n_steps + 1
    t = m.t0 + 0.5 * m.step * np.arange(n)
    got = K.prescribed_uniform(m.par, m.t0, 0.5 * m.step, n)
    for row, ref in zip(got, m.prescribed(t), strict=True):
        ref = np.broadcast_to(ref, t.shape)
        assert_allclose(row, ref, rtol=1e-13, atol=1e-12 * np.max(np.abs(ref)))


@pytest.mark.parametrize("profile", PROFILES[1:], ids=lambda p: p.kind)
@pytest.mark.parametrize("rpm", [300.0, 3000.0])
def test_backlash_table_at_varying_speed_equals_series(profile, rpm):
    from synth.excitation import BACKLASH_TAYLOR_TOL, fractal_backlash

    if profile.kind == "ramp":
        profile = SpeedProfile(kind="ramp", end_rpm=profile.end_rpm / 600 * rpm)
    bl = Backlash(
        roughness=(1.6e-6, 1.6e-6), fractal_dimension=(1.5, 1.5), drive="mesh_angle"
    )
    m = build_model(
        PAIR, speed_rpm=rpm, duration=0.4, fs=10_000, profile=profile, backlash=bl
    )
    t = m.t0 + 0.5 * m.step * np.arange(m.btab.size)
    direct = fractal_backlash(
        PAIR.z_pinion * m.prescribed(t)[0], bl, n_terms=m.wm_terms
    )
    # the bound of the Taylor tables, plus the mesh angle's rounding (1e-15 rel.)
    assert_allclose(m.btab, direct, rtol=0, atol=BACKLASH_TAYLOR_TOL + 1e-17)
    assert_allclose([m.backlash_at(float(t[7]))], [m.btab[7]], atol=1e-14)


def python_rk4(m, n_steps):
    """Classical RK4 in Python on the compiled rhs, exact prescribed rotation."""
    y = m.y0.copy()
    dy, aux = np.empty(12), np.empty(5)
    h = m.step
    rows = []

    def f(t, y, b):
        K.rhs(t, y, b, m.par, m.ptab, m.gtab, dy, aux)
        return dy.copy(), aux.copy()

    for n in range(n_steps + 1):
        t = m.t0 + n * h
        b1, b2, b4 = (m.btab[min(2 * n + i, 2 * m.n_steps)] for i in (0, 1, 2))
        k1, a = f(t, y, b1)
        rows.append(np.r_[y, k1[6:], a[:4], b1, a[4]])
        if n == n_steps:
            break
        k2 = f(t + h / 2, y + h / 2 * k1, b2)[0]
        k3 = f(t + h / 2, y + h / 2 * k2, b2)[0]
        k4 = f(t + h, y + h * k3, b4)[0]
        y = y + h / 6 * (k1 + 2 * (k2 + k3) + k4)
    return np.array(rows)


@pytest.mark.filterwarnings("ignore:Xu's friction fit extrapolates")
@pytest.mark.parametrize("profile", PROFILES, ids=lambda p: p.kind)
def test_rk4_kernel_equals_python_rk4_under_speed_profiles(profile):
    # the kernel evaluates the prescribed rotation once per node and half step
    # (the fluctuation's sine by rotation): the same steps as a plain RK4 loop
    m = build_model(
        PAIR,
        Spall.paper(),
        speed_rpm=900,
        duration=0.03,
        fs=10_000,
        profile=profile,
        integration=Integration(settle_time=0.0),
    )
    n = 300
    ref = python_rk4(m, n)
    out = run_model(dataclasses.replace(m, n_steps=n))
    assert out.shape == ref.shape
    scale = np.max(np.abs(ref), axis=0) + 1e-300
    assert np.max(np.abs(out - ref) / scale) < 1e-9


@pytest.mark.filterwarnings("ignore:Xu's friction fit extrapolates")
@pytest.mark.parametrize(
    "kw",
    [
        {},
        dict(spall=Spall.paper()),
        dict(errors=ManufacturingErrors.random(np.random.default_rng(0), PAIR)),
        dict(
            profile=SpeedProfile(
                kind="fluctuation", fluctuation=0.1, fluctuation_hz=3.0
            )
        ),
        dict(backlash=Backlash(half_gap=1e-5, roughness=(0.0, 0.0)), speed_rpm=7000.0),
    ],
)
def test_python_rhs_equals_compiled_rhs(kw, rng):
    spall = kw.pop("spall", None)
    rpm = kw.pop("speed_rpm", 600.0)
    m = build_model(PAIR, spall, speed_rpm=rpm, duration=0.05, fs=10_000, **kw)
    dy = np.empty(12)
    aux = np.empty(5)
    for _ in range(20):
        t = float(rng.uniform(0, 0.05))
        y = (
            m.y0
            + rng.normal(size=12)
            * np.r_[1e-4, 1e-4, np.full(4, 2e-6), np.full(6, 1e-2)]
        )
        K.rhs(t, y, m.backlash_at(t), m.par, m.ptab, m.gtab, dy, aux)
        assert_allclose(m.rhs(t, y), dy, rtol=1e-9, atol=1e-9)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.mark.slow
def test_rk4_matches_solve_ivp_dop853_over_50_mesh_periods():
    # the healthy 600 rpm rig case, default step, 50 mesh periods
    fs = 10_000.0
    duration = 50 / 270
    m = build_model(
        PAIR,
        speed_rpm=600,
        duration=duration,
        fs=fs,
        integration=Integration(settle_time=0.0),
    )
    out = run_model(m)[:: m.decimation]
    t = np.arange(out.shape[0]) / fs
    ref = reference(m, t)
    err = relative_l2(out, ref)
    print(f"RK4 vs DOP853: relative L2 error {err:.3g} at h = {m.step:.3g} s")
    assert err <= 1e-3, err


@pytest.mark.slow
def test_rk4_step_accuracy_at_3000_rpm_default_step():
    # the top of the dataset's speed range, default step at fs = 10 kHz
    # (h = 11.1 us, omega_max h = 0.33, 33 steps per mesh period), 50 mesh
    # periods, same reference as above. Measured: relative L2 8.4e-3, i.e. above
    # the 1e-3 met at 600 rpm; halving omega_max h gives 2.7e-3 (a ratio of 3,
    # not 16: the piecewise-linear pinion-angle tables, crossed 5x faster, limit
    # the order), so the documented bound at 3000 rpm is 1e-2, not 1e-3
    fs = 10_000.0
    f_mesh = PAIR.mesh_frequency(3000)
    m = build_model(
        PAIR,
        speed_rpm=3000,
        duration=50 / f_mesh,
        fs=fs,
        integration=Integration(settle_time=0.0),
    )
    assert m.step * m.natural_frequencies[-1] <= 0.35
    out = run_model(m)[:: m.decimation]
    ref = reference(m, np.arange(out.shape[0]) / fs)
    err = relative_l2(out, ref)
    print(f"3000 rpm RK4 vs DOP853: relative L2 error {err:.3g} at h = {m.step:.3g} s")
    assert err < 1e-2, err


def test_rk4_is_fourth_order_on_a_smooth_problem():
    # constant stiffness, no gap, no TE (tables are piecewise linear, hence not
    # smooth): a linear ODE; halving h divides the error by ~16
    from synth.dynamics import Friction, MeshModel, TransmissionError

    kw = dict(
        speed_rpm=600,
        duration=0.01,
        fs=10_000,
        mesh=MeshModel(constant_stiffness=True),
        backlash=Backlash(enabled=False),
        friction=Friction(enabled=False),
        transmission_error=TransmissionError(amplitude=0.0),
        integration=Integration(settle_time=0.0),
    )
    errs = []
    for h in (3e-5, 1.5e-5, 7.5e-6):
        m = build_model(
            PAIR, **kw | {"integration": Integration(settle_time=0.0, step=h)}
        )
        y0 = m.y0.copy()
        y0[8] += 1e-3
        m = m.__class__(
            **{**{f: getattr(m, f) for f in m.__dataclass_fields__}, "y0": y0}
        )
        out = run_model(m)[:: m.decimation]
        ref = reference(m, np.arange(out.shape[0]) / 10_000)
        errs.append(np.abs(out[:, :6] - ref[:, :6]).max())
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all(ratios > 6) and ratios[-1] > 12, (errs, ratios)  # 2^4 = 16


def test_default_step_from_highest_mode_and_mesh():
    m = build_model(PAIR, speed_rpm=600, duration=0.01, fs=10_000)
    w_max = m.natural_frequencies[-1]
    assert m.step * w_max <= 0.35 + 1e-12
    assert math.isclose(1 / (m.step * 10_000), m.decimation)
    fast = build_model(PAIR, speed_rpm=9000, duration=0.01, fs=10_000)
    assert fast.step <= 2 * math.pi / (27 * 9000 * 2 * math.pi / 60) / 40 + 1e-15


def test_fir_decimate_equals_resample_poly():
    import scipy.signal

    from synth.dynamics import decimation_taps

    x = np.random.default_rng(1).normal(size=(4000, 24))
    for q in (2, 3, 9):
        taps = decimation_taps(q).copy()
        ref = scipy.signal.resample_poly(
            np.ascontiguousarray(x.T), 1, q, axis=1, window=taps
        ).T
        first, n_out = 32, (4000 - 2 * 32 * q) // q
        y = K.fir_decimate(x, taps, q, first, n_out)
        assert_allclose(y, ref[first : first + n_out], rtol=0, atol=1e-13)


@pytest.mark.filterwarnings("ignore:Xu's friction fit extrapolates")
@pytest.mark.parametrize("profile", PROFILES, ids=lambda p: p.kind)
def test_fused_kernels_equal_the_full_record_bit_for_bit(profile):
    # rk4_decimate = fir_decimate of rk4_run's record, rk4_channels = its columns:
    # the same numbers, not just close ones (the golden tier relies on it)
    from synth.dynamics import decimation_taps

    m = build_model(
        PAIR,
        Spall.paper(),
        speed_rpm=900,
        duration=0.06,
        fs=10_000,
        margin=64 / 10_000,
        profile=profile,
        errors=ManufacturingErrors.random(np.random.default_rng(4), PAIR),
    )
    rec_from = 120
    full = run_model(m, record_from=rec_from)
    q = m.decimation
    taps = decimation_taps(q)
    half = (taps.size - 1) // 2
    first = -(-half // q)
    n_out = (full.shape[0] - 1 - half) // q - first + 1
    # blocks of FIR_BLOCK rows and every count of rows left over one by one
    for n in range(n_out - K.FIR_BLOCK, n_out + 1):
        ref = K.fir_decimate(full, taps.copy(), q, first, n)
        status, _, y_end, dec = K.rk4_decimate(
            m.y0, m.t0, m.step, m.n_steps, m.par, m.ptab, m.gtab, m.btab,
            rec_from, taps, q, first, n,
        )  # fmt: skip
        assert status == K.STATUS_OK
        assert np.array_equal(dec, ref), n
        assert np.all(np.isfinite(y_end))
    cols = np.array([14, 16, 15, 17, 0, 21], dtype=np.int64)
    few = np.empty((cols.size, full.shape[0] - 3))
    status, _, _ = K.rk4_channels(
        m.y0, m.t0, m.step, m.n_steps, m.par, m.ptab, m.gtab, m.btab,
        few, rec_from, cols,
    )  # fmt: skip
    assert status == K.STATUS_OK
    assert np.array_equal(few, full[: few.shape[1], cols].T)


@pytest.mark.parametrize("profile", PROFILES, ids=lambda p: p.kind)
def test_prescribed_angle_is_the_angle_row_of_prescribed_uniform(profile):
    m = build_model(PAIR, speed_rpm=600, duration=0.3, fs=10_000, profile=profile)
    n = 2 * m.n_steps + 1
    full = K.prescribed_uniform(m.par, m.t0, 0.5 * m.step, n)
    assert np.array_equal(K.prescribed_angle(m.par, m.t0, 0.5 * m.step, n), full[0])


def _contact_backlash_nodes_skipping_idle_slots(b0, theta, share, z_p, profile):
    """The kernel as it was: a slot whose interpolated share is 0 is skipped."""
    out = np.empty(theta.size)
    n_p, m = share.shape[1] - 1, profile.shape[1] - 1
    two_pi = 2.0 * math.pi
    for i, th in enumerate(theta):
        x = (th - two_pi * math.floor(th / two_pi)) * (n_p / two_pi)
        ix = min(int(x), n_p - 1)
        ph = z_p * th
        y = (ph - two_pi * math.floor(ph / two_pi)) * (m / two_pi)
        iy = min(int(y), m - 1)
        fx, fy = x - ix, y - iy
        acc = 0.0
        for j in range(share.shape[0]):
            sh = share[j, ix] + fx * (share[j, ix + 1] - share[j, ix])
            if sh != 0.0:
                p0 = profile[j, iy]
                acc += sh * (p0 + fy * (profile[j, iy + 1] - p0))
        out[i] = b0 - acc
    return out


def test_contact_backlash_nodes_without_the_idle_slot_test_is_the_same_bits():
    # shares with slots out of contact (exact zeros, also across a table step)
    rng = np.random.default_rng(7)
    n_p, m, z = 540, 1024, 27.0
    share = rng.uniform(0.0, 1.0, (3, n_p + 1))
    share[2, rng.random(n_p + 1) < 0.5] = 0.0
    share[1, 100:140] = 0.0
    share[:, -1] = share[:, 0]
    profile = rng.normal(0.0, 1e-6, (3, m + 1))
    profile[:, -1] = profile[:, 0]
    theta = np.cumsum(rng.uniform(0.0, 2e-3, 20_000))
    got = K.contact_backlash_nodes(20e-6, theta, share, z, profile)
    want = _contact_backlash_nodes_skipping_idle_slots(20e-6, theta, share, z, profile)
    assert np.array_equal(got, want)
