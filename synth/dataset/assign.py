"""From a point of the design to a run: the dimensions, the values, the spall.

:func:`design_dimensions` lists what a plan draws (the healthy/spalled split,
the speed x load cell, the spall size slot, every non-fixed parameter) in a
fixed order; :func:`design_points` places the independent runs in [0, 1)^d;
:func:`assign_dims` turns one point into values; :func:`make_spec` turns the
values into a :class:`~synth.dataset.runspec.RunSpec`, placing the spall on
the flank. :mod:`synth.dataset.draw` (independent runs) and
:mod:`synth.dataset.groups` (progressions, monitored machines) share them.

In a format-2 plan with spall levels the healthy/spalled split and the size
slot are one design dimension (u < healthy_fraction: healthy; above it, the
rest of the interval maps onto the slots), so that a Latin hypercube holds
the slot counts among the spalled runs to within one run; format-1 plans keep
their two dimensions and draw exactly as before.

Spall size slots: with spall levels and ``spall_between = b`` > 0 (format 2)
the size dimension u picks level k with probability (1 - b) w_k / sum(w), or
the bracket between levels k and k + 1 with probability b / (n - 1); inside a
bracket the relative position t of u in its slot sizes the spall
geometrically, ``levels[k].toward(levels[k + 1], t, "geometric")``.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Sequence
from dataclasses import fields
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from synth.dataset.distributions import Choice, Distribution, Fixed
from synth.dataset.parameters import PARAMETERS, SPALL_SIZE_FIELDS
from synth.dataset.runspec import RunSpec
from synth.dataset.sizes import SpallSize
from synth.geometry import active_flank_x
from synth.params import GearPair, max_spall_depth

if TYPE_CHECKING:
    from synth.dataset.plan import Plan

__all__ = [
    "DESIGN_STREAM",
    "SPALL_DIMS",
    "assign",
    "assign_dims",
    "design_dimensions",
    "design_points",
    "make_spec",
    "run_seeds",
    "size_slots",
]

DESIGN_STREAM = 0x7FFF_0002

SPALL_DIMS = (
    "level",
    *SPALL_SIZE_FIELDS,
    "spall_angle",
    "spall_x_start",
    "spall_x_position",
    "spall_tooth",
)
"""Design dimensions drawn again when the physics refuses a run's spall (in a
format-2 plan with levels the size stays, in the joint "health_level"
dimension, and only the place is drawn again)."""


def run_seeds(ss: np.random.SeedSequence) -> tuple[int, int, np.random.Generator]:
    """Split one run's child sequence into its seeds and parameter generator."""
    words = ss.generate_state(3, np.uint64)
    return (
        int(words[0] >> np.uint64(1)),
        int(words[1] >> np.uint64(1)),
        (np.random.default_rng(int(words[2]))),
    )


def design_dimensions(plan: Plan) -> list[tuple[str, Any]]:
    """Design dimensions in a fixed order: (what, distribution-or-count)."""
    dims: list[tuple[str, Any]] = []
    joint = plan.format_version >= 2 and plan.spall_levels
    if 0.0 < plan.healthy_fraction < 1.0 and not joint:
        dims.append(("healthy", None))
    if plan.speed_cells or plan.load_cells:
        dims.append(
            ("cell", max(1, len(plan.speed_cells)) * max(1, len(plan.load_cells)))
        )
    if joint:  # format 2: one dimension, so the spalled runs stratify the sizes
        dims.append(("health_level", len(plan.spall_levels)))
    elif plan.spall_levels:
        dims.append(("level", len(plan.spall_levels)))
    for name, dist in plan.parameters.items():
        if not isinstance(dist, Fixed) and not (
            plan.spall_levels and name in SPALL_SIZE_FIELDS
        ):
            dims.append((name, dist))
    # keep registry order for reproducibility whatever the mapping order
    order = {n: i for i, n in enumerate(PARAMETERS)}
    head = [d for d in dims if d[0] not in order]
    tail = sorted((d for d in dims if d[0] in order), key=lambda d: order[d[0]])
    return head + tail


