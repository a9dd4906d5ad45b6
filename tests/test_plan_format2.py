"""Plan format 2: monitored machines, sizes between levels, flank-relative spall
positions, SNR mixtures, the contact model as a parameter, class balance, twins.

docs/plan_format.md. The physics of the runs is not exercised here (the
ToySimulator double and the draws only); tests/test_dataset_physics.py runs
the real simulator on a tiny format-2 dataset.
"""

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from toy import ToySimulator, machine_plan

from synth.dataset import (
    PARAMETERS,
    Machines,
    Mixture,
    Plan,
    Progressions,
    SpallSize,
    Uniform,
    draw_runs,
    expected_class_counts,
    generate_dataset,
    label_frame,
    open_dataset,
    resimulate,
    twin_spec,
)
from synth.dataset.simulator import run_conditions
from synth.dynamics import Conditions
from synth.geometry import active_flank_x
from synth.params import GearPair
from synth.sensor import channels_for

PAIR = GearPair.paper()
MACHINE_FIELDS = (
    "pair_seed",
    "eccentricity_pinion",
    "eccentricity_gear",
    "pitch_error",
    "roughness",
    "backlash",
    "te_amplitude",
    "support_stiffness_factor",
    "resonance_frequency",
    "spall_angle",
    "spall_x_position",
    "spall_contact",
    "spall_tooth",
)


@pytest.fixture(scope="module")
def plan():
    return machine_plan()


@pytest.fixture(scope="module")
def labels(plan):
    return label_frame(draw_runs(plan, seed=1), plan, channels_for("m/s^2"))


def _toml(tmp_path, text):
    path = tmp_path / "plan.toml"
    path.write_text(text)
    return path


# --------------------------------------------------------------------------- #
# the file format
# --------------------------------------------------------------------------- #
FORMAT2 = """
format = 2
n_runs = 24
duration_s = 0.5
[cells]
speed_rpm = [300, 1000, 3000]
load_torque_nm = [60, 220]
[[spall_levels]]
width_mm = 1.0
length_mm = 2.0
depth_mm = 0.2
[[spall_levels]]
width_mm = 4.0
length_mm = 16.0
depth_mm = 2.0
[[spall_levels]]
width_mm = 10.0
length_mm = 19.5
depth_mm = 4.0
[spall_sizes]
between = 0.25
weights = [1, 2, 1]
[spall]
x_position = { uniform = [0, 1] }
angle_deg = { uniform = [14, 22] }
[mesh]
spall_contact = { choice = ["paper", "slices"] }
[sensor]
snr_db = { mixture = [{ uniform = [20, 40] }, { uniform = [-4, 20] }], weights = [3, 2] }
[machines]
count = 2
healthy_records = 4
spalled_records = 3
growth = "geometric"
start = { width_mm = 1.0, length_mm = 2.0, depth_mm = 0.2 }
end = { width_mm = 10.0, length_mm = 19.5, depth_mm = 4.0 }
[progressions]
count = 1
steps = 3
growth = "geometric"
start = { width_mm = 1.0, length_mm = 2.0, depth_mm = 0.2 }
end = { width_mm = 4.0, length_mm = 16.0, depth_mm = 2.0 }
[severity]
bins_mm3 = [2, 100]
names = ["small", "moderate", "severe"]
min_runs = 3
max_ratio = 4
"""


def test_a_format2_file_reads_and_round_trips_exactly(tmp_path):
    plan = Plan.from_toml(_toml(tmp_path, FORMAT2))
    assert plan.format_version == 2
    assert plan.spall_between == 0.25 and plan.spall_level_weights == (1.0, 2.0, 1.0)
    assert plan.machines == Machines(
        count=2,
        healthy_records=4,
        spalled_records=3,
        start=SpallSize(width=1e-3, length=2e-3, depth=0.2e-3),
        end=SpallSize(width=10e-3, length=19.5e-3, depth=4e-3),
    )
    assert plan.progressions.growth == "geometric"
    snr = plan.parameters["snr_db"]
    assert isinstance(snr, Mixture) and snr.weights == (3.0, 2.0)
    assert plan.n_records == 24 + 2 * 7 + 3 + 1
    d = plan.to_dict()
    assert d["format"] == 2 and Plan.from_dict(d) == plan
    # a plan with format-1 features only is still written as format 1
    assert Plan(n_runs=3).to_dict()["format"] == 1


