r"""Time-varying mesh stiffness over one pinion revolution (Eq. 18 in [1]_).

:class:`MeshStiffness` is the one stiffness result type: the mesh stiffness
k(θ), the pairs in contact and each pair's stiffness and contact position
over a revolution, on the pinion-angle convention of ``docs/conventions.md``.
:func:`mesh_stiffness` computes it by the potential-energy method (the
compliances of one pair in contact are :mod:`synth.compliance`; the pairs in
contact act in parallel), :func:`rectangular_stiffness` gives the idealised
2/3-pair wave, and :func:`mean_mesh_stiffness` the exact revolution mean
(docs/physics.md §4.5).

References
----------
.. [1] Cheng, Z., Huang, K., Xiong, Y. and Sang, M. (2022). Machines 10, 154.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import simpson

from synth.compliance import check_spall_fits, pair_compliances
from synth.params import GearPair, Spall, check_number

__all__ = [
    "MeshStiffness",
    "contact_slots",
    "mean_mesh_stiffness",
    "mesh_stiffness",
    "rectangular_stiffness",
]


@dataclass(frozen=True, slots=True, kw_only=True)
class MeshStiffness:
    """Mesh stiffness over one pinion revolution (pinion angle 0: tooth 0 enters mesh).

    The one stiffness result type: :func:`mesh_stiffness` (potential energy) and
    :func:`rectangular_stiffness` (idealised) both return it, and the dynamics
    index its table (``angle_step``, ``stiffness``, ``pair_stiffness``,
    ``roll_distance``, ``mean``) directly.

    Attributes
    ----------
    angle : ndarray, shape (n,)
        Pinion angle [rad], uniform in [0, 2π), n = z_pinion · samples_per_mesh.
    stiffness : ndarray, shape (n,)
        Mesh stiffness k(θ) [N/m], the sum of the pairs in contact (Eq. 18).
    pairs_in_contact : ndarray of int, shape (n,)
    pair_stiffness : ndarray, shape (max_pairs, n)
        Row j: the pair whose pinion tooth entered mesh j-th most recently
        (row 0 newest, contact nearest the pinion root) [N/m]; 0 out of contact.
    roll_distance : ndarray, shape (max_pairs, n)
        Contact position s of that row from N1 [m]; NaN out of contact.
    pinion_tooth : ndarray of int, shape (max_pairs, n)
        Pinion tooth of that row; -1 out of contact.
    samples_per_mesh : int
    z_pinion : int
    mean : float
        Mean stiffness over the revolution [N/m] (see below).
    """

    angle: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    pairs_in_contact: NDArray[np.int64]
    pair_stiffness: NDArray[np.float64]
    roll_distance: NDArray[np.float64]
    pinion_tooth: NDArray[np.int64]
    samples_per_mesh: int
    z_pinion: int

    @property
    def angle_step(self) -> float:
        """Spacing of the angle grid [rad]."""
        return 2.0 * math.pi / self.angle.size

    mean: float
    """Mean of k(θ) over the revolution [N/m], integrated over the path of
    contact (not the average of the samples, which the contact jumps bias by
    +0.16 % at 100 samples per mesh and +3.8 % at 4)."""

    def lookup(self, angle: ArrayLike) -> NDArray[np.float64]:
        """Stiffness [N/m] at pinion angles (any total rotation), interpolated."""
        a = np.asarray(angle, dtype=np.float64) / self.angle_step
        i0 = np.floor(a)
        w = a - i0
        n = self.stiffness.size
        i = i0.astype(np.int64) % n
        return (1.0 - w) * self.stiffness[i] + w * self.stiffness[(i + 1) % n]

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write ``pinion_angle_rad,stiffness_n_per_m,pairs_in_contact`` atomically.

        One header row, then one row per angle (``%.17g``, lossless); the file
        appears only once complete (written to ``PATH.part``, then renamed).

        Parameters
        ----------
        path : str or path-like
            Output file; its directory is created if needed.
        """
        target = os.fspath(path)
        os.makedirs(os.path.dirname(os.path.abspath(target)), exist_ok=True)
        tmp = target + ".part"
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write("pinion_angle_rad,stiffness_n_per_m,pairs_in_contact\n")
            rows = zip(self.angle, self.stiffness, self.pairs_in_contact, strict=True)
            for a, k, n in rows:
                fh.write(f"{a:.17g},{k:.17g},{int(n)}\n")
        os.replace(tmp, target)


