r"""The excitations of the 6-DOF model as tables, built once per run.

Everything that depends only on the mesh position or on time is tabulated
before integrating, so the right-hand side only interpolates (see
:mod:`synth._kernels` for the table layout):

* :func:`load_shares` and :func:`friction_table`: the normal load of each pair
  in contact (stiffness-proportional sharing) and Xu's friction per unit
  normal load, over one pinion revolution (Eqs. 29-32 in [1]_,
  docs/physics.md §5.3);
* :func:`pinion_error_table` and :func:`gear_error_table`: the static
  transmission error (Eq. 25) with eccentricities and pitch errors,
  pinion-locked and gear-locked (docs/physics.md §7.6);
* :func:`wm_term_count` and :func:`backlash_nodes`: the fractal backlash of
  Eq. 28 at the RK4 half steps (docs/physics.md §6).

References
----------
.. [1] Cheng et al. (2022), Machines 10(2), 154: Eqs. 25-32, tabulated
   (the full reference: docs/physics.md §10).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from synth import _kernels as _k
from synth.excitation import (
    Backlash,
    Friction,
    ManufacturingErrors,
    TransmissionError,
    flank_profile_table,
    fractal_backlash_taylor,
    fractal_backlash_uniform,
    hertz_pressure,
    sliding_kinematics,
    xu_friction_coefficient,
)
from synth.params import GearPair
from synth.stiffness import MeshStiffness, contact_slots

__all__ = [
    "backlash_nodes",
    "friction_table",
    "gear_error_table",
    "load_shares",
    "periodic_table",
    "pinion_error_table",
    "wm_term_count",
]


def load_shares(stiffness: MeshStiffness) -> NDArray[np.float64]:
    """Load share :math:`k_j/k` of each contact slot, shape (max_pairs, n) [-].

    0 where the slot is out of contact (or the whole mesh stiffness is 0).
    """
    ks = np.asarray(stiffness.pair_stiffness, dtype=np.float64)
    ksum = ks.sum(axis=0)
    return np.divide(ks, ksum, out=np.zeros_like(ks), where=ksum > 0)


def friction_table(
    pair: GearPair,
    stiffness: MeshStiffness,
    share: NDArray[np.float64],
    friction: Friction,
    *,
    pinion_speed: float,
    normal_force: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    r"""Friction force and moments per unit normal load over a pinion revolution.

    Parameters
    ----------
    pair : GearPair
    stiffness : MeshStiffness
        The run's stiffness table (contact positions per slot).
    share : ndarray, shape (max_pairs, n)
        :func:`load_shares` of it.
    friction : Friction
    pinion_speed : float
        Nominal pinion speed :math:`\omega_0` [rad/s].
    normal_force : float
        Nominal mesh force for Xu's contact pressure, :math:`T_{in}/r_{bp}` [N].

    Returns
    -------
    force, moment_pinion, moment_gear : ndarray, shape (n,)
        :math:`\sum_j \eta_j\mu_j W_j/W` [-] and the same times the arms
        :math:`KN_1 = s_j`, :math:`KN_2 = N_1N_2 - s_j` [m] (Eqs. 29-31);
        zeros when friction is off.
    """
    n_p = share.shape[1]
    if not friction.enabled:
        return np.zeros(n_p), np.zeros(n_p), np.zeros(n_p)
    ks = np.asarray(stiffness.pair_stiffness, dtype=np.float64)
    s = np.asarray(stiffness.roll_distance, dtype=np.float64)
    length = pair.line_of_action_length
    in_contact = ~np.isnan(s) & (ks > 0)
    s_safe = np.where(in_contact, s, 0.5 * length)
    sr, ve, rad = sliding_kinematics(pair, s_safe, pinion_speed)
    if friction.coefficient is None:
        ph = hertz_pressure(
            normal_force * share / pair.face_width,
            rad,
            youngs_modulus=pair.youngs_modulus,
            poisson_ratio=pair.poisson_ratio,
        )
        mu = xu_friction_coefficient(
            sr,
            np.where(in_contact, ph, 0.0),
            ve,
            rad,
            viscosity=friction.viscosity,
            roughness_rms=friction.roughness_rms,
        )
    else:
        mu = np.full_like(s_safe, friction.coefficient)
    eta_mu_w = np.where(in_contact, np.sign(sr) * mu * share, 0.0)
    return (
        eta_mu_w.sum(axis=0),
        (eta_mu_w * s_safe).sum(axis=0),
        (eta_mu_w * (length - s_safe)).sum(axis=0),
    )


def _periodic_gradient(values: NDArray[np.float64], step: float) -> NDArray[np.float64]:
    return (np.roll(values, -1) - np.roll(values, 1)) / (2 * step)


def _smooth_periodic(values: NDArray[np.float64], width: int) -> NDArray[np.float64]:
    if width <= 1:
        return values
    kernel = np.ones(width) / width
    padded = np.concatenate([values[-width:], values, values[:width]])
    return np.convolve(padded, kernel, mode="same")[width:-width]


def _pitch_errors(values: tuple[float, ...], z: int, name: str) -> NDArray[np.float64]:
    f = np.asarray(values, dtype=np.float64)
    if f.size != z:
        raise ValueError(f"{name} needs {z} values, got {f.size}")
    return f


def pinion_error_table(
    pair: GearPair,
    share: NDArray[np.float64],
    transmission_error: TransmissionError,
    errors: ManufacturingErrors,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Pinion-locked static TE and its derivative by pinion angle.

    The mesh-periodic :math:`e_a\sin(z_p\theta+\varphi)`, the pinion's
    eccentricity :math:`E_p\sin(\theta+\varphi_p)` and the pitch errors of the
    pinion teeth in contact, load-share weighted and smoothed over a tenth of
    a mesh period (docs/physics.md §7.6).

    Returns
    -------
    e, de : ndarray, shape (n,)
        [m] and [m/rad] on the stiffness table's angle grid.
    """
    n_p = share.shape[1]
    dth = 2 * math.pi / n_p
    angle = np.arange(n_p) * dth
    z_p = pair.z_pinion
    ea, eph = transmission_error.amplitude, transmission_error.phase
    ep = ea * np.sin(z_p * angle + eph) + errors.eccentricity_pinion * np.sin(
        angle + errors.phase_pinion
    )
    dep = ea * z_p * np.cos(z_p * angle + eph) + errors.eccentricity_pinion * np.cos(
        angle + errors.phase_pinion
    )
    if any(errors.pitch_errors_pinion):
        fp = _pitch_errors(errors.pitch_errors_pinion, z_p, "pitch_errors_pinion")
        _, _, tooth = contact_slots(pair, n_p // z_p)
        pitch_p = _smooth_periodic(
            (share * np.where(tooth >= 0, fp[tooth], 0.0)).sum(0),
            max(1, (n_p // z_p) // 10),
        )
        ep = ep + pitch_p
        dep = dep + _periodic_gradient(pitch_p, dth)
    return ep, dep


def gear_error_table(
    pair: GearPair, share: NDArray[np.float64], errors: ManufacturingErrors
) -> tuple[NDArray[np.float64], int]:
    """Gear-locked TE table (eccentricity and pitch errors of the gear).

    Returns
    -------
    gtab : ndarray, shape (n_g + 1, 2)
        TE [m] and its derivative by gear angle [m/rad] over one gear
        revolution, last row = first; ``zeros((2, 2))`` without gear errors.
    n_g : int
        Table length (1 without gear errors: the kernel skips the table).
    """
    if not (errors.eccentricity_gear > 0 or any(errors.pitch_errors_gear)):
        return np.zeros((2, 2)), 1
    z_p, z_g = pair.z_pinion, pair.z_gear
    spm_g = share.shape[1] // z_p
    n_g = z_g * spm_g
    dthg = 2 * math.pi / n_g
    ag = np.arange(n_g) * dthg
    eg = errors.eccentricity_gear * np.sin(ag + errors.phase_gear)
    deg = errors.eccentricity_gear * np.cos(ag + errors.phase_gear)
    if any(errors.pitch_errors_gear):
        fg = _pitch_errors(errors.pitch_errors_gear, z_g, "pitch_errors_gear")
        # typical share per slot over one mesh cycle (median over the cycles)
        shape = np.median(share.reshape(share.shape[0], z_p, spm_g), axis=1)
        cycle = np.arange(n_g) // spm_g
        pos = np.arange(n_g) % spm_g
        pitch_g = np.zeros(n_g)
        for j in range(shape.shape[0]):
            pitch_g += shape[j, pos] * fg[np.mod(cycle - j, z_g)]
        pitch_g = _smooth_periodic(pitch_g, max(1, spm_g // 10))
        eg = eg + pitch_g
        deg = deg + _periodic_gradient(pitch_g, dthg)
    return periodic_table([eg, deg]), n_g


def periodic_table(columns: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """Stack columns into a contiguous table whose last row repeats the first."""
    tab = np.column_stack(columns)
    return np.ascontiguousarray(np.vstack([tab, tab[:1]]))


def wm_term_count(backlash: Backlash, step: float, mesh_frequency: float) -> int:
    r"""W-M terms kept: the highest ripple rate :math:`\lambda^K f_{mesh}` <= 1/(10 h).

    Parameters
    ----------
    backlash : Backlash
        Its ``n_terms`` is the most kept.
    step : float
        Integrator step h [s].
    mesh_frequency : float
        Highest mesh frequency of the run [Hz].
    """
    cap = 1.0 / (10.0 * step * mesh_frequency)
    if cap <= 1:
        return 1
    return max(
        1,
        min(
            backlash.n_terms,
            math.floor(math.log(cap) / math.log(backlash.scale)) + 1,
        ),
    )


def backlash_nodes(
    backlash: Backlash,
    *,
    share: NDArray[np.float64],
    par: NDArray[np.float64],
    t0: float,
    step: float,
    n_steps: int,
    z_pinion: int,
    wm_terms: int,
) -> NDArray[np.float64]:
    """Backlash at the RK4 half-step nodes t0 + j h/2, j <= 2 n_steps [m].

    ``"contact"`` drive: every tooth's flank profile at its pair's contact,
    load-share weighted (:func:`synth._kernels.contact_backlash_nodes`);
    ``"mesh_angle"``: the series at the prescribed mesh angle, by a rotation
    recurrence at constant speed and by Taylor tables otherwise. One value when
    the backlash is constant (no roughness) or off (0).

    Parameters
    ----------
    backlash : Backlash
    share : ndarray, shape (max_pairs, n)
        :func:`load_shares`.
    par : ndarray
        The kernel's parameter vector (the prescribed rotation).
    t0, step : float
        First node and integrator step [s].
    n_steps : int
        RK4 steps.
    z_pinion : int
    wm_terms : int
        From :func:`wm_term_count`.
    """
    if not (backlash.enabled and any(backlash.roughness)):
        return np.array([backlash.half_gap if backlash.enabled else 0.0])
    n_nodes = 2 * n_steps + 1
    if backlash.drive == "contact":
        # the flank profile of every tooth at each pair's contact position, weighted
        # by the load shares (a function of the prescribed pinion angle)
        flank = flank_profile_table(backlash, share.shape[0], n_terms=wm_terms)
        share_w = np.ascontiguousarray(np.hstack([share, share[:, :1]]))
        th_half = _k.prescribed_angle(par, t0, 0.5 * step, n_nodes)
        return _k.contact_backlash_nodes(
            float(backlash.half_gap), th_half, share_w, float(z_pinion), flank
        )
    if par[_k.P_PROF] == 0.0:  # uniform mesh angle z_p w0 (t0 + j h/2)
        w0 = par[_k.P_W0]
        return fractal_backlash_uniform(
            z_pinion * w0 * t0,
            z_pinion * w0 * 0.5 * step,
            n_nodes,
            backlash,
            n_terms=wm_terms,
        )
    # the mesh angle at t0 + j h/2, then the series by Taylor tables
    psi = _k.prescribed_angle(par, t0, 0.5 * step, n_nodes)
    psi *= z_pinion
    return fractal_backlash_taylor(psi, backlash, n_terms=wm_terms)
