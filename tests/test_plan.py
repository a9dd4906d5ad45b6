"""Sampling plans: TOML and Python forms, validation before any work, designs, seeds."""

import dataclasses
import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synth.dataset import (
    PARAMETERS,
    Choice,
    Fixed,
    LogUniform,
    Plan,
    Progressions,
    RunSpec,
    SpallSize,
    Uniform,
    draw_runs,
    severity_class,
)
from synth.geometry import active_flank_x
from synth.params import GearPair, Spall

MM = 1e-3


def _toml(tmp_path, text):
    path = tmp_path / "plan.toml"
    path.write_text(text)
    return path


# --------------------------------------------------------------------------- #
# the bundled default
# --------------------------------------------------------------------------- #
def test_incipient_plan_covers_the_paper_pair_healthy_and_spalled():
    # the default plan until issue 15, kept by name
    plan = Plan.bundled("incipient")
    assert plan.pair == "paper"
    speed = plan.parameters["speed_rpm"]
    assert isinstance(speed, Uniform)
    assert (speed.low, speed.high) == (300.0, 3000.0)
    assert 0 < plan.healthy_fraction < 1
    snr = plan.parameters["snr_db"]
    assert math.isfinite(snr.high)  # realistic noise: never noise-free
    runs = draw_runs(plan)
    assert len(runs) == plan.n_records
    assert {r.spalled for r in runs} == {True, False}
    # healthy-gear variability and speed profiles are drawn
    assert min(r.eccentricity_pinion for r in runs) > 0
    assert min(r.pitch_error for r in runs) > 0
    assert {r.speed_profile for r in runs} == {
        "constant",
        "ramp_up",
        "ramp_down",
        "fluctuation",
    }


def test_toml_and_python_forms_are_the_same_plan(tmp_path):
    path = _toml(
        tmp_path,
        """
n_runs = 12
duration_s = 0.5
fs_hz = 20000
design = "sobol"
[operating]
speed_rpm = { log_uniform = [300, 3000] }
speed_profile = { choice = ["constant", "ramp_up"], weights = [3, 1] }
[spall]
width_mm = { uniform = [1, 3] }
depth_mm = 0.4
angle_deg = 18
[sensor]
snr_db = { uniform = [0, 10] }
unit = "g"
""",
    )
    from_file = Plan.from_toml(path)
    in_python = Plan(
        n_runs=12,
        duration=0.5,
        fs=20_000.0,
        design="sobol",
        sensor_unit="g",
        parameters={
            "speed_rpm": LogUniform(low=300.0, high=3000.0),
            "speed_profile": Choice(values=("constant", "ramp_up"), weights=(3.0, 1.0)),
            "spall_width": Uniform(low=1 * MM, high=3 * MM),
            "spall_depth": Fixed(value=0.4 * MM),
            "spall_angle": Fixed(value=math.radians(18)),
            "snr_db": Uniform(low=0.0, high=10.0),
        },
    )
    assert from_file.to_dict() == in_python.to_dict()
    assert_allclose(
        from_file.parameters["spall_angle"].value, math.radians(18), rtol=1e-15
    )
    # and the TOML form round-trips
    assert Plan.from_dict(from_file.to_dict()).to_dict() == from_file.to_dict()
    assert draw_runs(from_file, 3) == draw_runs(in_python, 3)


