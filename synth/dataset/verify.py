"""Full verification of a dataset against its checksums: :func:`verify_dataset`.

Every finished block's chunk is looked for, its size compared with the one
recorded, its signals decoded and their checksum compared with the block's
(:mod:`synth.dataset.integrity`); the labels' checksum too, and whether the
manifest and the block records can be read. The result names each damaged
file with the run indices it holds; ``gearspall dataset --resume`` re-creates
exactly those (:func:`synth.dataset.generate.generate_dataset`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from synth.dataset import store
from synth.dataset.integrity import (
    ALGORITHM,
    DatasetError,
    Problem,
    digest,
    first_line,
    run_ranges,
    signals_digest,
)

__all__ = ["Verification", "verify_dataset"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Verification:
    """What :func:`verify_dataset` found.

    Parameters
    ----------
    url : str
        The dataset.
    manifest : dict
        Its manifest (the creation copy if ``manifest.json`` is unreadable).
    checksummed : bool
        Whether checksums were recorded (False: a dataset written before
        them, of which only the presence of chunks could be checked).
    blocks_checked : int
        Finished blocks examined [-].
    problems : tuple of Problem
        Damaged files, in the order found.
    """

    url: str
    manifest: dict[str, Any]
    checksummed: bool
    blocks_checked: int
    problems: tuple[Problem, ...] = ()

    @property
    def ok(self) -> bool:
        """Whether nothing is damaged."""
        return not self.problems

    @property
    def damaged_runs(self) -> tuple[int, ...]:
        """Runs whose signals or labels are damaged, sorted."""
        return tuple(sorted({r for p in self.problems for r in p.runs}))

    @property
    def damaged_blocks(self) -> tuple[int, ...]:
        """Blocks to simulate again, sorted."""
        return tuple(sorted({p.block for p in self.problems if p.block is not None}))

    @property
    def signals_missing(self) -> bool:
        """Whether the signal array itself is gone (every block is redone)."""
        return any(
            p.path.startswith(store.SIGNALS) and p.block is None for p in self.problems
        )

    def report(self) -> str:
        """Lines for the user: one per damaged file, then the verdict."""
        n_runs = int(self.manifest["n_runs"])
        if self.ok and not self.checksummed:
            return (
                f"{self.url}: written without checksums (gearspall "
                f"{self.manifest.get('gearspall_version')}): only the presence of "
                f"the chunks of {self.blocks_checked} blocks was checked, and they "
                "are there"
            )
        if self.ok:
            return (
                f"{self.url}: {self.blocks_checked} blocks and the labels verified "
                f"({ALGORITHM}), no damage in {n_runs} runs"
            )
        lines = [p.line() for p in self.problems]
        runs = self.damaged_runs
        what = f"runs {run_ranges(runs)}" if runs else "no run's signals"
        lines.append(
            f"{self.url}: damaged: {what} ({len(self.problems)} "
            f"file{'s' if len(self.problems) > 1 else ''}); "
            f"`gearspall dataset --out {self.url} --resume` re-creates them"
        )
        if not self.checksummed:
            lines.append(
                f"{self.url}: written without checksums: only presence was checked"
            )
        return "\n".join(lines)


def verify_dataset(url: str | os.PathLike[str]) -> Verification:
    """Check a dataset's files against the checksums recorded when written.

    Parameters
    ----------
    url : str or path-like
        The dataset directory (local path or fsspec URL).

    Returns
    -------
    Verification
        ``.ok``, ``.problems`` (file, what, runs), ``.damaged_runs``,
        ``.report()``.

    Raises
    ------
    OSError
        ``url`` holds no dataset.
    DatasetError
        Neither the manifest nor its creation copy can be read.
    """
    loc = store.Location(url)
    if not loc.exists(store.MANIFEST) and store.creation_manifest(loc) is None:
        raise OSError(f"{loc.url} is not a gearspall dataset (no {store.MANIFEST})")
    problems: list[Problem] = []
    try:
        manifest = store.read_manifest(loc)
        intact = True
    except (OSError, DatasetError) as exc:
        copy = store.creation_manifest(loc)
        if copy is None:
            raise
        manifest, intact = store.from_copy(copy), False
        reason = first_line(exc).replace(loc.path(store.MANIFEST), "").split(";")[0]
        problems.append(Problem(store.MANIFEST, f"cannot be read: {reason.strip()}"))
    sums = manifest.get("checksums") if intact else None
    listed: dict[str, Any] = sums.get("blocks", {}) if isinstance(sums, dict) else {}
    bad_records: list[int] = []
    records = store.done_blocks(loc, unreadable=bad_records)
    for b in bad_records:
        problems.append(
            Problem(
                f"{store.BLOCKS}/{b:06d}.json",
                "cannot be read",
                store.block_runs(manifest, b),
                b,
            )
        )
    for key in sorted(listed, key=int):
        b = int(key)
        if b not in records and b not in bad_records:
            problems.append(
                Problem(
                    f"{store.BLOCKS}/{b:06d}.json",
                    "is missing",
                    store.block_runs(manifest, b),
                    b,
                )
            )
    checksummed = bool(listed) or any("signals" in r for r in records.values())
    all_runs = tuple(range(int(manifest["n_runs"])))
    if not loc.exists(store.SIGNALS, store.ARRAY, "zarr.json"):
        problems.append(
            Problem(f"{store.SIGNALS}/{store.ARRAY}/zarr.json", "is missing", all_runs)
        )
    else:
        problems += _check_blocks(loc, manifest, records, listed)
    if not loc.exists(store.LABELS):
        problems.append(Problem(store.LABELS, "is missing", all_runs))
    elif isinstance(sums, dict) and isinstance(sums.get("labels"), dict):
        data = loc.read_bytes(store.LABELS)
        if digest(data) != sums["labels"].get("blake2b"):
            what = (
                f"does not match its checksum ({len(data)} bytes, "
                f"{sums['labels'].get('bytes')} were written)"
            )
            problems.append(Problem(store.LABELS, what, all_runs))
    return Verification(
        url=loc.url,
        manifest=manifest,
        checksummed=checksummed,
        blocks_checked=len(records),
        problems=tuple(problems),
    )


def _check_blocks(
    loc: store.Location,
    manifest: dict[str, Any],
    records: dict[int, dict[str, Any]],
    listed: dict[str, Any],
) -> list[Problem]:
    """Presence, size and checksum of every finished block's chunk."""
    import zarr

    array = zarr.open_array(loc.zarr_store(read_only=True), path=store.ARRAY, mode="r")
    sizes = store.chunk_sizes(loc)
    out: list[Problem] = []
    for b, rec in sorted(records.items()):
        runs = store.block_runs(manifest, b)
        path = store.chunk_path(b)
        entry = listed.get(str(b), {})
        want_sha = rec.get("signals")
        if entry and entry.get("signals") != want_sha:
            out.append(
                Problem(
                    f"{store.BLOCKS}/{b:06d}.json",
                    "differs from the manifest's checksum",
                    runs,
                    b,
                )
            )
            continue
        got = sizes.get(b, 0)
        if want_sha is None:  # written before checksums: presence only
            if got == 0 and "ok" in rec["status"]:
                out.append(Problem(path, "is missing", runs, b))
            continue
        want = int(rec.get("chunk_bytes", 0))
        if got != want:
            what = (
                "is missing"
                if got == 0
                else f"has {got} bytes, {want} were written"
                if want
                else "should not exist (a block of failed runs stores no chunk)"
            )
            out.append(Problem(path, what, runs, b))
            continue
        try:
            data = np.asarray(array[runs[0] : runs[-1] + 1])
        except Exception as exc:  # the codecs raise anything (zstd: RuntimeError)
            out.append(Problem(path, f"cannot be decoded ({first_line(exc)})", runs, b))
            continue
        if signals_digest(data) != want_sha:
            out.append(Problem(path, "does not match its checksum", runs, b))
    return out
