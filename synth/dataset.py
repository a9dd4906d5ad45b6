"""The dataset generator: labelled vibration signals over a sampling plan.

:func:`generate_dataset` draws the runs of a :class:`~synth.plan.Plan`
(:func:`~synth.plan.draw_runs`), simulates each through a *simulator* and
writes the dataset described in :mod:`synth.store`, block by block, in this
process, a local process pool, or on a Dask cluster.

The simulator is pluggable. It is any picklable callable

``simulator(spec: RunSpec, *, rng: numpy.random.Generator) -> RunSignals``

with a method ``channels(unit) -> tuple[Channel, ...]`` declaring the stored
channels. ``rng`` is ``numpy.random.default_rng(spec.seed)``, so a run is a
function of its label row alone; it raises :class:`RunFailed` for a run that
cannot be simulated (a diverged integration), which is recorded, not fatal.

* :class:`PhysicsSimulator` (the default): :func:`synth.dynamics.simulate`
  at the integrator's rate, then the sensor model of :mod:`synth.sensor`.
  :func:`simulate_physics` is the one place where a run's parameters meet
  the physics.
* :class:`ToySimulator`: a **test double**, a cheap synthetic signal (mesh
  harmonics, shaft-rate modulation, a once-per-revolution burst when
  spalled) through the same sensor model. It is not a gear model; it exists
  so the machinery (determinism, resume, parallelism, failures) can be
  tested in seconds.

Determinism: a block's contents depend only on the plan, the master seed
and the block index (blocks are fixed runs ``[b * block_size, (b + 1) *
block_size)``), so the decoded signals and labels are identical whatever the
worker count, scheduler, or number of interruptions.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import inspect
import math
import os
import platform
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field, fields, replace
from datetime import UTC, datetime
from multiprocessing import get_context
from typing import Any, NamedTuple, Protocol

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from synth import __version__, store
from synth.params import GearPair
from synth.plan import Plan, RunSpec, draw_runs
from synth.sensor import FILTERS, Channel, SensorModel, channels_for

__all__ = [
    "GenerationReport",
    "PhysicsSimulator",
    "RunFailed",
    "RunSignals",
    "Simulator",
    "ToySimulator",
    "code_fingerprint",
    "generate_dataset",
    "label_frame",
    "physics_response",
    "resimulate",
    "simulate_physics",
]


class RunFailed(Exception):
    """A run could not be simulated (e.g. its integration diverged); reason kept."""


class RunSignals(NamedTuple):
    """What a simulator returns for one run."""

    signals: NDArray[np.float32]
    """Shape (n_channels, n_samples), in the channels' units."""
    channel_names: tuple[str, ...]
    units: tuple[str, ...]


class Simulator(Protocol):
    """The contract of a pluggable simulator (see the module docstring)."""

    def channels(self, unit: str) -> tuple[Channel, ...]:
        """Return the stored channels, in order, with accelerations in ``unit``."""
        ...

    def __call__(self, spec: RunSpec, *, rng: np.random.Generator) -> RunSignals:
        """Simulate one run."""
        ...


# --------------------------------------------------------------------------- #
# Simulators
# --------------------------------------------------------------------------- #
def _sensor(spec: RunSpec) -> SensorModel:
    return SensorModel(
        fs=spec.fs,
        resonance_frequency=spec.resonance_frequency,
        resonance_damping=spec.resonance_damping,
        snr_db=spec.snr_db,
        unit=spec.sensor_unit,
    )


@functools.lru_cache(maxsize=4)
def _gear_pair(name: str) -> GearPair:
    if name != "paper":
        raise ValueError(f"unknown gear pair {name!r}")
    return GearPair.paper()


