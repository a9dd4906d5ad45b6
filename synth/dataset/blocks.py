"""Blocks: the unit of work of the dataset generator, and where they run.

A :class:`Block` is a fixed range of runs (``[b * block_size, (b + 1) *
block_size)``) and the dataset it is written to; :func:`run_block` simulates
its runs and writes its chunk and record (:mod:`synth.dataset.store`), in
this process, a local process pool (:func:`run_local`) or on a Dask cluster
(:func:`run_dask`). Nothing in a block depends on where it runs, so a
dataset's contents do not depend on the worker count or the scheduler.
"""

from __future__ import annotations

import contextlib
import os
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import (
    FIRST_COMPLETED,
    Executor,
    Future,
    ProcessPoolExecutor,
    wait,
)
from dataclasses import dataclass
from multiprocessing import get_context
from typing import Any

import numpy as np

from synth.dataset import store
from synth.dataset.draw import RunSpec
from synth.dataset.simulator import RunFailed, first_line

__all__ = ["Block", "local_pool", "run_block", "run_dask", "run_local"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Block:
    """One unit of work: a fixed range of runs and where to write them."""

    url: str
    index: int
    specs: tuple[RunSpec, ...]
    simulator: Any
    names: tuple[str, ...]
    units: tuple[str, ...]


def run_block(task: Block) -> dict[str, Any]:
    """Simulate a block, write its chunk and record; return the record.

    Runs in a worker process (or the driver for one worker, or a Dask
    worker): nothing here depends on which.
    """
    t0 = time.perf_counter()
    n_ch, n_s = len(task.names), task.specs[0].n_samples
    data = np.full((len(task.specs), n_ch, n_s), np.nan, dtype=np.float32)
    status, reason, warned = [], [], []
    for j, spec in enumerate(task.specs):
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                out = task.simulator(spec, rng=np.random.default_rng(spec.seed))
            warned.append(sorted({first_line(w.message) for w in caught}))
            sig = np.asarray(out.signals)
            if tuple(out.channel_names) != task.names or tuple(out.units) != task.units:
                raise RuntimeError(
                    f"simulator returned channels {out.channel_names} {out.units}, "
                    f"declared {task.names} {task.units}"
                )
            if sig.shape != (n_ch, n_s):
                raise RuntimeError(
                    f"simulator returned shape {sig.shape}, expected {(n_ch, n_s)}"
                )
            if not np.all(np.isfinite(sig)):
                raise RunFailed("non-finite samples in the simulated signals")
            data[j] = sig
            status.append("ok")
            reason.append("")
        except (RunFailed, ValueError) as exc:  # a refused run never aborts a block
            warned.extend([] for _ in range(j + 1 - len(warned)))
            status.append("failed")
            what = "" if isinstance(exc, RunFailed) else "refused: "
            reason.append(what + (first_line(exc) if str(exc) else type(exc).__name__))
    loc = store.Location(task.url)
    record = {
        "block": task.index,
        "run_id": [s.run_id for s in task.specs],
        "status": status,
        "reason": reason,
        "warnings": warned,
        "seconds": time.perf_counter() - t0,
    }
    return store.write_block(loc, task.index, task.specs[0].run_id, data, record)


@contextlib.contextmanager
def _single_threaded_children() -> Iterator[None]:
    """Let worker processes start with one BLAS/OpenMP thread each."""
    keys = (
        "OMP_NUM_THREADS",
        "OPENBLAS_NUM_THREADS",
        "MKL_NUM_THREADS",
        "NUMBA_NUM_THREADS",
    )
    saved = {k: os.environ.get(k) for k in keys}
    for k in keys:
        os.environ.setdefault(k, "1")
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextlib.contextmanager
def local_pool(workers: int) -> Iterator[ProcessPoolExecutor]:
    """Yield a spawned process pool of ``workers`` single-threaded processes.

    The pool :func:`run_local` would start, opened early so that the driver
    can use it before the blocks (the plan's acceptance checks); on an error
    the work not started is cancelled.
    """
    with _single_threaded_children():
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"))
        try:
            yield pool
        except BaseException:
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        pool.shutdown(wait=True)


def run_local(
    tasks: Sequence[Block],
    workers: int,
    on_done: Callable[[dict[str, Any]], None],
    *,
    pool: Executor | None = None,
) -> None:
    """Run blocks here (one worker) or in a spawned process pool.

    ``on_done`` gets each block's record as it finishes; an interruption
    cancels the blocks not started. ``pool``: a pool to run them in (from
    :func:`local_pool`) instead of a new one.
    """
    if workers <= 1 or len(tasks) <= 1:
        for task in tasks:
            on_done(run_block(task))
        return
    if pool is not None:
        _run_in(pool, tasks, on_done)
        return
    with local_pool(min(workers, len(tasks))) as own:
        _run_in(own, tasks, on_done)


def _run_in(
    pool: Executor, tasks: Sequence[Block], on_done: Callable[[dict[str, Any]], None]
) -> None:
    pending: set[Future[dict[str, Any]]] = {pool.submit(run_block, t) for t in tasks}
    try:
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                on_done(fut.result())
    except BaseException:
        for fut in pending:
            fut.cancel()
        raise


def run_dask(
    tasks: Sequence[Block], scheduler: Any, on_done: Callable[[dict[str, Any]], None]
) -> None:
    """Run blocks on a Dask cluster (scheduler address or ``distributed.Client``).

    The workers write to the dataset directly, so it must be reachable from them.
    """
    from distributed import Client, as_completed

    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    try:
        futures = client.map(run_block, list(tasks), pure=False)
        try:
            for fut in as_completed(futures):
                on_done(fut.result())
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        if own:
            client.close()
