r"""Potential-energy compliances of one tooth pair in contact (Eqs. 19-23 in [1]_).

Each tooth is a cantilever of variable section from its root-circle point A
over the trochoid fillet (A to B) and the involute (B to the contact P). Per
unit normal force at P, with load angle :math:`\alpha_1`, the compliances
are (docs/physics.md §4, with the paper's typos corrected)

.. math::
    \frac{1}{k_b} = \int_{x_A}^{x_P}
        \frac{[(x_P-x)\cos\alpha_1 - y_P\sin\alpha_1]^2}{E I(x)}\,dx,\quad
    \frac{1}{k_s} = \int \frac{1.2\cos^2\alpha_1}{G A(x)}\,dx,\quad
    \frac{1}{k_a} = \int \frac{\sin^2\alpha_1}{E A(x)}\,dx

plus Sainsot's fillet-foundation compliance :math:`1/k_f` and the Hertzian
:math:`1/k_h = 4(1-\nu^2)/(\pi E L_e)` (Eq. 23 prints its inverse). A pair
is springs in series (Eq. 18, :func:`pair_compliances`); the mesh stiffness
over a revolution (:mod:`synth.stiffness`) sums the pairs in contact.

Implementation: the bending moment is expanded,
:math:`M^2 = K^2 - 2K\xi\cos\alpha_1 + \xi^2\cos^2\alpha_1` with
:math:`\xi = x - x_A` and :math:`K = \xi_P\cos\alpha_1 - y_P\sin\alpha_1`, so
one set of cumulative integrals :math:`J_k = \int \xi^k/I`,
:math:`J_A = \int 1/A` per geometry (Simpson in the curve parameters γ and
:math:`\alpha_1`) serves every contact point. A spall adds the difference of
the spalled and healthy integrands over its sections, so the paper's three
cases of Eqs. 19-21 (contact below, inside, above the spall) follow from
where :math:`x_P` falls. :func:`tooth_compliance_quad` evaluates the same
integrals point by point with ``scipy.integrate.quad`` as an independent
reference. :func:`check_spall_fits` is where a spall is refused, because the
spall's sections are computed here.

Why more than 600 lines: the tabulated compliances, the spall's section
tables and the two independent references (adaptive quadrature, Tian's
involute-only integrals) share the cumulative-integral machinery and the
private tables, and are tested against each other.

References
----------
.. [1] Cheng, Z., Huang, K., Xiong, Y. and Sang, M. (2022). Machines 10, 154.
.. [2] Sainsot, P., Velex, P. and Duverger, O. (2004). Contribution of gear body
   to tooth deflections - a new bidimensional analytical formula. J. Mech.
   Des. 126(4), 748-752.
.. [3] Tian, X. (2004). Dynamic simulation for system response of gearbox
   including localized gear faults. MSc thesis, University of Alberta.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import cumulative_simpson, quad
from scipy.optimize import brentq

from synth.geometry import (
    active_flank_x,
    contact_load_angle,
    flank_half_thickness,
    involute_derivative,
    involute_point,
    tip_load_angle,
    trochoid_derivative,
    trochoid_point,
)
from synth.params import GearGeometry, GearPair, Spall, check_spall_contact
from synth.spall import (
    SectionProperties,
    ellipsoid_centre,
    section_centres,
    section_properties,
)
from synth.spall import contact_length as spall_contact_length

__all__ = [
    "SAINSOT_COEFFICIENTS",
    "SHEAR_FACTOR",
    "check_spall_fits",
    "fillet_foundation_compliance",
    "hertzian_stiffness",
    "involute_segment_compliances",
    "pair_compliances",
    "sainsot_coefficients",
    "spall_refusal",
    "tooth_compliance_quad",
    "tooth_compliances",
]


SHEAR_FACTOR = 1.2
"""Shear correction factor of a rectangular section (Eq. 21 prints 12: a typo)."""

SAINSOT_COEFFICIENTS: dict[str, tuple[float, float, float, float, float, float]] = {
    # X* = A/θf² + B h² + C h/θf + D/θf + E h + F   (Sainsot et al. 2004, Table 1)
    "L": (-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045),
    "M": (60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086),
    "P": (-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236),
    "Q": (-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904),
}
_SAINSOT_RANGES = {
    "L": (6.82, 6.94),
    "M": (1.08, 3.29),
    "P": (2.56, 13.47),
    "Q": (0.141, 0.62),
}
_N_FILLET = 801
_N_INVOLUTE = 1601
_N_SPALL = 601


def hertzian_stiffness(
    youngs_modulus: float, poisson_ratio: float, contact_length: ArrayLike
) -> NDArray[np.float64]:
    r"""Hertzian contact stiffness of two like steel teeth, Eq. (23) corrected.

    Parameters
    ----------
    youngs_modulus : float
        E [Pa].
    poisson_ratio : float
        ν [-].
    contact_length : array_like
        Contact-line length :math:`L_e` [m] (the face width, or
        :math:`L - 2l_{xs}` inside a spall, Eq. 11).

    Returns
    -------
    k_h : ndarray
        :math:`\pi E L_e / (4(1-\nu^2))` [N/m].

    Examples
    --------
    >>> round(float(hertzian_stiffness(206e9, 0.3, 0.02)) / 1e9, 4)
    3.5559
    """
    return (
        math.pi
        * youngs_modulus
        * np.asarray(contact_length, dtype=np.float64)
        / (4.0 * (1.0 - poisson_ratio**2))
    )


def sainsot_coefficients(g: GearGeometry) -> dict[str, float]:
    """Sainsot's L*, M*, P*, Q* for a gear (h_fi = r_f/r_int, θ_f = b/r).

    Warns when a coefficient leaves the range the fit was made on
    (``_SAINSOT_RANGES``, as ROSS gives them) and raises ``ValueError`` when
    it is more than a quarter of that range outside: there the polynomial is
    meaningless (a 3 mm bore on the paper's pinion gives M* = 13.8 against a
    fitted 1.08-3.29 and a mesh stiffness 74 % too low).
    """
    h = g.root_radius / g.bore_radius
    th = g.root_half_angle
    out = {}
    for key, (a, b, c, d, e, f) in SAINSOT_COEFFICIENTS.items():
        out[key] = a / th**2 + b * h**2 + c * h / th + d / th + e * h + f
        lo, hi = _SAINSOT_RANGES[key]
        if lo <= out[key] <= hi:
            continue
        margin = 0.25 * (hi - lo)
        where = (
            f"{key}* = {out[key]:.4g} for h_fi = r_f/r_int = {h:.3g}, "
            f"θ_f = {th:.3g} rad"
        )
        if not lo - margin <= out[key] <= hi + margin:
            raise ValueError(
                f"Sainsot's fillet-foundation fit does not apply: {where}, fitted "
                f"range [{lo}, {hi}]; choose a bore radius nearer r_f/4 "
                f"(r_f = {g.root_radius * 1e3:.4g} mm)"
            )
        warnings.warn(
            f"Sainsot's fillet-foundation fit extrapolates: {where}, fitted range "
            f"[{lo}, {hi}]",
            stacklevel=3,
        )
    return out


def fillet_foundation_compliance(
    g: GearGeometry, alpha1: ArrayLike, youngs_modulus: float
) -> NDArray[np.float64]:
    r"""Fillet-foundation compliance :math:`1/k_f` of Sainsot et al. [2]_.

    Parameters
    ----------
    g : GearGeometry
        The gear.
    alpha1 : array_like
        Load angle at the contact [rad].
    youngs_modulus : float
        E [Pa].

    Returns
    -------
    compliance : ndarray
        :math:`1/k_f` [m/N].

    Notes
    -----
    .. math::
        \frac{1}{k_f} = \frac{\cos^2\alpha_1}{EL}\left\{
        L^*\left(\frac{u_f}{S_f}\right)^2 + M^*\frac{u_f}{S_f}
        + P^*(1+Q^*\tan^2\alpha_1)\right\}

    with :math:`S_f = 2 r_f\theta_f` and
    :math:`u_f = x_P - y_P\tan\alpha_1 - r_f` (where the line of action
    through P crosses the centre line, docs/physics.md §4.3).
    """
    a = np.asarray(alpha1, dtype=np.float64)
    c = sainsot_coefficients(g)
    x_p, y_p = involute_point(g, a)
    s_f = 2.0 * g.root_radius * g.root_half_angle
    u = (x_p - y_p * np.tan(a) - g.root_radius) / s_f
    return (np.cos(a) ** 2 / (youngs_modulus * g.face_width)) * (
        c["L"] * u**2 + c["M"] * u + c["P"] * (1.0 + c["Q"] * np.tan(a) ** 2)
    )


@dataclass(frozen=True, slots=True)
class _Cumulative:
    """Cumulative integrals along a tooth, indexed by a curve parameter."""

    x: NDArray[np.float64]  # centre-line coordinate of each node [m]
    j0: NDArray[np.float64]  # ∫ 1/I dx
    j1: NDArray[np.float64]  # ∫ ξ/I dx
    j2: NDArray[np.float64]  # ∫ ξ²/I dx
    ja: NDArray[np.float64]  # ∫ 1/A dx


def _cumulate(
    t: NDArray[np.float64],
    x: NDArray[np.float64],
    dxdt: NDArray[np.float64],
    inv_i: NDArray[np.float64],
    inv_a: NDArray[np.float64],
    x0: float,
) -> _Cumulative:
    xi = x - x0
    f0 = inv_i * dxdt
    parts = [cumulative_simpson(f, x=t, initial=0.0) for f in (f0, xi * f0, xi**2 * f0)]
    ja = cumulative_simpson(inv_a * dxdt, x=t, initial=0.0)
    return _Cumulative(x, parts[0], parts[1], parts[2], ja)


@dataclass(frozen=True, slots=True)
class _ToothTables:
    x_root: float
    fillet_end: _Cumulative  # totals over the trochoid A..B (last entries used)
    alpha: NDArray[np.float64]  # involute grid of load angles, increasing
    involute: _Cumulative  # cumulative from B, to be added to the fillet totals


@lru_cache(maxsize=64)
def _tooth_tables(g: GearGeometry) -> _ToothTables:
    """Healthy cumulative integrals of one gear (cached per geometry)."""
    L = g.face_width
    # the fillet runs from the root (γ = π/2) to the involute (γ = α0): integrate in
    # u = π/2 - γ, increasing, with dx/du = -dx/dγ > 0
    u = np.linspace(0.0, math.pi / 2 - g.pressure_angle, _N_FILLET)
    gam = math.pi / 2 - u
    xt, yt = trochoid_point(g, gam)
    dxt, _ = trochoid_derivative(g, gam)
    x_root = float(xt[0])
    fil = _cumulate(
        u, xt, -dxt, 1.0 / (2.0 / 3.0 * L * yt**3), 1.0 / (2.0 * L * yt), x_root
    )
    a_lo = g.form_load_angle
    a_hi = tip_load_angle(g)
    alpha = np.linspace(a_lo, a_hi, _N_INVOLUTE)
    xi, yi = involute_point(g, alpha)
    dxi, _ = involute_derivative(g, alpha)
    inv = _cumulate(
        alpha, xi, dxi, 1.0 / (2.0 / 3.0 * L * yi**3), 1.0 / (2.0 * L * yi), x_root
    )
    return _ToothTables(x_root, fil, alpha, inv)


@dataclass(frozen=True, slots=True)
class _SpallTables:
    """Difference of spalled minus healthy integrands, cumulated over the spall."""

    x: NDArray[np.float64]
    delta: _Cumulative
    centre: tuple[float, float]
    min_footprint_length: float  # least L - 2 l_xs over the sections [m]


def _spall_extent(
    g: GearGeometry, spall: Spall, centre: tuple[float, float]
) -> tuple[float, float]:
    """x-interval of the sections the ellipsoid cuts (bracketed, refined by brentq)."""
    x_os = centre[0]
    r = spall.sphere_radius
    t = _tooth_tables(g)
    x_inv = involute_point(g, t.alpha[[0, -1]])[0]
    lo, hi = max(x_os - r, float(x_inv[0])), min(x_os + r, float(x_inv[1]))

    def gap(xv: NDArray[np.float64] | float) -> NDArray[np.float64] | float:
        # > 0 where the ellipsoid reaches into the tooth
        xa = np.atleast_1d(np.asarray(xv, dtype=np.float64))
        h = flank_half_thickness(g, xa)
        _, y_c = section_centres(spall, centre, xa, h)
        b_x = r * np.sqrt(np.clip(1.0 - ((x_os - xa) / r) ** 2, 0.0, None))
        out = h - (y_c - b_x)
        return out if np.ndim(xv) else float(out[0])

    # search a window around the chord (the ellipsoid can be metres wide when the
    # spall is shallow), widened until the cap is bracketed or the ellipsoid ends
    span = spall.width
    while True:
        w_lo = max(lo, spall.x_start - span)
        w_hi = min(hi, spall.x_end + span)
        xs = np.linspace(w_lo, w_hi, 2001)
        vals = np.asarray(gap(xs))
        ends_ok = (w_lo == lo or vals[0] <= 0) and (w_hi == hi or vals[-1] <= 0)
        if ends_ok:
            break
        span *= 2.0
    inside = np.flatnonzero(vals[1:-1] > 0)
    if inside.size == 0:
        raise ValueError("the spall ellipsoid does not reach into the tooth")
    if w_lo == float(x_inv[0]) and vals[0] > 0:
        raise ValueError(
            "the spall reaches below the involute into the root fillet; move x_start "
            "up "
            "or make it smaller"
        )
    i0, i1 = inside[0] + 1, inside[-1] + 1
    x0 = w_lo if vals[0] > 0 else brentq(gap, xs[i0 - 1], xs[i0], xtol=1e-13)
    x1 = w_hi if vals[-1] > 0 else brentq(gap, xs[i1], xs[i1 + 1], xtol=1e-13)
    return float(x0), float(x1)


@dataclass(frozen=True, slots=True)
class _SpallSections:
    """The spalled sections on the spall's nodes (before any cumulation)."""

    x: NDArray[np.float64]
    half_thickness: NDArray[np.float64]  # healthy flank half thickness at x [m]
    centre: tuple[float, float]
    spalled: SectionProperties