@pytest.mark.parametrize(
    "edit, match",
    [
        (("format = 2", "format = 1"), "says format = 1 but uses format-2 keys"),
        (("format = 2", "format = 3"), "format 3 is not supported"),
        (("count = 2\n", "count = 2\nrecords = 4\n"), "unknown key machines.records"),
        (("between = 0.25", "betwen = 0.25"), "unknown key spall_sizes.betwen"),
        (("min_runs = 3", "min_run = 3"), "unknown key severity.min_run"),
        (("weights = [1, 2, 1]", "weights = [1, 2]"), "one number >= 0 per spall level"),
        (("between = 0.25", "between = 1.5"), r"between must be a number in \[0, 1\]"),
        (('growth = "geometric"\nstart = { width_mm = 1.0, length_mm = 2.0, depth_mm = 0.2 }\nend = { width_mm = 10.0',
          'growth = "cubic"\nstart = { width_mm = 1.0, length_mm = 2.0, depth_mm = 0.2 }\nend = { width_mm = 10.0'),
         "machines.growth must be one of linear, geometric"),
        (("x_position = { uniform = [0, 1] }", "x_position = { uniform = [0, 1.5] }"),
         "above its largest admissible value 1"),
        (('spall_contact = { choice = ["paper", "slices"] }', 'spall_contact = "hertz"'),
         "must be one of paper, slices"),
        (("{ uniform = [-4, 20] }], weights", "{ choice = [1, 2] }], weights"),
         "mixture must be an array of ranges"),
        (("min_runs = 3", "min_runs = 30"), "expected to hold .* fewer than"),
        (("max_ratio = 4", "max_ratio = 1.1"), "severity classes are unbalanced"),
        (("width_mm = 10.0\nlength_mm = 19.5", "width_mm = 10.5\nlength_mm = 19.5"),
         "spans more than the active flank"),
    ],
)  # fmt: skip
def test_bad_format2_plans_are_one_line_errors(tmp_path, edit, match):
    text = FORMAT2.replace(*edit)
    assert text != FORMAT2
    with pytest.raises(ValueError, match=match) as exc:
        Plan.from_toml(_toml(tmp_path, text))
    assert "\n" not in str(exc.value) and str(exc.value).startswith("plan: ")


def test_x_start_and_x_position_exclude_each_other():
    with pytest.raises(ValueError, match=r"x_start_mm or spall\.x_position, not both"):
        Plan(
            parameters={
                "spall_x_start": Uniform(low=65e-3, high=66e-3),
                "spall_x_position": Uniform(low=0.0, high=1.0),
            }
        )


# --------------------------------------------------------------------------- #
# sizes and positions
# --------------------------------------------------------------------------- #
def test_every_drawn_spall_sits_on_the_active_flank_even_the_largest(tmp_path):
    plan = Plan.from_toml(_toml(tmp_path, FORMAT2))
    x_lo, x_hi = active_flank_x(PAIR)
    runs = [r for r in draw_runs(plan, seed=4) if r.spalled]
    widths = [r.spall_width for r in runs]
    assert max(widths) == pytest.approx(10e-3)  # the whole active flank height
    for r in runs:
        x_end = r.spall_x_start + r.spall_width * math.cos(r.spall_angle)
        assert x_lo - 1e-12 <= r.spall_x_start and x_end <= x_hi + 1e-12
        room = x_hi - x_lo - r.spall_width * math.cos(r.spall_angle)
        assert r.spall_x_start == pytest.approx(x_lo + r.spall_x_position * room)