def _speed_profile(spec: RunSpec, settle: float) -> tuple[float, Any]:
    """(speed_rpm at the simulator's t = 0, SpeedProfile) for a run.

    Ramps are laid so that the *stored* record runs from (1 -/+ v) to
    (1 +/- v) times the mean speed, the sensor's settling margins (``settle``
    seconds before and after the record) on the same line.
    """
    from synth.dynamics import SpeedProfile

    mean, v, kind = spec.speed_rpm, spec.speed_variation, spec.speed_profile
    if kind == "constant" or v == 0:
        return mean, SpeedProfile()
    if kind == "fluctuation":
        return mean, SpeedProfile(
            kind="fluctuation",
            fluctuation=v,
            fluctuation_hz=spec.speed_fluctuation_frequency,
        )
    sign = 1.0 if kind == "ramp_up" else -1.0
    start, end = mean * (1 - sign * v), mean * (1 + sign * v)
    slope = (end - start) / spec.duration
    return start - slope * settle, SpeedProfile(
        kind="ramp", end_rpm=end + slope * settle
    )


def simulate_physics(spec: RunSpec, *, rng: np.random.Generator) -> RunSignals:
    """Simulate one run with the 6-DOF physics and the sensor model.

    This is the single binding between a :class:`~synth.plan.RunSpec` and
    :func:`synth.dynamics.simulate` (docs/synth_api.md).

    Parameters
    ----------
    spec : RunSpec
        The run (SI units).
    rng : numpy.random.Generator
        ``default_rng(spec.seed)``: the sensor noise.

    Returns
    -------
    RunSignals
        float32 (5, n_samples): four housing accelerometers and the tach.

    Raises
    ------
    RunFailed
        If the integration diverges (:class:`synth.dynamics.IntegrationError`),
        or the physics or the sensor model refuses the run's parameters (a
        ``ValueError``, e.g. a spall that reaches the root fillet).

    Notes
    -----
    Mapping of the drawn parameters: ``load_torque`` is the gear's load
    torque T_b, so the input torque is T_b r_bp / r_bg (``Load(torque=...)``);
    support stiffness and damping ratio are the simulator's defaults times
    the drawn factors; both flanks get the drawn R_a and D
    (``Backlash(half_gap=backlash, ...)``); ``ManufacturingErrors`` take the
    drawn eccentricities, with phases and the pitch-error random walk drawn
    from ``default_rng(spec.pair_seed)`` (so the records of a progression
    share them). The dynamics run at the integrator's rate
    (``resample=False``) for ``sensor.settle_time`` more than the record
    at each end; the sensor filters that, samples it at ``spec.fs`` and
    drops the margins (see :func:`physics_response`).
    """
    response, sensor = physics_response(spec)
    acc = np.stack([getattr(response, c.source) for c in sensor.channels[:-1]])
    try:
        signals = sensor.measure(
            acc, response.theta_p, fs_in=response.fs, n_samples=spec.n_samples, rng=rng
        )
    except ValueError as exc:
        raise RunFailed(f"sensor model refused the run: {_first_line(exc)}") from exc
    ch = sensor.channels
    return RunSignals(signals, tuple(c.name for c in ch), tuple(c.unit for c in ch))


def _first_line(exc: BaseException) -> str:
    return (str(exc).splitlines() or [type(exc).__name__])[0]


