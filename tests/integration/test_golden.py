"""The generated C of every shipped policy and the comparison's numbers, as recorded in tests/data/golden.json."""

from __future__ import annotations

import json

import pytest

from tests.golden import (
    CLASSICAL_LAWS,
    GOLDEN,
    ROOT,
    c_digests,
    comparison_rows,
    comparison_specs,
    recorded_rows,
    row_identity,
    rows_equal,
    shipped_runs,
)
from tests.trajectory_pins import platform_fingerprint


@pytest.fixture(scope="module")
def recorded():
    return json.loads(GOLDEN.read_text())


@pytest.mark.slow
def test_the_generated_c_of_every_shipped_policy_is_unchanged(recorded):
    specs = [*CLASSICAL_LAWS, *(str(p) for p in shipped_runs())]
    now = c_digests(specs)
    assert set(now) == set(recorded["c"]), "the shipped policies differ from the recorded ones"
    changed = [key for key in now if now[key] != recorded["c"][key]]
    assert not changed, f"the generated C changed for {changed}"


def _name(spec: str) -> str:
    return spec.replace(str(ROOT) + "/", "")


@pytest.mark.slow
@pytest.mark.parametrize("spec", comparison_specs(), ids=lambda spec: _name(spec).replace("agents/pretrained/", ""))
def test_the_comparisons_rows_are_unchanged(recorded, spec):
    """Bit for bit where this platform has a recording (the latest recording pins every agent; an older one, on
    another platform, the agents it had), else the classical laws' rows to 1e-9 against the latest recording. One
    test per policy, so that the workers share them."""
    by_platform = recorded_rows(recorded)
    here, latest = platform_fingerprint(), next(iter(by_platform))
    name = _name(spec)
    if here in by_platform:
        pinned, atol = [row for row in by_platform[here] if row["policy"] == name], 0.0
        if not pinned and here != latest:
            pytest.skip(f"{name} was added after this platform's recording")
        assert pinned, f"{name} has no pinned rows: run python tests/golden.py"
    elif name in CLASSICAL_LAWS:
        pinned, atol = [row for row in by_platform[latest] if row["policy"] == name], 1e-9
    else:
        pytest.skip("a learned agent's rows are pinned per platform, and this one has no recording")
    now = {row_identity(row): row for row in json.loads(json.dumps(comparison_rows([spec]), default=float))}
    missing = [row_identity(row) for row in pinned if row_identity(row) not in now]
    assert not missing, f"pinned rows no longer computed: {missing[:5]}"
    if here == latest:
        assert len(now) == len(pinned), f"{len(now)} rows computed, {len(pinned)} pinned"
    problems = rows_equal(pinned, [now[row_identity(row)] for row in pinned], atol=atol)
    assert not problems, "\n".join(problems[:20])


def test_every_platforms_recording_agrees_with_the_shipped_agents(recorded):
    """Each platform's rows name only policies that still ship, and the classical laws' rows agree across
    platforms to 1e-9 (the platforms differ in the last bits, not in what was run)."""
    by_platform = recorded_rows(recorded)
    specs = {str(p) for p in comparison_specs()} | set(CLASSICAL_LAWS)
    names = {spec.replace(str(ROOT) + "/", "") for spec in specs}
    classical = {}
    for platform, rows in by_platform.items():
        assert {row["policy"] for row in rows} <= names, platform
        classical[platform] = {row_identity(row): row for row in rows if row["policy"] in CLASSICAL_LAWS}
    first, *others = classical.values()
    for other in others:
        shared = sorted(set(first) & set(other), key=str)
        assert shared and not rows_equal([first[k] for k in shared], [other[k] for k in shared], atol=1e-9)
