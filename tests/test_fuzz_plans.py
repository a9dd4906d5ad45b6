"""Fuzzing plan files through ``gearspall dataset --dry-run`` (issue 12), CI-sized.

Seeded and fixed: 250 cases of ``tests/helpers/plan_fuzz.py`` (mutations
of the bundled plans and of small format-1 and format-2 plans), about 30 s
on this 2-core machine under load; every case must end in exit 0 with one
estimate line, or exit 2 with one error line naming the plan file, never a
traceback, never a written file, never over its time limit. The same
cases, more of them: ``python benchmarks/fuzz_plans.py --cases 10000``.
"""

from __future__ import annotations

import pytest
from plan_fuzz import BASES, MUTATIONS, make_case, run_fuzz

SEED = 20_261_218


def test_cases_are_reproducible_from_their_seed():
    a, b = make_case(SEED, 5), make_case(SEED, 5)
    assert (a.base, a.mutation, a.content) == (b.base, b.mutation, b.content)
    kinds = {make_case(SEED, k).mutation for k in range(400)}
    assert kinds == set(MUTATIONS)
    assert {make_case(SEED, k).base for k in range(400)} == {b.name for b in BASES}


def test_the_unmutated_bases_are_valid_plans(tmp_path):
    from synth.dataset import Plan

    for base in BASES:
        path = tmp_path / f"{base.name}.toml"
        path.write_text(base.text)
        assert Plan.from_toml(path).n_records < 100


@pytest.mark.slow
def test_fuzz_plans(tmp_path):
    # a fixed set of cases (the same on any machine, as the recordings fuzz):
    # 250 took ~30 s here at a load average of 12 (336 fitted in 40 s)
    result = run_fuzz(SEED, 250, tmp_path, limit_s=10.0, subprocess_every=125)
    report = "\n".join(
        f"case {index} ({base}, {mutation}): {why}"
        for index, base, mutation, why in result.failures[:20]
    )
    assert not result.failures, f"{len(result.failures)} failures:\n{report}"
    assert result.cases == 250
    assert result.outcomes["accepted"] > 0 and result.outcomes["refused"] > 0
    assert result.outcomes["timeout"] == result.outcomes["crash"] == 0
