# %% [markdown]
# # 01 · Mesh stiffness of the paper's HCR pair with an ellipsoid spall
#
# Cheng, Huang, Xiong & Sang, *Machines* 2022, 10, 154: the tooth profile
# (involute and rack-cut trochoid fillet), the ellipsoid spall of Table 1 on the
# flank, healthy vs spalled time-varying mesh stiffness (Fig. 6), the compliance
# terms of one tooth pair, the effect of the spall's depth, width and length, and
# an ordinary pair (ε < 2) beside the high-contact-ratio one. Everything is
# computed by `synth`; this notebook only draws. `GEARSPALL_NOTEBOOK_SIZE=small`
# (set by the tests) uses coarser angle grids.

# %%
import math
import os

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from synth import GearPair, Spall, mesh_stiffness
from synth.compliance import pair_compliances
from synth.geometry import (
    flank_half_thickness,
    involute_point,
    tip_load_angle,
    trochoid_point,
)
from synth.spall import ellipsoid_centre, section_properties

SMALL = os.environ.get("GEARSPALL_NOTEBOOK_SIZE", "full") == "small"
SAMPLES_PER_MESH = 40 if SMALL else 100  # stiffness samples per mesh period

pair = GearPair.paper()  # Table 2
spall = Spall.paper()  # Table 1: 4 x 16 x 2 mm, 18 deg, chord from x = 66 mm
print(
    f"contact ratio {pair.contact_ratio:.3f}, up to {pair.max_pairs_in_contact} "
    f"pairs in contact; spall chord x = {spall.x_start * 1e3:.1f}-"
    f"{spall.x_end * 1e3:.2f} mm"
)

# %% [markdown]
# ## Tooth profile: involute flank, trochoid fillet, and the spall on the flank
# Tooth-centred coordinates of the pinion: x along the tooth's centre line from
# the gear centre, y across it. The spall's depth below the flank comes from the
# sections of Eqs. 12-17 (`synth.spall.section_properties`).

# %%
g = pair.pinion
alpha = np.linspace(g.form_load_angle, tip_load_angle(g), 200)
xi, yi = involute_point(g, alpha)
gamma = np.linspace(math.radians(19.0), math.pi / 2, 200)  # alpha_0 .. root
xt, yt = trochoid_point(g, gamma)
x_sec = np.linspace(spall.x_start - 1e-3, spall.x_end + 1e-3, 300)
h_sec = flank_half_thickness(g, x_sec)
centre = ellipsoid_centre(spall, float(flank_half_thickness(g, spall.x_start)))
sec = section_properties(spall, x_sec, h_sec, pair.face_width, centre=centre)

fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
for sign in (1, -1):
    ax.plot(sign * yi * 1e3, xi * 1e3, "k", label="involute" if sign > 0 else None)
    ax.plot(
        sign * yt * 1e3,
        xt * 1e3,
        "tab:blue",
        label="trochoid fillet" if sign > 0 else None,
    )
ax.plot(
    (h_sec - sec.depth) * 1e3,
    x_sec * 1e3,
    "tab:red",
    lw=2,
    label="spall floor (mid-face)",
)
ax.set_xlabel("y across the tooth [mm]")
ax.set_ylabel("x along the centre line [mm]")
ax.set_aspect("equal")
ax.set_title("pinion tooth, Table 2; spall of Table 1")
ax.legend(loc="lower center")
ax2.plot(x_sec * 1e3, sec.depth * 1e3, label="depth below the flank h_xs")
ax2.plot(
    x_sec * 1e3,
    (pair.face_width - sec.contact_length) * 1e3,
    label="lost contact line L - L_e",
)
ax2.set_xlabel("x along the centre line [mm]")
ax2.set_ylabel("length [mm]")
ax2.set_title("the spall along the flank (Eqs. 11-12)")
ax2.legend()
fig.tight_layout()

# %% [markdown]
# ## Fig. 6: healthy vs spalled mesh stiffness over one pinion revolution

# %%
healthy = mesh_stiffness(pair, samples_per_mesh=SAMPLES_PER_MESH)
spalled = mesh_stiffness(pair, spall, samples_per_mesh=SAMPLES_PER_MESH)
deg = np.degrees(healthy.angle)
fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4))
ax.plot(deg, healthy.stiffness / 1e9, label="healthy")
ax.plot(deg, spalled.stiffness / 1e9, label="spalled (Table 1)")
ax.set_xlabel("pinion angle [deg]")
ax.set_ylabel("mesh stiffness [GN/m]")
ax.set_title("one revolution")
ax.legend()
zoom = deg < 3 * 360 / pair.z_pinion
ax2.plot(deg[zoom], healthy.stiffness[zoom] / 1e9, label="healthy")
ax2.plot(deg[zoom], spalled.stiffness[zoom] / 1e9, label="spalled")
ax2.set_xlabel("pinion angle [deg]")
ax2.set_ylabel("mesh stiffness [GN/m]")
ax2.set_title("the spalled tooth's mesh cycles (Fig. 6)")
ax2.legend()
fig.tight_layout()
drop = 1 - spalled.stiffness / healthy.stiffness
print(
    f"mean stiffness {healthy.mean:.4e} N/m; largest local drop {100 * drop.max():.2f} %"
)

