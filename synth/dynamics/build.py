r"""Assembling the 6-DOF model of one run: :func:`build_model`.

:func:`build_model` turns ``(pair, spall, speed, duration, fs, conditions)``
into a :class:`~synth.dynamics.DynamicModel`: the kernel's parameter vector
and tables (:mod:`synth._kernels`), the step and the initial state. It is a
sequence of builders, each for one part of Eqs. 25-34 in [1]_:

* :func:`_stiffness_for` the mesh-stiffness table and the healthy mean;
* :func:`_angle_tables` the friction and transmission-error tables over the
  pinion and gear angles (:mod:`synth.dynamics.tables`);
* :func:`_drive_for` the loads: input and load torque, the self-consistent
  mean mesh force, the friction loss, the drive's gains and the mesh damping;
* :func:`_time_grid` the step from the linearised system, the settling span;
* :func:`_parameter_vector` the kernel's parameters;
* :func:`synth.dynamics.tables.backlash_nodes` the backlash at the half steps;
* :func:`_initial_state` the static equilibrium at the first node;
* :func:`_balance_feed_forward` the measured drive torque.

References
----------
.. [1] Cheng et al. (2022), Machines 10(2), 154: Eqs. 25-34, assembled here
   (the full reference: docs/physics.md §10).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from synth import _kernels as _k
from synth.dynamics.config import Conditions
from synth.dynamics.linear import linearised_matrices, natural_frequencies
from synth.dynamics.model import (
    DynamicModel,
    prescribed_rotation,
    run_model,
    run_model_channels,
)
from synth.dynamics.tables import (
    backlash_nodes,
    friction_table,
    gear_error_table,
    load_shares,
    periodic_table,
    pinion_error_table,
    wm_term_count,
)
from synth.excitation import XU_COEFFICIENTS
from synth.params import GearPair, Spall, check_number
from synth.stiffness import MeshStiffness, mean_mesh_stiffness, mesh_stiffness

__all__ = ["BALANCE_GAIN", "build_model"]


@functools.lru_cache(maxsize=32)
def _cached_mesh_stiffness(
    pair: GearPair,
    spall: Spall | None,
    samples_per_mesh: int,
    spall_contact: str = "paper",
    contact_loss_depth: float = 1e-6,
) -> MeshStiffness:
    return mesh_stiffness(
        pair,
        spall,
        samples_per_mesh=samples_per_mesh,
        spall_contact=spall_contact,
        contact_loss_depth=contact_loss_depth,
    )


def _check_table(stiffness: MeshStiffness, pair: GearPair) -> None:
    k = np.asarray(stiffness.stiffness)
    if k.ndim != 1 or k.size < 8 or not np.all(np.isfinite(k)) or np.any(k < 0):
        raise ValueError(
            "mesh stiffness table must be a finite, non-negative 1-D array"
        )
    if not math.isclose(k.size * stiffness.angle_step, 2 * math.pi, rel_tol=1e-6):
        raise ValueError("mesh stiffness table must cover one pinion revolution")
    if k.size % pair.z_pinion:
        raise ValueError("mesh stiffness table length must be a multiple of z_pinion")


def _stiffness_for(
    pair: GearPair,
    spall: Spall | None,
    stiffness: MeshStiffness | None,
    conditions: Conditions,
    input_torque: float,
) -> tuple[MeshStiffness, float]:
    """Return the run's stiffness table (given, or computed) and the healthy mean.

    With ``MeshModel(spall_contact="slices")`` a slice over the dent loses
    contact at the static mesh approach F/k_mean = T_in/(r_bp k_mean), the
    contact-loss depth of the table (docs/physics.md §3.5).
    """
    spm = conditions.integration.samples_per_mesh
    if stiffness is None:
        if spall is not None and conditions.mesh.spall_contact == "slices":
            approach = input_torque / (
                pair.pinion.base_radius * mean_mesh_stiffness(pair)
            )
            stiffness = _cached_mesh_stiffness(pair, spall, spm, "slices", approach)
        else:
            stiffness = _cached_mesh_stiffness(pair, spall, spm)
    _check_table(stiffness, pair)
    k_mean = float(stiffness.mean) if spall is None else mean_mesh_stiffness(pair)
    return stiffness, k_mean


@dataclass(frozen=True, slots=True)
class _Drive:
    """Loads, drive gains and mesh damping of a run (see :func:`_drive_for`)."""

    input_torque: float
    load_torque: float
    mean_force: float
    friction_loss: float
    rigid_inertia: float
    stiffness: float
    damping: float
    mesh_damping: float

    def info(
        self, friction: NDArray[np.float64], share: NDArray[np.float64]
    ) -> dict[str, Any]:
        """Return the derived values :attr:`DynamicModel.info` reports."""
        return {
            "mesh_damping": self.mesh_damping,
            "drive_stiffness": self.stiffness,
            "drive_damping": self.damping,
            "friction_loss_torque": self.friction_loss,
            "mean_friction_per_load": float(np.mean(friction)),
            "contact_share": share,
        }


def _drive_for(
    pair: GearPair,
    conditions: Conditions,
    input_torque: float,
    k_mean: float,
    moment_pinion: NDArray[np.float64],
    moment_gear: NDArray[np.float64],
) -> _Drive:
    r"""Compute the loads and drive: the mean force balances the gear's moments.

    The self-consistent mean mesh force follows from the gear's mean moment
    balance :math:`F (r_{bg} + \langle f_{mg}\rangle) = T_b` (friction moments
    are proportional to the normal load), and the drive's feed-forward adds the
    loss that balances :math:`F (r_{bp} + \langle f_{mp}\rangle)` on the pinion.
    """
    r_bp, r_bg = pair.pinion.base_radius, pair.gear.base_radius
    ratio = pair.z_pinion / pair.z_gear
    ip, ig = pair.inertias
    drive = conditions.drive
    j_rigid = ip + ig * ratio**2
    wc = 2 * math.pi * drive.bandwidth_hz
    t_b = input_torque * r_bg / r_bp
    f_mean = t_b / (r_bg + float(np.mean(moment_gear)))
    return _Drive(
        input_torque=input_torque,
        load_torque=t_b,
        mean_force=f_mean,
        friction_loss=f_mean * (r_bp + float(np.mean(moment_pinion))) - input_torque,
        rigid_inertia=j_rigid,
        stiffness=j_rigid * wc**2,
        damping=2 * drive.damping_ratio * j_rigid * wc,
        mesh_damping=2
        * pair.mesh_damping_ratio
        * math.sqrt(k_mean * pair.equivalent_mass),
    )


@dataclass(frozen=True, slots=True)
class _Grid:
    """Time grid of a run (see :func:`_time_grid`)."""

    natural_frequencies: NDArray[np.float64]
    step: float
    decimation: int
    n_settle: int
    t0: float
    n_steps: int
    top_speed: float


def _time_grid(
    pair: GearPair,
    conditions: Conditions,
    *,
    speed_rpm: float,
    duration: float,
    fs: float,
    margin: float,
    k_max: float,
    drive_stiffness: float,
) -> _Grid:
    r"""Choose the step (linearised system, mesh period), settling and margins.

    :math:`h = \min(c/\omega_{max}, T_{mesh,min}/n_{mesh})` rounded down so that
    1/(h fs) is an integer (see :class:`~synth.dynamics.Integration`).
    """
    integration = conditions.integration
    m6, _, k6 = linearised_matrices(
        pair,
        mesh_stiffness=k_max,
        support=conditions.support,
        drive_stiffness=drive_stiffness,
    )
    wnat = natural_frequencies(m6, k6)
    w_max = max(conditions.profile.max_rpm(speed_rpm), speed_rpm) * 2 * math.pi / 60.0
    t_mesh_min = 2 * math.pi / (pair.z_pinion * w_max)
    if integration.step is None:
        h_target = min(
            integration.omega_step / wnat[-1], t_mesh_min / integration.steps_per_mesh
        )
    else:
        h_target = integration.step
    q = max(1, math.ceil(1.0 / (fs * h_target) - 1e-9))
    h = 1.0 / (fs * q)
    if wnat[-1] * h > 2.5:
        raise ValueError(
            f"integrator step {h:.3g} s is unstable for the highest natural frequency "
            f"{wnat[-1] / (2 * math.pi):.4g} Hz (need omega*h <= 2.5)"
        )
    n_settle = round(integration.settle_time / h)
    n_margin = round(margin * fs) * q
    return _Grid(
        natural_frequencies=wnat,
        step=h,
        decimation=q,
        n_settle=n_settle,
        t0=-(n_settle + n_margin) * h,
        n_steps=n_settle + 2 * n_margin + round(duration * fs) * q,
        top_speed=w_max,
    )


def _profile_terms(
    conditions: Conditions, speed_rpm: float, duration: float
) -> tuple[float, float, float]:
    """Kernel code of the speed profile and its two parameters (P_PROF, P_PA, P_PF)."""
    profile = conditions.profile
    prof = {"constant": 0.0, "ramp": 1.0, "fluctuation": 2.0}[profile.kind]
    pa = pf = 0.0
    if profile.kind == "ramp":
        pa = (float(profile.end_rpm) - speed_rpm) * 2 * math.pi / 60.0 / duration  # type: ignore[arg-type]
    elif profile.kind == "fluctuation":
        pa, pf = profile.fluctuation, 2 * math.pi * profile.fluctuation_hz
        if pa == 0:
            prof = 0.0
    return prof, pa, pf


def _parameter_vector(
    pair: GearPair,
    conditions: Conditions,
    drive: _Drive,
    *,
    w0: float,
    profile: tuple[float, float, float],
    n_p: int,
    n_g: int,
) -> NDArray[np.float64]:
    """Fill the kernel's parameter vector (indices ``synth._kernels.P_*``)."""
    r_bp, r_bg = pair.pinion.base_radius, pair.gear.base_radius
    phi = pair.working_pressure_angle
    ratio = pair.z_pinion / pair.z_gear
    ip, ig = pair.inertias
    mp, mg = pair.masses
    kpx, kpy, kgx, kgy = conditions.support.axes()
    zs = conditions.support.damping_ratio
    friction = conditions.friction
    par = np.zeros(_k.N_PARAMS)
    par[_k.P_RBP], par[_k.P_RBG] = r_bp, r_bg
    par[_k.P_CPHI], par[_k.P_SPHI] = math.cos(phi), math.sin(phi)
    par[_k.P_IP], par[_k.P_IG], par[_k.P_MP], par[_k.P_MG] = ip, ig, mp, mg
    par[_k.P_KPX], par[_k.P_KPY], par[_k.P_KGX], par[_k.P_KGY] = kpx, kpy, kgx, kgy
    par[_k.P_CPX] = 2 * zs * math.sqrt(kpx * mp)
    par[_k.P_CPY] = 2 * zs * math.sqrt(kpy * mp)
    par[_k.P_CGX] = 2 * zs * math.sqrt(kgx * mg)
    par[_k.P_CGY] = 2 * zs * math.sqrt(kgy * mg)
    par[_k.P_CM] = drive.mesh_damping
    par[_k.P_TIN] = drive.input_torque + drive.friction_loss
    par[_k.P_TB] = drive.load_torque
    par[_k.P_KC], par[_k.P_CC] = drive.stiffness, drive.damping
    par[_k.P_RATIO] = ratio
    par[_k.P_IGFF] = drive.rigid_inertia
    par[_k.P_IGR] = ig * ratio
    par[_k.P_W0] = w0
    par[_k.P_PROF], par[_k.P_PA], par[_k.P_PF] = profile
    par[_k.P_INVDP], par[_k.P_NP] = 1.0 / (2 * math.pi / n_p), n_p
    par[_k.P_INVDG], par[_k.P_NG] = 1.0 / (2 * math.pi / n_g if n_g > 1 else 1.0), n_g
    par[_k.P_GAP] = 1.0 if conditions.backlash.enabled else 0.0
    par[_k.P_DAMPGAP] = 1.0 if conditions.mesh.damping_in_backlash else 0.0
    par[_k.P_SPEXP] = (
        XU_COEFFICIENTS[5]
        if (friction.enabled and friction.coefficient is None)
        else 0.0
    )
    par[_k.P_LIMIT] = conditions.integration.max_displacement
    return par


