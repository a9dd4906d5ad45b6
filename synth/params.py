r"""Parameter records of the gear pair and the spall (frozen, validated, SI).

``GearPair`` is built from flat keywords for any standard or profile-shifted
external spur pair; ``GearPair.paper()`` and ``Spall.paper()`` give Tables 2
and 1 of Cheng et al. (2022) [1]_. Open choices that the paper does not fix
(material, tip clearance, cutter tip radius) follow ``docs/physics.md`` §2 and
§8 and are overridable keywords.

This module also holds the rules every other stage reuses instead of
restating them: :func:`check_number` (the one validator of a record's
numbers), :func:`spall_depth_fits` (Eqs. 4-6 need :math:`h_s \le w_s/2`),
:func:`spall_removed_volume` (the size measure of severity classes),
:attr:`GearPair.max_mesh_force` (the teeth's capacity) and
:func:`parse_spall` (a spall written in millimetres and degrees).

Why more than 600 lines: ``GearPair`` refuses, each with its own one-line
message, every way a rack-generated pair can fail (bad units, undercut,
pointed teeth, no tip clearance, tip interference, a contact ratio below 1),
and the inputs of the model (the pair, the spall and the rules on them) are
kept together so that they read in one place.

References
----------
.. [1] Cheng, Z., Huang, K., Xiong, Y. and Sang, M. (2022). Dynamic Analysis of
   a High-Contact-Ratio Spur Gear System with Localized Spalling and
   Experimental Validation. Machines, 10(2), 154.
   https://doi.org/10.3390/machines10020154
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from functools import lru_cache

__all__ = [
    "LEWIS_FORM_FACTOR",
    "SPALL_CONTACT_MODELS",
    "SPALL_PLACEMENTS",
    "STEEL_DENSITY",
    "TOOTH_BENDING_LIMIT",
    "GearGeometry",
    "GearPair",
    "Spall",
    "check_number",
    "check_spall_contact",
    "involute_function",
    "max_spall_depth",
    "parse_spall",
    "spall_depth_fits",
    "spall_removed_volume",
]

SPALL_PLACEMENTS = ("flank", "chord")
"""Legal values of :attr:`Spall.placement`."""

SPALL_CONTACT_MODELS = ("paper", "slices")
"""How a spall's loss of contact enters the mesh stiffness (docs/physics.md §3.5):
``"paper"`` (Eqs. 11, 23 of Cheng et al.: the Hertzian term only) or
``"slices"`` (the spalled pair's whole stiffness scaled by the loaded fraction
of the face)."""


def check_spall_contact(value: object) -> str:
    """Return ``value`` if it names one of :data:`SPALL_CONTACT_MODELS`, else raise."""
    if value not in SPALL_CONTACT_MODELS:
        raise ValueError(
            f"spall_contact must be one of {', '.join(SPALL_CONTACT_MODELS)}, "
            f"got {value!r}"
        )
    return str(value)


STEEL_DENSITY = 7850.0
"""Density used to estimate masses and inertias when none are given [kg/m^3]."""

TOOTH_BENDING_LIMIT = 1e9
"""Root bending stress the teeth carry at most [Pa] (case-hardened steel, generous)."""

LEWIS_FORM_FACTOR = 0.3
"""Lewis form factor Y of the tooth root [-] (about 0.3 for 20 deg teeth)."""


def involute_function(alpha: float) -> float:
    r"""Involute function :math:`\mathrm{inv}\,\alpha = \tan\alpha - \alpha` [rad]."""
    return math.tan(alpha) - alpha


def _inverse_involute(value: float) -> float:
    """Solve ``tan(a) - a = value`` for ``a`` in (0, pi/2) by Newton's method."""
    a = (3.0 * value) ** (1.0 / 3.0)  # series start: inv a ~ a^3/3
    for _ in range(50):
        f = math.tan(a) - a - value
        a -= f / math.tan(a) ** 2
        if abs(f) < 1e-15:
            break
    return a


def _is_real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _is_integer(value: object) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _coerce(obj: object, ints: tuple[str, ...], reals: tuple[str, ...]) -> None:
    """Store NumPy scalars (e.g. read from pandas) as plain int/float fields."""
    for name in ints:
        value = getattr(obj, name)
        if _is_integer(value):
            object.__setattr__(obj, name, int(value))
    for name in reals:
        value = getattr(obj, name)
        if _is_real(value):
            object.__setattr__(obj, name, float(value))