def design_points(
    plan: Plan, master: int, n: int, rngs: Sequence[np.random.Generator], d: int
) -> NDArray[np.float64]:
    """Points in [0, 1)^d for the ``n`` independent runs."""
    if d == 0 or n == 0:
        return np.zeros((n, d))
    if plan.design == "random":
        return np.stack([rng.random(d) for rng in rngs])
    from scipy.stats import qmc  # imported here: scipy.stats is slow to import

    design_rng = np.random.default_rng(
        np.random.SeedSequence(master, spawn_key=(DESIGN_STREAM,))
    )
    if plan.design == "lhs":
        return qmc.LatinHypercube(d, rng=design_rng).random(n)
    with warnings.catch_warnings():  # balance needs 2^m points; any n is usable
        warnings.simplefilter("ignore", UserWarning)
        return qmc.Sobol(d, rng=design_rng).random(n)


def _value(dist: Distribution, u: float) -> Any:
    if isinstance(dist, Fixed):
        return dist.value
    if isinstance(dist, Choice):
        return dist.values[int(dist.index(np.asarray([u]))[0])]
    return float(dist.quantile(np.asarray(u)))


def size_slots(plan: Plan) -> list[tuple[int, int, float]]:
    """Return the spall size slots: (level k or -1, bracket k or -1, probability)."""
    n = len(plan.spall_levels)
    w = np.asarray(plan.spall_level_weights or [1.0] * n, dtype=np.float64)
    b = plan.spall_between if n > 1 else 0.0
    slots = [(k, -1, float((1.0 - b) * w[k] / w.sum())) for k in range(n)]
    slots += [(-1, k, b / (n - 1)) for k in range(n - 1)] if b > 0 else []
    return slots


def _size_slot(plan: Plan, u: float) -> tuple[int, int, float]:
    """(spall_level, spall_between, t) of a size-dimension value ``u``."""
    n = len(plan.spall_levels)
    if plan.spall_between == 0 and not plan.spall_level_weights:
        return min(int(u * n), n - 1), -1, 0.0  # format 1: uniform over the levels
    slots = size_slots(plan)
    cdf = np.cumsum([p for _, _, p in slots])
    cdf /= cdf[-1]
    i = min(int(np.searchsorted(cdf, u, side="right")), len(slots) - 1)
    lo = cdf[i - 1] if i else 0.0
    t = (u - lo) / (cdf[i] - lo) if cdf[i] > lo else 0.0
    level, bracket, _ = slots[i]
    return level, bracket, float(min(max(t, 0.0), 1.0))


def assign_dims(
    plan: Plan, dims: Sequence[tuple[str, Any]], u: NDArray[np.float64]
) -> dict[str, Any]:
    """Return the values one point ``u`` gives the design dimensions ``dims``."""
    out: dict[str, Any] = {}
    for (what, dist), ui in zip(dims, u, strict=True):
        if what == "healthy":
            out["spalled"] = bool(ui >= plan.healthy_fraction)
        elif what == "cell":
            k = min(int(ui * dist), dist - 1)
            n_load = max(1, len(plan.load_cells))
            si, li = divmod(k, n_load)
            if plan.speed_cells:
                out["speed_rpm"], out["speed_cell"] = plan.speed_cells[si], si
            if plan.load_cells:
                out["load_torque"], out["load_cell"] = plan.load_cells[li], li
        elif what == "level":
            level, bracket, t = _size_slot(plan, float(ui))
            out["spall_level"], out["spall_between"] = level, bracket
            out["spall_between_t"] = t
        elif what == "health_level":
            hf = plan.healthy_fraction
            out["spalled"] = bool(ui >= hf)
            rel = (ui - hf) / (1.0 - hf) if hf < 1.0 and ui >= hf else 0.0
            level, bracket, t = _size_slot(plan, float(min(rel, np.nextafter(1.0, 0))))
            out["spall_level"], out["spall_between"] = level, bracket
            out["spall_between_t"] = t
        else:
            out[what] = _value(dist, float(ui))
    return out


