"""Benchmarks never administer the machine: a missing tool is a one-line error naming the command to install it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_mcu_cost_without_its_tools_says_what_to_install_and_installs_nothing(tmp_path):
    env = {**os.environ, "PATH": str(Path(sys.executable).parent)}  # python, and no ARM compiler or QEMU
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "mcu_cost.py"), "--out", str(tmp_path)],
                          env=env, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "sudo apt-get install gcc-arm-none-eabi qemu-system-arm libnewlib-arm-none-eabi" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and done.stdout == "" and not any(tmp_path.iterdir())
