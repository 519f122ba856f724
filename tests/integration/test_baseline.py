import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_paper_baseline_runs_end_to_end_and_records_a_video(tmp_path):
    """baselines/smc.py, the paper's reproduction, as a user runs it (a fresh interpreter): its figures, metrics and
    the GIF of --video (one frame in four of the reset and every step)."""
    out, gif = tmp_path / "smc", tmp_path / "run.gif"
    result = subprocess.run(
        [sys.executable, str(ROOT / "baselines" / "smc.py"), "--seconds", "1", "--out", str(out), "--video", str(gif)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    for name in ("trajectory.png", "errors.png", "velocities.png", "wheels.png", "metrics.json"):
        assert (out / name).stat().st_size > 1000
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["wmrtrack"]["duration_s"] == 1.0
    assert metrics["scenario"]["initial_error"][:2] == [0.2, 0.3]
    assert "rms_position_error_m" in result.stdout
    import imageio.v2 as imageio

    frames = imageio.mimread(gif)
    assert len(frames) == 100 // 4 + 1  # 101 frames (reset + 100 steps), one in four kept
    assert frames[0].shape[:2] == (600, 600)