def _require_positive(**values: float) -> None:
    for name, value in values.items():
        if not (_is_real(value) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


def _require_finite(**values: float) -> None:
    for name, value in values.items():
        if not (_is_real(value) and math.isfinite(value)):
            raise ValueError(f"{name} must be a finite number, got {value!r}")


def check_number(
    name: str, value: object, *, positive: bool = False, nonneg: bool = False
) -> None:
    """Raise a one-line ``ValueError`` unless ``value`` is a finite int or float.

    Parameters
    ----------
    name : str
        What the value is, for the message.
    value : object
        The value (``bool`` is refused).
    positive, nonneg : bool, default False
        Also require ``value > 0`` or ``value >= 0``.
    """
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
    ):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if nonneg and value < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")


def max_spall_depth(width: float) -> float:
    r"""Return the deepest spall Eqs. 4-6 of [1]_ describe: :math:`w_s/2` [m].

    The sphere radius :math:`r_{s,max} = ((w_s/2)^2 + h_s^2)/(2h_s)` is at least
    :math:`h_s` exactly when :math:`h_s \le w_s/2` (docs/physics.md §3.1).
    """
    return 0.5 * width


def spall_depth_fits(width: float, depth: float) -> bool:
    r"""Whether a spall of this chord width and depth is describable [m, m].

    The one statement of the rule :math:`h_s \le w_s/2` (:func:`max_spall_depth`),
    with a relative tolerance of 1e-12 for depths computed as a ratio of the width.
    """
    return depth <= max_spall_depth(width) * (1 + 1e-12)


def _sphere_radius(width: float, depth: float) -> float:
    return ((0.5 * width) ** 2 + depth**2) / (2 * depth)


def _face_semi_axis(width: float, length: float, depth: float) -> float:
    r, h = _sphere_radius(width, depth), depth
    return 0.5 * math.sqrt(r**2 * length**2 / (2 * r * h - h**2))


def spall_removed_volume(width: float, length: float, depth: float) -> float:
    r"""Volume of the spall ellipsoid's cap below its chord plane [m^3].

    The cap of height :math:`h_s` of the ellipsoid with semi-axes
    :math:`(r, r, c)` (Eqs. 4-5 in [1]_) has volume :math:`\pi (c/r) h^2 (3r-h)/3`;
    a size measure for severity classes (the true removed volume follows the
    curved flank, see :func:`synth.spall.removed_volume`).

    Parameters
    ----------
    width, length, depth : float
        :math:`w_s`, :math:`l_s`, :math:`h_s` [m].

    Returns
    -------
    float
        Volume [m^3].

    Examples
    --------
    >>> round(spall_removed_volume(4e-3, 16e-3, 2e-3) * 1e9, 2)
    67.02
    """
    r, h = _sphere_radius(width, depth), depth
    c = _face_semi_axis(width, length, depth)
    return math.pi * (c / r) * h**2 * (3 * r - h) / 3


