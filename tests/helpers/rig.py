"""A synthetic channel with the structure of a 23-tooth gear rig (tests only).

fs 25.6 kHz, pinion at 2000 rpm with 23 teeth (mesh 766.7 Hz); mesh harmonics
1-6 amplitude-modulated at the pinion rate and at the rate of a 37-tooth mate
that the analysis is not told; white noise; with ``impact`` > 0, once per
pinion revolution an impact (10 % amplitude and 1 % timing jitter) rings a
5.2 kHz structural mode (damping ratio 0.02). ``machine_seed`` fixes the
machine (phases), ``seed`` the record (noise, jitter, starting angle).
"""

import numpy as np

FS = 25_600.0
RPM = 2000.0
Z_PINION = 23
Z_MATE = 37  # not given to the analysis
F_RES = 5200.0


def rig_signal(duration_s, *, impact=0.0, seed=0, machine_seed=0, noise=0.5):
    mach = np.random.default_rng(machine_seed)
    rng = np.random.default_rng(seed)
    n = round(duration_s * FS)
    fr = RPM / 60.0
    t = np.arange(n) / FS + rng.uniform(0, 1 / fr)
    fm = Z_PINION * fr
    fg = fm / Z_MATE
    x = np.zeros(n)
    for k, a in enumerate((1.0, 0.5, 0.3, 0.2, 0.12, 0.08), start=1):
        am = (
            1
            + 0.08 * np.cos(2 * np.pi * fr * t + mach.uniform(0, 2 * np.pi))
            + 0.05 * np.cos(2 * np.pi * fg * t + mach.uniform(0, 2 * np.pi))
        )
        x += a * am * np.cos(2 * np.pi * k * fm * t + mach.uniform(0, 2 * np.pi))
    x += noise * rng.standard_normal(n)
    if impact > 0:
        wn = 2 * np.pi * F_RES
        zeta = 0.02
        tau = np.arange(int(0.02 * FS)) / FS
        ring = np.exp(-zeta * wn * tau) * np.sin(wn * np.sqrt(1 - zeta**2) * tau)
        t0 = rng.uniform(0, 1 / fr)
        while t0 < duration_s - 0.02:
            i0 = round(t0 * FS)
            x[i0 : i0 + ring.size] += impact * (1 + 0.1 * rng.standard_normal()) * ring
            t0 += (1 / fr) * (1 + 0.01 * rng.standard_normal())
    return x