def physics_response(spec: RunSpec) -> tuple[Any, SensorModel]:
    """Run the dynamics of one run: the response the sensor model records.

    Parameters
    ----------
    spec : RunSpec
        The run (SI units).

    Returns
    -------
    response : synth.dynamics.Response
        At the integrator rate, ``sensor.settle_samples`` output samples
        longer than the record at each end; the record starts at input
        sample ``round(sensor.settle_samples * response.fs / spec.fs)``.
    sensor : SensorModel
        The run's sensor model.

    Raises
    ------
    RunFailed
        As :func:`simulate_physics`.
    """
    from synth.dynamics import (
        Backlash,
        IntegrationError,
        Load,
        ManufacturingErrors,
        Support,
        TransmissionError,
        simulate,
    )

    pair = _gear_pair(spec.pair)
    try:
        sensor = _sensor(spec)
    except ValueError as exc:
        raise RunFailed(f"sensor model refused the run: {_first_line(exc)}") from exc
    n_pre = sensor.settle_samples
    settle = n_pre / spec.fs
    start_rpm, profile = _speed_profile(spec, settle)
    errors = ManufacturingErrors.random(
        np.random.default_rng(spec.pair_seed),
        pair,
        eccentricity=0.0,
        pitch_error_rms=spec.pitch_error,
    )
    errors = replace(
        errors,
        eccentricity_pinion=spec.eccentricity_pinion,
        eccentricity_gear=spec.eccentricity_gear,
    )
    support = Support()
    ratio = pair.pinion.base_radius / pair.gear.base_radius
    try:
        response = simulate(
            pair,
            spec.spall(),
            speed_rpm=start_rpm,
            duration=sensor.total_samples(spec.n_samples) / spec.fs,
            fs=spec.fs,
            load=Load(torque=spec.load_torque * ratio),
            support=replace(
                support,
                stiffness=support.stiffness * spec.support_stiffness_factor,
                damping_ratio=support.damping_ratio * spec.support_damping_factor,
            ),
            backlash=replace(
                Backlash(),
                half_gap=spec.backlash,
                roughness=(spec.roughness, spec.roughness),
                fractal_dimension=(spec.fractal_dimension,) * 2,
            ),
            transmission_error=TransmissionError(amplitude=spec.te_amplitude),
            errors=errors,
            profile=profile,
            resample=False,
        )
    except IntegrationError as exc:
        raise RunFailed(_first_line(exc)) from exc
    except ValueError as exc:  # the physics refuses the parameters
        raise RunFailed(f"physics refused the run: {_first_line(exc)}") from exc
    return response, sensor


@dataclass(frozen=True, slots=True, kw_only=True)
class PhysicsSimulator:
    """The default simulator: :func:`simulate_physics`."""

    def channels(self, unit: str) -> tuple[Channel, ...]:
        """Return the stored channels (:data:`synth.sensor.CHANNELS`) in ``unit``."""
        return channels_for(unit)

    def __call__(self, spec: RunSpec, *, rng: np.random.Generator) -> RunSignals:
        """Simulate one run, see :func:`simulate_physics`."""
        return simulate_physics(spec, rng=rng)


@dataclass(frozen=True, slots=True, kw_only=True)
class ToySimulator:
    """Test double for the physics: cheap, deterministic, *not* a gear model.

    A synthetic acceleration (mesh harmonics whose level grows with load,
    once-per-revolution modulation from the eccentricities, a decaying
    burst each time the spalled tooth passes, scaled by the removed
    volume, and a little broadband content from ``rng``) at ``oversample``
    times the output rate, passed through the real sensor model. The output
    depends only on the run's label row.

    Parameters
    ----------
    oversample : int, default 4
        "Integrator" rate as a multiple of the output rate [-].
    fail_runs : frozenset of int, default frozenset()
        Run ids that raise :class:`RunFailed` (failure injection).
    delay : float, default 0.0
        Seconds to sleep per run (makes interruption tests reliable) [s].
    """

    oversample: int = 4
    fail_runs: frozenset[int] = field(default_factory=frozenset)
    delay: float = 0.0

    def channels(self, unit: str) -> tuple[Channel, ...]:
        """Return the stored channels (:data:`synth.sensor.CHANNELS`) in ``unit``."""
        return channels_for(unit)

    def __call__(self, spec: RunSpec, *, rng: np.random.Generator) -> RunSignals:
        """Make one run's synthetic signals."""
        if spec.run_id in self.fail_runs:
            raise RunFailed(f"toy simulator: injected failure of run {spec.run_id}")
        if self.delay:
            time.sleep(self.delay)
        pair = _gear_pair(spec.pair)
        sensor = _sensor(spec)
        fs_in = spec.fs * self.oversample
        t = np.arange(sensor.total_samples(spec.n_samples) * self.oversample) / fs_in
        theta = 2 * np.pi * spec.speed_rpm / 60.0 * t
        z = pair.z_pinion
        phases = np.random.default_rng(spec.pair_seed).uniform(0, 2 * np.pi, 8)
        level = 1.0 + spec.load_torque / 100.0
        mod = 1.0 + 1e4 * spec.eccentricity_pinion * np.sin(theta + phases[0])
        mesh = sum(level / h * np.sin(h * z * theta + phases[h]) for h in (1, 2, 3))
        acc = mod * mesh
        if spec.spalled:
            since = np.mod(theta - 2 * np.pi * spec.spall_tooth / z, 2 * np.pi)
            dt = since / (2 * np.pi * spec.speed_rpm / 60.0)
            burst = np.exp(-dt * 800.0) * np.sin(2 * np.pi * 2500.0 * dt)
            acc = acc + 1e8 * spec.spall().removed_volume * burst
        acc = acc + 0.05 * rng.standard_normal(acc.shape)
        gains = np.array([1.0, 0.8, 0.6, 0.5])[:, np.newaxis]
        signals = sensor.measure(
            gains * acc, theta, fs_in=fs_in, n_samples=spec.n_samples, rng=rng
        )
        ch = sensor.channels
        return RunSignals(signals, tuple(c.name for c in ch), tuple(c.unit for c in ch))


