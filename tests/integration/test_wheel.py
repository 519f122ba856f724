"""The installed package: a wheel built from this tree carries the shipped agents (the zoo) as data, and outside any
clone ``load_policy`` and ``evaluate`` take them by name and act as the repository's run folders do, bit for bit."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from wmr_gym.rl.policies import AGENTS, load_policy

ROOT = Path(__file__).resolve().parents[2]
PACKAGED_AGENTS = [a["name"] for a in json.loads((AGENTS / "index.json").read_text())["agents"]]


def test_the_generated_index_docs_table_and_packaged_agents_are_up_to_date():
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "agents_index.py"), "--check"],
                          capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("name", PACKAGED_AGENTS)
def test_only_seed_0_keeps_the_pickles_and_a_seed_without_them_refuses_trust(name):
    """Seed 0 keeps SB3's model.zip (to continue training; test_run_files checks that its data files act as it does,
    bit for bit). The other seeds carry the data files only, and ``trusted=True`` says so."""
    assert (AGENTS / name / "seed_0" / "model.zip").exists()
    assert not (AGENTS / name / "seed_1" / "model.zip").exists()
    with pytest.raises(ValueError, match="data-only copy"):
        load_policy(name, seed=1, trusted=True)


def _setuptools_major() -> int:
    """The major version of this venv's setuptools (0 where it has none)."""
    from importlib import metadata

    try:
        return int(metadata.version("setuptools").split(".")[0])
    except (metadata.PackageNotFoundError, ValueError):
        return 0


@pytest.mark.slow
def test_the_wheel_carries_the_agents_and_loads_them_by_name_outside_a_clone(tmp_path):
    wheels = tmp_path / "wheels"
    # the build backend of this venv where it meets pyproject's build-system (setuptools >= 77), which saves pip
    # from building a fresh isolated one (5 of the test's seconds)
    isolation = ["--no-build-isolation"] if _setuptools_major() >= 77 else []
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", *isolation, "-w", str(wheels),
                    str(ROOT)], check=True, capture_output=True)  # fmt: skip
    [wheel] = wheels.glob("wmr_gym-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert not any(n.endswith(("model.zip", "vecnormalize.pkl")) for n in names)
    for name in PACKAGED_AGENTS:
        assert any(n.startswith(f"wmr_gym/agents/{name}/seed_0/policy.pt") for n in names)
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)],
                   check=True, capture_output=True)  # fmt: skip
    script = f"""
import json, numpy as np, wmr_gym
from pathlib import Path
from wmr_gym.rl.policies import load_policy, shipped_agents
from wmr_gym.experiments.rollouts import evaluate
assert Path(wmr_gym.__file__).resolve().is_relative_to(Path({str(site)!r}).resolve()), wmr_gym.__file__
assert shipped_agents() == sorted({PACKAGED_AGENTS!r}), shipped_agents()
obs = np.array([0.1, -0.05, 0.2, 0.2, 0.3] + [0.0] * 20, dtype=np.float32)
actions = {{}}
for name in {PACKAGED_AGENTS!r}:
    policy = load_policy(name)
    actions[name] = policy.predict(obs[: len(policy.observation_features)])[0].tolist()
rows = evaluate({PACKAGED_AGENTS[0]!r}, seeds=[0], start="paper", max_steps=100)
print(json.dumps({{"actions": actions, "rms": [r["rms_position_error_m"] for r in rows]}}))
"""
    env = {**os.environ, "PYTHONPATH": str(site)}
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    obs = np.array([0.1, -0.05, 0.2, 0.2, 0.3] + [0.0] * 20, dtype=np.float32)
    for name in PACKAGED_AGENTS:
        policy = load_policy(name)
        assert result["actions"][name] == policy.predict(obs[: len(policy.observation_features)])[0].tolist()
    assert len(result["rms"]) == len(load_policy.__globals__["agent_seeds"](AGENTS / PACKAGED_AGENTS[0]))
    # the console script, the shipped configs and the benchmark's rows travel in the wheel
    assert "wmr_gym/configs/ppo_feedforward_speed_e3.yml" in names
    assert "wmr_gym/experiments/data/test_set_cells.json" in names
    tool = site / "bin" / "wmr-gym"
    assert tool.is_file()
    listed = subprocess.run([sys.executable, str(tool), "list", "configs"], cwd=tmp_path, env=env,
                            capture_output=True, text=True)  # fmt: skip
    assert listed.returncode == 0 and "ppo_feedforward_speed_e3" in listed.stdout, listed.stderr[-2000:]
    retired = subprocess.run([sys.executable, str(tool), "evaluate", "ppo_fine"], cwd=tmp_path, env=env,
                             capture_output=True, text=True)  # fmt: skip
    assert retired.returncode == 2 and "'ppo_fine' is a retired agent" in retired.stderr, retired.stderr
