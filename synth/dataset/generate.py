"""The dataset generator: labelled vibration signals over a sampling plan.

:func:`generate_dataset` draws the runs of a :class:`~synth.dataset.plan.Plan`
(:func:`~synth.dataset.draw.draw_runs`), simulates each through a simulator
(:mod:`synth.dataset.simulator`) and writes the dataset described in
:mod:`synth.dataset.store`, block by block (:mod:`synth.dataset.blocks`), in
this process, a local process pool, or on a Dask cluster.

Determinism: a block's contents depend only on the plan, the master seed
and the block index, so the decoded signals and labels are identical whatever
the worker count, scheduler, or number of interruptions. ``resume`` refuses a
dataset written by other code (:func:`code_fingerprint`).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import inspect
import math
import os
import platform
import re
import sys
import time
import warnings
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from typing import Any

import numpy as np
import pandas as pd

from synth import __version__, budget
from synth.dataset import store
from synth.dataset.blocks import Block, local_pool, run_dask, run_local
from synth.dataset.draw import RunSpec, draw_runs
from synth.dataset.integrity import ALGORITHM
from synth.dataset.labels import label_frame
from synth.dataset.plan import Plan
from synth.dataset.simulator import PhysicsSimulator, Simulator
from synth.dataset.verify import verify_dataset
from synth.sensor import FILTERS, Channel

__all__ = ["GenerationReport", "check_dataset", "code_fingerprint", "generate_dataset"]


@dataclass(frozen=True, slots=True, kw_only=True)
class GenerationReport:
    """What :func:`generate_dataset` did.

    Parameters
    ----------
    url : str
        The dataset.
    status : {"complete", "partial"}
    n_runs, n_ok, n_failed, n_pending : int
        Run counts [-].
    blocks_written : int
        Blocks simulated and written by this call [-].
    seconds : float
        Wall-clock time of this call [s].
    failures : tuple of (int, str)
        Failed runs and their reasons.
    """

    url: str
    status: str
    n_runs: int
    n_ok: int
    n_failed: int
    n_pending: int
    blocks_written: int
    seconds: float
    failures: tuple[tuple[int, str], ...] = ()


def _simulator_id(sim: Any) -> str:
    """``module.Class`` of a simulator, by its public path.

    A class defined in ``synth.dataset.simulator`` and exported by
    ``synth.dataset`` is named ``synth.dataset.PhysicsSimulator``: the id
    does not change when a module is split.
    """
    cls = type(sim)
    parts = cls.__module__.split(".")
    while len(parts) > 1:
        parent = sys.modules.get(".".join(parts[:-1]))
        if getattr(parent, cls.__qualname__, None) is not cls:
            break
        parts.pop()
    return f"{'.'.join(parts)}.{cls.__qualname__}"


_NOT_SIGNAL_SOURCES = (
    "cli.py",
    "nonlinear.py",
    "commands",
    "dataset/store.py",
    "dataset/integrity.py",
    "dataset/verify.py",
    "budget.py",
)
"""Sources under synth/ that do not affect a run's signals or labels (with every
``__init__.py``, which only re-exports)."""


def _signal_sources(package: str) -> list[str]:
    """List the synth/ sources that make a run's signals and labels, sorted."""
    out = []
    for root, dirs, files in os.walk(package):
        dirs[:] = sorted(d for d in dirs if not d.startswith(("_", ".")))
        for name in files:
            path = os.path.join(root, name)
            rel = os.path.relpath(path, package).replace(os.sep, "/")
            skip = (
                rel in _NOT_SIGNAL_SOURCES or rel.split("/")[0] in _NOT_SIGNAL_SOURCES
            )
            if name.endswith(".py") and name != "__init__.py" and not skip:
                out.append(path)
    return sorted(out, key=lambda p: os.path.relpath(p, package))


