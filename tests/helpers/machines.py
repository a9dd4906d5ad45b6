"""Synthetic multi-channel runs of monitored machines, for the detector tests.

Not a gear model: each *machine* has its own shaft-periodic healthy pattern
(mesh harmonics whose amplitude dips at one angle of the revolution by a
machine-specific depth, the way a pitch error or a worn tooth marks a real
pair), recorded by two accelerometers with their own gains, plus a tach. A
run is the machine at a speed, with a load-like gain, white noise at a given
SNR and optionally a *spall*: an extra dip at another angle. The fleet sees
machine-to-machine differences as large as the spall; the machine itself
does not.
"""

from __future__ import annotations

import numpy as np

from synth.sensor import tach_signal

__all__ = ["FS", "ZG", "ZP", "machine", "run", "runs"]

FS = 10_000.0
ZP, ZG = 27, 31


def _dip(theta, centre, width):
    phase = np.angle(np.exp(1j * (theta - centre)))  # wrapped to (-pi, pi]
    return np.exp(-0.5 * (phase / width) ** 2)


def machine(seed):
    """Parameters of one machine, from its seed."""
    rng = np.random.default_rng([77, seed])
    return {
        "phases": rng.uniform(0, 2 * np.pi, 3),
        "mark_angle": rng.uniform(2.0, 6.0),
        "mark_depth": rng.uniform(0.0, 0.4),
        "gains": rng.uniform(0.7, 1.3, 2),
    }


def run(m, *, rpm, rng, spall=0.0, snr_db=10.0, load=1.0, duration=1.0):
    """One run (3, n): two accelerometers and the tach; ``spall`` is its dip depth."""
    n = round(duration * FS)
    t = np.arange(n) / FS
    f = rpm / 60.0 * (1 + 0.02 * np.sin(2 * np.pi * 1.3 * t + rng.uniform(0, 6)))
    theta = 2 * np.pi * np.cumsum(f) / FS + rng.uniform(0, 2 * np.pi)
    am = 1.0 - m["mark_depth"] * _dip(theta, m["mark_angle"], 0.12)
    am = am - spall * _dip(theta, 1.0, 0.12)
    ph = m["phases"]
    mesh = np.cos(ZP * theta + ph[0]) + 0.5 * np.cos(2 * ZP * theta + ph[1])
    x = load * (am * mesh + 0.1 * np.cos(theta + ph[2]))
    acc = np.stack([g * x for g in m["gains"]])
    sigma = np.sqrt(np.mean(acc**2, axis=-1, keepdims=True) * 10 ** (-snr_db / 10))
    acc = acc + sigma * rng.standard_normal(acc.shape)
    return np.vstack([acc, tach_signal(theta)])


def runs(specs, rng):
    """Stack runs given as dicts of :func:`run` keywords (with ``m``)."""
    return np.stack([run(rng=rng, **s) for s in specs])