def _periodic_interp(theta: Any, column: NDArray[np.float64]) -> float:
    """Value of a periodic table column (last row = first) at an angle [rad]."""
    step = 2 * math.pi / (column.size - 1)
    return float(np.interp(theta % (2 * np.pi), np.arange(column.size) * step, column))


def _initial_state(
    pair: GearPair,
    par: NDArray[np.float64],
    *,
    ptab: NDArray[np.float64],
    gtab: NDArray[np.float64],
    btab: NDArray[np.float64],
    t0: float,
    mean_force: float,
    table_mean: float,
    gap: bool,
) -> NDArray[np.float64]:
    r"""Return the static equilibrium at t0: supports deflected, δ at mean force.

    The supports carry the mean mesh and friction forces; the relative rotation
    puts the mesh deflection at :math:`F/k + b`; the speeds take up the TE's
    rate with no rigid-body momentum,
    :math:`I_p\dot u_p + (z_p/z_g) I_g\dot u_g = 0`.
    """
    r_bp, r_bg = par[_k.P_RBP], par[_k.P_RBG]
    cphi, sphi = par[_k.P_CPHI], par[_k.P_SPHI]
    ratio, ip, ig = par[_k.P_RATIO], par[_k.P_IP], par[_k.P_IG]
    kpx, kpy, kgx, kgy = (par[i] for i in (_k.P_KPX, _k.P_KPY, _k.P_KGX, _k.P_KGY))
    has_gear = par[_k.P_NG] > 1
    th_start, w_start, _ = prescribed_rotation(par, t0)
    k0 = _periodic_interp(th_start, ptab[:, _k.T_K])
    if k0 <= 0:
        k0 = table_mean
    # supports deflected by the mean mesh force and the friction force at t0
    ff0 = mean_force * _periodic_interp(th_start, ptab[:, _k.T_FF])
    if par[_k.P_PROF]:
        ff0 *= (float(w_start) / par[_k.P_W0]) ** par[_k.P_SPEXP]
    fx0 = mean_force * cphi + ff0 * sphi
    fy0 = mean_force * sphi - ff0 * cphi
    y0 = np.zeros(12)
    y0[2] = -fx0 / kpx
    y0[3] = fx0 / kgx
    y0[4] = -fy0 / kpy
    y0[5] = fy0 / kgy
    e0 = _periodic_interp(th_start, ptab[:, _k.T_EP])
    if has_gear:
        e0 += _periodic_interp(ratio * th_start, gtab[:, 0])
    target = mean_force / k0 + (float(btab[0]) if gap else 0.0)
    trans = (y0[2] - y0[3]) * cphi + (y0[4] - y0[5]) * sphi
    y0[1] = (trans - e0 - target) / r_bg
    # quasi-static speeds: δ̇ = 0 (the TE's rate taken up by the rotations) with no
    # rigid-body momentum, i_p u̇_p + (z_p/z_g) i_g u̇_g = 0
    w_start = float(w_start)
    de0 = w_start * _periodic_interp(th_start, ptab[:, _k.T_DEP])
    if has_gear:
        de0 += ratio * w_start * _periodic_interp(ratio * th_start, gtab[:, 1])
    # r_bp u̇_p - r_bg u̇_g = de0,  ip u̇_p + ratio ig u̇_g = 0
    den = r_bp * ratio * ig + r_bg * ip
    y0[6] = de0 * ratio * ig / den
    y0[7] = -de0 * ip / den
    return y0