def code_fingerprint(simulator: Any = None) -> dict[str, Any]:
    """Identify the code that makes a dataset's signals, for ``--resume``.

    Parameters
    ----------
    simulator : Simulator, optional
        Default :class:`PhysicsSimulator`. When its class is defined
        outside ``synth``, its module's source is hashed too.

    Returns
    -------
    dict
        ``gearspall_version``; ``sources_sha256``, the SHA-256 of every
        source under ``synth/`` that makes signals or labels (relative path
        and bytes, in path order: the physics, the sensor model, the plan,
        the generator; not the CLI, the nonlinear views, the store or the
        ``__init__`` re-exports) plus the simulator's own module; and the
        versions of numpy, scipy and numba, which can change the last bits
        of a signal too. Two datasets with the same fingerprint, plan and
        seed hold the same signals.
    """
    import numba
    import scipy

    sim = PhysicsSimulator() if simulator is None else simulator
    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    paths = _signal_sources(package)
    with contextlib.suppress(TypeError, OSError):
        own = inspect.getsourcefile(type(sim))
        if own is not None and os.path.abspath(own) not in paths:
            paths.append(os.path.abspath(own))
    digest = hashlib.sha256()
    for path in paths:
        inside = os.path.commonpath([path, package]) == package
        name = os.path.relpath(path, package) if inside else os.path.basename(path)
        digest.update(name.replace(os.sep, "/").encode() + b"\0")
        with open(path, "rb") as f:
            digest.update(f.read())
    return {
        "gearspall_version": __version__,
        "sources_sha256": digest.hexdigest(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
    }


def _default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _manifest(
    plan: Plan, seed: int, channels: Sequence[Channel], simulator: Any, n_records: int
) -> dict[str, Any]:
    import numba
    import scipy
    import zarr

    return {
        "kind": store.MARKER,
        "format_version": store.FORMAT_VERSION,
        "gearspall_version": __version__,
        "created": _now(),
        "updated": _now(),
        "status": "partial",
        "seed": seed,
        "simulator": _simulator_id(simulator),
        "code": code_fingerprint(simulator),
        "plan": plan.to_dict(),
        "n_runs": n_records,
        "n_channels": len(channels),
        "n_samples": plan.n_samples,
        "fs_hz": plan.fs,
        "duration_s": plan.duration,
        "block_size": plan.block_size,
        "n_blocks": math.ceil(n_records / plan.block_size),
        "channels": [
            {
                "name": c.name,
                "unit": c.unit,
                "source": c.source,
                "orientation": c.orientation,
            }
            for c in channels
        ],
        "sensor": {
            "filters": dict(FILTERS),
            "tach": "rising edge through 2.5 V at pinion angle 0 (tooth 0 enters "
            "mesh); the accelerometers are not delayed against it",
        },
        "files": {"signals": f"{store.SIGNALS}/{store.ARRAY}", "labels": store.LABELS},
        "versions": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "zarr": zarr.__version__,
            "numba": numba.__version__,
        },
        "counts": {},
    }


def _code_summary(code: Any) -> str:
    if not isinstance(code, Mapping):
        return "no code fingerprint"
    return (
        f"gearspall {code.get('gearspall_version')}, sources "
        f"{str(code.get('sources_sha256'))[:12]}, numpy {code.get('numpy')}, "
        f"scipy {code.get('scipy')}, numba {code.get('numba')}"
    )


def _finalize(
    loc: store.Location, manifest: dict[str, Any], labels: pd.DataFrame
) -> tuple[dict[str, Any], pd.DataFrame]:
    """Bring labels and manifest up to date with the finished blocks."""
    records = store.done_blocks(loc)
    labels = store.merge_outcomes(labels, list(records.values()))
    labels_sum = store.write_labels(loc, labels)
    counts = labels["status"].value_counts()
    failed = labels[labels["status"] == "failed"]
    complete = len(records) == manifest["n_blocks"]
    manifest = {
        **manifest,
        "status": "complete" if complete else "partial",
        "updated": _now(),
        "counts": {
            "runs": len(labels),
            "ok": int(counts.get("ok", 0)),
            "failed": int(counts.get("failed", 0)),
            "pending": int(counts.get("pending", 0)),
            "healthy": int((~labels["spalled"]).sum()),
            "spalled": int(labels["spalled"].sum()),
            "by_severity": {
                str(k): int(v)
                for k, v in labels["severity_name"].value_counts().sort_index().items()
            },
            "blocks_done": len(records),
            "compute_seconds": float(
                sum(r.get("seconds", 0.0) for r in records.values())
            ),
        },
        "failures": [
            {"run_id": int(i), "reason": str(r)}
            for i, r in zip(failed["run_id"], failed["failure_reason"], strict=True)
        ],
        "checksums": {
            "algorithm": ALGORITHM,
            "blocks": {
                str(b): {"signals": r["signals"], "chunk_bytes": r["chunk_bytes"]}
                for b, r in sorted(records.items())
                if "signals" in r
            },
            "labels": labels_sum,
        },
    }
    loc.write_json(manifest, store.MANIFEST)
    return manifest, labels