def assign(
    plan: Plan,
    values: dict[str, Any],
    dims: Sequence[tuple[str, Any]],
    u: NDArray[np.float64],
) -> dict[str, Any]:
    """Draw every parameter for one point ``u`` of the design (defaults elsewhere)."""
    out: dict[str, Any] = {name: p.default for name, p in PARAMETERS.items()}
    for name, dist in plan.parameters.items():
        if isinstance(dist, Fixed):
            out[name] = dist.value
    out.update(assign_dims(plan, dims, u))
    out.update(values)
    return out


_SPEC_OWN = (
    "run_id",
    "seed",
    "pair_seed",
    "duration",
    "fs",
    "spalled",
    "pair",
    "sensor_unit",
)


@functools.lru_cache(maxsize=4)
def _flank(pair: GearPair) -> tuple[float, float]:
    return active_flank_x(pair)


def spall_x_start(plan: Plan, position: float, width: float, angle: float) -> float:
    """x_start [m] of a chord at ``position`` in [0, 1] of the flank's free room."""
    x_lo, x_hi = _flank(plan.gear_pair())
    return x_lo + position * (x_hi - x_lo - width * math.cos(angle))


def _size(plan: Plan, v: dict[str, Any]) -> tuple[SpallSize | None, int, int]:
    """Return the size a run's values give: a level, between two, or drawn."""
    level, bracket = int(v.get("spall_level", -1)), int(v.get("spall_between", -1))
    if not plan.spall_levels:
        return None, -1, -1
    if bracket >= 0:
        a, b = plan.spall_levels[bracket], plan.spall_levels[bracket + 1]
        return a.toward(b, v["spall_between_t"], "geometric"), -1, bracket
    return plan.spall_levels[level], level, -1


def make_spec(
    plan: Plan,
    run_id: int,
    seed: int,
    pair_seed: int,
    v: dict[str, Any],
    size: SpallSize | None,
) -> RunSpec:
    """Return the run of a set of values (``size``: a progression/machine record)."""
    spalled = bool(v.get("spalled", plan.healthy_fraction < 1.0))
    kw = {
        f.name: v[f.name]
        for f in fields(RunSpec)
        if f.name in v
        and f.name not in _SPEC_OWN
        and (not f.name.startswith("spall_") or f.name == "spall_contact")
    }
    if kw["speed_profile"] == "constant":
        kw["speed_variation"] = 0.0  # the label says what was simulated
    kw.update(
        run_id=run_id,
        seed=seed,
        pair_seed=pair_seed,
        duration=plan.duration,
        fs=plan.fs,
        pair=plan.pair,
        sensor_unit=plan.sensor_unit,
    )
    if not spalled:
        return RunSpec(spalled=False, **kw)
    level = bracket = -1
    if size is None:
        size, level, bracket = _size(plan, v)
    if size is not None:
        width, length, depth = size.width, size.length, size.depth
    else:  # drawn: the depth as given, or as a ratio of the deepest describable
        width, length = v["spall_width"], v["spall_length"]
        h = (
            v["spall_depth_ratio"] * max_spall_depth(width)
            if "spall_depth_ratio" in plan.parameters
            else v["spall_depth"]
        )
        depth = min(h, max_spall_depth(width))
    position, x_start = math.nan, v["spall_x_start"]
    if "spall_x_position" in plan.parameters:
        position = float(v["spall_x_position"])
        x_start = spall_x_start(plan, position, width, v["spall_angle"])
    return RunSpec(
        spalled=True,
        spall_width=width,
        spall_length=length,
        spall_depth=depth,
        spall_angle=v["spall_angle"],
        spall_x_start=x_start,
        spall_x_position=position,
        spall_tooth=int(v["spall_tooth"]),
        spall_level=level,
        spall_between=bracket,
        **kw,
    )
