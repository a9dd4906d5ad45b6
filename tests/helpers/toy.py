"""ToySimulator, a test double for the physics of the dataset generator, and its plans.

It lives with the tests, not in the library: it is not a gear model. It lets
the generator's machinery (determinism, resume, parallelism, failures) be
tested in seconds. ``pytest`` puts this directory on ``sys.path``
(``pythonpath`` in pyproject.toml), so worker processes, which inherit the
path, can unpickle it; a script run in a subprocess adds the directory
itself.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from synth.dataset import (
    Plan,
    Progressions,
    RunFailed,
    RunSignals,
    RunSpec,
    SpallSize,
    Uniform,
)
from synth.dataset.simulator import gear_pair, sensor_model
from synth.sensor import Channel, channels_for

__all__ = ["ToySimulator", "cell_plan", "machine_plan", "small_plan"]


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
        pair = gear_pair(spec.pair)
        sensor = sensor_model(spec)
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


def small_plan(**kw):
    base = dict(
        n_runs=10,
        block_size=3,
        duration=0.1,
        fs=5000.0,
        healthy_fraction=0.3,
        parameters={
            "speed_rpm": Uniform(low=600.0, high=3000.0),
            "snr_db": Uniform(low=0.0, high=20.0),
            "spall_width": Uniform(low=1e-3, high=4e-3),
            "spall_depth_ratio": Uniform(low=0.2, high=1.0),
        },
    )
    base.update(kw)
    return Plan(**base)


def cell_plan():
    return Plan(
        n_runs=48,
        block_size=8,
        duration=0.05,
        fs=5000.0,
        healthy_fraction=0.25,
        speed_cells=(300.0, 900.0, 1500.0, 2400.0),
        load_cells=(100.0, 300.0),
        spall_levels=(
            SpallSize(width=1e-3, length=4e-3, depth=0.2e-3),
            SpallSize(width=2e-3, length=8e-3, depth=0.5e-3),
            SpallSize(width=4e-3, length=16e-3, depth=2e-3),
        ),
        progressions=Progressions(
            count=2,
            steps=3,
            start=SpallSize(width=1e-3, length=2e-3, depth=0.2e-3),
            end=SpallSize(width=3e-3, length=12e-3, depth=1e-3),
        ),
    )


def machine_plan(**kw):
    """A small format-2 plan shaped like the benchmark: cells, levels and sizes
    between them, monitored machines, a flank-relative position, an SNR mixture,
    both contact models."""
    from synth.dataset import Choice, Machines, Mixture

    levels = (
        SpallSize(width=1e-3, length=2e-3, depth=0.2e-3),
        SpallSize(width=2e-3, length=6e-3, depth=0.7e-3),
        SpallSize(width=3e-3, length=12e-3, depth=1.5e-3),
        SpallSize(width=4e-3, length=16e-3, depth=2e-3),
        SpallSize(width=8e-3, length=19e-3, depth=3e-3),
    )
    base = dict(
        n_runs=60,
        block_size=8,
        duration=0.05,
        fs=5000.0,
        healthy_fraction=0.25,
        speed_cells=(300.0, 900.0, 1500.0, 2400.0),
        load_cells=(60.0, 120.0, 220.0),
        spall_levels=levels,
        spall_between=0.3,
        machines=Machines(
            count=4,
            healthy_records=6,
            spalled_records=3,
            start=levels[1],
            end=levels[-1],
        ),
        parameters={
            "spall_angle": Uniform(low=14 * math.pi / 180, high=22 * math.pi / 180),
            "spall_x_position": Uniform(low=0.0, high=1.0),
            "spall_contact": Choice(values=("paper", "slices")),
            "eccentricity_pinion": Uniform(low=4e-6, high=17e-6),
            "snr_db": Mixture(
                components=(Uniform(low=20.0, high=40.0), Uniform(low=-4.0, high=20.0)),
                weights=(0.5, 0.5),
            ),
        },
        severity_bins=(2e-9, 20e-9, 100e-9),
        severity_names=("incipient", "small", "moderate", "severe"),
    )
    base.update(kw)
    return Plan(**base)