@dataclass(frozen=True, slots=True)
class _Request:
    """A checked request: everything :func:`generate_dataset` needs to start."""

    sim: Any
    loc: store.Location
    existing: dict[str, Any] | None
    plan: Plan
    seed: int
    channels: tuple[Channel, ...]
    n_workers: int
    estimate: str


def _prepare(
    out: str | os.PathLike[str],
    plan: Plan | None,
    n: int | None,
    seed: int | None,
    workers: int | None,
    scheduler: Any,
    resume: bool,
    overwrite: bool,
    simulator: Simulator | None,
) -> _Request:
    """Check every argument and the request's size; nothing is read but the target."""
    if resume and overwrite:
        raise ValueError("give resume or overwrite, not both")
    sim: Simulator = PhysicsSimulator() if simulator is None else simulator
    loc = store.Location(out)
    existing = _existing_manifest(loc, resume=resume, overwrite=overwrite)
    # everything is checked before anything is removed or written
    plan, master = _resolve_plan(plan, n, seed, existing)
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    loc.check_writable()
    channels = tuple(sim.channels(plan.sensor_unit))
    n_workers = _default_workers() if workers is None else workers
    estimate = _check_budget(
        loc, plan, len(channels), sim, n_workers=None if scheduler else n_workers
    )
    return _Request(sim, loc, existing, plan, master, channels, n_workers, estimate)


def check_dataset(
    out: str | os.PathLike[str],
    plan: Plan | None = None,
    *,
    n: int | None = None,
    seed: int | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    resume: bool = False,
    overwrite: bool = False,
    simulator: Simulator | None = None,
) -> str:
    """Check a request as :func:`generate_dataset` would, writing nothing.

    Every argument, the plan, the target and the request's size
    (:mod:`synth.budget`) are checked, and a scheduler is contacted; the runs
    are not drawn. Parameters are those of :func:`generate_dataset`.

    Returns
    -------
    str
        One line: runs, blocks, the estimated time and disk space.

    Raises
    ------
    ValueError, OSError
        What :func:`generate_dataset` would raise before writing.
    """
    req = _prepare(out, plan, n, seed, workers, scheduler, resume, overwrite, simulator)
    client = _connect(scheduler)
    if client is not None and client is not scheduler:
        client.close()
    return req.estimate


