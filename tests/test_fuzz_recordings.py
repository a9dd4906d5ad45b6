"""Fuzzing the recording readers and ``gearspall analyze`` (issue 12), CI-sized.

Seeded and bounded in time: the cases of ``tests/helpers/recording_fuzz.py``
(mutations of valid CSV, LVM, gzip, MAT, WAV, TDMS, HDF5 and UFF58 files) run
for at most about 40 s here; every case must end in the library's own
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
    result = run_fuzz(
        SEED,
        1500,
        tmp_path,
        budget_s=40.0,
        limit_s=10.0,
        cli_every=15,
        cli_subprocess_every=500,
    )
    report = "\n".join(
        f"case {index} ({base}, {mutation}): {why}"
        for index, base, mutation, why in result.failures[:20]
    )
    assert not result.failures, f"{len(result.failures)} failures:\n{report}"
    # the budget ends the run early on a slow or loaded machine (173 cases
    # fitted on this 2-core machine at a load average of 10): at least 100
    # must fit for the run to mean something
    assert result.cases >= 100, f"only {result.cases} cases in the time budget"
    for outcome in ("read", "refused", "cli_ok", "cli_refused"):
        assert result.outcomes[outcome] > 0, dict(result.outcomes)
    assert result.outcomes["timeout"] == result.outcomes["crash"] == 0