def mesh_stiffness(
    pair: GearPair,
    spall: Spall | None = None,
    *,
    samples_per_mesh: int = 100,
    contact_loss_depth: float = 1e-6,
    spall_contact: str = "paper",
) -> MeshStiffness:
    r"""Time-varying mesh stiffness over one pinion revolution (Eq. 18 in [1]_).

    Parameters
    ----------
    pair : GearPair
        The gear pair (any contact ratio >= 1; 2 < ε < 3 for the paper's).
    spall : Spall or None
        Ellipsoid spall on pinion tooth ``spall.tooth``; ``None`` for healthy.
    samples_per_mesh : int, default 100
        Angle samples per mesh period (2π/z_pinion).
    contact_loss_depth : float, default 1e-6
        :math:`\delta_c` [m]: how deep a dent must be to unload the contact
        line fully (Hertz term, Eq. 11). The paper takes
        :math:`L_e = L - 2l_{xs}` wherever the spall opens the flank, which is
        ``contact_loss_depth=0``; then a spall of vanishing depth would still
        remove its whole footprint from the contact. The default of 1 µm
        (the order of the Hertzian approach) unloads shallower parts in
        proportion to their depth, so the stiffness tends to the healthy one as
        the depth goes to 0; for the paper's 2 mm spall the two agree to
        < 1e-4 (tests/test_stiffness.py). With ``spall_contact="slices"`` it
        is the mesh approach at which a slice over the dent loses contact (the
        dynamics pass the static approach F/k_mean; docs/physics.md §3.5).
    spall_contact : {"paper", "slices"}, default "paper"
        How the loss of contact over the spall enters: the Hertzian term only
        (the paper, Eqs. 11 and 23), or the spalled pair's whole stiffness
        scaled by the loaded fraction of the face, :math:`L_e/L`
        (:func:`synth.compliance.pair_compliances`).

    Returns
    -------
    MeshStiffness

    Notes
    -----
    Pinion tooth j enters mesh at θ_j = 2πj/z_p with its contact at
    ``pair.contact_start`` and is in contact while
    :math:`s = s_{start} + r_{bp}(\theta-\theta_j) \le s_{end}`
    (docs/conventions.md). All healthy teeth share one pair-stiffness curve
    of s; the spalled tooth has its own.

    Examples
    --------
    >>> k = mesh_stiffness(GearPair.paper(), samples_per_mesh=20)
    >>> sorted(set(k.pairs_in_contact.tolist()))
    [2, 3]
    """
    if isinstance(samples_per_mesh, bool) or not isinstance(
        samples_per_mesh, int | np.integer
    ):
        raise ValueError(
            f"samples_per_mesh must be an integer, got {samples_per_mesh!r}"
        )
    if not 4 <= samples_per_mesh <= 100_000:
        raise ValueError(
            f"samples_per_mesh must be in [4, 100000], got {samples_per_mesh}"
        )
    if spall is not None:
        check_spall_fits(pair, spall)
    spm = int(samples_per_mesh)
    z = pair.z_pinion
    n_pairs = pair.max_pairs_in_contact
    ds = pair.pinion.base_radius * 2.0 * math.pi / (z * spm)
    m = np.arange(n_pairs * spm)
    s_m = pair.contact_start + m * ds
    in_contact = s_m <= pair.contact_end * (1 + 1e-14)
    s_c = np.minimum(s_m[in_contact], pair.contact_end)
    k_healthy = np.zeros_like(s_m)
    k_healthy[in_contact] = 1.0 / pair_compliances(pair, s_c)["total"]
    k_spalled = k_healthy
    if spall is not None:
        k_spalled = np.zeros_like(s_m)
        k_spalled[in_contact] = (
            1.0
            / pair_compliances(
                pair,
                s_c,
                spall,
                contact_loss_depth=contact_loss_depth,
                spall_contact=spall_contact,
            )["total"]
        )
    n = z * spm
    i = np.arange(n)
    period, phase = np.divmod(i, spm)
    rows = np.arange(n_pairs)[:, None]
    m_row = phase[None, :] + rows * spm  # (n_pairs, n)
    tooth = (period[None, :] - rows) % z
    contact = in_contact[m_row]
    k_row = np.where(
        (tooth == (spall.tooth if spall is not None else -1)),
        k_spalled[m_row],
        k_healthy[m_row],
    )
    k_row = np.where(contact, k_row, 0.0)
    return MeshStiffness(
        angle=i * (2.0 * math.pi / n),
        stiffness=k_row.sum(axis=0),
        pairs_in_contact=contact.sum(axis=0).astype(np.int64),
        pair_stiffness=k_row,
        roll_distance=np.where(contact, s_m[m_row], np.nan),
        pinion_tooth=np.where(contact, tooth, -1).astype(np.int64),
        samples_per_mesh=spm,
        z_pinion=z,
        mean=_mean_over_path(pair, spall, contact_loss_depth, spall_contact),
    )


def mean_mesh_stiffness(
    pair: GearPair,
    spall: Spall | None = None,
    *,
    contact_loss_depth: float = 1e-6,
    spall_contact: str = "paper",
) -> float:
    r"""Mean mesh stiffness over a pinion revolution [N/m], without the table.

    The :attr:`MeshStiffness.mean` of :func:`mesh_stiffness` (same arguments),
    integrated over the path of contact and cached per pair: what the dynamics
    need for :math:`\omega_n = \sqrt{k_{mean}/m_e}`.
    """
    if spall is not None:
        check_spall_fits(pair, spall)
    return _mean_over_path(pair, spall, contact_loss_depth, spall_contact)


