"""On-disk layout of a gearspall dataset, and the lazy reader :func:`open_dataset`.

A dataset is a directory (a local path or any fsspec URL)::

    DIR/signals.zarr     Zarr format 3 group; array ``signals`` of shape
                         (n_runs, n_channels, n_samples), float32, NaN where a
                         run failed or is not written yet; one chunk per block
                         of ``block_size`` runs (the unit of work and writing)
    DIR/labels.parquet   one row per run: run id, seeds, every drawn parameter
                         in SI units, spall, severity, frequencies, channels,
                         status (ok / failed / pending) and failure reason
    DIR/manifest.json    format version, gearspall version, the plan, master
                         seed, channels, status (complete / partial), counts
    DIR/blocks/NNNNNN.json  one small record per finished block

Writing is atomic per block: the worker writes the block's chunk (an atomic
file replace on local disks, one object on object stores) and then the block
record; a block counts as done only once its record exists, so a process
killed mid-block leaves that block to be redone by ``--resume``. The driver
alone writes the labels and the manifest.

Both files open with plain tools (``zarr.open_array(DIR + "/signals.zarr",
path="signals")``, ``pandas.read_parquet(DIR + "/labels.parquet")``);
:func:`open_dataset` adds the run-level splits of the evaluation protocol and
reads signals only on demand.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import uuid
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import fsspec
import numpy as np
import pandas as pd
import zarr
from fsspec.implementations.local import LocalFileSystem
from numpy.typing import NDArray

from synth.plan import SpallSize

__all__ = [
    "FORMAT_VERSION",
    "Dataset",
    "Location",
    "Split",
    "open_dataset",
]

FORMAT_VERSION = 1
"""Version of the dataset layout written here."""

SIGNALS = "signals.zarr"
LABELS = "labels.parquet"
MANIFEST = "manifest.json"
BLOCKS = "blocks"
ARRAY = "signals"
MARKER = "gearspall-dataset"  # the manifest's "kind"


class Location:
    """A dataset directory: local path or fsspec URL, with atomic small writes.

    Parameters
    ----------
    url : str or path-like
        Local path, ``file://`` URL, or any fsspec URL (``s3://...``).
    """

    def __init__(self, url: str | os.PathLike[str]) -> None:
        self.url = os.fspath(url)
        self.fs, self.root = fsspec.core.url_to_fs(self.url)
        self.local = isinstance(self.fs, LocalFileSystem)
        if self.local:  # absolute, so that workers anywhere write to the same place
            self.root = os.path.abspath(self.root)
            self.url = self.root

    def __repr__(self) -> str:
        return f"Location({self.url!r})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (Location, (self.url,))

    def path(self, *parts: str) -> str:
        """Join ``parts`` under the root."""
        return "/".join([self.root.rstrip("/"), *parts])

    def exists(self, *parts: str) -> bool:
        """Whether the root (or a path under it) exists."""
        return bool(self.fs.exists(self.path(*parts)))

    def is_empty(self) -> bool:
        """Whether the root is absent or an empty directory."""
        if not self.fs.exists(self.root):
            return True
        if not self.fs.isdir(self.root):
            return False
        return not self.fs.ls(self.root, detail=False)

    def is_dataset(self) -> bool:
        """Whether the root holds a gearspall manifest."""
        try:
            return self.read_json(MANIFEST).get("kind") == MARKER
        except (OSError, ValueError):
            return False

    def read_bytes(self, *parts: str) -> bytes:
        """Read a file under the root."""
        return bytes(self.fs.cat_file(self.path(*parts)))

    def read_json(self, *parts: str) -> dict[str, Any]:
        """Read a JSON file under the root."""
        return dict(json.loads(self.read_bytes(*parts)))

    def write_bytes(self, data: bytes, *parts: str) -> None:
        """Write a file atomically (temp file + rename locally, one PUT remotely)."""
        target = self.path(*parts)
        if not self.local:
            self.fs.pipe_file(target, data)
            return
        os.makedirs(os.path.dirname(target), exist_ok=True)
        tmp = f"{target}.{uuid.uuid4().hex}.partial"
        try:
            with open(tmp, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, target)
        finally:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)

    def write_json(self, obj: Any, *parts: str) -> None:
        """Write JSON atomically."""
        self.write_bytes(json.dumps(obj, indent=1, sort_keys=False).encode(), *parts)

    def listdir(self, *parts: str) -> list[str]:
        """Names directly under a directory ([] if absent)."""
        p = self.path(*parts)
        if not self.fs.exists(p):
            return []
        return sorted(
            os.path.basename(q.rstrip("/")) for q in self.fs.ls(p, detail=False)
        )

    def remove(self, *parts: str) -> None:
        """Delete a file or directory under the root (nothing if absent)."""
        p = self.path(*parts)
        if not self.fs.exists(p):
            return
        if self.local:
            if os.path.isdir(p):
                shutil.rmtree(p)
            else:
                os.unlink(p)
        else:
            self.fs.rm(p, recursive=True)

    def zarr_store(self, *, read_only: bool = False) -> zarr.abc.store.Store:
        """Return the Zarr store of ``signals.zarr``."""
        if self.local:
            return zarr.storage.LocalStore(self.path(SIGNALS), read_only=read_only)
        return zarr.storage.FsspecStore.from_url(
            self.url.rstrip("/") + "/" + SIGNALS, read_only=read_only
        )


# --------------------------------------------------------------------------- #
# Writing (used by synth.dataset)
# --------------------------------------------------------------------------- #
def create(
    loc: Location,
    *,
    shape: tuple[int, int, int],
    block_size: int,
    attributes: dict[str, Any],
    labels: pd.DataFrame,
    manifest: dict[str, Any],
) -> None:
    """Lay out a new dataset: manifest, the empty signal array, planned labels.

    Parameters
    ----------
    loc : Location
        An absent or empty directory, or one where an earlier ``create``
        was interrupted (see :func:`laid_out`).
    shape : (n_runs, n_channels, n_samples)
        Shape of ``signals``.
    block_size : int
        Runs per chunk [-].
    attributes : dict
        Zarr attributes of the array (channels, units, sampling rate).
    labels : pandas.DataFrame
        The planned label rows (status ``pending``).
    manifest : dict
        The manifest (status ``partial``).
    """
    if loc.local:
        os.makedirs(loc.root, exist_ok=True)
    loc.write_json(manifest, MANIFEST)  # first: the directory is ours from here on
    group = zarr.open_group(loc.zarr_store(), mode="w", zarr_format=3)
    group.create_array(
        ARRAY,
        shape=shape,
        chunks=(block_size, shape[1], shape[2]),
        dtype="float32",
        fill_value=np.float32(np.nan),
        dimension_names=("run", "channel", "sample"),
        attributes=attributes,
    )
    write_labels(loc, labels)


OWN_ENTRIES = (SIGNALS, LABELS, BLOCKS)
"""A dataset's own entries besides its manifest; nothing else is ever deleted."""


