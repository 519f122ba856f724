"""Golden files that pin the generated C of every shipped policy and the comparison's numbers across refactors.

    python tests/golden.py          # re-record this platform's pins in tests/data/golden.json, keep the others'
    python tests/golden.py --fresh  # drop the other platforms' rows too (a change meant to alter the numbers)

Re-record only when a change is meant to alter the generated C or the comparison's numbers (then with ``--fresh``,
and say so in the commit), or to pin new agents (without it: the other platforms' rows stay, for the agents they
have). ``test_golden.py`` recomputes these and compares. The C is text, so its hash is platform-independent up to
NumPy's float formatting (``repr``). The classical laws' rows (float64 NumPy, no network) are pinned bit for bit on a
platform with a recording (``platform_fingerprint``), to 1e-9 on one without; a learned agent's rows to the spread
that torch's float32 kernels were measured to give (``tests/kernel_spread.py``: two CPUs with the same fingerprint
take different MKL paths, and the closed loop grows the last bits to percent in the chattering metrics).
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).parent / "data" / "golden.json"
KERNEL_SPREAD = Path(__file__).parent / "data" / "kernel_spread.json"  # tests/kernel_spread.py's measurement
AGENTS = ROOT / "wmr_gym" / "agents"  # the shipped agents (the zoo)
CLASSICAL_LAWS = ("smc", "smc_tuned", "kanayama", "kanayama_tuned", "kanayama_tuned_ahead")
# the comparison pin: one cell of each kind, two seed-matched episodes, 2 s each
PIN_SECONDS = 2.0
PIN_EPISODES = 2


def shipped_runs() -> list[Path]:
    """Every run folder (seed_<k>/) of the shipped agents, sorted."""
    return sorted(p.parent for p in AGENTS.glob("*/seed_*/manifest.json"))


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def c_digests(specs: list[str]) -> dict[str, str]:
    """spec -> sha256 of its generated header and source, float32 and (where it exists) fixed point."""
    from wmr_gym.export import generate_c
    from wmr_gym.export.c_fixed import generate_fixed_c
    from wmr_gym.rl.policies import load_policy

    digests = {}
    for spec in specs:
        policy = load_policy(spec)
        key = str(Path(spec).relative_to(ROOT)) if Path(spec).is_absolute() else spec
        header, source = generate_c(policy)
        digests[f"float/{key}"] = _sha(header + "\0" + source)
        if spec in CLASSICAL_LAWS:
            header, source = generate_fixed_c(policy)
            digests[f"fixed/{key}"] = _sha(header + "\0" + source)
    return digests


def pin_cells():
    """One cell of each kind of the test set (the paper's, a transient and a steady-state one), shortened."""
    from wmr_gym.experiments.testset import Cell

    return [
        Cell("paper", "circle", "hardware", "paper", PIN_SECONDS),
        Cell("transient", "random_reverse", "randomized", "random", PIN_SECONDS),
        Cell("steady", "figure8", "none", "near", PIN_SECONDS),
    ]


def comparison_rows(specs: list[str]) -> list[dict]:
    """The comparison's metric rows of each spec on ``pin_cells`` (what compare.py aggregates)."""
    from wmr_gym.experiments.runner import PolicyRun, run_cell

    rows = []
    for spec in specs:
        name = str(Path(spec).relative_to(ROOT)) if Path(spec).is_absolute() else spec
        for cell in pin_cells():
            cell_rows, _ = run_cell(PolicyRun(name, None, spec), cell, PIN_EPISODES)
            rows += cell_rows
    return rows


def comparison_specs() -> list[str]:
    """The classical laws and seed 0 of every agent folder (the MPC is left out: CasADi's solve is pinned by its
    own tests)."""
    agents = sorted({p.parent for p in AGENTS.glob("*/seed_0/manifest.json")})
    return [*CLASSICAL_LAWS, *(str(p) for p in agents)]


def recorded_rows(data: dict) -> dict[str, list[dict]]:
    """platform fingerprint -> its recorded comparison rows, from golden.json's data (either layout)."""
    if "comparison_rows_by_platform" in data:
        return dict(data["comparison_rows_by_platform"])
    return {data["platform"]: data["comparison_rows"]} if "comparison_rows" in data else {}


def row_identity(row: dict) -> tuple:
    """What names a row: the policy, its training seed, the cell and the episode's env seed."""
    return tuple(row.get(k) for k in ("policy", "training_seed", "kind", "reference", "disturbance", "start", "seed"))


def record(platform: str, previous: dict | None = None) -> dict:
    """The pins of this ``platform``, beside the other platforms' rows of ``previous`` (golden.json's data)."""
    runs = [str(p) for p in shipped_runs()]
    rows = json.loads(json.dumps(comparison_rows(comparison_specs()), default=float))
    by_platform = {k: v for k, v in recorded_rows(previous or {}).items() if k != platform}
    return {"c": c_digests([*CLASSICAL_LAWS, *runs]), "comparison_rows_by_platform": {platform: rows, **by_platform}}


def rows_equal(recorded: list[dict], now: list[dict], atol: float | dict[str, dict[str, float]] = 0.0) -> list[str]:
    """The differences between two lists of rows (empty if equal): keys, and numbers beyond ``atol``: one absolute
    tolerance for every number, or per metric {"rtol": ..., "atol": ...} (|a - b| <= atol + rtol * |a|; a metric
    missing from it is compared exactly)."""
    problems = []
    if len(recorded) != len(now):
        return [f"{len(now)} rows, recorded {len(recorded)}"]
    for k, (a, b) in enumerate(zip(recorded, now, strict=True)):
        if set(a) != set(b):
            problems.append(f"row {k}: keys {sorted(set(a) ^ set(b))}")
            continue
        for key, value in a.items():
            other = b[key]
            if isinstance(value, float) and isinstance(other, float):
                if isinstance(atol, dict):
                    bound = atol.get(key, {})
                    allowed = bound.get("atol", 0.0) + bound.get("rtol", 0.0) * abs(value)
                else:
                    allowed = atol
                same = (math.isnan(value) and math.isnan(other)) or abs(value - other) <= allowed
            else:
                same = value == other
            if not same:
                problems.append(f"row {k} ({a.get('policy')}, {a.get('reference')}): {key} {other!r} != {value!r}")
    return problems

if __name__ == "__main__":
    import sys

    import torch

    import wmr_gym  # noqa: F401

    torch.set_num_threads(1)
    sys.path.insert(0, str(ROOT))
    from tests.trajectory_pins import platform_fingerprint

    previous = None if "--fresh" in sys.argv[1:] or not GOLDEN.exists() else json.loads(GOLDEN.read_text())
    here = platform_fingerprint()
    data = record(here, previous)
    GOLDEN.write_text(json.dumps(data, indent=1, default=float) + "\n")
    rows = data["comparison_rows_by_platform"]
    print(f"wrote {GOLDEN}: {len(data['c'])} C digests, {len(rows[here])} comparison rows on {here}; "
          f"kept {', '.join(f'{len(v)} on {k}' for k, v in rows.items() if k != here) or 'no other platform'}")
