import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_paper_baseline_runs_end_to_end(tmp_path):
    out = tmp_path / "smc"
    result = subprocess.run(
        [sys.executable, str(ROOT / "baselines" / "smc.py"), "--seconds", "3", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    for name in ("trajectory.png", "errors.png", "velocities.png", "wheels.png", "metrics.json"):
        assert (out / name).stat().st_size > 1000
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["wmrtrack"]["duration_s"] == 3.0
    assert metrics["scenario"]["initial_error"][:2] == [0.2, 0.3]
    assert "rms_position_error_m" in result.stdout