def remove_dataset(loc: Location) -> None:
    """Delete a dataset's own entries, keeping anything else in its directory.

    Removes ``signals.zarr``, ``labels.parquet``, ``blocks/``, left-over
    ``*.partial`` temporary files of the atomic writes, and last the
    manifest (so an interrupted removal is still a dataset, and can be
    removed again). Files a user put into the directory stay.
    """
    for name in OWN_ENTRIES:
        loc.remove(name)
    own = (MANIFEST, LABELS)
    for name in loc.listdir():
        if name.endswith(".partial") and name.startswith(own):
            loc.remove(name)
    loc.remove(MANIFEST)


def laid_out(loc: Location) -> bool:
    """Whether :func:`create` finished (it may have been killed half-way)."""
    return loc.exists(SIGNALS, ARRAY, "zarr.json") and loc.exists(LABELS)


def write_labels(loc: Location, labels: pd.DataFrame) -> None:
    """Write ``labels.parquet`` atomically."""
    loc.write_bytes(labels.to_parquet(index=False), LABELS)


def write_block(
    loc: Location,
    block: int,
    start: int,
    data: NDArray[np.float32],
    record: dict[str, Any],
) -> None:
    """Write one block: its chunk, then its record (which marks it done).

    Parameters
    ----------
    loc : Location
    block : int
        Block index [-].
    start : int
        First run of the block [-].
    data : ndarray of float32, shape (n_block_runs, n_channels, n_samples)
    record : dict
        JSON-able outcome of the block (``run_id``, ``status``, ``reason``).
    """
    array = zarr.open_array(loc.zarr_store(), path=ARRAY, mode="r+")
    array[start : start + data.shape[0]] = data
    loc.write_json(record, BLOCKS, f"{block:06d}.json")


