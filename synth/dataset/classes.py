"""Severity classes of a plan: how many runs each is expected to hold, and the check.

The classes are defined by the removed volume of the spall
(:func:`synth.dataset.plan.severity_class`, the plan's ``[severity]``
bins). :func:`expected_class_counts` counts, before any run is drawn, how many
runs of the plan each class is expected to hold: exactly for progression and
machine records (their sizes are fixed), by the slot probabilities for spall
levels and the sizes between them (the design stratifies that dimension, so a
dataset holds these counts to within a run or two per slot), and from a
fixed 4096-point sample of the size ranges for continuously drawn sizes.
:func:`check_class_balance` refuses a plan whose classes do not hold what its
``[severity] min_runs`` and ``max_ratio`` ask.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from synth.dataset.assign import size_slots
from synth.dataset.distributions import plan_error
from synth.params import max_spall_depth, spall_removed_volume

if TYPE_CHECKING:
    from synth.dataset.plan import Plan

__all__ = ["check_class_balance", "expected_class_counts"]

_BETWEEN_NODES = 2000
_SIZE_SAMPLES = 4096


def _class_of(plan: Plan, volume: float) -> int:
    return plan.severity(volume)


def _spalled_shares(plan: Plan) -> np.ndarray:
    """Share of the spalled independent runs in each spalled class (sums to 1)."""
    n_cls = len(plan.severity_names)
    share = np.zeros(n_cls)
    if plan.spall_levels:
        t = (np.arange(_BETWEEN_NODES) + 0.5) / _BETWEEN_NODES
        for level, bracket, p in size_slots(plan):
            if level >= 0:
                share[_class_of(plan, plan.spall_levels[level].removed_volume) - 1] += p
                continue
            a, b = plan.spall_levels[bracket], plan.spall_levels[bracket + 1]
            for ti in t:
                vol = a.toward(b, float(ti), "geometric").removed_volume
                share[_class_of(plan, vol) - 1] += p / _BETWEEN_NODES
        return share / share.sum()
    u = np.random.default_rng(0).random((_SIZE_SAMPLES, 3))

    def draw(name: str, col: int) -> np.ndarray:
        dist = plan.parameters.get(name)
        if dist is None or not hasattr(dist, "quantile"):
            return np.full(_SIZE_SAMPLES, plan.support(name)[0], dtype=np.float64)
        return np.asarray(dist.quantile(u[:, col]), dtype=np.float64)

    width, length = draw("spall_width", 0), draw("spall_length", 1)
    cap = np.array([max_spall_depth(w) for w in width])
    if "spall_depth_ratio" in plan.parameters:
        depth = draw("spall_depth_ratio", 2) * cap
    else:
        depth = np.minimum(draw("spall_depth", 2), cap)
    for w, ln, h in zip(width, length, depth, strict=True):
        share[_class_of(plan, spall_removed_volume(w, ln, h)) - 1] += 1.0
    return share / share.sum()


def expected_class_counts(plan: Plan) -> dict[str, float]:
    """Return the expected runs per severity class of a plan, healthy first.

    Parameters
    ----------
    plan : Plan

    Returns
    -------
    dict of str to float
        By class name (the label column ``severity_name``), in class order.
    """
    names = ("healthy", *plan.severity_names)
    counts = np.zeros(len(names))
    n = plan.n_runs
    hf = plan.healthy_fraction
    counts[0] += n * hf
    if hf < 1.0 and n:
        counts[1:] += n * (1.0 - hf) * _spalled_shares(plan)
    groups = []
    if plan.progressions is not None:
        pr = plan.progressions
        groups.append((pr.count, [pr.size(k) for k in range(pr.records)]))
    if plan.machines is not None:
        m = plan.machines
        groups.append((m.count, [m.size(k) for k in range(m.records)]))
    for count, sizes in groups:
        for size in sizes:
            vol = math.nan if size is None else size.removed_volume
            counts[_class_of(plan, vol)] += count
    return {name: float(c) for name, c in zip(names, counts, strict=True)}


def check_class_balance(plan: Plan) -> None:
    """Refuse a plan whose expected class counts miss ``min_runs`` or ``max_ratio``.

    Raises
    ------
    ValueError
        One line (``"plan: ..."``) naming the class and its expected count.
    """
    need, ratio = plan.severity_min_runs, plan.severity_max_ratio
    if not need and ratio is None:
        return
    counts = expected_class_counts(plan)
    for name, c in counts.items():
        if c < need:
            raise plan_error(
                f"severity class {name!r} is expected to hold {c:.1f} runs, fewer "
                f"than severity.min_runs = {need}; add runs or move the bins"
            )
    spalled = {k: v for k, v in counts.items() if k != "healthy"}
    if ratio is not None and spalled:
        lo = min(spalled, key=spalled.__getitem__)
        hi = max(spalled, key=spalled.__getitem__)
        if spalled[hi] > ratio * spalled[lo]:
            raise plan_error(
                f"severity classes are unbalanced: {hi!r} expects {spalled[hi]:.1f} "
                f"runs, {spalled[hi] / max(spalled[lo], 1e-12):.2f} times the "
                f"{spalled[lo]:.1f} of {lo!r} (severity.max_ratio = {ratio:g}); "
                f"reweight the levels ([spall_sizes] weights) or move the bins"
            )
