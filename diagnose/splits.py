"""Run-level train / validation / test splits of a gearspall dataset.

The evaluation protocol of the models: a split never shares a run between
train, validation and test, never puts runs whose signals are missing into
any set, keeps every **machine** on one side (the records of a progression
or a monitored machine share one gear pair: ``machine_id`` in the labels; an
independent run is a machine of its own), and can hold out whole
conditions, so that a test measures generalisation rather than memory:

``by="run"``
    random runs (whole machines);
``by="machine"``
    a random ``test`` fraction of the machines of each kind (monitored,
    progression, independent run) is held out whole: machines unseen in
    training;
``by="speed"``
    every run on the held-out speed cells of the plan;
``by="cell"``
    every run on the held-out (speed, load) cells;
``by="spall_size"``
    every spalled independent run on the held-out spall levels, plus a
    random fraction of the healthy independent runs.

Each held-out run is labelled *interpolation* when its held-out value lies
strictly inside the range the training runs span (for cells: inside their
convex hull) and *extrapolation* otherwise; report a metric per group.

Machines whose records span several conditions (monitored machines) cannot
follow a held-out cell record by record. With ``by="speed"`` or ``"cell"``
a random ``test`` fraction of them is held out whole: their records on the
held-out cells are grouped as interpolation / extrapolation like the others,
their records on training cells form the group ``"machine_context"`` (the
test machine's own history, e.g. its healthy baseline), and the training
machines' records on held-out cells are left out, so no training run sits on
a held-out cell. With ``by="spall_size"`` the machines and the sizes drawn
between a held-out level and its neighbours are left out.

The plan is read from the dataset's manifest with
:meth:`synth.dataset.Plan.from_dict`, the one parser of the plan format.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from synth.dataset import Dataset, Plan

__all__ = ["SPLITS", "Split", "split"]

SPLITS = ("run", "machine", "speed", "cell", "spall_size")
"""The ways of splitting, the values of ``split(..., by=)``."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Split:
    """Run ids of a train / validation / test split (disjoint, sorted).

    Parameters
    ----------
    train, validation, test : ndarray of int
        Run ids [-].
    by : str
        How the split was made (one of :data:`SPLITS`).
    held_out : tuple
        What the test set holds out (speed cells in rpm, (rpm, N m) cells,
        spall-level indices), empty for a random split.
    test_groups : mapping of str to ndarray of int
        The test runs by kind of generalisation, each sorted:
        ``"interpolation"`` (held-out values inside the range the training
        runs span), ``"extrapolation"`` (outside it) and, for
        ``by="spall_size"``, ``"healthy"``; empty for a random split. Report
        a metric per group.
    """

    train: NDArray[np.int64]
    validation: NDArray[np.int64]
    test: NDArray[np.int64]
    by: str
    held_out: tuple[Any, ...] = ()
    test_groups: Mapping[str, NDArray[np.int64]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        sets = [
            set(self.train.tolist()),
            set(self.validation.tolist()),
            set(self.test.tolist()),
        ]
        if sets[0] & sets[1] or sets[0] & sets[2] or sets[1] & sets[2]:
            raise ValueError("train, validation and test must not share runs")
        grouped = [set(np.asarray(g).tolist()) for g in self.test_groups.values()]
        if grouped and set().union(*grouped) != sets[2]:
            raise ValueError("the test groups must cover exactly the test runs")


@dataclass(frozen=True, slots=True)
class _HeldOut:
    """The test side of a split: its runs, what they hold out, their groups."""

    test: NDArray[np.int64]
    rest: pd.DataFrame
    held: tuple[Any, ...]
    groups: dict[str, NDArray[np.int64]]


def split(
    dataset: Dataset,
    by: str = "run",
    *,
    test: float = 0.2,
    validation: float = 0.2,
    held_out: Sequence[Any] | None = None,
    test_cells: Sequence[tuple[float, float]] | None = None,
    seed: int = 0,
) -> Split:
    """Run-level train / validation / test split of a dataset.

    Parameters
    ----------
    dataset : synth.dataset.Dataset
        An open dataset (:func:`synth.dataset.open_dataset`).
    by : {"run", "machine", "speed", "cell", "spall_size"}
        ``run``: random by run (whole machines). ``machine``: a ``test``
        fraction of the machines of each kind held out whole. ``speed``:
        the test set is every run on the held-out speed cells. ``cell``:
        every run on the held-out speed x load cells. ``spall_size``: the
        test set is every spalled independent run on the held-out spall
        levels, plus a random ``test`` fraction of the healthy ones.
    test : float, default 0.2
        Test fraction for random assignment [-]: of the runs (``run``), of
        the machines of each kind (``machine``), of the monitored machines
        held out whole (``speed``, ``cell``; see the module docstring), of
        the healthy runs (``spall_size``).
    validation : float, default 0.2
        Fraction of the remaining (training) runs set aside for
        validation [-]; validation never touches the test runs.
    held_out : sequence, optional
        Speed cells [rpm] (``by="speed"``) or spall-level indices
        (``by="spall_size"``). Default: the largest (extrapolation) and,
        with three or more, the middle one (interpolation); spall levels
        are ordered by removed volume.
    test_cells : sequence of (rpm, N m), optional
        The speed x load cells to hold out (``by="cell"``; same as
        ``held_out``). Default: the cell of the highest speed and load
        (extrapolation) and, with three or more speeds and loads, the
        middle one (interpolation).
    seed : int, default 0
        Seed of the random assignments.

    Returns
    -------
    Split

    Notes
    -----
    Only runs with status ``ok`` take part (:meth:`Dataset.usable`). The
    records of one machine (``machine_id``: a progression, a monitored
    machine) share a gear pair and stay in the same part; datasets without
    the column group progressions as before. With ``by="spall_size"`` the
    records of multi-record machines are left out (their sizes grow through
    the levels), and so are sizes drawn between a held-out level and its
    neighbours. ``test_groups`` may also hold ``"machine_context"``
    (``speed``, ``cell``) or one group per machine kind (``machine``).
    """
    for name, v in (("test", test), ("validation", validation)):
        if not 0 <= v < 1:
            raise ValueError(f"{name} fraction must be in [0, 1), got {v!r}")
    lab = dataset.usable()
    rng = np.random.default_rng(seed)
    if by not in SPLITS:
        raise ValueError(
            f"by must be one of {', '.join(repr(b) for b in SPLITS)}, got {by!r}"
        )
    lab = lab.assign(_machine=_machine_ids(lab))
    if by == "run":
        test_ids, rest = _random_part(lab, test, rng)
        side = _HeldOut(test_ids, rest, (), {})
    elif by == "machine":
        side = _by_machine(lab, test, rng)
    elif by == "speed":
        side = _by_speed(lab, Plan.from_dict(dataset.manifest["plan"]), held_out)
        side = _whole_machines(lab, side, test, rng)
    elif by == "cell":
        plan = Plan.from_dict(dataset.manifest["plan"])
        side = _by_cell(lab, plan, held_out, test_cells)
        side = _whole_machines(lab, side, test, rng)
    else:
        plan = Plan.from_dict(dataset.manifest["plan"])
        side = _by_spall_size(lab, plan, held_out, test, rng)
    val_ids, train = _random_part(side.rest, validation, rng)
    out = Split(
        train=np.sort(train.index.to_numpy(np.int64)),
        validation=np.sort(val_ids.astype(np.int64)),
        test=np.sort(np.asarray(side.test, dtype=np.int64)),
        by=by,
        held_out=side.held,
        test_groups=side.groups,
    )
    _check_machines_apart(lab, out)
    return out


def _machine_ids(lab: pd.DataFrame) -> NDArray[np.int64]:
    """Return the machine of every run (older datasets: progressions, else run)."""
    if "machine_id" in lab:
        return lab["machine_id"].to_numpy(np.int64)
    prog = lab["progression"].to_numpy(np.int64)
    return np.where(prog >= 0, -1 - prog, lab.index.to_numpy(np.int64))


def _check_machines_apart(lab: pd.DataFrame, out: Split) -> None:
    """Refuse (as a bug) a split that puts one machine on two sides."""
    machine = lab["_machine"]
    parts = [set(machine.loc[ids].tolist()) for ids in (out.train, out.validation)]
    parts.append(set(machine.loc[out.test].tolist()))
    if parts[0] & parts[1] or parts[0] & parts[2] or parts[1] & parts[2]:
        raise RuntimeError("internal error: a machine straddles the split")


def _pick_machines(
    machines: Sequence[int], fraction: float, rng: np.random.Generator
) -> list[int]:
    """Pick a random ``fraction`` of machines (>= 1, never all, of two or more)."""
    ids = sorted(set(machines))
    if fraction == 0 or len(ids) < 2:
        return []
    k = min(len(ids) - 1, max(1, round(fraction * len(ids))))
    return [int(m) for m in rng.permutation(ids)[:k]]


def _by_machine(lab: pd.DataFrame, test: float, rng: np.random.Generator) -> _HeldOut:
    kinds = (
        lab["machine_kind"]
        if "machine_kind" in lab
        else pd.Series(
            np.where(lab["progression"] >= 0, "progression", "run"), index=lab.index
        )
    )
    chosen: list[int] = []
    groups: dict[str, NDArray[np.int64]] = {}
    for kind in sorted(set(kinds)):
        picked = _pick_machines(lab.loc[kinds == kind, "_machine"].tolist(), test, rng)
        chosen += picked
        ids = lab.index[(kinds == kind) & lab["_machine"].isin(picked)]
        if len(ids):
            groups[kind] = np.sort(ids.to_numpy(np.int64))
    mask = lab["_machine"].isin(chosen).to_numpy()
    multi = [m for m in chosen if (lab["_machine"] == m).sum() > 1]
    return _HeldOut(
        lab.index[mask].to_numpy(), lab[~mask], tuple(sorted(multi)), groups
    )


def _whole_machines(
    lab: pd.DataFrame, side: _HeldOut, test: float, rng: np.random.Generator
) -> _HeldOut:
    """Keep machines whose records straddle a held-out condition on one side."""
    on = lab.index.isin(side.test)
    machine = lab["_machine"]
    straddle = sorted(set(machine[on]) & set(machine[~on]))
    if not straddle:
        return side
    to_test = set(_pick_machines(straddle, test, rng))
    spread = machine.isin(straddle).to_numpy()
    test_m = machine.isin(to_test).to_numpy()
    keep = (~spread & on) | test_m  # held-out runs of whole machines, test machines
    context = test_m & ~on
    groups = {
        k: np.setdiff1d(v, lab.index[spread & ~test_m]) for k, v in side.groups.items()
    }
    groups["machine_context"] = np.sort(lab.index[context].to_numpy(np.int64))
    rest = lab[~on & ~test_m]  # the training machines' held-out runs are left out
    return _HeldOut(lab.index[keep].to_numpy(), rest, side.held, groups)


def _by_speed(
    lab: pd.DataFrame, plan: Plan, held_out: Sequence[Any] | None
) -> _HeldOut:
    cells = list(plan.speed_cells)
    if not cells:
        raise ValueError(
            "the dataset has no speed cells: lay [cells] speed_rpm "
            "in the plan to hold out whole speeds"
        )
    order = sorted(range(len(cells)), key=lambda k: cells[k])
    chosen = _held_out(order, held_out, cells, "speed cell (rpm)", by_value=True)
    mask = lab["speed_cell"].isin(chosen).to_numpy()
    train_v = [cells[k] for k in range(len(cells)) if k not in chosen]
    groups = _grouped(
        lab[mask], "speed_cell", {k: _inside_1d(cells[k], train_v) for k in chosen}
    )
    return _HeldOut(
        lab.index[mask].to_numpy(), lab[~mask], tuple(cells[k] for k in chosen), groups
    )


def _default_cells(
    grid: list[tuple[float, float]], speeds: list[float], loads: list[float]
) -> list[int]:
    """Choose the highest-speed, highest-load corner (and a 3 x 3 grid's middle)."""
    chosen = [grid.index((max(speeds), max(loads)))]
    if len(speeds) >= 3 and len(loads) >= 3:
        mid = (sorted(speeds)[len(speeds) // 2], sorted(loads)[len(loads) // 2])
        chosen.append(grid.index(mid))
    return sorted(set(chosen))


def _given_cells(
    grid: list[tuple[float, float]],
    given: Sequence[Any],
    speeds: list[float],
    loads: list[float],
) -> list[int]:
    """Return the indices into ``grid`` of the given (rpm, N m) cells."""
    chosen = []
    for c in given:
        ok = isinstance(c, Sequence) and len(c) == 2
        k = [
            i
            for i, (sp, ld) in enumerate(grid)
            if ok and math.isclose(sp, c[0]) and math.isclose(ld, c[1])
        ]
        if not k:
            raise ValueError(
                f"{c!r} is not a (speed rpm, load N m) cell of the "
                f"dataset (speeds {speeds}, loads {loads})"
            )
        chosen.extend(k)
    chosen = sorted(set(chosen))
    if len(chosen) == len(grid):
        raise ValueError("holding out every cell leaves nothing to train on")
    return chosen


def _by_cell(
    lab: pd.DataFrame,
    plan: Plan,
    held_out: Sequence[Any] | None,
    test_cells: Sequence[tuple[float, float]] | None,
) -> _HeldOut:
    speeds, loads = list(plan.speed_cells), list(plan.load_cells)
    if not speeds or not loads:
        raise ValueError(
            "the dataset has no speed x load grid: lay [cells] speed_rpm "
            "and load_torque_nm in the plan to hold out whole cells"
        )
    grid = [(sp, ld) for sp in speeds for ld in loads]
    if test_cells is not None and held_out is not None:
        raise ValueError("give test_cells or held_out, not both")
    given = test_cells if test_cells is not None else held_out
    if given is None:
        chosen = _default_cells(grid, speeds, loads)
    else:
        chosen = _given_cells(grid, given, speeds, loads)
    n_load = len(loads)
    cell = (lab["speed_cell"] * n_load + lab["load_cell"]).where(
        (lab["speed_cell"] >= 0) & (lab["load_cell"] >= 0), -1
    )
    mask = cell.isin(chosen).to_numpy()
    train_c = [grid[k] for k in range(len(grid)) if k not in chosen]
    groups = _grouped(
        lab[mask].assign(_cell=cell[mask]),
        "_cell",
        {k: _inside_hull(grid[k], train_c) for k in chosen},
    )
    return _HeldOut(
        lab.index[mask].to_numpy(), lab[~mask], tuple(grid[k] for k in chosen), groups
    )


def _by_spall_size(
    lab: pd.DataFrame,
    plan: Plan,
    held_out: Sequence[Any] | None,
    test: float,
    rng: np.random.Generator,
) -> _HeldOut:
    levels = plan.spall_levels
    if not levels:
        raise ValueError(
            "the dataset has no spall levels: lay [[spall_levels]] "
            "in the plan to hold out whole sizes"
        )
    vol = [lv.removed_volume for lv in levels]
    order = sorted(range(len(levels)), key=lambda k: vol[k])
    chosen = _held_out(
        order, held_out, list(range(len(levels))), "spall level", by_value=False
    )
    single = (
        lab["machine_kind"] == "run"
        if "machine_kind" in lab
        else lab["progression"] < 0
    )
    lab = lab[single]
    if "spall_between" in lab:  # sizes next to a held-out level: neither side
        k = lab["spall_between"]
        near = (k >= 0) & (k.isin(chosen) | (k + 1).isin(chosen))
        lab = lab[~near]
    spalled = lab["spalled"].to_numpy(bool)
    on_held = lab["spall_level"].isin(chosen).to_numpy()
    healthy_test, healthy_rest = _random_part(lab[~spalled], test, rng)
    test_ids = np.concatenate([lab.index[spalled & on_held].to_numpy(), healthy_test])
    rest = pd.concat([lab[spalled & ~on_held], healthy_rest])
    train_v = [vol[k] for k in range(len(levels)) if k not in chosen]
    groups = _grouped(
        lab[spalled & on_held],
        "spall_level",
        {k: _inside_1d(vol[k], train_v) for k in chosen},
    )
    groups["healthy"] = np.sort(np.asarray(healthy_test, dtype=np.int64))
    return _HeldOut(test_ids, rest, tuple(chosen), groups)


def _inside_1d(value: float, train: Sequence[float]) -> bool:
    """Whether ``value`` lies strictly inside the range of ``train``."""
    return bool(train) and min(train) < value < max(train)


def _inside_hull(
    cell: tuple[float, float], train: Sequence[tuple[float, float]]
) -> bool:
    """Whether a (speed, load) cell lies in the convex hull of the training cells.

    Each axis is scaled to [0, 1] over the grid first; a cell on the hull's
    boundary counts as inside, unless it is an extreme of an axis (outside
    the training range there).
    """
    pts = np.asarray(train, dtype=np.float64)
    if pts.size == 0:
        return False
    c = np.asarray(cell, dtype=np.float64)
    if not all(pts[:, i].min() <= c[i] <= pts[:, i].max() for i in range(2)):
        return False
    lo, span = pts.min(axis=0), np.ptp(pts, axis=0)
    span[span == 0] = 1.0
    q = (pts - lo) / span
    x = (c - lo) / span
    from scipy.optimize import linprog

    # x is a convex combination of the training cells: feasible LP
    n = len(q)
    res = linprog(
        np.zeros(n),
        A_eq=np.vstack([q.T, np.ones(n)]),
        b_eq=np.append(x, 1.0),
        bounds=[(0, None)] * n,
        method="highs",
    )
    return bool(res.status == 0)


def _grouped(
    lab: pd.DataFrame, column: str, inside: Mapping[int, bool]
) -> dict[str, NDArray[np.int64]]:
    """Held-out runs by interpolation / extrapolation of their held value."""
    keys = lab[column].to_numpy()
    ids = lab.index.to_numpy(np.int64)
    interp = np.isin(keys, [k for k, v in inside.items() if v])
    return {
        "interpolation": np.sort(ids[interp]),
        "extrapolation": np.sort(ids[~interp]),
    }


def _held_out(
    order: list[int],
    held_out: Sequence[Any] | None,
    values: list[Any],
    what: str,
    *,
    by_value: bool,
) -> list[int]:
    """Choose the indices to hold out: as given (value or index), or the default."""
    if held_out is None:
        chosen = [order[-1]] + (
            [order[(len(order) - 1) // 2]] if len(order) >= 3 else []
        )
        return sorted(set(chosen))
    out = []
    for v in held_out:
        if by_value:
            matches = [k for k, c in enumerate(values) if math.isclose(c, v)]
        else:
            matches = [v] if isinstance(v, int) and 0 <= v < len(values) else []
        if not matches:
            raise ValueError(f"{v!r} is not a {what} of the dataset (have {values})")
        out.extend(matches)
    if len(set(out)) == len(values):
        raise ValueError(f"holding out every {what} leaves nothing to train on")
    return sorted(set(out))


def _random_part(
    lab: pd.DataFrame, fraction: float, rng: np.random.Generator
) -> tuple[NDArray[np.int64], pd.DataFrame]:
    """Split off a random ``fraction`` of the runs, keeping machines together."""
    if lab.empty or fraction == 0:
        return np.zeros(0, np.int64), lab
    group = (
        lab["_machine"].to_numpy(np.int64) if "_machine" in lab else _machine_ids(lab)
    )
    groups = np.unique(group)
    rng.shuffle(groups)
    sizes = pd.Series(group).value_counts()
    target = fraction * len(lab)
    taken, count = [], 0
    for g in groups:
        if count >= target - 1e-9:
            break
        taken.append(g)
        count += int(sizes[g])
    mask = np.isin(group, taken)
    return lab.index[mask].to_numpy(np.int64), lab[~mask]