def generate_dataset(
    out: str | os.PathLike[str],
    plan: Plan | None = None,
    *,
    n: int | None = None,
    seed: int | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    resume: bool = False,
    overwrite: bool = False,
    simulator: Simulator | None = None,
    progress: bool = False,
) -> GenerationReport:
    """Generate (or complete) a dataset.

    Parameters
    ----------
    out : str or path-like
        Dataset directory: a local path or an fsspec URL.
    plan : Plan, optional
        The sampling plan. Default: the dataset's own plan when resuming,
        else :meth:`Plan.default`.
    n : int, optional
        Number of independent runs, overriding ``plan.n_runs``.
    seed : int, optional
        Master seed; default ``plan.seed``, else 0.
    workers : int, optional
        Local worker processes (default: all cores); 1 runs in this process.
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (or client): blocks run on its workers,
        which write to ``out`` directly (it must be reachable from them).
    resume : bool, default False
        Complete the partial dataset at ``out`` (same plan, seed, simulator
        and simulator code, :func:`code_fingerprint`); a complete one is
        left as it is, its files untouched. Nothing at ``out`` is an error.
    overwrite : bool, default False
        Replace an existing dataset at ``out``: only its own entries are
        deleted (other files stay), and only once every argument is checked.
    simulator : Simulator, optional
        Default :class:`PhysicsSimulator`.
    progress : bool, default False
        Show a progress bar with ETA (tqdm, on stderr).

    Returns
    -------
    GenerationReport

    Raises
    ------
    ValueError
        A bad plan or argument, ``out`` is not empty and neither ``resume``
        nor ``overwrite`` is given, nothing to resume, or a resume across a
        change of plan, seed or simulator code; raised before anything is
        removed or written.
    OSError
        ``out`` cannot be written.
    """
    t_start = time.perf_counter()
    req = _prepare(out, plan, n, seed, workers, scheduler, resume, overwrite, simulator)
    sim, loc, existing, plan, master = (
        req.sim,
        req.loc,
        req.existing,
        req.plan,
        req.seed,
    )
    channels, n_workers, estimate = req.channels, req.n_workers, req.estimate
    client = _connect(scheduler)  # before anything is written
    try:
        if progress:
            print(f"dataset {_name(loc)}: {estimate}", file=sys.stderr, flush=True)
        n_blocks = math.ceil(plan.n_records / plan.block_size)
        done = existing is not None and existing.get("status") == "complete"
        early = client is None and n_workers > 1 and n_blocks > 1 and not done
        with (
            local_pool(min(n_workers, n_blocks))
            if early
            else contextlib.nullcontext(None)
        ) as pool:
            # the pool the blocks will run in checks the drawn spalls meanwhile
            mapper = (
                None
                if pool is None
                else functools.partial(
                    pool.map, chunksize=max(1, plan.n_runs // (8 * n_workers))
                )
            )
            specs = draw_runs(plan, master, mapper=mapper)
            labels = label_frame(specs, plan, channels)
            fresh = _manifest(plan, master, channels, sim, len(specs))
            if existing is not None:
                _check_resumable(loc, existing, fresh)
            return _write(
                loc,
                fresh if existing is None else existing,
                plan=plan,
                specs=specs,
                labels=labels,
                channels=channels,
                sim=sim,
                new=existing is None,
                overwrite=overwrite,
                run=(
                    (lambda tasks, on_done: run_dask(tasks, client, on_done))
                    if client is not None
                    else (
                        lambda tasks, on_done: run_local(
                            tasks, n_workers, on_done, pool=pool
                        )
                    )
                ),
                progress=progress,
                t_start=t_start,
            )
    finally:
        if client is not None and client is not scheduler:
            client.close()


def _write(
    loc: store.Location,
    manifest: dict[str, Any],
    *,
    plan: Plan,
    specs: Sequence[RunSpec],
    labels: pd.DataFrame,
    channels: Sequence[Channel],
    sim: Simulator,
    new: bool,
    overwrite: bool,
    run: Any,
    progress: bool,
    t_start: float,
) -> GenerationReport:
    """Lay out (or repair) the dataset, run its pending blocks, finalise it."""
    if overwrite and new and loc.is_dataset():
        store.remove_dataset(loc)  # only the dataset's own entries
    layout: dict[str, Any] = {
        "shape": (len(specs), len(channels), plan.n_samples),
        "block_size": plan.block_size,
        "attributes": {
            "channels": [c.name for c in channels],
            "units": [c.unit for c in channels],
            "fs_hz": plan.fs,
        },
        "manifest": manifest,
    }
    damaged = False
    if new:
        store.create(loc, labels=labels, **layout)
    else:
        damaged = _repair(loc, layout)
    tasks = _pending_blocks(loc, specs, plan.block_size, manifest, sim, channels)
    if not tasks and not damaged and manifest.get("status") == "complete":
        # nothing to do: leave the files as they are
        return _report(loc, manifest, 0, t_start)
    try:
        with _progress(tasks, loc, enabled=progress) as on_done:
            if tasks:
                run(tasks, on_done)
    finally:
        manifest, labels = _finalize(loc, manifest, labels)
    return _report(loc, manifest, len(tasks), t_start)


CONNECT_TIMEOUT = 5.0
"""Seconds to wait for a Dask scheduler before giving up [s]."""


def _connect(scheduler: Any) -> Any:
    """Return a ``distributed.Client`` for ``scheduler`` (None for none).

    An address that does not answer within :data:`CONNECT_TIMEOUT` is a
    one-line :class:`OSError` naming it.
    """
    if scheduler is None:
        return None
    from distributed import Client

    if isinstance(scheduler, Client):
        return scheduler
    try:
        return Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, ValueError, TypeError) as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise OSError(
            f"cannot reach the Dask scheduler at {scheduler} within "
            f"{CONNECT_TIMEOUT:g} s ({why}); is it running, and is the address "
            "right?"
        ) from None


def _name(loc: store.Location) -> str:
    return os.path.basename(loc.root.rstrip("/"))


