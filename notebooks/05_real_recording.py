# %% [markdown]
# # 05 · A real recording: SpectraQuest healthy vs broken tooth
#
# The excerpts in `data/spectraquest/` (3 s of each recording; source, licence
# and the inferred fs = 12.8 kHz and 32/80 teeth in `data/README.md`): the order
# spectrum of the pinion's synchronous average, the sidebands of the mesh line,
# the demodulation band the kurtogram picks, the gear condition indicators,
# healthy against broken at each load, and the detector's output beside the
# band-scan verdict. Broken teeth are not spalls, and this rig is not the
# paper's. Sizes: the excerpts are small already; the notebook runs the same at
# every `GEARSPALL_NOTEBOOK_SIZE`.

# %%
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from diagnose import (
    PhysicsDetector,
    analyze_recording,
    envelope_spectrum,
    fast_kurtogram,
    order_spectrum,
    read_recording,
)
from diagnose.tsa import refine_speed, tsa

ROOT = next(
    p
    for p in (Path.cwd(), *Path.cwd().parents)
    if (p / "data" / "spectraquest").is_dir()
)
DATA = ROOT / "data" / "spectraquest"
FS = 12_800.0  # inferred, not documented by the source [Hz]
Z_PINION, Z_GEAR = 32, 80  # inferred from the spectrum
LOADS = (0, 50, 90)
recs = {
    (c, load): read_recording(DATA / f"{c}30hz{load}.csv.gz", fs=FS)
    for c in "hb"
    for load in LOADS
}
print({key: f"{r.n_samples / r.fs:.2f} s, {r.channels}" for key, r in recs.items()})


def channel(rec, name="a1"):
    x = rec.channel(name)
    return x - x.mean()


# %% [markdown]
# ## Orders: the pinion's synchronous average (no sampling rate needed)

# %%
fig, axes = plt.subplots(1, 2, figsize=(12, 4), sharey=True)
tsas = {}
for ax, cond in zip(axes, "hb", strict=True):
    x = channel(recs[cond, 0])
    rpm = refine_speed(x, FS, nominal_rpm=1785.0, n_teeth=Z_PINION, search=0.02)
    res = tsa(x, FS, rpm=rpm, samples_per_rev=1024)
    tsas[cond, 0] = res
    orders, amp = order_spectrum(res.signal, 1024)
    ax.semilogy(
        orders[:200],
        amp[:200],
        lw=0.7,
        label=f"{'healthy' if cond == 'h' else 'broken'}, {res.n_revolutions} revolutions",
    )
    for n in (1, 2, 3):
        ax.axvline(n * Z_PINION, color="k", ls="--", lw=0.5)
    ax.set_xlabel("order [cycles per pinion revolution]")
    ax.set_title(
        f"load 0 %, a1: {rpm / 60:.2f} Hz shaft; dashed: mesh orders 32, 64, 96"
    )
    ax.legend()
axes[0].set_ylabel("TSA amplitude [recorded units]")
fig.tight_layout()

# %% [markdown]
# ## Sidebands, envelope band and indicators, healthy vs broken at every load
# `analyze_recording` refines the speed on the mesh line, tabulates harmonics and
# sidebands, picks the demodulation band from the fast kurtogram, and computes
# the indicators on the synchronous average.

# %%
rows, reports = [], {}
for (cond, load), rec in recs.items():
    r = analyze_recording(rec, teeth=(Z_PINION, Z_GEAR), rpm=1785.0, channel="a1")
    reports[cond, load] = r
    sb = pd.DataFrame(r["sidebands"])
    sb = sb[(sb["shaft"] == "pinion") & (sb["harmonic"] == 1)]
    pin = r["indicators"]["pinion"]
    rows.append(
        {
            "file": f"{cond}30hz{load}",
            "shaft [Hz]": r["shaft_frequency_hz"],
            "mesh [Hz]": r["mesh_frequency_hz"],
            "mean sideband re mesh [dB]": sb["db_re_mesh"].mean(),
            "FM4": pin["fm4"],
            "NA4": pin.get("na4", np.nan),
            "kurtosis": pin["kurtosis"],
            "rms": pin["rms"],
        }
    )