# %% [markdown]
# ## Compliance terms of one tooth pair along the path of contact
# Hertz, bending, shear, axial compressive and fillet-foundation compliances
# (Eqs. 7-23), healthy and with the spall on the pinion tooth.

# %%
s = np.linspace(pair.contact_start, pair.contact_end, 200 if SMALL else 400)
parts = pair_compliances(pair, s)
parts_spalled = pair_compliances(pair, s, spall)
fig, ax = plt.subplots(figsize=(9, 5))
for key in ("hertz", "bending_pinion", "shear_pinion", "axial_pinion", "fillet_pinion"):
    ax.plot(s * 1e3, parts[key] * 1e9, label=f"{key}, healthy")
    ax.plot(
        s * 1e3,
        parts_spalled[key] * 1e9,
        ":",
        color=ax.lines[-1].get_color(),
        label=f"{key}, spalled",
    )
ax.plot(s * 1e3, parts["total"] * 1e9, "k", label="total, healthy")
ax.plot(s * 1e3, parts_spalled["total"] * 1e9, "k--", label="total, spalled")
ax.set_xlabel("roll distance s from N1 along the line of action [mm]")
ax.set_ylabel("compliance [1e-9 m/N]")
ax.set_title("compliance terms of one pair (pinion terms shown; gear terms alike)")
ax.legend(fontsize=7, ncol=2)
fig.tight_layout()

# %% [markdown]
# ## Effect of the spall's depth, width and length
# Each varied alone from Table 1; the measure is the largest local loss of mesh
# stiffness over the revolution.

# %%
base = dict(width=4e-3, length=16e-3, depth=2e-3, angle=math.radians(18), x_start=66e-3)
sweeps = {
    "depth": [0.5e-3, 1e-3, 2e-3] if SMALL else [0.25e-3, 0.5e-3, 1e-3, 1.5e-3, 2e-3],
    "width": [2e-3, 3e-3, 4e-3] if SMALL else [1.5e-3, 2e-3, 3e-3, 4e-3, 5e-3],
    "length": [4e-3, 8e-3, 16e-3] if SMALL else [2e-3, 4e-3, 8e-3, 12e-3, 16e-3, 20e-3],
}
rows = []
for name, values in sweeps.items():
    for v in values:
        kw = dict(base, **{name: v})
        kw["depth"] = min(kw["depth"], kw["width"] / 2)  # Eqs. 4-6 need h <= w/2
        k = mesh_stiffness(pair, Spall(**kw), samples_per_mesh=SAMPLES_PER_MESH)
        loss = 1 - k.stiffness / healthy.stiffness
        rows.append(
            {
                "varied": name,
                "value [mm]": v * 1e3,
                "largest loss [%]": 100 * loss.max(),
            }
        )
effect = pd.DataFrame(rows)
fig, ax = plt.subplots(figsize=(7, 4))
for name, grp in effect.groupby("varied"):
    ax.plot(
        grp["value [mm]"],
        grp["largest loss [%]"],
        "o-",
        label=f"{name} (others as Table 1)",
    )
ax.set_xlabel("spall dimension [mm]")
ax.set_ylabel("largest local stiffness loss [%]")
ax.set_title("spall size and the stiffness loss")
ax.legend()
print(effect.to_string(index=False))

# %% [markdown]
# ## An ordinary pair (ε < 2) beside the HCR pair
# `GearPair.ordinary_example()` (62/62 teeth, m = 2 mm, 20°: ε = 1.79) alternates
# one and two pairs in contact; the HCR pair alternates two and three. The angle
# axis is in mesh periods so that both fit one plot.

# %%
ordinary = GearPair.ordinary_example()
k_ord = mesh_stiffness(ordinary, samples_per_mesh=SAMPLES_PER_MESH)
fig, ax = plt.subplots(figsize=(9, 4))
for p, k, name in ((pair, healthy, "HCR (Table 2)"), (ordinary, k_ord, "ordinary")):
    m = k.angle * p.z_pinion / (2 * np.pi)
    sel = m < 3
    ax.plot(
        m[sel],
        k.stiffness[sel] / 1e9,
        label=f"{name}: ε = {p.contact_ratio:.2f}, pairs {sorted(set(k.pairs_in_contact[sel]))}",
    )
ax.set_xlabel("mesh periods [-]")
ax.set_ylabel("mesh stiffness [GN/m]")
ax.set_title("healthy mesh stiffness, three mesh periods")
ax.legend()
fig.tight_layout()