@lru_cache(maxsize=256)
def _spall_sections(g: GearGeometry, spall: Spall) -> _SpallSections:
    """Sections the ellipsoid cuts: what :func:`check_spall_fits` needs (cached).

    Raises ``ValueError`` if the spall misses the tooth, reaches the root fillet
    or cuts a section through.
    """
    t = _tooth_tables(g)
    xi_all, _ = involute_point(g, t.alpha)
    y_start = float(flank_half_thickness(g, np.array([spall.x_start]))[0])
    centre = ellipsoid_centre(spall, y_start)
    x0, x1 = _spall_extent(g, spall, centre)
    x0 = max(x0, float(xi_all[0]))
    x1 = min(x1, float(xi_all[-1]))
    u = 0.5 * (
        1.0 - np.cos(np.linspace(0.0, math.pi, _N_SPALL))
    )  # clustered at the ends
    x = x0 + (x1 - x0) * u
    h = flank_half_thickness(g, x)
    sp = section_properties(spall, x, h, g.face_width, centre=centre)
    if np.any(sp.area <= 0) or np.any(sp.second_moment <= 0):
        raise ValueError(
            "the spall cuts through the whole tooth section; make it smaller"
        )
    return _SpallSections(x, h, centre, sp)


@lru_cache(maxsize=256)
def _spall_tables(g: GearGeometry, spall: Spall) -> _SpallTables:
    t = _tooth_tables(g)
    sec = _spall_sections(g, spall)
    x, sp = sec.x, sec.spalled
    healthy = section_properties(None, x, sec.half_thickness, g.face_width)
    ones = np.ones_like(x)
    delta = _cumulate(
        x,
        x,
        ones,
        1.0 / sp.second_moment - 1.0 / healthy.second_moment,
        1.0 / sp.area - 1.0 / healthy.area,
        t.x_root,
    )
    return _SpallTables(x, delta, sec.centre, float(sp.contact_length.min()))