@dataclass(frozen=True, slots=True)
class _AngleTables:
    """The pinion- and gear-angle tables of a run (see :func:`_angle_tables`)."""

    share: NDArray[np.float64]
    friction: NDArray[np.float64]
    moment_pinion: NDArray[np.float64]
    moment_gear: NDArray[np.float64]
    ptab: NDArray[np.float64]
    gtab: NDArray[np.float64]
    n_p: int
    n_g: int
    k_max: float


def _angle_tables(
    pair: GearPair,
    c: Conditions,
    table: MeshStiffness,
    pinion_speed: float,
    input_torque: float,
) -> _AngleTables:
    """Tabulate stiffness, friction and transmission errors over the angles."""
    share = load_shares(table)
    ffr, fmp, fmg = friction_table(
        pair,
        table,
        share,
        c.friction,
        pinion_speed=pinion_speed,
        normal_force=input_torque / pair.pinion.base_radius,
    )
    ep, dep = pinion_error_table(pair, share, c.transmission_error, c.errors)
    k_col = np.asarray(table.stiffness, dtype=np.float64)
    if c.mesh.constant_stiffness:
        k_col = np.full(k_col.size, float(table.mean))
    gtab, n_g = gear_error_table(pair, share, c.errors)
    return _AngleTables(
        share=share,
        friction=ffr,
        moment_pinion=fmp,
        moment_gear=fmg,
        ptab=periodic_table([k_col, ffr, fmp, fmg, ep, dep]),
        gtab=gtab,
        n_p=k_col.size,
        n_g=n_g,
        k_max=float(k_col.max()),
    )


