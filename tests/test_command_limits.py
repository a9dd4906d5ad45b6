"""Requests that cannot fit, plans that say nothing, flags out of range (issue 12).

Each case runs the console script in a subprocess under a timeout, so a
request that would hang or exhaust memory fails the test instead of the
test run. Every refusal is exit status 2 and one line on stderr (no
traceback), and says how much the request would take.
"""

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

RECORDING = Path(__file__).parent / "golden" / "analyze_recording.csv.gz"
AMOUNT = re.compile(r"would need ~[\d.e+]+ ?(PB|TB|GB|years|days)")


def _cli(*argv, timeout=60):
    t0 = time.monotonic()
    proc = subprocess.run(
        [sys.executable, "-m", "synth.cli", *map(str, argv)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return proc.returncode, proc.stdout, proc.stderr, time.monotonic() - t0


def _one_line_refusal(status, err):
    assert status == 2, err
    assert "Traceback" not in err
    lines = [ln for ln in err.strip().splitlines() if "warning" not in ln]
    assert len(lines) == 1, err
    return lines[0]


def _plan(tmp_path, text, name="plan.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


TINY = "format = 2\nduration_s = 0.02\nfs_hz = 5000\nblock_size = 1\n"


@pytest.mark.parametrize(
    "argv",
    [
        ("simulate", "--rpm", "600", "--duration", "1e9", "--out", "{tmp}/x.csv"),
        ("bifurcation", "--param", "omega", "--from", "0.5", "--to", "1.5",
         "--steps", "1000000000", "--out", "{tmp}/b.png"),
        ("bifurcation", "--param", "omega", "--from", "0.5", "--to", "1.5",
         "--steps", "3", "--transient-seconds", "1e9", "--out", "{tmp}/b.png"),
        ("response", "--omega", "1.2", "--transient-seconds", "1e9",
         "--out", "{tmp}/r.png"),
        ("dataset", "--out", "{tmp}/ds", "--n", "1000000000000"),
    ],
    ids=["simulate-duration", "bifurcation-steps", "bifurcation-transient",
         "response-transient", "dataset-n"],
)  # fmt: skip
def test_a_request_that_cannot_fit_is_refused_saying_how_much(argv, tmp_path):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    status, _, err, seconds = _cli(*argv)
    line = _one_line_refusal(status, err)
    assert AMOUNT.search(line), line
    assert seconds < 30  # refused before any work
    assert not list(tmp_path.iterdir())  # nothing written


@pytest.mark.parametrize(
    "text",
    ["format = 2\nduration_s = 1e9\nfs_hz = 10000\n",
     "format = 2\nn_runs = 1000000000000\n"],
    ids=["duration", "n_runs"],
)  # fmt: skip
def test_a_plan_that_cannot_fit_is_refused_saying_how_much(text, tmp_path):
    plan = _plan(tmp_path, text)
    status, _, err, seconds = _cli("dataset", "--out", tmp_path / "ds", "--plan", plan)
    line = _one_line_refusal(status, err)
    assert AMOUNT.search(line), line
    assert seconds < 30 and not (tmp_path / "ds").exists()


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty"),
        ("# only a comment\n\n# and another\n", "empty"),
        ("n_runs = 4\nduration_s = 0.1\n", "format"),
        ("format = 2\nduration_s = true\n", "duration_s must be a number"),
        ("format = 2\nfs_hz = false\n", "fs_hz must be a number"),
        ("format = 2\nn_runs = 1e12\n", "n_runs must be an integer"),
        # found by the plan fuzz: overflow in the plan's own arithmetic, and a
        # loop over records before any size check
        ("format = 2\nduration_s = 1e308\n", "too large"),
        (
            "format = 2\n[machines]\ncount = 1\nspalled_records = 1000000000000000\n",
            "records",
        ),
    ],
    ids=[
        "empty",
        "comments",
        "no-format",
        "duration-bool",
        "fs-bool",
        "n-float",
        "duration-overflow",
        "machine-records",
    ],
)
def test_a_plan_that_says_nothing_or_a_boolean_is_an_error(text, match, tmp_path):
    plan = _plan(tmp_path, text)
    status, _, err, _ = _cli("dataset", "--out", tmp_path / "ds", "--plan", plan)
    line = _one_line_refusal(status, err)
    assert match in line and str(plan) in line, line
    assert not (tmp_path / "ds").exists()


@pytest.mark.parametrize("workers", ["0", "-1"])
def test_bifurcation_refuses_workers_below_one(workers, tmp_path):
    status, _, err, _ = _cli(
        "bifurcation", "--param", "omega", "--from", "1", "--to", "1.2",
        "--steps", "2", "--workers", workers, "--out", tmp_path / "b.png",
    )  # fmt: skip
    assert "--workers must be an integer >= 1" in _one_line_refusal(status, err)


@pytest.mark.parametrize("alpha", ["nan", "-1", "0", "1", "inf"])
def test_analyze_refuses_a_bad_alpha_without_baseline(alpha):
    # --alpha replaced --n-std (the band-scan verdict, issue 11): the same
    # class, a rate checked before the analysis even when no baseline uses it
    status, _, err, _ = _cli(
        "analyze", RECORDING, "--teeth", "27", "31", "--rpm", "600",
        "--alpha", alpha,
    )  # fmt: skip
    assert "--alpha must be a false-alarm rate in (0, 1)" in _one_line_refusal(
        status, err
    )


def test_an_unreachable_scheduler_fails_within_seconds_naming_it(tmp_path):
    plan = _plan(tmp_path, TINY)
    address = "tcp://127.0.0.1:9"  # the discard port: nothing listens
    status, _, err, seconds = _cli(
        "dataset", "--out", tmp_path / "ds", "--plan", plan, "--n", "1",
        "--scheduler", address,
    )  # fmt: skip
    line = _one_line_refusal(status, err)
    assert address in line and seconds < 20, (line, seconds)
    assert not (tmp_path / "ds").exists()


def test_a_dataset_says_what_it_will_take_before_it_starts(tmp_path):
    plan = _plan(tmp_path, TINY)
    # the first simulation of a fresh install compiles the numba kernels
    # (about a minute on a loaded 2-core machine): a generous limit
    status, _, err, _ = _cli(
        "dataset", "--out", tmp_path / "ds", "--plan", plan, "--n", "2",
        "--workers", "1", timeout=600,
    )  # fmt: skip
    assert status == 0, err
    first = err.strip().splitlines()[0]
    assert "2 runs" in first and "estimated" in first, err


@pytest.mark.parametrize("index", [541, 595, 1057, 3763, 4241])
def test_the_failures_of_the_plan_fuzz_are_one_line_refusals(index, tmp_path):
    # benchmarks/fuzz_plans.py --seed 1 found these (overflow in the plan's
    # arithmetic; a loop over 1e15 machine records before any size check)
    from plan_fuzz import make_case

    plan = tmp_path / "case.toml"
    plan.write_bytes(make_case(1, index).content)
    status, _, err, seconds = _cli(
        "dataset", "--out", tmp_path / "ds", "--plan", plan, "--dry-run"
    )
    assert str(plan) in _one_line_refusal(status, err) and seconds < 30
    assert not (tmp_path / "ds").exists()