def resimulate(
    spec: RunSpec | Mapping[str, Any], simulator: Simulator | None = None
) -> NDArray[np.float32]:
    """Simulate a run again from its label row (or spec): its stored signals.

    Parameters
    ----------
    spec : RunSpec or mapping
        A :class:`RunSpec` or a label row (``labels.loc[run_id]``).
    simulator : Simulator, optional
        Default :class:`PhysicsSimulator`.

    Returns
    -------
    ndarray of float32, shape (n_channels, n_samples)
    """
    if not isinstance(spec, RunSpec):
        spec = RunSpec.from_row(spec)
    sim = PhysicsSimulator() if simulator is None else simulator
    return sim(spec, rng=np.random.default_rng(spec.seed)).signals


# --------------------------------------------------------------------------- #
# Labels
# --------------------------------------------------------------------------- #
def label_frame(
    specs: Sequence[RunSpec], plan: Plan, channels: Sequence[Channel]
) -> pd.DataFrame:
    """Label rows of planned runs (status ``pending``).

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs, in run-id order.
    plan : Plan
        Their plan (gear pair and severity bins).
    channels : sequence of Channel
        The stored channels.

    Returns
    -------
    pandas.DataFrame
        One row per run: every :class:`RunSpec` field (SI), then
        ``spall_x_end`` [m], ``removed_volume`` [m^3], ``severity`` (0 =
        healthy) and ``severity_name``, ``input_torque`` [N m],
        ``shaft_frequency_hz`` (pinion), ``gear_shaft_frequency_hz``,
        ``mesh_frequency_hz``, ``fault_frequency_hz`` (the spalled pinion's
        rotation frequency; all at the mean speed), ``n_samples``, ``channel_names`` and
        ``channel_units`` (comma-separated), ``channel_orientations`` (where
        each sensor sits and which way it points, joined by " | "),
        ``status``, ``failure_reason``.
    """
    pair = plan.gear_pair()
    frame = pd.DataFrame(
        [{f.name: getattr(s, f.name) for f in fields(RunSpec)} for s in specs]
    )
    w, ang = frame["spall_width"].to_numpy(), frame["spall_angle"].to_numpy()
    frame["spall_x_end"] = frame["spall_x_start"].to_numpy() + w * np.cos(ang)
    vol = np.array([s.spall().removed_volume if s.spalled else math.nan for s in specs])
    frame["removed_volume"] = vol
    sev = [plan.severity(v) for v in vol]
    names = ("healthy", *plan.severity_names)
    frame["severity"] = np.asarray(sev, dtype=np.int64)
    frame["severity_name"] = [names[k] for k in sev]
    frame["input_torque"] = frame["load_torque"] * (
        pair.pinion.base_radius / pair.gear.base_radius
    )
    f_r = frame["speed_rpm"] / 60.0
    frame["shaft_frequency_hz"] = f_r
    frame["gear_shaft_frequency_hz"] = f_r / pair.gear_ratio
    frame["mesh_frequency_hz"] = f_r * pair.z_pinion
    frame["fault_frequency_hz"] = f_r
    frame["n_samples"] = plan.n_samples
    frame["channel_names"] = ",".join(c.name for c in channels)
    frame["channel_units"] = ",".join(c.unit for c in channels)
    frame["channel_orientations"] = " | ".join(c.orientation for c in channels)
    frame["status"] = "pending"
    frame["failure_reason"] = ""
    return frame