# --------------------------------------------------------------------------- #
# bad plans: one line, before any work
# --------------------------------------------------------------------------- #
BAD_PLANS = {
    "unknown top key": ("n_run = 4", "unknown key 'n_run'"),
    "unknown parameter": (
        "[operating]\nsped_rpm = 600",
        "unknown key 'operating.sped_rpm'",
    ),
    "unknown section": ("[opperating]\nspeed_rpm = 600", "unknown key 'opperating'"),
    "empty range": (
        "[operating]\nspeed_rpm = { uniform = [3000, 300] }",
        "empty range",
    ),
    "zero-width range": (
        "[operating]\nspeed_rpm = { uniform = [600, 600] }",
        "empty range",
    ),
    "snr as text": ('[sensor]\nsnr_db = "10"', "sensor.snr_db must be a number"),
    "choice of text": (
        '[sensor]\nsnr_db = { choice = [10, "20"] }',
        "must hold numbers",
    ),
    "depth above half the width": (
        "[spall]\nwidth_mm = { uniform = [1, 4] }\ndepth_mm = { uniform = [0.1, 0.8] }",
        "exceeds half of the narrowest",
    ),
    "off the active flank (tip)": (
        "[spall]\nx_start_mm = 72\nwidth_mm = 4",
        "cannot fit the active flank",
    ),
    "off the active flank (root)": (
        "[spall]\nx_start_mm = { uniform = [60, 66] }",
        "cannot fit the active flank",
    ),
    "longer than the face": ("[spall]\nlength_mm = 24", "exceeds the face width"),
    "level too deep": (
        "[[spall_levels]]\nwidth_mm = 2\nlength_mm = 8\ndepth_mm = 1.5",
        "depth exceeds half the width",
    ),
    "no such tooth": ("[spall]\ntooth = 27", "does not exist"),
    "log-uniform through zero": (
        "[mesh]\nbacklash_um = { log_uniform = [0, 50] }",
        "log_uniform needs low > 0",
    ),
    "below the admissible range": ("[surface]\nfractal_dimension = 2.5", "above its"),
    "unknown distribution": (
        "[operating]\nspeed_rpm = { normal = [600, 10] }",
        "unknown key 'operating.speed_rpm.normal'",
    ),
    "bare list": ("[operating]\nspeed_rpm = [300, 600]", "choice"),
    "bad design": ('design = "grid"', "design must be one of"),
    "fractional sample count": (
        "duration_s = 0.00015\nfs_hz = 10000",
        "not a whole number of samples",
    ),
    "cells and a distribution": (
        "[operating]\nspeed_rpm = 600\n[cells]\nspeed_rpm = [300]",
        "not both",
    ),
    "bad severity bins": ("[severity]\nbins_mm3 = [9, 4]", "must increase"),
    "bad speed profile": ('[operating]\nspeed_profile = "jerky"', "must be one of"),
    "toml syntax": ("n_runs = = 3", "plan:"),
}


@pytest.mark.parametrize("case", BAD_PLANS, ids=list(BAD_PLANS))
def test_bad_plan_is_a_one_line_value_error(tmp_path, case):
    text, match = BAD_PLANS[case]
    with pytest.raises(ValueError, match=match) as info:
        Plan.from_toml(_toml(tmp_path, text))
    assert "\n" not in str(info.value)
    assert str(info.value).startswith("plan: ")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"parameters": {"spall_widht": Fixed(value=1e-3)}}, "unknown parameter"),
        ({"parameters": {"speed_rpm": Uniform(low=3000.0, high=300.0)}}, "empty range"),
        ({"parameters": {"snr_db": Fixed(value="10")}}, "got the text '10'"),
        ({"parameters": {"spall_depth": Fixed(value=3e-3)}}, "exceeds half"),
        (
            {
                "spall_levels": (SpallSize(width=4e-3, length=8e-3, depth=1e-3),),
                "parameters": {"spall_x_start": Fixed(value=71e-3)},
            },
            "cannot fit",
        ),
        ({"n_runs": -1}, "n_runs must be an integer >= 0"),
        ({"healthy_fraction": 1.5}, "healthy_fraction"),
        ({"seed": -3}, "seed must be"),
    ],
)
def test_bad_python_plan_is_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Plan(**kwargs)


def test_all_healthy_plan_ignores_spall_ranges():
    # no spall is drawn, so a spall range that could not fit is not an error
    plan = Plan(healthy_fraction=1.0, parameters={"spall_depth": Fixed(value=3e-3)})
    assert not any(r.spalled for r in draw_runs(plan))


