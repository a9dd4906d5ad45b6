"""Records that share one gear pair: progressions and monitored machines.

A group is one machine: every record shares its ``pair_seed`` (the
manufacturing-error pattern) and its ``machine_id`` (the run id of its first
record). A progression (:class:`~synth.dataset.sizes.Progressions`) draws
everything once, the operating condition too, and only the spall grows; a
monitored machine (:class:`~synth.dataset.machines.Machines`) draws the pair,
its mounting, sensor path and spall position once, and the operating point
and noise level of every record afresh (:data:`~synth.dataset.machines.RECORD_FIELDS`).

Both are generators of tries: each ``next`` draws the whole group again from
the group's own stream of the master seed, so :func:`synth.dataset.draw.draw_runs`
can ask for another draw when the physics refuses one of its spalls.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from synth.dataset.assign import (
    assign,
    assign_dims,
    design_points,
    make_spec,
    run_seeds,
)
from synth.dataset.machines import RECORD_FIELDS
from synth.dataset.runspec import RunSpec

if TYPE_CHECKING:
    from synth.dataset.plan import Plan

__all__ = [
    "machine_design",
    "machine_dimensions",
    "machine_runs",
    "progression_runs",
]

_PROGRESSION_STREAM = 0x7FFF_0001
_MACHINE_STREAM = 0x7FFF_0004

Seeds = Sequence[tuple[int, int, np.random.Generator]]


def progression_runs(
    plan: Plan,
    master: int,
    k: int,
    first: int,
    seeds: Seeds,
    dims: list[tuple[str, Any]],
) -> Iterator[list[RunSpec]]:
    """Draws of progression ``k`` (run ids from ``first``): one pair, one condition."""
    pr = plan.progressions
    assert pr is not None
    pss = np.random.SeedSequence(master, spawn_key=(_PROGRESSION_STREAM, k))
    _, pair_seed, prng = run_seeds(pss)
    group = {"progression": k, "machine_id": first, "machine_kind": "progression"}
    while True:
        v = assign(plan, group, dims, prng.random(len(dims)))
        records = []
        for step in range(pr.records):
            size = pr.size(step)
            vals = {
                **v,
                "spalled": size is not None,
                "progression_step": step,
                "machine_record": step,
            }
            run = first + step
            records.append(make_spec(plan, run, seeds[run][0], pair_seed, vals, size))
        yield records


def _cells(plan: Plan, n: int, rng: np.random.Generator) -> list[dict[str, Any]]:
    """Cells of ``n`` records: the speeds in turn (shuffled), loads drawn."""
    if not (plan.speed_cells or plan.load_cells):
        return [{} for _ in range(n)]
    n_speed = max(1, len(plan.speed_cells))
    speeds = rng.permutation(np.resize(rng.permutation(n_speed), n))
    loads = rng.integers(0, max(1, len(plan.load_cells)), size=n)
    out = []
    for si, li in zip(speeds.tolist(), loads.tolist(), strict=True):
        cell: dict[str, Any] = {}
        if plan.speed_cells:
            cell.update(speed_rpm=plan.speed_cells[si], speed_cell=si)
        if plan.load_cells:
            cell.update(load_torque=plan.load_cells[li], load_cell=li)
        out.append(cell)
    return out


def machine_dimensions(dims: Sequence[tuple[str, Any]]) -> list[tuple[str, Any]]:
    """Return the design dimensions a monitored machine draws once (not per record)."""
    skip = ("healthy", "level", "health_level", "cell", *RECORD_FIELDS)
    return [d for d in dims if d[0] not in skip]


def machine_design(plan: Plan, master: int, d: int) -> np.ndarray:
    """Return points in [0, 1)^d for the machines' own parameters, one per machine.

    The plan's design (Latin hypercube, Sobol', or independent draws) over
    the machines, from a stream of the master seed apart from the runs'.
    """
    machines = plan.machines
    assert machines is not None
    rngs = [
        np.random.default_rng(
            np.random.SeedSequence(master, spawn_key=(_MACHINE_STREAM, k, 1))
        )
        for k in range(machines.count)
    ]
    seed = int(
        np.random.SeedSequence(master, spawn_key=(_MACHINE_STREAM,)).generate_state(1)[
            0
        ]
    )
    return design_points(plan, seed, machines.count, rngs, d)


def machine_runs(
    plan: Plan,
    master: int,
    k: int,
    first: int,
    seeds: Seeds,
    dims: list[tuple[str, Any]],
) -> Iterator[list[RunSpec]]:
    """Draws of monitored machine ``k`` (run ids from ``first``).

    The machines' own parameters fill a design of their own across the
    machines (:func:`machine_design`), so that, say, the two contact models
    are split evenly between them; a redraw takes a fresh point from the
    machine's stream.
    """
    machines = plan.machines
    assert machines is not None
    pss = np.random.SeedSequence(master, spawn_key=(_MACHINE_STREAM, k))
    _, pair_seed, prng = run_seeds(pss)
    own = machine_dimensions(dims)
    per_record = [d for d in dims if d[0] in RECORD_FIELDS]
    group = {"machine_id": first, "machine_kind": "monitored"}
    n_h, n_s = machines.healthy_records, machines.spalled_records
    point = machine_design(plan, master, len(own))[k]
    while True:
        v = assign(plan, group, own, point)
        point = prng.random(len(own))
        cells = _cells(plan, n_h, prng) + _cells(plan, n_s, prng)
        records = []
        for r in range(machines.records):
            size = machines.size(r)
            vals = {
                **v,
                **assign_dims(plan, per_record, prng.random(len(per_record))),
                **cells[r],
                "spalled": size is not None,
                "machine_record": r,
            }
            run = first + r
            records.append(make_spec(plan, run, seeds[run][0], pair_seed, vals, size))
        yield records