def tooth_compliances(
    g: GearGeometry,
    alpha1: NDArray[np.float64],
    youngs_modulus: float,
    poisson_ratio: float,
    spall: Spall | None = None,
    contact_loss_depth: float = 0.0,
) -> dict[str, NDArray[np.float64]]:
    """Compliances of one tooth loaded at load angles ``alpha1``, by the tables.

    Parameters
    ----------
    g : GearGeometry
        The gear.
    alpha1 : ndarray, shape (n,)
        Load angles of the contact on the involute [rad].
    youngs_modulus, poisson_ratio : float
        E [Pa], ν [-].
    spall : Spall or None
        Spall on this tooth.
    contact_loss_depth : float, default 0.0
        See :func:`synth.spall.section_properties`.

    Returns
    -------
    dict of ndarray, shape (n,)
        ``bending``, ``shear``, ``axial``, ``fillet`` [m/N] and
        ``contact_length`` [m] (the spall's Eq. 11, for the Hertz term).
    """
    t = _tooth_tables(g)
    if np.any(alpha1 < t.alpha[0] - 1e-12) or np.any(alpha1 > t.alpha[-1] + 1e-12):
        raise ValueError("contact point off the involute flank")
    f = t.fillet_end
    j = [
        np.interp(alpha1, t.alpha, getattr(t.involute, k)) + getattr(f, k)[-1]
        for k in ("j0", "j1", "j2", "ja")
    ]
    x_p, y_p = involute_point(g, alpha1)
    contact_length = np.full_like(alpha1, g.face_width)
    if spall is not None:
        st = _spall_tables(g, spall)
        xc = np.clip(x_p, st.x[0], st.x[-1])
        for n, k in enumerate(("j0", "j1", "j2", "ja")):
            j[n] = j[n] + np.where(
                x_p > st.x[0], np.interp(xc, st.x, getattr(st.delta, k)), 0.0
            )
        contact_length = spall_contact_length(
            spall,
            x_p,
            y_p,
            g.face_width,
            centre=st.centre,
            contact_loss_depth=contact_loss_depth,
        )
    out = _beam_compliances(
        x_p - t.x_root, y_p, alpha1, *j, youngs_modulus, poisson_ratio
    )
    out["fillet"] = fillet_foundation_compliance(g, alpha1, youngs_modulus)
    out["contact_length"] = contact_length
    return out


