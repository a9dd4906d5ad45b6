"""Fuzzing plan files: seeded mutations of valid plans through ``gearspall dataset``.

Shared by ``tests/test_fuzz_plans.py`` (a CI-sized run) and
``benchmarks/fuzz_plans.py`` (>= 10 000 cases). Each case takes one of a few
valid plans (the two bundled plans and small format-1 and format-2 plans
with cells, levels, sizes between them, progressions and machines), applies
one mutation drawn from a seeded generator (a value replaced by a boolean,
string, NaN, infinity, a huge or tiny or negative number, an array or a
table; a key misspelt, dropped, repeated or unknown; a line deleted,
repeated or swapped; the ``format`` line removed or changed; bytes flipped,
inserted or cut; the file emptied or left with comments only) and runs
``gearspall dataset --out DIR --plan FILE --dry-run`` on it, in this process
under a time limit (every ``subprocess_every``-th case in a subprocess). The
outcome must be:

* ``accepted``: exit 0, one estimate line on stdout, nothing written at DIR;
* ``refused``: exit 2, one error line on stderr (after at most one-line
  ``gearspall: warning:`` lines) that names the plan file unless the
  refusal is about the request's size or the command line, nothing written;

anything else (a traceback, another exit status, several error lines, a
file written, a case over its time limit) is a failure, reported with the
seed and index that reproduce it (:func:`make_case`).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import signal
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

__all__ = ["BASES", "MUTATIONS", "Case", "Fuzz", "make_case", "run_fuzz"]


# --------------------------------------------------------------------------
# the valid plans


def _bundled(name: str, small: dict[str, str]) -> str:
    text = resources.files("synth").joinpath(f"plans/{name}.toml").read_text("utf-8")
    for key, value in small.items():  # fewer runs: a case checks, not simulates
        text = re.sub(rf"(?m)^{key} = .*$", f"{key} = {value}", text, count=1)
    return text


SMALL_1 = """\
format = 1
n_runs = 6
seed = 3
duration_s = 0.2
fs_hz = 5000
block_size = 2
design = "random"
healthy_fraction = 0.5

[operating]
speed_rpm = { uniform = [600, 1800] }
load_torque_nm = 120

[spall]
width_mm = { uniform = [1.0, 3.0] }
depth_ratio = 0.5

[sensor]
snr_db = { uniform = [10, 30] }
"""

SMALL_2 = """\
format = 2
n_runs = 8
seed = 11
duration_s = 0.5
fs_hz = 8000
block_size = 4
design = "sobol"
healthy_fraction = 0.25

[cells]
speed_rpm = [600, 1500]
load_torque_nm = [100, 300]

[[spall_levels]]
width_mm = 1.0
length_mm = 4.0
depth_mm = 0.2

[[spall_levels]]
width_mm = 2.0
length_mm = 8.0
depth_mm = 0.5

[spall_sizes]
between = 0.5

[spall]
x_position = { uniform = [0, 1] }

[mesh]
spall_contact = { choice = ["paper", "slices"] }

[progressions]
count = 1
steps = 3
start = { width_mm = 1.0, length_mm = 2.0, depth_mm = 0.2 }
end = { width_mm = 3.0, length_mm = 12.0, depth_mm = 1.0 }

[machines]
count = 1
healthy_records = 2
spalled_records = 2
start = { width_mm = 1.5, length_mm = 4.0, depth_mm = 0.4 }
end = { width_mm = 4.0, length_mm = 16.0, depth_mm = 2.0 }