table = pd.DataFrame(rows).set_index("file")
print(table.round(3).to_string())

# %%
x = channel(recs["b", 0])
kg = fast_kurtogram(x, FS)
band = kg.band if hasattr(kg, "band") else None
print(f"kurtogram band: {band}")
fig, ax = plt.subplots(figsize=(9, 4))
for cond, name in (("h", "healthy"), ("b", "broken")):
    f, e = envelope_spectrum(channel(recs[cond, 0]), FS, band=band)
    sel = f < 200
    ax.plot(f[sel], e[sel], lw=0.7, label=name)
fp = reports["b", 0]["shaft_frequency_hz"]
for n in (1, 2, 3):
    ax.axvline(n * fp, color="0.5", ls=":", lw=0.7)
ax.set_xlabel("frequency [Hz]")
ax.set_ylabel("envelope amplitude [recorded units]")
ax.set_title(
    f"envelope spectra, load 0 %, band {band} Hz; dotted: pinion shaft harmonics"
)
ax.legend()
fig.tight_layout()

fig, ax = plt.subplots(figsize=(7, 4))
for cond, marker in (("h", "o"), ("b", "s")):
    sub = table[table.index.str.startswith(cond)]
    ax.plot(
        LOADS,
        sub["FM4"],
        marker=marker,
        label=f"FM4, {'healthy' if cond == 'h' else 'broken'}",
    )
ax.set_xlabel("load [%]")
ax.set_ylabel("FM4 of the pinion TSA [-]")
ax.set_title("an indicator, healthy vs broken")
ax.legend()
fig.tight_layout()

# %% [markdown]
# ## The physics-derived detector's verdict, load by load
# `PhysicsDetector` (the physics-derived score of the pinion and gear, thresholded
# on healthy data) is calibrated on the healthy excerpts of the *other* two loads
# only (leave one load out), so the file under test never enters the
# calibration. Two things need more than these 3 s excerpts and are not run
# here: the band-scan verdict of `analyze_recording(..., baseline=...)` (at least
# five one-second healthy segments; the full-length protocol is
# `benchmarks/spectraquest_lolo.py`, docs/recording_verdict.md), and a trained
# model's probability: the models of notebook 04 are trained for the simulated
# 27/31 pair at 10 kHz and apply to no other machine. On the excerpts the
# detector does not separate broken from healthy; on the whole files it barely
# does (tests/test_spectraquest.py, docs/spectraquest_indicators.md).

# %%
SEG = 2**13  # detector segment: 0.64 s at the inferred fs
verdicts = []
for held in LOADS:
    others = [recs["h", o] for o in LOADS if o != held]
    det = PhysicsDetector(fs=FS, z_pinion=Z_PINION, z_gear=Z_GEAR, rpm=1785.0)
    calib = np.concatenate(
        [
            r.data[:, : r.n_samples // SEG * SEG]
            .reshape(4, -1, SEG)
            .transpose(1, 0, 2)
            .reshape(-1, SEG)
            for r in others
        ]
    )
    det.fit(calib)
    for cond in "hb":
        r = recs[cond, held]
        segs = (
            r.data[:, : r.n_samples // SEG * SEG]
            .reshape(4, -1, SEG)
            .transpose(1, 0, 2)
            .reshape(-1, SEG)
        )
        verdicts.append(
            {
                "file": f"{cond}30hz{held}",
                "truth": "broken" if cond == "b" else "healthy",
                "detector: segments flagged": f"{det.predict(segs).mean():.0%}",
                "detector: pinion score [dB]": float(
                    det.score_shafts(segs)[:, 0].mean()
                ),
                "detector: suspect shaft": pd.Series(det.suspect_shaft(segs)).mode()[0],
            }
        )
print(pd.DataFrame(verdicts).to_string(index=False))