def _beam_compliances(
    xi_p: ArrayLike,
    y_p: ArrayLike,
    alpha1: ArrayLike,
    j0: ArrayLike,
    j1: ArrayLike,
    j2: ArrayLike,
    ja: ArrayLike,
    youngs_modulus: float,
    poisson_ratio: float,
) -> dict[str, NDArray[np.float64]]:
    """Bending, shear and axial compliance from the cumulative integrals J_k, J_A.

    ``xi_p`` is the contact's x measured from the beam's origin (where the
    J_k are measured from), M = K - ξ cos α1 with K = ξ_P cos α1 - y_P sin α1.
    """
    ca, sa = np.cos(alpha1), np.sin(alpha1)
    k_arm = np.asarray(xi_p) * ca - np.asarray(y_p) * sa
    shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson_ratio))
    ja_ = np.asarray(ja)
    return {
        "bending": (k_arm**2 * j0 - 2 * k_arm * ca * j1 + ca**2 * j2) / youngs_modulus,
        "shear": SHEAR_FACTOR * ca**2 * ja_ / shear_modulus,
        "axial": sa**2 * ja_ / youngs_modulus,
    }


def pair_compliances(
    pair: GearPair,
    roll_distance: ArrayLike,
    spall: Spall | None = None,
    *,
    contact_loss_depth: float = 1e-6,
    spall_contact: str = "paper",
) -> dict[str, NDArray[np.float64]]:
    r"""Compliance components of one tooth pair in contact at roll distances ``s``.

    Parameters
    ----------
    pair : GearPair
        The gear pair.
    roll_distance : array_like, shape (n,)
        Contact positions s measured from N1 along the line of action [m],
        within [contact_start, contact_end].
    spall : Spall or None
        Spall on the pinion tooth of this pair.
    contact_loss_depth : float, default 1e-6
        Dent depth that fully unloads the contact line [m], see
        :func:`mesh_stiffness`.
    spall_contact : {"paper", "slices"}, default "paper"
        ``"paper"``: the shortened contact line :math:`L_e` (Eq. 11) enters
        the Hertzian term only (Eq. 23). ``"slices"``: the face is a stack of
        independent slices and those over the dent carry nothing, so every
        term of the spalled pair (the section-weakened beam, the fillet
        foundation and Hertz at the full width) is scaled by
        :math:`L/L_e`, i.e. :math:`k_{pair} = k_{sec}\,L_e/L`
        (docs/physics.md §3.5); where :math:`L_e = 0` the compliances are
        infinite and the pair carries nothing. The two agree wherever the
        contact line is whole (:math:`L_e = L`).

    Returns
    -------
    dict of ndarray, shape (n,)
        ``hertz``, ``bending_pinion``, ``shear_pinion``, ``axial_pinion``,
        ``fillet_pinion``, the same for ``_gear`` [m/N], ``total`` [m/N] and
        ``contact_length`` [m].
    """
    s = np.atleast_1d(np.asarray(roll_distance, dtype=np.float64))
    tol = 1e-12
    if np.any(s < pair.contact_start - tol) or np.any(s > pair.contact_end + tol):
        raise ValueError("roll distance outside the path of contact")
    E, nu = pair.youngs_modulus, pair.poisson_ratio
    if not (math.isfinite(contact_loss_depth) and contact_loss_depth >= 0):
        raise ValueError(
            f"contact_loss_depth must be >= 0 m, got {contact_loss_depth!r}"
        )
    pin = tooth_compliances(
        pair.pinion,
        contact_load_angle(pair.pinion, s),
        E,
        nu,
        spall,
        contact_loss_depth,
    )
    gea = tooth_compliances(
        pair.gear, contact_load_angle(pair.gear, pair.line_of_action_length - s), E, nu
    )
    length = pin["contact_length"]
    if check_spall_contact(spall_contact) == "slices" and spall is not None:
        # the loaded slices keep the full-width compliance per unit width
        scale = np.divide(
            pair.face_width, length, out=np.full_like(length, np.inf), where=length > 0
        )
        out = {"hertz": scale / hertzian_stiffness(E, nu, pair.face_width)}
    else:
        scale = np.ones_like(length)
        out = {"hertz": 1.0 / hertzian_stiffness(E, nu, length)}
    for name, part in (("pinion", pin), ("gear", gea)):
        for key in ("bending", "shear", "axial", "fillet"):
            out[f"{key}_{name}"] = part[key] * scale
    out["total"] = sum(out.values())
    out["contact_length"] = length
    return out