def _check_budget(
    loc: store.Location,
    plan: Plan,
    n_channels: int,
    sim: Simulator,
    *,
    n_workers: int | None,
) -> str:
    """Refuse a dataset that cannot fit; return a one-line estimate of its cost.

    Lower bounds (:mod:`synth.budget`): the driver holds every record's
    specification and label row; a worker a block's signals and, with the
    physics, the integrator states of one run; the disk the signals
    (float32, compressed at best to half; local directories only); the time
    is drawing the records plus, with the physics, integrating them
    (``n_workers`` None: a Dask cluster of unknown size, no time limit).
    """
    n = plan.n_records
    physics = isinstance(sim, PhysicsSimulator)
    steps = budget.integrator_steps(plan.duration, plan.fs) if physics else 0.0
    block = plan.block_size * n_channels * plan.n_samples * 4.0
    per_worker = block + (plan.n_samples * budget.BYTES_PER_SAMPLE if physics else 0)
    n_blocks = math.ceil(n / plan.block_size)
    local = n_workers if n_workers is not None else 0
    memory = n * budget.BYTES_PER_RECORD + min(local, n_blocks) * per_worker
    disk = 0.5 * n * n_channels * plan.n_samples * 4.0
    draw = n * budget.SECONDS_PER_RECORD
    cpu = n * steps / budget.STEPS_PER_SECOND
    wall = draw + (cpu / n_workers if n_workers else 0.0)
    what = (
        f"{n} runs of {plan.duration:g} s at {plan.fs:g} Hz"
        if n_workers is None or n_workers == 1
        else f"{n} runs of {plan.duration:g} s at {plan.fs:g} Hz on {n_workers} workers"
    )
    budget.check_fits(
        what,
        memory=memory,
        seconds=wall,
        disk=disk,
        disk_path=loc.root if loc.local else None,
        hint="fewer runs (--n, n_runs) or shorter ones (duration_s)",
    )
    where = f" on {n_workers} workers" if n_workers else " of drawing, then the cluster"
    return (
        f"{n} runs of {plan.duration:g} s in {n_blocks} blocks; estimated at least "
        f"{budget.format_seconds(wall)}{where}, {budget.format_bytes(disk)} on disk"
    )


def _existing_manifest(
    loc: store.Location, *, resume: bool, overwrite: bool
) -> dict[str, Any] | None:
    """Return the manifest to resume, None for a new dataset.

    Nothing is written here: a directory in the way is refused, not removed.
    """
    if resume:
        if loc.is_empty():
            raise ValueError(f"nothing to resume at {loc.url}: it holds no dataset")
        if not loc.is_dataset():
            raise ValueError(f"cannot resume {loc.url}: it is not a gearspall dataset")
        return store.read_manifest(loc, fallback=True)
    if not loc.is_empty():
        if not loc.is_dataset():
            raise ValueError(
                f"{loc.url} is not empty and is not a gearspall dataset; "
                "refusing to write into it"
            )
        if not overwrite:
            raise ValueError(
                f"{loc.url} already holds a dataset: pass --resume to "
                "complete it or --overwrite to replace it"
            )
    return None


def _repair(loc: store.Location, layout: dict[str, Any]) -> bool:
    """Make a dataset to resume whole again; return whether anything was damaged.

    Verifies it fully (:func:`~synth.dataset.verify.verify_dataset`); a block
    whose chunk or record is missing or fails its checksum loses both, so it
    is simulated again; a missing signal array is created afresh (every block
    is then redone). Labels and manifest are rewritten by :func:`_finalize`.
    """
    check = verify_dataset(loc.url)
    if check.ok:
        return False
    warnings.warn(
        f"{loc.url}: repairing {len(check.problems)} damaged "
        f"file{'s' if len(check.problems) > 1 else ''} "
        f"({', '.join(p.path for p in check.problems[:3])}"
        f"{', ...' if len(check.problems) > 3 else ''})",
        UserWarning,
        stacklevel=3,
    )
    if check.signals_missing:
        loc.remove(store.SIGNALS)
        loc.remove(store.BLOCKS)
        store.create_signals(loc, **layout)
        return True
    for b in check.damaged_blocks:
        loc.remove(store.BLOCKS, f"{b:06d}.json")
        loc.remove(store.chunk_path(b))
    return True


def _resolve_plan(
    plan: Plan | None,
    n: int | None,
    seed: int | None,
    existing: Mapping[str, Any] | None,
) -> tuple[Plan, int]:
    """Return the plan and master seed (a resumed dataset's own by default)."""
    if existing is not None:
        if plan is None:
            plan = Plan.from_dict(existing["plan"])
        seed = existing["seed"] if seed is None else seed
    plan = Plan.default() if plan is None else plan
    if n is not None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ValueError(f"n must be an integer >= 0, got {n!r}")
        plan = _resized(plan, n)
    master = seed if seed is not None else (plan.seed if plan.seed is not None else 0)
    if isinstance(master, bool) or not isinstance(master, int) or master < 0:
        raise ValueError(f"seed must be an integer >= 0, got {master!r}")
    return plan, master


