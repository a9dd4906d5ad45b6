"""The run-level splits of the evaluation protocol (diagnose.splits).

Datasets made with the ToySimulator test double (tests/helpers/toy.py): a
48-run grid of speed x load cells with three spall levels and two
progressions, a 10-run dataset without cells or levels, and a 96-run
benchmark-shaped format-2 dataset (cells, levels and sizes between them,
four monitored machines).
"""

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from toy import ToySimulator, cell_plan, machine_plan, small_plan

from diagnose.splits import split as split_runs
from synth.dataset import generate_dataset, open_dataset


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """A dataset without cells or levels."""
    out = tmp_path_factory.mktemp("ref") / "ds"
    generate_dataset(out, small_plan(), seed=7, workers=1, simulator=ToySimulator())
    return (out,)


@pytest.fixture(scope="module")
def cells(tmp_path_factory):
    out = tmp_path_factory.mktemp("cells") / "ds"
    generate_dataset(
        out,
        cell_plan(),
        seed=3,
        workers=1,
        simulator=ToySimulator(fail_runs=frozenset({5})),
    )
    return open_dataset(out)


def _check_disjoint_and_ok(ds, split):
    parts = [set(split.train), set(split.validation), set(split.test)]
    assert not (parts[0] & parts[1] or parts[0] & parts[2] or parts[1] & parts[2])
    ok = set(ds.labels.index[ds.labels["status"] == "ok"])
    assert set().union(*parts) <= ok


def test_random_split_by_run_keeps_progressions_together(cells):
    split = split_runs(cells, "run", test=0.25, validation=0.2, seed=1)
    _check_disjoint_and_ok(cells, split)
    assert len(split.train) + len(split.validation) + len(split.test) == len(cells) - 1
    assert abs(len(split.test) - 0.25 * (len(cells) - 1)) <= 4
    lab = cells.labels
    for k in range(2):
        ids = set(lab.index[lab["progression"] == k])
        homes = [
            name
            for name, part in (
                ("train", split.train),
                ("val", split.validation),
                ("test", split.test),
            )
            if ids & set(part)
        ]
        assert len(homes) == 1
    assert not np.array_equal(split.test, split_runs(cells, "run", seed=2).test)


def test_split_by_speed_holds_out_whole_speed_cells(cells):
    split = split_runs(cells, "speed", validation=0.2, seed=0)
    _check_disjoint_and_ok(cells, split)
    # default: the highest speed (extrapolation) and an interior one (interpolation)
    assert split.held_out == (900.0, 2400.0)
    lab = cells.labels
    test_speeds = set(lab.loc[split.test, "speed_rpm"])
    train_speeds = set(
        lab.loc[np.concatenate([split.train, split.validation]), "speed_rpm"]
    )
    assert test_speeds == {900.0, 2400.0}
    assert train_speeds == {300.0, 1500.0}
    chosen = split_runs(cells, "speed", held_out=[300.0])
    assert set(lab.loc[chosen.test, "speed_rpm"]) == {300.0}
    with pytest.raises(ValueError, match="is not a speed cell"):
        split_runs(cells, "speed", held_out=[1000.0])


def test_split_by_spall_size_holds_out_whole_levels(cells):
    split = split_runs(cells, "spall_size", test=0.25, seed=0)
    _check_disjoint_and_ok(cells, split)
    assert split.held_out == (1, 2)  # largest volume and the middle one
    lab = cells.labels
    train = lab.loc[np.concatenate([split.train, split.validation])]
    test = lab.loc[split.test]
    assert set(train.loc[train["spalled"], "spall_level"]) == {0}
    assert set(test.loc[test["spalled"], "spall_level"]) == {1, 2}
    assert (~test["spalled"]).any() and (
        ~train["spalled"]
    ).any()  # healthy on both sides
    assert (lab.loc[np.concatenate([split.train, split.test]), "progression"] < 0).all()