def build_model(
    pair: GearPair,
    spall: Spall | None = None,
    *,
    speed_rpm: float,
    duration: float,
    fs: float,
    conditions: Conditions | None = None,
    stiffness: MeshStiffness | None = None,
    margin: float = 0.0,
    **records: Any,
) -> DynamicModel:
    """Assemble the tables, parameters and initial state of one run.

    Parameters are those of :func:`synth.dynamics.simulate` (the parameter
    records as ``conditions`` and/or keywords ``load=``, ``backlash=``, ...);
    ``margin`` [s] extends the integrated span past ``duration`` (for the
    anti-aliasing filter's edges).

    Returns
    -------
    model : DynamicModel
    """
    c = Conditions.of(conditions, records)
    _check_run(speed_rpm, duration, fs, margin)
    w0 = speed_rpm * 2 * math.pi / 60.0
    t_in = c.load.input_torque(w0, pair)
    table, k_mean = _stiffness_for(pair, spall, stiffness, c, t_in)
    tabs = _angle_tables(pair, c, table, w0, t_in)
    drive = _drive_for(pair, c, t_in, k_mean, tabs.moment_pinion, tabs.moment_gear)
    grid = _time_grid(
        pair, c, speed_rpm=speed_rpm, duration=duration, fs=fs, margin=margin,
        k_max=tabs.k_max, drive_stiffness=drive.stiffness,
    )  # fmt: skip
    par = _parameter_vector(
        pair, c, drive, w0=w0, profile=_profile_terms(c, speed_rpm, duration),
        n_p=tabs.n_p, n_g=tabs.n_g,
    )  # fmt: skip
    f_mesh_max = pair.z_pinion * grid.top_speed / (2 * math.pi)
    wm_terms = wm_term_count(c.backlash, grid.step, f_mesh_max)
    window = None
    if c.integration.balance_drive and drive.stiffness > 0:
        window = _balance_window(par, grid, 1.0 / f_mesh_max)
    n_tab = grid.n_steps if window is None else max(grid.n_steps, sum(window))
    full_btab = backlash_nodes(
        c.backlash, share=tabs.share, par=par, t0=grid.t0, step=grid.step,
        n_steps=n_tab, z_pinion=pair.z_pinion, wm_terms=wm_terms,
    )  # fmt: skip
    btab = full_btab if full_btab.shape[0] == 1 else full_btab[: 2 * grid.n_steps + 1]
    y0 = _initial_state(
        pair, par, ptab=tabs.ptab, gtab=tabs.gtab, btab=btab, t0=grid.t0,
        mean_force=drive.mean_force, table_mean=float(table.mean),
        gap=c.backlash.enabled,
    )  # fmt: skip
    model = DynamicModel(
        pair=pair, spall=spall, speed_rpm=float(speed_rpm), par=par,
        ptab=tabs.ptab, gtab=tabs.gtab, btab=np.ascontiguousarray(btab),
        step=grid.step, decimation=grid.decimation, t0=grid.t0,
        n_steps=grid.n_steps, y0=y0, k_mean=k_mean,
        omega_n=math.sqrt(k_mean / pair.equivalent_mass),
        natural_frequencies=grid.natural_frequencies, wm_terms=wm_terms,
        backlash=c.backlash, input_torque=t_in,
        info=drive.info(tabs.friction, tabs.share),
    )  # fmt: skip
    if window is not None:
        model = _balance_feed_forward(model, *window, full_btab)
    return model


