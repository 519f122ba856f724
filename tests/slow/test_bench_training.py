"""The training benchmark's small mode: every setup measured, every field written."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEADLINE = ("ppo_feedforward_speed", "residual_ppo_tuned_frames")
FIELDS = ("setup", "config", "n_envs", "n_steps", "batch_size", "n_epochs", "gradient_steps_per_rollout",
          "rollout_steps", "timesteps", "seconds", "steps_per_s", "torch_threads")  # fmt: skip


@pytest.mark.slow
def test_the_small_benchmark_writes_every_field(tmp_path):
    # in-process (the worker has torch and SB3 loaded already): what `python benchmarks/bench_training.py --small`
    # runs, less a fresh interpreter's imports
    if str(ROOT / "benchmarks") not in sys.path:
        sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_training

    assert bench_training.main(["--small", "--steps", "2048", "--out", str(tmp_path)]) in (0, None)
    result = json.loads((tmp_path / "bench_training_small.json").read_text())
    assert result["machine"]["cpus"] >= 1 and result["command"].startswith("python benchmarks/bench_training.py")
    rows = result["rows"]
    assert {r["config"] for r in rows} == set(HEADLINE) and len(rows) == 3
    for row in rows:
        assert set(FIELDS) <= set(row)
        assert row["steps_per_s"] > 0 and row["torch_threads"] == 1 and row["timesteps"] >= 2048
        assert row["gradient_steps_per_rollout"] == row["n_epochs"] * -(-row["rollout_steps"] // row["batch_size"])
    assert "| x shipped |" in (tmp_path / "bench_training_small.md").read_text()
