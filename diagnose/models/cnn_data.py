"""Windows of a Zarr dataset for torch, streamed run by run (imports torch).

:class:`WindowDataset` is a map-style :class:`torch.utils.data.Dataset` over
the windows of *one* set of runs (train, validation or test, split first by
:func:`diagnose.models.runsplit.model_split`). It never holds the dataset: a
window is read from the Zarr store on demand, through a memo of the runs' model
inputs (:func:`diagnose.models.windows.model_input`) bounded by ``cache_mb``;
when the memo is full, further runs are read again each time they are needed.
A miss reads the run's Zarr chunk once for all of this set's runs in it.

Training draws new window positions every epoch (:meth:`WindowDataset.draw`):
a random start per window, which is the time-shift augmentation.
:class:`ChunkSampler` visits the windows in random order within random groups
of chunks, so that consecutive batches read few chunks.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np
import torch
from numpy.typing import NDArray
from torch.utils.data import Dataset as TorchDataset
from torch.utils.data import Sampler

from diagnose.models.tasks import detect_target, severity_target, size_target
from diagnose.models.windows import WindowSpec, model_input, window_starts
from synth.dataset import Dataset

__all__ = ["ChunkSampler", "WindowDataset"]


class WindowDataset(TorchDataset):  # type: ignore[type-arg]
    """Windows of some runs of a dataset, with their run's targets.

    Parameters
    ----------
    dataset : synth.dataset.Dataset
        The open dataset.
    run_ids : sequence of int
        The runs of one set of the split.
    spec : WindowSpec
        Representation and window length.
    channels : sequence of str
        Accelerometer channels, in model order.
    tach : str or None
        Name of the tach channel (``"angle"``).
    size_mean, size_std : ndarray, shape (4,)
        Standardisation of the size targets (training runs).
    cache_mb : float, default 256
        Memory bound of the memo of run inputs [MB].

    Notes
    -----
    Item ``i`` is ``(x, detect, severity, size, size_mask, run_index)``:
    float32 (n_channels, length), float32, int64, float32 (4,), bool (4,),
    int64 (position of the run in ``run_ids``).
    """

    def __init__(
        self,
        dataset: Dataset,
        run_ids: Sequence[int] | NDArray[np.int64],
        spec: WindowSpec,
        channels: Sequence[str],
        tach: str | None,
        size_mean: NDArray[np.float64],
        size_std: NDArray[np.float64],
        cache_mb: float = 256.0,
    ) -> None:
        self.dataset = dataset
        self.run_ids = np.asarray(run_ids, dtype=np.int64)
        self.spec = spec
        self.channels = tuple(channels)
        self.tach = tach
        lab = dataset.labels.loc[self.run_ids]
        self.rpm = lab["speed_rpm"].to_numpy(np.float64)
        self.detect = detect_target(lab).astype(np.float32)
        self.severity = severity_target(lab)
        size = (size_target(lab) - size_mean) / size_std
        self.size_mask = np.isfinite(size)
        self.size = np.nan_to_num(size).astype(np.float32)
        self.cache_bytes = int(cache_mb * 2**20)
        self._memo: dict[int, NDArray[np.float32]] = {}
        self._memo_bytes = 0
        self._lengths = self._input_lengths()
        self.index = self.fixed_windows()

    def _input_lengths(self) -> NDArray[np.int64]:
        """Length of every run's input (exact for raw, from the tach for angle)."""
        n = self.dataset.n_samples
        if self.spec.representation == "raw":
            return np.full(self.run_ids.size, n, dtype=np.int64)
        return np.array([self.run_input(k).shape[1] for k in range(self.run_ids.size)])

    def fixed_windows(self) -> NDArray[np.int64]:
        """Every run's windows ``stride`` apart: rows (run position, start)."""
        rows = [
            np.column_stack([np.full(s.size, k), s])
            for k, s in enumerate(
                window_starts(int(n), self.spec.length, self.spec.stride)
                for n in self._lengths
            )
        ]
        return (
            np.concatenate(rows).astype(np.int64)
            if rows
            else np.zeros((0, 2), np.int64)
        )

    def draw(self, per_run: int, generator: torch.Generator) -> None:
        """Replace the windows by ``per_run`` random ones per run (training)."""
        free = torch.as_tensor(
            self._lengths - self.spec.length + 1, dtype=torch.float64
        )
        u = torch.rand(
            (self.run_ids.size, per_run), generator=generator, dtype=torch.float64
        )
        starts = torch.floor(u * free[:, None]).to(torch.int64).numpy()
        k = np.repeat(np.arange(self.run_ids.size), per_run)
        self.index = np.column_stack([k, starts.ravel()]).astype(np.int64)

    def __len__(self) -> int:
        return int(self.index.shape[0])

    def __getitem__(self, i: int) -> tuple[torch.Tensor, ...]:
        k, start = (int(v) for v in self.index[i])
        x = self.run_input(k)[:, start : start + self.spec.length]
        return (
            torch.from_numpy(np.ascontiguousarray(x)),
            torch.tensor(self.detect[k]),
            torch.tensor(self.severity[k]),
            torch.from_numpy(self.size[k]),
            torch.from_numpy(self.size_mask[k]),
            torch.tensor(k),
        )

    def run_input(self, k: int) -> NDArray[np.float32]:
        """Return the model input of the run at position ``k`` (through the memo)."""
        hit = self._memo.get(k)
        if hit is not None:
            return hit
        chunk = self._chunk_mates(k)
        names = [*self.channels, *([self.tach] if self.tach else [])]
        raw = self.dataset.load(self.run_ids[chunk], names)
        out = None
        for j, kk in enumerate(chunk):
            tach = raw[j, len(self.channels)] if self.tach else None
            x = model_input(
                raw[j, : len(self.channels)],
                self.dataset.fs,
                self.spec,
                tach=tach,
                rpm=self.rpm[kk],
            )
            if kk == k:
                out = x
            if self._memo_bytes + x.nbytes <= self.cache_bytes:
                self._memo[int(kk)] = x
                self._memo_bytes += x.nbytes
        assert out is not None
        return out

    def _chunk_mates(self, k: int) -> NDArray[np.int64]:
        """Positions of this set's runs stored in the same Zarr chunk as run ``k``."""
        block = int(self.dataset.signals.chunks[0])
        chunk_of = self.run_ids // block
        mates = np.flatnonzero(chunk_of == chunk_of[k])
        return np.array([m for m in mates if m == k or m not in self._memo], np.int64)

    def chunk_of_window(self) -> NDArray[np.int64]:
        """Return the Zarr chunk each current window is read from."""
        block = int(self.dataset.signals.chunks[0])
        return self.run_ids[self.index[:, 0]] // block


class ChunkSampler(Sampler[int]):
    """Random order of a :class:`WindowDataset`'s windows, grouped by chunks.

    The chunks are shuffled, taken ``group`` at a time, and the windows of a
    group are shuffled among themselves; every draw comes from ``generator``.

    Parameters
    ----------
    data : WindowDataset
    generator : torch.Generator
    group : int, default 8
        Chunks mixed together [-].
    """

    def __init__(self, data: WindowDataset, generator: torch.Generator, group: int = 8):
        self.data = data
        self.generator = generator
        self.group = group

    def __len__(self) -> int:
        return len(self.data)

    def __iter__(self) -> Iterator[int]:
        chunk = self.data.chunk_of_window()
        chunks = np.unique(chunk)
        order = chunks[torch.randperm(chunks.size, generator=self.generator).numpy()]
        for g in range(0, order.size, self.group):
            idx = np.flatnonzero(np.isin(chunk, order[g : g + self.group]))
            perm = torch.randperm(idx.size, generator=self.generator).numpy()
            yield from idx[perm].tolist()
