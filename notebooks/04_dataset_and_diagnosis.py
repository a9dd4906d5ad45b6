# %% [markdown]
# # 04 · A labelled dataset, its detectability map, features and models
#
# Generate a small dataset from `data/example_plan.toml` (the paper's pair, four
# speeds × two loads, three spall sizes), read it with pandas, zarr and dask
# alone, map where a spall can be seen at all, compute gear-condition features,
# and train a classical model and the CNN evaluated on held-out speeds
# (`split(by="speed")`: the test runs are every run at 1000 and 2000 rpm).
# `GEARSPALL_NOTEBOOK_SIZE=small` (the tests): the plan's 48 runs, one noise draw
# of the map, few trees and CNN epochs; the full size: 192 runs, three draws.

# %%
import os
import tempfile
from pathlib import Path

import dask.array as da
import matplotlib.pyplot as plt
import pandas as pd
import zarr

from diagnose.detectability import MapConfig, detectability_map
from diagnose.detectability_report import write_report
from diagnose.features import GearFeatures
from diagnose.models import evaluate_model, train_model
from diagnose.splits import split
from synth import Plan, generate_dataset, open_dataset

SMALL = os.environ.get("GEARSPALL_NOTEBOOK_SIZE", "full") == "small"
OUT = Path(os.environ.get("GEARSPALL_NOTEBOOK_OUT") or tempfile.mkdtemp())
ROOT = next(
    p
    for p in (Path.cwd(), *Path.cwd().parents)
    if (p / "data" / "example_plan.toml").is_file()
)
N_RUNS = 48 if SMALL else 192
DRAWS = 1 if SMALL else 3  # noise draws per run and SNR band of the map
EPOCHS = 3 if SMALL else 40
TREES = 50 if SMALL else 200
WORKERS = (
    1 if SMALL else 2
)  # processes (one: numba loads once); results do not depend on it

# %% [markdown]
# ## Generate

# %%
plan = Plan.from_toml(ROOT / "data" / "example_plan.toml")
data_dir = OUT / "example_dataset"
report = generate_dataset(data_dir, plan, n=N_RUNS, seed=0, workers=WORKERS)
print(report)

# %% [markdown]
# ## Inspect it without gearspall: pandas for the labels, zarr and dask for signals

# %%
labels = pd.read_parquet(data_dir / "labels.parquet")
print(labels.groupby(["speed_cell", "severity_name"]).size().unstack(fill_value=0))
signals = da.from_zarr(zarr.open_array(data_dir / "signals.zarr" / "signals", mode="r"))
print(signals)  # (runs, channels, samples), chunked by the dataset's blocks
rms = da.sqrt(
    (signals[:, :4] ** 2).mean(axis=-1)
).compute()  # per run and accelerometer
fig, ax = plt.subplots(figsize=(7, 4))
for name, grp in labels.groupby("severity_name"):
    ax.semilogy(grp["speed_rpm"], rms[grp.index, 1], "o", label=name)
ax.set_xlabel("pinion speed [rpm]")
ax.set_ylabel("RMS of acc_pinion_y [m/s²]")
ax.set_title("raw RMS by class: speed dominates, the spall hardly shows")
ax.legend()
fig.tight_layout()

# %% [markdown]
# ## The detectability map
# Each run is re-simulated noise-free with and without its spall (twins); the
# map gives the spall component's power against the signal, and the
# true-positive rate of thresholded detectors at a stated false-alarm rate
# (docs/detectability.md). This small dataset has few healthy runs per speed, so
# the rates at 20 % false alarm are coarse.

# %%
ds = open_dataset(data_dir)
ok = ds.labels[ds.labels["status"] == "ok"]
config = MapConfig(
    z_pinion=27,
    z_gear=31,
    draws=DRAWS,
    false_alarm=0.2,
    regimes=("fleet",),
    seed=0,
    accelerometers=4,
)
dmap = detectability_map(ok, config, workers=WORKERS)
paths = write_report(
    dmap, OUT / "detectability", command="notebook 04", source=str(data_dir), plot=True
)
fig, ax = plt.subplots(figsize=(10, 6))
ax.imshow(plt.imread(paths["plot"]))
ax.set_axis_off()
ax.set_title("detectability map (axes and units in the image)")
print(Path(paths["markdown"]).read_text()[:1500])

# %% [markdown]
# ## Features
# `GearFeatures` order-tracks each run on its tach and computes 40 named
# features per accelerometer (TSA indicators, sidebands, envelope, the physics
# score).

# %%
channels = ds.channels
x = ds.load(ok.index.to_numpy(), list(channels))
gf = GearFeatures(fs=ds.fs, z_pinion=27, z_gear=31, channels=channels, tach="tach")
features = pd.DataFrame(
    gf.fit_transform(x), columns=gf.get_feature_names_out(), index=ok.index
)
col = "acc_pinion_y_fm4" if "acc_pinion_y_fm4" in features else features.columns[0]
fig, ax = plt.subplots(figsize=(7, 4))
for name, grp in features.groupby(ok["severity_name"]):
    ax.plot(ok.loc[grp.index, "speed_rpm"], grp[col], "o", label=name)
ax.set_xlabel("pinion speed [rpm]")
ax.set_ylabel(f"{col} [-]")
ax.set_title("one feature by class")
ax.legend()
fig.tight_layout()
print(features.shape)

# %% [markdown]
# ## Held-out speeds
# `split(by="speed")` holds out the highest speed (extrapolation) and a middle
# one (interpolation); no run, machine or speed cell of the test set is seen in
# training or calibration.

# %%
sets = split(ds, by="speed", seed=0)
print(sets)

# %% [markdown]
# ## Train a classical model and the CNN, evaluate on the held-out speeds

# %%
results = {}
for model, kw in (("rf", dict(trees=TREES)), ("cnn", dict(epochs=EPOCHS))):
    out = OUT / f"model_{model}"
    train_model(
        data_dir, model=model, task="detect", out=out, seed=0, split="speed", **kw
    )
    results[model] = evaluate_model(out, data_dir)
rows = []
for model, res in results.items():
    for group, m in res["metrics"].items():
        det = m.get("detect", m)
        rows.append(
            {
                "model": model,
                "set": group,
                **{k: v for k, v in det.items() if isinstance(v, (int, float))},
            }
        )
table = pd.DataFrame(rows)
print(results["rf"]["runs"])
print(table.to_string(index=False))

# %% [markdown]
# ## The benchmark table
# `gearspall bench` scores the physics detector, the single indicators with a
# threshold and the trained models on the same held-out runs, seed by seed,
# with a leakage check (`docs/benchmark.md`). Here it runs on this notebook's
# dataset, the held-out speed axis only: one seed and the random forest at the
# small size, five seeds and the random forest and the CNN at the full size.
# Its numbers on 48 runs show how the table reads, not what the methods can
# do; the benchmark plan's results are in `docs/benchmark.md`.

# %%
from IPython.display import Image, Markdown, display

from diagnose.bench import run_bench

bench_out = OUT / "bench"
run_bench(
    data_dir,
    bench_out,
    seeds=1 if SMALL else 5,
    quick=True,
    axes=("speed",),
    models=("rf",) if SMALL else ("rf", "cnn"),
    workers=WORKERS,
    perturbed=False,
    real=None,
    command="notebook 04",
)
md = (bench_out / "results.md").read_text()
# the leakage check and the held-out speed table: the first three sections
display(Markdown("\n## ".join(md.split("\n## ")[:3])))
display(Image(filename=str(bench_out / "balanced_accuracy_vs_snr.png")))