def check_spall_fits(pair: GearPair, spall: Spall) -> None:
    """Raise a one-line ``ValueError`` unless ``spall`` can sit on ``pair``'s pinion.

    Checks the tooth index, length against the face width, x_start on the
    active flank, that the ellipsoid stays above the root fillet and does not
    open the whole face width; warns when the chord runs past the tip.
    """
    if spall.tooth >= pair.z_pinion:
        raise ValueError(
            f"spall tooth index {spall.tooth} does not exist on a "
            f"{pair.z_pinion}-tooth pinion"
        )
    if spall.length > pair.face_width:
        raise ValueError(
            f"spall length {spall.length:.6g} m exceeds the face width "
            f"{pair.face_width:.6g} m"
        )
    x_lo, x_hi = active_flank_x(pair)
    if not x_lo <= spall.x_start < x_hi:
        raise ValueError(
            f"spall x_start {spall.x_start * 1e3:.4g} mm is off the active pinion "
            "flank "
            f"[{x_lo * 1e3:.4g}, {x_hi * 1e3:.4g}] mm (centre-line x, not radius)"
        )
    if spall.x_end > x_hi:
        warnings.warn(
            f"spall chord end x_end = {spall.x_end * 1e3:.4g} mm leaves the active "
            "flank "
            f"(tip at x = {x_hi * 1e3:.4g} mm); the ellipsoid is cut off at the tip",
            stacklevel=3,
        )
    # raises if the section is cut through; the cumulated integrals (what the
    # compliance needs, not this check) are left to the first that needs them
    sec = _spall_sections(pair.pinion, spall)
    if float(sec.spalled.contact_length.min()) <= 0.01 * pair.face_width:
        why = (
            f" (with placement 'chord' its {math.degrees(spall.angle):.3g} deg chord "
            "dives into the convex flank; 'flank' placement avoids that)"
            if spall.placement == "chord"
            else ""
        )
        raise ValueError(
            "the spall opens the whole face width of the flank, so no contact line "
            f"is left; reduce its length{why}"
        )


