"""Fuzzing the recording readers and ``gearspall analyze`` (issue 12), CI-sized.

Seeded, a fixed set of 250 cases of ``tests/helpers/recording_fuzz.py``
(mutations of valid CSV, LVM, gzip, MAT, WAV, TDMS, HDF5 and UFF58 files),
the same whatever the machine's load, each under a time limit; every case
must end in the library's own
``RecordingError`` in one line naming the file, or in a correct result, and
every sampled ``gearspall analyze`` run in exit 0, or exit 2 with one error
line, never a traceback, never over its time limit. The same cases, more of
them: ``python benchmarks/fuzz_recordings.py --cases 10000``.
"""

from __future__ import annotations

import pytest
from recording_fuzz import BASES, BINARY_BASES, MUTATIONS, make_case, run_fuzz

SEED = 20_261_217


def test_cases_are_reproducible_from_their_seed():
    a, b = make_case(SEED, 17), make_case(SEED, 17)
    assert (a.base.name, a.mutation, a.content) == (b.base.name, b.mutation, b.content)
    kinds = {make_case(SEED, k).mutation for k in range(400)}
    assert kinds == set(MUTATIONS)  # every mutation is drawn
    bases = {make_case(SEED, k).base.name for k in range(400)}
    assert bases == {b.name for b in (*BASES, *BINARY_BASES)}


@pytest.mark.slow
def test_fuzz_recordings(tmp_path):
    # a fixed set of cases (not a time budget: the same cases on a quiet or a
    # loaded machine): 250 cost ~28 CPU-seconds (85 s wall at load 7)
    result = run_fuzz(
        SEED,
        250,
        tmp_path,
        limit_s=10.0,
        cli_every=15,
        cli_subprocess_every=125,
    )
    report = "\n".join(
        f"case {index} ({base}, {mutation}): {why}"
        for index, base, mutation, why in result.failures[:20]
    )
    assert not result.failures, f"{len(result.failures)} failures:\n{report}"
    assert result.cases == 250
    for outcome in ("read", "refused", "cli_ok", "cli_refused"):
        assert result.outcomes[outcome] > 0, dict(result.outcomes)
    assert result.outcomes["timeout"] == result.outcomes["crash"] == 0