@dataclass(frozen=True, slots=True, kw_only=True)
class GearGeometry:
    r"""Rack-generated involute spur gear (one member of a pair), SI units.

    Parameters
    ----------
    n_teeth : int
        Number of teeth :math:`z` [-].
    module : float
        Module :math:`m` [m].
    pressure_angle : float
        Generating (standard) pressure angle :math:`\alpha_0` [rad].
    addendum_coeff, clearance_coeff : float
        :math:`h_a^*` and :math:`c^*` [-].
    profile_shift : float
        Profile-shift coefficient :math:`x` [-].
    face_width : float
        Face width :math:`L` [m].
    bore_radius : float
        Hub bore radius :math:`r_{int}` [m].
    cutter_tip_radius : float
        Tip-fillet radius of the rack cutter :math:`r_\rho` [m].
    """

    n_teeth: int
    module: float
    pressure_angle: float
    addendum_coeff: float
    clearance_coeff: float
    profile_shift: float
    face_width: float
    bore_radius: float
    cutter_tip_radius: float

    @property
    def pitch_radius(self) -> float:
        """Reference (pitch) radius :math:`r = m z / 2` [m]."""
        return 0.5 * self.module * self.n_teeth

    @property
    def base_radius(self) -> float:
        r"""Base-circle radius :math:`r_b = r \cos\alpha_0` [m]."""
        return self.pitch_radius * math.cos(self.pressure_angle)

    @property
    def tip_radius(self) -> float:
        """Tip radius :math:`r_a = r + (h_a^* + x) m` (no tip shortening) [m]."""
        return (
            self.pitch_radius + (self.addendum_coeff + self.profile_shift) * self.module
        )

    @property
    def root_radius(self) -> float:
        """Root radius :math:`r_f = r - (h_a^* + c^* - x) m` [m]."""
        return (
            self.pitch_radius
            - (self.addendum_coeff + self.clearance_coeff - self.profile_shift)
            * self.module
        )

    @property
    def half_base_angle(self) -> float:
        r"""Half the base-circle tooth angle :math:`\theta_b` [rad].

        :math:`\theta_b = (\pi/2 + 2x\tan\alpha_0)/z + \mathrm{inv}\,\alpha_0`
        (below Eq. 1 in [1]_).
        """
        a0 = self.pressure_angle
        return (math.pi / 2 + 2 * self.profile_shift * math.tan(a0)) / self.n_teeth + (
            involute_function(a0)
        )

    @property
    def fillet_centre_depth(self) -> float:
        r"""Depth of the cutter fillet centre below the reference line, ``a`` [m].

        :math:`a = (h_a^* + c^*) m - r_\rho` (Eq. 2 in [1]_).
        """
        return (self.addendum_coeff + self.clearance_coeff) * self.module - (
            self.cutter_tip_radius
        )

    @property
    def fillet_centre_abscissa(self) -> float:
        r"""Abscissa ``b`` of the cutter fillet centre [m], general form.

        :math:`b = \pi m/4 + a\tan\alpha_0 + r_\rho/\cos\alpha_0`
        (docs/physics.md §2.2). The paper's printed form equals it only for
        :math:`r_\rho = c^* m/(1-\sin\alpha_0)`.
        """
        a0 = self.pressure_angle
        return (
            math.pi * self.module / 4
            + self.fillet_centre_depth * math.tan(a0)
            + self.cutter_tip_radius / math.cos(a0)
        )

    @property
    def root_half_angle(self) -> float:
        r"""Angle :math:`\theta_f = b/r` from the centre line to the root [rad]."""
        return self.fillet_centre_abscissa / self.pitch_radius

    @property
    def form_roll_length(self) -> float:
        r"""Roll length of the lowest involute point (fillet/involute junction) [m].

        The cutter's straight flank ends at depth :math:`a_1 + r_\rho\sin\alpha_0`
        below the rolling line; it generates involute down to the roll length
        :math:`r\sin\alpha_0 - (a_1 + r_\rho\sin\alpha_0)/\sin\alpha_0`. A
        negative value means the cutter undercuts the tooth.
        """
        a0 = self.pressure_angle
        a1 = self.fillet_centre_depth - self.profile_shift * self.module
        depth = a1 + self.cutter_tip_radius * math.sin(a0)
        return self.pitch_radius * math.sin(a0) - depth / math.sin(a0)

    @property
    def form_load_angle(self) -> float:
        """Load angle of the lowest involute point (fillet junction B) [rad]."""
        return self.form_roll_length / self.base_radius - self.half_base_angle

    @property
    def tip_half_thickness(self) -> float:
        r"""Half-thickness of the tooth at the tip circle [m] (Eq. 1 at the tip).

        With :math:`\cos\alpha_a = r_b/r_a` and
        :math:`\alpha_1 = \tan\alpha_a - \theta_b`:
        :math:`y = r_b(\tan\alpha_a\cos\alpha_1 - \sin\alpha_1)`; <= 0 means
        a pointed tooth.
        """
        t = math.sqrt(self.tip_radius**2 - self.base_radius**2) / self.base_radius
        a1 = t - self.half_base_angle
        return self.base_radius * (t * math.cos(a1) - math.sin(a1))

    @property
    def form_radius(self) -> float:
        """Radius of the fillet/involute junction (form circle) [m]."""
        return math.hypot(self.base_radius, self.form_roll_length)