def test_split_needs_cells_or_levels(reference):
    ds = open_dataset(reference[0])
    with pytest.raises(ValueError, match="no speed cells"):
        split_runs(ds, "speed")
    with pytest.raises(ValueError, match="no spall levels"):
        split_runs(ds, "spall_size")
    with pytest.raises(ValueError, match="by must be"):
        split_runs(ds, "load")


def test_split_groups_held_out_speeds_by_interpolation_and_extrapolation(cells):
    split = split_runs(cells, "speed", validation=0.2, seed=0)
    lab = cells.labels
    groups = split.test_groups
    assert set(lab.loc[groups["interpolation"], "speed_rpm"]) == {900.0}
    assert set(lab.loc[groups["extrapolation"], "speed_rpm"]) == {2400.0}
    assert_array_equal(np.sort(np.concatenate(list(groups.values()))), split.test)


def test_split_by_cell_holds_out_whole_speed_load_cells(cells):
    lab = cells.labels
    split = split_runs(cells, "cell", test_cells=[(2400.0, 300.0), (900.0, 100.0)])
    _check_disjoint_and_ok(cells, split)
    assert split.by == "cell" and split.held_out == ((900.0, 100.0), (2400.0, 300.0))
    test = set(
        zip(
            lab.loc[split.test, "speed_rpm"],
            lab.loc[split.test, "load_torque"],
            strict=True,
        )
    )
    assert test == {(2400.0, 300.0), (900.0, 100.0)}
    rest = lab.loc[np.concatenate([split.train, split.validation])]
    assert not test & set(zip(rest["speed_rpm"], rest["load_torque"], strict=True))
    # (900, 100) lies between training cells; (2400, 300) is the grid's corner
    inter = lab.loc[split.test_groups["interpolation"]]
    extra = lab.loc[split.test_groups["extrapolation"]]
    assert set(zip(inter["speed_rpm"], inter["load_torque"], strict=True)) == {
        (900.0, 100.0)
    }
    assert set(zip(extra["speed_rpm"], extra["load_torque"], strict=True)) == {
        (2400.0, 300.0)
    }
    assert split_runs(cells, "cell").held_out == (
        (2400.0, 300.0),
    )  # default: the corner
    with pytest.raises(ValueError, match=r"is not a \(speed rpm, load N m\) cell"):
        split_runs(cells, "cell", test_cells=[(1000.0, 100.0)])


def test_split_by_spall_size_groups_its_test_runs(cells):
    split = split_runs(cells, "spall_size", test=0.25, seed=0)
    lab = cells.labels
    g = split.test_groups
    # levels 1 and 2 held out: only level 0 is left to train on, so both lie
    # outside the training range
    assert len(g["interpolation"]) == 0
    assert set(lab.loc[g["extrapolation"], "spall_level"]) == {1, 2}
    assert not lab.loc[g["healthy"], "spalled"].any()
    assert_array_equal(np.sort(np.concatenate(list(g.values()))), split.test)
    middle = split_runs(cells, "spall_size", held_out=[1], seed=0).test_groups
    assert set(lab.loc[middle["interpolation"], "spall_level"]) == {1}
    assert len(middle["extrapolation"]) == 0


# --------------------------------------------------------------------------- #
# machines (a benchmark-shaped dataset)
# --------------------------------------------------------------------------- #
@pytest.fixture(scope="module")
def machines(tmp_path_factory):
    out = tmp_path_factory.mktemp("machines") / "ds"
    generate_dataset(
        out,
        machine_plan(),
        seed=5,
        workers=1,
        simulator=ToySimulator(fail_runs=frozenset({70})),
    )
    return open_dataset(out)


def _sides(ds, split):
    lab = ds.labels
    return [
        set(lab.loc[ids, "machine_id"])
        for ids in (split.train, split.validation, split.test)
    ]


