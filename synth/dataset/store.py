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
    DIR/blocks/NNNNNN.json  one small record per finished block, with the
                         checksum of its signals and the size of its chunk

The manifest gathers every block's checksum and the labels' checksum
(``checksums``, :mod:`synth.dataset.integrity`); the group attributes of
``signals.zarr`` keep a copy of the manifest as it was created, from which a
dataset whose manifest is lost or corrupt is still verified and resumed.
:func:`open_dataset` checks that the files are there with their recorded
sizes and the labels' checksum; ``verify_dataset`` checks every block.

Writing is atomic per block: the worker writes the block's chunk (an atomic
file replace on local disks, one object on object stores) and then the block
record; a block counts as done only once its record exists, so a process
killed mid-block leaves that block to be redone by ``--resume``. The driver
alone writes the labels and the manifest.

Both files open with plain tools (``zarr.open_array(DIR + "/signals.zarr",
path="signals")``, ``pandas.read_parquet(DIR + "/labels.parquet")``);
:func:`open_dataset` reads signals only on demand. The run-level splits of the
evaluation protocol are ``diagnose.splits.split(dataset, by=...)``.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import uuid
from collections.abc import Iterator, Sequence
from typing import Any

import fsspec
import numpy as np
import pandas as pd
import zarr
from fsspec.implementations.local import LocalFileSystem
from numpy.typing import NDArray

from synth.dataset.integrity import (
    DatasetError,
    Problem,
    digest,
    first_line,
    run_ranges,
    signals_digest,
)