def _resized(plan: Plan, n: int) -> Plan:
    """Return the plan with ``n`` independent runs.

    A plan's severity balance (``severity.min_runs`` / ``max_ratio``) is
    specified for its own size; at another size it is not checked (a warning
    says so), and the manifest keeps the plan as generated.
    """
    if n == plan.n_runs:
        return plan
    balance = plan.severity_min_runs or plan.severity_max_ratio is not None
    if balance and plan.format_version >= 2:
        warnings.warn(
            f"the plan's severity balance (min_runs {plan.severity_min_runs}, "
            f"max_ratio {plan.severity_max_ratio}) is specified for n_runs = "
            f"{plan.n_runs}; not checked at n = {n}",
            UserWarning,
            stacklevel=3,
        )
        return replace(plan, n_runs=n, severity_min_runs=0, severity_max_ratio=None)
    return replace(plan, n_runs=n)


def _check_resumable(
    loc: store.Location, existing: Mapping[str, Any], fresh: Mapping[str, Any]
) -> None:
    """Refuse to resume across a change of code, plan, seed or simulator."""
    if existing.get("code") != fresh["code"]:
        raise ValueError(
            f"cannot resume {loc.url}: it was written by other simulator code "
            f"({_code_summary(existing.get('code'))}; this is "
            f"{_code_summary(fresh['code'])}), so its runs would mix versions; "
            "regenerate it with --overwrite"
        )
    for key in ("plan", "seed", "simulator", "n_runs", "channels"):
        if existing.get(key) != fresh[key]:
            raise ValueError(
                f"cannot resume {loc.url}: its {key} differs from the "
                "one asked for (resume with the same plan, --n and "
                "--seed, or --overwrite)"
            )


def _pending_blocks(
    loc: store.Location,
    specs: Sequence[RunSpec],
    block_size: int,
    manifest: Mapping[str, Any],
    simulator: Simulator,
    channels: Sequence[Channel],
) -> list[Block]:
    """Return the blocks without a record yet, in block order."""
    done = store.done_blocks(loc)
    return [
        Block(
            url=loc.url,
            index=b,
            specs=tuple(specs[b * block_size : (b + 1) * block_size]),
            simulator=simulator,
            names=tuple(c.name for c in channels),
            units=tuple(c.unit for c in channels),
        )
        for b in range(manifest["n_blocks"])
        if b not in done
    ]


@contextlib.contextmanager
def _progress(
    tasks: Sequence[Block], loc: store.Location, *, enabled: bool
) -> Iterator[Any]:
    """Yield the per-block callback; with ``enabled``, a tqdm bar with ETA."""
    bar = None
    if enabled:
        from tqdm.auto import tqdm

        bar = tqdm(
            total=sum(len(t.specs) for t in tasks),
            unit="run",
            desc=f"dataset {os.path.basename(loc.root.rstrip('/'))}",
            smoothing=0.1,
        )
    n_failed = [0]
    # the simulator's warnings, caught per run in the workers: one line per
    # kind at the end (kinds differ only in their numbers), not one per run
    kinds: dict[str, tuple[str, int]] = {}

    def on_done(record: dict[str, Any]) -> None:
        n_failed[0] += record["status"].count("failed")
        for messages in record.get("warnings", ()):
            for key in {_warning_kind(m): m for m in messages}.items():
                example, count = kinds.get(key[0], (key[1], 0))
                kinds[key[0]] = (example, count + 1)
        if bar is not None:
            bar.update(len(record["run_id"]))
            if n_failed[0]:
                bar.set_postfix(failed=n_failed[0])

    try:
        yield on_done
    finally:
        if bar is not None:
            bar.close()
        n_runs = sum(len(t.specs) for t in tasks)
        for example, count in kinds.values():
            warnings.warn(
                f"{count} of {n_runs} runs: {example}"
                + (" (the run's own numbers in its block record)" if count > 1 else ""),
                UserWarning,
                stacklevel=2,
            )


def _warning_kind(message: str) -> str:
    """Return a warning's message with its numbers blanked (its kind)."""
    return re.sub(r"[-+]?\d[\d.]*(?:[eE][-+]?\d+)?", "#", message)


def _report(
    loc: store.Location, manifest: Mapping[str, Any], blocks: int, t_start: float
) -> GenerationReport:
    counts = manifest["counts"]
    return GenerationReport(
        url=loc.url,
        status=manifest["status"],
        n_runs=counts["runs"],
        n_ok=counts["ok"],
        n_failed=counts["failed"],
        n_pending=counts["pending"],
        blocks_written=blocks,
        seconds=time.perf_counter() - t_start,
        failures=tuple((f["run_id"], f["reason"]) for f in manifest["failures"]),
    )