[sensor]
snr_db = { mixture = [{ uniform = [20, 40] }, { uniform = [-4, 20] }], weights = [0.6, 0.4] }
"""


@dataclass(frozen=True)
class Base:
    name: str
    text: str


BASES = (
    Base(
        "benchmark",
        _bundled(
            "benchmark",
            {"n_runs": "8", "count": "1", "min_runs": "0", "max_ratio": "100"},
        ),
    ),
    Base("incipient", _bundled("incipient", {"n_runs": "6"})),
    Base("small1", SMALL_1),
    Base("small2", SMALL_2),
)


# --------------------------------------------------------------------------
# mutations: (rng, text) -> (text, detail)

VALUES = (
    "true", "false", '"text"', '""', "0", "-1", "1", "0.5", "-0.0", "nan", "-nan",
    "inf", "-inf", "1e308", "-1e308", "1e-308", "5e-324", "1e12", "1000000000000",
    "9223372036854775807", "-9223372036854775808", "1e9", "[]", "[1, 2, 3]",
    "[true]", '["a", 1]', "{}", "{ uniform = [1, 2] }", "{ uniform = [2, 1] }",
    "{ uniform = [nan, 1] }", "{ log_uniform = [0, 1] }", "{ choice = [] }",
    "{ mixture = [] }", "{ uniform = [1, 2], extra = 3 }", "1979-05-27",
    "0x7f", '"' + "x" * 5000 + '"', "3.0e1000",
)  # fmt: skip

_ASSIGN = re.compile(r"(?m)^(\s*)([A-Za-z_][\w.]*)(\s*=\s*)(.*)$")


def _assignments(text: str) -> list[re.Match[str]]:
    return list(_ASSIGN.finditer(text))


def m_value(rng, text):
    found = _assignments(text)
    m = found[int(rng.integers(len(found)))]
    value = VALUES[int(rng.integers(len(VALUES)))]
    new = text[: m.start(4)] + value + text[m.end(4) :]
    return new, f"{m.group(2)} = {value[:40]}"


def m_number(rng, text):
    """A number key set to a power of ten or its negative."""
    found = [m for m in _assignments(text) if re.match(r"^-?[\d.]", m.group(4))]
    m = found[int(rng.integers(len(found)))]
    k = int(rng.integers(-12, 16))
    value = f"{'-' if rng.random() < 0.3 else ''}1e{k}"
    if rng.random() < 0.5 and k >= 0:
        value = str(int(10**k))
    return text[: m.start(4)] + value + text[m.end(4) :], f"{m.group(2)} = {value}"


def m_misspell(rng, text):
    found = _assignments(text)
    m = found[int(rng.integers(len(found)))]
    key = m.group(2)
    i = int(rng.integers(len(key)))
    new_key = key[:i] + key[i + 1 :] if rng.random() < 0.5 else key[:i] + "x" + key[i:]
    new_key = new_key or "x"
    return text[: m.start(2)] + new_key + text[m.end(2) :], f"{key} -> {new_key}"


def m_unknown_key(rng, text):
    line = [
        "colour = 3",
        "[extra]\nx = 1",
        "n_run = 4",
        "[[spall_level]]\nwidth_mm = 1",
    ]
    pick = line[int(rng.integers(len(line)))]
    return text + "\n" + pick + "\n", pick.replace("\n", " ")


def _lines(text):
    return text.splitlines(keepends=True)


def m_delete_line(rng, text):
    lines = _lines(text)
    i = int(rng.integers(len(lines)))
    return "".join(lines[:i] + lines[i + 1 :]), f"line {i + 1}"


def m_repeat_line(rng, text):
    lines = _lines(text)
    i = int(rng.integers(len(lines)))
    return "".join(lines[: i + 1] + lines[i:]), f"line {i + 1}"


def m_swap_lines(rng, text):
    lines = _lines(text)
    i, j = (int(v) for v in rng.integers(len(lines), size=2))
    lines[i], lines[j] = lines[j], lines[i]
    return "".join(lines), f"lines {i + 1}, {j + 1}"


def m_format(rng, text):
    choices = ("", "format = 0\n", "format = 3\n", 'format = "2"\n', "format = true\n",
               "format = 2.0\n", "format = -1\n")  # fmt: skip
    pick = choices[int(rng.integers(len(choices)))]
    new = re.sub(r"(?m)^format = .*\n", pick, text, count=1)
    return new, repr(pick)


def m_bytes(rng, text):
    raw = bytearray(text.encode())
    kind = int(rng.integers(4))
    i = int(rng.integers(len(raw)))
    if kind == 0:
        raw[i] ^= 1 << int(rng.integers(8))
    elif kind == 1:
        raw[i:i] = bytes(rng.integers(0, 256, int(rng.integers(1, 8)), dtype=np.uint8))
    elif kind == 2:
        raw = raw[:i]
    else:
        raw[i:i] = b"\r"
    return bytes(raw), f"{('flip', 'insert', 'cut', 'cr')[kind]} at {i}"


def m_empty(rng, text):
    pick = ("", "# a comment\n", "\n\n\n", "# a\n\n# b\n", "\ufeff", "   \n")
    return pick[int(rng.integers(len(pick)))], "empty"


def m_comments(rng, text):
    return "".join("# " + ln for ln in _lines(text)), "all lines commented out"


MUTATIONS: dict[str, Callable] = {
    "value": m_value,
    "number": m_number,
    "misspell": m_misspell,
    "unknown_key": m_unknown_key,
    "delete_line": m_delete_line,
    "repeat_line": m_repeat_line,
    "swap_lines": m_swap_lines,
    "format": m_format,
    "bytes": m_bytes,
    "empty": m_empty,
    "comments": m_comments,
}

_WEIGHTS = {"value": 4, "number": 3, "misspell": 2, "delete_line": 2, "bytes": 2}


@dataclass(frozen=True)
class Case:
    index: int
    seed: int
    base: str
    mutation: str
    content: bytes
    detail: str


def make_case(seed: int, index: int) -> Case:
    """The ``index``-th case of the run ``seed`` (reproducible on its own)."""
    rng = np.random.default_rng([seed, index])
    base = BASES[int(rng.integers(len(BASES)))]
    names = list(MUTATIONS)
    w = np.array([_WEIGHTS.get(n, 1) for n in names], dtype=float)
    name = names[int(rng.choice(len(names), p=w / w.sum()))]
    content, detail = MUTATIONS[name](rng, base.text)
    if isinstance(content, str):
        content = content.encode()
    return Case(index, seed, base.name, name, content, detail)


# --------------------------------------------------------------------------
# running and judging


class _Timeout(BaseException):
    """Raised by SIGALRM; a BaseException, so no ``except Exception`` swallows it."""


@contextlib.contextmanager
def _time_limit(seconds: float) -> Iterator[None]:
    def on_alarm(signum, frame):
        raise _Timeout

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


# refusals about the request's size or the command line need not name the file
_NOT_ABOUT_THE_FILE = ("would need", "workers must", "seed must")


def judge(
    status: int, out: str, err: str, plan: Path, out_dir: Path
) -> tuple[str, str | None]:
    """Return (outcome, why it is a failure or None)."""
    if "Traceback" in err or "Traceback" in out:
        return "crash", "traceback: " + err.strip().splitlines()[-1][:300]
    if out_dir.exists():
        return "wrote", f"{out_dir} was written by a dry run"
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    errors = [ln for ln in lines if not ln.startswith("gearspall: warning: ")]
    if status == 0:
        if errors:
            return "accepted", f"exit 0 with stderr {errors[:2]!r}"
        if len(out.strip().splitlines()) != 1:
            return "accepted", f"exit 0 with stdout {out[:300]!r}"
        return "accepted", None
    if status != 2:
        return "crash", f"exit {status}: {err[-300:]!r}"
    if len(errors) != 1:
        return "refused", f"{len(errors)} error lines: {err[:400]!r}"
    line = errors[0]
    if not line.startswith("gearspall dataset: error: "):
        return "refused", f"not the command's error line: {line[:300]!r}"
    if str(plan) not in line and not any(s in line for s in _NOT_ABOUT_THE_FILE):
        return "refused", f"does not name the plan file: {line[:300]!r}"
    return "refused", None


def _argv(plan: Path, out_dir: Path) -> list[str]:
    return ["dataset", "--out", str(out_dir), "--plan", str(plan), "--dry-run"]


def run_in_process(plan: Path, out_dir: Path, limit_s: float) -> tuple[int, str, str]:
    """``gearspall dataset ... --dry-run`` here, under a time limit."""
    import warnings

    from synth import cli

    out, err = io.StringIO(), io.StringIO()
    with (
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
        warnings.catch_warnings(),
    ):
        warnings.simplefilter("default")
        try:
            with _time_limit(limit_s):
                status = cli.main(_argv(plan, out_dir))
        except _Timeout:
            raise
        except SystemExit as exc:
            status = int(exc.code or 0)
        except Exception as exc:  # what the CLI lets through is a traceback
            import traceback

            err.write("Traceback (most recent call last):\n")
            err.write("".join(traceback.format_exception_only(type(exc), exc)))
            status = 1
    return status, out.getvalue(), err.getvalue()


def run_subprocess(plan: Path, out_dir: Path, limit_s: float) -> tuple[int, str, str]:
    proc = subprocess.run(
        [sys.executable, "-m", "synth.cli", *_argv(plan, out_dir)],
        capture_output=True,
        text=True,
        timeout=limit_s,
        stdin=subprocess.DEVNULL,
    )
    return proc.returncode, proc.stdout, proc.stderr


@dataclass
class Fuzz:
    seed: int
    cases: int = 0
    seconds: float = 0.0
    outcomes: Counter = field(default_factory=Counter)
    by_mutation: Counter = field(default_factory=Counter)
    failures: list[tuple[int, str, str, str]] = field(default_factory=list)


def run_fuzz(
    seed: int,
    n_cases: int,
    folder: Path,
    *,
    budget_s: float = float("inf"),
    limit_s: float = 10.0,
    subprocess_every: int = 0,
    progress: Callable[[int, Fuzz], None] | None = None,
) -> Fuzz:
    """Run cases ``0..n_cases-1`` of ``seed`` until the time budget is spent."""
    from synth import cli

    cli.build_parser()  # import every command before the clock runs
    result = Fuzz(seed)
    t0 = time.monotonic()
    for index in range(n_cases):
        if time.monotonic() - t0 > budget_s:
            break
        case = make_case(seed, index)
        plan = folder / f"case{index}.toml"
        out_dir = folder / f"case{index}_ds"
        plan.write_bytes(case.content)
        sub = subprocess_every and index % subprocess_every == subprocess_every - 1
        try:
            if sub:
                status, out, err = run_subprocess(plan, out_dir, 6 * limit_s)
            else:
                status, out, err = run_in_process(plan, out_dir, limit_s)
            outcome, why = judge(status, out, err, plan, out_dir)
        except (_Timeout, subprocess.TimeoutExpired):
            outcome, why = "timeout", f"over its time limit ({limit_s:g} s)"
        result.cases += 1
        result.outcomes[outcome] += 1
        result.by_mutation[(case.mutation, outcome)] += 1
        if why is not None:
            result.failures.append(
                (index, case.base, f"{case.mutation}: {case.detail}", why)
            )
        plan.unlink()
        if out_dir.exists():
            import shutil

            shutil.rmtree(out_dir, ignore_errors=True)
        if progress is not None:
            progress(index, result)
    result.seconds = time.monotonic() - t0
    return result


if __name__ == "__main__":  # pragma: no cover - python plan_fuzz.py SEED INDEX
    c = make_case(int(sys.argv[1]), int(sys.argv[2]))
    sys.stdout.write(c.content.decode(errors="replace"))
    print(f"\n# {c.base}: {c.mutation}: {c.detail}", file=sys.stderr)
    os._exit(0)