# --------------------------------------------------------------------------- #
# severity (the active flank: tests/test_geometry.py)
# --------------------------------------------------------------------------- #
def test_severity_classes_use_the_documented_volume_bins():
    bins = (4e-9, 9e-9)
    assert severity_class(math.nan, bins) == 0
    assert severity_class(3.9e-9, bins) == 1
    assert severity_class(4e-9, bins) == 2  # edges belong to the upper class
    assert severity_class(8.9e-9, bins) == 2
    assert severity_class(Spall.paper().removed_volume, bins) == 3
    # Table 1's spall: an ellipsoid cap of 67.0 mm^3 (r = 2 mm, c = 8 mm, h = 2 mm)
    assert_allclose(
        Spall.paper().removed_volume, math.pi * 4 * 4 * 4 / 3 * 1e-9, rtol=1e-12
    )


# --------------------------------------------------------------------------- #
# designs and seeds
# --------------------------------------------------------------------------- #
def _varied_plan(design, n=40, **kw):
    return Plan(
        n_runs=n,
        design=design,
        healthy_fraction=0.25,
        **kw,
        parameters={
            "speed_rpm": Uniform(low=300.0, high=3000.0),
            "load_torque": LogUniform(low=50.0, high=400.0),
            "spall_width": Uniform(low=1e-3, high=4e-3),
            "spall_depth_ratio": Uniform(low=0.2, high=1.0),
            "spall_x_start": Uniform(low=65e-3, high=69e-3),
            "spall_angle": Uniform(low=math.radians(10), high=math.radians(25)),
            "snr_db": Uniform(low=0.0, high=20.0),
        },
    )


def test_latin_hypercube_stratifies_every_parameter():
    runs = draw_runs(_varied_plan("lhs", n=40), seed=5)
    speed = np.array([r.speed_rpm for r in runs])
    strata = np.floor((speed - 300) / 2700 * 40).astype(int)
    assert sorted(strata) == list(range(40))  # one run per stratum
    assert sum(not r.spalled for r in runs) == 10  # 25 % of 40, exactly


@pytest.mark.parametrize("design", ["random", "lhs", "sobol"])
def test_every_drawn_spall_fits_and_values_lie_in_their_ranges(design):
    plan = _varied_plan(design, n=64)
    runs = draw_runs(plan, seed=11)
    lo, hi = active_flank_x(plan.gear_pair())
    for r in runs:
        assert 300 <= r.speed_rpm < 3000 and 50 <= r.load_torque < 400
        if r.spalled:
            s = r.spall()
            assert s.depth <= s.width / 2 * (1 + 1e-12)
            assert lo <= s.x_start and s.x_end <= hi
            assert 1e-3 <= s.width < 4e-3
        else:
            assert (
                r.spall() is None and math.isnan(r.spall_width) and r.spall_tooth == -1
            )


def test_seeds_come_from_seedsequence_spawned_by_run_index():
    runs = draw_runs(_varied_plan("random", n=6), seed=42)
    children = np.random.SeedSequence(42).spawn(6)
    for r, child in zip(runs, children, strict=True):
        words = child.generate_state(3, np.uint64)
        assert r.seed == int(words[0] >> np.uint64(1))
        assert r.pair_seed == int(words[1] >> np.uint64(1))
    assert len({r.seed for r in runs}) == 6


def test_random_design_is_a_prefix_of_a_larger_dataset():
    small = draw_runs(_varied_plan("random", n=5), seed=3)
    large = draw_runs(_varied_plan("random", n=20), seed=3)
    assert small == large[:5]
    assert draw_runs(_varied_plan("random", n=5), seed=4) != small


def test_same_plan_and_seed_draw_the_same_runs():
    plan = _varied_plan("lhs")
    assert draw_runs(plan, seed=9) == draw_runs(plan, seed=9)
    assert draw_runs(plan, seed=9) != draw_runs(plan, seed=10)
    assert draw_runs(dataclasses.replace(plan, seed=9)) == draw_runs(plan, seed=9)