# --------------------------------------------------------------------------- #
# Blocks
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, slots=True, kw_only=True)
class _Block:
    """One unit of work: a fixed range of runs and where to write them."""

    url: str
    index: int
    specs: tuple[RunSpec, ...]
    simulator: Any
    names: tuple[str, ...]
    units: tuple[str, ...]


def _run_block(task: _Block) -> dict[str, Any]:
    """Simulate a block, write its chunk and record; return the record.

    Runs in a worker process (or the driver for one worker, or a Dask
    worker): nothing here depends on which.
    """
    t0 = time.perf_counter()
    n_ch, n_s = len(task.names), task.specs[0].n_samples
    data = np.full((len(task.specs), n_ch, n_s), np.nan, dtype=np.float32)
    status, reason = [], []
    for j, spec in enumerate(task.specs):
        try:
            out = task.simulator(spec, rng=np.random.default_rng(spec.seed))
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
            status.append("failed")
            what = "" if isinstance(exc, RunFailed) else "refused: "
            reason.append(what + (_first_line(exc) if str(exc) else type(exc).__name__))
    loc = store.Location(task.url)
    record = {
        "block": task.index,
        "run_id": [s.run_id for s in task.specs],
        "status": status,
        "reason": reason,
        "seconds": time.perf_counter() - t0,
    }
    store.write_block(loc, task.index, task.specs[0].run_id, data, record)
    return record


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


def _run_local(
    tasks: Sequence[_Block], workers: int, on_done: Callable[[dict[str, Any]], None]
) -> None:
    if workers <= 1 or len(tasks) <= 1:
        for task in tasks:
            on_done(_run_block(task))
        return
    with (
        _single_threaded_children(),
        ProcessPoolExecutor(
            max_workers=min(workers, len(tasks)), mp_context=get_context("spawn")
        ) as pool,
    ):
        pending: set[Future[dict[str, Any]]] = {
            pool.submit(_run_block, t) for t in tasks
        }
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    on_done(fut.result())
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise


def _run_dask(
    tasks: Sequence[_Block], scheduler: Any, on_done: Callable[[dict[str, Any]], None]
) -> None:
    from distributed import Client, as_completed

    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    try:
        futures = client.map(_run_block, list(tasks), pure=False)
        try:
            for fut in as_completed(futures):
                on_done(fut.result())
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        if own:
            client.close()


# --------------------------------------------------------------------------- #
# The driver
# --------------------------------------------------------------------------- #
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
    cls = type(sim)
    return f"{cls.__module__}.{cls.__qualname__}"


