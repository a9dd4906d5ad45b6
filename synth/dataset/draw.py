"""The runs of a plan: :func:`draw_runs`.

:func:`draw_runs` turns a :class:`~synth.dataset.plan.Plan` and a master seed
into one :class:`~synth.dataset.runspec.RunSpec` per run: every drawn
parameter in SI units, a frozen record whose :func:`dataclasses.asdict` is
the run's label row. The independent runs come first, then the records of the
progressions and of the monitored machines (:mod:`synth.dataset.groups`).

Determinism
-----------
Run ``i`` owns the ``i``-th child of ``numpy.random.SeedSequence(master)``
(``spawn`` by run index): its simulation seed, its manufacturing-error seed
and, for the ``random`` design, its parameter draws come from that child
alone, so the first runs of a larger dataset equal a smaller one with the same
seed. The ``lhs`` and ``sobol`` designs place all independent runs jointly
(their points depend on the number of runs) from a design stream of the
master seed. A progression or machine draws its pair and conditions from its
own stream of the master seed. Nothing depends on how the runs are later
spread over workers.

A drawn spall the physics refuses (:func:`synth.compliance.spall_refusal`) is
drawn again, spall dimensions only, from the run's own redraw stream (a
progression or machine draws itself again from its own stream).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from synth.compliance import spall_refusal
from synth.dataset.assign import (
    SPALL_DIMS,
    assign,
    design_dimensions,
    design_points,
    make_spec,
    run_seeds,
)
from synth.dataset.distributions import plan_error
from synth.dataset.groups import machine_runs, progression_runs
from synth.dataset.runspec import RunSpec, record_fields
from synth.params import GearPair

if TYPE_CHECKING:
    from synth.dataset.plan import Plan

__all__ = ["RunSpec", "draw_runs", "record_fields"]

_REDRAW_STREAM = 0x7FFF_0003
_MAX_REDRAWS = 64


Mapper = Callable[[Callable[[RunSpec], bool], Iterable[RunSpec]], Iterator[bool]]
"""``mapper(fn, specs)`` like the built-in ``map`` (e.g. ``Executor.map``)."""


def draw_runs(
    plan: Plan, seed: int | None = None, *, mapper: Mapper | None = None
) -> list[RunSpec]:
    """Draw every run of a plan.

    Parameters
    ----------
    plan : Plan
        What varies and how.
    seed : int, optional
        Master seed (default ``plan.seed``, or 0 if the plan has none).
    mapper : callable, optional
        ``mapper(fn, specs)``, like the built-in ``map`` (the default), e.g.
        a process pool's ``map``: the physics' acceptance check of the first
        draw of every independent run goes through it, so that those checks
        can run in parallel. The runs do not depend on it.

    Returns
    -------
    list of RunSpec
        ``plan.n_runs`` independent runs, then the progression records
        (progression-major, step-minor), then the monitored machines'
        records (machine-major, healthy records first); ``run_id`` is the
        list index.

    Notes
    -----
    Seeds: ``SeedSequence(seed).spawn(n)[i]`` belongs to run ``i``
    (see the module docstring).

    Examples
    --------
    >>> from synth.dataset import Plan
    >>> runs = draw_runs(Plan(n_runs=4, healthy_fraction=0.5), seed=1)
    >>> [r.run_id for r in runs], sum(r.spalled for r in runs)
    ([0, 1, 2, 3], 2)
    """
    master = plan.seed if seed is None else seed
    master = 0 if master is None else master
    if isinstance(master, bool) or not isinstance(master, int) or master < 0:
        raise ValueError(f"seed must be an integer >= 0, got {master!r}")
    children = np.random.SeedSequence(master).spawn(plan.n_records)
    seeds = [run_seeds(c) for c in children]
    dims = design_dimensions(plan)
    runs = _independent_runs(plan, master, seeds, dims, mapper or map)
    pr = plan.progressions
    if pr is not None:
        prog_dims = [
            d for d in dims if d[0] not in ("healthy", "level", "health_level")
        ]
        for k in range(pr.count):
            first = len(runs)
            records = progression_runs(plan, master, k, first, seeds, prog_dims)
            runs.extend(_checked(plan, records))
    if plan.machines is not None:
        for k in range(plan.machines.count):
            records = machine_runs(plan, master, k, len(runs), seeds, dims)
            runs.extend(_checked(plan, records))
    return runs


def _accepted(pair: GearPair, spec: RunSpec) -> bool:
    return not spec.spalled or spall_refusal(pair, spec.spall()) is None


def _checked(plan: Plan, draws: Any) -> list[RunSpec]:
    """Return the first draw of a group (a generator of tries) that fits."""
    pair = plan.gear_pair()
    bad: list[RunSpec] = []
    for _, records in zip(range(_MAX_REDRAWS), draws, strict=False):
        bad = [r for r in records if not _accepted(pair, r)]
        if not bad:
            return records
    raise _too_many_refusals(pair, bad[0])


def _independent_runs(
    plan: Plan,
    master: int,
    seeds: Sequence[tuple[int, int, np.random.Generator]],
    dims: list[tuple[str, Any]],
    mapper: Mapper,
) -> list[RunSpec]:
    """Draw the ``plan.n_runs`` design points, a refused spall drawn again.

    The first draw of every run is made here, checked through ``mapper`` (all
    at once), and a refused one drawn again here, one check at a time.
    """
    spall_dims = [k for k, (what, _) in enumerate(dims) if what in SPALL_DIMS]
    pair = plan.gear_pair()
    n = plan.n_runs
    u = design_points(plan, master, n, [s[2] for s in seeds[:n]], len(dims))
    first = [
        make_spec(plan, i, seeds[i][0], seeds[i][1], assign(plan, {}, dims, u[i]), None)
        for i in range(n)
    ]
    ok = list(mapper(functools.partial(_accepted, pair), first))
    runs = []
    for i in range(n):
        spec = first[i]
        if not ok[i]:
            # the run's own stream, apart from its noise
            redraw = np.random.default_rng([seeds[i][0], _REDRAW_STREAM])
            point = u[i]
            for _ in range(_MAX_REDRAWS - 1):
                point = point.copy()
                point[spall_dims] = redraw.random(len(spall_dims))
                values = assign(plan, {}, dims, point)
                spec = make_spec(plan, i, seeds[i][0], seeds[i][1], values, None)
                if _accepted(pair, spec):
                    break
            else:
                raise _too_many_refusals(pair, spec)
        runs.append(spec)
    return runs


def _too_many_refusals(pair: GearPair, spec: RunSpec) -> ValueError:
    return plan_error(
        f"{_MAX_REDRAWS} spall draws in a row for run {spec.run_id} cannot be "
        f"simulated (last: {spall_refusal(pair, spec.spall())}); most of the "
        f"plan's spall ranges are refused by the physics, narrow them"
    )
