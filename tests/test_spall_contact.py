"""The spall's contact model: the paper's Hertz-only form and the slice form.

docs/physics.md §3.5. ``spall_contact="paper"`` (the default) is Eqs. 11 and 23
of Cheng et al. (2022): the shortened contact line enters the Hertzian term
only, and must stay bit for bit what it was (the golden files pin it too).
``"slices"`` scales the spalled pair's whole stiffness by the loaded fraction
of the face, L_e/L: its analytic limits are the healthy pair without a spall,
zero where the contact line lies wholly in the dent, and a loss equal to the
footprint's share of the face.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from synth import _kernels as _k
from synth.compliance import pair_compliances
from synth.dynamics import Load, MeshModel, build_model, simulate
from synth.params import GearPair, Spall
from synth.stiffness import mean_mesh_stiffness, mesh_stiffness

PAIR = GearPair.paper()
APPROACH = 16.6e-6  # the static approach F/k_mean at 600 rpm, 20 kW [m]


def _path(n=2001):
    return np.linspace(PAIR.contact_start, PAIR.contact_end, n)


def _spall(length=16e-3, width=4e-3, depth=2e-3):
    return Spall(
        width=width, length=length, depth=depth, angle=math.radians(18.0), x_start=66e-3
    )


def test_paper_form_is_the_default_bit_for_bit():
    a = mesh_stiffness(PAIR, Spall.paper())
    b = mesh_stiffness(PAIR, Spall.paper(), spall_contact="paper")
    assert_array_equal(a.stiffness, b.stiffness)
    assert_array_equal(a.pair_stiffness, b.pair_stiffness)
    assert a.mean == b.mean
    s = _path(257)
    for key, value in pair_compliances(PAIR, s, Spall.paper()).items():
        assert_array_equal(
            value, pair_compliances(PAIR, s, Spall.paper(), spall_contact="paper")[key]
        )


def test_slices_without_a_spall_is_the_healthy_pair():
    healthy = mesh_stiffness(PAIR)
    slices = mesh_stiffness(PAIR, None, spall_contact="slices")
    assert_array_equal(slices.stiffness, healthy.stiffness)
    assert slices.mean == healthy.mean
    # and a vanishing dent tends to it, linearly in the depth (d / delta_c)
    s = _path()
    k_h = 1.0 / pair_compliances(PAIR, s)["total"]
    dev = []
    for depth in (1e-6, 1e-7, 1e-8):
        sp = _spall(length=8e-3, width=2e-3, depth=depth)
        c = pair_compliances(
            PAIR, s, sp, contact_loss_depth=APPROACH, spall_contact="slices"
        )
        dev.append(np.max(np.abs(1.0 / c["total"] / k_h - 1.0)))
    assert dev[0] < 0.03
    assert dev[1] == pytest.approx(dev[0] / 10, rel=0.01)
    assert dev[2] == pytest.approx(dev[1] / 10, rel=0.01)


def test_slices_pair_carries_nothing_where_the_contact_line_lies_in_the_dent():
    # an ellipsoid longer than the face opens it end to end over part of the
    # flank (a run input this long is refused; the compliance stage clips it)
    s = _path()
    sp = _spall(length=30e-3, width=6e-3, depth=2.5e-3)
    c = pair_compliances(
        PAIR, s, sp, contact_loss_depth=APPROACH, spall_contact="slices"
    )
    gone = c["contact_length"] == 0.0
    assert gone.sum() > 100  # a stretch of the path, not a point
    assert np.all(np.isinf(c["total"][gone]))
    assert np.all(1.0 / c["total"][gone] == 0.0)
    assert np.all(np.isfinite(c["total"][~gone]))


@pytest.mark.parametrize("length", [4e-3, 8e-3, 12e-3, 16e-3])
def test_slices_loss_is_the_footprints_share_of_the_face(length):
    s = _path()
    k_h = 1.0 / pair_compliances(PAIR, s)["total"]
    sp = _spall(length=length)
    c = pair_compliances(
        PAIR, s, sp, contact_loss_depth=APPROACH, spall_contact="slices"
    )
    ratio = 1.0 / c["total"] / k_h
    loaded = c["contact_length"] / PAIR.face_width
    # k_pair = k_sec L_e / L, the section weakening costing at most 3 %
    assert np.all(ratio <= loaded * (1 + 1e-12))
    assert np.all(ratio >= 0.97 * loaded)
    # at the footprint's centre the contact line crosses its whole length
    assert ratio.min() == pytest.approx(1.0 - length / PAIR.face_width, abs=0.01)
    # the paper's Hertz-only form loses far less (16 % at most for Table 1)
    paper = 1.0 / pair_compliances(PAIR, s, sp, contact_loss_depth=APPROACH)["total"]
    assert (paper / k_h).min() > 0.84
    # where the contact line is whole the two forms are the same numbers
    whole = c["contact_length"] == PAIR.face_width
    assert whole.sum() > 1000
    assert_array_equal(1.0 / c["total"][whole], paper[whole])


def test_table1_mesh_stiffness_drop_paper_and_slices():
    healthy = mesh_stiffness(PAIR)
    paper = mesh_stiffness(PAIR, Spall.paper())
    slices = mesh_stiffness(
        PAIR, Spall.paper(), spall_contact="slices", contact_loss_depth=APPROACH
    )
    tooth0 = slices.pinion_tooth == 0
    pair_loss = 1 - (slices.pair_stiffness[tooth0] / healthy.pair_stiffness[tooth0])
    # Table 1 covers 16 of the 20 mm face: the pair keeps a fifth of its stiffness
    assert pair_loss.max() == pytest.approx(0.80, abs=0.01)
    assert 1 - (paper.stiffness / healthy.stiffness).min() == pytest.approx(
        0.089, abs=0.002
    )
    assert 1 - (slices.stiffness / healthy.stiffness).min() == pytest.approx(
        0.46, abs=0.01
    )
    # the other teeth are untouched
    assert_array_equal(
        slices.pair_stiffness[~tooth0 & (slices.pinion_tooth >= 0)],
        healthy.pair_stiffness[~tooth0 & (slices.pinion_tooth >= 0)],
    )
    assert slices.mean == pytest.approx(
        mean_mesh_stiffness(
            PAIR,
            Spall.paper(),
            spall_contact="slices",
            contact_loss_depth=APPROACH,
        ),
        rel=1e-15,
    )


def test_mesh_model_slices_enters_the_dynamics_only_through_k_theta():
    kw = dict(speed_rpm=600, duration=0.05, fs=10_000)
    paper = build_model(PAIR, Spall.paper(), **kw)
    slices = build_model(
        PAIR, Spall.paper(), mesh=MeshModel(spall_contact="slices"), **kw
    )
    # the table is the slice form at the run's static approach T_in / (r_bp k_mean)
    t_in = Load().input_torque(600 * 2 * math.pi / 60, PAIR)
    approach = t_in / (PAIR.pinion.base_radius * mean_mesh_stiffness(PAIR))
    assert approach == pytest.approx(16.6e-6, rel=0.01)
    want = mesh_stiffness(
        PAIR, Spall.paper(), spall_contact="slices", contact_loss_depth=approach
    )
    assert_array_equal(slices.ptab[:-1, _k.T_K], want.stiffness)
    assert not np.array_equal(slices.ptab[:, _k.T_K], paper.ptab[:, _k.T_K])
    # healthy: the switch changes nothing at all
    a = simulate(PAIR, None, **kw)
    b = simulate(PAIR, None, mesh=MeshModel(spall_contact="slices"), **kw)
    assert_array_equal(a.ay_p, b.ay_p)
    with pytest.raises(ValueError, match="spall_contact must be one of paper, slices"):
        MeshModel(spall_contact="hertz")