def test_runspec_label_row_round_trips():
    run = draw_runs(_varied_plan("lhs", n=4), seed=1)[0]
    row = dataclasses.asdict(run)
    assert RunSpec.from_row(row) == run
    # every drawn parameter but the depth ratio (it becomes spall_depth) is a label
    fields = {f.name for f in dataclasses.fields(RunSpec)}
    assert set(PARAMETERS) - fields == {"spall_depth_ratio"}


def test_constant_speed_runs_record_no_speed_variation():
    plan = Plan(
        parameters={
            "speed_profile": Choice(values=("constant", "ramp_up")),
            "speed_variation": Uniform(low=0.05, high=0.1),
        }
    )
    for r in draw_runs(plan, seed=0):
        assert (r.speed_variation == 0) == (r.speed_profile == "constant")


# --------------------------------------------------------------------------- #
# cells, levels, progressions
# --------------------------------------------------------------------------- #
def test_speed_load_grid_cells_are_balanced_under_lhs():
    plan = Plan(
        n_runs=36,
        speed_cells=(300.0, 900.0, 1800.0),
        load_cells=(100.0, 300.0),
        healthy_fraction=0.0,
    )
    runs = draw_runs(plan, seed=2)
    cells = [(r.speed_cell, r.load_cell) for r in runs]
    assert {c: cells.count(c) for c in set(cells)} == {
        (s, w): 6 for s in range(3) for w in range(2)
    }
    for r in runs:
        assert r.speed_rpm == plan.speed_cells[r.speed_cell]
        assert r.load_torque == plan.load_cells[r.load_cell]


def test_spall_levels_replace_drawn_sizes(tmp_path):
    plan = Plan.from_toml(
        _toml(
            tmp_path,
            """
n_runs = 30
healthy_fraction = 0.2
[[spall_levels]]
width_mm = 1
length_mm = 4
depth_mm = 0.2
[[spall_levels]]
width_mm = 2
length_mm = 8
depth_mm = 0.5
[[spall_levels]]
width_mm = 4
length_mm = 16
depth_mm = 2
""",
        )
    )
    runs = draw_runs(plan, seed=0)
    for r in runs:
        if r.spalled:
            lv = plan.spall_levels[r.spall_level]
            assert (r.spall_width, r.spall_length, r.spall_depth) == (
                lv.width,
                lv.length,
                lv.depth,
            )
        else:
            assert r.spall_level == -1
    assert {r.spall_level for r in runs if r.spalled} == {0, 1, 2}


def test_progressions_grow_one_pair_in_steps():
    prog = Progressions(
        count=2,
        steps=4,
        start=SpallSize(width=1e-3, length=2e-3, depth=0.2e-3),
        end=SpallSize(width=4e-3, length=16e-3, depth=2e-3),
    )
    plan = dataclasses.replace(_varied_plan("lhs", n=5), progressions=prog)
    runs = draw_runs(plan, seed=0)
    assert len(runs) == 5 + 2 * 5
    assert [r.run_id for r in runs] == list(range(15))
    for k in range(2):
        recs = [r for r in runs if r.progression == k]
        assert [r.progression_step for r in recs] == list(range(5))
        assert not recs[0].spalled and all(r.spalled for r in recs[1:])
        vols = [r.spall().removed_volume for r in recs[1:]]
        assert np.all(np.diff(vols) > 0)
        assert_allclose(recs[-1].spall_width, 4e-3)
        # one gear pair, one operating condition; fresh noise per record
        for name in ("pair_seed", "speed_rpm", "load_torque", "snr_db", "backlash"):
            assert len({getattr(r, name) for r in recs}) == 1, name
        assert len({r.spall_x_start for r in recs[1:]}) == 1
        assert len({r.seed for r in recs}) == 5
    assert runs[5].pair_seed != runs[10].pair_seed


def test_plans_pickle_for_worker_processes():
    import pickle

    plan = Plan.default()
    assert pickle.loads(pickle.dumps(plan)) == plan