def test_sizes_between_levels_lie_between_their_two_levels(plan, labels):
    lv = plan.spall_levels
    between = labels[labels["spall_between"] >= 0]
    on = labels[labels["spall_level"] >= 0]
    indep = labels[(labels["machine_kind"] == "run") & labels["spalled"]]
    assert len(between) + len(on) == len(indep)
    assert 0.15 < len(between) / len(indep) < 0.45  # spall_between = 0.3
    assert (between["spall_level"] == -1).all() and (on["spall_between"] == -1).all()
    for _, row in between.iterrows():
        a, b = lv[row["spall_between"]], lv[row["spall_between"] + 1]
        for dim in ("width", "length", "depth"):
            assert getattr(a, dim) <= row[f"spall_{dim}"] <= getattr(b, dim)
        assert a.removed_volume <= row["removed_volume"] <= b.removed_volume
    for _, row in on.iterrows():
        assert row["spall_width"] == lv[row["spall_level"]].width


def test_snr_mixture_puts_its_weight_in_each_range(plan, labels):
    indep = labels[labels["machine_kind"] == "run"]
    plant = indep["snr_db"].between(20, 40).mean()
    assert plant == pytest.approx(0.5, abs=1.5 / len(indep))  # LHS: stratified
    assert labels["snr_db"].min() >= -4 and labels["snr_db"].max() <= 40
    assert (labels["snr_db"] < 0).any()  # the harsh tail is drawn


def test_the_contact_model_is_a_label_and_binds_to_the_mesh_model(labels):
    assert set(labels["spall_contact"]) == {"paper", "slices"}
    row = labels[labels["spall_contact"] == "slices"].iloc[0]
    from synth.dataset import RunSpec

    c = run_conditions(RunSpec.from_row(row), Conditions())
    assert c.mesh.spall_contact == "slices"


# --------------------------------------------------------------------------- #
# machines
# --------------------------------------------------------------------------- #
def test_a_monitored_machine_is_one_pair_recorded_at_many_conditions(plan, labels):
    mon = labels[labels["machine_kind"] == "monitored"]
    assert mon["machine_id"].nunique() == plan.machines.count
    for mid, m in mon.groupby("machine_id"):
        assert mid == m["run_id"].min()  # the id of its first record
        assert list(m["machine_record"]) == list(range(plan.machines.records))
        for f in MACHINE_FIELDS:
            vals = m.loc[m["spalled"], f] if f.startswith("spall_") else m[f]
            if f == "spall_contact":
                vals = m[f]
            assert vals.nunique(dropna=False) == 1, f
        healthy = m[~m["spalled"]]
        assert len(healthy) == plan.machines.healthy_records
        assert (
            healthy["machine_record"].max()
            < m.loc[m["spalled"], "machine_record"].min()
        )
        # fresh conditions and noise: every speed cell among its healthy records
        assert set(healthy["speed_cell"]) == set(range(len(plan.speed_cells)))
        assert m["snr_db"].nunique() == len(m) and m["seed"].nunique() == len(m)
        # the spall grows by a constant volume ratio (geometric growth)
        vol = m.loc[m["spalled"], "removed_volume"].to_numpy()
        assert np.all(np.diff(vol) > 0)
        start, end = plan.machines.start, plan.machines.end
        assert vol[0] == pytest.approx(start.removed_volume)
        assert vol[-1] == pytest.approx(end.removed_volume)


def test_independent_runs_are_machines_of_their_own(labels):
    indep = labels[labels["machine_kind"] == "run"]
    assert_array_equal(indep["machine_id"], indep["run_id"])
    assert labels["machine_id"].dtype.kind == "i" and (labels["machine_id"] >= 0).all()
    other = labels[labels["machine_kind"] != "run"]
    assert not set(other["machine_id"]) & set(indep["machine_id"])