def _mean_over_path(
    pair: GearPair,
    spall: Spall | None,
    contact_loss_depth: float,
    spall_contact: str = "paper",
) -> float:
    """Revolution mean of k(θ): every tooth's pair stiffness integrated over s.

    Over a revolution each of the z_p pinion teeth sweeps the whole path of
    contact once while the pinion turns 2π, i.e. the contact moves
    z_p·p_b along the line of action, so
    mean = Σ_teeth ∫ k_pair(s) ds / (z_p p_b) (Simpson on 513 nodes per curve;
    the healthy integral is cached per pair).
    """
    total = (pair.z_pinion - (spall is not None)) * _path_integral(pair, None, 0.0)
    if spall is not None:
        total += _path_integral(pair, spall, contact_loss_depth, spall_contact)
    return float(total / (pair.z_pinion * pair.base_pitch))


@lru_cache(maxsize=256)
def _path_integral(
    pair: GearPair,
    spall: Spall | None,
    contact_loss_depth: float,
    spall_contact: str = "paper",
) -> float:
    s = np.linspace(pair.contact_start, pair.contact_end, 513)
    k = (
        1.0
        / pair_compliances(
            pair,
            s,
            spall,
            contact_loss_depth=contact_loss_depth,
            spall_contact=spall_contact,
        )["total"]
    )
    return float(simpson(k, x=s))


def contact_slots(
    pair: GearPair, samples_per_mesh: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Angles, roll distances per contact slot and pinion teeth per slot.

    Slot j is the pair whose pinion tooth entered mesh j-th most recently (the
    rows of :attr:`MeshStiffness.pair_stiffness`), on the angle grid of
    ``z_pinion * samples_per_mesh`` points over one revolution.

    Returns
    -------
    angle : ndarray, shape (n,)
        Pinion angles [rad].
    roll_distance : ndarray, shape (max_pairs, n)
        Contact position s from N1 [m]; NaN out of contact.
    tooth : ndarray of int, shape (max_pairs, n)
        Pinion tooth in the slot; -1 out of contact.

    Notes
    -----
    Built once per pair and grid in a process (a dataset worker's runs share
    them); each call returns its own copies.
    """
    angle, s, tooth = _contact_slots(pair, samples_per_mesh)
    return angle.copy(), s.copy(), tooth.copy()


@lru_cache(maxsize=16)
def _contact_slots(
    pair: GearPair, samples_per_mesh: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    z = pair.z_pinion
    n = z * samples_per_mesh
    angle = np.arange(n) * (2 * np.pi / n)
    pitch = 2 * np.pi / z
    newest = np.floor(angle / pitch + 1e-9).astype(np.int64)
    slots = pair.max_pairs_in_contact
    s = np.full((slots, n), np.nan)
    tooth = np.full((slots, n), -1, dtype=np.int64)
    r_bp = pair.pinion.base_radius
    for j in range(slots):
        entered = (newest - j) * pitch
        sj = pair.contact_start + r_bp * (angle - entered)
        inside = sj <= pair.contact_end + 1e-12
        s[j, inside] = sj[inside]
        tooth[j, inside] = np.mod(newest[inside] - j, z)
    return angle, s, tooth


def rectangular_stiffness(
    pair: GearPair,
    *,
    pair_stiffness: float = 1.4e8,
    samples_per_mesh: int = 100,
    spall_tooth: int | None = None,
    spall_factor: float = 1.0,
) -> MeshStiffness:
    """Idealised mesh stiffness: every pair in contact has the same stiffness.

    The 2/3-pair rectangular wave of a contact ratio 2 < ε < 3, on the pinion-angle
    convention of ``docs/conventions.md``; for analytic tests and as a fallback.

    Parameters
    ----------
    pair : GearPair
    pair_stiffness : float, default 1.4e8
        Stiffness of one pair in contact [N/m] (2.135 × 1.4e8 ≈ 3.0e8 mean).
    samples_per_mesh : int, default 100
        Table points per mesh period.
    spall_tooth : int or None
        Pinion tooth whose pair stiffness is multiplied by ``spall_factor`` [-].
    spall_factor : float, default 1.0
        Stiffness factor of that tooth (0 < factor ≤ 1).

    Returns
    -------
    MeshStiffness
        Its ``mean`` is the average of the samples.
    """
    check_number("pair_stiffness", pair_stiffness, positive=True)
    angle, s, tooth = contact_slots(pair, samples_per_mesh)
    ks = np.where(np.isnan(s), 0.0, pair_stiffness)
    if spall_tooth is not None:
        ks = np.where(tooth == spall_tooth, ks * spall_factor, ks)
    k = ks.sum(axis=0)
    return MeshStiffness(
        angle=angle,
        stiffness=k,
        pairs_in_contact=(~np.isnan(s)).sum(axis=0),
        pair_stiffness=ks,
        roll_distance=s,
        pinion_tooth=tooth,
        samples_per_mesh=int(samples_per_mesh),
        z_pinion=pair.z_pinion,
        mean=float(k.mean()),
    )
