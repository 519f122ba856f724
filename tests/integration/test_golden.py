"""The generated C of every shipped policy and the comparison's numbers, as recorded in tests/data/golden.json."""

from __future__ import annotations

import json

import pytest

from tests.golden import (
    CLASSICAL_LAWS,
    GOLDEN,
    KERNEL_SPREAD,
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


@pytest.fixture(scope="module")
def learned_tolerance():
    """metric -> {"rtol", "atol"} for learned agents' rows: 4 times the widest difference that torch's float32
    kernel paths (MKL's sgemm paths, ATen's vector widths, oneDNN, threads) and the recorded CPUs give, as measured
    by ``python tests/kernel_spread.py`` (tests/data/kernel_spread.json)."""
    return json.loads(KERNEL_SPREAD.read_text())["tolerance"]


@pytest.mark.slow
@pytest.mark.parametrize("spec", comparison_specs(), ids=lambda spec: _name(spec).replace("wmr_gym/agents/", ""))
def test_the_comparisons_rows_are_unchanged(recorded, learned_tolerance, spec):
    """The classical laws' rows (float64 NumPy, no network) bit for bit where this platform's recording has them,
    else to 1e-9 against the latest recording. A learned agent's rows to the measured spread of torch's float32
    kernels (``learned_tolerance``): CPUs of one instruction set differ in the last bits of a matrix product (MKL
    picks its path by vendor), and the closed loop grows them, most in the chattering metrics. One test per policy,
    so that the workers share them."""
    by_platform = recorded_rows(recorded)
    here, latest = platform_fingerprint(), next(iter(by_platform))
    name = _name(spec)
    tolerance: dict | float
    if name in CLASSICAL_LAWS:  # bit for bit against this platform's recording, where it has the law's rows
        recorded_here = any(row["policy"] == name for row in by_platform.get(here, []))
        platform, tolerance = (here, 0.0) if recorded_here else (latest, 1e-9)
    else:
        platform, tolerance = latest, learned_tolerance
    pinned = [row for row in by_platform[platform] if row["policy"] == name]
    assert pinned, f"{name} has no pinned rows: run python tests/golden.py"
    now = {row_identity(row): row for row in json.loads(json.dumps(comparison_rows([spec]), default=float))}
    missing = [row_identity(row) for row in pinned if row_identity(row) not in now]
    assert not missing, f"pinned rows no longer computed: {missing[:5]}"
    assert len(now) == len(pinned), f"{len(now)} rows computed, {len(pinned)} pinned"
    problems = rows_equal(pinned, [now[row_identity(row)] for row in pinned], atol=tolerance)
    assert not problems, "\n".join(problems[:20])


def test_the_learned_tolerance_is_the_measured_spread_and_still_pins(learned_tolerance):
    """The tolerance was derived, not chosen: every metric of the rows has one, the headline metrics' stay tight
    enough to pin a score to its third decimal (rms 1e-3 relative), and the kernel paths that were measured include
    MKL's and another recorded CPU."""
    data = json.loads(KERNEL_SPREAD.read_text())
    metrics = {key for row in recorded_rows(json.loads(GOLDEN.read_text())).popitem()[1] for key, value in row.items()
               if isinstance(value, float)}  # fmt: skip
    assert metrics <= set(learned_tolerance)
    for key in ("rms_position_error_m", "iae_position_error_m_s", "mean_position_error_last_5s_m"):
        assert 0 < learned_tolerance[key]["rtol"] <= 1e-3, key
    assert any(path.startswith("mkl_") for path in data["spread"]) and any("recorded on" in p for p in data["spread"])
    widest = max(paths["rms_position_error_m"]["rel"] for paths in data["spread"].values())
    assert learned_tolerance["rms_position_error_m"]["rtol"] == pytest.approx(data["safety"] * widest)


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