def test_progressions_are_machines_and_can_grow_geometrically():
    plan = Plan(
        n_runs=2,
        progressions=Progressions(
            count=2,
            steps=4,
            start=SpallSize(width=1e-3, length=2e-3, depth=0.2e-3),
            end=SpallSize(width=8e-3, length=19e-3, depth=3e-3),
            growth="geometric",
        ),
    )
    runs = draw_runs(plan, seed=0)
    for k in range(2):
        recs = [r for r in runs if r.progression == k]
        assert {r.machine_id for r in recs} == {recs[0].run_id}
        assert {r.machine_kind for r in recs} == {"progression"}
        vol = [r.spall().removed_volume for r in recs if r.spalled]
        ratio = np.diff(np.log(vol))
        assert np.ptp(ratio) < 0.25 * ratio.mean()  # nearly constant ratio
    linear = dataclasses.replace(
        plan, progressions=dataclasses.replace(plan.progressions, growth="linear")
    )
    vol = [
        r.spall().removed_volume
        for r in draw_runs(linear, 0)
        if r.progression == 0 and r.spalled
    ]
    # linear growth spends its first steps far below the geometric ones
    assert vol[1] / vol[0] > 2 * (np.diff(np.log(vol))[-1])


# --------------------------------------------------------------------------- #
# severity classes
# --------------------------------------------------------------------------- #
def test_expected_class_counts_are_what_a_drawn_dataset_holds(plan, labels):
    want = expected_class_counts(plan)
    assert sum(want.values()) == pytest.approx(plan.n_records)
    got = labels["severity_name"].value_counts()
    for name, c in want.items():
        assert abs(got.get(name, 0) - c) <= max(3.0, 0.15 * c), name
    # exact for the machines: their sizes are fixed
    mon = labels[labels["machine_kind"] == "monitored"]
    m = plan.machines
    assert (~mon["spalled"]).sum() == m.count * m.healthy_records


def test_the_plan_refuses_classes_that_miss_what_it_asks(plan):
    want = expected_class_counts(plan)
    least = min(want.values())
    Plan(**{**_kwargs(plan), "severity_min_runs": int(least)})
    with pytest.raises(ValueError, match="expected to hold"):
        Plan(**{**_kwargs(plan), "severity_min_runs": int(least) + 2})
    spalled = [v for k, v in want.items() if k != "healthy"]
    ratio = max(spalled) / min(spalled)
    Plan(**{**_kwargs(plan), "severity_max_ratio": ratio * 1.01})
    with pytest.raises(ValueError, match="unbalanced"):
        Plan(**{**_kwargs(plan), "severity_max_ratio": ratio * 0.99})


def _kwargs(plan):
    return {f.name: getattr(plan, f.name) for f in dataclasses.fields(plan)}


# --------------------------------------------------------------------------- #
# twins
# --------------------------------------------------------------------------- #
def test_twin_specs_drop_the_spall_the_noise_or_the_errors(labels):
    from synth.dataset import RunSpec

    spec = RunSpec.from_row(labels[labels["spalled"]].iloc[0])
    assert twin_spec(spec) is spec
    healthy = twin_spec(spec, spall=False)
    assert not healthy.spalled and healthy.spall() is None
    assert math.isnan(healthy.spall_width) and healthy.spall_level == -1
    assert twin_spec(spec, noise=False).snr_db == math.inf
    clean = twin_spec(spec, errors=False)
    assert (clean.eccentricity_pinion, clean.eccentricity_gear, clean.pitch_error) == (
        0.0,
        0.0,
        0.0,
    )
    same = ("seed", "pair_seed", "speed_rpm", "load_torque", "backlash", "machine_id")
    for f in same:
        assert getattr(healthy, f) == getattr(spec, f) == getattr(clean, f)


def test_resimulate_gives_the_stored_signal_or_its_twins(tmp_path):
    plan = machine_plan(n_runs=6, machines=None, severity_bins=(4e-9, 9e-9),
                        severity_names=("incipient", "moderate", "severe"))  # fmt: skip
    out = tmp_path / "ds"
    sim = ToySimulator()
    generate_dataset(out, plan, seed=2, workers=1, simulator=sim)
    ds = open_dataset(out)
    row = ds.labels[ds.labels["spalled"]].iloc[0]
    stored = ds.signal(int(row["run_id"]))
    assert_array_equal(resimulate(row, sim), stored)
    assert_array_equal(
        resimulate(row, sim, spall=True, noise=True, errors=True), stored
    )
    twin = resimulate(row, sim, spall=False, noise=False)
    from synth.dataset import RunSpec

    spec = twin_spec(RunSpec.from_row(row), spall=False, noise=False)
    assert_array_equal(twin, sim(spec, rng=np.random.default_rng(spec.seed)).signals)
    assert not np.array_equal(twin[:4], stored[:4])
    assert_array_equal(twin[4], stored[4])  # the tach


