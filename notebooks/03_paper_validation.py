# %% [markdown]
# # 03 · The paper's validation case: the 600 rpm rig
#
# Section 5 of Cheng et al. (2022): the HCR pair of Table 2 with the Table 1
# spall at 600 rpm (pinion 10 Hz, mesh 27 × 10 = 270 Hz). We simulate it, look
# at the waveform (one impulse per pinion revolution), the spectrum (mesh
# harmonics with sidebands ±10 Hz apart), compute the fault frequency of Table 3
# with `diagnose`, and repeat the analysis on the recording written to CSV and
# read back. `GEARSPALL_NOTEBOOK_SIZE=small` simulates 1 s instead of 2 s.

# %%
import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from diagnose import amplitude_spectrum, analyze_recording, read_recording
from diagnose.io import Recording
from synth import GearPair, Spall, simulate

SMALL = os.environ.get("GEARSPALL_NOTEBOOK_SIZE", "full") == "small"
OUT = Path(os.environ.get("GEARSPALL_NOTEBOOK_OUT") or tempfile.mkdtemp())
DURATION = 1.0 if SMALL else 2.0  # recorded time [s]
FS = 10_000.0  # [Hz]
RPM = 600.0
pair = GearPair.paper()
resp = simulate(pair, Spall.paper(), speed_rpm=RPM, duration=DURATION, fs=FS)
healthy = simulate(pair, None, speed_rpm=RPM, duration=DURATION, fs=FS)
f_shaft = RPM / 60
f_mesh = pair.z_pinion * f_shaft
print(
    f"pinion {f_shaft:.1f} Hz, gear {f_shaft * pair.z_pinion / pair.z_gear:.2f} Hz, mesh {f_mesh:.0f} Hz"
)

# %% [markdown]
# ## Waveform: periodic impulses once per pinion revolution

# %%
fig, ax = plt.subplots(figsize=(10, 4))
ax.plot(healthy.time, healthy.ay_p, lw=0.5, label="healthy")
ax.plot(resp.time, resp.ay_p, lw=0.5, label="spalled (Table 1)")
for k in range(int(DURATION * f_shaft)):
    ax.axvline(k / f_shaft, color="0.6", lw=0.5, ls=":")
ax.plot([], [], color="0.6", ls=":", label="pinion revolutions (tooth 0 enters mesh)")
ax.set_xlabel("time [s]")
ax.set_ylabel("pinion acceleration a_y [m/s²]")
ax.set_title("600 rpm: the spall's impulse once per pinion revolution")
ax.legend(loc="upper right")
fig.tight_layout()

# %% [markdown]
# ## Spectrum: mesh harmonics and ±10 Hz sidebands

# %%
freq, amp = amplitude_spectrum(resp.ay_p - resp.ay_p.mean(), FS)
freq_h, amp_h = amplitude_spectrum(healthy.ay_p - healthy.ay_p.mean(), FS)
fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 4))
for a, f, y, name in ((ax, freq_h, amp_h, "healthy"), (ax, freq, amp, "spalled")):
    a.semilogy(f, y, lw=0.6, label=name)
for n in range(1, 5):
    ax.axvline(n * f_mesh, color="k", lw=0.5, ls="--")
ax.set_xlim(0, 5 * f_mesh)
ax.set_xlabel("frequency [Hz]")
ax.set_ylabel("amplitude [m/s²]")
ax.set_title("mesh harmonics (dashed: n × 270 Hz)")
ax.legend()
sel = (freq > f_mesh - 60) & (freq < f_mesh + 60)
ax2.semilogy(freq_h[sel], amp_h[sel], label="healthy")
ax2.semilogy(freq[sel], amp[sel], label="spalled")
for n in range(-5, 6):
    ax2.axvline(f_mesh + n * f_shaft, color="0.6", lw=0.5, ls=":")
ax2.set_xlabel("frequency [Hz]")
ax2.set_ylabel("amplitude [m/s²]")
ax2.set_title("around the mesh line: sidebands 10 Hz apart (dotted)")
ax2.legend()
fig.tight_layout()

# %% [markdown]
# ## Table 3: the fault frequency, computed by `diagnose`
# The paper's Table 3 gives the fault characteristic frequency of the spalled
# pinion at 600 rpm: once per pinion revolution, 10 Hz.

# %%
rec = Recording(
    data=np.stack([resp.ay_p]), fs=FS, channels=("ay_p",), units=("m/s^2",),
    source="simulated in memory",
)  # fmt: skip
report = analyze_recording(rec, teeth=(pair.z_pinion, pair.z_gear), rpm=RPM)
ff = report["fault_frequency"]
print(
    f"fault frequency {report['fault_frequency_hz']:.3f} Hz (Table 3: 10 Hz), "
    f"nearest shaft {ff['nearest_shaft']} (ratio {ff['nearest_shaft_ratio']:.4f}); "
    f"methods {ff['methods']}"
)
harm = pd.DataFrame(report["harmonics"])[["harmonic", "frequency_hz", "db_above_floor"]]
sb = pd.DataFrame(report["sidebands"])
sb = sb[(sb["shaft"] == "pinion") & (sb["harmonic"] == 1)]
print(harm.to_string(index=False))
print(
    sb[["order_n", "frequency_hz", "db_re_mesh", "db_above_floor"]].to_string(
        index=False
    )
)

# %% [markdown]
# ## The same analysis on a recording written to CSV and read back
# `Response.to_csv` writes the gearspall recording format (docs/conventions.md);
# `read_recording` reads it (the sampling rate and speed from its metadata).

# %%
path = OUT / "rig_600rpm.csv.gz"
resp.to_csv(path)
back = read_recording(path)
print(back.channels, back.fs, back.n_samples)
report_back = analyze_recording(back, teeth=(27, 31), channel="ay_p")
compare = pd.DataFrame(
    {
        "in memory": [
            report[k]
            for k in ("mesh_frequency_hz", "fault_frequency_hz", "rpm_refined")
        ],
        "CSV read back": [
            report_back[k]
            for k in ("mesh_frequency_hz", "fault_frequency_hz", "rpm_refined")
        ],
    },
    index=["mesh frequency [Hz]", "fault frequency [Hz]", "refined speed [rpm]"],
)
print(compare.to_string())
assert np.allclose(compare["in memory"], compare["CSV read back"], rtol=1e-9)