@lru_cache(maxsize=256)
def _gear_geometry(
    z: int,
    module: float,
    pressure_angle: float,
    addendum_coeff: float,
    clearance_coeff: float,
    profile_shift: float,
    face_width: float,
    bore_radius: float,
    cutter_tip_radius: float | None,
) -> GearGeometry:
    r_rho = cutter_tip_radius
    if r_rho is None:
        r_rho = clearance_coeff * module / (1 - math.sin(pressure_angle))
    return GearGeometry(
        n_teeth=z,
        module=module,
        pressure_angle=pressure_angle,
        addendum_coeff=addendum_coeff,
        clearance_coeff=clearance_coeff,
        profile_shift=profile_shift,
        face_width=face_width,
        bore_radius=bore_radius,
        cutter_tip_radius=r_rho,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class GearPair:
    r"""An external spur gear pair: the pinion drives the gear.

    Parameters
    ----------
    z_pinion, z_gear : int
        Tooth counts [-].
    module : float
        Transverse module [m].
    pressure_angle : float
        Generating pressure angle :math:`\alpha_0` [rad].
    addendum_coeff : float
        Addendum coefficient :math:`h_a^*` [-].
    clearance_coeff : float, default 0.25
        Tip-clearance coefficient :math:`c^*` [-] (not in the paper;
        docs/physics.md §8).
    profile_shift_pinion, profile_shift_gear : float, default 0.0
        Profile-shift coefficients [-].
    face_width : float
        Face width :math:`L` [m].
    bore_radius_pinion, bore_radius_gear : float
        Hub bore radii [m] (Sainsot's :math:`r_{int}`).
    youngs_modulus : float, default 206e9
        Young's modulus :math:`E` [Pa].
    poisson_ratio : float, default 0.3
        Poisson's ratio :math:`\nu` [-].
    cutter_tip_radius : float or None, default None
        Rack-cutter tip radius :math:`r_\rho` [m]. ``None`` takes
        :math:`c^* m/(1-\sin\alpha_0)`, the largest fillet that meets the
        flank, which makes the paper's Eq. 2 self-consistent.
    inertia_pinion, inertia_gear : float or None
        Polar moments of inertia [kg m^2]. ``None`` estimates a solid steel
        disc between bore and pitch radius.
    mass_pinion, mass_gear : float or None
        Masses [kg], estimated the same way when ``None``.
    mesh_damping_ratio : float, default 0.06
        Mesh damping ratio :math:`\zeta_m` [-] (Table 2 in [1]_).

    Notes
    -----
    The working centre distance follows from the profile shifts by
    :math:`\mathrm{inv}\,\alpha_w = \mathrm{inv}\,\alpha_0 +
    2\tan\alpha_0 (x_1+x_2)/(z_1+z_2)` (zero-backlash meshing); tip radii are
    not shortened.

    Examples
    --------
    >>> round(GearPair.paper().contact_ratio, 3)
    2.135
    """

    z_pinion: int
    z_gear: int
    module: float
    pressure_angle: float
    addendum_coeff: float
    clearance_coeff: float = 0.25
    profile_shift_pinion: float = 0.0
    profile_shift_gear: float = 0.0
    face_width: float
    bore_radius_pinion: float
    bore_radius_gear: float
    youngs_modulus: float = 206e9
    poisson_ratio: float = 0.3
    cutter_tip_radius: float | None = None
    inertia_pinion: float | None = None
    inertia_gear: float | None = None
    mass_pinion: float | None = None
    mass_gear: float | None = None
    mesh_damping_ratio: float = 0.06

    def __post_init__(self) -> None:
        _coerce(
            self,
            ("z_pinion", "z_gear"),
            tuple(
                f
                for f in (
                    "module", "pressure_angle", "addendum_coeff", "clearance_coeff",
                    "profile_shift_pinion", "profile_shift_gear", "face_width",
                    "bore_radius_pinion", "bore_radius_gear", "youngs_modulus",
                    "poisson_ratio", "cutter_tip_radius", "inertia_pinion",
                    "inertia_gear", "mass_pinion", "mass_gear", "mesh_damping_ratio",
                )
            ),
        )  # fmt: skip
        self._check_numbers()
        self._check_members()
        self._check_meshing()

    def _check_numbers(self) -> None:
        """Check the types, signs and units of the keywords, one at a time."""
        for name in ("z_pinion", "z_gear"):
            z = getattr(self, name)
            if not _is_integer(z) or z < 5:
                raise ValueError(f"{name} must be an integer >= 5, got {z!r}")
        _require_positive(
            module=self.module,
            face_width=self.face_width,
            bore_radius_pinion=self.bore_radius_pinion,
            bore_radius_gear=self.bore_radius_gear,
            youngs_modulus=self.youngs_modulus,
            addendum_coeff=self.addendum_coeff,
        )
        _require_finite(
            clearance_coeff=self.clearance_coeff,
            profile_shift_pinion=self.profile_shift_pinion,
            profile_shift_gear=self.profile_shift_gear,
            pressure_angle=self.pressure_angle,
            poisson_ratio=self.poisson_ratio,
            mesh_damping_ratio=self.mesh_damping_ratio,
        )
        if not math.radians(5) <= self.pressure_angle <= math.radians(45):
            raise ValueError(
                f"pressure_angle must be in [5, 45] degrees (given in rad), got "
                f"{self.pressure_angle!r} rad = "
                f"{math.degrees(self.pressure_angle):.4g} deg"
            )
        if self.module > 0.1:
            raise ValueError(
                "module must be given in metres (e.g. 5e-3 for 5 mm), got "
                f"{self.module!r}"
            )
        if self.face_width > 2.0:
            raise ValueError(
                "face_width must be given in metres (e.g. 0.02), got "
                f"{self.face_width!r}"
            )
        if not 0.0 <= self.poisson_ratio < 0.5:
            raise ValueError(
                f"poisson_ratio must be in [0, 0.5), got {self.poisson_ratio!r}"
            )
        if self.clearance_coeff <= 0:
            raise ValueError(
                f"clearance_coeff must be > 0, got {self.clearance_coeff!r}"
            )
        if self.mesh_damping_ratio < 0:
            raise ValueError(
                f"mesh_damping_ratio must be >= 0, got {self.mesh_damping_ratio!r}"
            )
        if self.cutter_tip_radius is not None:
            _require_positive(cutter_tip_radius=self.cutter_tip_radius)
            depth = (self.addendum_coeff + self.clearance_coeff) * self.module
            if self.cutter_tip_radius >= depth:
                raise ValueError(
                    f"cutter_tip_radius {self.cutter_tip_radius!r} m must be smaller "
                    "than "
                    f"the cutter addendum (h_a* + c*) m = {depth:.6g} m"
                )
        for name in ("inertia_pinion", "inertia_gear", "mass_pinion", "mass_gear"):
            value = getattr(self, name)
            if value is not None:
                _require_positive(**{name: value})

    def _check_members(self) -> None:
        """Check each member: bore inside the root, no undercut, involute, no point."""
        for label, g in (("pinion", self.pinion), ("gear", self.gear)):
            if g.bore_radius >= g.root_radius:
                raise ValueError(
                    f"bore_radius_{label} {g.bore_radius:.6g} m must be smaller than "
                    "the "
                    f"{label} root radius {g.root_radius:.6g} m"
                )
            if g.form_roll_length < 0:
                raise ValueError(
                    f"the {label} profile is undercut (z={g.n_teeth}, "
                    f"x={g.profile_shift}): "
                    f"increase its profile shift or tooth count"
                )
            if g.tip_radius <= g.form_radius:
                raise ValueError(
                    f"the {label} has no involute flank (tip below form circle)"
                )
            if g.tip_half_thickness <= 0:
                raise ValueError(
                    f"the {label} teeth are pointed (flanks cross below the tip "
                    f"circle, z={g.n_teeth}, x={g.profile_shift}): reduce its "
                    "profile shift or addendum"
                )

    def _check_meshing(self) -> None:
        """Check tip clearance, contact ratio >= 1 and contact on both involutes."""
        for tip, root, label in (
            (
                self.pinion.tip_radius,
                self.gear.root_radius,
                "pinion tip hits the gear root",
            ),
            (
                self.gear.tip_radius,
                self.pinion.root_radius,
                "gear tip hits the pinion root",
            ),
        ):
            if self.centre_distance - tip - root <= 0:
                raise ValueError(
                    f"no tip clearance: the {label} (reduce the addendum or the "
                    "profile shifts)"
                )
        eps = self.contact_ratio
        if not eps >= 1.0:
            raise ValueError(
                f"contact ratio {eps:.4f} is below 1: the teeth cannot transmit motion "
                f"continuously (raise the addendum or tooth counts)"
            )
        # contact must stay on the involute of both members (no tip interference)
        if self.contact_start < self.pinion.form_roll_length - 1e-12:
            raise ValueError(
                "tip interference: the gear tip meets the pinion below its involute "
                "(form circle); reduce the addendum or add profile shift to the pinion"
            )
        if (
            self.line_of_action_length - self.contact_end
            < self.gear.form_roll_length - 1e-12
        ):
            raise ValueError(
                "tip interference: the pinion tip meets the gear below its involute "
                "(form circle); reduce the addendum or add profile shift to the gear"
            )

    @classmethod
    def paper(cls, **overrides: float) -> GearPair:
        """Return the high-contact-ratio pair of Table 2 in [1]_ (keywords override).

        z = 27/31, m = 5 mm, alpha_0 = 19 deg, h_a* = 1.32, x = 0, L = 20 mm,
        hub bore radius 14 mm, I = 0.0051/0.0089 kg m^2, m = 2.13/2.84 kg,
        mesh damping ratio 0.06.
        """
        values: dict = {
            "z_pinion": 27,
            "z_gear": 31,
            "module": 5e-3,
            "pressure_angle": math.radians(19.0),
            "addendum_coeff": 1.32,
            "clearance_coeff": 0.25,
            "profile_shift_pinion": 0.0,
            "profile_shift_gear": 0.0,
            "face_width": 20e-3,
            "bore_radius_pinion": 14e-3,
            "bore_radius_gear": 14e-3,
            "inertia_pinion": 0.0051,
            "inertia_gear": 0.0089,
            "mass_pinion": 2.13,
            "mass_gear": 2.84,
            "mesh_damping_ratio": 0.06,
        }
        values.update(overrides)
        return cls(**values)

    @classmethod
    def ordinary_example(cls, **overrides: float) -> GearPair:
        """Return an ordinary (contact ratio 1.79 < 2) reference pair.

        The 62/62-tooth, m = 2 mm, 20 deg, 20 mm wide pair with 17.5 mm bores
        used in the documentation of ROSS's ``GearElementTVMS``/``Mesh``; the
        benchmark compares the two codes on it. Masses and inertias are
        estimated as steel discs.
        """
        values: dict = {
            "z_pinion": 62,
            "z_gear": 62,
            "module": 2e-3,
            "pressure_angle": math.radians(20.0),
            "addendum_coeff": 1.0,
            "face_width": 0.02,
            "bore_radius_pinion": 0.0175,
            "bore_radius_gear": 0.0175,
        }
        values.update(overrides)
        return cls(**values)

    def _member(self, z: int, x: float, bore: float) -> GearGeometry:
        return _gear_geometry(
            z,
            self.module,
            self.pressure_angle,
            self.addendum_coeff,
            self.clearance_coeff,
            x,
            self.face_width,
            bore,
            self.cutter_tip_radius,
        )

    @property
    def pinion(self) -> GearGeometry:
        """Geometry of the pinion (the driver, which carries the spall)."""
        return self._member(
            self.z_pinion, self.profile_shift_pinion, self.bore_radius_pinion
        )

    @property
    def gear(self) -> GearGeometry:
        """Geometry of the driven gear."""
        return self._member(self.z_gear, self.profile_shift_gear, self.bore_radius_gear)

    @property
    def gear_ratio(self) -> float:
        """Speed ratio z_gear / z_pinion [-]."""
        return self.z_gear / self.z_pinion

    @property
    def working_pressure_angle(self) -> float:
        r"""Working pressure angle :math:`\alpha_w` [rad] (zero-backlash meshing)."""
        a0 = self.pressure_angle
        inv_w = involute_function(a0) + 2 * math.tan(a0) * (
            self.profile_shift_pinion + self.profile_shift_gear
        ) / (self.z_pinion + self.z_gear)
        return _inverse_involute(inv_w) if inv_w != involute_function(a0) else a0

    @property
    def centre_distance(self) -> float:
        r"""Working centre distance :math:`a_w = (r_{b1}+r_{b2})/\cos\alpha_w` [m]."""
        return (self.pinion.base_radius + self.gear.base_radius) / math.cos(
            self.working_pressure_angle
        )

    @property
    def line_of_action_length(self) -> float:
        r"""Distance :math:`N_1N_2 = a_w \sin\alpha_w` of the base tangencies [m]."""
        return self.centre_distance * math.sin(self.working_pressure_angle)

    @property
    def base_pitch(self) -> float:
        r"""Base pitch :math:`p_b = 2\pi r_{b1}/z_1 = \pi m\cos\alpha_0` [m]."""
        return 2 * math.pi * self.pinion.base_radius / self.z_pinion

    @property
    def contact_start(self) -> float:
        """Roll distance from N1 where contact starts (gear tip) [m]."""
        g = self.gear
        return self.line_of_action_length - math.sqrt(
            g.tip_radius**2 - g.base_radius**2
        )

    @property
    def contact_end(self) -> float:
        """Roll distance from N1 where contact ends (pinion tip) [m]."""
        p = self.pinion
        return math.sqrt(p.tip_radius**2 - p.base_radius**2)

    @property
    def contact_ratio(self) -> float:
        r"""Transverse contact ratio :math:`(s_{end}-s_{start})/p_b` [-]."""
        return (self.contact_end - self.contact_start) / self.base_pitch

    @property
    def max_pairs_in_contact(self) -> int:
        """Largest number of tooth pairs in contact at once, ceil(ε)."""
        return math.ceil(self.contact_ratio - 1e-12)

    @property
    def material_stiffness_factor(self) -> float:
        r"""Plane-strain modulus :math:`E/(1-\nu^2)` shared by both members [Pa]."""
        return self.youngs_modulus / (1 - self.poisson_ratio**2)

    @property
    def max_mesh_force(self) -> float:
        """Largest mean mesh force the teeth carry [N]: Lewis, σ_max b m Y.

        With :data:`TOOTH_BENDING_LIMIT` and :data:`LEWIS_FORM_FACTOR`: 30 kN for
        the paper's pair (b = 20 mm, m = 5 mm), so its 20 kW input needs >= 100 rpm.
        """
        return TOOTH_BENDING_LIMIT * self.face_width * self.module * LEWIS_FORM_FACTOR

    def _disc(self, g: GearGeometry) -> tuple[float, float]:
        r_o, r_i = g.pitch_radius, g.bore_radius
        mass = STEEL_DENSITY * math.pi * (r_o**2 - r_i**2) * self.face_width
        return mass, 0.5 * mass * (r_o**2 + r_i**2)

    @property
    def masses(self) -> tuple[float, float]:
        """Masses (pinion, gear) [kg]; estimated as steel discs when not given."""
        mp = (
            self.mass_pinion
            if self.mass_pinion is not None
            else self._disc(self.pinion)[0]
        )
        mg = self.mass_gear if self.mass_gear is not None else self._disc(self.gear)[0]
        return mp, mg

    @property
    def inertias(self) -> tuple[float, float]:
        """Polar inertias (pinion, gear) [kg m^2]; estimated when not given."""
        ip = (
            self.inertia_pinion
            if self.inertia_pinion is not None
            else self._disc(self.pinion)[1]
        )
        ig = (
            self.inertia_gear
            if self.inertia_gear is not None
            else self._disc(self.gear)[1]
        )
        return ip, ig

    @property
    def equivalent_mass(self) -> float:
        r"""Equivalent mass on the line of action [kg] (docs/physics.md §7.4).

        :math:`m_e = I_p I_g / (I_p r_{bg}^2 + I_g r_{bp}^2)`.
        """
        ip, ig = self.inertias
        rp, rg = self.pinion.base_radius, self.gear.base_radius
        return ip * ig / (ip * rg**2 + ig * rp**2)

    def mesh_frequency(self, speed_rpm: float) -> float:
        """Mesh frequency z_p n_p / 60 at a pinion speed [Hz]."""
        return self.z_pinion * speed_rpm / 60.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Spall:
    r"""The paper's ellipsoid spall on one pinion tooth (Eqs. 3-17 in [1]_).

    Parameters
    ----------
    width : float
        Chord :math:`w_s` across the profile [m] (Eq. 4).
    length : float
        Extent :math:`l_s` along the face width [m] (Eq. 5); the spall is
        centred on the face width.
    depth : float
        Depth :math:`h_s` at the centre [m]; Eqs. 4-6 need
        :math:`h_s \le w_s/2`.
    angle : float
        :math:`\theta_s` [rad], the slope of the spall chord in Eq. 6, in
        [0, pi/2).
    x_start : float
        Centre-line coordinate x where the chord starts on the flank [m]
        (Eq. 6; not a radius). The chord ends at
        :math:`x_{end} = x_{start} + w_s\cos\theta_s`.
    tooth : int, default 0
        Index of the spalled pinion tooth (tooth 0 enters mesh at pinion
        angle 0, see docs/conventions.md).
    placement : {"flank", "chord"}, default "flank"
        ``"chord"`` places the ellipsoid against the straight chord of Eq. 6
        literally; ``"flank"`` lays the same cap onto the curved flank so that
        its depth below the flank is :math:`h_s` (see :mod:`synth.spall`).

    Examples
    --------
    >>> s = Spall.paper()
    >>> round(s.x_end * 1e3, 3)
    69.804
    """

    width: float
    length: float
    depth: float
    angle: float
    x_start: float
    tooth: int = 0
    placement: str = "flank"

    def __post_init__(self) -> None:
        _coerce(self, ("tooth",), ("width", "length", "depth", "angle", "x_start"))
        _require_positive(
            width=self.width, length=self.length, depth=self.depth, x_start=self.x_start
        )
        _require_finite(angle=self.angle)
        for name in ("width", "length", "depth"):
            if getattr(self, name) > 0.1:
                raise ValueError(
                    f"spall {name} must be given in metres (e.g. 4e-3), got "
                    f"{getattr(self, name)!r}"
                )
        if self.x_start > 2.0:
            raise ValueError(f"x_start must be given in metres, got {self.x_start!r}")
        if not 0.0 <= self.angle < math.pi / 2:
            raise ValueError(
                "spall angle must be in [0, 90) degrees (given in rad), got "
                f"{self.angle!r}"
            )
        if not spall_depth_fits(self.width, self.depth):
            raise ValueError(
                f"spall depth {self.depth:.6g} m exceeds half its width "
                f"{max_spall_depth(self.width):.6g} m: Eqs. 4-6 cannot describe it"
            )
        if not _is_integer(self.tooth) or self.tooth < 0:
            raise ValueError(
                f"tooth must be a non-negative integer, got {self.tooth!r}"
            )
        if self.placement not in SPALL_PLACEMENTS:
            raise ValueError(
                f"placement must be one of {SPALL_PLACEMENTS}, got {self.placement!r}"
            )

    @classmethod
    def paper(cls, **overrides: float) -> Spall:
        """Table 1 in [1]_: 4 x 16 x 2 mm, 18 deg, x_start = 66 mm."""
        values: dict = {
            "width": 4e-3,
            "length": 16e-3,
            "depth": 2e-3,
            "angle": math.radians(18.0),
            "x_start": 66e-3,
            "tooth": 0,
        }
        values.update(overrides)
        return cls(**values)

    @property
    def x_end(self) -> float:
        r"""End of the chord, :math:`x_{start} + w_s\cos\theta_s` [m]."""
        return self.x_start + self.width * math.cos(self.angle)

    @property
    def sphere_radius(self) -> float:
        r""":math:`a = b = r_{s,max} = ((w_s/2)^2 + h_s^2)/(2h_s)` [m] (Eq. 4)."""
        return _sphere_radius(self.width, self.depth)

    @property
    def face_semi_axis(self) -> float:
        r"""Semi-axis along the face width, ``c`` of Eq. 5 [m]."""
        return _face_semi_axis(self.width, self.length, self.depth)

    @property
    def removed_volume(self) -> float:
        """Volume of the ellipsoid cap below the chord plane [m^3].

        :func:`spall_removed_volume` of this spall's width, length and depth.
        """
        return spall_removed_volume(self.width, self.length, self.depth)


def parse_spall(text: str) -> Spall | None:
    """Parse ``none``, ``paper`` or ``W,L,H,ANGLE_DEG,X_START`` (mm, degrees).

    The spall as the command line writes it: width, length, depth [mm], chord
    angle [deg] and chord start x along the tooth centre line [mm].

    Parameters
    ----------
    text : str
        The text.

    Returns
    -------
    Spall or None
        ``None`` for ``none``; :meth:`Spall.paper` for ``paper``.

    Raises
    ------
    ValueError
        One line naming the bad field.

    Examples
    --------
    >>> parse_spall("4,16,2,18,66") == Spall.paper()
    True
    """
    t = text.strip().lower()
    if t == "none":
        return None
    if t == "paper":
        return Spall.paper()
    parts = t.split(",")
    if len(parts) != 5:
        raise ValueError(
            "--spall must be none, paper or W,L,H,ANGLE_DEG,X_START in mm and "
            "degrees, "
            f"got {text!r}"
        )
    try:
        w, length, h, ang, x0 = (float(p) for p in parts)
    except ValueError:
        raise ValueError(
            f"--spall values must be numbers (mm, degrees), got {text!r}"
        ) from None
    if not all(math.isfinite(v) for v in (w, length, h, ang, x0)):
        raise ValueError(f"--spall values must be finite numbers, got {text!r}")
    if not 0.0 <= ang < 90.0:
        raise ValueError(f"--spall ANGLE_DEG must be in [0, 90) degrees, got {ang:g}")
    for name, v in (("W", w), ("L", length), ("H", h)):
        if not 0 < v <= 100.0:
            raise ValueError(f"--spall {name} must be in (0, 100] mm, got {v:g}")
    if not 0 < x0 <= 2000.0:
        raise ValueError(f"--spall X_START must be a centre-line x in mm, got {x0:g}")
    return Spall(
        width=w * 1e-3,
        length=length * 1e-3,
        depth=h * 1e-3,
        angle=math.radians(ang),
        x_start=x0 * 1e-3,
    )
