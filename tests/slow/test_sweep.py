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


ARGS = [sys.executable, str(ROOT / "agents" / "sweep.py"), "--config", str(ROOT / "agents/configs/ppo.yml"),
        "--seeds", "0", "1", "--timesteps", "1024", "--eval-freq", "100000", "--set", "n_envs=4", "--num-cpus", "2",
        "--out"]  # fmt: skip


def sweep(out: Path) -> subprocess.CompletedProcess:
    return subprocess.run([*ARGS, str(out)], capture_output=True, text=True, timeout=900)


@pytest.mark.slow
@pytest.mark.ray
def test_a_tiny_sweep_writes_two_seeds_and_resumes(tmp_path, capsys):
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
    # the re-run in-process: with every trial finished it returns before Ray or any trial starts
    if str(ROOT / "agents") not in sys.path:
        sys.path.insert(0, str(ROOT / "agents"))
    import sweep as sweep_script

    assert sweep_script.main(ARGS[2:] + [str(tmp_path)]) == 0
    assert "0 trials to run, 2 finished already (skipped)" in capsys.readouterr().out