__all__ = [
    "FORMAT_VERSION",
    "Dataset",
    "DatasetError",
    "Location",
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
COPY = "gearspall_manifest"  # group attribute of signals.zarr: the creation manifest


class Location:
    """A dataset directory: local path or fsspec URL, with atomic small writes.

    Parameters
    ----------
    url : str or path-like
        Local path, ``file://`` URL, or any fsspec URL (``s3://...``).
    """

    def __init__(self, url: str | os.PathLike[str]) -> None:
        self.url = os.fspath(url)
        try:
            self.fs, self.root = fsspec.core.url_to_fs(self.url)
        except ImportError as exc:
            protocol = self.url.split("://", 1)[0]
            raise OSError(
                f"{self.url}: the {protocol}:// file system is not installed "
                f"({first_line(exc)}); install the cloud extra: "
                "pip install 'gearspall[cloud]'"
            ) from None
        self.local = isinstance(self.fs, LocalFileSystem)
        if self.local:  # absolute, so that workers anywhere write to the same place
            self.root = os.path.abspath(self.root)
            self.url = self.root

    def __repr__(self) -> str:
        return f"Location({self.url!r})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (Location, (self.url,))

    def check_writable(self) -> None:
        """Raise a one-line :class:`OSError` if a local root cannot be created.

        The nearest existing ancestor must be a directory that can be written
        (root too is refused by a read-only mount or a file in the way).
        Object stores are not probed: their refusals come with the first write.
        """
        if not self.local:
            return
        p = self.root
        while not os.path.exists(p) and os.path.dirname(p) != p:
            p = os.path.dirname(p)
        if not os.path.isdir(p):
            raise OSError(f"cannot write {self.url}: {p} is a file, not a directory")
        if not os.access(p, os.W_OK | os.X_OK):
            raise OSError(f"cannot write {self.url}: {p} is not writable")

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
        """Whether the root holds a gearspall manifest (or its creation copy)."""
        try:
            return self.read_json(MANIFEST).get("kind") == MARKER
        except (OSError, ValueError):
            return creation_manifest(self) is not None

    def read_bytes(self, *parts: str) -> bytes:
        """Read a file under the root."""
        return bytes(self.fs.cat_file(self.path(*parts)))

    def read_json(self, *parts: str) -> dict[str, Any]:
        """Read a JSON object under the root (:class:`DatasetError` if it is bad)."""
        raw = self.read_bytes(*parts)
        try:
            obj = json.loads(raw)
        except (ValueError, UnicodeDecodeError) as exc:
            raise DatasetError(
                f"{self.path(*parts)} is not valid JSON ({exc}); "
                f"`gearspall dataset --out {self.url} --resume` rewrites it"
            ) from None
        if not isinstance(obj, dict):
            raise DatasetError(f"{self.path(*parts)} is not a JSON object")
        return obj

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
# Writing (used by synth.dataset.generate)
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
    create_signals(
        loc,
        shape=shape,
        block_size=block_size,
        attributes=attributes,
        manifest=manifest,
    )
    write_labels(loc, labels)


def create_signals(
    loc: Location,
    *,
    shape: tuple[int, int, int],
    block_size: int,
    attributes: dict[str, Any],
    manifest: dict[str, Any],
) -> None:
    """Create the empty ``signals.zarr`` (all NaN), with the manifest's copy.

    Parameters are those of :func:`create`; ``manifest`` is kept in the
    group's attributes (:data:`COPY`) as it was when the dataset was created.
    """
    group = zarr.open_group(
        loc.zarr_store(),
        mode="w",
        zarr_format=3,
        attributes={COPY: creation_copy(manifest)},
    )
    group.create_array(
        ARRAY,
        shape=shape,
        chunks=(block_size, shape[1], shape[2]),
        dtype="float32",
        fill_value=np.float32(np.nan),
        dimension_names=("run", "channel", "sample"),
        attributes=attributes,
    )


_VOLATILE = ("status", "updated", "counts", "failures", "checksums")
"""Manifest entries that change after creation (not in the creation copy)."""


def creation_copy(manifest: dict[str, Any]) -> dict[str, Any]:
    """Return the part of a manifest fixed at creation (kept in ``signals.zarr``)."""
    return {k: v for k, v in manifest.items() if k not in _VOLATILE}


def from_copy(copy: dict[str, Any]) -> dict[str, Any]:
    """Return a manifest rebuilt from its creation copy: partial, no counts yet."""
    return {
        **copy,
        "status": "partial",
        "updated": copy.get("created"),
        "counts": {},
        "failures": [],
    }


def creation_manifest(loc: Location) -> dict[str, Any] | None:
    """Return the creation manifest kept in ``signals.zarr`` (None if absent)."""
    try:
        meta = loc.read_json(SIGNALS, "zarr.json")
    except (OSError, ValueError):
        return None
    copy = meta.get("attributes", {}).get(COPY)
    return copy if isinstance(copy, dict) and copy.get("kind") == MARKER else None


def read_manifest(loc: Location, *, fallback: bool = False) -> dict[str, Any]:
    """Read ``manifest.json``; a one-line :class:`DatasetError` if it is bad.

    With ``fallback``, an unreadable manifest is replaced by its creation
    copy (:func:`creation_manifest`) when there is one.
    """
    try:
        manifest = loc.read_json(MANIFEST)
        if manifest.get("kind") != MARKER:
            raise DatasetError(f"{loc.path(MANIFEST)} is not a gearspall manifest")
    except (OSError, DatasetError):
        copy = creation_manifest(loc) if fallback else None
        if copy is None:
            raise
        return from_copy(copy)
    return manifest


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


def write_labels(loc: Location, labels: pd.DataFrame) -> dict[str, Any]:
    """Write ``labels.parquet`` atomically; return its checksum and size."""
    data = labels.to_parquet(index=False)
    loc.write_bytes(data, LABELS)
    return {"blake2b": digest(data), "bytes": len(data)}


def chunk_path(block: int) -> str:
    """Return a block's chunk file, relative to the dataset directory."""
    return f"{SIGNALS}/{ARRAY}/c/{block}/0/0"


def write_block(
    loc: Location,
    block: int,
    start: int,
    data: NDArray[np.float32],
    record: dict[str, Any],
) -> dict[str, Any]:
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

    Returns
    -------
    dict
        The record as written: with ``signals``, the checksum of ``data``
        (:func:`~synth.dataset.integrity.signals_digest`), and
        ``chunk_bytes``, the stored chunk's size (0: no chunk is stored,
        which Zarr does for a block that is all NaN).
    """
    array = zarr.open_array(loc.zarr_store(), path=ARRAY, mode="r+")
    array[start : start + data.shape[0]] = data
    chunk = loc.path(chunk_path(block))
    size = int(loc.fs.size(chunk)) if loc.fs.exists(chunk) else 0
    record = {**record, "signals": signals_digest(data), "chunk_bytes": size}
    loc.write_json(record, BLOCKS, f"{block:06d}.json")
    return record


def chunk_sizes(loc: Location) -> dict[int, int]:
    """Sizes of the stored chunk files, by block index (one listing)."""
    base = loc.path(SIGNALS, ARRAY, "c")
    try:
        found = loc.fs.find(base, detail=True)
    except (FileNotFoundError, NotADirectoryError):
        return {}
    out: dict[int, int] = {}
    prefix = base.rstrip("/") + "/"
    for path, info in found.items():
        rel = str(path).replace(os.sep, "/")
        rel = rel[rel.find(prefix) + len(prefix) :] if prefix in rel else rel
        parts = rel.split("/")
        if len(parts) == 3 and parts[0].isdigit() and parts[1:] == ["0", "0"]:
            out[int(parts[0])] = int(info.get("size") or 0)
    return out


def block_runs(manifest: dict[str, Any], block: int) -> tuple[int, ...]:
    """Return the run indices of a block."""
    b = int(manifest["block_size"])
    return tuple(range(block * b, min((block + 1) * b, int(manifest["n_runs"]))))


def done_blocks(
    loc: Location, *, unreadable: list[int] | None = None
) -> dict[int, dict[str, Any]]:
    """Read the records of the finished blocks, by block index.

    A record that cannot be read raises :class:`DatasetError`, or, given an
    ``unreadable`` list, is left out and its block index appended there.
    """
    out: dict[int, dict[str, Any]] = {}
    for name in loc.listdir(BLOCKS):
        if name.endswith(".json") and name[:-5].isdigit():
            try:
                rec = loc.read_json(BLOCKS, name)
                if not isinstance(rec.get("run_id"), list):
                    raise DatasetError(f"{loc.path(BLOCKS, name)}: not a block record")
            except (OSError, DatasetError):
                if unreadable is None:
                    raise
                unreadable.append(int(name[:-5]))
                continue
            out[int(name[:-5])] = rec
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

    def __init__(self, url: str | os.PathLike[str], *, check: bool = True) -> None:
        loc = Location(url)
        if not loc.exists(MANIFEST):
            raise OSError(f"{loc.url} is not a gearspall dataset (no {MANIFEST})")
        self._loc = loc
        self.url = loc.url
        self.manifest = read_manifest(loc)
        version = self.manifest.get("format_version")
        if version != FORMAT_VERSION:
            raise ValueError(
                f"{loc.url}: dataset format {version!r} is not supported "
                f"(this reads format {FORMAT_VERSION})"
            )
        if not loc.exists(LABELS):
            raise DatasetError(
                f"{loc.path(LABELS)} is missing (the labels of every run); "
                f"`gearspall dataset --out {loc.url} --resume` rewrites it"
            )
        raw = loc.read_bytes(LABELS)
        records = (
            None if self.manifest.get("status") == "complete" else done_blocks(loc)
        )
        if check:
            _cheap_check(loc, self.manifest, raw, records)
        try:
            labels = pd.read_parquet(io.BytesIO(raw))
        except (OSError, ValueError) as exc:
            raise DatasetError(
                f"{loc.path(LABELS)} cannot be read ({first_line(exc)}); "
                f"`gearspall dataset --out {loc.url} --resume` rewrites it"
            ) from None
        labels.index = pd.Index(labels["run_id"].to_numpy(), name=None)
        if records is not None:
            labels = merge_outcomes(labels, list(records.values()))
        self.labels = labels
        try:
            self.signals = zarr.open_array(
                loc.zarr_store(read_only=True), path=ARRAY, mode="r"
            )
        except (OSError, ValueError, KeyError) as exc:
            raise DatasetError(
                f"{loc.path(SIGNALS, ARRAY)} cannot be opened ({first_line(exc)}): "
                f"the signals of runs {run_ranges(range(self.manifest['n_runs']))}; "
                f"`gearspall dataset --out {loc.url} --resume` re-creates them"
            ) from None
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
        ch = self._channel_index(channels)
        return self._read(lambda: np.asarray(self.signals[int(run_id)]), [run_id])[ch]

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
        return self._read(
            lambda: np.asarray(
                self.signals.get_orthogonal_selection((ids, ch_sel, slice(None)))
            ),
            ids,
        )

    def _read(
        self, read: Any, run_ids: Sequence[int] | NDArray[np.integer]
    ) -> NDArray[np.float32]:
        """Run ``read``; a chunk that cannot be decoded is a one-line error."""
        try:
            return np.asarray(read())
        except Exception as exc:  # the codecs raise anything (zstd: RuntimeError)
            size = int(self.manifest["block_size"])
            for b in sorted({int(r) // size for r in run_ids}):
                runs = block_runs(self.manifest, b)
                try:
                    self.signals[runs[0] : runs[-1] + 1]
                except Exception:
                    raise DatasetError(
                        f"{self._loc.path(chunk_path(b))} cannot be decoded "
                        f"({first_line(exc)}): the signals of runs "
                        f"{run_ranges(runs)} are damaged; `gearspall dataset --out "
                        f"{self.url} --resume` re-creates them"
                    ) from exc
            raise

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

    def usable(self) -> pd.DataFrame:
        """Labels of runs whose signals exist (status ``ok``)."""
        return self.labels[self.labels["status"] == "ok"]


def open_dataset(url: str | os.PathLike[str], *, check: bool = True) -> Dataset:
    """Open a gearspall dataset lazily (signals are read only when indexed).

    Parameters
    ----------
    url : str or path-like
        The dataset directory (local path or fsspec URL).
    check : bool, default True
        Check cheaply that the dataset is whole: every finished block's
        chunk is there with its recorded size, and the labels match their
        checksum. ``verify_dataset`` checks every block's checksum.

    Returns
    -------
    Dataset
        ``.labels`` (DataFrame), ``.signals`` (lazy Zarr array),
        ``.load(run_ids)``, ``.batches(...)``, ``.to_dask()``; split it with
        ``diagnose.splits.split(dataset, by=...)``.

    Raises
    ------
    OSError
        If ``url`` holds no dataset.
    DatasetError
        A :class:`ValueError`: the dataset is damaged; one line naming the
        file and the run indices concerned.
    """
    return Dataset(url, check=check)


def _cheap_check(
    loc: Location,
    manifest: dict[str, Any],
    labels: bytes,
    records: dict[int, dict[str, Any]] | None,
) -> None:
    """Raise :class:`DatasetError` for the first missing or resized file."""
    sums = manifest.get("checksums")
    problems = size_problems(loc, manifest, records)
    if isinstance(sums, dict) and isinstance(sums.get("labels"), dict):
        want = sums["labels"].get("blake2b")
        if want is not None and digest(labels) != want:
            what = "does not match its checksum (from another dataset?)"
            problems.insert(0, Problem(LABELS, what))
    if problems:
        p = problems[0]
        more = f"; {len(problems) - 1} more damaged files" if len(problems) > 1 else ""
        raise DatasetError(
            f"{loc.url}: {p.line()}{more}; `gearspall dataset --out {loc.url} "
            "--resume` re-creates them (gearspall dataset-info --verify lists all)"
        )


def size_problems(
    loc: Location,
    manifest: dict[str, Any],
    records: dict[int, dict[str, Any]] | None,
) -> list[Problem]:
    """Missing or resized chunks, by the manifest's checksums or block records.

    ``records`` are the block records of a partial dataset (None: the
    dataset is complete and its manifest lists every block). Blocks recorded
    without sizes (datasets written before checksums) are checked for
    presence when they hold a run that is ``ok``.
    """
    if not loc.exists(SIGNALS, ARRAY, "zarr.json"):
        runs = tuple(range(int(manifest["n_runs"])))
        return [Problem(f"{SIGNALS}/{ARRAY}/zarr.json", "is missing", runs)]
    if records is None:
        blocks = manifest.get("checksums", {}).get("blocks")
        if not isinstance(blocks, dict):
            return []  # written before checksums: nothing recorded to compare with
        expected = {int(b): v.get("chunk_bytes") for b, v in blocks.items()}
    else:
        expected = {
            b: rec.get("chunk_bytes", None if "ok" in rec["status"] else 0)
            for b, rec in records.items()
        }
    sizes = chunk_sizes(loc)
    out = []
    for b, want in sorted(expected.items()):
        got = sizes.get(b, 0)
        if want is None:  # no size recorded: the chunk must exist
            want = got if got else -1
        if got != want:
            what = (
                "is missing"
                if got == 0
                else f"has {got} bytes, {want} were written"
                if want
                else "should not exist (a block of failed runs stores no chunk)"
            )
            out.append(Problem(chunk_path(b), what, block_runs(manifest, b), b))
    return out
