"""Whether the physics can simulate everything a plan can draw.

:func:`check_feasible` refuses a plan, before any run is drawn, when an
extreme of its ranges would be refused by the physics: a spall that Eqs. 4-6
cannot describe (depth over half the width), that does not fit the flank, or
that :func:`synth.compliance.spall_refusal` refuses at a corner of the size x
position ranges; a load torque the teeth cannot carry
(:meth:`synth.dynamics.Load.overload`); a transfer-path resonance the sensor
model cannot filter. Draws inside the ranges are checked again one by one by
:func:`synth.dataset.draw.draw_runs`.
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING

from synth.compliance import spall_refusal
from synth.dataset.distributions import plan_error, show
from synth.dataset.parameters import MM, PARAMETERS
from synth.dynamics.config import Load
from synth.geometry import active_flank_x
from synth.params import GearPair, max_spall_depth, spall_depth_fits

if TYPE_CHECKING:
    from synth.dataset.plan import Plan

__all__ = ["check_feasible"]


def check_feasible(plan: Plan) -> None:
    """Raise a one-line ``ValueError`` (``"plan: ..."``) for what cannot be simulated.

    Parameters
    ----------
    plan : Plan
        A plan whose own fields are valid.
    """
    _check_sensor(plan)
    _check_capacity(plan)
    _check_spall_fit(plan)


def _check_sensor(plan: Plan) -> None:
    # The sensor filters at the simulator's rate (the physics: many times
    # fs_hz; the toy simulator: 4 x) and needs the resonance below 0.45 x
    # that rate; below fs_hz it is always so, and a resonance above the
    # sampling rate leaves nothing in the record but a flat skirt.
    _, f_hi = plan.support("resonance_frequency")
    if f_hi >= plan.fs:
        raise plan_error(
            f"sensor.resonance_hz up to {show(f_hi)} is not below fs_hz = "
            f"{show(plan.fs)} Hz: the transfer-path resonance must lie below "
            f"the sampling rate; lower it or raise fs_hz"
        )


def _check_capacity(plan: Plan) -> None:
    # the heaviest load the plan can draw must be one the teeth carry
    # (synth.dynamics.Load.overload: Lewis bending at the tooth root)
    if plan.load_cells:
        key, t_hi = "cells.load_torque_nm", max(plan.load_cells)
    else:
        key, t_hi = PARAMETERS["load_torque"].key, plan.support("load_torque")[1]
    speeds = plan.speed_cells or plan.support("speed_rpm")
    why = Load(gear_torque=t_hi).overload(
        plan.gear_pair(), min(speeds) * 2 * math.pi / 60.0
    )
    if why is not None:
        raise plan_error(
            f"{key} up to {show(t_hi)} N m on the gear is {why}; lower the load"
        )


def _check_spall_fit(plan: Plan) -> None:
    if plan.n_spallable == 0:
        return
    pair = plan.gear_pair()
    x_lo, x_hi = active_flank_x(pair)
    x0_lo, x0_hi = plan.support("spall_x_start")
    a_lo, _ = plan.support("spall_angle")
    _, t_hi = plan.support("spall_tooth")
    if t_hi >= pair.z_pinion:
        raise plan_error(
            f"spall.tooth {t_hi} does not exist: the pinion has "
            f"{pair.z_pinion} teeth (0..{pair.z_pinion - 1})"
        )
    # the widest and longest spall of each kind the plan can draw
    sizes = [(lv.width, lv.length, "spall level") for lv in plan.spall_levels]
    for group, what in (
        (plan.progressions, "progressions"),
        (plan.machines, "machines"),
    ):
        if group is not None:
            sizes.append((group.end.width, group.end.length, f"{what}.end"))
    if not plan.spall_levels and plan.n_runs > 0 and plan.healthy_fraction < 1.0:
        w_lo, w_hi = plan.support("spall_width")
        _, l_hi = plan.support("spall_length")
        if "spall_depth_ratio" not in plan.parameters:
            _, h_hi = plan.support("spall_depth")
            if not spall_depth_fits(w_lo, h_hi):
                raise plan_error(
                    f"spall.depth_mm up to {h_hi / MM:.6g} exceeds half of the "
                    f"narrowest spall.width_mm {w_lo / MM:.6g}: such a spall "
                    f"cannot be described (depth <= width/2); lower the depth, or "
                    f"give spall.depth_ratio instead"
                )
        sizes.append((w_hi, l_hi, "spall"))
    for w_hi, l_hi, what in sizes:
        if l_hi > pair.face_width * (1 + 1e-12):
            raise plan_error(
                f"{what} length {l_hi / MM:.6g} mm exceeds the face width "
                f"{pair.face_width / MM:.6g} mm"
            )
        if "spall_x_position" in plan.parameters:
            # placed in the room the flank leaves: it fits if the chord does
            if w_hi * math.cos(a_lo) > x_hi - x_lo + 1e-12:
                raise plan_error(
                    f"{what} of width {w_hi / MM:.6g} mm at spall.angle_deg "
                    f"{math.degrees(a_lo):.6g} spans more than the active flank "
                    f"(x = {x_lo / MM:.5g}..{x_hi / MM:.5g} mm); narrow it or "
                    f"raise the angle"
                )
            continue
        x_end = x0_hi + w_hi * math.cos(a_lo)
        if x0_lo < x_lo - 1e-12 or x_end > x_hi + 1e-12:
            raise plan_error(
                f"{what} cannot fit the active flank: x_start {x0_lo / MM:.6g}.."
                f"{x0_hi / MM:.6g} mm with width up to {w_hi / MM:.6g} mm "
                f"reaches x = {x_end / MM:.6g} mm, but the active flank spans "
                f"x = {x_lo / MM:.5g}..{x_hi / MM:.5g} mm"
            )
    _check_spall_corners(plan, pair)


def _corner_sizes(plan: Plan) -> list[tuple[float, float, float, str]]:
    """(width, length, depth, what) of the extreme spall sizes of the plan."""
    out = [(lv.width, lv.length, lv.depth, "spall level") for lv in plan.spall_levels]
    for group, name in (
        (plan.progressions, "progressions"),
        (plan.machines, "machines"),
    ):
        if group is not None:
            for s, what in ((group.start, f"{name}.start"), (group.end, f"{name}.end")):
                out.append((s.width, s.length, s.depth, what))
    if not plan.spall_levels and plan.n_runs > 0 and plan.healthy_fraction < 1.0:
        _, l_hi = plan.support("spall_length")  # longer only leaves less face
        for w in sorted(set(plan.support("spall_width"))):
            if "spall_depth_ratio" in plan.parameters:
                depths = [
                    r * max_spall_depth(w) for r in plan.support("spall_depth_ratio")
                ]
            else:
                depths = [
                    min(h, max_spall_depth(w)) for h in plan.support("spall_depth")
                ]
            out += [(w, l_hi, h, "spall") for h in sorted(set(depths))]
    return out


def _check_spall_corners(plan: Plan, pair: GearPair) -> None:
    """Refuse the plan unless the physics accepts its extreme spalls.

    :func:`synth.compliance.spall_refusal` (root fillet, the whole face
    width opened, ...) on every corner of the size x position ranges;
    draws inside the ranges are checked again one by one in
    :func:`synth.dataset.draw.draw_runs`.
    """
    angles = sorted(set(plan.support("spall_angle")))
    tooth = int(plan.support("spall_tooth")[1])
    for w, length, h, what in _corner_sizes(plan):
        for x0, a in _corner_positions(plan, pair, w, angles):
            reason = spall_refusal(
                pair,
                dict(
                    width=w,
                    length=length,
                    depth=h,
                    angle=a,
                    x_start=x0,
                    tooth=tooth,
                ),
            )
            if reason is not None:
                raise plan_error(
                    f"{what} {w / MM:.6g} x {length / MM:.6g} x {h / MM:.6g} "
                    f"mm at x_start {x0 / MM:.6g} mm, spall.angle_deg "
                    f"{math.degrees(a):.6g} (an extreme of the plan's ranges) "
                    f"cannot be simulated: {reason}; narrow the spall ranges"
                )


def _corner_positions(
    plan: Plan, pair: GearPair, width: float, angles: list[float]
) -> list[tuple[float, float]]:
    """(x_start, angle) at the extremes of the plan's spall position ranges."""
    if "spall_x_position" not in plan.parameters:
        xs = sorted(set(plan.support("spall_x_start")))
        return list(itertools.product(xs, angles))
    x_lo, x_hi = active_flank_x(pair)
    out = []
    for u, a in itertools.product(
        sorted(set(plan.support("spall_x_position"))), angles
    ):
        out.append((x_lo + u * (x_hi - x_lo - width * math.cos(a)), a))
    return out