def _check_run(speed_rpm: float, duration: float, fs: float, margin: float) -> None:
    check_number("speed_rpm", speed_rpm, positive=True)
    check_number("duration", duration, positive=True)
    check_number("fs", fs, positive=True)
    check_number("margin", margin, nonneg=True)
    if speed_rpm > 1e5:
        raise ValueError(f"speed_rpm must be <= 1e5, got {speed_rpm!r}")


BALANCE_GAIN = 10.0
"""Bandwidth factor of the drive during the balanced settling (see
:func:`_balance_feed_forward`)."""


def _balance_window(
    par: NDArray[np.float64], grid: _Grid, t_mesh: float
) -> tuple[int, int] | None:
    r"""Return the steps of the balanced settling: stiff-drive span, measurement.

    The stiff-drive span is the whole mesh periods in half the settling span
    (n_w steps). The drive torque is then measured over whole pinion
    revolutions of the prescribed rotation, the fewest that last at least
    n_w steps (n_m steps, rounded to the nearest step). The load of a pair
    with a spall, eccentricities or pitch errors is periodic over a pinion
    revolution, so a window of part of a revolution biases the measured mean
    torque by a different amount in every twin of a run, and the held rotation
    then runs with a different mean lag (1.1 mrad between Table 1's spall and
    its healthy twin at 600 rpm with a half-revolution window; docs/physics.md
    §7.3). None when the span is too short to balance (n_w < 16 steps).
    """
    per = t_mesh / grid.step
    n_w = round(math.floor(0.5 * grid.n_settle / per) * per)
    if n_w < 16:
        return None
    t_s = grid.t0 + n_w * grid.step

    def turned(t: float) -> float:
        return float(prescribed_rotation(par, t)[0] - prescribed_rotation(par, t_s)[0])

    revs = max(1, math.ceil(turned(t_s + n_w * grid.step) / (2 * math.pi) - 1e-9))
    target = 2 * math.pi * revs
    t_hi = t_s + n_w * grid.step
    while turned(t_hi) < target:
        t_hi += n_w * grid.step
    t_end = brentq(lambda t: turned(t) - target, t_s, t_hi, xtol=1e-3 * grid.step)
    return n_w, max(n_w, round((t_end - t_s) / grid.step))