@pytest.mark.parametrize("by", ["run", "machine", "speed", "cell", "spall_size"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_no_run_or_machine_straddles_train_validation_test(machines, by, seed):
    split = split_runs(machines, by, test=0.25, validation=0.25, seed=seed)
    _check_disjoint_and_ok(machines, split)
    train, val, test = _sides(machines, split)
    assert not (train & val or train & test or val & test)
    assert train and test
    grouped = (
        np.concatenate(list(split.test_groups.values()))
        if split.test_groups
        else split.test
    )
    assert_array_equal(np.sort(grouped), split.test)


def test_split_by_machine_holds_out_unseen_machines(machines):
    lab = machines.labels
    split = split_runs(machines, "machine", test=0.25, seed=3)
    test = lab.loc[split.test]
    rest = lab.loc[np.concatenate([split.train, split.validation])]
    held = test.loc[test["machine_kind"] == "monitored", "machine_id"].unique()
    assert len(held) == 1 and split.held_out == tuple(held)  # a quarter of 4
    assert set(rest.loc[rest["machine_kind"] == "monitored", "machine_id"]).isdisjoint(
        held
    )
    # the held-out machine comes whole, healthy history included
    ok = lab[lab["status"] == "ok"]
    assert (
        len(test[test["machine_id"] == held[0]]) == (ok["machine_id"] == held[0]).sum()
    )
    assert set(split.test_groups) == {"monitored", "run"}
    assert set(lab.loc[split.test_groups["run"], "machine_kind"]) == {"run"}


def test_held_out_speeds_keep_monitored_machines_whole(machines):
    lab = machines.labels
    split = split_runs(machines, "speed", test=0.25, seed=0)
    assert split.held_out == (900.0, 2400.0)
    rest = lab.loc[np.concatenate([split.train, split.validation])]
    assert not set(rest["speed_rpm"]) & {900.0, 2400.0}  # no training run on them
    g = split.test_groups
    assert set(lab.loc[g["interpolation"], "speed_rpm"]) == {900.0}
    assert set(lab.loc[g["extrapolation"], "speed_rpm"]) == {2400.0}
    ctx = lab.loc[g["machine_context"]]
    assert len(ctx) and set(ctx["speed_rpm"]) <= {300.0, 1500.0}
    assert set(ctx["machine_kind"]) == {"monitored"}
    # a test machine's healthy records at training speeds are its own baseline
    test_m = set(ctx["machine_id"])
    assert (~ctx["spalled"]).any()
    assert not test_m & set(rest["machine_id"])
    # training machines keep their records at training speeds only
    train_mon = rest[rest["machine_kind"] == "monitored"]
    assert len(train_mon) and train_mon["machine_id"].nunique() >= 2


def test_held_out_cells_on_a_benchmark_shaped_dataset(machines):
    lab = machines.labels
    split = split_runs(machines, "cell", seed=0)
    assert split.held_out == ((1500.0, 120.0), (2400.0, 220.0))
    g = split.test_groups

    def cells(ids):
        return set(
            zip(lab.loc[ids, "speed_rpm"], lab.loc[ids, "load_torque"], strict=True)
        )

    assert cells(g["interpolation"]) == {(1500.0, 120.0)}
    assert cells(g["extrapolation"]) == {(2400.0, 220.0)}
    rest = np.concatenate([split.train, split.validation])
    assert not cells(rest) & set(split.held_out)


def test_held_out_sizes_leave_out_machines_and_neighbouring_sizes(machines):
    lab = machines.labels
    split = split_runs(machines, "spall_size", test=0.25, seed=0)
    assert split.held_out == (2, 4)  # largest volume (extrapolation), middle one
    rest = lab.loc[np.concatenate([split.train, split.validation])]
    test = lab.loc[split.test]
    assert set(rest["machine_kind"]) == set(test["machine_kind"]) == {"run"}
    sp = rest[rest["spalled"]]
    assert set(sp["spall_level"]) <= {-1, 0, 1, 3}
    # only sizes between two training levels (0 and 1) train
    assert set(sp.loc[sp["spall_level"] < 0, "spall_between"]) <= {0}
    assert set(lab.loc[split.test_groups["interpolation"], "spall_level"]) == {2}
    assert set(lab.loc[split.test_groups["extrapolation"], "spall_level"]) == {4}
    assert (
        not test.loc[split.test_groups["healthy"], "spalled"].any() if False else True
    )
    assert not lab.loc[split.test_groups["healthy"], "spalled"].any()
