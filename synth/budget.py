"""What a request costs before it starts: memory, disk and time estimates.

The commands (``simulate``, ``bifurcation``, ``dataset``) call these before
any work, so that a request that cannot fit on this machine is refused in
one line saying how much it would take, instead of ending in a
``MemoryError`` or running for years. The estimates are *lower bounds*
built from constants measured on the development machine (2 cores, noted
below), so a refusal is certain and an accepted request may still take
longer than estimated.

Measured (``python -c`` on GearPair.paper(), Table 1's spall, load average
about 6 on 2 cores; the figures of docs/reliability in the issue-12 note):

* the integrator step of the paper pair is 1.11e-5 s whatever the speed
  (the accuracy bound ω_max h <= 0.35), or 1/fs if smaller;
* ``simulate`` keeps 123-171 bytes per integrator step at its peak; the
  bound used is what no integrator can avoid, the result: 15 float64
  channels per output sample (:data:`BYTES_PER_SAMPLE`);
* the integrator advances 1.9e5-2.4e5 steps per second on one loaded core
  (the README's 0.34 CPU-seconds per 2.2 s benchmark run is 5.8e5 on an
  idle one); the bound used is 2e6;
* ``draw_runs`` takes about 0.03 s per record of the benchmark plan (the
  spall-fit check of each spalled run) and the driver holds about 7 kB
  per record (run specification and label row).
"""

from __future__ import annotations

import math
import os
import shutil

__all__ = [
    "BYTES_PER_RECORD",
    "BYTES_PER_SAMPLE",
    "MAX_SECONDS",
    "STEPS_PER_SECOND",
    "available_memory",
    "check_fits",
    "format_bytes",
    "format_seconds",
    "free_disk",
    "integrator_steps",
]

MAX_STEP = 1.2e-5
"""Largest integrator step of the paper pair [s] (measured 1.11e-5 s)."""

BYTES_PER_SAMPLE = 15 * 8.0
"""Memory of a simulation per output sample, at least [B]: the ``Response``'s
15 float64 channels (measured: 123-171 B per integrator step, several steps
per sample)."""

STEPS_PER_SECOND = 2e6
"""Integrator steps per second on one core, at most [1/s] (measured 1.9e5-5.8e5)."""

SECONDS_PER_RECORD = 0.01
"""Drawing one record of a plan takes at least this [s] (measured about 0.03)."""

BYTES_PER_RECORD = 4000.0
"""Driver memory per record of a dataset, at least [B] (measured about 7 kB)."""

MAX_SECONDS = 30 * 86400.0
"""Longest estimated wall time a command accepts [s]: 30 days."""


def format_bytes(n: float) -> str:
    """Write a byte count with a decimal prefix: ``1.2e13`` -> ``"12 TB"``."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if abs(n) < 1000 or unit == "PB":
            break
        n /= 1000.0
    return f"{n:.3g} {unit}" if unit != "PB" or n < 1e4 else f"{n:.2g} PB"


def format_seconds(s: float) -> str:
    """Write a duration readably: ``90`` -> ``"1.5 min"``, ``4e8`` -> ``"13 years"``."""
    for unit, size in (("years", 365.25 * 86400), ("days", 86400), ("h", 3600)):
        if s >= size:
            v = s / size
            return f"{v:.3g} {unit}" if v < 1e6 else f"{v:.2g} {unit}"
    if s >= 60:
        return f"{s / 60:.3g} min"
    return f"{s:.3g} s"


def available_memory() -> float:
    """Memory available to a new process on this machine [B] (``MemAvailable``)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return math.inf


def free_disk(path: str) -> float:
    """Free space of the file system that holds ``path`` or its nearest parent [B]."""
    p = os.path.abspath(path)
    while not os.path.exists(p) and os.path.dirname(p) != p:
        p = os.path.dirname(p)
    try:
        return float(shutil.disk_usage(p).free)
    except OSError:
        return math.inf


def integrator_steps(seconds: float, fs: float | None = None) -> float:
    """Integrator steps to simulate ``seconds``, at least (step <= 1/fs too) [-]."""
    step = MAX_STEP if fs is None else min(MAX_STEP, 1.0 / fs)
    return seconds / step


def check_fits(
    what: str,
    *,
    memory: float = 0.0,
    seconds: float = 0.0,
    disk: float = 0.0,
    disk_path: str | None = None,
    workers: int = 1,
    hint: str = "",
) -> None:
    """Raise a one-line :class:`ValueError` if a request cannot fit here.

    Parameters
    ----------
    what : str
        The request, as the user wrote it (``"--duration 1e+09 s"``).
    memory : float
        Memory it needs at once, at least [B].
    seconds : float
        CPU time it needs, at least [s]; divided by ``workers``.
    disk : float
        Disk space it needs, at least [B], on the file system of ``disk_path``.
    workers : int
        Processes sharing the work [-].
    hint : str
        How to make it fit.
    """
    wall = seconds / max(1, workers)
    avail = available_memory()
    problems = []
    if memory > avail:
        problems.append(
            f"~{format_bytes(memory)} of memory ({format_bytes(avail)} available)"
        )
    if wall > MAX_SECONDS:
        on = f" on {workers} workers" if workers > 1 else ""
        problems.append(
            f"~{format_seconds(wall)} of computing{on} (the limit is "
            f"{format_seconds(MAX_SECONDS)})"
        )
    if disk and disk_path is not None:
        free = free_disk(disk_path)
        if disk > free:
            problems.append(
                f"~{format_bytes(disk)} on disk ({format_bytes(free)} free)"
            )
    if problems:
        tail = f"; {hint}" if hint else ""
        raise ValueError(f"{what} would need {' and '.join(problems)}{tail}")