_NOT_SIGNAL_SOURCES = ("__init__.py", "cli.py", "store.py")
"""synth/*.py files that do not affect a run's signals or labels."""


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
        ``synth/*.py`` file except ``__init__``, ``cli`` and ``store``
        (name and bytes, in name order: the physics, the sensor model, the
        plan and this module) plus the simulator's own module; and the
        versions of numpy, scipy and numba, which can change the last bits
        of a signal too. Two datasets with the same fingerprint, plan and
        seed hold the same signals.
    """
    import numba
    import scipy

    sim = PhysicsSimulator() if simulator is None else simulator
    package = os.path.dirname(os.path.abspath(__file__))
    paths = sorted(
        os.path.join(package, f)
        for f in os.listdir(package)
        if f.endswith(".py") and f not in _NOT_SIGNAL_SOURCES
    )
    with contextlib.suppress(TypeError, OSError):
        own = inspect.getsourcefile(type(sim))
        if own is not None and os.path.dirname(os.path.abspath(own)) != package:
            paths.append(os.path.abspath(own))
    digest = hashlib.sha256()
    for path in paths:
        digest.update(os.path.basename(path).encode() + b"\0")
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
    }
    store.write_labels(loc, labels)
    loc.write_json(manifest, store.MANIFEST)
    return manifest, labels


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
    if resume and overwrite:
        raise ValueError("give resume or overwrite, not both")
    sim: Simulator = PhysicsSimulator() if simulator is None else simulator
    loc = store.Location(out)
    existing = None
    if resume:
        if loc.is_empty():
            raise ValueError(f"nothing to resume at {loc.url}: it holds no dataset")
        if not loc.is_dataset():
            raise ValueError(f"cannot resume {loc.url}: it is not a gearspall dataset")
        existing = loc.read_json(store.MANIFEST)
    elif not loc.is_empty():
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
    # everything is checked before anything is removed or written
    if existing is not None:
        if plan is None:
            plan = Plan.from_dict(existing["plan"])
        seed = existing["seed"] if seed is None else seed
    plan = Plan.default() if plan is None else plan
    if n is not None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ValueError(f"n must be an integer >= 0, got {n!r}")
        plan = replace(plan, n_runs=n)
    master = seed if seed is not None else (plan.seed if plan.seed is not None else 0)
    if isinstance(master, bool) or not isinstance(master, int) or master < 0:
        raise ValueError(f"seed must be an integer >= 0, got {master!r}")
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    channels = sim.channels(plan.sensor_unit)
    specs = draw_runs(plan, master)
    labels = label_frame(specs, plan, channels)
    fresh = _manifest(plan, master, channels, sim, len(specs))
    if existing is not None:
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
    manifest = fresh if existing is None else existing
    if overwrite and existing is None and loc.is_dataset():
        store.remove_dataset(loc)  # only the dataset's own entries
    if not store.laid_out(loc):
        store.create(
            loc,
            shape=(len(specs), len(channels), plan.n_samples),
            block_size=plan.block_size,
            attributes={
                "channels": [c.name for c in channels],
                "units": [c.unit for c in channels],
                "fs_hz": plan.fs,
            },
            labels=labels,
            manifest=manifest,
        )
    done = store.done_blocks(loc)
    bs = plan.block_size
    names = tuple(c.name for c in channels)
    units = tuple(c.unit for c in channels)
    tasks = [
        _Block(
            url=loc.url,
            index=b,
            specs=tuple(specs[b * bs : (b + 1) * bs]),
            simulator=sim,
            names=names,
            units=units,
        )
        for b in range(manifest["n_blocks"])
        if b not in done
    ]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(
            total=sum(len(t.specs) for t in tasks),
            unit="run",
            desc=f"dataset {os.path.basename(loc.root.rstrip('/'))}",
            smoothing=0.1,
        )
    n_failed = [0]

    def on_done(record: dict[str, Any]) -> None:
        n_failed[0] += record["status"].count("failed")
        if bar is not None:
            bar.update(len(record["run_id"]))
            if n_failed[0]:
                bar.set_postfix(failed=n_failed[0])

    if not tasks and manifest.get("status") == "complete":
        counts = manifest["counts"]  # nothing to do: leave the files as they are
        return GenerationReport(
            url=loc.url,
            status="complete",
            n_runs=counts["runs"],
            n_ok=counts["ok"],
            n_failed=counts["failed"],
            n_pending=counts["pending"],
            blocks_written=0,
            seconds=time.perf_counter() - t_start,
            failures=tuple((f["run_id"], f["reason"]) for f in manifest["failures"]),
        )
    try:
        if not tasks:
            pass
        elif scheduler is not None:
            _run_dask(tasks, scheduler, on_done)
        else:
            _run_local(
                tasks, _default_workers() if workers is None else workers, on_done
            )
    finally:
        if bar is not None:
            bar.close()
        manifest, labels = _finalize(loc, manifest, labels)
    counts = manifest["counts"]
    return GenerationReport(
        url=loc.url,
        status=manifest["status"],
        n_runs=counts["runs"],
        n_ok=counts["ok"],
        n_failed=counts["failed"],
        n_pending=counts["pending"],
        blocks_written=len(tasks),
        seconds=time.perf_counter() - t_start,
        failures=tuple((f["run_id"], f["reason"]) for f in manifest["failures"]),
    )
