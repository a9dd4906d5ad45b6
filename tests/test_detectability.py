"""The detectability map: exact twins, noise added afterwards, regimes, the command."""

import json
import math

import numpy as np
import pytest
from monitored import monitored_labels
from numpy.testing import assert_allclose

from diagnose.baseline import track_shafts
from diagnose.detectability import (
    MapConfig,
    detectability_map,
    machine_ids,
    run_outcome,
    size_bins,
    speed_bands,
)
from diagnose.detectability_report import (
    HEALTHY_ROW,
    markdown,
    power_table,
    rate_table,
    smallest_detected,
    write_report,
)
from diagnose.twins import clean_signals, noise_sigma, noisy_revolutions, twin_spec
from synth.cli import main
from synth.dataset import Plan, RunSpec, SpallSize, generate_dataset, simulate_physics

FA = 0.25  # tiny datasets: 3 healthy runs (or machines) calibrate 25 %


@pytest.fixture(scope="module")
def labels():
    return monitored_labels(n_machines=3, healthy_repeats=2, n_independent=2)


@pytest.fixture(scope="module")
def dmap(labels):
    return detectability_map(labels, MapConfig(draws=2, false_alarm=FA), workers=2)


def test_noise_added_afterwards_reproduces_the_stored_run(labels):
    # the stored run is its noise-free simulation plus sigma * N(0, 1) from
    # the run's own seed, sigma from the noise-free power (synth.sensor)
    row = labels.iloc[-3].to_dict()  # a spalled run of machine 2
    spec = RunSpec.from_row(row)
    stored = simulate_physics(spec, rng=np.random.default_rng(spec.seed)).signals
    clean = clean_signals(row)
    noise = np.random.default_rng(spec.seed).standard_normal(clean[:4].shape)
    rebuilt = clean[:4] + noise_sigma(clean[:4], spec.snr_db)[:, None] * noise
    assert_allclose(rebuilt, stored[:4], rtol=0, atol=1e-5 * np.abs(stored[:4]).max())
    assert_allclose(clean[4], stored[4])  # the tach carries no noise
    # the healthy twin: the same run without the spall, every other field kept
    twin = twin_spec(row, spall=False)
    assert not twin.spalled and math.isnan(twin.spall_width)
    assert twin.seed == spec.seed and twin.pair_seed == spec.pair_seed
    assert twin.snr_db == math.inf


def test_noisy_revolutions_equal_resampling_the_noisy_record(labels):
    row = labels.iloc[0].to_dict()
    clean = clean_signals(row)
    rng = np.random.default_rng(4)
    unit = rng.standard_normal(clean[:4].shape)
    sigma = noise_sigma(clean[:4], 3.0)
    noisy = clean[:4] + sigma[:, None] * unit
    kw = {"z_pinion": 27, "z_gear": 31}
    direct, _ = track_shafts(noisy, clean[4], 1e4, **kw, gear=False)
    c, _ = track_shafts(clean[:4], clean[4], 1e4, **kw, gear=False)
    u, _ = track_shafts(unit, clean[4], 1e4, **kw, gear=False)
    assert_allclose(noisy_revolutions(c, u, sigma).revs, direct.revs, atol=1e-9)


def test_bins_machines_and_bands(labels):
    ids = machine_ids(labels)
    assert set(ids[labels["machine_id"] >= 0]) == {0, 1, 2}
    indep = ids[labels["machine_id"] < 0]
    assert len(set(indep)) == len(indep) and np.all(indep < 0)
    sizes = size_bins(labels)
    assert len(sizes.names) == 3 and sizes.names[1].startswith("L2 4x16x2 mm (67")
    assert np.all(sizes.index[~labels["spalled"].to_numpy()] == -1)
    assert speed_bands(labels).names == ("1500", "3000")


def test_run_outcome_is_reproducible(labels):
    cfg = MapConfig(draws=1, false_alarm=FA, snr_bands=((0.0, 10.0),))
    row = labels.iloc[20].to_dict()
    a = run_outcome(row, cfg, keep_difference=True)
    b = run_outcome(row, cfg, keep_difference=True)
    for s in a.scores:
        assert_allclose(a.scores[s], b.scores[s])
    assert_allclose(a.difference, b.difference)
    other = run_outcome(row, MapConfig(draws=1, false_alarm=FA, seed=1,
                                       snr_bands=((0.0, 10.0),)), keep_difference=True)  # fmt: skip
    assert not np.allclose(a.difference, other.difference)