# --------------------------------------------------------------------------- #
# review fixes
# --------------------------------------------------------------------------- #
def _python_plan():
    return Plan(
        n_runs=5,
        parameters={
            "spall_width": Uniform(low=1.1e-3 / 3 * 4, high=3.7e-3),
            "spall_depth_ratio": Uniform(low=0.2 / 3, high=0.9),
            "spall_angle": Uniform(low=0.21, high=0.4),
            "spall_x_start": Choice(values=(0.06543210987, 0.0671)),
            "eccentricity_pinion": Fixed(value=7.3e-6 / 7),
            "pitch_error": LogUniform(low=1e-6 / 3, high=8e-6),
            "speed_rpm": Uniform(low=600.0 / 7, high=3000.0),
        },
        severity_bins=(1e-9 / 3, 7e-9 / 3),
        progressions=Progressions(
            count=1,
            steps=2,
            start=SpallSize(width=1e-3 / 3, length=2e-3 / 7, depth=1e-4 / 3),
            end=SpallSize(width=2e-3, length=4e-3, depth=5e-4),
        ),
    )


def test_a_python_built_plan_round_trips_exactly_through_its_dict_and_json():
    p = _python_plan()
    assert Plan.from_dict(p.to_dict()) == p
    assert Plan.from_dict(json.loads(json.dumps(p.to_dict()))) == p
    assert Plan.from_dict(Plan.default().to_dict()) == Plan.default()
    incipient = Plan.bundled("incipient")
    assert Plan.from_dict(incipient.to_dict()) == incipient
    # files stay tidy: a value that reads back exactly is written as it was given
    d = incipient.to_dict()
    assert d["spall"]["x_start_mm"] == {"uniform": [65.0, 69.0]}


def test_a_value_no_file_number_reproduces_is_written_exactly_in_si():
    from synth.dataset.distributions import to_file

    skipped = next(  # y * 1e-3 skips some floats; find one
        v
        for v in np.random.default_rng(0).uniform(0.065, 0.069, 2000).tolist()
        if isinstance(to_file(v, 1e-3), dict)
    )
    p = Plan(parameters={"spall_x_start": Fixed(value=skipped)})
    d = p.to_dict()
    assert d["spall"]["x_start_mm"] == {"si": skipped}
    assert Plan.from_dict(d) == p


@pytest.mark.parametrize(
    "parameters, match",
    [
        ({"spall_length": Uniform(low=2e-3, high=19.9e-3)}, "opens the whole face"),
        (
            {
                "spall_width": Fixed(value=10e-3),
                "spall_length": Fixed(value=5e-3),
                "spall_depth": Fixed(value=5e-3),
                "spall_angle": Fixed(value=math.radians(45.0)),
                "spall_x_start": Fixed(value=active_flank_x(GearPair.paper())[0]),
            },
            "root fillet",
        ),
    ],
)
def test_a_plan_whose_extreme_spall_the_physics_refuses_is_refused(parameters, match):
    with pytest.raises(ValueError, match=match) as exc:
        Plan(healthy_fraction=0.0, parameters=parameters)
    assert "\n" not in str(exc.value) and str(exc.value).startswith("plan: ")