def test_the_registry_knows_the_new_parameters():
    assert PARAMETERS["spall_x_position"].key == "spall.x_position"
    assert PARAMETERS["spall_contact"].sets == "mesh.spall_contact"


# --------------------------------------------------------------------------- #
# the bundled plans
# --------------------------------------------------------------------------- #
def test_the_default_plan_is_the_benchmark_and_holds_what_it_promises():
    plan = Plan.default()
    assert plan == Plan.bundled("benchmark") == Plan.resolve("benchmark")
    assert plan.format_version == 2
    assert plan.speed_cells == (300.0, 600.0, 1000.0, 1500.0, 2000.0, 3000.0)
    assert len(plan.load_cells) == 4
    vol = [lv.removed_volume * 1e9 for lv in plan.spall_levels]
    assert vol[0] < 0.2 and vol[-1] > 350 and any(abs(v - 67.02) < 0.01 for v in vol)
    assert plan.spall_levels[-1].length / PAIR.face_width >= 0.95
    # >= 10 complete pinion revolutions between tach edges at the lowest speed
    assert plan.duration * min(plan.speed_cells) / 60 >= 11
    assert plan.machines.healthy_records >= 19  # a 5 % own-history threshold
    assert plan.parameters["snr_db"].support() == (-4.0, 40.0)
    assert set(plan.parameters["spall_contact"].values) == {"paper", "slices"}
    assert plan.n_records == 608
    # the classes are balanced as the plan specifies, expected and drawn
    want = expected_class_counts(plan)
    spalled = [v for k, v in want.items() if k != "healthy"]
    assert min(want.values()) >= plan.severity_min_runs == 75
    assert max(spalled) / min(spalled) <= plan.severity_max_ratio == 1.15
    lab = label_frame(draw_runs(plan), plan, channels_for("m/s^2"))
    got = lab["severity_name"].value_counts()
    assert min(got) >= plan.severity_min_runs
    drawn = [got[k] for k in plan.severity_names]
    assert max(drawn) / min(drawn) <= plan.severity_max_ratio
    for name, c in want.items():
        assert abs(got[name] - c) <= 6, name
    # every held-out axis has something on both sides
    assert lab.groupby("speed_rpm").size().min() >= 90
    assert lab.groupby(["speed_rpm", "load_torque"]).size().min() >= 15
    assert (lab["spall_level"].value_counts() >= 12).all()
    assert lab["spall_contact"].value_counts().min() == len(lab) // 2


def test_plans_resolve_by_name_or_path(tmp_path):
    path = _toml(tmp_path, FORMAT2)
    assert Plan.resolve(path) == Plan.from_toml(path)
    assert Plan.resolve("incipient") == Plan.bundled("incipient")
    with pytest.raises(ValueError, match="did you mean 'benchmark'"):
        Plan.resolve("benchmrk")
    with pytest.raises(ValueError, match="no bundled plan 'default'"):
        Plan.bundled("default")


def test_another_size_drops_the_balance_spec_with_a_warning(tmp_path):
    plan = machine_plan(severity_min_runs=5)
    with pytest.warns(UserWarning, match="specified for n_runs = 60; not checked"):
        report = generate_dataset(
            tmp_path / "ds", plan, n=3, seed=0, workers=1, simulator=ToySimulator()
        )
    assert report.status == "complete" and report.n_runs == 3 + 4 * 9
    kept = Plan.from_dict(open_dataset(tmp_path / "ds").manifest["plan"])
    assert kept.n_runs == 3 and kept.severity_min_runs == 0
    with pytest.raises(ValueError, match="expected to hold"):
        dataclasses.replace(plan, n_runs=3)  # the plan itself stays strict
