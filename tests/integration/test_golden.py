"""The generated C of every shipped policy and the comparison's numbers, as recorded in tests/data/golden.json."""

from __future__ import annotations

import json

import pytest

from tests.golden import CLASSICAL_LAWS, GOLDEN, c_digests, comparison_rows, comparison_specs, rows_equal, shipped_runs
from tests.trajectory_pins import platform_fingerprint


@pytest.fixture(scope="module")
def recorded():
    return json.loads(GOLDEN.read_text())


def test_the_generated_c_of_every_shipped_policy_is_unchanged(recorded):
    specs = [*CLASSICAL_LAWS, *(str(p) for p in shipped_runs())]
    now = c_digests(specs)
    assert set(now) == set(recorded["c"]), "the shipped policies differ from the recorded ones"
    changed = [key for key in now if now[key] != recorded["c"][key]]
    assert not changed, f"the generated C changed for {changed}"


@pytest.mark.slow
def test_the_comparisons_rows_are_unchanged(recorded):
    same_platform = recorded["platform"] == platform_fingerprint()
    now = json.loads(json.dumps(comparison_rows(comparison_specs()), default=float))  # as recorded
    problems = rows_equal(recorded["comparison_rows"], now, atol=0.0 if same_platform else 1e-9)
    assert not problems, "\n".join(problems[:20])
