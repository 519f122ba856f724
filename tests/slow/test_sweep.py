"""The Ray sweep: trials run as Ray tasks, each writes a loadable run folder, and a re-run skips finished ones."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from wmr_gym.rl.policies import load_policy

pytest.importorskip("ray", reason="the sweep needs the dist extra (Ray)")

ROOT = Path(__file__).resolve().parents[2]


def sweep(out: Path) -> subprocess.CompletedProcess:
    command = [sys.executable, str(ROOT / "agents" / "sweep.py"), "--config", str(ROOT / "agents/configs/ppo.yml"),
               "--seeds", "0", "1", "--timesteps", "1024", "--eval-freq", "100000", "--set", "n_envs=4",
               "--out", str(out), "--num-cpus", "2"]  # fmt: skip
    return subprocess.run(command, capture_output=True, text=True, timeout=900)


@pytest.mark.slow
@pytest.mark.ray
def test_a_tiny_sweep_writes_two_seeds_and_resumes(tmp_path):
    first = sweep(tmp_path)
    assert first.returncode == 0, first.stdout + first.stderr
    assert "2 trials to run" in first.stdout and "2 of 2 trials finished" in first.stdout
    seeds = []
    for k in (0, 1):
        folder = tmp_path / "ppo-n_envs=4" / f"seed_{k}"
        manifest = json.loads((folder / "manifest.json").read_text())
        seeds.append(manifest["seed"])
        assert manifest["n_envs"] == 4 and manifest["interrupted"] is False
        assert load_policy(folder).observation_features[0] == "x_e"  # what train.py writes, load_policy reads
    assert seeds == [0, 1]
    again = sweep(tmp_path)
    assert again.returncode == 0 and "0 trials to run, 2 finished already (skipped)" in again.stdout
