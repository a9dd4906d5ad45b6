r"""Tooth profile of a rack-generated spur gear: involute and trochoid fillet.

Frame (docs/conventions.md): gear centre at the origin, x along the tooth
centre line, y the half-thickness, loaded flank at y > 0.

* Involute, Eq. (1) in [1]_, parameter :math:`\alpha_1` (the load angle):
  :math:`x = r_b[(\alpha_1+\theta_b)\sin\alpha_1 + \cos\alpha_1]`,
  :math:`y = r_b[(\alpha_1+\theta_b)\cos\alpha_1 - \sin\alpha_1]`.
* Trochoid (root fillet cut by the cutter's tip radius), Eq. (2) in [1]_,
  parameter :math:`\gamma \in [\alpha_0, \pi/2]`, with the general
  fillet-centre abscissa ``b`` of physics.md §3.2 so that any tip radius joins
  the involute.

References
----------
.. [1] Cheng, Z., Huang, K., Xiong, Y. and Sang, M. (2022). Machines 10, 154.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from synth.params import GearGeometry, GearPair

__all__ = [
    "ToothProfile",
    "contact_load_angle",
    "involute_derivative",
    "involute_point",
    "tooth_profile",
    "trochoid_derivative",
    "trochoid_point",
]


def involute_point(
    g: GearGeometry, alpha1: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Involute flank point at load angle ``alpha1``, Eq. (1).

    Parameters
    ----------
    g : GearGeometry
        The gear.
    alpha1 : array_like
        Load angle :math:`\alpha_1` [rad]; the roll angle is
        :math:`\alpha_1 + \theta_b = \tan\alpha_k`.

    Returns
    -------
    x, y : ndarray
        Centre-line and half-thickness coordinates [m].
    """
    a = np.asarray(alpha1, dtype=np.float64)
    roll = a + g.half_base_angle
    x = g.base_radius * (roll * np.sin(a) + np.cos(a))
    y = g.base_radius * (roll * np.cos(a) - np.sin(a))
    return x, y


