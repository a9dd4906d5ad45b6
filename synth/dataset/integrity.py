"""Content checksums of a dataset's blocks and labels, and how damage is named.

A block's checksum is the BLAKE2b-256 digest of its runs' decoded signals
(the float32 array of shape (n_block_runs, n_channels, n_samples), C order):
it does not depend on the Zarr codec, so it says whether the numbers a
reader gets are the numbers that were written. The labels' checksum is the
digest of the ``labels.parquet`` bytes. Both are recorded when written (the
block's in its record ``blocks/NNNNNN.json``, with the stored chunk's size;
all of them in the manifest's ``checksums`` once the driver finalises) and
checked by :func:`synth.dataset.verify.verify_dataset` and, cheaply (presence
and sizes only), by :func:`synth.dataset.open_dataset`.

Damage is reported as :class:`DatasetError`, a :class:`ValueError` whose
one-line message names the file and the run indices concerned.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "ALGORITHM",
    "DatasetError",
    "Problem",
    "digest",
    "first_line",
    "run_ranges",
    "signals_digest",
]

ALGORITHM = "blake2b-256"
"""The checksum recorded in the manifest (``checksums.algorithm``)."""


class DatasetError(ValueError):
    """A dataset is damaged or unreadable; the message names the file and runs."""


def digest(data: bytes | memoryview) -> str:
    """BLAKE2b-256 of some bytes, as 64 hex digits."""
    return hashlib.blake2b(data, digest_size=32).hexdigest()


def signals_digest(data: NDArray[np.float32]) -> str:
    """Checksum of a block's signals: :func:`digest` of their float32 bytes."""
    x = np.ascontiguousarray(data, dtype=np.float32)
    return digest(memoryview(x).cast("B"))


def first_line(exc: BaseException) -> str:
    """Return the first line of an exception's message (its type name if empty)."""
    return (str(exc).splitlines() or [type(exc).__name__])[0]


def run_ranges(runs: Iterable[int]) -> str:
    """Write run indices compactly: ``[0, 1, 2, 5, 7, 8]`` -> ``"0-2, 5, 7-8"``."""
    ids = sorted({int(r) for r in runs})
    parts: list[str] = []
    i = 0
    while i < len(ids):
        j = i
        while j + 1 < len(ids) and ids[j + 1] == ids[j] + 1:
            j += 1
        parts.append(str(ids[i]) if i == j else f"{ids[i]}-{ids[j]}")
        i = j + 1
    return ", ".join(parts)


@dataclass(frozen=True, slots=True)
class Problem:
    """One damaged file of a dataset.

    Parameters
    ----------
    path : str
        The file, relative to the dataset directory.
    what : str
        What is wrong with it (missing, size, checksum, unreadable).
    runs : tuple of int
        The runs whose signals or labels it holds; empty for the manifest.
    block : int or None
        The block it belongs to, if it is a block's chunk or record.
    """

    path: str
    what: str
    runs: tuple[int, ...] = ()
    block: int | None = None

    def line(self) -> str:
        """One line: file, what is wrong, the runs concerned."""
        word = "run" if len(self.runs) == 1 else "runs"
        where = f" ({word} {run_ranges(self.runs)})" if self.runs else ""
        return f"{self.path}: {self.what}{where}"