def test_twin_component_powers_grow_with_the_spall(dmap):
    t = power_table(dmap, "spall_vs_signal_db")
    for speed in t.columns:
        col = t[speed].to_numpy()
        assert np.all(np.diff(col) > 0), (speed, col)
    # the noise in the TSA difference signal falls with the record's
    # revolutions; the spall's component against it is a finite number
    assert np.all(np.isfinite(power_table(dmap, "spall_vs_noise_0db_db").to_numpy()))


def test_rates_of_both_regimes_with_false_alarms_near_the_stated_rate(dmap):
    regimes = set(dmap.rates["regime"])
    assert regimes == {"fleet:localisation", "fleet:sidebands", "monitored:peak"}
    mon = dmap.rates[dmap.rates["regime"] == "monitored:peak"]
    healthy = mon[mon["size"] == -1]
    # held-out healthy runs: each against the threshold of its machine's others
    fa = healthy["hits"].sum() / healthy["n"].sum()
    n = healthy["n"].sum()
    assert fa <= FA + 3 * math.sqrt(FA * (1 - FA) / n) + 0.05
    # the largest spall at the highest SNR band: found in most monitored runs
    big = mon[(mon["size"] == 2) & (mon["band"] == 0)]
    assert big["hits"].sum() / big["n"].sum() >= 0.5


def test_tables_and_smallest_size(dmap):
    t = rate_table(dmap, "monitored:peak", 0)
    assert list(t.index) == [*dmap.sizes.names, HEALTHY_ROW]
    assert list(t.columns) == ["1500", "3000"]
    assert np.nanmax(t.to_numpy()) <= 100.0
    s = smallest_detected(dmap, "monitored:peak", 0, goal=0.0)
    assert list(s) == [dmap.sizes.names[0]] * 2  # everything passes a goal of 0
    s = smallest_detected(dmap, "monitored:peak", 0, goal=1.01)
    assert list(s) == ["none", "none"]


def test_report_files(dmap, tmp_path):
    paths = write_report(
        dmap, tmp_path / "map", command="gearspall detectability x", source="test"
    )
    text = paths["markdown"].read_text()
    assert "Twin component powers" in text
    for regime in ("fleet:localisation", "fleet:sidebands", "monitored:peak"):
        assert f"## {regime}" in text
    data = json.loads(paths["json"].read_text())
    assert data["config"]["false_alarm"] == FA
    assert {r["regime"] for r in data["rates"]} >= {"monitored:peak"}
    assert paths["plot"].stat().st_size > 10_000
    assert not list((tmp_path / "map").glob("*.partial*"))
    assert (
        markdown(dmap, command="c", source="s").count("| healthy (false alarms) |")
        == 12
    )


def test_config_is_checked():
    with pytest.raises(ValueError, match="regimes must be"):
        MapConfig(regimes=("bench",))
    with pytest.raises(ValueError, match="low < high"):
        MapConfig(snr_bands=((10.0, 0.0),))
    with pytest.raises(ValueError, match="false_alarm"):
        MapConfig(false_alarm=0.0)


@pytest.fixture(scope="module")
def small_dataset(tmp_path_factory):
    plan = Plan(
        n_runs=16, duration=0.4, block_size=8, healthy_fraction=0.5,
        speed_cells=(1500.0, 3000.0), load_cells=(150.0,),
        spall_levels=(SpallSize(width=4e-3, length=16e-3, depth=2e-3),),
    )  # fmt: skip
    out = tmp_path_factory.mktemp("ds") / "small"
    generate_dataset(out, plan, seed=3, workers=2)
    return out


@pytest.mark.slow
def test_command_writes_the_map(small_dataset, tmp_path, capsys):
    out = tmp_path / "map"
    argv = ["detectability", "--data", str(small_dataset), "--out", str(out),
            "--draws", "1", "--false-alarm", "0.25", "--regimes", "fleet",
            "--workers", "2"]  # fmt: skip
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "detectability.md" in printed
    text = (out / "detectability.md").read_text()
    assert "--false-alarm 0.25" in text  # the exact command is in the report
    assert "fleet:localisation" in text and "monitored:peak" not in text


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--snr-bands", "20-40"], "is not LO:HI"),
        (["--regimes", "bench"], "regimes must be"),
        (["--false-alarm", "2"], "false_alarm must be"),
    ],
)
def test_command_bad_input_is_one_line_exit_2(
    small_dataset, tmp_path, capsys, extra, message
):
    argv = [
        "detectability",
        "--data",
        str(small_dataset),
        "--out",
        str(tmp_path),
        *extra,
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_command_refuses_a_missing_dataset(tmp_path, capsys):
    assert (
        main(
            ["detectability", "--data", str(tmp_path / "none"), "--out", str(tmp_path)]
        )
        == 2
    )
    assert "not a gearspall dataset" in capsys.readouterr().err