def _balance_feed_forward(
    model: DynamicModel, n_w: int, n_m: int, btab: NDArray[np.float64]
) -> DynamicModel:
    r"""Settle with a stiff drive, measure the mean torque, continue balanced.

    The first ``n_w`` steps of the settling span (whole mesh periods, see
    :func:`_balance_window`) are integrated with the drive's bandwidth ×
    :data:`BALANCE_GAIN` (its slow mode, τ = 1/(ζ_c ω_c) = 0.11 s at the
    defaults, then settles in 1/10 of the time). From that state the nominal
    drive runs ``n_m`` steps, whole pinion revolutions, over which the
    rigid-body momentum :math:`L = I_p\dot u_p + (z_p/z_g) I_g\dot u_g`
    obeys :math:`\dot L = T_a - J\ddot\Theta_p - T_{need}(t)` exactly (the
    mesh force cancels), so the mean torque the rotation needs is
    :math:`\overline{T_a - J\ddot\Theta_p} - \Delta L / T_w`. That becomes
    the feed-forward (the model-based one, the mean friction loss at the
    self-consistent mean force, misses the correlation of the mesh-force
    fluctuation with the friction arms), the stiff-drive state after ``n_w``
    steps, less the stiff drive's small static offset, is the initial state
    and the run continues from there with the nominal drive: no controller
    offset and no slow transient. ``btab`` is the backlash at the half steps
    over at least ``n_w + n_m`` steps (the model's own may be shorter).
    """
    p = model.par
    fast = p.copy()
    fast[_k.P_KC] *= BALANCE_GAIN**2
    fast[_k.P_CC] *= BALANCE_GAIN
    out = run_model(dataclasses.replace(model, n_steps=n_w, par=fast), record_from=n_w)
    y_w = out[-1, :12].copy()
    # the nominal drive from that state for the same number of steps: its mean
    # torque by the momentum balance (exact whatever its transient)
    nom = p.copy()
    up, dup, dug = run_model_channels(
        dataclasses.replace(
            model,
            par=nom,
            y0=y_w,
            t0=model.t0 + n_w * model.step,
            n_steps=n_m,
            btab=np.ascontiguousarray(btab if btab.shape[0] == 1 else btab[2 * n_w :]),
        ),
        record_from=0,
        channels=("u_p", "du_p", "du_g"),
    )  # the three columns of run_model's record, bit for bit
    mom = p[_k.P_IP] * dup + p[_k.P_RATIO] * p[_k.P_IG] * dug
    td = nom[_k.P_TIN] - nom[_k.P_KC] * up - nom[_k.P_CC] * dup
    td_mean = float((td[:-1].sum() + td[1:].sum()) * 0.5 / n_m)
    need = td_mean - float(mom[-1] - mom[0]) / (n_m * model.step)
    # the stiff drive's static offset (FF - need) / k_c': remove it (a rigid
    # rotation of both gears, δ unchanged)
    offset = (fast[_k.P_TIN] - need) / fast[_k.P_KC]
    y = y_w.copy()
    y[0] -= offset
    y[1] -= p[_k.P_RATIO] * offset
    par = p.copy()
    par[_k.P_TIN] = need
    info = dict(model.info)
    info["friction_loss_torque"] = need - model.input_torque
    return dataclasses.replace(
        model,
        par=par,
        info=info,
        y0=y,
        t0=model.t0 + n_w * model.step,
        n_steps=model.n_steps - n_w,
        btab=np.ascontiguousarray(
            model.btab if model.btab.shape[0] == 1 else model.btab[2 * n_w :]
        ),
    )