def done_blocks(loc: Location) -> dict[int, dict[str, Any]]:
    """Read the records of the finished blocks, by block index."""
    out: dict[int, dict[str, Any]] = {}
    for name in loc.listdir(BLOCKS):
        if name.endswith(".json") and name[:-5].isdigit():
            out[int(name[:-5])] = loc.read_json(BLOCKS, name)
    return out


def merge_outcomes(
    labels: pd.DataFrame, records: Sequence[dict[str, Any]]
) -> pd.DataFrame:
    """Planned labels with the status and failure reason of finished runs."""
    out = labels.copy()
    for rec in records:
        ids = np.asarray(rec["run_id"], dtype=np.int64)
        out.loc[ids, "status"] = rec["status"]
        out.loc[ids, "failure_reason"] = rec["reason"]
    return out


# --------------------------------------------------------------------------- #
# Reading
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, slots=True, kw_only=True)
class Split:
    """Run ids of a train / validation / test split (disjoint, sorted).

    Parameters
    ----------
    train, validation, test : ndarray of int
        Run ids [-].
    by : str
        How the split was made ("run", "speed", "cell", "spall_size").
    held_out : tuple
        What the test set holds out (speed cells in rpm, (rpm, N m) cells,
        spall-level indices), empty for a random split.
    test_groups : mapping of str to ndarray of int
        The test runs by kind of generalisation (ml_protocol.md), each
        sorted: ``"interpolation"`` (held-out values inside the range the
        training runs span), ``"extrapolation"`` (outside it) and, for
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


class Dataset:
    """Lazy view of a gearspall dataset; see :func:`open_dataset`.

    Attributes
    ----------
    url : str
        Where it lives.
    manifest : dict
        ``manifest.json``.
    labels : pandas.DataFrame
        One row per run, indexed by ``run_id`` (also a column); statuses of
        a partial dataset are brought up to date from its block records.
    signals : zarr.Array
        Shape (n_runs, n_channels, n_samples), float32; read on indexing.
    channels, units : tuple of str
        Channel names and units, in ``signals`` order.
    fs : float
        Sampling rate [Hz].
    """

    def __init__(self, url: str | os.PathLike[str]) -> None:
        loc = Location(url)
        if not loc.exists(MANIFEST):
            raise OSError(f"{loc.url} is not a gearspall dataset (no {MANIFEST})")
        self._loc = loc
        self.url = loc.url
        self.manifest = loc.read_json(MANIFEST)
        if self.manifest.get("kind") != MARKER:
            raise ValueError(f"{loc.url}/{MANIFEST} is not a gearspall manifest")
        version = self.manifest.get("format_version")
        if version != FORMAT_VERSION:
            raise ValueError(
                f"{loc.url}: dataset format {version!r} is not supported "
                f"(this reads format {FORMAT_VERSION})"
            )
        with loc.fs.open(loc.path(LABELS), "rb") as f:
            labels = pd.read_parquet(f)
        labels.index = pd.Index(labels["run_id"].to_numpy(), name=None)
        if self.manifest.get("status") != "complete":
            labels = merge_outcomes(labels, list(done_blocks(loc).values()))
        self.labels = labels
        self.signals = zarr.open_array(
            loc.zarr_store(read_only=True), path=ARRAY, mode="r"
        )
        ch = self.manifest["channels"]
        self.channels = tuple(c["name"] for c in ch)
        self.units = tuple(c["unit"] for c in ch)
        self.fs = float(self.manifest["fs_hz"])

    def __repr__(self) -> str:
        return (
            f"Dataset({self.url!r}: {len(self)} runs x {len(self.channels)} channels "
            f"x {self.n_samples} samples, {self.manifest['status']})"
        )

    def __len__(self) -> int:
        return int(self.signals.shape[0])

    @property
    def n_samples(self) -> int:
        """Samples per signal [-]."""
        return int(self.signals.shape[2])

    @property
    def status(self) -> str:
        """Dataset status, ``complete`` or ``partial``."""
        return str(self.manifest["status"])

    def _channel_index(self, channels: Sequence[str] | None) -> list[int] | slice:
        if channels is None:
            return slice(None)
        idx = []
        for c in channels:
            if c not in self.channels:
                raise ValueError(f"unknown channel {c!r}; channels are {self.channels}")
            idx.append(self.channels.index(c))
        return idx

    def signal(
        self, run_id: int, channels: Sequence[str] | None = None
    ) -> NDArray[np.float32]:
        """One run's signals, shape (n_channels, n_samples) [channel units]."""
        if not 0 <= int(run_id) < len(self):
            raise IndexError(f"run_id {run_id} out of range [0, {len(self)})")
        return np.asarray(self.signals[int(run_id)])[self._channel_index(channels)]

    def load(
        self,
        run_ids: Sequence[int] | NDArray[np.integer],
        channels: Sequence[str] | None = None,
    ) -> NDArray[np.float32]:
        """Signals of some runs, shape (len(run_ids), n_channels, n_samples).

        Only the chunks holding those runs are read.
        """
        ids = np.asarray(run_ids, dtype=np.int64)
        if ids.size and (ids.min() < 0 or ids.max() >= len(self)):
            raise IndexError(f"run ids must lie in [0, {len(self)})")
        ch = self._channel_index(channels)
        ch_sel = slice(None) if isinstance(ch, slice) else np.asarray(ch)
        return np.asarray(
            self.signals.get_orthogonal_selection((ids, ch_sel, slice(None)))
        )

    def batches(
        self,
        run_ids: Sequence[int] | NDArray[np.integer] | None = None,
        *,
        batch_size: int = 64,
        channels: Sequence[str] | None = None,
    ) -> Iterator[tuple[NDArray[np.int64], NDArray[np.float32]]]:
        """Iterate ``(ids, signals)`` in batches, never holding more than one batch."""
        ids = np.arange(len(self)) if run_ids is None else np.asarray(run_ids, np.int64)
        for i in range(0, ids.size, batch_size):
            chunk = ids[i : i + batch_size]
            yield chunk, self.load(chunk, channels)

    def to_dask(self) -> Any:
        """Return the signals as a lazy :class:`dask.array.Array`, a block per chunk."""
        import dask.array as da

        return da.from_zarr(self.signals)

    # -- splits -------------------------------------------------------------
    def usable(self) -> pd.DataFrame:
        """Labels of runs whose signals exist (status ``ok``)."""
        return self.labels[self.labels["status"] == "ok"]

    def split(
        self,
        by: str = "run",
        *,
        test: float = 0.2,
        validation: float = 0.2,
        held_out: Sequence[Any] | None = None,
        test_cells: Sequence[tuple[float, float]] | None = None,
        seed: int = 0,
    ) -> Split:
        """Run-level train / validation / test split (ml_protocol.md).

        Parameters
        ----------
        by : {"run", "speed", "cell", "spall_size"}
            ``run``: random by run. ``speed``: the test set is every run on
            the held-out speed cells. ``cell``: every run on the held-out
            speed x load cells. ``spall_size``: the test set is every
            spalled run on the held-out spall levels, plus a random
            ``test`` fraction of the healthy runs.
        test : float, default 0.2
            Test fraction for random assignment [-].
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
        Only runs with status ``ok`` take part. The records of one
        progression share a gear pair and stay in the same split. With
        ``by="spall_size"`` progression records are left out (their sizes
        lie between levels).

        ``Split.test_groups`` labels each held-out run: *interpolation* when
        its held-out value lies strictly inside the range of the values
        left for training (a speed between training speeds, a spall volume
        between training volumes, a (speed, load) cell inside the convex
        hull of the training cells), *extrapolation* otherwise.
        """
        for name, v in (("test", test), ("validation", validation)):
            if not 0 <= v < 1:
                raise ValueError(f"{name} fraction must be in [0, 1), got {v!r}")
        lab = self.usable()
        rng = np.random.default_rng(seed)
        if by == "run":
            test_ids, rest = _random_part(lab, test, rng)
            held: tuple[Any, ...] = ()
        elif by == "speed":
            cells = self.manifest["plan"].get("cells", {}).get("speed_rpm", [])
            if not cells:
                raise ValueError(
                    "the dataset has no speed cells: lay [cells] speed_rpm "
                    "in the plan to hold out whole speeds"
                )
            order = sorted(range(len(cells)), key=lambda k: cells[k])
            chosen = _held_out(
                order,
                held_out,
                [cells[k] for k in range(len(cells))],
                "speed cell (rpm)",
                by_value=True,
            )
            held = tuple(cells[k] for k in chosen)
            mask = lab["speed_cell"].isin(chosen).to_numpy()
            test_ids, rest = lab.index[mask].to_numpy(), lab[~mask]
            train_v = [cells[k] for k in range(len(cells)) if k not in chosen]
            groups = _grouped(
                lab[mask],
                "speed_cell",
                {k: _inside_1d(cells[k], train_v) for k in chosen},
            )
        elif by == "cell":
            speeds = self.manifest["plan"].get("cells", {}).get("speed_rpm", [])
            loads = self.manifest["plan"].get("cells", {}).get("load_torque_nm", [])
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
                top = grid.index((max(speeds), max(loads)))
                chosen = [top]
                if len(speeds) >= 3 and len(loads) >= 3:
                    mid = (
                        sorted(speeds)[len(speeds) // 2],
                        sorted(loads)[len(loads) // 2],
                    )
                    chosen.append(grid.index(mid))
                chosen = sorted(set(chosen))
            else:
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
                    raise ValueError(
                        "holding out every cell leaves nothing to train on"
                    )
            held = tuple(grid[k] for k in chosen)
            n_load = len(loads)
            cell = (lab["speed_cell"] * n_load + lab["load_cell"]).where(
                (lab["speed_cell"] >= 0) & (lab["load_cell"] >= 0), -1
            )
            mask = cell.isin(chosen).to_numpy()
            test_ids, rest = lab.index[mask].to_numpy(), lab[~mask]
            train_c = [grid[k] for k in range(len(grid)) if k not in chosen]
            groups = _grouped(
                lab[mask].assign(_cell=cell[mask]),
                "_cell",
                {k: _inside_hull(grid[k], train_c) for k in chosen},
            )
        elif by == "spall_size":
            levels = self.manifest["plan"].get("spall_levels", [])
            if not levels:
                raise ValueError(
                    "the dataset has no spall levels: lay [[spall_levels]] "
                    "in the plan to hold out whole sizes"
                )
            vol = [_level_volume(lv) for lv in levels]
            order = sorted(range(len(levels)), key=lambda k: vol[k])
            chosen = _held_out(
                order, held_out, list(range(len(levels))), "spall level", by_value=False
            )
            held = tuple(chosen)
            lab = lab[lab["progression"] < 0]
            spalled = lab["spalled"].to_numpy(bool)
            on_held = lab["spall_level"].isin(chosen).to_numpy()
            healthy_test, healthy_rest = _random_part(lab[~spalled], test, rng)
            test_ids = np.concatenate(
                [lab.index[spalled & on_held].to_numpy(), healthy_test]
            )
            rest = pd.concat([lab[spalled & ~on_held], healthy_rest])
            train_v = [vol[k] for k in range(len(levels)) if k not in chosen]
            groups = _grouped(
                lab[spalled & on_held],
                "spall_level",
                {k: _inside_1d(vol[k], train_v) for k in chosen},
            )
            groups["healthy"] = np.sort(np.asarray(healthy_test, dtype=np.int64))
        else:
            raise ValueError(
                f"by must be 'run', 'speed', 'cell' or 'spall_size', got {by!r}"
            )
        if by == "run":
            groups = {}
        val_ids, train = _random_part(rest, validation, rng)
        return Split(
            train=np.sort(train.index.to_numpy(np.int64)),
            validation=np.sort(val_ids.astype(np.int64)),
            test=np.sort(np.asarray(test_ids, dtype=np.int64)),
            by=by,
            held_out=held,
            test_groups=groups,
        )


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


def _level_volume(level: dict[str, float]) -> float:
    """Return the removed volume of a spall level given in its TOML form [m^3]."""
    return SpallSize(
        width=level["width_mm"] * 1e-3,
        length=level["length_mm"] * 1e-3,
        depth=level["depth_mm"] * 1e-3,
    ).removed_volume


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
    """Split off a random ``fraction`` of the runs, keeping progressions together."""
    if lab.empty or fraction == 0:
        return np.zeros(0, np.int64), lab
    group = np.where(
        lab["progression"].to_numpy() >= 0,
        -1 - lab["progression"].to_numpy(),
        lab.index.to_numpy(),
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


def open_dataset(url: str | os.PathLike[str]) -> Dataset:
    """Open a gearspall dataset lazily (signals are read only when indexed).

    Parameters
    ----------
    url : str or path-like
        The dataset directory (local path or fsspec URL).

    Returns
    -------
    Dataset
        ``.labels`` (DataFrame), ``.signals`` (lazy Zarr array),
        ``.load(run_ids)``, ``.batches(...)``, ``.to_dask()`` and
        ``.split(by="run" | "speed" | "cell" | "spall_size")``.

    Raises
    ------
    OSError
        If ``url`` holds no dataset.
    """
    return Dataset(url)