def test_a_drawn_spall_the_physics_refuses_is_redrawn_from_the_runs_seed(monkeypatch):
    import synth.dataset.draw as draw_module

    plan = Plan(
        n_runs=40,
        design="random",
        healthy_fraction=0.25,
        parameters={
            "spall_width": Uniform(low=1e-3, high=4e-3),
            "spall_depth_ratio": Uniform(low=0.2, high=1.0),
        },
    )
    free = draw_runs(plan, seed=3)
    real = draw_module.spall_refusal
    monkeypatch.setattr(
        draw_module,
        "spall_refusal",
        lambda pair, spall: "too wide" if spall.width > 3e-3 else real(pair, spall),
    )
    runs = draw_runs(plan, seed=3)
    assert runs == draw_runs(plan, seed=3)  # deterministic
    assert all(r.spall_width <= 3e-3 for r in runs if r.spalled)
    redrawn = [a for a, b in zip(free, runs, strict=True) if a != b]
    assert redrawn and all(a.spall_width > 3e-3 for a in redrawn)
    for a, b in zip(free, runs, strict=True):  # only the spall is drawn again
        assert (a.seed, a.speed_rpm, a.spalled) == (b.seed, b.speed_rpm, b.spalled)
    monkeypatch.setattr(draw_module, "spall_refusal", lambda *a: "refused")
    with pytest.raises(
        ValueError, match=r"spall draws in a row .* cannot be simulated"
    ):
        draw_runs(plan, seed=3)


def test_a_resonance_the_sensor_cannot_filter_is_refused_by_the_plan():
    with pytest.raises(ValueError, match=r"sensor.resonance_hz up to 1e\+06") as exc:
        Plan(parameters={"resonance_frequency": Uniform(low=2500.0, high=1e6)})
    assert "\n" not in str(exc.value)
    Plan(fs=10_000.0, parameters={"resonance_frequency": Uniform(low=2e3, high=9e3)})


def test_a_load_the_teeth_cannot_carry_is_refused_by_the_plan(tmp_path):
    # Lewis: 1 GPa x 20 mm x 5 mm x 0.3 = 30 kN of mean mesh force, i.e. a load
    # torque of 30 kN x r_bg = 2.198 kN m on the paper's gear
    pair = GearPair.paper()
    limit = pair.max_mesh_force * pair.gear.base_radius
    assert_allclose(limit, 30e3 * 73.2777e-3, rtol=1e-6)
    match = r"up to 100000 N m on the gear is an input torque of .* beyond the 3e\+04 N"
    with pytest.raises(ValueError, match="operating.load_torque_nm " + match) as exc:
        Plan(parameters={"load_torque": Fixed(value=1e5)})
    assert "\n" not in str(exc.value) and str(exc.value).startswith("plan: ")
    with pytest.raises(ValueError, match="cells.load_torque_nm " + match):
        Plan(load_cells=(100.0, 1e5))
    with pytest.raises(ValueError, match="teeth carry"):
        Plan.from_toml(_toml(tmp_path, "[operating]\nload_torque_nm = 100000\n"))
    Plan(parameters={"load_torque": Uniform(low=50.0, high=0.99 * limit)})
    with pytest.raises(ValueError, match="teeth carry"):
        Plan(parameters={"load_torque": Uniform(low=50.0, high=1.01 * limit)})


def test_every_registry_entry_sets_a_field_of_a_simulation_record():
    # the generic binding of a run to the physics relies on these names
    from dataclasses import fields

    from synth.dynamics import Conditions
    from synth.sensor import SensorModel

    records = {f.name: type(f.default) for f in fields(Conditions)}
    records |= {"spall": Spall, "sensor": SensorModel}
    bound = {name for name, p in PARAMETERS.items() if p.sets is not None}
    for name in bound:
        p = PARAMETERS[name]
        record, _, attr = p.sets.partition(".")
        assert attr in {f.name for f in fields(records[record])}, p.sets
        assert p.form in ("value", "both", "factor")
    # by hand: the speed profile, the pitch-error pattern, and what the plan
    # derives a bound field from (the depth ratio, the position on the flank)
    assert set(PARAMETERS) - bound == {
        "speed_rpm",
        "speed_profile",
        "speed_variation",
        "speed_fluctuation_frequency",
        "spall_depth_ratio",
        "spall_x_position",
        "pitch_error",
    }
    run = next(r for r in draw_runs(Plan.default(), seed=2) if r.spalled)
    assert run.spall() == Spall(
        width=run.spall_width,
        length=run.spall_length,
        depth=run.spall_depth,
        angle=run.spall_angle,
        x_start=run.spall_x_start,
        tooth=run.spall_tooth,
    )
