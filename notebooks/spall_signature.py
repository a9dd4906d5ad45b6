# %% [markdown]
# # The spall's dynamic signature: the paper's contact model and the slice model
# The numbers of `docs/spall_signature.md`. Twin runs (the same run with and
# without the spall) of the paper's pair at 20 kW, fs = 10 kHz, settle and
# drive at the package defaults, for `MeshModel(spall_contact="paper")` and
# `"slices"`, with and without manufacturing errors. Run:
# `python notebooks/spall_signature.py` (about 1 CPU-minute).

# %%
import math

import numpy as np

from synth import GearPair, Spall, simulate
from synth.dynamics import ManufacturingErrors, MeshModel

PAIR = GearPair.paper()
FS = 10_000.0
Z = PAIR.z_pinion
SPALLS = {
    "Table 1 (4 x 16 x 2 mm)": Spall.paper(),
    "2 x 8 x 1 mm": Spall(
        width=2e-3, length=8e-3, depth=1e-3, angle=math.radians(18.0), x_start=66e-3
    ),
}
ERRORS = ManufacturingErrors.random(np.random.default_rng(15), PAIR)


def db(x):
    return 10 * math.log10(max(x, 1e-300))


def revolutions(x, rpm):
    """Whole revolutions of a constant-speed record, one row each (t = 0: tooth 0)."""
    n = round(FS * 60 / rpm)
    k = x.size // n
    return x[: k * n].reshape(k, n)


def window(n):
    """Samples of a revolution from 0.5 to 3 mesh periods after tooth 0 enters."""
    i = np.arange(n)
    return (i >= 0.5 * n / Z) & (i < 3 * n / Z)


def metrics(s, h, rpm):
    """Twin component, its local share, rev-peak ratio, kurtosis, FM4, sidebands."""
    x = s - s.mean()
    d = s - h
    out = {"component_db": db(np.sum(d**2) / np.sum(x**2))}
    avg = revolutions(d, rpm).mean(axis=0)
    w = window(avg.size)
    total = np.sum(avg**2)
    out["local_share"] = float(np.sum(avg[w] ** 2) / total) if total else math.nan
    revs = revolutions(x, rpm)
    peak = np.abs(revs)
    out["rev_peak"] = float(np.median(peak[:, w].max(axis=1) / peak[:, ~w].max(axis=1)))
    out["kurtosis"] = float(np.mean(x**4) / np.mean(x**2) ** 2)
    tsa = revs.mean(axis=0)
    spec = np.fft.rfft(tsa)
    spec[0] = 0.0
    spec[::Z] = 0.0  # the mesh-periodic part
    res = np.fft.irfft(spec, n=tsa.size)
    out["fm4"] = float(np.mean(res**4) / np.mean(res**2) ** 2)
    win = np.hanning(x.size)
    amp = np.abs(np.fft.rfft(x * win))
    f = np.fft.rfftfreq(x.size, 1 / FS)
    fp, fm = rpm / 60.0, Z * rpm / 60.0
    ratios = []
    for k in range(1, int(0.4 * FS / fm) + 1):

        def line(f0):
            i = int(np.argmin(np.abs(f - f0)))
            return amp[i - 1 : i + 2].max()

        sb = 0.5 * (line(k * fm - fp) ** 2 + line(k * fm + fp) ** 2)
        ratios.append(sb / line(k * fm) ** 2)
    out["sideband_dbc"] = db(float(np.mean(ratios)))
    return out


# %%
rows = []
for rpm, duration in ((600.0, 2.0), (1500.0, 1.0), (3000.0, 1.0)):
    for with_errors in (False, True):
        errors = ERRORS if with_errors else ManufacturingErrors()
        kw = dict(speed_rpm=rpm, duration=duration, fs=FS, errors=errors)
        healthy = simulate(PAIR, None, **kw)
        h_stats = {
            c: metrics(getattr(healthy, c), getattr(healthy, c), rpm)
            for c in ("y_p", "ay_p")
        }
        for name, spall in SPALLS.items():
            for model in ("paper", "slices"):
                r = simulate(PAIR, spall, mesh=MeshModel(spall_contact=model), **kw)
                dmin = float(np.min(r.delta - r.backlash))
                for ch in ("y_p", "ay_p"):
                    m = metrics(getattr(r, ch), getattr(healthy, ch), rpm)
                    rows.append(
                        (rpm, "yes" if with_errors else "no", name, model, ch, m,
                         h_stats[ch], dmin)
                    )  # fmt: skip

# %% the manufacturing errors' own component, for scale
for rpm, duration in ((600.0, 2.0), (1500.0, 1.0), (3000.0, 1.0)):
    kw = dict(speed_rpm=rpm, duration=duration, fs=FS)
    clean = simulate(PAIR, None, **kw)
    err = simulate(PAIR, None, errors=ERRORS, **kw)
    parts = [
        f"`{c}` {metrics(getattr(err, c), getattr(clean, c), rpm)['component_db']:.1f} dB"
        for c in ("y_p", "ay_p")
    ]
    print(f"errors' component at {rpm:.0f} rpm: " + ", ".join(parts))
print()

# %%
print(
    "| rpm | errors | spall | model | channel | spall component [dB] | local share "
    "| rev-peak H -> S | kurtosis H -> S | FM4 of TSA H -> S | +-f_p sidebands [dBc] "
    "H -> S | min(delta - b) [um] |"
)
print("|" + "---|" * 12)
for rpm, err, name, model, ch, m, h, dmin in rows:
    print(
        f"| {rpm:.0f} | {err} | {name} | {model} | `{ch}` | {m['component_db']:.1f} | "
        f"{m['local_share']:.2f} | {h['rev_peak']:.2f} -> {m['rev_peak']:.2f} | "
        f"{h['kurtosis']:.2f} -> {m['kurtosis']:.2f} | {h['fm4']:.1f} -> "
        f"{m['fm4']:.1f} | {h['sideband_dbc']:.0f} -> {m['sideband_dbc']:.0f} | "
        f"{1e6 * dmin:.2f} |"
    )