def spall_refusal(pair: GearPair, spall: Spall | Mapping[str, Any]) -> str | None:
    """Why the physics refuses a spall on ``pair`` (None if it accepts it).

    :func:`check_spall_fits` (and the construction of the :class:`Spall`
    when ``spall`` is given as its keyword arguments) with its warnings
    silenced, the refusal as one line: what a sampling plan asks before it
    draws a spall.

    Parameters
    ----------
    pair : GearPair
    spall : Spall or mapping
        A spall or the keyword arguments of one.

    Returns
    -------
    str or None
    """
    try:
        if not isinstance(spall, Spall):
            spall = Spall(**spall)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            check_spall_fits(pair, spall)
    except ValueError as exc:
        return str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return None


def tooth_compliance_quad(
    g: GearGeometry,
    alpha1: float,
    youngs_modulus: float,
    poisson_ratio: float,
    spall: Spall | None = None,
) -> dict[str, float]:
    r"""Bending, shear and axial compliance of one tooth by adaptive quadrature.

    The straightforward reference for the tabulated method: the same integrals
    (trochoid in γ, involute in :math:`\alpha_1`, sections through a spall by
    :func:`synth.spall.section_properties` at every node) evaluated with
    ``scipy.integrate.quad`` for one contact point.

    Parameters
    ----------
    g : GearGeometry
        The gear.
    alpha1 : float
        Load angle at the contact [rad] (on the involute).
    youngs_modulus, poisson_ratio : float
        E [Pa], ν [-].
    spall : Spall or None
        Spall on this tooth.

    Returns
    -------
    dict of float
        ``bending``, ``shear``, ``axial`` [m/N].
    """
    L = g.face_width
    x_p, y_p = (float(v) for v in involute_point(g, alpha1))
    ca, sa = math.cos(alpha1), math.sin(alpha1)
    shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson_ratio))
    centre = None
    if spall is not None:
        y_start = float(flank_half_thickness(g, np.array([spall.x_start]))[0])
        centre = ellipsoid_centre(spall, y_start)

    def section(x: float, y: float) -> tuple[float, float]:
        p = section_properties(spall, np.array([x]), np.array([y]), L, centre=centre)
        return float(p.area[0]), float(p.second_moment[0])

    def integrands(x: float, y: float, dx: float) -> tuple[float, float, float]:
        area, inertia = section(x, y)
        moment = (x_p - x) * ca - y_p * sa
        return (
            moment**2 / (youngs_modulus * inertia) * dx,
            SHEAR_FACTOR * ca**2 / (shear_modulus * area) * dx,
            sa**2 / (youngs_modulus * area) * dx,
        )

    def troch(k: int):
        def f(gm: float) -> float:
            x, y = trochoid_point(g, gm)
            dx, _ = trochoid_derivative(g, gm)
            return integrands(float(x), float(y), -float(dx))[k]

        return f

    def invo(k: int):
        def f(a: float) -> float:
            x, y = involute_point(g, a)
            dx, _ = involute_derivative(g, a)
            return integrands(float(x), float(y), float(dx))[k]

        return f

    a_lo = g.form_load_angle
    breaks: list[float] = []
    if spall is not None:
        st = _spall_tables(g, spall)
        xi = involute_point(g, _tooth_tables(g).alpha)[0]
        alphas = _tooth_tables(g).alpha
        breaks = [float(np.interp(v, xi, alphas)) for v in (st.x[0], st.x[-1])]
        breaks = [b for b in breaks if a_lo < b < alpha1]
    out = {}
    for k, name in enumerate(("bending", "shear", "axial")):
        total = quad(
            troch(k), g.pressure_angle, math.pi / 2, limit=200, epsabs=0, epsrel=1e-11
        )[0]
        edges = [a_lo, *breaks, alpha1]
        for lo, hi in itertools.pairwise(edges):
            total += quad(invo(k), lo, hi, limit=200, epsabs=0, epsrel=1e-11)[0]
        out[name] = total
    return out