def involute_derivative(
    g: GearGeometry, alpha1: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Return the derivatives dx/dα1 and dy/dα1 of the involute [m/rad].

    :math:`dx/d\alpha_1 = r_b(\alpha_1+\theta_b)\cos\alpha_1`,
    :math:`dy/d\alpha_1 = -r_b(\alpha_1+\theta_b)\sin\alpha_1`.
    """
    a = np.asarray(alpha1, dtype=np.float64)
    roll = g.base_radius * (a + g.half_base_angle)
    return roll * np.cos(a), -roll * np.sin(a)


def _trochoid_terms(g: GearGeometry, gamma: NDArray[np.float64]):
    a1 = g.fillet_centre_depth - g.profile_shift * g.module
    r = g.pitch_radius
    phi = (a1 / np.tan(gamma) + g.fillet_centre_abscissa) / r
    q = a1 / np.sin(gamma) + g.cutter_tip_radius
    return a1, r, phi, q


def trochoid_point(
    g: GearGeometry, gamma: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Root-fillet (trochoid) point at cutter parameter ``gamma``, Eq. (2).

    Parameters
    ----------
    g : GearGeometry
        The gear.
    gamma : array_like
        :math:`\gamma \in [\alpha_0, \pi/2]` [rad]; π/2 is the root circle,
        :math:`\alpha_0` the junction with the involute.

    Returns
    -------
    x, y : ndarray
        Coordinates [m].
    """
    gm = np.asarray(gamma, dtype=np.float64)
    _, r, phi, q = _trochoid_terms(g, gm)
    x = r * np.cos(phi) - q * np.sin(gm - phi)
    y = r * np.sin(phi) - q * np.cos(gm - phi)
    return x, y


def trochoid_derivative(
    g: GearGeometry, gamma: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Analytic derivatives dx/dγ, dy/dγ of the trochoid [m/rad]."""
    gm = np.asarray(gamma, dtype=np.float64)
    a1, r, phi, q = _trochoid_terms(g, gm)
    dphi = -a1 / (r * np.sin(gm) ** 2)
    dq = -a1 * np.cos(gm) / np.sin(gm) ** 2
    psi = gm - phi
    dx = -r * np.sin(phi) * dphi - dq * np.sin(psi) - q * np.cos(psi) * (1 - dphi)
    dy = r * np.cos(phi) * dphi - dq * np.cos(psi) + q * np.sin(psi) * (1 - dphi)
    return dx, dy


def contact_load_angle(g: GearGeometry, roll_length: ArrayLike) -> NDArray[np.float64]:
    r"""Load angle at a contact ``roll_length`` from this gear's base tangency point.

    :math:`\alpha_1 = \tan\alpha_k - \theta_b = \rho/r_b - \theta_b`, with
    :math:`\rho` the roll length (physics.md §2: ρ = s for the pinion,
    N1N2 − s for the gear).
    """
    return np.asarray(roll_length, dtype=np.float64) / g.base_radius - g.half_base_angle


@dataclass(frozen=True, slots=True)
class ToothProfile:
    """Sampled half-profile of one tooth from the root circle to the tip.

    Attributes
    ----------
    x, y : ndarray, shape (n,)
        Centre-line and half-thickness coordinates [m], x increasing.
    junction : int
        Index of the first involute point (fillet/involute junction B).
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    junction: int


def tooth_profile(
    g: GearGeometry, *, n_fillet: int = 200, n_involute: int = 400
) -> ToothProfile:
    """Sample the tooth half-profile: trochoid (root A to B) then involute (B to tip).

    Parameters
    ----------
    g : GearGeometry
        The gear.
    n_fillet, n_involute : int
        Points on each part.

    Returns
    -------
    ToothProfile
    """
    gam = np.linspace(math.pi / 2, g.pressure_angle, n_fillet)
    xt, yt = trochoid_point(g, gam)
    a_lo = g.form_load_angle
    a_hi = tip_load_angle(g)
    xi, yi = involute_point(g, np.linspace(a_lo, a_hi, n_involute))
    return ToothProfile(
        x=np.concatenate([xt, xi[1:]]),
        y=np.concatenate([yt, yi[1:]]),
        junction=n_fillet - 1,
    )


def tip_load_angle(g: GearGeometry) -> float:
    """Load angle of the involute at the tip circle [rad]."""
    rho = math.sqrt(g.tip_radius**2 - g.base_radius**2)
    return rho / g.base_radius - g.half_base_angle


@lru_cache(maxsize=64)
def _involute_grid(g: GearGeometry) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    a_lo = g.form_load_angle
    grid = np.linspace(a_lo, tip_load_angle(g), 513)
    return involute_point(g, grid)[0], grid


def flank_half_thickness(g: GearGeometry, x: ArrayLike) -> NDArray[np.float64]:
    """Half-thickness y of the healthy involute flank at centre-line coordinates x [m].

    Parameters
    ----------
    g : GearGeometry
        The gear.
    x : array_like
        Centre-line coordinates on the involute part of the flank [m].

    Returns
    -------
    y : ndarray
        Half-thickness [m] (Eq. 1 inverted by Newton's method on α1).
    """
    xa = np.asarray(x, dtype=np.float64)
    x_grid, grid = _involute_grid(g)
    a = np.interp(xa, x_grid, grid)
    for _ in range(3):
        xv, _ = involute_point(g, a)
        dx, _ = involute_derivative(g, a)
        a = a - (xv - xa) / dx
    return involute_point(g, a)[1]


def active_flank_x(pair: GearPair) -> tuple[float, float]:
    """Centre-line coordinates x of the pinion's active flank (SAP to tip) [m]."""
    p = pair.pinion
    x_lo, _ = involute_point(p, contact_load_angle(p, pair.contact_start))
    x_hi, _ = involute_point(p, contact_load_angle(p, pair.contact_end))
    return float(x_lo), float(x_hi)


__all__ += ["active_flank_x", "flank_half_thickness", "tip_load_angle"]