def involute_segment_compliances(
    g: GearGeometry,
    alpha_from: float,
    alpha1: float,
    youngs_modulus: float,
    poisson_ratio: float,
    *,
    n_nodes: int = _N_INVOLUTE,
) -> dict[str, float]:
    r"""Bending, shear and axial compliance of the involute part alone.

    The tabulated method of :func:`mesh_stiffness` (cumulative
    :math:`J_k`, Simpson in :math:`\alpha`) restricted to the involute from
    load angle ``alpha_from`` up to the contact at ``alpha1``; with
    ``alpha_from = -θ_b`` (the base circle) it is the quantity Tian's closed
    forms [3]_ give.

    Parameters
    ----------
    g : GearGeometry
        The gear.
    alpha_from : float
        Load angle where the beam starts [rad] (``-g.half_base_angle`` for the
        base circle).
    alpha1 : float
        Load angle at the contact [rad].
    youngs_modulus, poisson_ratio : float
        E [Pa], ν [-].
    n_nodes : int
        Simpson nodes.

    Returns
    -------
    dict of float
        ``bending``, ``shear``, ``axial`` [m/N].
    """
    L = g.face_width
    alpha = np.linspace(alpha_from, alpha1, n_nodes)
    x, y = involute_point(g, alpha)
    dx, _ = involute_derivative(g, alpha)
    x0 = float(x[0])
    cum = _cumulate(alpha, x, dx, 1.0 / (2.0 / 3.0 * L * y**3), 1.0 / (2.0 * L * y), x0)
    j = (float(getattr(cum, k)[-1]) for k in ("j0", "j1", "j2", "ja"))
    out = _beam_compliances(
        float(x[-1]) - x0, float(y[-1]), alpha1, *j, youngs_modulus, poisson_ratio
    )
    return {key: float(v) for key, v in out.items()}
